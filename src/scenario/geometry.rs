//! Geometry that cannot work, found before a run (issue 18): walls that the particles
//! can only meet outside the domain, a fill wider than the vessel it fills, a tool that
//! starts inside the bed it is lowered onto or travels below the floor, and a split above
//! the bed. Each problem names the field and the fix; `validate` reports them, so `check`
//! and `run` refuse the same scenarios with the same words.
//!
//! The bed's height is bounded from the fill's own particles (their total volume over the
//! vessel's cross-section): at least that of random close packing (0.64), at most that of
//! a packing of 0.3, looser than any poured powder here, cohesive ones included.

use super::schema::*;
use crate::scenario::MotionSpec;
use crate::testers::ft4::motion::HelixDirection;
use powdersim_systems::fill::FillRegion;
use powdersim_systems::walls::analytic::AnalyticShape;
use powdersim_systems::{Quat, Vec3};

/// Densest random packing of spheres: no poured bed is denser.
const DENSEST_PACKING: f64 = 0.64;
/// A packing looser than any poured bed of this code's materials.
const LOOSEST_PACKING: f64 = 0.3;

/// Slack for round-off in the comparisons, m.
const TOLERANCE: f64 = 1e-9;

/// Every geometry problem of `s`, as "field: problem (fix)"; `placed` is where its fill
/// puts its particles (None: no fill, or one its region cannot hold).
pub fn geometry_problems(s: &Scenario, placed: Option<&[(Vec3, f64)]>) -> Vec<String> {
    let mut out = Vec::new();
    for (i, w) in s.walls.iter().enumerate() {
        if let Some(p) = analytic_outside_domain(w, &s.domain) {
            out.push(format!("walls[{i}] ({}).shape: {p}", w.name));
        }
        if let Some(p) = below_floor(s, w) {
            out.push(format!("walls[{i}] ({}).motion: {p}", w.name));
        }
    }
    let ParticleSource::Fill(f) = &s.particles else {
        return out;
    };
    if !out.is_empty() {
        // a wall out of place: the bed's bounds below would follow from it, not add to it
        return out;
    }
    let Some(placed) = placed else {
        return out; // the capacity check reports it
    };
    let vessel = s
        .walls
        .iter()
        .enumerate()
        .find_map(|(i, w)| vertical_cylinder(w).map(|c| (i, w, c)))
        .filter(|(_, _, c)| c.holds_axis_of(&f.region));
    if let Some((i, w, c)) = vessel {
        if let Some(p) = wider_than_vessel(placed, &c, i, w) {
            out.push(format!("particles.Fill.region: {p}"));
        }
    }
    let area = match vessel {
        Some((_, _, c)) => std::f64::consts::PI * c.radius * c.radius,
        None => region_area(&f.region),
    };
    let floor = floor_height(s).unwrap_or_else(|| f.region.bounds().0.z);
    let volume: f64 = placed
        .iter()
        .map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let lowest_top = floor + volume / (DENSEST_PACKING * area);
    let highest_top = floor + volume / (LOOSEST_PACKING * area);
    if let Some(h) = f.split_height {
        let region_top = f.region.bounds().1.z;
        if h >= highest_top.min(region_top) {
            out.push(format!(
                "particles.Fill.split_height: {} lies above the bed: {} particles fill the vessel to at most {} \
                 (at a packing of {LOOSEST_PACKING}), so the split would remove nothing; lower it below the bed's \
                 surface, or remove it (null)",
                mm(h),
                f.count,
                mm(highest_top.min(region_top))
            ));
        }
    }
    let split_below = f.split_height.filter(|&h| h < lowest_top);
    let bed_top = split_below.unwrap_or(lowest_top);
    for (i, w) in s.walls.iter().enumerate() {
        if let Some(p) = starts_inside_bed(w, bed_top, f.count, split_below.is_some()) {
            out.push(format!("walls[{i}] ({}).motion: {p}", w.name));
        }
    }
    out
}

/// A length in mm for messages.
fn mm(x: f64) -> String {
    format!("{:.2} mm", 1e3 * x)
}

