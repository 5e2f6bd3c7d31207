//! The visual outputs of a run on their cadences (`output.vtk`, `output.ensight`): a
//! frame is copied out of the world on the stepping thread and formatted, written and
//! fsynced by a writer thread, so the step loop only pays for the copy.
//!
//! Layout (see `powdersim_systems::output::series`): `DIR/vtk/particles.pvd` and one
//! `DIR/vtk/<body>.pvd` per wall body, `DIR/ensight/ensight.case` with its step files in
//! `DIR/ensight/output/` (the GFX layout of the thesis's appendix B.2).

use crate::scenario::OutputSpec;
use bevy_ecs::prelude::*;
use powdersim_systems::output::{
    body_outlines, capture_frame, BackgroundWriter, BodyOutline, Formats, OutputError, SeriesWriter,
};
use std::path::Path;

/// Steps between two outputs of an interval of `interval` s at time step `dt` (at least
/// one); `None` when the output is off.
pub fn steps_between(interval: Option<f64>, dt: f64) -> Option<u64> {
    interval.map(|i| ((i / dt).round() as u64).max(1))
}

/// The formats due after `steps` steps of the main run, for the cadences (in steps) of
/// VTK and EnSight.
pub fn due(steps: u64, vtk_every: Option<u64>, ensight_every: Option<u64>) -> Formats {
    Formats {
        vtk: vtk_every.is_some_and(|k| steps.is_multiple_of(k)),
        ensight: ensight_every.is_some_and(|k| steps.is_multiple_of(k)),
    }
}

/// The visual outputs of one run: the writer thread and the cadences.
#[derive(Debug)]
pub struct RunOutputs {
    /// The writer thread (`None` when no visual output is on).
    writer: Option<BackgroundWriter>,
    /// Steps between VTK frames.
    vtk_every: Option<u64>,
    /// Steps between EnSight steps.
    ensight_every: Option<u64>,
}

impl RunOutputs {
    /// Creates the output folders of the enabled formats under `dir`, starts the writer
    /// thread and queues the first frame (the state at the start of the main run, which
    /// lasts `steps` steps of `dt` s).
    pub fn start(
        world: &mut World,
        dir: &Path,
        spec: &OutputSpec,
        dt: f64,
        steps: u64,
    ) -> Result<Self, OutputError> {
        let mut outputs = Self::open(world, spec, (dt, steps), |outlines, formats, n| {
            SeriesWriter::new(dir, outlines, formats, n)
        })?;
        outputs.after_step(world, 0)?;
        Ok(outputs)
    }

    /// [`RunOutputs::start`] for a run continued from its restart at time `t` (s): the
    /// series on disk are kept up to that time (a frame due at the restart's step is on
    /// disk: [`RunOutputs::flush`] runs before every restart file) and continued.
    pub fn resume(
        world: &mut World,
        dir: &Path,
        spec: &OutputSpec,
        (dt, steps): (f64, u64),
        t: f64,
    ) -> Result<Self, OutputError> {
        Self::open(world, spec, (dt, steps), |outlines, formats, n| {
            SeriesWriter::resume(dir, outlines, formats, n, t)
        })
    }

    /// The cadences, and the writer thread over the series `series` makes from the
    /// bodies' outlines, the formats and the EnSight steps expected (none when no
    /// visual output is on).
    fn open(
        world: &mut World,
        spec: &OutputSpec,
        (dt, steps): (f64, u64),
        series: impl FnOnce(Vec<BodyOutline>, Formats, usize) -> Result<SeriesWriter, OutputError>,
    ) -> Result<Self, OutputError> {
        let vtk_every = steps_between(spec.vtk, dt);
        let ensight_every = steps_between(spec.ensight, dt);
        let mut outputs = RunOutputs {
            writer: None,
            vtk_every,
            ensight_every,
        };
        let formats = due(0, vtk_every, ensight_every);
        if formats == Formats::default() {
            return Ok(outputs);
        }
        let ensight_steps = ensight_every.map_or(0, |k| steps / k + 1) as usize;
        let writer = series(body_outlines(world), formats, ensight_steps)?;
        outputs.writer = Some(BackgroundWriter::spawn(writer)?);
        Ok(outputs)
    }

    /// Queues a frame if one is due after `steps` steps; returns the writer's error if
    /// an earlier frame could not be written (the run should stop).
    pub fn after_step(&mut self, world: &mut World, steps: u64) -> Result<(), OutputError> {
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let formats = due(steps, self.vtk_every, self.ensight_every);
        if formats == Formats::default() {
            return Ok(());
        }
        writer.send(capture_frame(world), formats)
    }

    /// Waits until the frames queued so far are on disk (before a restart file, so that
    /// a run resumed from it finds every frame up to its step).
    pub fn flush(&mut self) -> Result<(), OutputError> {
        match self.writer.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }

    /// Waits for the queued frames; returns (VTK frames, EnSight steps) written, or the
    /// first write error.
    pub fn finish(&mut self) -> Result<(usize, usize), OutputError> {
        match self.writer.as_mut() {
            Some(w) => w.finish(),
            None => Ok((0, 0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cadence_in_steps_rounds_and_is_at_least_one() {
        assert_eq!(steps_between(None, 1e-5), None);
        assert_eq!(steps_between(Some(0.02), 4e-6), Some(5000));
        assert_eq!(steps_between(Some(1e-9), 4e-6), Some(1));
    }

    #[test]
    fn formats_are_due_on_their_own_cadences_and_both_at_the_start() {
        let (v, e) = (Some(2), Some(3));
        assert_eq!(
            due(0, v, e),
            Formats {
                vtk: true,
                ensight: true
            }
        );
        assert_eq!(
            due(4, v, e),
            Formats {
                vtk: true,
                ensight: false
            }
        );
        assert_eq!(
            due(3, v, e),
            Formats {
                vtk: false,
                ensight: true
            }
        );
        assert_eq!(due(5, v, None), Formats::default());
    }
}
