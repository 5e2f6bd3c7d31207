//! What the rolling couples of four touching pairs share, for the four-lane forms of the
//! constant-torque ([`super::ct_lanes`]) and EPSD ([`super::epsd_lanes`]) laws: the
//! pairs' inputs and their contact frame (normal, driving spin, limit). Each lane does the
//! operations of the scalar path (the rolling pass's per-contact law, written out pair by
//! pair in the tests of both modules) in the same order without fused multiply–adds, so
//! the results are bit for bit the scalar ones.

use super::lanes::V3x4;
use crate::resources::RollingNormalForce;
use wide::f64x4;

/// Inputs of the rolling couples of four touching pairs (both models).
#[derive(Clone, Copy, Debug)]
pub struct RollingPairLanes {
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

/// The contact frame of four pairs.
#[derive(Clone, Copy, Debug)]
pub struct RollingFrame {
    /// Lanes whose centres do not coincide (the others get no couple).
    pub apart: f64x4,
    /// Unit normal i → j, `d / |d|` component by component (not `d · (1/|d|)`: a
    /// resting EPSD bed is sensitive to that rounding, tests/stability_rest.rs).
    pub n: V3x4,
    /// Reduced radius R*, m.
    pub r_star: f64x4,
    /// The limit `R* (μr |Fn| + μr,c |Fc|)`, N·m.
    pub limit: f64x4,
    /// The relative spin that drives the couple (without its twist unless included).
    pub w: V3x4,
}

/// The contact frame of four pairs; `normal_force` picks the limit's force.
#[inline]
pub fn rolling_frame(
    c: &RollingPairLanes,
    normal_force: RollingNormalForce,
    include_twist: bool,
) -> RollingFrame {
    let zero = f64x4::ZERO;
    let dist = c.d.dot(c.d).sqrt();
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
    let w = if include_twist {
        rel
    } else {
        rel.sub(n.scaled(rel.dot(n)))
    };
    RollingFrame {
        apart: dist.simd_gt(zero),
        n,
        r_star,
        limit: r_star * (c.mu_r * fnorm + c.muc_r * c.cohesion),
        w,
    }
}

/// Random pairs for the bit-for-bit tests of the rolling lanes.
#[cfg(test)]
pub(crate) mod test_support {
    use super::*;
    use crate::contact::lanes::LANES;
    use crate::Vec3;
    use rand::Rng;
    use rand_chacha::ChaCha8Rng;

    /// The normal stiffness and cohesive rolling coefficient of every test pair.
    pub const KN: f64 = 1e5;
    /// See [`KN`].
    pub const MUC_R: f64 = 0.1;

    /// One pair's shared inputs in scalar form.
    #[derive(Clone, Copy, Debug)]
    pub struct Pair {
        pub d: Vec3,
        pub wi: Vec3,
        pub wj: Vec3,
        pub ri: f64,
        pub rj: f64,
        pub inv_mass: [f64; 2],
        pub inv_inertia: [f64; 2],
        pub mu_r: f64,
        pub normal_force: f64,
        pub cohesion: f64,
    }

    /// A vector with components uniform in ±`scale`.
    pub fn random_vec(rng: &mut ChaCha8Rng, scale: f64) -> Vec3 {
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * scale
    }

    /// A touching pair of thesis spheres; `case` picks the corner cases: 0 coincident
    /// centres, 1 no relative spin, 2 a tiny relative spin, 3 i does not spin, 4 μr = 0,
    /// 5 no normal force; odd cases carry a cohesive pull.
    pub fn random_pair(rng: &mut ChaCha8Rng, case: usize) -> Pair {
        let (ri, rj): (f64, f64) = (
            rng.random_range(0.7e-3..0.9e-3),
            rng.random_range(0.7e-3..0.9e-3),
        );
        let dir = random_vec(rng, 1.0).normalize_or(Vec3::X);
        let (mi, mj) = (2500.0 * 4.19 * ri.powi(3), 2500.0 * 4.19 * rj.powi(3));
        let wi = random_vec(rng, 20.0);
        Pair {
            d: if case == 0 {
                Vec3::ZERO
            } else {
                dir * (ri + rj) * rng.random_range(0.9..0.9999)
            },
            wi,
            wj: match case {
                1 => wi,
                2 => wi + random_vec(rng, 1e-6),
                _ => random_vec(rng, 20.0),
            },
            ri,
            rj,
            inv_mass: [1.0 / mi, 1.0 / mj],
            inv_inertia: [
                if case == 3 {
                    0.0
                } else {
                    1.0 / (0.4 * mi * ri * ri)
                },
                1.0 / (0.4 * mj * rj * rj),
            ],
            mu_r: if case == 4 { 0.0 } else { 0.2 },
            normal_force: if case == 5 {
                0.0
            } else {
                rng.random_range(0.0..0.1)
            },
            cohesion: if case.is_multiple_of(2) {
                0.0
            } else {
                rng.random_range(0.0..0.01)
            },
        }
    }

    /// Four lanes from a field of each pair.
    pub fn vec4(p: &[Pair; LANES], f: impl Fn(&Pair) -> Vec3) -> V3x4 {
        V3x4::from_vecs(std::array::from_fn(|l| f(&p[l])))
    }

    /// Four lanes from a number of each pair.
    pub fn num4(p: &[Pair; LANES], f: impl Fn(&Pair) -> f64) -> f64x4 {
        f64x4::from_array(std::array::from_fn(|l| f(&p[l])))
    }

    /// The shared lanes of four pairs.
    pub fn lanes_of(p: &[Pair; LANES]) -> RollingPairLanes {
        RollingPairLanes {
            d: vec4(p, |p| p.d),
            wi: vec4(p, |p| p.wi),
            wj: vec4(p, |p| p.wj),
            ri: num4(p, |p| p.ri),
            rj: num4(p, |p| p.rj),
            inv_inertia: [num4(p, |p| p.inv_inertia[0]), num4(p, |p| p.inv_inertia[1])],
            kn: num4(p, |_| KN),
            mu_r: num4(p, |p| p.mu_r),
            muc_r: num4(p, |_| MUC_R),
            cohesion: num4(p, |p| p.cohesion),
            normal_force: num4(p, |p| p.normal_force),
        }
    }

    /// The scalar limit force of a pair, `|Fn|` or `kn δ` (≥ 0).
    pub fn fnorm(p: &Pair, nf: RollingNormalForce) -> f64 {
        match nf {
            RollingNormalForce::Total => p.normal_force,
            RollingNormalForce::Elastic => (KN * (p.ri + p.rj - p.d.length())).max(0.0),
        }
    }
}