/// The domain box as a message fragment.
fn domain_text(d: &DomainSpec) -> String {
    let v = |p: Vec3| format!("({:.4e}, {:.4e}, {:.4e})", p.x, p.y, p.z);
    format!("the domain spans {} to {}", v(d.min), v(d.max))
}

/// The wall's analytic shape at its pose.
fn posed_analytic(w: &WallSpec) -> Option<AnalyticShape> {
    let q = Quat::from_axis_angle(w.pose.axis.normalize_or(Vec3::Z), w.pose.angle);
    w.shape.analytic().map(|a| a.posed(w.pose.translation, q))
}

/// An analytic wall that the particles can only touch outside the domain: a plane that
/// does not cut the domain box, or a cylinder whose cross-section at its base reaches
/// beyond the domain (particles along its wall would leave the domain and be removed).
fn analytic_outside_domain(w: &WallSpec, d: &DomainSpec) -> Option<String> {
    let inside = |p: Vec3| p.cmpge(d.min - TOLERANCE).all() && p.cmple(d.max + TOLERANCE).all();
    match posed_analytic(w)? {
        AnalyticShape::Plane { point, normal, .. } => {
            let sides: Vec<f64> = (0..8)
                .map(|k| {
                    let c = Vec3::new(
                        if k & 1 == 0 { d.min.x } else { d.max.x },
                        if k & 2 == 0 { d.min.y } else { d.max.y },
                        if k & 4 == 0 { d.min.z } else { d.max.z },
                    );
                    (c - point).dot(normal)
                })
                .collect();
            let cuts =
                sides.iter().any(|&s| s >= -TOLERANCE) && sides.iter().any(|&s| s <= TOLERANCE);
            (!cuts).then(|| {
                format!(
                    "the plane through ({:.4e}, {:.4e}, {:.4e}) does not cross the domain ({}), so particles can \
                     only meet it where they are removed: move the plane into the domain, or widen domain.min / \
                     domain.max",
                    point.x,
                    point.y,
                    point.z,
                    domain_text(d)
                )
            })
        }
        AnalyticShape::CylinderInside {
            base, axis, radius, ..
        } => {
            let a = axis.normalize_or(Vec3::Z);
            // half-extent of the base circle along each coordinate
            let half = Vec3::new(
                (1.0 - a.x * a.x).max(0.0).sqrt(),
                (1.0 - a.y * a.y).max(0.0).sqrt(),
                (1.0 - a.z * a.z).max(0.0).sqrt(),
            ) * radius;
            let (lo, hi) = (base - half, base + half);
            (!(inside(lo) && inside(hi))).then(|| {
                format!(
                    "the cylinder's base circle (radius {}) reaches ({:.4e}, {:.4e}, {:.4e}) to ({:.4e}, {:.4e}, \
                     {:.4e}), beyond the domain ({}): particles along its wall would leave the domain and be \
                     removed; widen domain.min / domain.max to hold it",
                    mm(radius),
                    lo.x,
                    lo.y,
                    lo.z,
                    hi.x,
                    hi.y,
                    hi.z,
                    domain_text(d)
                )
            })
        }
    }
}

/// A vertical analytic cylinder (a vessel).
#[derive(Clone, Copy, Debug)]
struct Vessel {
    centre: Vec3,
    radius: f64,
    bottom: f64,
    top: f64,
}

impl Vessel {
    /// Whether the fill region's vertical axis is inside the vessel (it fills it).
    fn holds_axis_of(&self, region: &FillRegion) -> bool {
        let (lo, hi) = region.bounds();
        let c = 0.5 * (lo + hi);
        let dx = c.x - self.centre.x;
        let dy = c.y - self.centre.y;
        (dx * dx + dy * dy).sqrt() < self.radius
    }
}

/// The wall as a vertical cylinder, if it is one.
fn vertical_cylinder(w: &WallSpec) -> Option<Vessel> {
    match posed_analytic(w)? {
        AnalyticShape::CylinderInside {
            base,
            axis,
            radius,
            height,
        } if (axis.normalize_or(Vec3::ZERO) - Vec3::Z).length() < 1e-9 => Some(Vessel {
            centre: base,
            radius,
            bottom: base.z,
            top: base.z + height,
        }),
        _ => None,
    }
}

