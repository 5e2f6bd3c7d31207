//! The neighbour search stays exact for a 10:1 size mixture (stability suite, issue 7):
//! a few spheres ten times the radius of the rest, the grid sized by the largest as the
//! engine sizes it, and the cell list compared with brute force over all pairs.

use powdersim_systems::neighbour::grid::{brute_force_pairs, sort_by_cell, CellGrid};
use powdersim_systems::neighbour::list::PairList;
use powdersim_systems::Vec3;
use proptest::prelude::*;

/// Candidate pairs (input indices, smaller first) found by the cell search, with the
/// cell edge the engine uses (`2 (r_max + reach_max) + skin`).
fn cell_search(pos: &[Vec3], radius: &[f64], reach: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let rmax = radius.iter().copied().fold(0.0, f64::max);
    let emax = reach.iter().copied().fold(0.0, f64::max);
    let mut grid = CellGrid::covering(pos, 2.0 * (rmax + emax) + skin);
    let ids: Vec<u64> = (0..pos.len() as u64).collect();
    let perm = sort_by_cell(&mut grid, pos, &ids);
    let sorted = |v: &[f64]| perm.iter().map(|&i| v[i as usize]).collect::<Vec<f64>>();
    let p: Vec<Vec3> = perm.iter().map(|&i| pos[i as usize]).collect();
    let list = PairList::build(&grid, &p, &sorted(radius), &sorted(reach), skin);
    let mut got = Vec::new();
    for i in 0..list.rows() {
        for k in list.row(i) {
            let (a, b) = (perm[i], perm[list.partner[k] as usize]);
            got.push((a.min(b), a.max(b)));
        }
    }
    got.sort_unstable();
    got
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Radii of exactly r and 10 r (1–8 big ones among up to 600), positions in a box a
    /// few big diameters wide, some snapped onto multiples of the small diameter (cell
    /// faces of a small-sized grid), a skin up to 0.3 r and a cohesive reach up to 0.1 r.
    #[test]
    fn a_10_to_1_mixture_is_searched_exactly(
        small in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, any::<bool>()), 1..600),
        big in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..8),
        skin in 0.0f64..0.3,
        reach in 0.0f64..0.1,
    ) {
        let r = 1e-4;
        let side = Vec3::new(60.0, 40.0, 40.0) * r;
        let mut pos = Vec::new();
        let mut radius = Vec::new();
        for &(x, y, z) in &big {
            pos.push(Vec3::new(x, y, z) * side);
            radius.push(10.0 * r);
        }
        for &(x, y, z, snap) in &small {
            let mut p = Vec3::new(x, y, z) * side;
            if snap {
                p = (p / (2.0 * r)).round() * 2.0 * r;
            }
            pos.push(p);
            radius.push(r);
        }
        let reach: Vec<f64> = radius.iter().map(|&ri| reach * ri).collect();
        let skin = skin * r;
        let got = cell_search(&pos, &radius, &reach, skin);
        let mut want = brute_force_pairs(&pos, &radius, &reach, skin);
        want.sort_unstable();
        prop_assert_eq!(got, want);
    }
}

#[test]
fn big_spheres_touching_across_many_small_cells_are_found() {
    // two big spheres just touching along each axis, with small ones around: the pair
    // spans the width of twenty small diameters
    let r = 1e-4;
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        let mut pos = vec![Vec3::ZERO, axis * 20.0 * r * (1.0 - 1e-12)];
        let mut radius = vec![10.0 * r, 10.0 * r];
        for i in 0..50 {
            pos.push(Vec3::new(i as f64, (i * 7 % 13) as f64, (i * 3 % 11) as f64) * 2.0 * r);
            radius.push(r);
        }
        let reach = vec![0.0; pos.len()];
        let got = cell_search(&pos, &radius, &reach, 0.0);
        assert!(got.contains(&(0, 1)), "{axis:?}");
        let mut want = brute_force_pairs(&pos, &radius, &reach, 0.0);
        want.sort_unstable();
        assert_eq!(got, want);
    }
}
