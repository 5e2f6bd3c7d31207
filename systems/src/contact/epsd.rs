//! The elastic–plastic spring–dashpot (EPSD) rolling-resistance law of Ai, Chen, Rotter
//! & Ooi (2011, Powder Technol. 206:269, model C), as LIGGGHTS' `rolling_friction epsd`
//! computes it, as plain functions.
//!
//! Per contact a rolling spring `Mk` (a couple on i; j gets the opposite) is carried as
//! history. Each step it is turned into the current tangent plane keeping its length (as
//! the tangential spring), incremented by `−kr Δθr` with `Δθr = ωr dt` the step's
//! relative rolling rotation, and limited to `Mm = μr R* |Fn|`. While below the limit
//! a viscous couple `−Cr ωr` is added, `Cr = ηr 2 sqrt(Ir kr)`; at the limit it is off.

use super::lsd::rotate_spring_into_plane;
use crate::Vec3;

/// Rolling stiffness `kr = factor · kn μr² R*²`, N·m/rad.
#[inline]
pub fn rolling_stiffness(factor: f64, kn: f64, mu_r: f64, r_star: f64) -> f64 {
    factor * kn * mu_r * mu_r * r_star * r_star
}

/// Rolling inertia of one side, `I + m R²` (the sphere turning about its contact point),
/// from the inverse mass and inverse inertia; infinite for a particle that does not spin
/// (`inv_inertia` 0).
#[inline]
pub fn side_rolling_inertia(inv_mass: f64, inv_inertia: f64, radius: f64) -> f64 {
    if inv_inertia <= 0.0 || inv_mass <= 0.0 {
        return f64::INFINITY;
    }
    1.0 / inv_inertia + radius * radius / inv_mass
}

/// Reduced rolling inertia `Ir = (1/(Ii + mi Ri²) + 1/(Ij + mj Rj²))⁻¹`, kg·m² (pass
/// `f64::INFINITY` for a wall side).
#[inline]
pub fn reduced_rolling_inertia(side_i: f64, side_j: f64) -> f64 {
    let inv = 1.0 / side_i + 1.0 / side_j;
    if inv > 0.0 {
        1.0 / inv
    } else {
        f64::INFINITY
    }
}

/// Viscous rolling damping `Cr = ηr · 2 sqrt(Ir kr)`, N·m·s (0 when Ir is infinite).
#[inline]
pub fn rolling_damping(damping_ratio: f64, rolling_inertia: f64, kr: f64) -> f64 {
    if !rolling_inertia.is_finite() || damping_ratio <= 0.0 {
        return 0.0;
    }
    damping_ratio * 2.0 * (rolling_inertia * kr).sqrt()
}

/// The relative spin that drives a rolling couple: `ωi − ωj`, less its twist about the
/// contact normal `n` unless `include_twist`.
#[inline]
pub fn driving_spin(rel_spin: Vec3, n: Vec3, include_twist: bool) -> Vec3 {
    if include_twist {
        rel_spin
    } else {
        rel_spin - rel_spin.dot(n) * n
    }
}

/// One contact's EPSD constants for the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpsdLaw {
    /// Rolling stiffness kr, N·m/rad.
    pub kr: f64,
    /// Viscous damping Cr, N·m·s.
    pub cr: f64,
    /// Limit `Mm = μr R* |Fn|`, N·m.
    pub limit: f64,
}

/// Turns the stored rolling spring into the frame of the current normal `n`: its
/// tangential part into the tangent plane keeping its length (as the tangential
/// spring); with `include_twist` a part along `n` is kept as it is.
#[inline]
pub fn rotate_rolling_spring(spring: Vec3, n: Vec3, include_twist: bool) -> Vec3 {
    if include_twist {
        let along = spring.dot(n);
        rotate_spring_into_plane(spring - along * n, n) + along * n
    } else {
        rotate_spring_into_plane(spring, n)
    }
}

