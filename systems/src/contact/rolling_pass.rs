//! The rolling-resistance pass (the `Extra` contact stage, after cohesion): a couple on
//! every touching pair and particle–wall entry, by the run's [`RollingModel`].
//!
//! Constant torque (thesis eq. 1.22–1.23): each contact's couple is capped so that the
//! couples of a particle together never reverse its spin relative to a neighbour: the
//! cap that would stop the relative spin of contact k in one step is shared among the
//! rolling contacts of both particles, `|Ck| ≤ |ωr| / (dt (n_i/I_i + n_j/I_j))` with
//! `n_i` the touching contacts of i. With one contact each this is the full stop; with
//! several, their sum stops a particle spinning against resting neighbours exactly
//! (tests/rolling_models.rs). EPSD: [`super::epsd`], its springs kept as contact history
//! in [`PairList::rolling_spring`] and [`WallHistory::rolling`].
//!
//! [`WallHistory::rolling`]: crate::neighbour::walls::WallHistory::rolling

use super::ct_lanes::{ct_cap_lanes, ct_pair_lanes};
use super::epsd::{
    driving_spin, epsd_couple, rolling_damping, rolling_stiffness, side_rolling_inertia, EpsdLaw,
};
use super::epsd_lanes::epsd_pair_lanes;
use super::lanes::LANES;
use super::pair_pass::{num4, vec4};
use super::pass::scatter_range_len;
use super::rolling::{rolling_couple, wall_secant_kn};
use super::rolling_lanes::RollingPairLanes;
use crate::material::{PairParams, PairTable};
use crate::neighbour::list::PairList;
use crate::neighbour::walls::WallList;
use crate::resources::{RollingModel, RollingNormalForce, RollingSettings};
use crate::store::{DisjointSlice, ParticleStore};
use crate::walls::WallStore;
use crate::Vec3;
use rayon::prelude::*;

/// Rows per parallel task (fixed, so results do not depend on the thread count).
const ROWS_PER_TASK: usize = 128;

/// What one contact's couple depends on, besides its spring.
struct RollingContact {
    /// Contact normal (i → j, or particle → wall).
    n: Vec3,
    /// ωi − ωj (or − the wall's spin).
    rel_spin: Vec3,
    /// Reduced radius R* (the particle's radius against a wall).
    r_star: f64,
    /// The limit `R* (μr |Fn| + μr,c |Fc|)`, N·m.
    limit: f64,
    /// `n_i/I_i + n_j/I_j` (constant torque's shared cap).
    shared_inv_inertia: f64,
    /// Reduced rolling inertia Ir (EPSD damping).
    rolling_inertia: f64,
    /// Normal stiffness (the LSD kn, or the Hertz secant stiffness), N/m.
    kn: f64,
}

/// The couple on i of one contact by the run's model, advancing `spring` under EPSD.
#[inline]
fn contact_couple(
    s: &RollingSettings,
    p: &PairParams,
    c: &RollingContact,
    spring: &mut Vec3,
    dt: f64,
) -> Vec3 {
    let w = driving_spin(c.rel_spin, c.n, s.include_twist);
    match s.model {
        RollingModel::ConstantTorque => rolling_couple(c.limit, w, c.shared_inv_inertia, dt),
        RollingModel::Epsd(e) => {
            let kr = rolling_stiffness(e.stiffness_factor, c.kn, p.mu_r, c.r_star);
            let law = EpsdLaw {
                kr,
                cr: rolling_damping(e.damping_ratio, c.rolling_inertia, kr),
                limit: c.limit,
            };
            epsd_couple(spring, c.n, w, &law, s.include_twist, dt)
        }
    }
}

/// The pair's LSD kn, or with `hertz` its Hertz–Mindlin factor (4/3) E* (what
/// [`secant_kn`] scales).
#[inline]
pub(crate) fn kn_or_factor(p: &PairParams, hertz: bool) -> f64 {
    if hertz {
        p.hertz_kn_factor
    } else {
        p.kn
    }
}

/// The normal force of the limit: the whole `|Fn|` or its elastic part.
#[inline]
fn limit_force(s: &RollingSettings, total: f64, elastic: f64) -> f64 {
    match s.normal_force {
        RollingNormalForce::Total => total,
        RollingNormalForce::Elastic => elastic.max(0.0),
    }
}

