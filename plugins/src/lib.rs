//! powdersim-plugins: one bevy `Plugin` per feature. A scenario is a list of these; a
//! feature left out is simply not scheduled. Testers' plugins live with their testers
//! (the powdersim crate's `testers` module).
//!
//! | plugin | adds |
//! |---|---|
//! | [`CorePlugin`] | the `Step` schedule, time, store, neighbour lists, force clearing, guards |
//! | [`GravityPlugin`] | m g on every particle |
//! | [`LsdContactPlugin`] | LSD particle–particle and particle–wall contacts, force gather |
//! | [`IntegratorPlugin`] | the gfx or Verlet update of positions and velocities |
//! | [`SpinPlugin`] | integration of particle spin (left out: particles do not rotate) |
//! | [`DomainPlugin`] | removal and counting of particles that leave the domain |
//! | [`LogPlugin`] | the log series (log.csv) |
//! | [`RollingResistancePlugin`] | rolling resistance μr (and μr,c while cohesive) |
//! | [`CohesionPlugin`] | linear cohesion across the cohesive zones |
//! | [`KinematicsPlugin`] | prescribed motion of wall bodies (constant, phases, a tester's path), load-controlled bodies |

mod core;
mod physics;

pub use core::{CorePlugin, EnabledPlugins};
pub use physics::{
    CohesionEnabled, CohesionPlugin, DomainPlugin, GravityPlugin, IntegratorPlugin,
    KinematicsPlugin, LogPlugin, LsdContactPlugin, RollingResistancePlugin, SpinPlugin,
};

/// Records a plugin's name in [`EnabledPlugins`] (called from each plugin's `build`).
pub fn register_plugin_name(app: &mut bevy_app::App, name: &str) {
    let world = app.world_mut();
    if !world.contains_resource::<EnabledPlugins>() {
        world.insert_resource(EnabledPlugins::default());
    }
    world
        .resource_mut::<EnabledPlugins>()
        .0
        .push(name.to_string());
}
