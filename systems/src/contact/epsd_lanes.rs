//! The EPSD rolling law of [`super::epsd`] on four touching pairs at once, for the pair
//! pass (after the LSD lanes of the same four, whose |Fn| it takes) and the rolling pass;
//! bit for bit the scalar path (see [`super::rolling_lanes`]; tested below).

use super::lanes::V3x4;
use super::rolling_lanes::{rolling_frame, RollingPairLanes};
use crate::resources::{EpsdParams, RollingNormalForce};
use wide::f64x4;

/// The rolling couples of four pairs.
#[derive(Clone, Copy, Debug)]
pub struct EpsdLaneResults {
    /// Couple on i, N·m (zero where the centres coincide).
    pub couple: V3x4,
    /// The rolling spring after the step (unchanged where the centres coincide).
    pub spring: V3x4,
}

/// The EPSD couples of four touching pairs with inverse masses `inv_mass` (of i and j)
/// and stored rolling springs `spring`; `dt` advances the springs (0 while priming).
pub fn epsd_pair_lanes(
    c: &RollingPairLanes,
    (inv_mass, spring): ([f64x4; 2], V3x4),
    e: &EpsdParams,
    normal_force: RollingNormalForce,
    include_twist: bool,
    dt: f64,
) -> EpsdLaneResults {
    let (zero, one, inf) = (f64x4::ZERO, f64x4::ONE, f64x4::splat(f64::INFINITY));
    let f = rolling_frame(c, normal_force, include_twist);
    let side = |im: f64x4, ii: f64x4, r: f64x4| {
        let valid = ii.simd_gt(zero) & im.simd_gt(zero);
        valid.select(one / ii + r * r / im, inf)
    };
    let side_i = side(inv_mass[0], c.inv_inertia[0], c.ri);
    let side_j = side(inv_mass[1], c.inv_inertia[1], c.rj);
    let inv = one / side_i + one / side_j;
    let rolling_inertia = inv.simd_gt(zero).select(one / inv, inf);
    let kr = f64x4::splat(e.stiffness_factor) * c.kn * c.mu_r * c.mu_r * f.r_star * f.r_star;
    let cr = if e.damping_ratio > 0.0 {
        let finite = rolling_inertia.simd_lt(inf);
        let cr = f64x4::splat(e.damping_ratio) * f64x4::splat(2.0) * (rolling_inertia * kr).sqrt();
        finite.select(cr, zero)
    } else {
        zero
    };
    let n = f.n;
    let rotated = if include_twist {
        let along = spring.dot(n);
        rotate_into_plane(spring.sub(n.scaled(along)), n).add(n.scaled(along))
    } else {
        rotate_into_plane(spring, n)
    };
    let trial = rotated.sub(f.w.scaled(kr * f64x4::splat(dt)));
    let m2 = trial.dot(trial);
    let at_limit = m2.simd_gt(f.limit * f.limit);
    let scale_back = m2.simd_gt(zero) & f.limit.simd_gt(zero);
    let on_limit = V3x4::select(
        scale_back,
        trial.scaled_after(f.limit / m2.sqrt()),
        V3x4::splat(zero),
    );
    let new_spring = V3x4::select(at_limit, on_limit, trial);
    let couple = V3x4::select(at_limit, on_limit, trial.sub(f.w.scaled(cr)));
    EpsdLaneResults {
        couple: V3x4::select(f.apart, couple, V3x4::splat(zero)),
        spring: V3x4::select(f.apart, new_spring, spring),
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
    use crate::contact::rolling_lanes::test_support::*;
    use crate::Vec3;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The scalar path of a touching pair's couple for the EPSD model.
    fn scalar(
        p: &Pair,
        spring: Vec3,
        e: &EpsdParams,
        nf: RollingNormalForce,
        twist: bool,
        dt: f64,
    ) -> (Vec3, Vec3) {
        let dist = p.d.length();
        if dist == 0.0 {
            return (Vec3::ZERO, spring);
        }
        let r_star = reduced_radius(p.ri, p.rj);
        let n = p.d / dist;
        let side_i = side_rolling_inertia(p.inv_mass[0], p.inv_inertia[0], p.ri);
        let side_j = side_rolling_inertia(p.inv_mass[1], p.inv_inertia[1], p.rj);
        let limit = r_star * (p.mu_r * fnorm(p, nf) + MUC_R * p.cohesion);
        let w = driving_spin(p.wi - p.wj, n, twist);
        let kr = rolling_stiffness(e.stiffness_factor, KN, p.mu_r, r_star);
        let law = EpsdLaw {
            kr,
            cr: rolling_damping(e.damping_ratio, reduced_rolling_inertia(side_i, side_j), kr),
            limit,
        };
        let mut s = spring;
        let c = epsd_couple(&mut s, n, w, &law, twist, dt);
        (c, s)
    }

    /// A stored spring for `p`; `case` picks zero, along n, in the plane, beyond the limit.
    fn random_spring(rng: &mut ChaCha8Rng, p: &Pair, case: usize) -> Vec3 {
        let dir = p.d.normalize_or(Vec3::X);
        let limit_scale = 0.2 * 0.5 * p.ri * 0.05;
        match case {
            0 => Vec3::ZERO,
            1 => dir * 1e-9,                          // along n: projects to zero
            2 => dir.any_orthonormal_vector() * 1e-7, // in the plane: no rescale
            3 => random_vec(rng, 10.0 * limit_scale), // beyond the limit
            _ => random_vec(rng, limit_scale),
        }
    }

    #[test]
    fn four_lanes_equal_the_scalar_epsd_couple_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut at_limit = 0;
        for round in 0..4000 {
            let pairs: [Pair; LANES] =
                std::array::from_fn(|l| random_pair(&mut rng, (round * LANES + l) % 12));
            let springs: [Vec3; LANES] =
                std::array::from_fn(|l| random_spring(&mut rng, &pairs[l], (round + l) % 7));
            let inv_mass = [
                num4(&pairs, |p| p.inv_mass[0]),
                num4(&pairs, |p| p.inv_mass[1]),
            ];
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
                let out = epsd_pair_lanes(
                    &lanes_of(&pairs),
                    (inv_mass, V3x4::from_vecs(springs)),
                    &e,
                    nf,
                    twist,
                    dt,
                );
                let (couple, spring) = (out.couple.to_vecs(), out.spring.to_vecs());
                for l in 0..LANES {
                    let (c, s) = scalar(&pairs[l], springs[l], &e, nf, twist, dt);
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
