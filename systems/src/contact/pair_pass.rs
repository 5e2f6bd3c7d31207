//! The LSD pass over all candidate pairs, in two phases per task of rows: a scalar,
//! branch-free sweep that tests every candidate for contact, resets what separated and
//! queues what touches; then the contact law on the queue four pairs at a time
//! ([`super::lanes`]). The results equal the scalar law's bit for bit.
//!
//! With rolling resistance and no cohesion ([`pairs_in_lsd_pass`](super::rolling_pass::pairs_in_lsd_pass))
//! the pass also does each touching pair's rolling part while the pair is in cache, by
//! the same functions and with the same inputs as the rolling pass would (bit for bit):
//! under EPSD the whole couple and spring; under constant torque the driving spin and
//! the limit (left in `couple` and `rolling_limit`, the pair itself in
//! `touching_pairs`), since the cap needs every particle's count of touching contacts,
//! walls included, which the rolling pass then applies
//! ([`ct_cap_lanes`](super::ct_lanes::ct_cap_lanes)).

use super::ct_lanes::ct_limit;
use super::epsd_lanes::epsd_pair_lanes;
use super::lanes::{lsd_pair_lanes, PairLanes, V3x4, LANES};
use super::pass::LsdOptions;
use super::rolling_lanes::{rolling_frame, RollingPairLanes};
use super::rolling_pass::prepare_pair_arrays;
use crate::material::{PairParams, PairTable};
use crate::neighbour::list::{PairList, PairResult};
use crate::resources::{RollingModel, RollingSettings};
use crate::store::{DisjointSlice, ParticleStore};
use crate::Vec3;
use rayon::prelude::*;
use wide::f64x4;

/// Rows per parallel task: fixed, so results do not depend on the number of threads.
const ROWS_PER_TASK: usize = 128;

/// Touching pairs queued before the lane pass runs on them.
const QUEUE: usize = 64;

/// The LSD pass over all candidate pairs. Returns the largest overlap over the smaller
/// diameter of its pair, 2 min(Ri, Rj).
pub fn pair_pass(
    store: &ParticleStore,
    list: &mut PairList,
    table: &PairTable,
    opt: LsdOptions,
) -> f64 {
    pair_pass_with_rolling(store, list, table, opt, None)
}

