//! The FT4 experiment a run is compared with: the export CSV named by
//! `tester.Ft4.experiment` (relative to the scenario file), read and its flow energy
//! computed with the same functions as the simulation's (SI inside).

use crate::scenario::{Ft4Spec, LoadedScenario};
use powdersim_systems::ft4::experiment::{read_ft4_csv, ExperimentEnergy, Ft4Export, HelixMotion};
use powdersim_systems::walls::kinematics::Motion;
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
            Motion::Ft4Helix {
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
    let energy = export
        .energy(&helix_motion(loaded, spec))
        .map_err(|e| format!("tester.Ft4.experiment: {}: {e}", path.display()))?;
    Ok(Some(Experiment {
        path,
        export,
        energy,
    }))
}

/// [`load_experiment`] after a run: a file that went bad since the scenario was checked is a warning, not a lost run.
pub fn load_experiment_or_warn(loaded: &LoadedScenario, spec: &Ft4Spec) -> Option<Experiment> {
    load_experiment(loaded, spec).unwrap_or_else(|e| {
        eprintln!("warning: no experiment comparison: {e}");
        None
    })
}
