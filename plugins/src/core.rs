//! The core plugin: schedule, resources and the always-present systems.

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::checks::{Escaped, Halt};
use powdersim_systems::contact::system::{
    gather_contact_forces, write_back_body_loads, write_back_forces_when_priming,
};
use powdersim_systems::material::{compile_materials, PairTable};
use powdersim_systems::neighbour::order::order_particles_as_store;
use powdersim_systems::neighbour::system::{
    refresh_store_and_lists, refresh_wall_store, reset_wall_motion, ContactLists,
};
use powdersim_systems::neighbour::NeighbourSettings;
use powdersim_systems::resources::*;
use powdersim_systems::sets::{step_schedule, ContactStage, StepSet};
use powdersim_systems::stats::LogSeries;
use powdersim_systems::store::ParticleStore;
use powdersim_systems::timing::StageTimings;
use powdersim_systems::walls::WallStore;

/// Names of the plugins added to the app, in order (reported in summary.json).
#[derive(Resource, Clone, Debug, Default)]
pub struct EnabledPlugins(pub Vec<String>);

/// The engine core: the `Step` schedule with its sets, time, the dense store, the
/// neighbour lists (whose refresh also clears forces and guards against NaN) and the
/// gather of contact results.
#[derive(Clone, Debug)]
pub struct CorePlugin {
    /// Time step, s.
    pub dt: f64,
    /// Neighbour-search settings.
    pub neighbour: NeighbourSettings,
    /// Integrator, spin and normal-force options.
    pub physics: PhysicsSettings,
    /// Bounding box of the simulation.
    pub domain: Domain,
}

impl Plugin for CorePlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "core");
        app.add_schedule(step_schedule());
        app.insert_resource(SimTime {
            t: 0.0,
            dt: self.dt,
            step: 0,
        })
        .insert_resource(self.neighbour)
        .insert_resource(self.physics)
        .insert_resource(self.domain)
        .init_resource::<Priming>()
        .init_resource::<Counters>()
        .init_resource::<Halt>()
        .init_resource::<Escaped>()
        .init_resource::<PairTable>()
        .init_resource::<ParticleStore>()
        .init_resource::<ContactLists>()
        .init_resource::<WallStore>()
        .init_resource::<LogSeries>()
        .init_resource::<StageTimings>();
        app.add_systems(
            powdersim_systems::sets::Step,
            (
                (
                    compile_materials,
                    refresh_wall_store,
                    refresh_store_and_lists,
                    order_particles_as_store,
                    reset_wall_motion,
                )
                    .chain()
                    .in_set(StepSet::Neighbours),
                (
                    gather_contact_forces,
                    write_back_forces_when_priming,
                    write_back_body_loads,
                )
                    .chain()
                    .in_set(ContactStage::Gather),
            ),
        );
    }
}
