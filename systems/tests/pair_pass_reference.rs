//! The pair pass and gather (queued four-lane law, row sums) against a brute-force loop
//! over all pairs with the scalar law of `lsd.rs`, on a random overlapping packing of
//! two materials, over several steps (so springs carry history, contacts open and
//! close). The row-sum path and the per-pair path of the gather must agree bit for bit;
//! the brute force sums in another order, so it agrees to round-off.

use powdersim_systems::contact::lsd::{
    contact_velocity, damping_ratio, normal_damping, normal_force_magnitude,
    reduced_mass_from_inverse, tangential_force, TangentialLaw,
};
use powdersim_systems::contact::pass::{gather, pair_pass, LsdOptions};
use powdersim_systems::material::{compile_pair_table, MaterialProps, PairTable};
use powdersim_systems::neighbour::grid::{sort_by_cell, CellGrid};
use powdersim_systems::neighbour::list::PairList;
use powdersim_systems::neighbour::walls::WallList;
use powdersim_systems::store::ParticleStore;
use powdersim_systems::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

const N: usize = 600;
const DT: f64 = 2e-6;

fn material(kn: f64, mu: f64, restitution: f64) -> MaterialProps {
    MaterialProps {
        density: 2500.0,
        kn,
        kt_over_kn: 0.8,
        ct_over_cn: 0.5,
        mu,
        restitution,
        mu_r: 0.0,
        kc_n: 0.0,
        sigma_c0: 0.0,
        sigma_c1: 0.0,
        muc_r: 0.0,
        youngs_modulus: None,
        poisson_ratio: None,
    }
}

/// A cell-sorted store of `N` spheres packed so that many overlap, moving and spinning.
fn random_store(rng: &mut ChaCha8Rng, skin: f64) -> (ParticleStore, CellGrid) {
    let side = 0.012;
    let mut pos = Vec::new();
    let mut radius = Vec::new();
    for _ in 0..N {
        pos.push(Vec3::new(
            rng.random_range(0.0..side),
            rng.random_range(0.0..side),
            rng.random_range(0.0..side),
        ));
        radius.push(rng.random_range(0.7e-3..0.9e-3));
    }
    let mut grid = CellGrid::covering(&pos, 2.0 * 0.9e-3 + skin);
    let ids: Vec<u64> = (0..N as u64).collect();
    let perm = sort_by_cell(&mut grid, &pos, &ids);
    let mut s = ParticleStore::default();
    for &p in &perm {
        let r: f64 = radius[p as usize];
        let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        s.entity.push(bevy_ecs::entity::Entity::PLACEHOLDER);
        s.id.push(p as u64);
        s.pos.push(pos[p as usize]);
        s.vel.push(Vec3::new(
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
        ));
        s.omega.push(Vec3::new(
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
        ));
        s.radius.push(r);
        s.inv_mass.push(1.0 / m);
        s.inv_inertia.push(1.0 / (0.4 * m * r * r));
        s.material.push(u16::from(rng.random_bool(0.3)));
        s.pos_at_build.push(pos[p as usize]);
    }
    s.force = vec![Vec3::ZERO; N];
    s.torque = vec![Vec3::ZERO; N];
    s.normal_force = vec![0.0; N];
    (s, grid)
}

fn build_list(s: &ParticleStore, grid: &CellGrid, table: &PairTable, skin: f64) -> PairList {
    let mut list = PairList::build(grid, &s.pos, &s.radius, &vec![0.0; N], skin);
    list.compute_damping(&s.inv_mass, &s.material, table, None);
    list
}

/// Brute force: every pair i < j, the scalar law, history kept in a map.
fn brute_force(
    s: &ParticleStore,
    table: &PairTable,
    springs: &mut HashMap<(usize, usize), Vec3>,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut f, mut t) = (vec![Vec3::ZERO; N], vec![Vec3::ZERO; N]);
    for i in 0..N {
        for j in i + 1..N {
            let d = s.pos[j] - s.pos[i];
            let rsum = s.radius[i] + s.radius[j];
            if d.length_squared() >= rsum * rsum {
                springs.remove(&(i, j));
                continue;
            }
            let dist = d.length();
            let n = d / dist;
            let p = table.get(s.material[i], s.material[j]);
            let m_red = reduced_mass_from_inverse(s.inv_mass[i], s.inv_mass[j]);
            let cn = normal_damping(damping_ratio(p.restitution), m_red, p.kn);
            assert!((p.gamma - damping_ratio(p.restitution)).abs() < 1e-15);
            let (ri, rj) = (s.radius[i], s.radius[j]);
            let v = contact_velocity(s.vel[i], s.vel[j], s.omega[i], s.omega[j], ri, rj, n);
            let vn = v.dot(n);
            let fn_mag = normal_force_magnitude(p.kn, cn, rsum - dist, vn, true);
            let law = TangentialLaw {
                kt: p.kt,
                ct: p.ct_over_cn * cn,
                mu: p.mu,
            };
            let spring = springs.entry((i, j)).or_insert(Vec3::ZERO);
            let ft = tangential_force(spring, n, v - vn * n, DT, &law, fn_mag);
            let force = ft - fn_mag * n;
            f[i] += force;
            f[j] -= force;
            t[i] += ri * n.cross(ft);
            t[j] += rj * n.cross(ft);
        }
    }
    (f, t)
}

