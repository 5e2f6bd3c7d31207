//! The EPSD rolling law of [`super::epsd`] on four touching pairs at once, for the pair
//! pass (after the LSD lanes of the same four, whose |Fn| it takes).
//!
//! As in [`super::lanes`], every lane does the floating-point operations of the scalar
//! path ([`super::rolling_pass::touching_pair_couple`] with the EPSD model: the normal,
//! R*, the limit, kr, Ir, Cr, the spring's rotation, increment and limit) in the same
//! order without fused multiply–adds, and branches become selects, so the couples and
//! springs are bit for bit the scalar ones (tested below).

use super::lanes::V3x4;
use crate::resources::{EpsdParams, RollingNormalForce};
use wide::f64x4;

/// Inputs of the rolling couples of four touching pairs.
#[derive(Clone, Copy, Debug)]
pub struct EpsdPairLanes {
    /// Centre of j minus centre of i, m.
    pub d: V3x4,
    /// Spin of i, rad/s.
    pub wi: V3x4,
    /// Spin of j, rad/s.
    pub wj: V3x4,
    /// Radius of i, m.
    pub ri: f64x4,
    /// Radius of j, m.
    pub rj: f64x4,
    /// Inverse masses of i and j, 1/kg.
    pub inv_mass: [f64x4; 2],
    /// Inverse moments of inertia of i and j, 1/(kg·m²).
    pub inv_inertia: [f64x4; 2],
    /// Normal stiffness kn of the pair, N/m.
    pub kn: f64x4,
    /// Rolling friction coefficient μr of the pair.
    pub mu_r: f64x4,
    /// Cohesive rolling coefficient μr,c of the pair.
    pub muc_r: f64x4,
    /// Cohesive pull of the step |Fc|, N (zero without cohesion).
    pub cohesion: f64x4,
    /// |Fn| of the step (with its dashpot), N.
    pub normal_force: f64x4,
    /// Stored rolling spring, N·m.
    pub spring: V3x4,
}

/// The rolling couples of four pairs.
#[derive(Clone, Copy, Debug)]
pub struct EpsdLaneResults {
    /// Couple on i, N·m (zero where the centres coincide).
    pub couple: V3x4,
    /// The rolling spring after the step (unchanged where the centres coincide).
    pub spring: V3x4,
}

/// The EPSD couples of four touching pairs; `dt` advances the springs (0 while priming).
pub fn epsd_pair_lanes(
    c: &EpsdPairLanes,
    e: &EpsdParams,
    normal_force: RollingNormalForce,
    include_twist: bool,
    dt: f64,
) -> EpsdLaneResults {
    let (zero, one, inf) = (f64x4::ZERO, f64x4::ONE, f64x4::splat(f64::INFINITY));
    let dist = c.d.dot(c.d).sqrt();
    let apart = dist.simd_gt(zero);
    // d / |d| component by component, as the scalar path (not d · (1/|d|): a resting
    // EPSD bed is sensitive to that rounding, tests/stability_rest.rs)
    let n = V3x4 {
        x: c.d.x / dist,
        y: c.d.y / dist,
        z: c.d.z / dist,
    };
    let r_star = c.ri * c.rj / (c.ri + c.rj);
    let fnorm = match normal_force {
        RollingNormalForce::Total => c.normal_force,
        RollingNormalForce::Elastic => (c.kn * (c.ri + c.rj - dist)).max(zero),
    };
    let side = |im: f64x4, ii: f64x4, r: f64x4| {
        let valid = ii.simd_gt(zero) & im.simd_gt(zero);
        valid.select(one / ii + r * r / im, inf)
    };
    let side_i = side(c.inv_mass[0], c.inv_inertia[0], c.ri);
    let side_j = side(c.inv_mass[1], c.inv_inertia[1], c.rj);
    let inv = one / side_i + one / side_j;
    let rolling_inertia = inv.simd_gt(zero).select(one / inv, inf);
    let limit = r_star * (c.mu_r * fnorm + c.muc_r * c.cohesion);
    let rel = c.wi.sub(c.wj);
    let w = if include_twist {
        rel
    } else {
        rel.sub(n.scaled(rel.dot(n)))
    };
    let kr = f64x4::splat(e.stiffness_factor) * c.kn * c.mu_r * c.mu_r * r_star * r_star;
    let cr = if e.damping_ratio > 0.0 {
        let finite = rolling_inertia.simd_lt(inf);
        let cr = f64x4::splat(e.damping_ratio) * f64x4::splat(2.0) * (rolling_inertia * kr).sqrt();
        finite.select(cr, zero)
    } else {
        zero
    };
    let rotated = if include_twist {
        let along = c.spring.dot(n);
        rotate_into_plane(c.spring.sub(n.scaled(along)), n).add(n.scaled(along))
    } else {
        rotate_into_plane(c.spring, n)
    };
    let trial = rotated.sub(w.scaled(kr * f64x4::splat(dt)));
    let m2 = trial.dot(trial);
    let at_limit = m2.simd_gt(limit * limit);
    let scale_back = m2.simd_gt(zero) & limit.simd_gt(zero);
    let on_limit = V3x4::select(
        scale_back,
        trial.scaled_after(limit / m2.sqrt()),
        V3x4::splat(zero),
    );
    let spring = V3x4::select(at_limit, on_limit, trial);
    let couple = V3x4::select(at_limit, on_limit, trial.sub(w.scaled(cr)));
    EpsdLaneResults {
        couple: V3x4::select(apart, couple, V3x4::splat(zero)),
        spring: V3x4::select(apart, spring, c.spring),
    }
}

