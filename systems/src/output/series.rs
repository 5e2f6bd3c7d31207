//! The visual outputs of a run: VTK XML series under `DIR/vtk/` and an EnSight 6 case
//! under `DIR/ensight/`, written frame by frame from [`OwnedFrame`]s.
//!
//! `DIR/vtk/particles.pvd` lists `particles_NNNNNN.vtp`; each body has
//! `DIR/vtk/<body>.pvd` with `<body>_NNNNNN.vtp` (NNNNNN = the frame number). A fixed
//! body is written once, at the first frame: a one-entry `.pvd` shows it at every time
//! in ParaView. `DIR/ensight/ensight.case` with `DIR/ensight/output/` follows the GFX
//! layout (thesis appendix B.2: `output/geometry_****.geo`, `output/particle_****.pos`
//! and so on, four digits unless a run has more steps). Every file, `.pvd` and case
//! included, is written atomically.

use std::fs;
use std::path::{Path, PathBuf};

use super::capture::{mesh_frames, BodyOutline, OwnedFrame};
use super::vtk::{write_mesh_vtp, write_particles_vtp};
use super::{EnsightSeries, OutputError, PvdSeries, VtkEncoding};

/// Which formats a frame goes to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Formats {
    /// VTK XML (`.vtp` + `.pvd`).
    pub vtk: bool,
    /// EnSight 6.
    pub ensight: bool,
}

/// A body's VTK series.
#[derive(Debug)]
struct BodySeries {
    /// File stem (sanitised body name).
    stem: String,
    /// Its `.pvd`.
    pvd: PvdSeries,
}

/// Writes frames to the VTK and EnSight series of one output folder.
#[derive(Debug)]
pub struct SeriesWriter {
    /// `DIR/vtk`.
    vtk_dir: PathBuf,
    /// The particle `.pvd`.
    particles: Option<PvdSeries>,
    /// One `.pvd` per body, in outline order.
    bodies: Vec<BodySeries>,
    /// The EnSight case.
    ensight: Option<EnsightSeries>,
    /// The bodies' surfaces in their own frames.
    outlines: Vec<BodyOutline>,
    /// VTK frames written so far.
    vtk_frames: usize,
    /// EnSight steps written so far.
    ensight_steps: usize,
}

/// A file-name-safe stem for a body name (letters, digits, `-` and `_`; others become `_`).
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s == "particles" {
        format!("body_{s}")
    } else {
        s
    }
}

/// Digits of EnSight step numbers for `steps` steps numbered from 1: at least GFX's four.
pub fn ensight_digits(steps: usize) -> usize {
    steps.max(1).to_string().len().clamp(4, 9)
}

/// Creates `dir` (and its parents), naming it in the error.
fn create_dir(dir: &Path) -> Result<(), OutputError> {
    fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))
}

impl SeriesWriter {
    /// Prepares the folders of the formats in `enabled` under `dir`. `ensight_steps` is
    /// the number of EnSight steps expected: file numbers get four digits as in GFX's
    /// `****`, more when that many steps need them.
    pub fn new(
        dir: &Path,
        outlines: Vec<BodyOutline>,
        enabled: Formats,
        ensight_steps: usize,
    ) -> Result<Self, OutputError> {
        let vtk_dir = dir.join("vtk");
        let mut particles = None;
        let mut bodies = Vec::new();
        if enabled.vtk {
            create_dir(&vtk_dir)?;
            particles = Some(PvdSeries::new(vtk_dir.join("particles.pvd")));
            let mut used = std::collections::BTreeSet::new();
            for b in &outlines {
                let mut stem = file_stem(&b.name);
                if !used.insert(stem.clone()) {
                    stem = format!("{stem}_{}", b.index);
                    used.insert(stem.clone());
                }
                let pvd = PvdSeries::new(vtk_dir.join(format!("{stem}.pvd")));
                bodies.push(BodySeries { stem, pvd });
            }
        }
        let ensight = if enabled.ensight {
            let d = dir.join("ensight");
            create_dir(&d)?;
            Some(
                EnsightSeries::new(&d, "ensight.case")?
                    .with_padding(ensight_digits(ensight_steps))?,
            )
        } else {
            None
        };
        Ok(SeriesWriter {
            vtk_dir,
            particles,
            bodies,
            ensight,
            outlines,
            vtk_frames: 0,
            ensight_steps: 0,
        })
    }

