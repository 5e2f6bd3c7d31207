//! The Verlet pair list (half list in CSR form, j > i) with the tangential history and
//! per-pair results stored beside it in flat arrays, and its transpose for the
//! deterministic gather.

use super::grid::{neighbours_of, CellGrid};
use crate::Vec3;
use rayon::prelude::*;

/// Sentinel for "no previous slot" (a particle new since the last build).
pub const NO_SLOT: u32 = u32::MAX;

/// The contact result of one pair for the step (zero when not touching), aligned to a
/// cache line so that the gather's scattered column reads fetch one line per pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct PairResult {
    /// Force on i, N (j gets −force).
    pub force: Vec3,
    /// `n × Ft`, N: the tangential-force torque is `Ri n × Ft` on i and `Rj n × Ft` on j
    /// (eq. 1.21), so the gather multiplies by each radius.
    pub moment: Vec3,
    /// Normal force magnitude, N.
    pub normal_force: f64,
}

/// Candidate pairs (i, j > i) in CSR rows, with history and per-step results.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// Row `i` is `row_start[i]..row_start[i+1]` (len = particles + 1).
    pub row_start: Vec<u32>,
    /// Partner `j` of each pair.
    pub partner: Vec<u32>,
    /// Tangential spring δt of each pair (oriented as the force on i), m.
    pub spring: Vec<Vec3>,
    /// Whether the pair was in contact at the last step (history is kept only then).
    pub touching: Vec<bool>,
    /// Normal damping Cn = 2γ sqrt(m_red kn) of each pair, N·s/m (computed at build).
    pub damping: Vec<f64>,
    /// Force, moment and normal force of the step, one cache line per pair (the gather
    /// reads each pair once from its row and once from its partner's column).
    pub result: Vec<PairResult>,
    /// Per particle, the sum of its row's results in pair order (force, moment, normal
    /// force), written by the pair pass when no later pass changes the results (empty
    /// otherwise): the gather then reads one record instead of the row.
    pub row_sum: Vec<PairResult>,
    /// Per particle, the sum of its row's couples in pair order, when the pair pass does
    /// the pairs' rolling part and sums the rows (EPSD's couples added by the pair pass,
    /// constant torque's capped couples by the rolling pass); empty otherwise.
    pub couple_row_sum: Vec<Vec3>,
    /// Pure couples on i (j gets the opposite), N·m, e.g. rolling resistance. Empty
    /// unless a plugin that produces couples allocates it (see [`PairList::enable_couples`]).
    pub couple: Vec<Vec3>,
    /// Cohesive pull of the step, N (empty unless the cohesion plugin runs).
    pub cohesion: Vec<f64>,
    /// Rolling spring `Mk` of each pair (the couple on i; j gets the opposite), N·m:
    /// contact history of the EPSD rolling model (empty unless that model runs).
    pub rolling_spring: Vec<Vec3>,
    /// Constant torque's limit `R* μr |Fn|` of each touching pair this step, N·m (zero
    /// where the centres coincide), left by the pair pass beside the driving spin it
    /// leaves in `couple` until the rolling pass caps them: scratch of one step, not
    /// history (empty unless the pair pass does constant torque's pairs).
    pub rolling_limit: Vec<f64>,
    /// The touching pairs of the step as `(pair, row)`, in row order, one list per task
    /// of the pair pass (whose rows they are), written by it under constant torque or
    /// with row sums (empty otherwise): the rolling pass's counts and cap, and the
    /// gather's columns, visit only these. Scratch of one step.
    pub touching_pairs: Vec<Vec<(u32, u32)>>,
    /// Transpose: column `j` lists the pair indices where j is the partner.
    pub col_start: Vec<u32>,
    /// Pair indices, grouped by partner.
    pub col_pair: Vec<u32>,
}

