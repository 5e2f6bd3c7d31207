//! Physics feature plugins: gravity, LSD contacts, integrators, spin, domain, log.

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::checks::remove_escaped_particles;
use powdersim_systems::contact::system::lsd_contacts;
use powdersim_systems::integrate::*;
use powdersim_systems::resources::{Gravity, Integrator, PhysicsSettings};
use powdersim_systems::sets::{ContactStage, Step, StepSet};
use powdersim_systems::stats::{sample_log, LogSeries};
use powdersim_systems::Vec3;

/// Gravity: every particle's force starts the step at m g (set in the store refresh).
#[derive(Clone, Debug)]
pub struct GravityPlugin {
    /// Acceleration, m/s².
    pub g: Vec3,
}

impl Plugin for GravityPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "gravity");
        // The store refresh starts each force at m g when this resource exists.
        app.insert_resource(Gravity(self.g));
    }
}

/// LSD contacts between particles and between particles and walls (eq. 1.13–1.18, 1.21).
#[derive(Clone, Debug, Default)]
pub struct LsdContactPlugin;

impl Plugin for LsdContactPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "lsd_contacts");
        app.add_systems(Step, lsd_contacts.in_set(ContactStage::Lsd));
    }
}

/// Time integration of positions and velocities with the chosen scheme.
#[derive(Clone, Debug)]
pub struct IntegratorPlugin {
    /// The scheme.
    pub integrator: Integrator,
}

impl Plugin for IntegratorPlugin {
    fn build(&self, app: &mut App) {
        let name = match self.integrator {
            Integrator::Gfx => "integrator_gfx",
            Integrator::Verlet => "integrator_verlet",
        };
        crate::register_plugin_name(app, name);
        app.world_mut().resource_mut::<PhysicsSettings>().integrator = self.integrator;
        match self.integrator {
            Integrator::Gfx => {
                app.add_systems(
                    Step,
                    (integrate_gfx, advance_time)
                        .chain()
                        .in_set(StepSet::Integrate),
                );
            }
            Integrator::Verlet => {
                app.add_systems(Step, verlet_drift.in_set(StepSet::Drift));
                app.add_systems(
                    Step,
                    (verlet_kick, advance_time)
                        .chain()
                        .in_set(StepSet::Integrate),
                );
            }
        }
    }
}

/// Particle spin: integrates the contact torques into angular velocity. Without it,
/// particles keep ω = 0 (the GFX "particle spin" switch off).
#[derive(Clone, Debug, Default)]
pub struct SpinPlugin;

impl Plugin for SpinPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "spin");
        let integrator = {
            let mut s = app.world_mut().resource_mut::<PhysicsSettings>();
            s.spin = true;
            s.integrator
        };
        match integrator {
            Integrator::Gfx => {
                app.add_systems(
                    Step,
                    integrate_spin_gfx
                        .before(advance_time)
                        .in_set(StepSet::Integrate),
                );
            }
            Integrator::Verlet => {
                app.add_systems(
                    Step,
                    verlet_spin_first.after(verlet_drift).in_set(StepSet::Drift),
                );
                app.add_systems(
                    Step,
                    verlet_spin_second
                        .after(verlet_kick)
                        .before(advance_time)
                        .in_set(StepSet::Integrate),
                );
            }
        }
    }
}

/// Removes (and counts) particles whose centre leaves the domain box.
#[derive(Clone, Debug, Default)]
pub struct DomainPlugin;

impl Plugin for DomainPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "domain");
        app.add_systems(Step, remove_escaped_particles.in_set(StepSet::Checks));
    }
}

/// The log series: one row of particle statistics every `interval` seconds.
#[derive(Clone, Debug)]
pub struct LogPlugin {
    /// Interval, s.
    pub interval: f64,
}

impl Plugin for LogPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "log");
        app.insert_resource(LogSeries {
            interval: self.interval,
            next: 0.0,
            rows: Vec::new(),
            last_row_time: None,
        });
        app.add_systems(Step, sample_log.in_set(StepSet::Statistics));
    }
}

/// Kinematic bodies: moves every body with a `KinematicMotion` (constant velocity,
/// phases, a tester's prescribed path) to its pose at the step's force-evaluation time, and every
/// load-controlled body (`ForceServo`) by its servo.
#[derive(Clone, Debug, Default)]
pub struct KinematicsPlugin;

impl Plugin for KinematicsPlugin {
    fn build(&self, app: &mut App) {
        crate::register_plugin_name(app, "kinematics");
        use powdersim_systems::walls::servo::{drive_servo_bodies, record_servo_loads};
        use powdersim_systems::walls::stage::move_kinematic_bodies;
        app.add_systems(
            Step,
            (move_kinematic_bodies, drive_servo_bodies)
                .chain()
                .in_set(StepSet::Kinematics),
        );
        app.add_systems(Step, record_servo_loads.in_set(StepSet::Statistics));
    }
}

/// Rolling resistance (eq. 1.22–1.23) on pair and wall contacts, after the LSD pass and
/// after cohesion (it uses the cohesive pull for μr,c).
#[derive(Clone, Debug, Default)]
pub struct RollingResistancePlugin {
    /// The model and its options.
    pub settings: powdersim_systems::resources::RollingSettings,
}

impl Plugin for RollingResistancePlugin {
    fn build(&self, app: &mut App) {
        use powdersim_systems::contact::system::{cohesion_contacts, rolling_resistance};
        crate::register_plugin_name(app, "rolling_resistance");
        app.insert_resource(self.settings);
        let after_cohesion = app.world().contains_resource::<CohesionEnabled>();
        if after_cohesion {
            app.add_systems(
                Step,
                rolling_resistance
                    .after(cohesion_contacts)
                    .in_set(ContactStage::Extra),
            );
        } else {
            app.add_systems(Step, rolling_resistance.in_set(ContactStage::Extra));
        }
    }
}

/// Marks that the cohesion plugin is in the app (the neighbour search then reaches
/// across the cohesive zones).
#[derive(bevy_ecs::prelude::Resource, Clone, Copy, Debug, Default)]
pub struct CohesionEnabled;

/// Linear cohesion (eq. 1.19–1.20) across each pair's cohesive zone and to walls with
/// the wall material's values. Add it before [`RollingResistancePlugin`].
#[derive(Clone, Debug, Default)]
pub struct CohesionPlugin;

impl Plugin for CohesionPlugin {
    fn build(&self, app: &mut App) {
        use powdersim_systems::contact::system::cohesion_contacts;
        crate::register_plugin_name(app, "cohesion");
        app.insert_resource(CohesionEnabled);
        app.world_mut().resource_mut::<PhysicsSettings>().cohesion = true;
        app.add_systems(Step, cohesion_contacts.in_set(ContactStage::Extra));
    }
}