    /// The series of `dir` as a run killed part-way left them, continued from a restart
    /// at time `before` (s): the frames written up to it are kept and listed, later
    /// ones are written again (with the same numbers, so an uninterrupted run's files
    /// result), and the temporary files of writes the kill cut off are removed.
    pub fn resume(
        dir: &Path,
        outlines: Vec<BodyOutline>,
        enabled: Formats,
        ensight_steps: usize,
        before: f64,
    ) -> Result<Self, OutputError> {
        let mut w = SeriesWriter::new(dir, outlines, enabled, ensight_steps)?;
        if let Some(p) = w.particles.as_mut() {
            *p = PvdSeries::continue_up_to(p.path().to_path_buf(), before)?;
            w.vtk_frames = p.entries().len();
            remove_temporary_files(&w.vtk_dir)?;
        }
        for b in &mut w.bodies {
            b.pvd = PvdSeries::continue_up_to(b.pvd.path().to_path_buf(), before)?;
        }
        if w.ensight.is_some() {
            let d = dir.join("ensight");
            let e = EnsightSeries::continue_up_to(
                &d,
                "ensight.case",
                ensight_digits(ensight_steps),
                before,
            )?;
            w.ensight_steps = e.times().len();
            w.ensight = Some(e);
            remove_temporary_files(&d)?;
            remove_temporary_files(&d.join("output"))?;
        }
        Ok(w)
    }

    /// Writes `frame` to the formats in `to` (those not enabled at creation are ignored).
    pub fn write(&mut self, frame: &OwnedFrame, to: Formats) -> Result<(), OutputError> {
        let posed = frame.posed_bodies(&self.outlines);
        if to.vtk {
            if let Some(pvd) = self.particles.as_mut() {
                let n = self.vtk_frames;
                let name = format!("particles_{n:06}.vtp");
                write_particles_vtp(
                    &self.vtk_dir.join(&name),
                    &frame.particles(),
                    VtkEncoding::AppendedRaw,
                )?;
                pvd.add(frame.time, &name)?;
                let meshes = mesh_frames(&posed);
                for ((series, mesh), (outline, _)) in
                    self.bodies.iter_mut().zip(&meshes).zip(&posed)
                {
                    if !outline.moving && !series.pvd.entries().is_empty() {
                        continue;
                    }
                    let name = format!("{}_{n:06}.vtp", series.stem);
                    write_mesh_vtp(&self.vtk_dir.join(&name), mesh, VtkEncoding::AppendedRaw)?;
                    series.pvd.add(frame.time, &name)?;
                }
                self.vtk_frames += 1;
            }
        }
        if to.ensight {
            if let Some(e) = self.ensight.as_mut() {
                e.write_step(frame.time, &frame.particles(), &mesh_frames(&posed))?;
                self.ensight_steps += 1;
            }
        }
        Ok(())
    }

    /// (VTK frames, EnSight steps) written so far.
    pub fn counts(&self) -> (usize, usize) {
        (self.vtk_frames, self.ensight_steps)
    }
}

/// Removes the temporary files of atomic writes (`.NAME.tmp.PID.N`) in `dir`: a killed
/// run leaves the one it was writing.
pub fn remove_temporary_files(dir: &Path) -> Result<(), OutputError> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(OutputError::io(dir, e)),
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp.") {
            fs::remove_file(entry.path()).map_err(|e| OutputError::io(&entry.path(), e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ensight_numbers_have_gfx_four_digits_unless_more_steps_need_more() {
        assert_eq!(ensight_digits(0), 4);
        assert_eq!(ensight_digits(9999), 4);
        assert_eq!(ensight_digits(10_000), 5);
    }

    #[test]
    fn body_names_become_safe_distinct_file_stems() {
        assert_eq!(file_stem("blade"), "blade");
        assert_eq!(file_stem("my blade/1"), "my_blade_1");
        assert_eq!(file_stem("particles"), "body_particles");
    }
}