/// [`pair_pass`], and with `rolling` the rolling couples of the touching pairs (their
/// springs advanced by `opt.spring_dt`), zero for the rest: only where
/// [`pairs_in_lsd_pass`](super::rolling_pass::pairs_in_lsd_pass) says so.
pub fn pair_pass_with_rolling(
    store: &ParticleStore,
    list: &mut PairList,
    table: &PairTable,
    opt: LsdOptions,
    rolling: Option<&RollingSettings>,
) -> f64 {
    let rows = list.rows();
    if rows == 0 {
        list.touching_pairs.clear();
        return 0.0;
    }
    if let Some(settings) = rolling {
        prepare_pair_arrays(list, settings);
    }
    let row_start = &list.row_start;
    assert_eq!(
        store.sphere.len(),
        rows,
        "ParticleStore::sphere is out of date (call sync_spheres after moving particles)"
    );
    let sphere = &store.sphere;
    // The pass indexes the store by row i and partner j and the list by pair k without
    // per-access bounds checks; these checks, once per pass, are what makes that sound:
    // every per-particle array has `rows` entries, every per-pair array at least as many
    // as the rows' ranges reach, and each task checks that its pairs' partners are below
    // rows (their largest) before it reads any.
    assert!(
        [
            store.vel.len(),
            store.omega.len(),
            store.material.len(),
            store.inv_mass.len(),
            store.inv_inertia.len()
        ]
        .iter()
        .all(|&l| l == rows),
        "ParticleStore arrays differ in length"
    );
    let pairs = [
        list.partner.len(),
        list.damping.len(),
        list.spring.len(),
        list.result.len(),
        list.touching.len(),
    ]
    .into_iter()
    .chain(rolling.iter().flat_map(|s| {
        let second = match s.model {
            RollingModel::Epsd(_) => list.rolling_spring.len(),
            RollingModel::ConstantTorque => list.rolling_limit.len(),
        };
        [list.couple.len(), second]
    }))
    .min()
    .unwrap_or(0);
    assert!(
        row_start.iter().all(|&r| r as usize <= pairs),
        "the pair list's arrays are shorter than its rows"
    );
    if opt.row_sums {
        list.row_sum.resize(rows, PairResult::default());
    } else {
        list.row_sum.clear();
    }
    // the rows' couples summed beside their results: zeroed here, added to by this pass
    // (EPSD) or by the rolling pass's cap (constant torque)
    let couple_sums = opt.row_sums && rolling.is_some();
    if couple_sums {
        list.couple_row_sum.resize(rows, Vec3::ZERO);
    } else {
        list.couple_row_sum.clear();
    }
    // one material for all: a fold rather than a search, so that it vectorises
    let uniform = store.material.first().and_then(|&m0| {
        let mixed = store.material.iter().fold(0u16, |acc, &m| acc | (m ^ m0));
        (mixed == 0).then(|| table.get(m0, m0))
    });
    let ctx = LaneContext {
        store,
        table,
        uniform,
        partner: &list.partner,
        damping: &list.damping,
        spring: DisjointSlice::new(&mut list.spring),
        result: DisjointSlice::new(&mut list.result),
        row_sum: opt.row_sums.then(|| DisjointSlice::new(&mut list.row_sum)),
        couple_row_sum: couple_sums.then(|| DisjointSlice::new(&mut list.couple_row_sum)),
        rolling: rolling.map(|&settings| LaneRolling {
            settings,
            couple: DisjointSlice::new(&mut list.couple),
            spring: DisjointSlice::new(&mut list.rolling_spring),
            limit: DisjointSlice::new(&mut list.rolling_limit),
        }),
        opt,
    };
    // The result of a pair that is apart is zero and stays so until it touches, unless
    // the cohesion pass (which pulls pairs apart by up to the cohesive zone) wrote it.
    let clear_separated = !list.cohesion.is_empty();
    let touching = DisjointSlice::new(&mut list.touching);
    // constant torque's cap, in the rolling pass, and the gather with row sums visit only
    // the touching pairs: each task lists its own (the queued entries, in row order)
    let list_touching =
        opt.row_sums || rolling.is_some_and(|s| s.model == RollingModel::ConstantTorque);
    let tasks = rows.div_ceil(ROWS_PER_TASK);
    let partner = &list.partner;
    let per_task: Vec<(f64, Vec<(u32, u32)>)> = (0..tasks)
        .into_par_iter()
        .map(|t| {
            let r0 = t * ROWS_PER_TASK;
            let r1 = (r0 + ROWS_PER_TASK).min(rows);
            let task_pairs = row_start[r0] as usize..row_start[r1] as usize;
            // every partner this task reads is a particle: what makes the unchecked
            // sphere reads below sound
            let top = partner[task_pairs].iter().copied().max().unwrap_or(0);
            assert!((top as usize) < rows, "a pair's partner is not a particle");
            let mut touched = Vec::new();
            let mut max_ratio = 0.0f64;
            // a full run of QUEUE pairs plus the spill of the group that filled it
            let mut queue = [(0u32, 0u32); QUEUE + LANES];
            let mut queued = 0usize;
            for i in r0..r1 {
                if let Some(sums) = &ctx.row_sum {
                    // SAFETY: row i is this task's.
                    unsafe { sums.write(i, PairResult::default()) };
                }
                if let Some(sums) = &ctx.couple_row_sum {
                    // SAFETY: as above.
                    unsafe { sums.write(i, Vec3::ZERO) };
                }
                let [x, y, z, r] = sphere[i].to_array();
                let centre = [x, y, z, -r].map(f64x4::splat);
                let (k1, mut k) = (row_start[i + 1] as usize, row_start[i] as usize);
                while k < k1 {
                    let n = (k1 - k).min(LANES);
                    // SAFETY: pairs k..k + n are row i's (this task's), in bounds of every
                    // per-pair array (checked above), and their partners are particles.
                    let active = (1 << n) - 1;
                    let touches =
                        unsafe { candidate_lanes(partner, sphere, centre, k, n) } & active;
                    // SAFETY: as above.
                    let was = unsafe { touching_flags(&touching, k, n) };
                    let reset = if clear_separated { !touches } else { 0 };
                    // rare without cohesion: contacts seldom open or close
                    let changed = ((touches ^ was) | reset) & active;
                    if changed != 0 {
                        // SAFETY: as above.
                        unsafe { ctx.update_flags(&touching, k, n, touches, changed) };
                    }
                    // branch-free: every lane is written, the touching ones kept
                    for l in 0..LANES {
                        queue[queued] = ((k + l) as u32, i as u32);
                        queued += ((touches >> l) & 1) as usize;
                    }
                    if queued >= QUEUE {
                        if list_touching {
                            touched.extend_from_slice(&queue[..QUEUE]);
                        }
                        // SAFETY: the queued pairs are rows of this task.
                        max_ratio = max_ratio.max(unsafe { ctx.run(&queue[..QUEUE]) });
                        queue.copy_within(QUEUE..queued, 0);
                        queued -= QUEUE;
                    }
                    k += n;
                }
            }
            if list_touching {
                touched.extend_from_slice(&queue[..queued]);
            }
            // SAFETY: as above.
            (max_ratio.max(unsafe { ctx.run(&queue[..queued]) }), touched)
        })
        .collect();
    let max_ratio = per_task.iter().map(|t| t.0).fold(0.0, f64::max);
    list.touching_pairs = if list_touching {
        per_task.into_iter().map(|t| t.1).collect()
    } else {
        Vec::new()
    };
    max_ratio
}