/// Touching contacts (pairs and wall entries) of every particle, at least 1, as the
/// factor constant torque's shared cap takes, when the pair pass has not listed the
/// touching pairs (with cohesion; else [`listed_contact_counts`]). Each touching pair is
/// counted at both its particles by a scatter over the rows (a pair is read once, in
/// list order, where a gather over each particle's column would read it twice and at
/// random); the rows are split into a few fixed chunks, one tally each, summed at the
/// end: integers, so the result does not depend on the split or the thread count.
fn contact_counts(pairs: &PairList, walls: &WallList, n: usize) -> Vec<f64> {
    let has_pairs = pairs.rows() == n;
    let has_walls = walls.row_start.len() == n + 1;
    let chunks = rayon::current_num_threads().clamp(1, 8);
    let rows_per_chunk = n.div_ceil(chunks).max(1);
    let tallies: Vec<Vec<u32>> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut tally = vec![0u32; n];
            let rows = (c * rows_per_chunk).min(n)..((c + 1) * rows_per_chunk).min(n);
            if has_pairs {
                for i in rows.clone() {
                    let row = pairs.row(i);
                    let mut own = 0u32;
                    for (&j, &touches) in
                        pairs.partner[row.clone()].iter().zip(&pairs.touching[row])
                    {
                        let t = u32::from(touches);
                        own += t;
                        tally[j as usize] += t;
                    }
                    tally[i] += own;
                }
            }
            if has_walls {
                for i in rows {
                    tally[i] += walls
                        .row(i)
                        .map(|k| u32::from(walls.touching(k)))
                        .sum::<u32>();
                }
            }
            tally
        })
        .collect();
    (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| f64::from(tallies.iter().map(|t| t[i]).sum::<u32>().max(1)))
        .collect()
}

/// [`contact_counts`] from the touching pairs the pair pass listed
/// (`PairList::touching_pairs`) and the wall entries: each listed pair counted at both its
/// particles, each touching wall entry at its particle. One task per range of particles
/// ([`scatter_range_len`]), each reading every listed pair and counting those of its
/// range: integers, so the split changes nothing.
fn listed_contact_counts(pairs: &PairList, walls: &WallList, n: usize) -> Vec<f64> {
    let has_walls = walls.row_start.len() == n + 1;
    let per = scatter_range_len(n);
    let mut counts = vec![0.0; n];
    counts.par_chunks_mut(per).enumerate().for_each(|(p, out)| {
        let (j0, len) = (p * per, out.len());
        let mut tally = vec![0u32; len];
        for &(k, i) in pairs.touching_pairs.iter().flatten() {
            let (oi, oj) = (
                (i as usize).wrapping_sub(j0),
                (pairs.partner[k as usize] as usize).wrapping_sub(j0),
            );
            if oi < len {
                tally[oi] += 1;
            }
            if oj < len {
                tally[oj] += 1;
            }
        }
        if has_walls {
            // the entries of particles j0..j0 + len (an entry's particle is its row)
            let entries = walls.row_start[j0] as usize..walls.row_start[j0 + len] as usize;
            for (h, &i) in walls.history[entries.clone()]
                .iter()
                .zip(&walls.particle[entries])
            {
                tally[i as usize - j0] += u32::from(h.count > 0);
            }
        }
        for (c, t) in out.iter_mut().zip(tally) {
            *c = f64::from(t.max(1));
        }
    });
    counts
}

