//! `powdersim render DIR [--time T] --out frame.png`: a picture of one frame of a run's
//! VTK series (DIR/vtk/, written with `output.vtk`), without a display.
//!
//! The particle frame nearest to T (default: the last) is drawn with each body's mesh
//! at that time (a fixed body, written once, at every time). A body written once is
//! fixed (the vessel, its floor) and is cut open; bodies that move are drawn whole (see
//! [`draw`]). In a series of a single frame every body looks fixed, so all are cut.

pub mod draw;
pub mod vtk_read;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use vtk_read::{read_pvd, read_vtp, PvdEntry};

/// Options of `render`.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// A run's output folder (holding vtk/) or the vtk folder itself.
    pub dir: PathBuf,
    /// Simulated time to draw, s (default: the last frame).
    pub time: Option<f64>,
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
    /// Draw every particle instead of cutting the bed open with the walls.
    pub whole_bed: bool,
}

/// The folder holding `particles.pvd`.
fn vtk_folder(dir: &Path) -> Result<PathBuf> {
    for d in [dir.join("vtk"), dir.to_path_buf()] {
        if d.join("particles.pvd").is_file() {
            return Ok(d);
        }
    }
    bail!(
        "{}: no VTK series here (neither vtk/particles.pvd nor particles.pvd): run the scenario with output: (vtk: Some(0.05)) first",
        dir.display()
    )
}

/// The entry of `entries` nearest to `t` (the last one for `None`).
fn nearest(entries: &[PvdEntry], t: Option<f64>) -> Option<&PvdEntry> {
    match t {
        None => entries.last(),
        Some(t) => entries
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs())),
    }
}

/// The entry shown at time `t`: the last one not later than `t` (the first if all are).
fn at_time(entries: &[PvdEntry], t: f64) -> Option<&PvdEntry> {
    let eps = 1e-9 * t.abs().max(1.0);
    entries
        .iter()
        .rev()
        .find(|e| e.0 <= t + eps)
        .or(entries.first())
}

/// Loads the scene to draw from the series in `opts.dir`.
pub fn load_scene(opts: &RenderOptions) -> Result<draw::Scene> {
    let dir = vtk_folder(&opts.dir)?;
    let pvd = dir.join("particles.pvd");
    let entries = read_pvd(&pvd)?;
    let (time, file) = nearest(&entries, opts.time)
        .with_context(|| format!("{}: the series has no frames yet", pvd.display()))?
        .clone();
    let path = dir.join(&file);
    let pd = read_vtp(&path)?;
    let radii = pd
        .scalars("radius")
        .with_context(|| format!("{}: no 'radius' point array", path.display()))?
        .to_vec();
    let speeds = pd
        .vectors("velocity")
        .with_context(|| format!("{}: no 'velocity' point array", path.display()))?
        .iter()
        .map(|v| v.length())
        .collect();
    let mut scene = draw::Scene {
        time,
        centres: pd.points,
        radii,
        speeds,
        bodies: Vec::new(),
        whole_bed: opts.whole_bed,
    };
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("{}: cannot list the folder", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "pvd")
                && p.file_name() != Some("particles.pvd".as_ref())
        })
        .collect();
    names.sort();
    for body in names {
        let list = read_pvd(&body)?;
        let Some((_, file)) = at_time(&list, time) else {
            continue;
        };
        let mesh = read_vtp(&dir.join(file))?;
        scene.bodies.push(draw::Body {
            triangles: mesh.triangles(),
            vertices: mesh.points,
            cut: list.len() == 1,
        });
    }
    Ok(scene)
}

/// Renders the frame as PNG bytes.
pub fn render_png(opts: &RenderOptions) -> Result<(Vec<u8>, f64)> {
    use image::ImageEncoder;
    let scene = load_scene(opts)?;
    let rgb = draw::draw_rgb(&scene, opts.width, opts.height)?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, opts.width, opts.height, image::ColorType::Rgb8)
        .context("PNG encoding failed")?;
    Ok((png, scene.time))
}

/// Renders the frame into `out` (atomically); returns the frame's time, s.
pub fn render(opts: &RenderOptions, out: &Path) -> Result<f64> {
    let (png, time) = render_png(opts)?;
    crate::io::write_atomic(out, &png)?;
    Ok(time)
}
