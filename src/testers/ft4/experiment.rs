//! The FT4 experiment a run is compared with: the export CSV named by
//! `tester.Ft4.experiment` (relative to the scenario file), read and its flow energy
//! computed with the same functions as the simulation's (SI inside).

use super::Ft4Spec;
use crate::scenario::LoadedScenario;
use crate::scenario::MotionSpec;
use crate::testers::ft4::analysis::export::{
    read_ft4_csv, ExperimentEnergy, Ft4Export, HelixMotion,
};
use std::path::PathBuf;

/// A measured FT4 series and its flow energy.
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    /// The export file, as resolved.
    pub path: PathBuf,
    /// Its rows in SI (m, N, N·m).
    pub export: Ft4Export,
    /// Its energy: cumulative, BFE, gradient (J, J/m).
    pub energy: ExperimentEnergy,
}

/// The blade's helix in the scenario (radius, angle, speeds), or the thesis's FT4 helix if the blade has none.
pub fn helix_motion(loaded: &LoadedScenario, spec: &Ft4Spec) -> HelixMotion {
    loaded
        .scenario
        .walls
        .iter()
        .find(|w| w.name == spec.blade)
        .and_then(|w| match w.motion {
            MotionSpec::Ft4Helix {
                tip_speed,
                helix_angle,
                blade_radius,
                ..
            } => Some(HelixMotion {
                blade_radius,
                helix_angle,
                omega: tip_speed / blade_radius,
                axial_speed: tip_speed * helix_angle.sin(),
            }),
            _ => None,
        })
        .unwrap_or_else(HelixMotion::ft4_thesis)
}

/// Reads the scenario's experiment, if it names one, and computes its energy; the error names the file and field.
pub fn load_experiment(
    loaded: &LoadedScenario,
    spec: &Ft4Spec,
) -> Result<Option<Experiment>, String> {
    let Some(file) = &spec.experiment else {
        return Ok(None);
    };
    let path = loaded.resolve(file);
    let export = read_ft4_csv(&path).map_err(|e| {
        // line 0: the file itself could not be read, so the path is the likely fault
        let hint = if e.line == 0 {
            " (a relative path is taken from the scenario file's folder)"
        } else {
            ""
        };
        format!("tester.Ft4.experiment: {e}{hint}")
    })?;
    if let Some(p) = outside_traverse(loaded, spec, &export) {
        return Err(format!("tester.Ft4.experiment: {}: {p}", path.display()));
    }
    let energy = export
        .energy(&helix_motion(loaded, spec))
        .map_err(|e| format!("tester.Ft4.experiment: {}: {e}", path.display()))?;
    Ok(Some(Experiment {
        path,
        export,
        energy,
    }))
}

/// Slack on the traverse's ends for an export's heights, m (the instrument logs about
/// every 0.1 mm).
const TRAVERSE_SLACK: f64 = 0.5e-3;

/// The part of the export where the blade worked (force or torque not zero) that lies
/// outside the blade's traverse in the scenario: its energies there would have nothing
/// to compare with.
fn outside_traverse(loaded: &LoadedScenario, spec: &Ft4Spec, export: &Ft4Export) -> Option<String> {
    let (i, w) = loaded
        .scenario
        .walls
        .iter()
        .enumerate()
        .find(|(_, w)| w.name == spec.blade)?;
    let (lo, hi) = match &w.motion {
        MotionSpec::Ft4Helix {
            start_height,
            stop_height,
            ..
        } => (
            start_height.min(*stop_height),
            start_height.max(*stop_height),
        ),
        MotionSpec::Ft4Programme(p) => (p.bottom, p.top),
        _ => return None,
    };
    let loaded_heights = || {
        export
            .heights
            .iter()
            .zip(export.forces.iter().zip(&export.torques))
            .filter(|(_, (f, t))| **f != 0.0 || **t != 0.0)
            .map(|(h, _)| *h)
    };
    let low = loaded_heights().fold(f64::INFINITY, f64::min);
    let high = loaded_heights().fold(f64::NEG_INFINITY, f64::max);
    (low < lo - TRAVERSE_SLACK || high > hi + TRAVERSE_SLACK).then(|| {
        format!(
            "the blade works the bed from {:.2} to {:.2} mm in the export, outside walls[{i}] ({})'s traverse \
             ({:.2} to {:.2} mm): its energy would be compared over a part the simulation does not run; make \
             the traverse cover the export's heights, or trim the file to the traverse",
            1e3 * high,
            1e3 * low,
            w.name,
            1e3 * hi,
            1e3 * lo
        )
    })
}

/// [`load_experiment`] after a run: a file that went bad since the scenario was checked is a warning, not a lost run.
pub fn load_experiment_or_warn(loaded: &LoadedScenario, spec: &Ft4Spec) -> Option<Experiment> {
    load_experiment(loaded, spec).unwrap_or_else(|e| {
        eprintln!("warning: no experiment comparison: {e}");
        None
    })
}
