//! The per-step pass over the ECS particles that the neighbour stage starts with: copy
//! the kinematic state into the store, start each force at the particle's weight, and
//! find the largest displacement since the last build, non-finite states and escapes.
//! It runs in parallel over bevy's table slices; what it finds is reduced to a few
//! flags, and the rare cases (a non-finite state, particles outside the domain) are
//! then resolved by a serial pass in the ECS order, as a serial loop would have.

use super::system::ParticleStateQuery;
use crate::resources::Domain;
use crate::store::{DisjointSlice, ParticleStore};
use crate::Vec3;
use rayon::prelude::*;
use wide::f64x4;

/// Particles per parallel task.
const MIN_PARTICLES_PER_TASK: usize = 1024;

/// What the refresh pass found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefreshFindings {
    /// Largest squared displacement since the last build, m².
    pub max_disp2: f64,
    /// Whether every particle's slot holds it in the store (else the store is stale).
    pub consistent: bool,
    /// Whether some position or velocity is not finite.
    pub non_finite: bool,
    /// Whether some particle lies outside the domain.
    pub outside: bool,
}

impl RefreshFindings {
    fn merge(self, o: Self) -> Self {
        RefreshFindings {
            max_disp2: self.max_disp2.max(o.max_disp2),
            consistent: self.consistent && o.consistent,
            non_finite: self.non_finite || o.non_finite,
            outside: self.outside || o.outside,
        }
    }

    fn empty() -> Self {
        RefreshFindings {
            consistent: true,
            ..Default::default()
        }
    }
}

/// Sets every particle's force to its weight `m g` and its torque to zero and, while
/// `copy` holds, copies position, velocity and spin into the store at the particle's
/// slot (only where the store's entity at that slot is the particle, so slots are
/// written once each). The force writes bypass change detection, as the integrators'.
pub fn refresh_pass(
    particles: &mut ParticleStateQuery,
    store: &mut ParticleStore,
    gravity: Vec3,
    domain: &Domain,
    copy: bool,
) -> RefreshFindings {
    let len = store.len();
    let ParticleStore {
        entity,
        pos,
        vel,
        omega,
        pos_at_build,
        sphere,
        radius,
        ..
    } = store;
    if sphere.len() != len {
        *sphere = vec![f64x4::ZERO; len];
    }
    let (entity, pos_at_build, radius) = (&*entity, &*pos_at_build, &*radius);
    let sphere = DisjointSlice::new(sphere);
    let pos = DisjointSlice::new(pos);
    let vel = DisjointSlice::new(vel);
    let omega = DisjointSlice::new(omega);
    let mut found = RefreshFindings::empty();
    match particles.contiguous_iter_mut() {
        Ok(tables) => {
            for (es, _, slots, xs, vs, ws, _, ms, _, mut fs, mut ts) in tables {
                let (fs, ts) = (fs.bypass_change_detection(), ts.bypass_change_detection());
                let table = (es, &*slots, xs, vs, ws, ms, fs, ts)
                    .into_par_iter()
                    .with_min_len(MIN_PARTICLES_PER_TASK)
                    .fold(
                        RefreshFindings::empty,
                        |acc, (e, slot, x, v, w, m, f, t)| {
                            f.0 = m.mass * gravity;
                            t.0 = Vec3::ZERO;
                            let s = slot.0 as usize;
                            let mine = copy && s < len && entity[s] == *e;
                            if mine {
                                // SAFETY: slot s holds entity e only, so no other item writes s.
                                unsafe {
                                    pos.write(s, x.0);
                                    sphere.write(s, ParticleStore::pack_sphere(x.0, radius[s]));
                                    vel.write(s, v.0);
                                    omega.write(s, w.0);
                                }
                            }
                            let disp2 = if mine {
                                (x.0 - pos_at_build[s]).length_squared()
                            } else {
                                0.0
                            };
                            acc.merge(RefreshFindings {
                                max_disp2: disp2,
                                consistent: mine,
                                non_finite: !(x.0.is_finite() & v.0.is_finite()),
                                outside: !domain.contains(x.0),
                            })
                        },
                    )
                    .reduce(RefreshFindings::empty, RefreshFindings::merge);
                found = found.merge(table);
            }
        }
        Err(_) => {
            for (e, _, slot, x, v, w, _, m, _, mut f, mut t) in particles.iter_mut() {
                f.0 = m.mass * gravity;
                t.0 = Vec3::ZERO;
                let s = slot.0 as usize;
                let mine = copy && s < len && entity[s] == e;
                if mine {
                    // SAFETY: serial loop.
                    unsafe {
                        pos.write(s, x.0);
                        sphere.write(s, ParticleStore::pack_sphere(x.0, radius[s]));
                        vel.write(s, v.0);
                        omega.write(s, w.0);
                    }
                }
                found = found.merge(RefreshFindings {
                    max_disp2: if mine {
                        (x.0 - pos_at_build[s]).length_squared()
                    } else {
                        0.0
                    },
                    consistent: mine,
                    non_finite: !(x.0.is_finite() & v.0.is_finite()),
                    outside: !domain.contains(x.0),
                });
            }
        }
    }
    found.consistent &= copy;
    found
}
