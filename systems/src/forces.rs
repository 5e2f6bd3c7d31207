//! External forces: clearing the step's forces and adding gravity.

use crate::components::{Force, Mass, Torque};
use crate::resources::Gravity;
use bevy_ecs::prelude::*;

/// Zeroes every particle's force and torque at the start of the force stage.
pub fn clear_forces(mut q: Query<(&mut Force, &mut Torque)>) {
    for (mut f, mut t) in &mut q {
        f.0 = crate::Vec3::ZERO;
        t.0 = crate::Vec3::ZERO;
    }
}

/// Adds m g to every particle.
pub fn add_gravity(g: Res<Gravity>, mut q: Query<(&Mass, &mut Force)>) {
    for (m, mut f) in &mut q {
        f.0 += m.mass * g.0;
    }
}
