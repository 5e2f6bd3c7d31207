//! The picture: an orthographic view from the front and a little above, the walls that
//! enclose the bed cut open (only their back half is drawn), moving bodies whole, the
//! particles coloured by speed, everything painted far to near (painter's algorithm),
//! with a colour bar. Pure geometry here; plotters only fills the shapes.

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use plotters::style::FontStyle;
use powdersim_systems::Vec3;
use std::sync::OnceLock;

/// The embedded font (DejaVu Sans, licence in assets/fonts/LICENSE-DejaVu.txt).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Width of the colour-bar column at the right, pixels.
const BAR_COLUMN: u32 = 110;

/// A wall body to draw: world-frame vertices and triangles.
#[derive(Clone, Debug)]
pub struct Body {
    /// Vertices, m.
    pub vertices: Vec<Vec3>,
    /// Triangles (vertex indices).
    pub triangles: Vec<[usize; 3]>,
    /// Whether only its back half is drawn (the vessel, its floor).
    pub cut: bool,
}

/// What is drawn.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Simulated time of the frame, s.
    pub time: f64,
    /// Particle centres, m.
    pub centres: Vec<Vec3>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
    /// Wall bodies.
    pub bodies: Vec<Body>,
    /// Draw every particle (otherwise those in front of the cut are left out, like the walls).
    pub whole_bed: bool,
}

/// The viewing directions: `right` and `up` span the picture, `forward` points away from the viewer.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Picture x axis.
    pub right: Vec3,
    /// Picture y axis.
    pub up: Vec3,
    /// Into the picture.
    pub forward: Vec3,
}

impl View {
    /// Looking along +y, tilted down by `elevation` (rad), z up in the picture.
    pub fn front(elevation: f64) -> Self {
        let forward = Vec3::new(0.0, elevation.cos(), -elevation.sin());
        let right = Vec3::X;
        View {
            right,
            up: right.cross(forward),
            forward,
        }
    }

    /// (picture x, picture y, depth) of `p`.
    pub fn project(&self, p: Vec3) -> (f64, f64, f64) {
        (p.dot(self.right), p.dot(self.up), p.dot(self.forward))
    }

    /// Whether `p` is behind (or on) the vertical cut plane through `centre` facing the viewer.
    pub fn behind_cut(&self, p: Vec3, centre: Vec3) -> bool {
        let n = Vec3::new(self.forward.x, self.forward.y, 0.0).normalize_or(Vec3::Y);
        (p - centre).dot(n) >= 0.0
    }
}