impl PairList {
    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }

    /// Number of particles (rows).
    pub fn rows(&self) -> usize {
        self.row_start.len().saturating_sub(1)
    }

    /// The pair index range of row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.row_start[i] as usize..self.row_start[i + 1] as usize
    }

    /// Index of pair (i, j) with i < j, if present.
    pub fn find(&self, i: usize, j: u32) -> Option<usize> {
        let r = self.row(i);
        self.partner[r.clone()]
            .binary_search(&j)
            .ok()
            .map(|k| r.start + k)
    }

    /// Builds the list for sorted particles on `grid` (already sorted with
    /// [`super::grid::sort_by_cell`]).
    pub fn build(
        grid: &CellGrid,
        pos: &[Vec3],
        radius: &[f64],
        reach: &[f64],
        skin: f64,
    ) -> PairList {
        let n = pos.len();
        let rows: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map_init(Vec::new, |buf, i| {
                neighbours_of(grid, pos, radius, reach, skin, i, buf);
                buf.clone()
            })
            .collect();
        let mut row_start = Vec::with_capacity(n + 1);
        row_start.push(0u32);
        let mut partner = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in &rows {
            partner.extend_from_slice(r);
            row_start.push(partner.len() as u32);
        }
        let m = partner.len();
        let mut list = PairList {
            row_start,
            partner,
            spring: vec![Vec3::ZERO; m],
            touching: vec![false; m],
            damping: vec![0.0; m],
            result: vec![PairResult::default(); m],
            row_sum: Vec::new(),
            couple_row_sum: Vec::new(),
            couple: Vec::new(),
            cohesion: Vec::new(),
            rolling_spring: Vec::new(),
            rolling_limit: Vec::new(),
            touching_pairs: Vec::new(),
            col_start: Vec::new(),
            col_pair: Vec::new(),
        };
        list.build_transpose(n);
        list
    }

    /// Allocates (zeroed) the per-pair couple array, for plugins that add couples.
    pub fn enable_couples(&mut self) {
        self.couple.clear();
        self.couple.resize(self.len(), Vec3::ZERO);
    }

    /// Fills [`PairList::damping`] from the pair table and the particles' masses: the
    /// LSD law's Cn, or with `hertz` the Hertz–Mindlin law's δ-free factor
    /// [`hertz_damping_factor`](crate::contact::hertz::hertz_damping_factor).
    pub fn compute_damping(
        &mut self,
        inv_mass: &[f64],
        material: &[u16],
        table: &crate::material::PairTable,
        hertz: Option<bool>,
    ) {
        let rows = self.rows();
        for i in 0..rows {
            for k in self.row(i) {
                let j = self.partner[k] as usize;
                let p = table.get(material[i], material[j]);
                let m_red = 1.0 / (inv_mass[i] + inv_mass[j]);
                self.damping[k] = match hertz {
                    None => 2.0 * p.gamma * (m_red * p.kn).sqrt(),
                    Some(clamp) => crate::contact::hertz::hertz_damping_factor(
                        p.hertz_beta_for(clamp),
                        p.e_star,
                        m_red,
                    ),
                };
            }
        }
    }

    fn build_transpose(&mut self, n: usize) {
        let mut count = vec![0u32; n + 1];
        for &j in &self.partner {
            count[j as usize + 1] += 1;
        }
        for j in 0..n {
            count[j + 1] += count[j];
        }
        let mut fill = count.clone();
        let mut col_pair = vec![0u32; self.partner.len()];
        for i in 0..n {
            for k in self.row(i) {
                let j = self.partner[k] as usize;
                col_pair[fill[j] as usize] = k as u32;
                fill[j] += 1;
            }
        }
        self.col_start = count;
        self.col_pair = col_pair;
    }

    /// Copies the history of pairs that persist from `old` into `self`: the tangential
    /// spring and, when `old` carries them, the rolling springs.
    ///
    /// `old_slot[a]` is the index particle `a` of the new list had in the old one
    /// ([`NO_SLOT`] if it is new). A pair stored the other way round in the old list
    /// gets its springs negated (δt and Mk are antisymmetric).
    pub fn carry_history_from(&mut self, old: &PairList, old_slot: &[u32]) {
        if old.is_empty() {
            return;
        }
        let rows = self.rows();
        let row_start = &self.row_start;
        // Rows are independent; each pair looks itself up in the old list.
        let pair_rows: Vec<u32> = (0..rows)
            .flat_map(|i| std::iter::repeat_n(i as u32, (row_start[i + 1] - row_start[i]) as usize))
            .collect();
        let partner = &self.partner;
        let found: Vec<Option<(u32, f64)>> = (0..self.len())
            .into_par_iter()
            .map(|k| {
                let (oa, ob) = (
                    old_slot[pair_rows[k] as usize],
                    old_slot[partner[k] as usize],
                );
                if oa == NO_SLOT || ob == NO_SLOT {
                    return None;
                }
                let q = if oa < ob {
                    old.find(oa as usize, ob).map(|q| (q, 1.0))
                } else {
                    old.find(ob as usize, oa).map(|q| (q, -1.0))
                };
                q.filter(|&(q, _)| old.touching[q])
                    .map(|(q, s)| (q as u32, s))
            })
            .collect();
        let springs = self.spring.par_iter_mut().zip(self.touching.par_iter_mut());
        springs.zip(&found).for_each(|((s, t), f)| {
            if let Some((q, sign)) = *f {
                *s = old.spring[q as usize] * sign;
                *t = true;
            }
        });
        if old.rolling_spring.len() == old.len() {
            self.rolling_spring = found
                .par_iter()
                .map(|f| {
                    f.map_or(Vec3::ZERO, |(q, sign)| {
                        old.rolling_spring[q as usize] * sign
                    })
                })
                .collect();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::grid::{brute_force_pairs, sort_by_cell};
    use super::*;
    use proptest::prelude::*;

    fn build_sorted(pos: &[Vec3], radius: &[f64], skin: f64) -> (Vec<u32>, PairList) {
        let rmax = radius.iter().copied().fold(0.0, f64::max);
        let mut grid = CellGrid::covering(pos, 2.0 * rmax + skin);
        let ids: Vec<u64> = (0..pos.len() as u64).collect();
        let perm = sort_by_cell(&mut grid, pos, &ids);
        let p: Vec<Vec3> = perm.iter().map(|&i| pos[i as usize]).collect();
        let r: Vec<f64> = perm.iter().map(|&i| radius[i as usize]).collect();
        let reach = vec![0.0; p.len()];
        (perm, PairList::build(&grid, &p, &r, &reach, skin))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The cell search finds exactly the pairs brute force finds.
        #[test]
        fn grid_search_equals_brute_force(
            pts in proptest::collection::vec((0.0f64..0.02, 0.0f64..0.01, -0.01f64..0.03, 0.1f64..1.0), 1..400),
            skin in 0.0f64..3e-4,
            ratio in 1.0f64..10.0,
        ) {
            let rmin = 2e-4;
            let pos: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p.0, p.1, p.2)).collect();
            let radius: Vec<f64> = pts.iter().map(|p| rmin * (1.0 + (ratio - 1.0) * p.3)).collect();
            let (perm, list) = build_sorted(&pos, &radius, skin);
            let mut got: Vec<(u32, u32)> = Vec::new();
            for i in 0..list.rows() {
                for k in list.row(i) {
                    let (a, b) = (perm[i], perm[list.partner[k] as usize]);
                    got.push((a.min(b), a.max(b)));
                }
            }
            got.sort_unstable();
            let reach = vec![0.0; pos.len()];
            let mut want = brute_force_pairs(&pos, &radius, &reach, skin);
            want.sort_unstable();
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn transpose_lists_every_pair_once() {
        let pos: Vec<Vec3> = (0..200)
            .map(|i| Vec3::new((i % 7) as f64, (i / 7 % 5) as f64, (i / 35) as f64) * 1e-3)
            .collect();
        let radius = vec![0.55e-3; pos.len()];
        let (_, list) = build_sorted(&pos, &radius, 1e-4);
        assert!(!list.is_empty());
        let mut seen = vec![0; list.len()];
        for j in 0..list.rows() {
            for q in list.col_start[j]..list.col_start[j + 1] {
                let k = list.col_pair[q as usize] as usize;
                assert_eq!(list.partner[k] as usize, j);
                seen[k] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }

    #[test]
    fn history_survives_reordering_with_sign() {
        let pos = vec![
            Vec3::ZERO,
            Vec3::new(1e-3, 0.0, 0.0),
            Vec3::new(5e-3, 0.0, 0.0),
        ];
        let radius = vec![0.6e-3; 3];
        let (_, mut old) = build_sorted(&pos, &radius, 0.0);
        let k = old.find(0, 1).unwrap();
        old.spring[k] = Vec3::new(0.0, 1e-6, 0.0);
        old.touching[k] = true;
        // new list where the two particles swapped order: new 0 = old 1, new 1 = old 0
        let swapped = vec![pos[1], pos[0], pos[2]];
        let (_, mut new) = build_sorted(&swapped, &radius, 0.0);
        new.carry_history_from(&old, &[1, 0, 2]);
        let k2 = new.find(0, 1).unwrap();
        assert!(new.touching[k2]);
        assert_eq!(new.spring[k2], Vec3::new(0.0, -1e-6, 0.0));
        assert!(
            new.rolling_spring.is_empty(),
            "no rolling springs unless the old list had them"
        );
        // EPSD rolling springs travel the same way, bit for bit, negated when swapped
        old.rolling_spring = vec![Vec3::ZERO; old.len()];
        old.rolling_spring[k] = Vec3::new(3e-7, 0.0, -1e-9);
        let (_, mut new) = build_sorted(&swapped, &radius, 0.0);
        new.carry_history_from(&old, &[1, 0, 2]);
        assert_eq!(new.rolling_spring.len(), new.len());
        assert_eq!(new.rolling_spring[k2], Vec3::new(-3e-7, 0.0, 1e-9));
        let (_, mut same) = build_sorted(&pos, &radius, 0.0);
        same.carry_history_from(&old, &[0, 1, 2]);
        assert_eq!(
            same.rolling_spring[same.find(0, 1).unwrap()],
            old.rolling_spring[k]
        );
    }
}
