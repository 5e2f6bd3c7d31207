//! Hard cases for numerical stability, continued from tests/stability.rs: a 10 m/s impact
//! into a bed and a 10:1 size mixture whose contacts equal brute force. Each asserts no
//! NaN, no silent loss of particles, and the expected warning or error. (The thin fast
//! blade is in tests/stability_blade.rs, the resting bed in tests/stability_rest.rs.)

mod common;
use common::*;
use powdersim::run::{run, RunOptions, Simulation};
use powdersim::scenario::*;
use powdersim::systems::neighbour::system::ContactLists;
use powdersim::systems::resources::{Counters, Integrator};
use powdersim::systems::store::ParticleStore;
use powdersim::systems::Vec3;
use std::collections::BTreeSet;

/// The time step of the scenarios (fill_quick, bench, the thesis-size FT4 runs) for
/// particles of r 0.7–0.9 mm, ρ 2500 kg/m³, kn 1e5 N/m: 2e-6 s, t_col/6.4 at r = 0.8 mm.
const DEFAULT_DT: f64 = 2e-6;

/// A floor at z = 0 and four side planes at |x|, |y| = `half`, material "w".
fn open_box(half: f64) -> Vec<WallSpec> {
    [Vec3::Z, Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y]
        .iter()
        .map(|&n| {
            let point = if n == Vec3::Z { Vec3::ZERO } else { -n * half };
            plane(point, n)
        })
        .collect()
}

fn run_in(s: Scenario, dir: &std::path::Path) -> powdersim::run::Summary {
    let loaded = LoadedScenario {
        scenario: s,
        path: dir.join("test.ron"),
    };
    let opts = RunOptions {
        out: dir.to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    };
    run(loaded, &opts).unwrap()
}

#[test]
fn a_10_m_s_impact_into_a_bed_at_the_default_step_stays_below_the_overlap_stop() {
    // a simple-cubic bed of 8 × 8 × 4 touching spheres (r 0.8 mm) on a floor in a box,
    // and three spheres arriving at 10 m/s (one oblique) from 20 mm above its top
    let r = 0.8e-3;
    let mut ps = Vec::new();
    for k in 0..4 {
        for j in 0..8 {
            for i in 0..8 {
                let c = |n: i32| (2 * n - 7) as f64 * r;
                ps.push(particle(
                    Vec3::new(c(i), c(j), r + 2.0 * r * k as f64),
                    Vec3::ZERO,
                    r,
                ));
            }
        }
    }
    let top = 8.0 * r;
    let bed = ps.len();
    for (x, y, v) in [
        (0.0, 0.0, Vec3::new(0.0, 0.0, -10.0)),
        (2.5 * r, -3.1 * r, Vec3::new(0.0, 0.0, -10.0)),
        (-3.0 * r, 2.0 * r, Vec3::new(6.0, 0.0, -8.0)),
    ] {
        ps.push(particle(Vec3::new(x, y, top + 0.02 + r), v, r));
    }
    let mut s = scenario(
        material(2500.0, 1e5, 0.3, 0.75),
        material(2500.0, 1e5, 0.3, 0.75),
        ps,
        open_box(8.0 * r),
        Some(Vec3::new(0.0, 0.0, -9.81)),
        Integrator::Gfx,
        DtSpec::Fixed(DEFAULT_DT),
    );
    s.domain = DomainSpec {
        min: Vec3::new(-0.02, -0.02, -0.01),
        max: Vec3::new(0.02, 0.02, 0.2),
    };
    // the impactors arrive after ~2 ms; 4 ms more for the impact and the splash
    s.time.duration = 6e-3;
    let dir = tempfile::tempdir().unwrap();
    let sum = run_in(s, dir.path());
    println!(
        "10 m/s impact: {}, largest overlap {:.2} % of the diameter, {} steps beyond the warning level, {} lost",
        sum.status,
        100.0 * sum.max_overlap_ratio,
        sum.guards.overlap_warning_steps,
        sum.particles_lost
    );
    // measured: the deepest contact is 2.3 % of the diameter — beyond the 1 % warning
    // (warned once and counted), below the 10 % stop: the run completes
    assert_eq!(sum.status, "completed", "no NaN halt, no overlap stop");
    let stop = GuardSpec::default().overlap_stop;
    assert!(sum.max_overlap_ratio < stop && sum.max_overlap_ratio > 0.01);
    assert!(sum.guards.overlap_warning_steps > 0);
    assert_eq!(sum.particles_initial, bed + 3);
    assert_eq!(
        sum.particles_final as u64 + sum.particles_lost,
        (bed + 3) as u64
    );
    assert_eq!(
        sum.particles_lost, 0,
        "nothing can leave the domain in 6 ms"
    );
    // the impactors did hit the bed: none keeps half its speed
    let text = std::fs::read_to_string(dir.path().join("restart.json")).unwrap();
    let end: powdersim::systems::restart::RestartFile = serde_json::from_str(&text).unwrap();
    let hit: Vec<f64> = end
        .particles
        .iter()
        .filter(|p| p.id >= bed as u64)
        .map(|p| p.v.length())
        .collect();
    println!("impactor speeds at the end: {hit:?} m/s");
    assert!(hit.len() == 3 && hit.iter().all(|&v| v < 5.0), "{hit:?}");
}