/// Bits 0..n: which of the `n` (at most four) candidate pairs from `k` on touch the
/// particle whose sphere gave `centre` (`[x, y, z, −R]`, each splat): |xj − xi| <
/// Ri + Rj, computed as the scalar test would be, bit for bit. Spare lanes repeat the
/// last pair; their bits are left for the caller to mask.
///
/// # Safety
/// `k + n` must not pass `partner`'s length, and those pairs' partners must index
/// `sphere`.
#[inline(always)]
unsafe fn candidate_lanes(
    partner: &[u32],
    sphere: &[f64x4],
    centre: [f64x4; 4],
    k: usize,
    n: usize,
) -> u32 {
    // SAFETY: the caller's contract.
    let js: [usize; LANES] =
        std::array::from_fn(|l| unsafe { *partner.get_unchecked(k + l.min(n - 1)) } as usize);
    let [xj, yj, zj, rj] = f64x4::transpose(std::array::from_fn(|l| unsafe {
        *sphere.get_unchecked(js[l])
    }));
    let [cx, cy, cz, neg_r] = centre;
    let (dx, dy, dz, rsum) = (xj - cx, yj - cy, zj - cz, rj - neg_r);
    (dx * dx + dy * dy + dz * dz)
        .simd_lt(rsum * rsum)
        .to_bitmask()
}

/// Bits 0..n: the touching flags of pairs `k..k + n` (n at most four).
///
/// # Safety
/// The pairs must be in bounds and belong to rows only the calling task visits.
#[inline(always)]
unsafe fn touching_flags(touching: &DisjointSlice<bool>, k: usize, n: usize) -> u32 {
    const { assert!(LANES == 4, "the flags are read as four bytes") };
    if n == LANES {
        // SAFETY: the four flags are in bounds and this task's; a bool is one byte, 0
        // or 1, so the four read as one u32 hold bits 0, 8, 16, 24.
        let v = unsafe { (touching.ptr_at(k) as *const u32).read_unaligned() };
        // each flag's bit moved to bits 24..28 (bit 8l times 2^(24 − 7l)); the other
        // products land on bits 3, 10, 11, 17, 18 and 19, so nothing carries into them
        (v.wrapping_mul(0x0102_0408) >> 24) & 0xf
    } else {
        // lanes past n read pair k + n − 1 again and are masked off: no loop, no branch
        let flag = |l: usize| {
            // SAFETY: the caller's contract (k + min(l, n − 1) is one of the n pairs).
            let f = unsafe { *touching.get_mut_unchecked(k + l.min(n - 1)) };
            u32::from(f & (l < n)) << l
        };
        flag(0) | flag(1) | flag(2) | flag(3)
    }
}

