//! The binary-collision probe tester: records the first contact of two particles.

use super::probe::{sample_collision, CollisionProbe};
use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::sets::{Step, StepSet};

/// Watches particles `a` and `b` (by id) for their first contact: start and end times and
/// the normal relative velocity before and after (restitution, contact time).
#[derive(Clone, Debug)]
pub struct CollisionProbePlugin {
    /// Id of the first particle.
    pub a: u64,
    /// Id of the second particle.
    pub b: u64,
}

impl Plugin for CollisionProbePlugin {
    fn build(&self, app: &mut App) {
        powdersim_plugins::register_plugin_name(app, "collision_probe");
        app.insert_resource(CollisionProbe::new(self.a, self.b));
        app.add_systems(Step, sample_collision.in_set(StepSet::Statistics));
    }
}
