//! The LSD pass over particle–wall entries: every contact of a particle with a body
//! (one for an analytic wall, up to four for a mesh), with the wall as infinite mass and
//! the wall velocity at the contact point including the body's rotation.

use super::lsd::{
    contact_torque, contact_velocity, normal_force_magnitude, tangential_force, TangentialLaw,
};
use super::pass::LsdOptions;
use crate::material::PairTable;
use crate::neighbour::walls::{WallHistory, WallList};
use crate::store::ParticleStore;
use crate::walls::query::{sphere_wall_hits, WallHit, WallScratch, MAX_WALL_CONTACTS};
use crate::walls::WallStore;
use crate::Vec3;
use rayon::prelude::*;

/// Results of one entry for the step.
struct EntryResult {
    force: Vec3,
    torque: Vec3,
    body_torque: Vec3,
    normal_force: f64,
    max_ratio: f64,
}

/// The LSD pass over all particle–wall entries. Returns the largest overlap / radius.
pub fn wall_pass(
    store: &ParticleStore,
    list: &mut WallList,
    walls: &WallStore,
    table: &PairTable,
    opt: LsdOptions,
) -> f64 {
    let WallList {
        particle,
        wall,
        history,
        force,
        torque,
        couple,
        body_torque,
        normal_force,
        ..
    } = list;
    (&*particle, &*wall, history, force)
        .into_par_iter()
        .zip((torque, couple, body_torque, normal_force).into_par_iter())
        .with_min_len(128)
        .map_init(
            || {
                (
                    WallScratch::default(),
                    Vec::<WallHit>::with_capacity(MAX_WALL_CONTACTS),
                )
            },
            |(scratch, hits), ((&i, &w, h, f), (tq, cp, bt, nf))| {
                *cp = Vec3::ZERO;
                let r = entry(
                    store, i as usize, w as usize, h, walls, table, opt, scratch, hits,
                );
                *f = r.force;
                *tq = r.torque;
                *bt = r.body_torque;
                *nf = r.normal_force;
                r.max_ratio
            },
        )
        .reduce(|| 0.0, f64::max)
}

/// All contacts of particle `i` with body `w`; updates the entry's history.
#[allow(clippy::too_many_arguments)]
#[inline]
fn entry(
    store: &ParticleStore,
    i: usize,
    w: usize,
    history: &mut WallHistory,
    walls: &WallStore,
    table: &PairTable,
    opt: LsdOptions,
    scratch: &mut WallScratch,
    hits: &mut Vec<WallHit>,
) -> EntryResult {
    let (xi, ri) = (store.pos[i], store.radius[i]);
    sphere_wall_hits(&walls.geometry[w], xi, ri, 0.0, scratch, hits);
    let mut out = EntryResult {
        force: Vec3::ZERO,
        torque: Vec3::ZERO,
        body_torque: Vec3::ZERO,
        normal_force: 0.0,
        max_ratio: 0.0,
    };
    let old = *history;
    let mut taken = [false; MAX_WALL_CONTACTS];
    let mut new = WallHistory::default();
    if hits.is_empty() {
        *history = new;
        return out;
    }
    let p = table.get(store.material[i], walls.material[w]);
    let cn = 2.0 * p.gamma * (p.kn / store.inv_mass[i]).sqrt();
    let law = TangentialLaw {
        kt: p.kt,
        ct: p.ct_over_cn * cn,
        mu: p.mu,
    };
    let body = walls.velocity[w];
    for hit in hits.iter().filter(|h| h.overlap > 0.0) {
        let n = hit.normal;
        let mut spring = if old.count == 1 && hits.len() == 1 {
            old.spring[0]
        } else {
            old.take_nearest(n, &mut taken)
        };
        let vw = body.at(hit.point);
        let v = contact_velocity(store.vel[i], vw, store.omega[i], Vec3::ZERO, ri, 0.0, n);
        let vn = v.dot(n);
        let vt = v - vn * n;
        let fn_mag = normal_force_magnitude(p.kn, cn, hit.overlap, vn, opt.clamp_tension);
        let ft = tangential_force(&mut spring, n, vt, opt.spring_dt, &law, fn_mag);
        let f = ft - fn_mag * n;
        out.force += f;
        out.torque += contact_torque(ri, n, ft);
        out.body_torque += (hit.point - body.origin).cross(-f);
        out.normal_force += fn_mag.abs();
        out.max_ratio = out.max_ratio.max(hit.overlap / ri);
        let c = new.count as usize;
        new.normal[c] = n;
        new.spring[c] = spring;
        new.count += 1;
    }
    *history = new;
    out
}
