//! Linear cohesion (eq. 1.19–1.20) added on top of the LSD results (the `Extra` contact
//! stage), for particle pairs and particle–wall contacts; rolling resistance, the other
//! extra term, is in [`super::rolling_pass`].

use super::rolling::cohesive_pull;
use crate::material::PairTable;
use crate::neighbour::list::PairList;
use crate::neighbour::walls::WallList;
use crate::store::{DisjointSlice, ParticleStore};
use crate::walls::query::{sphere_wall_hits, WallHit, WallScratch};
use crate::walls::WallStore;

use rayon::prelude::*;

/// Rows per parallel task (fixed, so results do not depend on the thread count).
const ROWS_PER_TASK: usize = 128;

// `k` indexes both the pair arrays and the disjoint writes.
#[allow(clippy::needless_range_loop)]
/// Adds the cohesive pull to every candidate pair within its cohesive zone, and to
/// particle–wall contacts with the wall material's `kc,n`, `σc0`, `σc1`.
pub fn cohesion_pass(
    store: &ParticleStore,
    pairs: &mut PairList,
    walls_list: &mut WallList,
    walls: &WallStore,
    table: &PairTable,
) {
    // the pulls change the pair results after the pair pass summed the rows
    pairs.row_sum.clear();
    pairs.couple_row_sum.clear();
    if pairs.cohesion.len() != pairs.len() {
        pairs.cohesion = vec![0.0; pairs.len()];
    }
    let rows = pairs.rows();
    let (row_start, partner) = (&pairs.row_start, &pairs.partner);
    let result = DisjointSlice::new(&mut pairs.result);
    let cohesion = DisjointSlice::new(&mut pairs.cohesion);
    (0..rows.div_ceil(ROWS_PER_TASK))
        .into_par_iter()
        .for_each(|t| {
            for i in t * ROWS_PER_TASK..((t + 1) * ROWS_PER_TASK).min(rows) {
                let (xi, ri, mi) = (store.pos[i], store.radius[i], store.material[i]);
                let zi = table.cohesive_zone(mi, ri);
                for k in row_start[i] as usize..row_start[i + 1] as usize {
                    let j = partner[k] as usize;
                    let kc = table.get(mi, store.material[j]).kc_n;
                    let d = store.pos[j] - xi;
                    let dist = d.length();
                    let zone = zi + table.cohesive_zone(store.material[j], store.radius[j]);
                    let pull = if kc != 0.0 && dist > 0.0 {
                        cohesive_pull(kc, ri + store.radius[j] - dist, zone)
                    } else {
                        0.0
                    };
                    // SAFETY: pair k belongs to row i, which only this task visits.
                    unsafe {
                        cohesion.write(k, pull);
                        if pull > 0.0 {
                            result.get_mut(k).force += pull * (d / dist);
                        }
                    }
                }
            }
        });
    if walls_list.cohesion.len() != walls_list.len() {
        walls_list.cohesion = vec![0.0; walls_list.len()];
    }
    let WallList {
        particle,
        wall,
        force,
        body_torque,
        cohesion,
        ..
    } = walls_list;
    (&*particle, &*wall, force, body_torque, cohesion)
        .into_par_iter()
        .with_min_len(128)
        .for_each_init(
            || (WallScratch::default(), Vec::<WallHit>::new()),
            |(scratch, hits), (&i, &w, f, bt, c)| {
                let (i, w) = (i as usize, w as usize);
                let wm = walls.material[w];
                let kc = table.get(wm, wm).kc_n;
                *c = 0.0;
                if kc == 0.0 {
                    return;
                }
                let zone = table.cohesive_zone(wm, store.radius[i]);
                sphere_wall_hits(
                    &walls.geometry[w],
                    store.pos[i],
                    store.radius[i],
                    zone,
                    scratch,
                    hits,
                );
                let origin = walls.velocity[w].origin;
                for h in hits.iter() {
                    let pull = cohesive_pull(kc, h.overlap, zone);
                    *f += pull * h.normal;
                    *bt += (h.point - origin).cross(-pull * h.normal);
                    *c += pull;
                }
            },
        );
}