/// Sets the rolling-resistance couple of every touching pair and wall entry (zero for
/// the rest) and, under EPSD, advances their rolling springs (zeroed when apart). With
/// `pairs_done` the pair pass has done the pairs already ([`pairs_in_lsd_pass`]) and
/// only the wall entries are left.
#[allow(clippy::too_many_arguments)]
pub fn rolling_pass(
    store: &ParticleStore,
    pairs: &mut PairList,
    walls_list: &mut WallList,
    walls: &WallStore,
    table: &PairTable,
    settings: &RollingSettings,
    dt: f64,
    pairs_done: bool,
) {
    let n = store.len();
    prepare_pair_arrays(pairs, settings);
    let counts = match (settings.model, pairs_done) {
        (RollingModel::ConstantTorque, true) => listed_contact_counts(pairs, walls_list, n),
        (RollingModel::ConstantTorque, false) => contact_counts(pairs, walls_list, n),
        (RollingModel::Epsd(_), _) => Vec::new(),
    };
    let count = |i: usize| counts.get(i).copied().unwrap_or(1.0);
    let side =
        |i: usize| side_rolling_inertia(store.inv_mass[i], store.inv_inertia[i], store.radius[i]);
    match (pairs_done, settings.model) {
        (false, _) => pair_couples(store, pairs, table, settings, dt, &count),
        (true, RollingModel::ConstantTorque) => cap_pair_couples(store, pairs, dt, &count),
        (true, RollingModel::Epsd(_)) => {}
    }
    let has_cohesion = walls_list.cohesion.len() == walls_list.len();
    let WallList {
        particle,
        wall,
        history,
        normal_force,
        elastic_normal_force,
        couple,
        cohesion,
        ..
    } = walls_list;
    let cohesion = &*cohesion;
    (
        &*particle,
        &*wall,
        history,
        &*normal_force,
        &*elastic_normal_force,
        couple,
    )
        .into_par_iter()
        .enumerate()
        .with_min_len(256)
        .for_each(|(k, (&i, &w, h, &nf, &ef, cp))| {
            let (i, w) = (i as usize, w as usize);
            *cp = Vec3::ZERO;
            if h.count == 0 {
                h.rolling = Vec3::ZERO;
                return;
            }
            let p = table.get(store.material[i], walls.material[w]);
            let fc = if has_cohesion { cohesion[k] } else { 0.0 };
            let ri = store.radius[i];
            let normal = h.mean_normal();
            let kn = wall_secant_kn(kn_or_factor(p, settings.hertz), settings.hertz, ri, ef);
            let c = RollingContact {
                n: normal,
                rel_spin: store.omega[i] - walls.velocity[w].angular,
                r_star: ri,
                limit: ri * (p.mu_r * limit_force(settings, nf, ef) + p.muc_r * fc),
                shared_inv_inertia: count(i) * store.inv_inertia[i],
                rolling_inertia: side(i),
                kn,
            };
            *cp = contact_couple(settings, p, &c, &mut h.rolling, dt);
        });
}

/// Allocates (zeroed) the pairs' couples and, under EPSD, their rolling springs (under
/// constant torque, their limits) when the list was rebuilt without them, and drops the
/// array the model does not use.
pub(crate) fn prepare_pair_arrays(pairs: &mut PairList, settings: &RollingSettings) {
    if pairs.couple.len() != pairs.len() {
        pairs.enable_couples();
    }
    match settings.model {
        RollingModel::Epsd(_) => {
            pairs.rolling_limit.clear();
            if pairs.rolling_spring.len() != pairs.len() {
                pairs.rolling_spring = vec![Vec3::ZERO; pairs.len()];
            }
        }
        RollingModel::ConstantTorque => {
            pairs.rolling_spring.clear();
            if pairs.rolling_limit.len() != pairs.len() {
                pairs.rolling_limit = vec![0.0; pairs.len()];
            }
        }
    }
}

/// Whether the pair pass does the pairs' rolling part itself (any rolling model without
/// cohesion: a pair's couple then needs nothing that a later pass writes, except
/// constant torque's counts of touching contacts), so that [`rolling_pass`] does only the
/// wall entries and, under constant torque, the pairs' cap ([`cap_pair_couples`]). Both
/// systems ask this one rule.
pub fn pairs_in_lsd_pass(settings: Option<&RollingSettings>, cohesion: bool) -> bool {
    !cohesion && settings.is_some()
}