/// The colour of `s` on a viridis-like map over [lo, hi].
pub fn speed_colour(s: f64, lo: f64, hi: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let f = if hi > lo {
        ((s - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = f * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let t = x - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// One shape to paint.
enum Shape {
    /// A triangle (picture coordinates) with its colour.
    Tri([(f64, f64); 3], RGBColor),
    /// A disc (picture centre, radius) with its colour.
    Disc((f64, f64), f64, RGBColor),
}

/// The highest picture y to show: the bed top plus 0.6 of the cut walls' width (a tall
/// vessel and the blade's shaft are cropped); unlimited without particles.
fn y_cap(scene: &Scene, view: &View) -> f64 {
    let top = scene
        .centres
        .iter()
        .zip(&scene.radii)
        .map(|(&c, &r)| view.project(c).1 + r)
        .fold(f64::NEG_INFINITY, f64::max);
    let xs = scene
        .bodies
        .iter()
        .filter(|b| b.cut)
        .flat_map(|b| b.vertices.iter())
        .chain(&scene.centres)
        .map(|&p| view.project(p).0);
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    if top.is_finite() {
        top + 0.6 * (hi - lo)
    } else {
        f64::INFINITY
    }
}

/// Splits the triangle at its longest edge until no edge is longer than `limit`
/// (so depth-sorting whole triangles against spheres works), into `out`.
fn split(t: [Vec3; 3], limit: f64, depth: u32, out: &mut Vec<[Vec3; 3]>) {
    let [p, q, r] = t;
    let edges = [(q - p).length(), (r - q).length(), (p - r).length()];
    let k = (0..3)
        .max_by(|&a, &b| edges[a].total_cmp(&edges[b]))
        .unwrap_or(0);
    if edges[k] <= limit || depth >= 20 {
        out.push(t);
        return;
    }
    // rotate so the longest edge is t[0]–t[1]
    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
    let m = 0.5 * (a + b);
    split([a, m, c], limit, depth + 1, out);
    split([m, b, c], limit, depth + 1, out);
}

/// The shapes of the scene with their depths, far to near.
fn shapes(scene: &Scene, view: &View) -> Vec<(f64, Shape)> {
    let cut_bodies: Vec<&Body> = scene.bodies.iter().filter(|b| b.cut).collect();
    let centre = if cut_bodies.is_empty() {
        mean(&scene.centres)
    } else {
        let (lo, hi) = bounds(cut_bodies.iter().flat_map(|b| b.vertices.iter().copied()));
        0.5 * (lo + hi)
    };
    let cap = y_cap(scene, view);
    let rmin = scene.radii.iter().copied().fold(f64::INFINITY, f64::min);
    let (lo, hi) = bounds(scene.bodies.iter().flat_map(|b| b.vertices.iter().copied()));
    let limit = if rmin.is_finite() {
        rmin
    } else {
        (hi - lo).length() / 50.0
    };
    let mut out = Vec::new();
    let mut pieces = Vec::new();
    for b in &scene.bodies {
        let base = if b.cut {
            (205, 205, 210)
        } else {
            (120, 135, 165)
        };
        for t in &b.triangles {
            let [p, q, r] = t.map(|i| b.vertices[i]);
            let n = (q - p).cross(r - p).normalize_or_zero();
            let shade = 0.45 + 0.55 * n.dot(view.forward).abs();
            let col = |v: u8| (f64::from(v) * shade) as u8;
            let colour = RGBColor(col(base.0), col(base.1), col(base.2));
            pieces.clear();
            split([p, q, r], limit, 0, &mut pieces);
            for piece in &pieces {
                let c = (piece[0] + piece[1] + piece[2]) / 3.0;
                let proj = piece.map(|v| view.project(v));
                if (b.cut && !view.behind_cut(c, centre))
                    || proj.iter().all(|v| v.1 > cap + 2.0 * limit)
                {
                    continue;
                }
                out.push((
                    view.project(c).2,
                    Shape::Tri(proj.map(|v| (v.0, v.1)), colour),
                ));
            }
        }
    }
    let hi = scene.speeds.iter().copied().fold(0.0, f64::max);
    for ((&x, &r), &s) in scene.centres.iter().zip(&scene.radii).zip(&scene.speeds) {
        if !scene.whole_bed && !view.behind_cut(x, centre) {
            continue;
        }
        let (px, py, d) = view.project(x);
        // a sphere's silhouette is drawn at its nearest depth
        out.push((d - r, Shape::Disc((px, py), r, speed_colour(s, 0.0, hi))));
    }
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out
}

/// Mean of points (origin for none).
fn mean(p: &[Vec3]) -> Vec3 {
    if p.is_empty() {
        Vec3::ZERO
    } else {
        p.iter().copied().sum::<Vec3>() / p.len() as f64
    }
}

/// Component-wise bounds of points.
fn bounds(p: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    p.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// The picture-plane box to show, ((min x, min y), (max x, max y)): every shape, up to
/// [`y_cap`].
fn frame_bounds(scene: &Scene, view: &View, list: &[(f64, Shape)]) -> ((f64, f64), (f64, f64)) {
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let mut grow = |x: f64, y: f64, r: f64| {
        lo = (lo.0.min(x - r), lo.1.min(y - r));
        hi = (hi.0.max(x + r), hi.1.max(y + r));
    };
    for (_, s) in list {
        match s {
            Shape::Tri(p, _) => p.iter().for_each(|&(x, y)| grow(x, y, 0.0)),
            Shape::Disc((x, y), r, _) => grow(*x, *y, *r),
        }
    }
    hi.1 = hi.1.min(y_cap(scene, view));
    (lo, hi)
}

/// Registers the embedded font once.
fn ensure_font() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Draws the scene into an RGB buffer of `w × h` pixels.
pub fn draw_rgb(scene: &Scene, w: u32, h: u32) -> Result<Vec<u8>> {
    if w < 2 * BAR_COLUMN || h < 100 {
        anyhow::bail!(
            "--width must be ≥ {} and --height ≥ 100 pixels",
            2 * BAR_COLUMN
        );
    }
    ensure_font()?;
    let view = View::front(20f64.to_radians());
    let list = shapes(scene, &view);
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| anyhow!("drawing failed: {e}");
        root.fill(&WHITE).map_err(e)?;
        // fit the picture into the area left of the colour bar, 30 px margins
        let (lo, hi) = frame_bounds(scene, &view, &list);
        let (aw, ah) = (f64::from(w - BAR_COLUMN) - 60.0, f64::from(h) - 70.0);
        let scale = if hi.0 > lo.0 {
            (aw / (hi.0 - lo.0)).min(ah / (hi.1 - lo.1).max(1e-12))
        } else {
            1.0
        };
        let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
        let px = |x: f64, y: f64| -> (i32, i32) {
            (
                (30.0 + 0.5 * aw + (x - cx) * scale).round() as i32,
                (45.0 + 0.5 * ah - (y - cy) * scale).round() as i32,
            )
        };
        for (_, s) in &list {
            match s {
                Shape::Tri(p, c) => {
                    let mut pts: Vec<(i32, i32)> = p.iter().map(|&(x, y)| px(x, y)).collect();
                    root.draw(&Polygon::new(pts.clone(), c.filled()))
                        .map_err(e)?;
                    // the outline closes the hairline seams between filled neighbours
                    pts.push(pts[0]);
                    root.draw(&PathElement::new(pts, c.stroke_width(1)))
                        .map_err(e)?;
                }
                Shape::Disc((x, y), r, c) => {
                    let rad = (r * scale).max(1.0).round() as i32;
                    root.draw(&Circle::new(px(*x, *y), rad, c.filled()))
                        .map_err(e)?;
                    if rad >= 3 {
                        root.draw(&Circle::new(
                            px(*x, *y),
                            rad,
                            RGBColor(40, 40, 40).stroke_width(1),
                        ))
                        .map_err(e)?;
                    }
                }
            }
        }
        // a white band over whatever was cropped at the top, under the title
        root.draw(&Rectangle::new([(0, 0), (w as i32, 38)], WHITE.filled()))
            .map_err(e)?;
        let font = ("sans-serif", 16).into_font().color(&BLACK);
        let title = format!(
            "t = {:.3} s, {} particles (walls cut open)",
            scene.time,
            scene.centres.len()
        );
        root.draw(&Text::new(title, (12, 10), font.clone()))
            .map_err(e)?;
        // colour bar: speed 0 at the bottom to the largest at the top, in mm/s
        let hi_speed = scene.speeds.iter().copied().fold(0.0, f64::max);
        let (x0, top, bottom) = (w as i32 - BAR_COLUMN as i32 + 10, 50, h as i32 - 40);
        for y in top..=bottom {
            let f = f64::from(bottom - y) / f64::from(bottom - top);
            let c = speed_colour(f * hi_speed, 0.0, hi_speed);
            root.draw(&Rectangle::new([(x0, y), (x0 + 22, y + 1)], c.filled()))
                .map_err(e)?;
        }
        root.draw(&Rectangle::new(
            [(x0, top), (x0 + 22, bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        for k in 0..=4 {
            let f = f64::from(k) / 4.0;
            let y = bottom - (f * f64::from(bottom - top)).round() as i32;
            let label = format!("{:.0}", 1e3 * f * hi_speed);
            root.draw(&Text::new(label, (x0 + 28, y - 8), font.clone()))
                .map_err(e)?;
        }
        root.draw(&Text::new("mm/s".to_string(), (x0, top - 24), font))
            .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(rgb)
}

#[cfg(test)]
#[path = "draw_tests.rs"]
mod tests;
