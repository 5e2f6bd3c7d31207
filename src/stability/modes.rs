//! The angular frequencies and damping ratios of a closed contact's modes, as plain
//! functions of one pair's numbers (SI). A wall is the j side with infinite mass and
//! inertia (pass `f64::INFINITY`); solid spheres have `I = 2/5 m R²`.

use powdersim_systems::contact::lsd::damping_ratio;

/// Moment of inertia of a solid sphere, `2/5 m R²`, kg·m².
pub fn sphere_inertia(mass: f64, radius: f64) -> f64 {
    0.4 * mass * radius * radius
}

/// Normal mode, `ω_n = sqrt(kn (1/mi + 1/mj))`, rad/s.
pub fn normal_frequency(kn: f64, mi: f64, mj: f64) -> f64 {
    (kn * (1.0 / mi + 1.0 / mj)).sqrt()
}

/// Damping ratio of the normal mode, γ of eq. 1.15 (Cn = 2γ sqrt(m_red kn)).
pub fn normal_damping_ratio(restitution: f64) -> f64 {
    damping_ratio(restitution)
}

/// Tangential(–rotational) mode, rad/s: `ω_t² = kt (1/mi + 1/mj + Ri²/Ii + Rj²/Ij)` with
/// spin, `kt (1/mi + 1/mj)` without.
pub fn tangential_frequency(
    kt: f64,
    (mi, ri, ii): (f64, f64, f64),
    (mj, rj, ij): (f64, f64, f64),
    spin: bool,
) -> f64 {
    let turn = |r: f64, i: f64| if i.is_finite() { r * r / i } else { 0.0 };
    let rot = if spin {
        turn(ri, ii) + turn(rj, ij)
    } else {
        0.0
    };
    (kt * (1.0 / mi + 1.0 / mj + rot)).sqrt()
}

/// Damping ratio of the tangential mode, `Ct / (2 sqrt(kt m_t))` with `Ct = (Ct/Cn) Cn`,
/// `m_t = kt/ω_t²`: `(Ct/Cn) γ (kn/kt) (ω_t/ω_n)`.
pub fn tangential_damping_ratio(
    ct_over_cn: f64,
    gamma: f64,
    kn: f64,
    kt: f64,
    w_t: f64,
    w_n: f64,
) -> f64 {
    if kt <= 0.0 {
        return 0.0;
    }
    ct_over_cn * gamma * (kn / kt) * (w_t / w_n)
}

/// EPSD rolling spring's free-spin mode, rad/s: the couple acts on both spheres, so
/// `ω_r² = kr (1/Ii + 1/Ij)` (`kr/Ii` on a wall). It is the fastest the rolling spring
/// can ring: with the contact point held by the tangential spring it is the slower
/// `sqrt(kr/Ir)`, Ir the rolling inertia.
pub fn rolling_frequency(kr: f64, ii: f64, ij: f64) -> f64 {
    (kr * (1.0 / ii + 1.0 / ij)).sqrt()
}

/// Damping ratio of the free-spin rolling mode, `Cr (1/Ii + 1/Ij) / (2 ω_r)` with
/// `Cr = ηr 2 sqrt(Ir kr)`: `ηr sqrt(Ir (1/Ii + 1/Ij))` (ηr √3.5 for a sphere on a wall).
pub fn rolling_damping_ratio(eta_r: f64, rolling_inertia: f64, ii: f64, ij: f64) -> f64 {
    eta_r * (rolling_inertia * (1.0 / ii + 1.0 / ij)).sqrt()
}

/// Normal stiffness of a closed cohesive contact, `kn + kc,n`, N/m: the pull
/// `−kc,n (δn + Δδc)` grows with the overlap, so with `kc,n < 0` it softens the contact
/// (it never stiffens it); ≤ 0 means the contact has no equilibrium and collapses.
pub fn cohesive_stiffness(kn: f64, kc_n: f64) -> f64 {
    kn + kc_n
}

/// Cohesive normal mode, `sqrt((kn + kc,n)(1/mi + 1/mj))`, rad/s (0 without a restoring
/// stiffness).
pub fn cohesive_frequency(kn: f64, kc_n: f64, mi: f64, mj: f64) -> f64 {
    normal_frequency(cohesive_stiffness(kn, kc_n).max(0.0), mi, mj)
}

