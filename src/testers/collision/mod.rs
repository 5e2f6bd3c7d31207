//! The binary-collision probe: watches two particles for their first contact and
//! reports the measured restitution and contact time beside the LSD law's analytic ones
//! (thesis eq. 1.14–1.16) — the verification scenario of a contact law.

pub mod plugin;
pub mod probe;
pub mod report;

use super::{Fields, Tester, TesterReport};
use crate::scenario::{LoadedScenario, ParticleSource, Scenario, ScenarioError};
use crate::simulation::Simulation;
use bevy_app::App;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// Collision probe settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionSpec {
    /// Id of the first particle (a `List` source numbers its particles from 0).
    #[serde(default)]
    pub a: u64,
    /// Id of the second particle.
    #[serde(default = "one_id")]
    pub b: u64,
}

fn one_id() -> u64 {
    1
}

impl Tester for CollisionSpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "restitution",
            "restitution_analytic",
            "contact_time_s",
            "contact_time_analytic_s",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        if let ParticleSource::List(l) = &s.particles {
            for (field, id) in [("a", self.a), ("b", self.b)] {
                if id as usize >= l.len() {
                    out.push(format!(
                        "tester.Collision.{field}: particle id {id} does not exist (the List has ids 0..{})",
                        l.len().saturating_sub(1)
                    ));
                }
            }
            if self.a == self.b {
                out.push("tester.Collision: a and b are the same particle (give two ids)".into());
            }
        }
        out
    }

    fn build(&self, app: &mut App, _loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        app.add_plugins(plugin::CollisionProbePlugin {
            a: self.a,
            b: self.b,
        });
        Ok(())
    }

    fn report(&self, sim: &mut Simulation, _out: &Path) -> anyhow::Result<TesterReport> {
        let Some(r) = report::collision_report(sim.world()) else {
            return Ok(TesterReport::default());
        };
        let fields = match serde_json::to_value(r)? {
            Value::Object(m) => m,
            _ => Fields::new(),
        };
        Ok(TesterReport {
            fields,
            console: Vec::new(),
        })
    }
}