/// The pair half of [`rolling_pass`], four touching pairs at a time
/// ([`super::ct_lanes`], [`super::epsd_lanes`]; bit for bit the scalar law of
/// [`contact_couple`] on the pair's frame, as their tests write it out).
/// `count(i)` is i's touching contacts (constant torque's shared cap).
fn pair_couples(
    store: &ParticleStore,
    pairs: &mut PairList,
    table: &PairTable,
    settings: &RollingSettings,
    dt: f64,
    count: &(impl Fn(usize) -> f64 + Sync),
) {
    let rows = pairs.rows();
    let (row_start, touching) = (&pairs.row_start, &pairs.touching);
    let lanes = PairCoupleLanes {
        store,
        table,
        settings,
        dt,
        count,
        partner: &pairs.partner,
        result: &pairs.result,
        cohesion: (pairs.cohesion.len() == pairs.len()).then_some(&pairs.cohesion),
        couple: DisjointSlice::new(&mut pairs.couple),
        springs: (pairs.rolling_spring.len() == pairs.partner.len())
            .then(|| DisjointSlice::new(&mut pairs.rolling_spring)),
    };
    (0..rows.div_ceil(ROWS_PER_TASK))
        .into_par_iter()
        .for_each(|t| {
            // Separated pairs get a zero couple (and spring); touching ones are queued
            // (branch-free: a branch on `touching` would be mispredicted for half the
            // candidates) and get theirs four at a time.
            let mut queue = [(0u32, 0u32); QUEUE];
            let mut queued = 0;
            for i in t * ROWS_PER_TASK..((t + 1) * ROWS_PER_TASK).min(rows) {
                let row = row_start[i] as usize..row_start[i + 1] as usize;
                for (k, &touches) in row.clone().zip(&touching[row]) {
                    // SAFETY: pair k belongs to row i, which only this task visits.
                    unsafe {
                        lanes.couple.write(k, Vec3::ZERO);
                        if let Some(springs) = &lanes.springs {
                            *springs.get_mut(k) *= f64::from(u8::from(touches));
                        }
                    }
                    queue[queued] = (k as u32, i as u32);
                    queued += usize::from(touches);
                    if queued == QUEUE {
                        // SAFETY: the queued pairs are rows of this task.
                        unsafe { lanes.run(&queue) };
                        queued = 0;
                    }
                }
            }
            // SAFETY: as above.
            unsafe { lanes.run(&queue[..queued]) };
        });
}

/// Constant torque's pairs when the pair pass has left each touching pair's driving spin
/// in `couple`, its limit in `rolling_limit` and the pair in `touching_pairs`
/// ([`pairs_in_lsd_pass`]): the cap, now that `count(i)` (i's touching contacts) is
/// known, four listed pairs at a time ([`ct_cap_lanes`], the second half of
/// [`ct_pair_lanes`]: bit for bit the couples [`pair_couples`] gives). Separated pairs
/// are not visited: the pair pass zeroes a pair's couple when it separates.
fn cap_pair_couples(
    store: &ParticleStore,
    pairs: &mut PairList,
    dt: f64,
    count: &(impl Fn(usize) -> f64 + Sync),
) {
    let PairList {
        partner,
        couple,
        rolling_limit,
        touching_pairs,
        couple_row_sum,
        ..
    } = pairs;
    let (partner, limit, inv_inertia) = (&*partner, &*rolling_limit, &store.inv_inertia);
    let couple = DisjointSlice::new(couple);
    // the rows' sums the pair pass zeroed (when it sums rows), each listed pair's capped
    // couple added at its row in list order: pair order within each row
    let rows = store.len();
    let row_sums = (couple_row_sum.len() == rows).then(|| DisjointSlice::new(couple_row_sum));
    // one list per task of the pair pass, each of its own rows' pairs: disjoint writes
    touching_pairs.par_iter().for_each(|listed| {
        for group in listed.chunks(LANES) {
            // a short last group repeats its first entry in the spare lanes
            let entry = |l: usize| group.get(l).copied().unwrap_or(group[0]);
            let ks: [usize; LANES] = std::array::from_fn(|l| entry(l).0 as usize);
            let is: [usize; LANES] = std::array::from_fn(|l| entry(l).1 as usize);
            let js: [usize; LANES] = std::array::from_fn(|l| partner[ks[l]] as usize);
            // SAFETY: pair k is listed by one task only (read here before this task
            // writes it below); `get_mut` checks the bound.
            let w = vec4(|l| unsafe { *couple.get_mut(ks[l]) });
            let capped = ct_cap_lanes(
                w,
                num4(|l| limit[ks[l]]),
                [num4(|l| count(is[l])), num4(|l| count(js[l]))],
                [num4(|l| inv_inertia[is[l]]), num4(|l| inv_inertia[js[l]])],
                dt,
            )
            .to_vecs();
            for (l, &k) in ks.iter().enumerate().take(group.len()) {
                // SAFETY: as above; row i of a listed pair is the listing task's alone, and
                // `write` and `get_mut` check the bounds.
                unsafe {
                    couple.write(k, capped[l]);
                    if let Some(sums) = &row_sums {
                        *sums.get_mut(is[l]) += capped[l];
                    }
                }
            }
        }
    });
}