/// Particle pairs by id, the smaller first.
type PairSet = BTreeSet<(u64, u64)>;

/// (touching pairs from the contact list, overlapping pairs by brute force), as id pairs
/// over the positions the step's contact pass used.
fn contacts_and_brute_force(sim: &mut Simulation) -> (PairSet, PairSet) {
    let w = sim.world();
    let store = w.resource::<ParticleStore>();
    let lists = w.resource::<ContactLists>();
    let key = |a: usize, b: usize| {
        let (a, b) = (store.id[a], store.id[b]);
        (a.min(b), a.max(b))
    };
    let mut listed = BTreeSet::new();
    for i in 0..lists.pairs.rows() {
        for k in lists.pairs.row(i) {
            if lists.pairs.touching[k] {
                listed.insert(key(i, lists.pairs.partner[k] as usize));
            }
        }
    }
    let mut brute = BTreeSet::new();
    for i in 0..store.len() {
        for j in i + 1..store.len() {
            let rsum = store.radius[i] + store.radius[j];
            if (store.pos[j] - store.pos[i]).length_squared() < rsum * rsum {
                brute.insert(key(i, j));
            }
        }
    }
    (listed, brute)
}

#[test]
fn a_10_to_1_mixture_finds_exactly_the_brute_force_contacts() {
    // two spheres of r 2 mm closing at 1 m/s through ~2000 spheres of r 0.2 mm on a
    // touching simple-cubic lattice, all with a random velocity of up to 0.3 m/s per axis
    let (rs, rb) = (0.2e-3, 2.0e-3);
    let bigs = [
        Vec3::new(2.4e-3, 2.4e-3, 2.4e-3),
        Vec3::new(6.6e-3, 2.4e-3, 2.4e-3),
    ];
    let mut rng = 7u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6
    };
    let mut ps: Vec<ParticleEntry> = bigs
        .iter()
        .zip([0.5, -0.5])
        .map(|(&c, v)| particle(c, Vec3::new(v, 0.0, 0.0), rb))
        .collect();
    for k in 0..12 {
        for j in 0..12 {
            for i in 0..23 {
                let x = Vec3::new(i as f64, j as f64, k as f64) * 2.0 * rs + Vec3::splat(rs);
                if bigs.iter().all(|c| (x - *c).length() >= rb + rs) {
                    ps.push(particle(x, Vec3::new(next(), next(), next()), rs));
                }
            }
        }
    }
    let n = ps.len();
    let walls = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
        .iter()
        .map(|&nrm| {
            let hi = Vec3::new(9.2e-3, 4.8e-3, 4.8e-3);
            let point = if nrm.max_element() > 0.0 {
                Vec3::ZERO
            } else {
                hi
            };
            plane(point, nrm)
        })
        .collect();
    let soft = material(2500.0, 1e3, 0.5, 0.5);
    let s = scenario(
        soft.clone(),
        soft,
        ps,
        walls,
        None,
        Integrator::Gfx,
        DtSpec::CollisionFraction(20.0),
    );
    let mut sim = simulation(s);
    let (mut seen, mut big_small, mut big_big) = (0, false, false);
    for step in 1..=2000 {
        sim.step();
        if step == 1 || step % 250 == 0 {
            let (listed, brute) = contacts_and_brute_force(&mut sim);
            let missed: Vec<_> = brute.difference(&listed).collect();
            let extra: Vec<_> = listed.difference(&brute).collect();
            assert!(
                missed.is_empty() && extra.is_empty(),
                "at step {step}: contacts missed {missed:?}, listed but not touching {extra:?}"
            );
            seen += listed.len();
            big_small |= listed.iter().any(|p| p.0 < 2 && p.1 >= 2);
            big_big |= listed.contains(&(0, 1));
        }
    }
    let builds = sim.world().resource::<Counters>().neighbour_builds;
    let st = states(&mut sim);
    println!("{n} particles (2 of r 2 mm), {seen} contacts compared, {builds} list builds, big–big contact seen: {big_big}");
    assert_eq!(st.len(), n, "none lost");
    assert!(st.iter().all(|s| s.1.is_finite() && s.2.is_finite()));
    assert!(
        big_small && builds > 3 && seen > 1000,
        "the case must exercise the lists"
    );
}