fn close(a: Vec3, b: Vec3, scale: f64) -> bool {
    (a - b).length() <= 1e-9 * scale
}

#[test]
fn pair_pass_and_gather_match_brute_force_and_row_sums_are_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let table = compile_pair_table(
        &[
            ("a".into(), material(1e5, 0.5, 0.3)),
            ("b".into(), material(4e4, 0.05, 0.8)),
        ],
        &[],
    );
    let skin = 0.3 * 0.7e-3;
    let (mut s, grid) = random_store(&mut rng, skin);
    let mut list = build_list(&s, &grid, &table, skin);
    let walls = WallList::default();
    let mut springs = HashMap::new();
    let mut touching_max = 0;
    for step in 0..6 {
        let opt = |row_sums| LsdOptions {
            spring_dt: DT,
            clamp_tension: true,
            row_sums,
            hertz: false,
        };
        // the same step through the per-pair gather path, from a copy of the history
        let mut per_pair = list.clone();
        s.sync_spheres();
        pair_pass(&s, &mut per_pair, &table, opt(false));
        let mut s2 = s.clone();
        gather(&mut s2, &per_pair, &walls);
        pair_pass(&s, &mut list, &table, opt(true));
        gather(&mut s, &list, &walls);
        assert_eq!(list.spring, per_pair.spring);
        assert_eq!(
            s.force, s2.force,
            "row sums differ from the per-pair gather"
        );
        assert_eq!(s.torque, s2.torque);
        assert_eq!(s.normal_force, s2.normal_force);
        // with row sums the pair pass lists the touching pairs, and the gather scatters
        // those instead of reading every column entry
        assert!(per_pair.touching_pairs.is_empty() && !list.touching_pairs.is_empty());
        let (fb, tb) = brute_force(&s, &table, &mut springs);
        let fscale = fb.iter().map(|f| f.length()).fold(0.0, f64::max);
        let tscale = tb.iter().map(|t| t.length()).fold(0.0, f64::max);
        for i in 0..N {
            assert!(close(s.force[i], fb[i], fscale), "step {step} force {i}");
            assert!(close(s.torque[i], tb[i], tscale), "step {step} torque {i}");
        }
        touching_max = touching_max.max(list.touching.iter().filter(|&&t| t).count());
        // move everything a little so contacts open, close and slide
        for i in 0..N {
            let v = s.vel[i];
            s.pos[i] += 5e-6 * v / 0.3;
        }
    }
    assert!(
        touching_max > N,
        "only {touching_max} contacts: the packing is too loose"
    );
}

/// The pair pass that gives the EPSD rolling couples itself (no cohesion) writes the
/// couples and springs that the separate rolling pass writes, bit for bit, over steps
/// in which contacts open, close and springs wind up and saturate (the rebuilds, whose
/// carry-over is one code for both, are in tests/determinism.rs).
#[test]
fn fused_epsd_couples_equal_the_rolling_pass_bit_for_bit() {
    fused_against_rolling_pass(false, Epsd);
}

/// The same under Hertz–Mindlin: both paths take each pair's secant stiffness.
#[test]
fn fused_epsd_couples_equal_the_rolling_pass_under_hertz_mindlin() {
    fused_against_rolling_pass(true, Epsd);
}

/// Constant torque in the pair pass (driving spin and limit, no cohesion) and the
/// rolling pass's cap on them give the couples of the separate rolling pass, bit for bit.
#[test]
fn fused_constant_torque_couples_equal_the_rolling_pass_bit_for_bit() {
    fused_against_rolling_pass(false, ConstantTorque);
}

/// The same under Hertz–Mindlin (the elastic normal force of the limit from the secant
/// stiffness).
#[test]
fn fused_constant_torque_couples_equal_the_rolling_pass_under_hertz_mindlin() {
    fused_against_rolling_pass(true, ConstantTorque);
}

/// Which rolling model [`fused_against_rolling_pass`] runs.
#[derive(Clone, Copy, PartialEq)]
enum Model {
    Epsd,
    ConstantTorque,
}
use Model::*;

