//! External forces: gravity (forces are cleared in the store refresh, see
//! [`crate::neighbour::system::refresh_store_and_lists`]).

use crate::components::{Force, Mass};
use crate::resources::Gravity;
use bevy_ecs::prelude::*;

/// Adds m g to every particle.
pub fn add_gravity(g: Res<Gravity>, mut q: Query<(&Mass, &mut Force)>) {
    for (m, mut f) in &mut q {
        f.0 += m.mass * g.0;
    }
}
