//! Cheap guards run after integration: particles leaving the domain are removed and
//! counted; non-finite state stops the run.

use crate::components::{Particle, Position, Velocity};
use crate::neighbour::system::ContactLists;
use crate::resources::{Counters, Domain, SimTime};
use bevy_ecs::prelude::*;

/// What stopped a run from inside the step (read by the driver after each step).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Halt(pub Option<String>);

/// Removes particles whose centre left the domain, counting them.
pub fn remove_escaped_particles(
    mut commands: Commands,
    domain: Res<Domain>,
    q: Query<(Entity, &Position), With<Particle>>,
    mut counters: ResMut<Counters>,
    mut lists: ResMut<ContactLists>,
) {
    for (e, x) in &q {
        if !domain.contains(x.0) {
            commands.entity(e).despawn();
            counters.particles_lost += 1;
            lists.dirty = true;
        }
    }
}

/// Stops the run (with the particle id and step) when a position or velocity is not finite.
pub fn check_finite(
    q: Query<(&Particle, &Position, &Velocity)>,
    time: Res<SimTime>,
    mut halt: ResMut<Halt>,
) {
    if halt.0.is_some() {
        return;
    }
    for (p, x, v) in &q {
        if !x.0.is_finite() || !v.0.is_finite() {
            halt.0 = Some(format!(
                "particle {} has a non-finite position or velocity at step {} (t = {:.6e} s); \
                 the time step is probably too large for the stiffness: check dt/t_col with `powdersim check`",
                p.id, time.step, time.t
            ));
            return;
        }
    }
}