/// What the lane pass reads and writes.
struct LaneContext<'a> {
    store: &'a ParticleStore,
    table: &'a PairTable,
    /// The pair parameters when every particle is of one material (then no lane looks
    /// its pair up).
    uniform: Option<&'a PairParams>,
    partner: &'a [u32],
    damping: &'a [f64],
    spring: DisjointSlice<'a, Vec3>,
    result: DisjointSlice<'a, PairResult>,
    /// Each row's running sum, started at zero at the row and added to in pair order
    /// (only when the options ask for row sums).
    row_sum: Option<DisjointSlice<'a, PairResult>>,
    /// Each row's couples summed likewise ([`PairList::couple_row_sum`]), when asked.
    couple_row_sum: Option<DisjointSlice<'a, Vec3>>,
    /// The rolling couples, when this pass gives them.
    rolling: Option<LaneRolling<'a>>,
    opt: LsdOptions,
}

/// What the pair pass writes for the rolling couples.
struct LaneRolling<'a> {
    settings: RollingSettings,
    /// The couples (EPSD), or the driving spins (constant torque).
    couple: DisjointSlice<'a, Vec3>,
    /// The EPSD springs (a slice as long as the list under EPSD, empty otherwise:
    /// [`prepare_pair_arrays`]).
    spring: DisjointSlice<'a, Vec3>,
    /// Constant torque's limits (as long as the list under constant torque, else empty).
    limit: DisjointSlice<'a, f64>,
}

/// The rolling part of four pairs' lane results.
enum RollingLanesOut {
    /// EPSD: the couples and the advanced springs.
    Couples([Vec3; LANES], [Vec3; LANES]),
    /// Constant torque: the driving spins and limits, capped later by the rolling pass.
    Frames([Vec3; LANES], [f64; LANES]),
}

