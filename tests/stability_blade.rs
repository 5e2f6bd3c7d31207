//! A thin fast blade (stability suite, issue 7): a plate a fifth of a particle diameter
//! thick, sweeping through a layer of particles at the scenarios' time step, never lets
//! a particle through its plane; where its per-step travel is large `check` warns, and
//! where the contacts it makes get too deep the overlap guard stops the run.

mod common;
use common::*;
use powdersim::run::Simulation;
use powdersim::scenario::MotionSpec as Motion;
use powdersim::scenario::*;
use powdersim::systems::components::{Particle, Position};
use powdersim::systems::resources::{Counters, Integrator};
use powdersim::systems::Vec3;
use std::io::Write;

/// Particle radius, m (the smallest of the bench and fill_quick beds).
const R: f64 = 0.7e-3;
/// Plate thickness, m: a fifth of a particle diameter.
const THICK: f64 = 0.28e-3;
/// Plate half-extent in y and z, m.
const HALF: f64 = 6e-3;
/// The scenarios' time step for these particles, s (t_col/5.8 at r = 0.7 mm).
const DT: f64 = 2e-6;

/// Writes an axis-aligned box as an OBJ file, outward normals.
fn write_box_obj(path: &std::path::Path, lo: Vec3, hi: Vec3) {
    let mut f = std::fs::File::create(path).unwrap();
    for i in 0..8 {
        let p = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        writeln!(f, "v {:e} {:e} {:e}", p.x, p.y, p.z).unwrap();
    }
    for q in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        writeln!(f, "f {} {} {} {}", q[0], q[1], q[2], q[3]).unwrap();
    }
}

/// Two staggered layers of 5 × 5 particles ahead of a plate at x = 0 sweeping +x.
fn blade_scenario(dir: &std::path::Path, speed: f64, overlap_stop: f64) -> Scenario {
    let obj = dir.join("plate.obj");
    write_box_obj(
        &obj,
        Vec3::new(-0.5 * THICK, -HALF, -HALF),
        Vec3::new(0.5 * THICK, HALF, HALF),
    );
    let m = material(2500.0, 1e5, 0.3, 0.5);
    let mut ps = Vec::new();
    for layer in 0..2 {
        for i in 0..5 {
            for j in 0..5 {
                let s = if layer == 1 { 0.5 } else { 0.0 };
                let y = (i as f64 - 2.0 + s) * 2.1 * R;
                let z = (j as f64 - 2.0 + s) * 2.1 * R;
                ps.push(particle(
                    Vec3::new(1.5e-3 + layer as f64 * 1.6 * R, y, z),
                    Vec3::ZERO,
                    R,
                ));
            }
        }
    }
    let mut s = scenario(
        m.clone(),
        m,
        ps,
        vec![],
        None,
        Integrator::Gfx,
        DtSpec::Fixed(DT),
    );
    s.guards.overlap_stop = overlap_stop;
    s.walls.push(WallSpec {
        name: "plate".into(),
        material: "w".into(),
        shape: WallShape::Mesh {
            file: obj.display().to_string(),
            scale: 1.0,
        },
        pose: Default::default(),
        motion: Motion::Constant {
            linear: Vec3::new(speed, 0.0, 0.0),
            angular: Vec3::ZERO,
        },
        after_fill: false,
    });
    s
}

/// What a sweep of the plate over `travel` metres did.
#[derive(Debug)]
struct Sweep {
    /// Particles whose centre was ever found behind the plate's mid-plane while inside
    /// its extent.
    through: usize,
    /// Largest overlap over the diameter (particle pairs and the plate).
    max_overlap: f64,
    /// Particles left (none may leave: the domain is ±1 m).
    left: usize,
    all_finite: bool,
}

