//! The linear spring–dashpot (LSD) contact law of the thesis, eq. 1.13–1.18 and 1.21,
//! as plain functions on plain numbers.
//!
//! Conventions: for a pair i, j the unit normal `n` points from i to j; the relative
//! velocity is that of i's surface with respect to j's at the contact point,
//! `v = (vi − vj) + (Ri ωi + Rj ωj) × n`; forces returned are the forces **on i**
//! (j receives the opposite). A wall is particle j with infinite mass and radius.

use crate::Vec3;
use std::f64::consts::PI;

/// Critical damping ratio γ from the normal restitution coefficient ε (eq. 1.15).
///
/// `ε = 1` gives 0 (undamped). Valid for `0 < ε ≤ 1`.
pub fn damping_ratio(restitution: f64) -> f64 {
    let l = restitution.ln();
    -l / (PI * PI + l * l).sqrt()
}

/// Normal damping coefficient Cn = 2 γ sqrt(m_red kn) (eq. 1.16), in N·s/m.
pub fn normal_damping(gamma: f64, reduced_mass: f64, kn: f64) -> f64 {
    2.0 * gamma * (reduced_mass * kn).sqrt()
}

/// Contact duration of the linear spring–dashpot (eq. 1.14), in seconds.
///
/// Written as `sqrt(π² + ln² ε) · sqrt(m_red/kn)`, which equals the thesis's
/// `−(ln ε/γ) sqrt(m_red/kn)` and stays finite for ε = 1 (where it is π sqrt(m/k)).
pub fn collision_time(restitution: f64, reduced_mass: f64, kn: f64) -> f64 {
    let l = restitution.ln();
    (PI * PI + l * l).sqrt() * (reduced_mass / kn).sqrt()
}

/// Angular frequency of the stiffest tangential mode of a contact between two solid
/// spheres, rad/s: ω_t² = kt (1/m_i + 1/m_j + R_i²/I_i + R_j²/I_j), the rotational terms
/// (R²/I = 5/(2m)) only when particles spin; an infinite mass (a wall) is `f64::INFINITY`.
/// With spin on it is √3.5 times the normal frequency of equal spheres, so it, not the
/// collision time, limits the time step of persistent (cohesive) contacts.
pub fn tangential_frequency(kt: f64, mass_i: f64, mass_j: f64, spin: bool) -> f64 {
    let factor = if spin { 3.5 } else { 1.0 };
    (kt * factor * (1.0 / mass_i + 1.0 / mass_j)).sqrt()
}

/// Reduced mass m_i m_j / (m_i + m_j) from inverse masses (an inverse mass of 0 is a wall).
pub fn reduced_mass_from_inverse(inv_mass_i: f64, inv_mass_j: f64) -> f64 {
    1.0 / (inv_mass_i + inv_mass_j)
}

/// Signed magnitude of the normal force, `kn δn + Cn vn` (positive = repulsive).
///
/// `vn = v·n` is positive when the surfaces approach. The force on i is
/// `−magnitude · n` (eq. 1.13). With `clamp_tension` the damped force is not allowed to
/// turn attractive at the end of a collision (it is clamped at zero).
pub fn normal_force_magnitude(kn: f64, cn: f64, overlap: f64, vn: f64, clamp_tension: bool) -> f64 {
    let f = kn * overlap + cn * vn;
    if clamp_tension {
        f.max(0.0)
    } else {
        f
    }
}

/// Parameters of the tangential (Cundall–Strack) spring, dashpot and Coulomb limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentialLaw {
    /// Tangential spring stiffness kt, N/m.
    pub kt: f64,
    /// Tangential damping coefficient Ct, N·s/m.
    pub ct: f64,
    /// Coulomb sliding friction coefficient μ.
    pub mu: f64,
}

/// Rotates the stored tangential spring into the plane normal to `n`, keeping its length.
#[inline]
pub fn rotate_spring_into_plane(spring: Vec3, n: Vec3) -> Vec3 {
    let len2 = spring.length_squared();
    if len2 == 0.0 {
        return spring;
    }
    let sn = spring.dot(n);
    // Below this the length change of the projection, (sn²/len²)/2, is round-off
    // (< 5e-13 relative): a resting contact skips the sqrt and the division.
    if sn * sn <= 1e-12 * len2 {
        return spring - sn * n;
    }
    let projected = spring - sn * n;
    let plen2 = projected.length_squared();
    if plen2 == 0.0 {
        return Vec3::ZERO;
    }
    projected * (len2 / plen2).sqrt()
}

/// Advances the tangential spring `δt` by `vt dt` and returns the tangential force on i
/// (eq. 1.17–1.18).
///
/// `spring` is the contact's stored history (updated in place), `vt` the tangential
/// relative velocity, `normal_force` the normal force magnitude |Fn|. When the
/// trial force exceeds μ|Fn| the contact slides: the force is capped to μ|Fn| along
/// the trial direction and the spring is reset so that `−kt δt − Ct vt` equals the
/// capped force.
#[inline]
pub fn tangential_force(
    spring: &mut Vec3,
    n: Vec3,
    vt: Vec3,
    dt: f64,
    law: &TangentialLaw,
    normal_force: f64,
) -> Vec3 {
    let s = rotate_spring_into_plane(*spring, n) + vt * dt;
    let trial = -law.kt * s - law.ct * vt;
    let limit = law.mu * normal_force.abs();
    let trial_len2 = trial.length_squared();
    if trial_len2 > limit * limit {
        let capped = trial * (limit / trial_len2.sqrt());
        *spring = if law.kt > 0.0 {
            -(capped + law.ct * vt) / law.kt
        } else {
            Vec3::ZERO
        };
        capped
    } else {
        *spring = s;
        trial
    }
}