impl LaneContext<'_> {
    /// Sets the touching flags of the pairs in `changed` (bits of pairs `k..k + n`) to
    /// `touches`, and zeroes the results of those now apart (zeros keep the gather
    /// branch-free).
    ///
    /// # Safety
    /// The pairs must be in bounds and belong to rows only the calling task visits.
    unsafe fn update_flags(
        &self,
        touching: &DisjointSlice<bool>,
        k: usize,
        n: usize,
        touches: u32,
        changed: u32,
    ) {
        for l in (0..n).filter(|l| (changed >> l) & 1 == 1) {
            let now = (touches >> l) & 1 == 1;
            let k = k + l;
            // SAFETY: the caller's contract.
            unsafe {
                touching.write_unchecked(k, now);
                if !now {
                    self.spring.write_unchecked(k, Vec3::ZERO);
                    self.result.write_unchecked(k, PairResult::default());
                    if let Some(r) = &self.rolling {
                        r.couple.write_unchecked(k, Vec3::ZERO);
                        if matches!(r.settings.model, RollingModel::Epsd(_)) {
                            r.spring.write_unchecked(k, Vec3::ZERO);
                        }
                    }
                }
            }
        }
    }

    /// Runs the contact law on the queued `(pair, row)` entries, adding each result to
    /// its row's sum in queue (pair) order; returns their largest overlap ratio.
    ///
    /// # Safety
    /// The pairs must belong to rows that only the calling task visits.
    unsafe fn run(&self, queue: &[(u32, u32)]) -> f64 {
        let mut max_ratio = 0.0f64;
        for group in queue.chunks(LANES) {
            // a short last group repeats its first entry in the spare lanes
            let lanes = std::array::from_fn(|l| {
                let (k, i) = group.get(l).copied().unwrap_or(group[0]);
                (k as usize, i as usize)
            });
            // SAFETY: the caller's contract.
            max_ratio = max_ratio.max(unsafe { self.run_group(&lanes, group.len()) });
        }
        max_ratio
    }

    /// [`LaneContext::run`] on one group of four `(pair, row)` entries, of which the
    /// first `used` are queued pairs (the rest repeat one of them and are not written).
    ///
    /// # Safety
    /// As [`LaneContext::run`].
    #[inline(always)]
    unsafe fn run_group(&self, lanes: &[(usize, usize); LANES], used: usize) -> f64 {
        // SAFETY: the caller's contract.
        let (input, js, params) = unsafe { self.gather(lanes) };
        let out = lsd_pair_lanes(
            &input,
            self.opt.spring_dt,
            self.opt.clamp_tension,
            self.opt.hertz,
        );
        let (force, moment, spring) = (
            out.force.to_vecs(),
            out.moment.to_vecs(),
            out.spring.to_vecs(),
        );
        let normal_force = out.normal_force.to_array();
        // SAFETY: the caller's contract.
        let rolling = self.rolling.as_ref().map(|roll| unsafe {
            self.rolling_lanes(roll, &input, (lanes, &js, &params), out.normal_force)
        });
        for (l, &(k, i)) in lanes.iter().enumerate().take(used) {
            let r = PairResult {
                force: force[l],
                moment: moment[l],
                normal_force: normal_force[l],
            };
            // SAFETY: the caller's contract (pair k is in row i, one of the task's; both
            // in bounds, as pair_pass_with_rolling checked).
            unsafe {
                if let Some(sums) = &self.row_sum {
                    let acc = sums.get_mut_unchecked(i);
                    acc.force += r.force;
                    acc.moment += r.moment;
                    acc.normal_force += r.normal_force;
                }
                self.spring.write_unchecked(k, spring[l]);
                self.result.write_unchecked(k, r);
                match (&self.rolling, &rolling) {
                    (Some(roll), Some(RollingLanesOut::Couples(couple, spring))) => {
                        roll.couple.write_unchecked(k, couple[l]);
                        roll.spring.write_unchecked(k, spring[l]);
                        if let Some(sums) = &self.couple_row_sum {
                            *sums.get_mut_unchecked(i) += couple[l];
                        }
                    }
                    (Some(roll), Some(RollingLanesOut::Frames(w, limit))) => {
                        roll.couple.write_unchecked(k, w[l]);
                        roll.limit.write_unchecked(k, limit[l]);
                    }
                    _ => {}
                }
            }
        }
        out.overlap_ratio.reduce_max()
    }

    /// The rolling part of four pairs whose LSD lanes gave `normal_force`: EPSD's couples
    /// and springs, or constant torque's driving spins and limits.
    ///
    /// # Safety
    /// As [`LaneContext::run`]: the springs belong to the task's rows.
    unsafe fn rolling_lanes(
        &self,
        roll: &LaneRolling,
        input: &PairLanes,
        (lanes, js, params): (&[(usize, usize); LANES], &[usize; LANES], &LaneParams),
        normal_force: f64x4,
    ) -> RollingLanesOut {
        let s = self.store;
        // SAFETY: the caller's contract; rows i, partners j and pairs k in bounds (checked
        // in pair_pass_with_rolling and per task).
        let inv_inertia = |i: usize| unsafe { *s.inv_inertia.get_unchecked(i) };
        let inv_mass = |i: usize| unsafe { *s.inv_mass.get_unchecked(i) };
        let lanes_in = RollingPairLanes {
            d: input.d,
            wi: input.wi,
            wj: input.wj,
            ri: input.ri,
            rj: input.rj,
            inv_inertia: [
                num4(|l| inv_inertia(lanes[l].1)),
                num4(|l| inv_inertia(js[l])),
            ],
            // input.kn is the Hertz factor under Hertz–Mindlin: the secant stiffness
            kn: super::rolling_pass::secant_kn_lanes(
                input.kn,
                self.opt.hertz,
                (input.ri, input.rj),
                input.d,
            ),
            mu_r: params.mu_r,
            muc_r: params.muc_r,
            cohesion: f64x4::ZERO,
            normal_force,
        };
        let (nf, twist) = (roll.settings.normal_force, roll.settings.include_twist);
        let RollingModel::Epsd(e) = roll.settings.model else {
            let f = rolling_frame(&lanes_in, nf, twist);
            return RollingLanesOut::Frames(f.w.to_vecs(), ct_limit(&f).to_array());
        };
        // SAFETY: as above; under EPSD the springs are as long as the list.
        let spring = |l: usize| unsafe { *roll.spring.get_mut_unchecked(lanes[l].0) };
        let inv_mass = [num4(|l| inv_mass(lanes[l].1)), num4(|l| inv_mass(js[l]))];
        let out = epsd_pair_lanes(
            &lanes_in,
            (inv_mass, vec4(spring)),
            &e,
            nf,
            twist,
            self.opt.spring_dt,
        );
        RollingLanesOut::Couples(out.couple.to_vecs(), out.spring.to_vecs())
    }

    /// Packs the inputs of four `(pair, row)` entries; also gives each lane's partner j
    /// and pair parameters.
    ///
    /// # Safety
    /// As [`LaneContext::run`]: the springs read belong to the task's rows.
    #[inline(always)]
    unsafe fn gather(
        &self,
        lanes: &[(usize, usize); LANES],
    ) -> (PairLanes, [usize; LANES], LaneParams) {
        let s = self.store;
        // SAFETY (every unchecked read below): rows i and partners j are below the store's
        // length and pairs k below the list's, as pair_pass_with_rolling checked once
        // and each task checked its partners.
        let at = |v: &[Vec3], i: usize| unsafe { *v.get_unchecked(i) };
        let js: [usize; LANES] =
            std::array::from_fn(|l| unsafe { *self.partner.get_unchecked(lanes[l].0) } as usize);
        let params = match self.uniform {
            Some(p) => LaneParams::splat(p, self.opt.hertz),
            None => {
                let material = |i: usize| unsafe { *s.material.get_unchecked(i) };
                LaneParams::of(
                    std::array::from_fn(|l| self.table.get(material(lanes[l].1), material(js[l]))),
                    self.opt.hertz,
                )
            }
        };
        let sphere = |i: usize| unsafe { *s.sphere.get_unchecked(i) };
        let [xi, yi, zi, ri] = f64x4::transpose(std::array::from_fn(|l| sphere(lanes[l].1)));
        let [xj, yj, zj, rj] = f64x4::transpose(std::array::from_fn(|l| sphere(js[l])));
        let input = PairLanes {
            d: V3x4 {
                x: xj - xi,
                y: yj - yi,
                z: zj - zi,
            },
            vi: vec4(|l| at(&s.vel, lanes[l].1)),
            vj: vec4(|l| at(&s.vel, js[l])),
            wi: vec4(|l| at(&s.omega, lanes[l].1)),
            wj: vec4(|l| at(&s.omega, js[l])),
            ri,
            rj,
            kn: params.kn,
            cn: num4(|l| unsafe { *self.damping.get_unchecked(lanes[l].0) }),
            kt: params.kt,
            ct_over_cn: params.ct_over_cn,
            mu: params.mu,
            // SAFETY: the caller's contract (the spring of pair k is this task's).
            spring: vec4(|l| unsafe { *self.spring.get_mut_unchecked(lanes[l].0) }),
        };
        (input, js, params)
    }
}

