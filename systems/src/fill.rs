//! Placing particles before a fill: non-overlapping spheres on a jittered lattice in a
//! box or cylinder region, radii from a size distribution, reproducible from a seed.

use crate::Vec3;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Where particles are created.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum FillRegion {
    /// Axis-aligned box.
    Box {
        /// Lower corner, m.
        min: Vec3,
        /// Upper corner, m.
        max: Vec3,
    },
    /// Vertical cylinder (axis +z) from `base` up `height`.
    Cylinder {
        /// Centre of the bottom circle, m.
        base: Vec3,
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
    },
}

/// Particle size distribution (by number).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RadiusDistribution {
    /// Every particle has this radius, m.
    Constant(f64),
    /// Radius uniform in [min, max], m.
    Uniform {
        /// Smallest radius, m.
        min: f64,
        /// Largest radius, m.
        max: f64,
    },
}

impl RadiusDistribution {
    /// Largest radius, m.
    pub fn max(&self) -> f64 {
        match *self {
            RadiusDistribution::Constant(r) => r,
            RadiusDistribution::Uniform { max, .. } => max,
        }
    }

    /// Smallest radius, m.
    pub fn min(&self) -> f64 {
        match *self {
            RadiusDistribution::Constant(r) => r,
            RadiusDistribution::Uniform { min, .. } => min,
        }
    }

    /// Mean of r³ (for volume and mass estimates), m³.
    pub fn mean_cube(&self) -> f64 {
        match *self {
            RadiusDistribution::Constant(r) => r * r * r,
            RadiusDistribution::Uniform { min, max } if max > min => {
                (max.powi(4) - min.powi(4)) / (4.0 * (max - min))
            }
            RadiusDistribution::Uniform { min, .. } => min * min * min,
        }
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match *self {
            RadiusDistribution::Constant(r) => r,
            RadiusDistribution::Uniform { min, max } if max > min => rng.random_range(min..=max),
            RadiusDistribution::Uniform { min, .. } => min,
        }
    }
}

impl FillRegion {
    /// The axis-aligned box around the region: (lower corner, upper corner), m.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            FillRegion::Box { min, max } => (min, max),
            FillRegion::Cylinder {
                base,
                radius,
                height,
            } => (
                base - Vec3::new(radius, radius, 0.0),
                base + Vec3::new(radius, radius, height),
            ),
        }
    }
}

/// Why a placement failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FillError {
    /// The region cannot hold the requested count.
    #[error(
        "the fill region holds at most {capacity} particles of radius up to {rmax:.3e} m on the placement \
         lattice, but {requested} were requested: make the region taller (about {needed_height:.3e} m of height \
         would do) or reduce the count"
    )]
    RegionTooSmall {
        /// Lattice sites available.
        capacity: usize,
        /// Particles asked for.
        requested: usize,
        /// Largest radius.
        rmax: f64,
        /// Height estimate that would fit them, m.
        needed_height: f64,
    },
    /// Bad distribution or region numbers.
    #[error("{0}")]
    Invalid(String),
}

/// Places `count` non-overlapping spheres in `region`, lowest layers first, each
/// jittered inside its own lattice cell (so no two overlap and none crosses the region
/// boundary). Returns (centre, radius) pairs.
pub fn place(
    region: &FillRegion,
    count: usize,
    dist: &RadiusDistribution,
    seed: u64,
) -> Result<Vec<(Vec3, f64)>, FillError> {
    place_avoiding(region, count, dist, seed, |_, _| false)
}