/// Advances the rolling spring of one contact and returns the couple on i, N·m.
///
/// `spring` is the contact's history (updated in place), `n` the contact normal (i → j),
/// `w` the driving relative spin ([`driving_spin`]), `dt` the step (0 while priming:
/// the spring is not advanced). At the limit the spring is scaled back onto it and the
/// dashpot is off; below it the couple is `Mk − Cr ω`.
#[inline]
pub fn epsd_couple(
    spring: &mut Vec3,
    n: Vec3,
    w: Vec3,
    law: &EpsdLaw,
    include_twist: bool,
    dt: f64,
) -> Vec3 {
    let trial = rotate_rolling_spring(*spring, n, include_twist) - (law.kr * dt) * w;
    let m2 = trial.length_squared();
    if m2 > law.limit * law.limit {
        *spring = if m2 > 0.0 && law.limit > 0.0 {
            trial * (law.limit / m2.sqrt())
        } else {
            Vec3::ZERO
        };
        *spring
    } else {
        *spring = trial;
        trial - law.cr * w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> EpsdLaw {
        EpsdLaw {
            kr: 2.0,
            cr: 0.5,
            limit: 1.0,
        }
    }

    #[test]
    fn stiffness_follows_ai_et_al() {
        // kr = 2.25 kn μr² R*², e.g. kn 1e5, μr 0.2, R* 0.4 mm
        let kr = rolling_stiffness(2.25, 1e5, 0.2, 4e-4);
        assert!((kr - 2.25 * 1e5 * 0.04 * 1.6e-7).abs() < 1e-18);
        assert_eq!(rolling_stiffness(2.25, 1e5, 0.0, 4e-4), 0.0);
    }

    #[test]
    fn rolling_inertia_of_a_sphere_and_a_wall() {
        // solid sphere: I = 2/5 m R², so I + m R² = 7/5 m R²
        let (m, r) = (2e-3, 1e-3);
        let side = side_rolling_inertia(1.0 / m, 1.0 / (0.4 * m * r * r), r);
        assert!((side - 1.4 * m * r * r).abs() < 1e-20);
        assert!((reduced_rolling_inertia(side, f64::INFINITY) - side).abs() < 1e-24);
        assert!((reduced_rolling_inertia(side, side) - 0.5 * side).abs() < 1e-20);
        assert_eq!(side_rolling_inertia(1.0 / m, 0.0, r), f64::INFINITY);
        assert_eq!(rolling_damping(0.3, f64::INFINITY, 1.0), 0.0);
        assert!((rolling_damping(0.3, 4.0, 1.0) - 1.2).abs() < 1e-15);
    }

    #[test]
    fn twist_is_removed_unless_asked_for() {
        let n = Vec3::Z;
        let w = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(driving_spin(w, n, false), Vec3::new(1.0, 2.0, 0.0));
        assert_eq!(driving_spin(w, n, true), w);
    }

    #[test]
    fn spring_winds_up_with_damping_then_saturates_without() {
        let n = Vec3::Z;
        let w = Vec3::new(0.0, 1.0, 0.0);
        let mut s = Vec3::ZERO;
        // one step of 0.1 s: Mk = −kr w dt = −0.2, couple = −0.2 − 0.5
        let c = epsd_couple(&mut s, n, w, &law(), false, 0.1);
        assert!((s.y + 0.2).abs() < 1e-15 && (c.y + 0.7).abs() < 1e-15);
        // enough steps to pass the limit: the spring sits at it, no dashpot
        for _ in 0..10 {
            epsd_couple(&mut s, n, w, &law(), false, 0.1);
        }
        let c = epsd_couple(&mut s, n, w, &law(), false, 0.1);
        assert!((s.length() - 1.0).abs() < 1e-15 && c == s);
        // reversing the spin unloads elastically at once (the spring is below the limit)
        let c = epsd_couple(&mut s, n, -w, &law(), false, 0.1);
        assert!((s.y + 0.8).abs() < 1e-12 && (c.y + 0.3).abs() < 1e-12);
    }

    #[test]
    fn priming_does_not_advance_and_zero_limit_gives_nothing() {
        let mut s = Vec3::new(0.3, 0.0, 0.0);
        let c = epsd_couple(&mut s, Vec3::Z, Vec3::ZERO, &law(), false, 0.0);
        assert_eq!((s, c), (Vec3::new(0.3, 0.0, 0.0), s));
        let none = EpsdLaw {
            limit: 0.0,
            ..law()
        };
        let c = epsd_couple(&mut s, Vec3::Z, Vec3::X, &none, false, 0.1);
        assert_eq!((s, c), (Vec3::ZERO, Vec3::ZERO));
    }

    #[test]
    fn spring_follows_the_contact_frame() {
        // a spring made in the frame of n = z, then the normal turns by 30° about x
        let s = Vec3::new(0.0, 0.5, 0.0);
        let a = 30f64.to_radians();
        let n = Vec3::new(0.0, -a.sin(), a.cos());
        let r = rotate_rolling_spring(s, n, false);
        assert!(r.dot(n).abs() < 1e-15 && (r.length() - 0.5).abs() < 1e-15);
        // with twist kept, a normal part stays as it is
        let s = Vec3::new(0.0, 0.5, 0.2);
        let r = rotate_rolling_spring(s, Vec3::Z, true);
        assert_eq!(r, s);
    }
}