fn fused_against_rolling_pass(hertz: bool, model: Model) {
    use powdersim_systems::contact::pair_pass::pair_pass_with_rolling;
    use powdersim_systems::contact::rolling_pass::{pairs_in_lsd_pass, rolling_pass};
    use powdersim_systems::resources::{RollingModel, RollingNormalForce, RollingSettings};
    use powdersim_systems::walls::WallStore;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let rolling = |mu_r| MaterialProps {
        mu_r,
        youngs_modulus: hertz.then_some(1e8),
        poisson_ratio: hertz.then_some(0.3),
        ..material(1e5, 0.5, 0.3)
    };
    let table = compile_pair_table(
        &[("a".into(), rolling(0.2)), ("b".into(), rolling(0.05))],
        &[],
    );
    let skin = 0.3 * 0.7e-3;
    let (mut s, grid) = random_store(&mut rng, skin);
    // spins fast enough that many springs reach their limit within the steps
    for w in &mut s.omega {
        *w *= 30.0;
    }
    let settings = RollingSettings {
        model: match model {
            Epsd => RollingModel::Epsd(Default::default()),
            ConstantTorque => RollingModel::ConstantTorque,
        },
        hertz,
        // under Hertz–Mindlin the limit's elastic force takes the secant stiffness
        normal_force: if hertz {
            RollingNormalForce::Elastic
        } else {
            RollingNormalForce::Total
        },
        ..Default::default()
    };
    assert!(pairs_in_lsd_pass(Some(&settings), false));
    assert!(!pairs_in_lsd_pass(Some(&settings), true));
    assert!(!pairs_in_lsd_pass(None, false));
    let mut separate = build_list(&s, &grid, &table, skin);
    let mut fused = separate.clone();
    let (mut walls_a, mut walls_b) = (WallList::default(), WallList::default());
    let wall_store = WallStore::default();
    let opt = LsdOptions {
        spring_dt: DT,
        clamp_tension: true,
        row_sums: true,
        hertz,
    };
    let (mut saturated, mut wound, mut acting) = (0, 0, 0);
    for step in 0..8 {
        s.sync_spheres();
        pair_pass(&s, &mut separate, &table, opt);
        rolling_pass(
            &s,
            &mut separate,
            &mut walls_a,
            &wall_store,
            &table,
            &settings,
            DT,
            false,
        );
        pair_pass_with_rolling(&s, &mut fused, &table, opt, Some(&settings));
        rolling_pass(
            &s,
            &mut fused,
            &mut walls_b,
            &wall_store,
            &table,
            &settings,
            DT,
            true,
        );
        assert_eq!(fused.couple, separate.couple, "step {step}: couples differ");
        assert_eq!(
            fused.rolling_spring, separate.rolling_spring,
            "step {step}: springs differ"
        );
        assert_eq!(
            fused.result, separate.result,
            "step {step}: the LSD results changed"
        );
        // the gather through the listed touching pairs against the one through every
        // column entry (the list emptied), couples included: bit for bit
        let mut through_columns = fused.clone();
        through_columns.touching_pairs.clear();
        let (mut listed_store, mut column_store) = (s.clone(), s.clone());
        gather(&mut listed_store, &fused, &walls_b);
        gather(&mut column_store, &through_columns, &walls_b);
        assert!(!listed_store.couple.is_empty());
        let (l, c) = (&listed_store, &column_store);
        assert_same(step, "force", &l.force, &c.force);
        assert_same(step, "torque", &l.torque, &c.torque);
        assert_same(step, "normal force", &l.normal_force, &c.normal_force);
        assert_same(step, "couple", &l.couple, &c.couple);
        for k in 0..fused.len() {
            if fused.touching[k] {
                acting += usize::from(fused.couple[k] != Vec3::ZERO);
                if model == Epsd {
                    wound += usize::from(fused.rolling_spring[k] != Vec3::ZERO);
                    saturated += usize::from(fused.couple[k] == fused.rolling_spring[k]);
                }
            } else {
                assert_eq!(
                    fused.couple[k],
                    Vec3::ZERO,
                    "step {step}: a separated pair keeps a couple"
                );
            }
        }
        for i in 0..N {
            let v = s.vel[i];
            s.pos[i] += 5e-6 * v / 0.3;
            let w = s.omega[i];
            s.omega[i] = w * 0.9 + Vec3::new(w.y, w.z, w.x) * 0.1;
        }
    }
    match model {
        Epsd => assert!(
            wound > 1000 && saturated > 100,
            "too few wound ({wound}) or saturated ({saturated}) springs to test"
        ),
        ConstantTorque => assert!(acting > 1000, "too few couples ({acting}) to test"),
    }
}

/// Fails naming the first particle whose gathered `what` differs between the two
/// gathers, with both values (comparing the whole columns with `assert_eq!` would print
/// thousands of entries).
fn assert_same<T: PartialEq + std::fmt::Debug>(
    step: usize,
    what: &str,
    listed: &[T],
    columns: &[T],
) {
    assert_eq!(
        listed.len(),
        columns.len(),
        "step {step}: {what}: lengths differ"
    );
    if let Some(i) = (0..listed.len()).find(|&i| listed[i] != columns[i]) {
        panic!(
            "step {step}: particle {i}'s gathered {what} differs: listed pairs {:?}, every column entry {:?}",
            listed[i], columns[i]
        );
    }
}
