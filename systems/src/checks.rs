//! Cheap guards run after integration: particles leaving the domain are removed and
//! counted. (Non-finite state is caught in the store refresh, which halts the run.)

use crate::neighbour::system::ContactLists;
use crate::resources::Counters;
use bevy_ecs::prelude::*;

/// What stopped a run from inside the step (read by the driver after each step).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Halt(pub Option<String>);

/// Particles whose centre was outside the domain at the start of the step (filled by
/// the store refresh).
#[derive(Resource, Clone, Debug, Default)]
pub struct Escaped(pub Vec<Entity>);

/// Removes particles whose centre left the domain, counting them.
pub fn remove_escaped_particles(
    mut commands: Commands,
    escaped: Res<Escaped>,
    mut counters: ResMut<Counters>,
    mut lists: ResMut<ContactLists>,
) {
    for &e in &escaped.0 {
        commands.entity(e).despawn();
        counters.particles_lost += 1;
        lists.dirty = true;
    }
}
