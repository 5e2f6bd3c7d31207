//! Measuring a poured bed: a surface height that one protruding particle cannot move
//! (the mean over vertical columns of the highest particle top in each), the packing
//! fraction below that surface, and the residual motion of the particles. Pure
//! functions on (centre, radius) lists; heights along +z, SI units.

use crate::Vec3;
use std::collections::BTreeMap;

/// Column width of [`surface_height`] over the largest particle radius: 3 r_max, one
/// and a half of the largest diameters, so that nearly every column inside the bed
/// holds a particle of the top layer.
pub const COLUMN_WIDTH_OVER_RMAX: f64 = 3.0;

/// Area of a circular vessel cross-section of inner diameter `diameter`, m².
pub fn cross_section_area(diameter: f64) -> f64 {
    std::f64::consts::PI * 0.25 * diameter * diameter
}

/// Height of the highest particle top, m (None without particles): the old bed-top
/// measure, which one particle lying on the bed lifts by its diameter.
pub fn highest_top(particles: &[(Vec3, f64)]) -> Option<f64> {
    particles.iter().map(|(c, r)| c.z + r).reduce(f64::max)
}

/// Height of the lowest particle bottom, m (None without particles): where a bed
/// resting on its floor begins.
pub fn lowest_bottom(particles: &[(Vec3, f64)]) -> Option<f64> {
    particles.iter().map(|(c, r)| c.z - r).reduce(f64::min)
}

/// The bed surface, m: the horizontal plane is cut into square columns `width` wide
/// (aligned on x = y = 0), each particle belongs to the column holding its centre, and
/// the surface is the mean over the occupied columns of the highest particle top in
/// each. One particle on top of the bed raises one column out of many, so it moves the
/// surface by about a diameter over the number of columns. None without particles or
/// with a width that is not finite and positive.
pub fn surface_height(particles: &[(Vec3, f64)], width: f64) -> Option<f64> {
    if particles.is_empty() || !(width.is_finite() && width > 0.0) {
        return None;
    }
    // a BTreeMap: the mean is summed in the same order on every run
    let mut tops: BTreeMap<(i64, i64), f64> = BTreeMap::new();
    for (c, r) in particles {
        let key = ((c.x / width).floor() as i64, (c.y / width).floor() as i64);
        let top = tops.entry(key).or_insert(f64::NEG_INFINITY);
        *top = top.max(c.z + r);
    }
    Some(tops.values().sum::<f64>() / tops.len() as f64)
}

/// [`surface_height`] with the column width [`COLUMN_WIDTH_OVER_RMAX`] × the largest
/// radius of the particles, m.
pub fn bed_surface(particles: &[(Vec3, f64)]) -> Option<f64> {
    let rmax = particles.iter().map(|p| p.1).reduce(f64::max)?;
    surface_height(particles, COLUMN_WIDTH_OVER_RMAX * rmax)
}

/// Volume of a sphere of radius `r` centred at height `z` that lies below height `h`
/// (a spherical cap where the plane cuts it), m³.
pub fn volume_below(z: f64, r: f64, h: f64) -> f64 {
    let a = (h - (z - r)).clamp(0.0, 2.0 * r);
    std::f64::consts::PI * a * a * (3.0 * r - a) / 3.0
}

/// Packing fraction of the bed between the floor at height `floor` and the surface at
/// `surface`: the particle volume between them (spheres cut by the planes counted in
/// part) over `area` × (surface − floor). None when the layer or the area is empty.
pub fn packing_fraction(
    particles: &[(Vec3, f64)],
    area: f64,
    floor: f64,
    surface: f64,
) -> Option<f64> {
    let depth = surface - floor;
    if !(area > 0.0 && depth > 0.0 && depth.is_finite()) {
        return None;
    }
    let v: f64 = particles
        .iter()
        .map(|(c, r)| volume_below(c.z, *r, surface) - volume_below(c.z, *r, floor))
        .sum();
    Some(v / (area * depth))
}

/// Mean and largest particle speed, m/s ((0, 0) without particles).
pub fn speeds(velocities: impl IntoIterator<Item = Vec3>) -> (f64, f64) {
    let (mut n, mut sum, mut max) = (0usize, 0.0, 0.0f64);
    for v in velocities {
        let s = v.length();
        n += 1;
        sum += s;
        max = max.max(s);
    }
    (if n > 0 { sum / n as f64 } else { 0.0 }, max)
}

/// The figures of a bed at one moment, m and m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BedState {
    /// Robust surface height ([`bed_surface`]), m.
    pub surface: f64,
    /// Highest particle top ([`highest_top`]), m.
    pub top_max: f64,
    /// Packing fraction below the surface ([`packing_fraction`]).
    pub packing: f64,
    /// Mean particle speed, m/s.
    pub mean_speed: f64,
    /// Largest particle speed, m/s.
    pub max_speed: f64,
}

/// Measures a bed of (centre, radius, velocity) particles in a vessel of cross-section
/// `area` with its floor at `floor`; None without particles.
pub fn measure(particles: &[(Vec3, f64, Vec3)], area: f64, floor: f64) -> Option<BedState> {
    let spheres: Vec<(Vec3, f64)> = particles.iter().map(|p| (p.0, p.1)).collect();
    let surface = bed_surface(&spheres)?;
    let (mean_speed, max_speed) = speeds(particles.iter().map(|p| p.2));
    Some(BedState {
        surface,
        top_max: highest_top(&spheres)?,
        packing: packing_fraction(&spheres, area, floor, surface).unwrap_or(0.0),
        mean_speed,
        max_speed,
    })
}

#[cfg(test)]
#[path = "bed_tests.rs"]
mod tests;