/// As [`place`], skipping lattice sites where `blocked(centre, radius)`: a sphere of that
/// radius around the site (which contains any particle jittered in the site's cell)
/// would touch a tool already in the vessel, such as a blade.
pub fn place_avoiding(
    region: &FillRegion,
    count: usize,
    dist: &RadiusDistribution,
    seed: u64,
    blocked: impl Fn(Vec3, f64) -> bool,
) -> Result<Vec<(Vec3, f64)>, FillError> {
    let (rmin, rmax) = (dist.min(), dist.max());
    if !(rmin.is_finite() && rmin > 0.0 && rmax >= rmin) {
        return Err(FillError::Invalid(format!(
            "radius distribution must have 0 < min ≤ max, got min = {rmin:e}, max = {rmax:e}"
        )));
    }
    let a = 2.0 * rmax * (1.0 + 1e-6);
    let (lo, hi) = region.bounds();
    let inside = |c: Vec3| match *region {
        FillRegion::Box { min, max } => {
            (c - min).cmpge(Vec3::splat(0.5 * a)).all()
                && (max - c).cmpge(Vec3::splat(0.5 * a)).all()
        }
        FillRegion::Cylinder {
            base,
            radius,
            height,
        } => {
            let d = c - base;
            Vec3::new(d.x, d.y, 0.0).length() + 0.5 * a * std::f64::consts::SQRT_2 <= radius
                && d.z >= 0.5 * a
                && d.z <= height - 0.5 * a
        }
    };
    let n = ((hi - lo) / a).floor();
    if !(n.x >= 1.0 && n.y >= 1.0 && n.z >= 1.0) || n.x * n.y * n.z > 1e8 {
        return Err(FillError::Invalid(format!(
            "fill region {:?} is smaller than one particle diameter in some direction, or absurdly large",
            region
        )));
    }
    let (nx, ny, nz) = (n.x as usize, n.y as usize, n.z as usize);
    let offset = lo + 0.5 * ((hi - lo) - n * a) + Vec3::splat(0.5 * a);
    let mut layers: Vec<Vec<Vec3>> = Vec::with_capacity(nz);
    for k in 0..nz {
        let mut layer = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let c = offset + Vec3::new(i as f64, j as f64, k as f64) * a;
                if inside(c) && !blocked(c, 0.5 * a * 3f64.sqrt()) {
                    layer.push(c);
                }
            }
        }
        layers.push(layer);
    }
    let capacity: usize = layers.iter().map(Vec::len).sum();
    if capacity < count {
        let per_layer = layers.iter().map(Vec::len).max().unwrap_or(0).max(1);
        return Err(FillError::RegionTooSmall {
            capacity,
            requested: count,
            rmax,
            needed_height: (count.div_ceil(per_layer) as f64 + 1.0) * a,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    for mut layer in layers {
        if out.len() == count {
            break;
        }
        layer.shuffle(&mut rng);
        for c in layer {
            if out.len() == count {
                break;
            }
            let r = dist.sample(&mut rng);
            let slack = (0.5 * a - r).max(0.0) * 0.999;
            let j = Vec3::new(
                rng.random_range(-1.0..=1.0),
                rng.random_range(-1.0..=1.0),
                rng.random_range(-1.0..=1.0),
            ) * slack;
            // keep the jitter inside the cylinder too
            let p = if inside(c + j) { c + j } else { c };
            out.push((p, r));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placed_spheres_do_not_overlap_and_stay_inside() {
        let region = FillRegion::Cylinder {
            base: Vec3::ZERO,
            radius: 0.0115,
            height: 0.05,
        };
        let dist = RadiusDistribution::Uniform {
            min: 0.7e-3,
            max: 0.9e-3,
        };
        let p = place(&region, 1500, &dist, 7).unwrap();
        assert_eq!(p.len(), 1500);
        for (i, (a, ra)) in p.iter().enumerate() {
            assert!(Vec3::new(a.x, a.y, 0.0).length() + ra <= 0.0115 + 1e-12);
            assert!(a.z - ra >= 0.0 && a.z + ra <= 0.05);
            for (b, rb) in &p[i + 1..] {
                assert!((*a - *b).length() >= ra + rb, "overlap");
            }
        }
        // the same seed gives the same bed
        assert_eq!(p, place(&region, 1500, &dist, 7).unwrap());
    }

    #[test]
    fn too_many_particles_is_a_clear_error() {
        let region = FillRegion::Box {
            min: Vec3::ZERO,
            max: Vec3::splat(0.01),
        };
        let e = place(&region, 10_000, &RadiusDistribution::Constant(1e-3), 1).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("10000 were requested") && msg.contains("taller"),
            "{msg}"
        );
    }
}