/// The pair parameters of four lanes: the LSD constants, or the Hertz–Mindlin factors
/// the lanes scale by sqrt(R* δ).
struct LaneParams {
    kn: f64x4,
    kt: f64x4,
    ct_over_cn: f64x4,
    mu: f64x4,
    mu_r: f64x4,
    muc_r: f64x4,
}

impl LaneParams {
    /// Lane `l` from `params[l]`.
    #[inline(always)]
    fn of(params: [&PairParams; LANES], hertz: bool) -> Self {
        let pick = |lsd: f64, hm: f64| if hertz { hm } else { lsd };
        LaneParams {
            kn: num4(|l| pick(params[l].kn, params[l].hertz_kn_factor)),
            kt: num4(|l| pick(params[l].kt, params[l].hertz_kt_factor)),
            ct_over_cn: num4(|l| pick(params[l].ct_over_cn, params[l].hertz_ct_over_cn)),
            mu: num4(|l| params[l].mu),
            mu_r: num4(|l| params[l].mu_r),
            muc_r: num4(|l| params[l].muc_r),
        }
    }

    /// Every lane from `p` (all particles of one material).
    #[inline(always)]
    fn splat(p: &PairParams, hertz: bool) -> Self {
        Self::of([p; LANES], hertz)
    }
}

/// Four vectors, lane `l` from `f(l)`.
#[inline(always)]
pub(crate) fn vec4(f: impl Fn(usize) -> Vec3) -> V3x4 {
    V3x4::from_vecs(std::array::from_fn(f))
}

/// Four numbers, lane `l` from `f(l)`.
#[inline(always)]
pub(crate) fn num4(f: impl Fn(usize) -> f64) -> f64x4 {
    f64x4::from_array(std::array::from_fn(f))
}
