//! The angle of repose (`tester: Some(Repose((...)))`): a heap formed by the scenario —
//! poured onto a rough base, or left behind by a lifted cylinder (a `CylinderInside`
//! wall whose `Phases` motion raises it after the fill) — is measured at the end of the
//! run: every particle's distance from the heap's vertical axis through `centre` and
//! its top above `base_height`, the surface profile as the highest top per radial bin,
//! and a least-squares line over the middle `fit_fraction` of the heap's radius (the
//! rounded top and the toe left out; [`crate::testers::profile::surface_fit`]). The
//! angle of repose is the line's angle to the horizontal.

pub mod report;

use super::{Tester, TesterReport};
use crate::scenario::{LoadedScenario, Scenario, ScenarioError};
use crate::simulation::Simulation;
use bevy_app::App;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Angle-of-repose settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReposeSpec {
    /// (x, y) of the heap's vertical axis, m (gravity must be along −z).
    #[serde(default)]
    pub centre: (f64, f64),
    /// Height of the base the heap stands on, m; particles whose centre lies below it
    /// (fallen off the base) are not part of the heap.
    #[serde(default)]
    pub base_height: f64,
    /// Radial bins over the heap's radius for the profile.
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Middle fraction of the heap's radius the line is fitted to.
    #[serde(default = "default_fit_fraction")]
    pub fit_fraction: f64,
}

fn default_bins() -> usize {
    12
}
fn default_fit_fraction() -> f64 {
    0.6
}

impl Tester for ReposeSpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "repose_angle_deg",
            "repose_fit_r_squared",
            "repose_heap_radius_mm",
            "repose_heap_height_mm",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        match s.physics.gravity {
            Some(g) if g.x == 0.0 && g.y == 0.0 && g.z < 0.0 => {}
            _ => out.push(
                "physics.gravity: the angle of repose is measured about a vertical axis: give gravity along −z, \
                 e.g. Some((0.0, 0.0, -9.81))"
                    .into(),
            ),
        }
        if self.bins < 5 {
            out.push(format!(
                "tester.Repose.bins: {} is too few for a profile (give at least 5)",
                self.bins
            ));
        }
        if !(self.fit_fraction > 0.0 && self.fit_fraction <= 1.0) {
            out.push(format!(
                "tester.Repose.fit_fraction: {} must lie in (0, 1]",
                self.fit_fraction
            ));
        }
        if !(self.centre.0.is_finite() && self.centre.1.is_finite() && self.base_height.is_finite())
        {
            out.push("tester.Repose: centre and base_height must be finite (m)".into());
        }
        out
    }

    fn build(&self, app: &mut App, _loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        powdersim_plugins::register_plugin_name(app, "repose");
        Ok(())
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        report::write_report(self, sim.world(), out)
    }
}
