//! The LSD contact passes over the dense store: particle–particle pairs and
//! particle–wall entries, in parallel, writing per-contact results; then the
//! deterministic gather of those results into per-particle forces and body loads.

use super::lsd::{contact_velocity, normal_force_magnitude, tangential_force, TangentialLaw};
pub use super::wall_pass::wall_pass;
use crate::material::PairTable;
use crate::neighbour::list::{PairList, PairResult};
use crate::neighbour::walls::WallList;
use crate::store::{DisjointSlice, ParticleStore};
use crate::walls::{BodyLoad, WallStore};
use crate::Vec3;
use rayon::prelude::*;

/// Options of the LSD passes.
#[derive(Clone, Copy, Debug)]
pub struct LsdOptions {
    /// Time step used to advance tangential springs (0 while priming), s.
    pub spring_dt: f64,
    /// Clamp the damped normal force at zero.
    pub clamp_tension: bool,
}

/// Rows per parallel task: fixed, so results do not depend on the number of threads.
const ROWS_PER_TASK: usize = 128;

/// The LSD pass over all candidate pairs. Returns the largest overlap over the smaller
/// diameter of its pair, 2 min(Ri, Rj).
pub fn pair_pass(
    store: &ParticleStore,
    list: &mut PairList,
    table: &PairTable,
    opt: LsdOptions,
) -> f64 {
    let rows = list.rows();
    if rows == 0 {
        return 0.0;
    }
    let row_start = &list.row_start;
    let partner = &list.partner;
    let spring = DisjointSlice::new(&mut list.spring);
    let touching = DisjointSlice::new(&mut list.touching);
    let damping = &list.damping;
    let result = DisjointSlice::new(&mut list.result);
    let tasks = rows.div_ceil(ROWS_PER_TASK);
    (0..tasks)
        .into_par_iter()
        .map(|t| {
            let mut max_ratio = 0.0f64;
            let r0 = t * ROWS_PER_TASK;
            let r1 = (r0 + ROWS_PER_TASK).min(rows);
            for i in r0..r1 {
                let (xi, vi, wi, ri) =
                    (store.pos[i], store.vel[i], store.omega[i], store.radius[i]);
                let mat_i = store.material[i];
                for k in row_start[i] as usize..row_start[i + 1] as usize {
                    let j = partner[k] as usize;
                    let rj = store.radius[j];
                    let d = store.pos[j] - xi;
                    let rsum = ri + rj;
                    let dist2 = d.length_squared();
                    // SAFETY: pair k belongs to row i, which only this task visits.
                    unsafe {
                        if dist2 >= rsum * rsum {
                            if *touching.get_mut(k) {
                                touching.write(k, false);
                                spring.write(k, Vec3::ZERO);
                            }
                            // zeros keep the gather branch-free
                            result.write(k, PairResult::default());
                            continue;
                        }
                        let dist = dist2.sqrt();
                        let n = if dist > 1e-12 * rsum {
                            d * (1.0 / dist)
                        } else {
                            Vec3::Z
                        };
                        let overlap = rsum - dist;
                        // overlap over the smaller diameter, as the guards are documented
                        max_ratio = max_ratio.max(overlap / (2.0 * ri.min(rj)));
                        let p = table.get(mat_i, store.material[j]);
                        let cn = damping[k];
                        let v = contact_velocity(vi, store.vel[j], wi, store.omega[j], ri, rj, n);
                        let vn = v.dot(n);
                        let vt = v - vn * n;
                        let fn_mag =
                            normal_force_magnitude(p.kn, cn, overlap, vn, opt.clamp_tension);
                        let law = TangentialLaw {
                            kt: p.kt,
                            ct: p.ct_over_cn * cn,
                            mu: p.mu,
                        };
                        let s = spring.get_mut(k);
                        let ft = tangential_force(s, n, vt, opt.spring_dt, &law, fn_mag);
                        touching.write(k, true);
                        result.write(
                            k,
                            PairResult {
                                force: ft - fn_mag * n,
                                moment: n.cross(ft),
                                normal_force: fn_mag.abs(),
                            },
                        );
                    }
                }
            }
            max_ratio
        })
        .reduce(|| 0.0, f64::max)
}

/// Sums the per-contact results (zero for pairs not touching) into `store.force`,
/// `store.torque` and `store.normal_force` in a fixed order (row pairs, then column
/// pairs, then walls), so the result is the same for any number of threads. When the
/// rolling couples are on, their sum goes to `store.couple` (else it is left empty).
pub fn gather(store: &mut ParticleStore, pairs: &PairList, walls: &WallList) {
    let n = store.force.len();
    let has_pairs = pairs.rows() == n;
    let has_walls = walls.row_start.len() == n + 1;
    let couples = pairs.couple.len() == pairs.len() && (has_pairs || has_walls);
    if couples {
        store.couple.resize(n, Vec3::ZERO);
    } else {
        store.couple.clear();
    }
    let ParticleStore {
        force,
        torque,
        couple,
        normal_force,
        radius,
        ..
    } = store;
    let radius = &*radius;
    let sum_couple = |i: usize| {
        let mut cs = Vec3::ZERO;
        if has_pairs {
            for k in pairs.row(i) {
                cs += pairs.couple[k];
            }
            for q in pairs.col_start[i] as usize..pairs.col_start[i + 1] as usize {
                cs -= pairs.couple[pairs.col_pair[q] as usize];
            }
        }
        if has_walls {
            for k in walls.row(i) {
                cs += walls.couple[k];
            }
        }
        cs
    };
    (force, torque, normal_force)
        .into_par_iter()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, (f, t, nf))| {
            let (mut fs, mut ts, mut ns) = (Vec3::ZERO, Vec3::ZERO, 0.0);
            if has_pairs {
                let mut moments = Vec3::ZERO;
                for r in &pairs.result[pairs.row(i)] {
                    fs += r.force;
                    moments += r.moment;
                    ns += r.normal_force;
                }
                let col = pairs.col_start[i] as usize..pairs.col_start[i + 1] as usize;
                for &k in &pairs.col_pair[col] {
                    let r = &pairs.result[k as usize];
                    fs -= r.force;
                    moments += r.moment;
                    ns += r.normal_force;
                }
                ts += radius[i] * moments;
            }
            if has_walls {
                for k in walls.row(i) {
                    fs += walls.force[k];
                    ts += walls.torque[k];
                    ns += walls.normal_force[k];
                }
            }
            *f = fs;
            *t = ts;
            *nf = ns;
        });
    if couples {
        couple
            .par_iter_mut()
            .enumerate()
            .with_min_len(512)
            .for_each(|(i, c)| *c = sum_couple(i));
    }
}

/// Sums the reactions of every wall entry into each body's load (sequential, fixed order).
pub fn body_loads(walls: &mut WallStore, list: &WallList) {
    for l in walls.load.iter_mut() {
        *l = BodyLoad::default();
    }
    for k in 0..list.len() {
        if !list.touching(k) {
            continue;
        }
        let load = &mut walls.load[list.wall[k] as usize];
        load.force -= list.force[k];
        load.torque += list.body_torque[k] - list.couple[k];
    }
    for (l, v) in walls.load.iter_mut().zip(&walls.velocity) {
        l.power = -(l.force.dot(v.linear) + l.torque.dot(v.angular));
    }
}
