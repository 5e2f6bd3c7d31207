//! The constant-torque rolling couple ([`super::rolling::rolling_couple`], its cap shared
//! among the touching contacts of both particles) on four touching pairs at once, for the
//! rolling pass.
//!
//! As in [`super::lanes`], every lane does the floating-point operations of the scalar
//! path ([`super::rolling_pass::touching_pair_couple`] with the constant-torque model) in
//! the same order without fused multiply–adds, and branches become selects, so the
//! couples are bit for bit the scalar ones (tested below).

use super::lanes::V3x4;
use crate::resources::RollingNormalForce;
use wide::f64x4;

/// Inputs of the constant-torque couples of four touching pairs.
#[derive(Clone, Copy, Debug)]
pub struct CtPairLanes {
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
    /// Touching contacts of i and of j (at least 1).
    pub count: [f64x4; 2],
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
}

/// The constant-torque couples on i of four touching pairs (zero where the centres
/// coincide, where the pair does not spin relative to each other, or for `dt` 0).
pub fn ct_pair_lanes(
    c: &CtPairLanes,
    normal_force: RollingNormalForce,
    include_twist: bool,
    dt: f64,
) -> V3x4 {
    let zero = f64x4::ZERO;
    if dt <= 0.0 {
        return V3x4::splat(zero);
    }
    let dist = c.d.dot(c.d).sqrt();
    let apart = dist.simd_gt(zero);
    let r_star = c.ri * c.rj / (c.ri + c.rj);
    let fnorm = match normal_force {
        RollingNormalForce::Total => c.normal_force,
        RollingNormalForce::Elastic => (c.kn * (c.ri + c.rj - dist)).max(zero),
    };
    let n = V3x4 {
        x: c.d.x / dist,
        y: c.d.y / dist,
        z: c.d.z / dist,
    };
    let rel = c.wi.sub(c.wj);
    let limit = r_star * (c.mu_r * fnorm + c.muc_r * c.cohesion);
    let shared = c.count[0] * c.inv_inertia[0] + c.count[1] * c.inv_inertia[1];
    let w = if include_twist {
        rel
    } else {
        rel.sub(n.scaled(rel.dot(n)))
    };
    let w2 = w.dot(w);
    let length = w2.sqrt();
    let stop = length / (f64x4::splat(dt) * shared);
    let magnitude = -(limit.min(stop));
    let couple = V3x4 {
        x: magnitude * (w.x / length),
        y: magnitude * (w.y / length),
        z: magnitude * (w.z / length),
    };
    let acts = apart & w2.simd_gt(zero) & limit.simd_gt(zero);
    V3x4::select(acts, couple, V3x4::splat(zero))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::epsd::driving_spin;
    use crate::contact::lanes::LANES;
    use crate::contact::rolling::{reduced_radius, rolling_couple};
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
        count: [f64; 2],
        inv_inertia: [f64; 2],
        mu_r: f64,
        normal_force: f64,
        cohesion: f64,
    }

    const KN: f64 = 1e5;
    const MUC_R: f64 = 0.1;

    /// The scalar path of `touching_pair_couple` for constant torque.
    fn scalar(p: &Pair, nf: RollingNormalForce, twist: bool, dt: f64) -> Vec3 {
        let dist = p.d.length();
        if dist == 0.0 {
            return Vec3::ZERO;
        }
        let r_star = reduced_radius(p.ri, p.rj);
        let fnorm = match nf {
            RollingNormalForce::Total => p.normal_force,
            RollingNormalForce::Elastic => (KN * (p.ri + p.rj - dist)).max(0.0),
        };
        let n = p.d / dist;
        let limit = r_star * (p.mu_r * fnorm + MUC_R * p.cohesion);
        let shared = p.count[0] * p.inv_inertia[0] + p.count[1] * p.inv_inertia[1];
        rolling_couple(limit, driving_spin(p.wi - p.wj, n, twist), shared, dt)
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
        let inertia = |r: f64| 0.4 * 2500.0 * 4.19 * r.powi(5);
        let wi = random_vec(rng, 20.0);
        Pair {
            d: if case == 0 {
                Vec3::ZERO
            } else {
                dir * (ri + rj) * rng.random_range(0.9..0.9999)
            },
            // case 1: no relative spin; case 2: tiny spins, stopped by the cap
            wi,
            wj: match case {
                1 => wi,
                2 => wi + random_vec(rng, 1e-6),
                _ => random_vec(rng, 20.0),
            },
            ri,
            rj,
            count: [
                f64::from(rng.random_range(1u32..8)),
                f64::from(rng.random_range(1u32..8)),
            ],
            // case 3: i does not spin
            inv_inertia: [
                if case == 3 { 0.0 } else { 1.0 / inertia(ri) },
                1.0 / inertia(rj),
            ],
            mu_r: if case == 4 { 0.0 } else { 0.2 },
            normal_force: if case == 5 {
                0.0
            } else {
                rng.random_range(0.0..0.1)
            },
            cohesion: if case % 2 == 0 {
                0.0
            } else {
                rng.random_range(0.0..0.01)
            },
        }
    }

    fn lanes_of(p: &[Pair; LANES]) -> CtPairLanes {
        let v = |f: &dyn Fn(&Pair) -> Vec3| V3x4::from_vecs(std::array::from_fn(|l| f(&p[l])));
        let s = |f: &dyn Fn(&Pair) -> f64| f64x4::from_array(std::array::from_fn(|l| f(&p[l])));
        CtPairLanes {
            d: v(&|p| p.d),
            wi: v(&|p| p.wi),
            wj: v(&|p| p.wj),
            ri: s(&|p| p.ri),
            rj: s(&|p| p.rj),
            count: [s(&|p| p.count[0]), s(&|p| p.count[1])],
            inv_inertia: [s(&|p| p.inv_inertia[0]), s(&|p| p.inv_inertia[1])],
            kn: s(&|_| KN),
            mu_r: s(&|p| p.mu_r),
            muc_r: s(&|_| MUC_R),
            cohesion: s(&|p| p.cohesion),
            normal_force: s(&|p| p.normal_force),
        }
    }

    #[test]
    fn four_lanes_equal_the_scalar_constant_torque_couple_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut capped, mut full) = (0, 0);
        for round in 0..4000 {
            let pairs: [Pair; LANES] =
                std::array::from_fn(|l| random_pair(&mut rng, (round * LANES + l) % 10));
            for (nf, twist, dt) in [
                (RollingNormalForce::Total, false, 2e-6),
                (RollingNormalForce::Elastic, true, 1e-6),
                (RollingNormalForce::Total, false, 0.0),
            ] {
                let couple = ct_pair_lanes(&lanes_of(&pairs), nf, twist, dt).to_vecs();
                for l in 0..LANES {
                    let c = scalar(&pairs[l], nf, twist, dt);
                    let bits = |v: Vec3| v.to_array().map(f64::to_bits);
                    assert_eq!(bits(couple[l]), bits(c), "lane {l}: {:?}", pairs[l]);
                    let p = &pairs[l];
                    let limit = reduced_radius(p.ri, p.rj) * (p.mu_r * p.normal_force);
                    if c != Vec3::ZERO && nf == RollingNormalForce::Total {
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
            capped > 100 && full > 1000,
            "both branches: {capped} capped, {full} full"
        );
    }
}