/// Relative velocity of i's surface with respect to j's at the contact point.
#[inline]
pub fn contact_velocity(vi: Vec3, vj: Vec3, wi: Vec3, wj: Vec3, ri: f64, rj: f64, n: Vec3) -> Vec3 {
    (vi - vj) + (ri * wi + rj * wj).cross(n)
}

/// Contact torque on a particle of radius `r` from the tangential force `ft` acting on it
/// at `r n` from its centre, `r n × Ft` (eq. 1.21).
pub fn contact_torque(r: f64, n: Vec3, ft: Vec3) -> Vec3 {
    r * n.cross(ft)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangential_frequency_of_equal_spheres_and_of_a_wall() {
        // equal spheres with spin: kt (2/m + 5/m) = 7 kt/m
        let (kt, m) = (1e5, 1.047e-5);
        assert!((tangential_frequency(kt, m, m, true) - (7.0 * kt / m).sqrt()).abs() < 1e-6);
        assert!((tangential_frequency(kt, m, m, false) - (2.0 * kt / m).sqrt()).abs() < 1e-6);
        // on a wall: kt (1/m + 2.5/m)
        let w = tangential_frequency(kt, m, f64::INFINITY, true);
        assert!((w - (3.5 * kt / m).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn damping_ratio_limits() {
        assert_eq!(damping_ratio(1.0), 0.0);
        // ε = exp(−π) gives γ = π/sqrt(2π²) = 1/√2
        let g = damping_ratio((-PI).exp());
        assert!((g - 0.5f64.sqrt()).abs() < 1e-14);
        assert!(damping_ratio(0.05) < 1.0);
    }

    #[test]
    fn collision_time_matches_thesis_form() {
        for e in [0.05, 0.3, 0.9] {
            let (m, k): (f64, f64) = (1.3e-5, 1e5);
            let g = damping_ratio(e);
            let thesis = -(e.ln() / g) * (m / k).sqrt();
            assert!((collision_time(e, m, k) - thesis).abs() < 1e-15 * thesis.max(1.0));
        }
        let m: f64 = 2e-6;
        assert!((collision_time(1.0, m, 1e5) - PI * (m / 1e5).sqrt()).abs() < 1e-18);
    }

    #[test]
    fn damped_oscillator_exact_solution_gives_restitution() {
        // x'' + 2γω0 x' + ω0² x = 0 with the thesis damping: after half a damped period
        // the velocity ratio is exactly ε.
        for e in [0.05, 0.3, 0.9] {
            let g = damping_ratio(e);
            let wd = (1.0 - g * g).sqrt();
            let ratio = (-g * PI / wd).exp();
            assert!((ratio - e).abs() < 1e-12, "e={e} ratio={ratio}");
        }
    }

    #[test]
    fn spring_rotation_keeps_length_and_is_tangent() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let s = Vec3::new(1.0, 2.0, -0.5);
        let r = rotate_spring_into_plane(s, n);
        assert!((r.length() - s.length()).abs() < 1e-14);
        assert!(r.dot(n).abs() < 1e-14);
    }

    #[test]
    fn sliding_caps_force_and_resets_spring() {
        let law = TangentialLaw {
            kt: 1e5,
            ct: 0.01,
            mu: 0.5,
        };
        let n = Vec3::Z;
        let mut s = Vec3::ZERO;
        let vt = Vec3::new(1.0, 0.0, 0.0);
        let f = tangential_force(&mut s, n, vt, 1e-3, &law, 1.0);
        assert!((f.length() - 0.5).abs() < 1e-12);
        assert!(f.x < 0.0);
        // the reset spring reproduces the capped force
        let back = -law.kt * s - law.ct * vt;
        assert!((back - f).length() < 1e-12);
    }

    #[test]
    fn sticking_force_is_spring_plus_dashpot() {
        let law = TangentialLaw {
            kt: 100.0,
            ct: 0.5,
            mu: 10.0,
        };
        let mut s = Vec3::new(1e-4, 0.0, 0.0);
        let vt = Vec3::new(0.0, 0.01, 0.0);
        let f = tangential_force(&mut s, Vec3::Z, vt, 1e-3, &law, 1.0);
        let expect = -100.0 * Vec3::new(1e-4, 1e-5, 0.0) - 0.5 * vt;
        assert!((f - expect).length() < 1e-15);
    }

    #[test]
    fn contact_velocity_of_rolling_sphere_is_zero() {
        // a sphere of radius r rolling on a floor (j = wall) at v with ω = v/r about y
        let (r, v) = (1e-3, 0.1);
        let n = -Vec3::Z; // from the sphere centre down to the floor
        let vel = contact_velocity(
            Vec3::new(v, 0.0, 0.0),
            Vec3::ZERO,
            Vec3::new(0.0, v / r, 0.0),
            Vec3::ZERO,
            r,
            0.0,
            n,
        );
        assert!(vel.length() < 1e-15, "{vel:?}");
    }
}