/// Damping ratio of the cohesive normal mode: the dashpot is the normal one (built on
/// kn), so `γ sqrt(kn / (kn + kc,n))`.
pub fn cohesive_damping_ratio(gamma: f64, kn: f64, kc_n: f64) -> f64 {
    let k = cohesive_stiffness(kn, kc_n);
    if k <= 0.0 {
        return f64::INFINITY;
    }
    gamma * (kn / k).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs()
    }

    // r 1 mm, ρ 2500: m = 2500·4/3·π·1e-9 = 1.047198e-5 kg, I = 4.188790e-12 kg·m²
    const M: f64 = 1.0471975511965977e-5;
    const R: f64 = 1e-3;

    #[test]
    fn normal_mode_of_a_pair_and_on_a_wall() {
        // pair: sqrt(1e5 · 2/1.047198e-5) = 1.381977e5; wall: sqrt(1e5/1.047198e-5) = 9.772050e4
        assert!((normal_frequency(1e5, M, M) - 1.381977e5).abs() < 1.0);
        assert!((normal_frequency(1e5, M, f64::INFINITY) - 9.772050e4).abs() < 1.0);
        // ε = 0.3: γ = 1.203973/sqrt(π² + 1.449551) = 0.357857
        assert!((normal_damping_ratio(0.3) - 0.357857).abs() < 1e-6);
    }

    #[test]
    fn tangential_mode_with_and_without_spin() {
        let i = sphere_inertia(M, R);
        assert!((i - 4.188_790_204_786_39e-12).abs() < 1e-26);
        let s = (M, R, i);
        let wall = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        // equal spheres with spin: 7 kt/m → sqrt(7e5/1.047198e-5) = 2.585441e5
        assert!((tangential_frequency(1e5, s, s, true) - 2.585441e5).abs() < 1.0);
        assert!(close(
            tangential_frequency(1e5, s, s, false),
            normal_frequency(1e5, M, M)
        ));
        // on a wall: 3.5 kt/m → 1.828183e5
        assert!((tangential_frequency(1e5, s, wall, true) - 1.828183e5).abs() < 1.0);
        // ε 0.3, Ct = Cn, kt = kn, equal spheres with spin: ζ_t = γ √3.5 = 0.66976
        let (wt, wn) = (
            tangential_frequency(1e5, s, s, true),
            normal_frequency(1e5, M, M),
        );
        assert!(
            (tangential_damping_ratio(1.0, 0.358, 1e5, 1e5, wt, wn) - 0.358 * 3.5f64.sqrt()).abs()
                < 1e-12
        );
        assert_eq!(tangential_damping_ratio(1.0, 0.358, 1e5, 0.0, wt, wn), 0.0);
    }

    #[test]
    fn rolling_mode_of_the_epsd_spring() {
        // kr = 2.25 · 1e5 · 0.5² · (1 mm)² = 0.05625 N·m/rad on a wall; ω_r = sqrt(kr/I)
        // = sqrt(0.05625/4.18879e-12) = 1.158823e5 rad/s
        let i = sphere_inertia(M, R);
        let kr = powdersim_systems::contact::epsd::rolling_stiffness(2.25, 1e5, 0.5, R);
        assert!(close(kr, 0.05625));
        assert!((rolling_frequency(kr, i, f64::INFINITY) - 1.158823e5).abs() < 1.0);
        // Ir on a wall = I + m R² = 3.5 I: ζ = ηr √3.5
        assert!(close(
            rolling_damping_ratio(0.3, 3.5 * i, i, f64::INFINITY),
            0.3 * 3.5f64.sqrt()
        ));
        // equal spheres: R* = R/2, kr/4, both spin: ω_r² = kr/4 · 2/I, ζ = ηr sqrt(1.75 I · 2/I)
        let kp = kr / 4.0;
        assert!(close(rolling_frequency(kp, i, i), (kp * 2.0 / i).sqrt()));
        assert!(close(
            rolling_damping_ratio(0.3, 1.75 * i, i, i),
            0.3 * 3.5f64.sqrt()
        ));
    }

    #[test]
    fn cohesion_softens_the_closed_contact() {
        assert_eq!(cohesive_stiffness(1e5, -1000.0), 99000.0);
        let w = cohesive_frequency(1e5, -1000.0, M, M);
        assert!(close(w, normal_frequency(99000.0, M, M)) && w < normal_frequency(1e5, M, M));
        assert!(close(
            cohesive_damping_ratio(0.358, 1e5, -1000.0),
            0.358 * (1e5f64 / 99000.0).sqrt()
        ));
        assert_eq!(cohesive_frequency(1e5, -2e5, M, M), 0.0);
        assert_eq!(cohesive_damping_ratio(0.358, 1e5, -2e5), f64::INFINITY);
    }
}
