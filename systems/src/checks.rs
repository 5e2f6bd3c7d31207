//! Cheap guards run after integration: particles leaving the domain are removed and
//! counted. (Non-finite state is caught in the store refresh, which halts the run.)

use crate::components::{Particle, Position};
use crate::neighbour::system::ContactLists;
use crate::resources::{Counters, Domain};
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
