//! The constant-torque rolling couple ([`super::rolling::rolling_couple`], its cap shared
//! among the touching contacts of both particles) on four touching pairs at once, for the
//! rolling pass; bit for bit the scalar path (see [`super::rolling_lanes`]; tested below).

use super::lanes::V3x4;
use super::rolling_lanes::{rolling_frame, RollingFrame, RollingPairLanes};
use crate::resources::RollingNormalForce;
use wide::f64x4;

/// The constant-torque couples on i of four touching pairs whose particles have `count`
/// touching contacts each (at least 1): zero where the centres coincide, where the pair
/// does not spin relative to each other, or for `dt` 0.
pub fn ct_pair_lanes(
    c: &RollingPairLanes,
    count: [f64x4; 2],
    normal_force: RollingNormalForce,
    include_twist: bool,
    dt: f64,
) -> V3x4 {
    let f = rolling_frame(c, normal_force, include_twist);
    ct_cap_lanes(f.w, ct_limit(&f), count, c.inv_inertia, dt)
}

/// The limit of a frame as [`ct_cap_lanes`] takes it: zero where the centres coincide
/// (no couple there), so that the frame's `apart` need not be kept beside it.
#[inline]
pub fn ct_limit(f: &RollingFrame) -> f64x4 {
    f.apart.select(f.limit, f64x4::ZERO)
}

/// The second half of [`ct_pair_lanes`], for a frame found before the counts were known
/// (the pair pass leaves the driving spin `w` and [`ct_limit`] of each touching pair; the
/// rolling pass caps them once every particle's touching contacts are counted): the
/// couples on i of four pairs whose particles have `count` touching contacts and inverse
/// moments of inertia `inv_inertia`; zero where the pair does not spin relative to each
/// other, where the limit is zero, or for `dt` 0.
#[inline]
pub fn ct_cap_lanes(
    w: V3x4,
    limit: f64x4,
    count: [f64x4; 2],
    inv_inertia: [f64x4; 2],
    dt: f64,
) -> V3x4 {
    let zero = f64x4::ZERO;
    if dt <= 0.0 {
        return V3x4::splat(zero);
    }
    let shared = count[0] * inv_inertia[0] + count[1] * inv_inertia[1];
    let w2 = w.dot(w);
    let length = w2.sqrt();
    let stop = length / (f64x4::splat(dt) * shared);
    let magnitude = -(limit.min(stop));
    let couple = V3x4 {
        x: magnitude * (w.x / length),
        y: magnitude * (w.y / length),
        z: magnitude * (w.z / length),
    };
    let acts = w2.simd_gt(zero) & limit.simd_gt(zero);
    V3x4::select(acts, couple, V3x4::splat(zero))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::epsd::driving_spin;
    use crate::contact::lanes::LANES;
    use crate::contact::rolling::{reduced_radius, rolling_couple};
    use crate::contact::rolling_lanes::test_support::*;
    use crate::Vec3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The scalar path of a touching pair's couple for constant torque.
    fn scalar(p: &Pair, count: [f64; 2], nf: RollingNormalForce, twist: bool, dt: f64) -> Vec3 {
        let dist = p.d.length();
        if dist == 0.0 {
            return Vec3::ZERO;
        }
        let r_star = reduced_radius(p.ri, p.rj);
        let n = p.d / dist;
        let limit = r_star * (p.mu_r * fnorm(p, nf) + MUC_R * p.cohesion);
        let shared = count[0] * p.inv_inertia[0] + count[1] * p.inv_inertia[1];
        rolling_couple(limit, driving_spin(p.wi - p.wj, n, twist), shared, dt)
    }

    #[test]
    fn four_lanes_equal_the_scalar_constant_torque_couple_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut capped, mut full) = (0, 0);
        for round in 0..4000 {
            let pairs: [Pair; LANES] =
                std::array::from_fn(|l| random_pair(&mut rng, (round * LANES + l) % 10));
            let counts: [[f64; 2]; LANES] = std::array::from_fn(|_| {
                [
                    f64::from(rng.random_range(1u32..8)),
                    f64::from(rng.random_range(1u32..8)),
                ]
            });
            let count = [0, 1].map(|s| f64x4::from_array(std::array::from_fn(|l| counts[l][s])));
            for (nf, twist, dt) in [
                (RollingNormalForce::Total, false, 2e-6),
                (RollingNormalForce::Elastic, true, 1e-6),
                (RollingNormalForce::Total, false, 0.0),
            ] {
                let couple = ct_pair_lanes(&lanes_of(&pairs), count, nf, twist, dt).to_vecs();
                for l in 0..LANES {
                    let c = scalar(&pairs[l], counts[l], nf, twist, dt);
                    let bits = |v: Vec3| v.to_array().map(f64::to_bits);
                    assert_eq!(bits(couple[l]), bits(c), "lane {l}: {:?}", pairs[l]);
                    let p = &pairs[l];
                    let limit = reduced_radius(p.ri, p.rj) * (p.mu_r * p.normal_force);
                    if c != Vec3::ZERO && nf == RollingNormalForce::Total && p.cohesion == 0.0 {
                        if c.length() < limit * (1.0 - 1e-12) {
                            capped += 1;
                        } else {
                            full += 1;
                        }
                    }
                }
            }
        }
        assert!(
            capped > 100 && full > 300,
            "both branches: {capped} capped, {full} full"
        );
    }
}