/// [`super::lsd::rotate_spring_into_plane`] on four springs.
#[inline]
fn rotate_into_plane(spring: V3x4, n: V3x4) -> V3x4 {
    let zero = f64x4::ZERO;
    let len2 = spring.dot(spring);
    let sn = spring.dot(n);
    let projected = spring.sub(n.scaled(sn));
    let plen2 = projected.dot(projected);
    let keep_length = (sn * sn).simd_gt(f64x4::splat(1e-12) * len2);
    let rescaled = V3x4::select(
        plen2.simd_eq(zero),
        V3x4::splat(zero),
        projected.scaled_after((len2 / plen2).sqrt()),
    );
    let rotated = V3x4::select(keep_length, rescaled, projected);
    V3x4::select(len2.simd_eq(zero), spring, rotated)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::epsd::{
        driving_spin, epsd_couple, reduced_rolling_inertia, rolling_damping, rolling_stiffness,
        side_rolling_inertia, EpsdLaw,
    };
    use crate::contact::lanes::LANES;
    use crate::contact::rolling::reduced_radius;
    use crate::Vec3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// One pair's inputs in scalar form.
    #[derive(Clone, Copy, Debug)]
    struct Pair {
        d: Vec3,
        wi: Vec3,
        wj: Vec3,
        ri: f64,
        rj: f64,
        inv_mass: [f64; 2],
        inv_inertia: [f64; 2],
        kn: f64,
        mu_r: f64,
        normal_force: f64,
        cohesion: f64,
        spring: Vec3,
    }

    /// The scalar path of `touching_pair_couple` for the EPSD model.
    fn scalar(
        p: &Pair,
        e: &EpsdParams,
        nf: RollingNormalForce,
        twist: bool,
        dt: f64,
    ) -> (Vec3, Vec3) {
        let dist = p.d.length();
        if dist == 0.0 {
            return (Vec3::ZERO, p.spring);
        }
        let r_star = reduced_radius(p.ri, p.rj);
        let fnorm = match nf {
            RollingNormalForce::Total => p.normal_force,
            RollingNormalForce::Elastic => (p.kn * (p.ri + p.rj - dist)).max(0.0),
        };
        let n = p.d / dist;
        let side_i = side_rolling_inertia(p.inv_mass[0], p.inv_inertia[0], p.ri);
        let side_j = side_rolling_inertia(p.inv_mass[1], p.inv_inertia[1], p.rj);
        let limit = r_star * (p.mu_r * fnorm + 0.1 * p.cohesion);
        let w = driving_spin(p.wi - p.wj, n, twist);
        let kr = rolling_stiffness(e.stiffness_factor, p.kn, p.mu_r, r_star);
        let law = EpsdLaw {
            kr,
            cr: rolling_damping(e.damping_ratio, reduced_rolling_inertia(side_i, side_j), kr),
            limit,
        };
        let mut s = p.spring;
        let c = epsd_couple(&mut s, n, w, &law, twist, dt);
        (c, s)
    }

    fn random_vec(rng: &mut ChaCha8Rng, scale: f64) -> Vec3 {
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * scale
    }

    /// A touching pair; `case` picks the corner cases the scalar branches take.
    fn random_pair(rng: &mut ChaCha8Rng, case: usize) -> Pair {
        let (ri, rj): (f64, f64) = (
            rng.random_range(0.7e-3..0.9e-3),
            rng.random_range(0.7e-3..0.9e-3),
        );
        let dir = random_vec(rng, 1.0).normalize_or(Vec3::X);
        let (mi, mj) = (2500.0 * 4.19 * ri.powi(3), 2500.0 * 4.19 * rj.powi(3));
        let kn = 1e5;
        let mu_r = 0.2;
        let limit_scale = mu_r * 0.5 * ri * 0.05;
        Pair {
            d: if case == 0 {
                Vec3::ZERO
            } else {
                dir * (ri + rj) * rng.random_range(0.9..0.9999)
            },
            wi: random_vec(rng, if case == 1 { 0.0 } else { 20.0 }),
            wj: random_vec(rng, 20.0),
            ri,
            rj,
            inv_mass: [1.0 / mi, 1.0 / mj],
            // case 2: i does not spin (infinite rolling inertia on its side)
            inv_inertia: [
                if case == 2 {
                    0.0
                } else {
                    1.0 / (0.4 * mi * ri * ri)
                },
                1.0 / (0.4 * mj * rj * rj),
            ],
            kn,
            mu_r,
            normal_force: if case == 3 {
                0.0
            } else {
                rng.random_range(0.0..0.1)
            },
            cohesion: if case % 2 == 0 {
                0.0
            } else {
                rng.random_range(0.0..0.01)
            },
            spring: match case {
                4 => Vec3::ZERO,
                5 => dir * 1e-9, // along n: projects to zero
                6 => dir.any_orthonormal_vector() * 1e-7, // in the plane: no rescale
                7 => random_vec(rng, 10.0 * limit_scale), // beyond the limit
                _ => random_vec(rng, limit_scale),
            },
        }
    }

    fn lanes_of(p: &[Pair; LANES]) -> EpsdPairLanes {
        let v = |f: &dyn Fn(&Pair) -> Vec3| V3x4::from_vecs(std::array::from_fn(|l| f(&p[l])));
        let s = |f: &dyn Fn(&Pair) -> f64| f64x4::from_array(std::array::from_fn(|l| f(&p[l])));
        EpsdPairLanes {
            d: v(&|p| p.d),
            wi: v(&|p| p.wi),
            wj: v(&|p| p.wj),
            ri: s(&|p| p.ri),
            rj: s(&|p| p.rj),
            inv_mass: [s(&|p| p.inv_mass[0]), s(&|p| p.inv_mass[1])],
            inv_inertia: [s(&|p| p.inv_inertia[0]), s(&|p| p.inv_inertia[1])],
            kn: s(&|p| p.kn),
            mu_r: s(&|p| p.mu_r),
            muc_r: s(&|_| 0.1),
            cohesion: s(&|p| p.cohesion),
            normal_force: s(&|p| p.normal_force),
            spring: v(&|p| p.spring),
        }
    }

    #[test]
    fn four_lanes_equal_the_scalar_epsd_couple_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut at_limit = 0;
        for round in 0..4000 {
            let pairs: [Pair; LANES] =
                std::array::from_fn(|l| random_pair(&mut rng, (round * LANES + l) % 12));
            for (e, nf, twist, dt) in [
                (
                    EpsdParams::default(),
                    RollingNormalForce::Total,
                    false,
                    2e-6,
                ),
                (
                    EpsdParams {
                        stiffness_factor: 3.0,
                        damping_ratio: 0.0,
                    },
                    RollingNormalForce::Elastic,
                    true,
                    1e-6,
                ),
                (EpsdParams::default(), RollingNormalForce::Total, true, 0.0),
            ] {
                let out = epsd_pair_lanes(&lanes_of(&pairs), &e, nf, twist, dt);
                let (couple, spring) = (out.couple.to_vecs(), out.spring.to_vecs());
                for l in 0..LANES {
                    let (c, s) = scalar(&pairs[l], &e, nf, twist, dt);
                    let bits = |v: Vec3| v.to_array().map(f64::to_bits);
                    assert_eq!(bits(couple[l]), bits(c), "couple, lane {l}: {:?}", pairs[l]);
                    assert_eq!(bits(spring[l]), bits(s), "spring, lane {l}: {:?}", pairs[l]);
                    at_limit += usize::from(s.length() > 0.0 && c == s);
                }
            }
        }
        assert!(
            at_limit > 1000,
            "the limit branch must be exercised ({at_limit})"
        );
    }
}