/// Particles of the fill placed with their centres outside the vessel they fill (they
/// would fall outside it).
fn wider_than_vessel(placed: &[(Vec3, f64)], c: &Vessel, i: usize, w: &WallSpec) -> Option<String> {
    let outside = placed
        .iter()
        .filter(|(p, _)| {
            let (dx, dy) = (p.x - c.centre.x, p.y - c.centre.y);
            p.z >= c.bottom && p.z <= c.top && (dx * dx + dy * dy).sqrt() > c.radius + TOLERANCE
        })
        .count();
    (outside > 0).then(|| {
        format!(
            "{outside} of the {} particles would be placed outside walls[{i}] ({}), the vessel the region fills \
             (radius {}): they would fall outside it; make the region no wider than the vessel",
            placed.len(),
            w.name,
            mm(c.radius)
        )
    })
}

/// Horizontal area of a fill region, m².
fn region_area(r: &FillRegion) -> f64 {
    match r {
        FillRegion::Box { min, max } => (max.x - min.x) * (max.y - min.y),
        FillRegion::Cylinder { radius, .. } => std::f64::consts::PI * radius * radius,
    }
}

/// Height of the floor: the highest upward-facing analytic plane.
fn floor_height(s: &Scenario) -> Option<f64> {
    s.walls
        .iter()
        .filter_map(posed_analytic)
        .filter_map(|a| match a {
            AnalyticShape::Plane { point, normal, .. }
                if normal.normalize_or(Vec3::ZERO).z > 0.99 =>
            {
                Some(point.z)
            }
            _ => None,
        })
        .reduce(f64::max)
}

/// The lowest and highest heights of the tool's programme (the body origin's), with
/// the name of the field that sets the lowest, and where it starts.
fn programme_heights(m: &MotionSpec) -> Option<(f64, &'static str, f64, &'static str)> {
    match m {
        MotionSpec::Ft4Helix {
            start_height,
            stop_height,
            ..
        } => {
            let low = if start_height < stop_height {
                (*start_height, "Ft4Helix.start_height")
            } else {
                (*stop_height, "Ft4Helix.stop_height")
            };
            Some((low.0, low.1, *start_height, "Ft4Helix.start_height"))
        }
        MotionSpec::Ft4Programme(p) => Some((
            p.bottom,
            "Ft4Programme.bottom",
            if p.start_at_bottom { p.bottom } else { p.top },
            if p.start_at_bottom {
                "Ft4Programme.bottom"
            } else {
                "Ft4Programme.top"
            },
        )),
        _ => None,
    }
}

/// A tool whose programme takes its origin (the bottom of an FT4 blade) below the floor.
fn below_floor(s: &Scenario, w: &WallSpec) -> Option<String> {
    let floor = floor_height(s)?;
    let (low, field, ..) = programme_heights(&w.motion)?;
    (low < floor - TOLERANCE).then(|| {
        format!(
            "{field}: {} is below the floor ({}): the tool would cut through it; end the traverse above the \
             floor by more than a particle diameter",
            mm(low),
            mm(floor)
        )
    })
}

/// A tool lowered onto the settled bed (`after_fill`) whose programme starts below the
/// lowest surface the bed can have.
fn starts_inside_bed(w: &WallSpec, bed_top: f64, count: usize, split: bool) -> Option<String> {
    if !w.after_fill {
        return None;
    }
    let (.., start, field) = programme_heights(&w.motion)?;
    let upward = matches!(
        w.motion,
        MotionSpec::Ft4Helix {
            direction: HelixDirection::Up,
            ..
        }
    );
    (start < bed_top - TOLERANCE && !upward).then(|| {
        let why = if split {
            "the split height".to_string()
        } else {
            format!("{count} particles at random close packing ({DENSEST_PACKING})")
        };
        format!(
            "{field}: the tool enters after the fill at {}, inside the bed, whose surface is at least {} \
             ({why}): start it above the bed, or place it before the fill (after_fill: false)",
            mm(start),
            mm(bed_top)
        )
    })
}
