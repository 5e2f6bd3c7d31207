//! Hard cases for numerical stability (more in tests/guards.rs, tests/cohesive_stir.rs and
//! tests/rolling_cohesion.rs): each asserts no NaN, no silent loss of particles,
//! and the expected warning or error.

mod common;
use common::*;
use powdersim::scenario::*;
use powdersim::systems::resources::Integrator;
use powdersim::systems::Vec3;

fn all_finite(sim: &mut powdersim::run::Simulation) -> bool {
    states(sim)
        .iter()
        .all(|s| s.1.is_finite() && s.2.is_finite() && s.3.is_finite())
}

/// Two spheres of radius r at `z0` and `-z0` approaching at ±v.
fn pair(kn: f64, z0: f64, v: f64, dt: DtSpec) -> Scenario {
    let r = 1e-3;
    scenario(
        material(2500.0, kn, 0.5, 0.3),
        material(2500.0, kn, 0.5, 0.3),
        vec![
            particle(Vec3::new(0.0, 0.0, z0), Vec3::new(0.0, 0.0, -v), r),
            particle(Vec3::new(0.0, 0.0, -z0), Vec3::new(0.0, 0.0, v), r),
        ],
        vec![],
        None,
        Integrator::Verlet,
        dt,
    )
}

#[test]
fn a_time_step_above_the_stability_limit_fails_check_and_run_refuses_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("coarse.ron");
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron"),
    )
    .unwrap();
    std::fs::write(&file, text).unwrap();
    let exe = env!("CARGO_BIN_EXE_powdersim");
    let args = |cmd: &str| {
        let mut c = std::process::Command::new(exe);
        c.arg(cmd).arg(&file).args(["--set", "time.dt.Fixed=7e-6"]);
        c
    };
    let check = args("check").output().unwrap();
    let text = String::from_utf8_lossy(&check.stderr).to_string()
        + &String::from_utf8_lossy(&check.stdout);
    assert!(!check.status.success(), "{text}");
    assert!(text.contains("dt/t_col"), "{text}");
    let run = args("run")
        .args(["--out", dir.path().join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{text}");
    assert!(text.contains("refusing to run (pass --force"), "{text}");
}

#[test]
fn a_very_stiff_material_with_an_automatic_step_keeps_its_restitution() {
    // kn = 1e7 N/m: t_col ≈ 1.7e-6 s; dt = t_col/50 follows it
    let loaded = LoadedScenario {
        scenario: pair(1e7, 1.01e-3, 1.0, DtSpec::CollisionFraction(50.0)),
        path: "stiff.ron".into(),
    };
    let report = powdersim::check::check(&loaded);
    assert!(report.errors.is_empty() && report.dt < 1e-7, "{report:?}");
    let mut sim = simulation(loaded.scenario);
    for _ in 0..2000 {
        sim.step();
    }
    assert!(all_finite(&mut sim));
    let v = states(&mut sim)[0].2.z;
    println!("stiff pair: rebound {v:.5} m/s (ε = 0.5)");
    assert!((v - 0.5).abs() < 0.01, "{v}");
}

#[test]
fn coincident_centres_and_exactly_touching_spheres_stay_finite() {
    // coincident: the contact has no normal; nothing may turn NaN
    let mut sim = simulation(pair(1e5, 0.0, 0.0, DtSpec::CollisionFraction(50.0)));
    for _ in 0..100 {
        sim.step();
    }
    assert!(all_finite(&mut sim));
    // exactly touching at rest: zero overlap, zero force, no motion
    let mut sim = simulation(pair(1e5, 1e-3, 0.0, DtSpec::CollisionFraction(50.0)));
    for _ in 0..1000 {
        sim.step();
    }
    let st = states(&mut sim);
    assert!(
        st.iter().all(|s| s.2 == Vec3::ZERO && s.3 == Vec3::ZERO),
        "{st:?}"
    );
}

#[test]
fn particles_on_cell_and_domain_boundaries_are_kept_or_counted() {
    // a lattice of touching spheres whose centres sit on multiples of the cell size and
    // on the domain's faces: every one is either still there or counted as lost
    let r = 1e-3;
    let mut ps = Vec::new();
    for i in -2..=2 {
        for j in -2..=2 {
            ps.push(particle(
                Vec3::new(2.0 * r * i as f64, 2.0 * r * j as f64, 0.0),
                Vec3::ZERO,
                r,
            ));
        }
    }
    let mut s = scenario(
        material(2500.0, 1e5, 0.3, 0.5),
        material(2500.0, 1e5, 0.3, 0.5),
        ps,
        vec![],
        Some(Vec3::new(0.0, 0.0, -9.81)),
        Integrator::Gfx,
        DtSpec::CollisionFraction(50.0),
    );
    s.domain = DomainSpec {
        min: Vec3::new(-4.0 * r, -4.0 * r, -0.01),
        max: Vec3::new(4.0 * r, 4.0 * r, 0.01),
    };
    let mut sim = simulation(s);
    for _ in 0..5000 {
        sim.step();
    }
    let lost = sim
        .world()
        .resource::<powdersim::systems::resources::Counters>()
        .particles_lost;
    let left = states(&mut sim).len() as u64;
    println!("{left} left, {lost} lost");
    assert_eq!(left + lost, 25);
    assert!(all_finite(&mut sim));
}
