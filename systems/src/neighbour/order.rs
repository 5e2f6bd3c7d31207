//! Keeps the ECS particle table in the store's cell order: after each neighbour-list
//! build the particles' component values are moved between entities so that the k-th
//! row of bevy's table holds the particle of store slot k.
//!
//! The passes that run over the ECS every step (the store refresh, the integrators)
//! then read and write the store at ascending slots instead of at random ones. Without
//! this the table keeps its spawn order: a fill spawns layer by layer, shuffled within
//! each layer, so the order follows height but is random across a layer, and the
//! blade's mixing makes it random throughout over a long run. The physics does
//! not depend on the table's order (the store is sorted by cell and id), and a run
//! restored from a restart file is spawned in slot order, so an uninterrupted run and a
//! resumed one now hold their particles in the same order.

use super::system::ContactLists;
use crate::checks::Escaped;
use crate::components::*;
use crate::store::ParticleStore;
use bevy_ecs::archetype::Archetypes;
use bevy_ecs::entity::Entities;
use bevy_ecs::prelude::*;

/// Components a particle has (the bundle of [`particle_bundle`]); the system moves
/// exactly these, so it leaves alone a table whose particles carry anything more.
pub const PARTICLE_COMPONENTS: usize = 12;

/// Every component of a particle (the bundle of [`particle_bundle`]) and its entity.
type ParticleRowQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static mut Particle,
        &'static mut Radius,
        &'static mut Mass,
        &'static mut Position,
        &'static mut Velocity,
        &'static mut AngularVelocity,
        &'static mut Force,
        &'static mut Torque,
        &'static mut PreviousForce,
        &'static mut MaterialId,
        &'static mut Group,
        &'static mut Slot,
    ),
>;

/// For a table whose row `i` holds slot `slots[i]`, the row that holds each slot (`None`
/// unless the slots are a permutation of `0..n`, or when they are already in order).
pub fn rows_by_slot(slots: &[Slot]) -> Option<Vec<u32>> {
    let n = slots.len();
    if slots.iter().enumerate().all(|(i, s)| s.0 as usize == i) {
        return None;
    }
    let mut row = vec![u32::MAX; n];
    for (i, s) in slots.iter().enumerate() {
        let r = row.get_mut(s.0 as usize)?;
        if *r != u32::MAX {
            return None;
        }
        *r = i as u32;
    }
    Some(row)
}

/// Rewrites `values` so that `values[k]` becomes the old `values[from[k]]`.
fn permute<T: Copy>(values: &mut [T], from: &[u32]) {
    let old: Vec<T> = values.to_vec();
    for (v, &f) in values.iter_mut().zip(from) {
        *v = old[f as usize];
    }
}

/// Puts the particles' component values in store-slot order right after a build.
///
/// Skipped when no build happened this step, when particles are about to be removed
/// (the [`Escaped`] list names entities, which must keep their particles until then),
/// when the particles span more than one table or carry a component beyond the bundle
/// (a plugin's; it would not be moved with the rest), or when they are in order already.
pub fn order_particles_as_store(
    mut particles: ParticleRowQuery,
    lists: Res<ContactLists>,
    escaped: Res<Escaped>,
    mut store: ResMut<ParticleStore>,
    entities: &Entities,
    archetypes: &Archetypes,
) {
    if lists.steps_since_build != 0 || !escaped.0.is_empty() {
        return;
    }
    let Ok(tables) = particles.contiguous_iter_mut() else {
        return;
    };
    let mut tables = tables.into_iter();
    let Some(table) = tables.next() else {
        return;
    };
    if tables.next().is_some() {
        return;
    }
    let (
        es,
        mut ids,
        mut rs,
        mut ms,
        mut xs,
        mut vs,
        mut ws,
        mut fs,
        mut ts,
        mut pf,
        mut mats,
        mut gs,
        mut slots,
    ) = table;
    if es.len() != store.len() {
        return;
    }
    let only_the_bundle = es.first().is_some_and(|&e| {
        entities
            .get_spawned(e)
            .is_ok_and(|at| archetypes[at.archetype_id].component_count() == PARTICLE_COMPONENTS)
    });
    if !only_the_bundle {
        return;
    }
    let Some(from) = rows_by_slot(&slots[..]) else {
        return;
    };
    permute(ids.bypass_change_detection(), &from);
    permute(rs.bypass_change_detection(), &from);
    permute(ms.bypass_change_detection(), &from);
    permute(xs.bypass_change_detection(), &from);
    permute(vs.bypass_change_detection(), &from);
    permute(ws.bypass_change_detection(), &from);
    permute(fs.bypass_change_detection(), &from);
    permute(ts.bypass_change_detection(), &from);
    permute(pf.bypass_change_detection(), &from);
    permute(mats.bypass_change_detection(), &from);
    permute(gs.bypass_change_detection(), &from);
    for (k, s) in slots.bypass_change_detection().iter_mut().enumerate() {
        s.0 = k as u32;
    }
    store.entity.copy_from_slice(es);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_by_slot_inverts_a_permutation_and_refuses_anything_else() {
        let s = |v: &[u32]| v.iter().map(|&x| Slot(x)).collect::<Vec<_>>();
        assert_eq!(rows_by_slot(&s(&[2, 0, 1])), Some(vec![1, 2, 0]));
        assert_eq!(rows_by_slot(&s(&[0, 1, 2])), None, "already in order");
        assert_eq!(rows_by_slot(&s(&[0, 0, 2])), None, "a slot twice");
        assert_eq!(rows_by_slot(&s(&[0, 5, 1])), None, "a slot out of range");
        let mut v = [10, 20, 30];
        permute(&mut v, &[1, 2, 0]);
        assert_eq!(v, [20, 30, 10]);
    }
}
