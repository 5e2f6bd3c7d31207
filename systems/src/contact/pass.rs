//! The LSD contact passes over the dense store: particle–particle pairs and
//! particle–wall entries, in parallel, writing per-contact results; then the
//! deterministic gather of those results into per-particle forces and body loads.

pub use super::pair_pass::pair_pass;
pub use super::wall_pass::wall_pass;
use crate::neighbour::list::{PairList, PairResult};
use crate::neighbour::walls::WallList;
use crate::store::ParticleStore;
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
    /// Sum each row's pair results in the pair pass ([`PairList::row_sum`]); only when
    /// no later pass (cohesion) changes the results.
    pub row_sums: bool,
    /// The Hertz–Mindlin law instead of LSD ([`super::hertz`]).
    pub hertz: bool,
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
    assert_eq!(radius.len(), n, "ParticleStore arrays differ in length");
    let row_sums = (pairs.row_sum.len() == n).then_some(&pairs.row_sum);
    // The row ranges below are read without per-access bounds checks; these checks, once
    // per pass, make that sound: each row's pairs lie within the per-pair arrays, each
    // column's entries within col_pair (the column's pair indices stay checked), and each
    // particle's wall entries within the wall arrays.
    if has_pairs {
        // ranges that do not run backwards and end within `len`
        let reach = |starts: &[u32], len: usize| {
            starts.windows(2).all(|w| w[0] <= w[1])
                && starts.last().is_none_or(|&r| r as usize <= len)
        };
        let per_pair = pairs.result.len().min(if couples {
            pairs.couple.len()
        } else {
            usize::MAX
        });
        assert!(
            reach(&pairs.row_start, per_pair)
                && pairs.col_start.len() == n + 1
                && reach(&pairs.col_start, pairs.col_pair.len()),
            "the pair list's arrays are shorter than its rows or columns"
        );
    }
    if has_walls {
        let per_entry = [
            walls.force.len(),
            walls.torque.len(),
            walls.normal_force.len(),
        ]
        .into_iter()
        .chain(couples.then_some(walls.couple.len()))
        .min()
        .unwrap_or(0);
        assert!(
            walls.row_start.iter().all(|&r| r as usize <= per_entry),
            "the wall list's arrays are shorter than its rows"
        );
    }
    if let (Some(sums), true) = (row_sums, has_pairs && !pairs.touching_pairs.is_empty()) {
        gather_listed(store, pairs, walls, sums, couples, has_walls);
        return;
    }
    // One pass over each particle's row, column and wall entries for all the sums; each
    // sum in a fixed order (row, column, walls), the couples too.
    // SAFETY (every unchecked access in `one`): i < n, the rows' and columns' ranges
    // within their arrays, as checked above.
    let one = |i: usize, with_couple: bool| unsafe {
        let (mut fs, mut ts, mut ns, mut cs) = (Vec3::ZERO, Vec3::ZERO, 0.0, Vec3::ZERO);
        if has_pairs {
            let mut moments = Vec3::ZERO;
            let row = pairs.row(i);
            if let Some(r) = row_sums.map(|sums| &sums[i]) {
                (fs, moments, ns) = (r.force, r.moment, r.normal_force);
            } else {
                for r in pairs.result.get_unchecked(row.clone()) {
                    fs += r.force;
                    moments += r.moment;
                    ns += r.normal_force;
                }
            }
            if with_couple {
                for c in pairs.couple.get_unchecked(row) {
                    cs += *c;
                }
            }
            let col = *pairs.col_start.get_unchecked(i) as usize
                ..*pairs.col_start.get_unchecked(i + 1) as usize;
            for &k in pairs.col_pair.get_unchecked(col) {
                let r = &pairs.result[k as usize];
                fs -= r.force;
                moments += r.moment;
                ns += r.normal_force;
                if with_couple {
                    cs -= pairs.couple[k as usize];
                }
            }
            ts += *radius.get_unchecked(i) * moments;
        }
        if has_walls {
            for k in walls.row(i) {
                fs += *walls.force.get_unchecked(k);
                ts += *walls.torque.get_unchecked(k);
                ns += *walls.normal_force.get_unchecked(k);
                if with_couple {
                    cs += *walls.couple.get_unchecked(k);
                }
            }
        }
        (fs, ts, ns, cs)
    };
    if couples {
        (force, torque, normal_force, couple)
            .into_par_iter()
            .enumerate()
            .with_min_len(512)
            .for_each(|(i, (f, t, nf, c))| (*f, *t, *nf, *c) = one(i, true));
    } else {
        (force, torque, normal_force)
            .into_par_iter()
            .enumerate()
            .with_min_len(512)
            .for_each(|(i, (f, t, nf))| (*f, *t, *nf, _) = one(i, false));
    }
}

