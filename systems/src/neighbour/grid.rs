//! Uniform cell grid: sorts particles by cell and lists, for each particle, the
//! particles of higher index whose surfaces (plus reach) come within the cut-off.

use crate::Vec3;
use rayon::prelude::*;

/// A uniform grid over the bounding box of a set of points, cells at least `cell` wide.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    /// Lower corner, m.
    pub origin: Vec3,
    /// Cell edge, m.
    pub cell: f64,
    /// Cells along x, y, z.
    pub dims: [usize; 3],
    /// For each cell, the first sorted index in it (len = cells + 1).
    pub cell_start: Vec<u32>,
}

impl CellGrid {
    /// Grid over `points` with cells of at least `min_cell`; the cell is enlarged so the
    /// grid has at most about `8 n + 64` cells (a stray particle far away cannot blow up
    /// memory).
    pub fn covering(points: &[Vec3], min_cell: f64) -> CellGrid {
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for p in points.iter().filter(|p| p.is_finite()) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        let extent = (hi - lo).max(Vec3::ZERO);
        let mut cell = min_cell.max(1e-12);
        let max_cells = 8 * points.len() + 64;
        loop {
            let d = (extent / cell).floor() + Vec3::ONE;
            if d.x * d.y * d.z <= max_cells as f64 {
                let dims = [d.x as usize, d.y as usize, d.z as usize];
                return CellGrid {
                    origin: lo,
                    cell,
                    dims,
                    cell_start: Vec::new(),
                };
            }
            cell *= 1.26;
        }
    }

    /// Integer cell coordinates of `p` (clamped into the grid).
    #[inline]
    pub fn coords(&self, p: Vec3) -> [usize; 3] {
        let q = (p - self.origin) / self.cell;
        let c = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        [
            c(q.x, self.dims[0]),
            c(q.y, self.dims[1]),
            c(q.z, self.dims[2]),
        ]
    }

    /// Linear cell index of integer coordinates.
    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
}

/// Orders particles by cell, then by id (so the order does not depend on storage order),
/// and fills `grid.cell_start` for that order. Returns the permutation: sorted index →
/// input index.
pub fn sort_by_cell(grid: &mut CellGrid, points: &[Vec3], ids: &[u64]) -> Vec<u32> {
    let mut keyed: Vec<(u32, u64, u32)> = points
        .par_iter()
        .zip(ids.par_iter())
        .enumerate()
        .map(|(i, (p, id))| (grid.index(grid.coords(*p)) as u32, *id, i as u32))
        .collect();
    keyed.par_sort_unstable();
    let mut start = vec![0u32; grid.cells() + 1];
    for (c, _, _) in &keyed {
        start[*c as usize + 1] += 1;
    }
    for c in 0..grid.cells() {
        start[c + 1] += start[c];
    }
    grid.cell_start = start;
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

/// For sorted particle `i`, calls `f(j)` for every `j > i` with
/// `|xi − xj| < ri + rj + reach_i + reach_j + skin`, in ascending `j`.
///
/// `reach` is each particle's extra interaction range (its cohesive zone), `buf` a
/// scratch vector.
#[allow(clippy::too_many_arguments)]
pub fn neighbours_of(
    grid: &CellGrid,
    pos: &[Vec3],
    radius: &[f64],
    reach: &[f64],
    skin: f64,
    i: usize,
    buf: &mut Vec<u32>,
) {
    buf.clear();
    let p = pos[i];
    let c = grid.coords(p);
    let (ri, ei) = (radius[i], reach[i]);
    let lo = |v: usize| v.saturating_sub(1);
    let hi = |v: usize, n: usize| (v + 1).min(n - 1);
    for z in lo(c[2])..=hi(c[2], grid.dims[2]) {
        for y in lo(c[1])..=hi(c[1], grid.dims[1]) {
            let row = grid.index([0, y, z]);
            let x0 = row + lo(c[0]);
            let x1 = row + hi(c[0], grid.dims[0]);
            let s = (grid.cell_start[x0] as usize).max(i + 1);
            let e = grid.cell_start[x1 + 1] as usize;
            for j in s..e {
                let cut = ri + radius[j] + ei + reach[j] + skin;
                if (pos[j] - p).length_squared() < cut * cut {
                    buf.push(j as u32);
                }
            }
        }
    }
    buf.sort_unstable();
}

/// Brute-force reference of [`neighbours_of`] over all pairs (tests and checks).
pub fn brute_force_pairs(
    pos: &[Vec3],
    radius: &[f64],
    reach: &[f64],
    skin: f64,
) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let cut = radius[i] + radius[j] + reach[i] + reach[j] + skin;
            if (pos[j] - pos[i]).length_squared() < cut * cut {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}