fn sweep(speed: f64, travel: f64) -> Sweep {
    let dir = tempfile::tempdir().unwrap();
    let mut sim: Simulation = simulation(blade_scenario(dir.path(), speed, 1.0));
    let steps = (travel / (speed * DT)).ceil() as u64;
    let mut through = std::collections::BTreeSet::new();
    let mut all_finite = true;
    for step in 1..=steps {
        sim.step();
        let plate_x = speed * DT * step as f64;
        let w = sim.world();
        for (p, x) in w.query::<(&Particle, &Position)>().iter(w) {
            let x = x.0;
            all_finite &= x.is_finite();
            if x.y.abs() < HALF - R && x.z.abs() < HALF - R && x.x < plate_x {
                through.insert(p.id);
            }
        }
    }
    let max_overlap = sim.world().resource::<Counters>().max_overlap_ratio;
    Sweep {
        through: through.len(),
        max_overlap,
        left: states(&mut sim).len(),
        all_finite,
    }
}

fn check_warnings(speed: f64) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    let loaded = LoadedScenario {
        scenario: blade_scenario(dir.path(), speed, GuardSpec::default().overlap_stop),
        path: dir.path().join("s.ron"),
    };
    powdersim::check::check(&loaded).warnings
}

fn warns_per_step(w: &[String]) -> bool {
    w.iter()
        .any(|w| w.contains("walls[0] (plate)") && w.contains("per step"))
}

#[test]
fn a_thin_plate_at_5_m_s_pushes_every_particle_and_lets_none_through() {
    // 5 m/s at dt = 2e-6 s: 10 µm per step, 1.4 % of the radius, 3.6 % of the plate;
    // below check's 2 % level, so no warning
    assert!(!warns_per_step(&check_warnings(5.0)));
    let s = sweep(5.0, 8e-3);
    println!("5 m/s: {s:?}");
    assert!(s.all_finite);
    assert_eq!(s.left, 50);
    assert_eq!(s.through, 0, "a particle tunnelled through the plate");
    // measured 1.7 % of the diameter: beyond the 1 % warning, far from the 10 % stop
    assert!(s.max_overlap < GuardSpec::default().overlap_stop, "{s:?}");
}

#[test]
fn a_faster_plate_is_warned_by_check_and_stopped_by_the_overlap_guard_long_before_it_tunnels() {
    // Measured with the stop guard raised (`blade_speed_scan`): no particle gets through
    // up to 80 m/s (35 % overlap); at 160 m/s, where the plate moves 0.32 mm per step,
    // more than its own thickness, half of them do. At 40 m/s (11 % of the radius per
    // step) check warns and the default 10 % overlap stop ends the run with its message.
    assert!(warns_per_step(&check_warnings(40.0)));
    let dir = tempfile::tempdir().unwrap();
    let mut sc = blade_scenario(dir.path(), 40.0, GuardSpec::default().overlap_stop);
    sc.time.duration = 8e-3 / 40.0;
    let loaded = LoadedScenario {
        scenario: sc,
        path: dir.path().join("s.ron"),
    };
    let opts = powdersim::run::RunOptions {
        out: dir.path().to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    };
    let sum = powdersim::run::run(loaded, &opts).unwrap();
    println!("40 m/s: {}", sum.status);
    assert!(sum.status.starts_with("failed") && sum.status.contains("guards.overlap_stop"));
    assert_eq!(sum.particles_final, 50);
    let raised = sweep(40.0, 8e-3);
    assert_eq!(raised.through, 0, "{raised:?}");
    // the guard is what stands between a careless setting and tunnelling
    let reckless = sweep(160.0, 8e-3);
    println!("160 m/s with the guard raised: {reckless:?}");
    assert!(reckless.through > 0 && reckless.all_finite, "{reckless:?}");
}

#[test]
#[ignore = "a measurement: the speeds at which the plate's contacts deepen and it tunnels"]
fn blade_speed_scan() {
    for v in [5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0] {
        println!("{v} m/s: {:?}", sweep(v, 8e-3));
    }
}