/// [`gather`] when the pair pass left each row's sum and listed the touching pairs: the
/// rows' sums (and couples) in parallel, then one serial scatter of the touching pairs to
/// their partners in pair order, then the radii and the walls in parallel. The column
/// entries it skips are the separated pairs, whose results and couples are +0, and the
/// sums (which start at +0 and so are never −0) do not change by adding ±0: the same
/// sums, bit for bit, as the gather through the columns.
fn gather_listed(
    store: &mut ParticleStore,
    pairs: &PairList,
    walls: &WallList,
    sums: &[PairResult],
    couples: bool,
    has_walls: bool,
) {
    let (force, torque, couple) = (&mut store.force, &mut store.torque, &mut store.couple);
    let (normal_force, radius) = (&mut store.normal_force, &store.radius);
    // the rows: force, moment (kept in torque until the radius multiplies it), normal
    // force and the row's couples
    let row_couple = |i: usize| {
        let mut cs = Vec3::ZERO;
        for c in &pairs.couple[pairs.row(i)] {
            cs += *c;
        }
        cs
    };
    // the rows' couples summed by the pair and rolling passes, or summed here; the same
    // bits: the separated pairs' couples they leave out are +0
    let couple_sums = (pairs.couple_row_sum.len() == sums.len()).then_some(&pairs.couple_row_sum);
    let seed = |i: usize, f: &mut Vec3, m: &mut Vec3, nf: &mut f64| {
        let r = &sums[i];
        (*f, *m, *nf) = (r.force, r.moment, r.normal_force);
    };
    if couples {
        (&mut *force, &mut *torque, &mut *normal_force, &mut *couple)
            .into_par_iter()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (f, m, nf, c))| {
                seed(i, f, m, nf);
                *c = couple_sums.map_or_else(|| row_couple(i), |sums| sums[i]);
            });
    } else {
        (&mut *force, &mut *torque, &mut *normal_force)
            .into_par_iter()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (f, m, nf))| seed(i, f, m, nf));
    }
    // the columns: each touching pair at its partner, in increasing pair index (the
    // order of every column of col_pair); one task per range of partners, each reading
    // every listed pair and keeping those whose partner is in its range, so any split
    // gives each partner the same sum
    let listed = &pairs.touching_pairs;
    let per_pair = [pairs.partner.len(), pairs.result.len()]
        .into_iter()
        .chain(couples.then_some(pairs.couple.len()))
        .min()
        .unwrap_or(0);
    assert!(
        listed
            .iter()
            .flatten()
            .all(|&(k, _)| (k as usize) < per_pair),
        "a listed touching pair is beyond the pair list"
    );
    let n = force.len();
    assert!(
        torque.len() == n && normal_force.len() == n && (!couples || couple.len() == n),
        "ParticleStore arrays differ in length"
    );
    let scatter = |j0: usize, f: &mut [Vec3], m: &mut [Vec3], nf: &mut [f64], c: &mut [Vec3]| {
        let len = f.len();
        for &(k, _) in listed.iter().flatten() {
            let k = k as usize;
            // SAFETY (each unchecked access): k is within the per-pair arrays (checked
            // above), o below the range's length, which f, m, nf and (with couples) c share.
            unsafe {
                let o = (*pairs.partner.get_unchecked(k) as usize).wrapping_sub(j0);
                if o >= len {
                    continue;
                }
                let r = pairs.result.get_unchecked(k);
                *f.get_unchecked_mut(o) -= r.force;
                *m.get_unchecked_mut(o) += r.moment;
                *nf.get_unchecked_mut(o) += r.normal_force;
                if couples {
                    *c.get_unchecked_mut(o) -= *pairs.couple.get_unchecked(k);
                }
            }
        }
    };
    let per = scatter_range_len(n);
    let parts = force
        .par_chunks_mut(per)
        .zip(torque.par_chunks_mut(per))
        .zip(normal_force.par_chunks_mut(per))
        .enumerate();
    if couples {
        parts
            .zip(couple.par_chunks_mut(per))
            .for_each(|((p, ((f, m), nf)), c)| scatter(p * per, f, m, nf, c));
    } else {
        parts.for_each(|(p, ((f, m), nf))| scatter(p * per, f, m, nf, &mut []));
    }
    // the radii, then the walls
    let finish = |i: usize, f: &mut Vec3, t: &mut Vec3, nf: &mut f64, mut c: Option<&mut Vec3>| {
        // zero plus the product, not the product alone: a −0 component becomes +0, as it
        // does in the column gather, so that the two gathers stay bit-identical
        let mut ts = Vec3::ZERO;
        ts += radius[i] * *t;
        if has_walls {
            for k in walls.row(i) {
                *f += walls.force[k];
                ts += walls.torque[k];
                *nf += walls.normal_force[k];
                if let Some(c) = c.as_deref_mut() {
                    *c += walls.couple[k];
                }
            }
        }
        *t = ts;
    };
    if couples {
        (force, torque, normal_force, couple)
            .into_par_iter()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (f, t, nf, c))| finish(i, f, t, nf, Some(c)));
    } else {
        (force, torque, normal_force)
            .into_par_iter()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (f, t, nf))| finish(i, f, t, nf, None));
    }
}

/// The length of each range of particles that a scatter over a list gives one task: the
/// particles split evenly over the worker threads (at most eight ranges). The ranges
/// change the work per task, never a sum: each particle still takes its entries in
/// list order.
pub(crate) fn scatter_range_len(n: usize) -> usize {
    n.div_ceil(rayon::current_num_threads().clamp(1, 8)).max(1)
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