/// [`secant_kn`] of four pairs (the same operations lane by lane).
#[inline]
pub(crate) fn secant_kn_lanes(
    kn_or_factor: wide::f64x4,
    hertz: bool,
    (ri, rj): (wide::f64x4, wide::f64x4),
    d: crate::contact::lanes::V3x4,
) -> wide::f64x4 {
    if !hertz {
        return kn_or_factor;
    }
    let rsum = ri + rj;
    let overlap = rsum - d.dot(d).sqrt();
    kn_or_factor * (ri * rj / rsum * overlap.max(wide::f64x4::ZERO)).sqrt()
}

/// Touching pairs queued before their couples are computed.
const QUEUE: usize = 64;

/// What the lanes of [`pair_couples`] read and write.
struct PairCoupleLanes<'a, C> {
    store: &'a ParticleStore,
    table: &'a PairTable,
    settings: &'a RollingSettings,
    dt: f64,
    count: &'a C,
    partner: &'a [u32],
    result: &'a [crate::neighbour::list::PairResult],
    cohesion: Option<&'a Vec<f64>>,
    couple: DisjointSlice<'a, Vec3>,
    springs: Option<DisjointSlice<'a, Vec3>>,
}

impl<C: Fn(usize) -> f64 + Sync> PairCoupleLanes<'_, C> {
    /// The couples (and EPSD springs) of the queued `(pair, row)` entries.
    ///
    /// # Safety
    /// The pairs must belong to rows that only the calling task visits.
    unsafe fn run(&self, queue: &[(u32, u32)]) {
        let s = self.store;
        for group in queue.chunks(LANES) {
            // a short last group repeats its first entry in the spare lanes
            let entry = |l: usize| group.get(l).copied().unwrap_or(group[0]);
            let ks: [usize; LANES] = std::array::from_fn(|l| entry(l).0 as usize);
            let is: [usize; LANES] = std::array::from_fn(|l| entry(l).1 as usize);
            let js: [usize; LANES] = std::array::from_fn(|l| self.partner[ks[l]] as usize);
            let params: [&PairParams; LANES] =
                std::array::from_fn(|l| self.table.get(s.material[is[l]], s.material[js[l]]));
            let d = vec4(|l| s.pos[js[l]] - s.pos[is[l]]);
            let (wi, wj) = (vec4(|l| s.omega[is[l]]), vec4(|l| s.omega[js[l]]));
            let (ri, rj) = (num4(|l| s.radius[is[l]]), num4(|l| s.radius[js[l]]));
            let pair = RollingPairLanes {
                d,
                wi,
                wj,
                ri,
                rj,
                inv_inertia: [
                    num4(|l| s.inv_inertia[is[l]]),
                    num4(|l| s.inv_inertia[js[l]]),
                ],
                kn: secant_kn_lanes(
                    num4(|l| kn_or_factor(params[l], self.settings.hertz)),
                    self.settings.hertz,
                    (ri, rj),
                    d,
                ),
                mu_r: num4(|l| params[l].mu_r),
                muc_r: num4(|l| params[l].muc_r),
                cohesion: num4(|l| self.cohesion.map_or(0.0, |c| c[ks[l]])),
                normal_force: num4(|l| self.result[ks[l]].normal_force),
            };
            let (nf, twist) = (self.settings.normal_force, self.settings.include_twist);
            let (couple, spring) = match self.settings.model {
                RollingModel::ConstantTorque => {
                    let count = [num4(|l| (self.count)(is[l])), num4(|l| (self.count)(js[l]))];
                    let couple = ct_pair_lanes(&pair, count, nf, twist, self.dt);
                    (couple.to_vecs(), None)
                }
                RollingModel::Epsd(e) => {
                    let springs = self.springs.as_ref();
                    // SAFETY: the caller's contract.
                    let spring =
                        |l: usize| springs.map_or(Vec3::ZERO, |sp| unsafe { *sp.get_mut(ks[l]) });
                    let inv_mass = [num4(|l| s.inv_mass[is[l]]), num4(|l| s.inv_mass[js[l]])];
                    let out =
                        epsd_pair_lanes(&pair, (inv_mass, vec4(spring)), &e, nf, twist, self.dt);
                    (out.couple.to_vecs(), Some(out.spring.to_vecs()))
                }
            };
            for (l, &k) in ks.iter().enumerate().take(group.len()) {
                // SAFETY: the caller's contract.
                unsafe {
                    self.couple.write(k, couple[l]);
                    if let (Some(springs), Some(spring)) = (&self.springs, &spring) {
                        springs.write(k, spring[l]);
                    }
                }
            }
        }
    }
}
