//! The FT4 compressibility tester: a simple-cubic stack of equal frictionless spheres
//! under the load-controlled piston compresses by the analytic (n + 1) σ d²/kn (each of
//! the 16 columns carries σ d², and each of its n + 1 contacts, floor and piston
//! included, overlaps by σ d²/kn); and a poured bed (ft4_compressibility_quick) is held
//! at each stress within 2 % once settled, and compresses more at every higher stress.

mod common;

use common::*;
use powdersim::run::{run, RunOptions};
use powdersim::scenario::MotionSpec as Motion;
use powdersim::scenario::*;
use powdersim::systems::resources::Integrator;
use powdersim::systems::walls::servo::ForceServo;
use powdersim::systems::Vec3;
use powdersim::testers::ft4_compressibility::{Ft4CompressibilitySpec, HoldSpec, ReferenceHeight};
use std::path::Path;

const EXE: &str = env!("CARGO_BIN_EXE_powdersim");

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .unwrap()
}

/// The stack: `side` × `side` columns of `layers` spheres of diameter `d`, touching, on
/// the floor; the piston's face 10 µm above the top.
fn stack(side: usize, layers: usize, d: f64, kn: f64, stresses: Vec<f64>) -> Scenario {
    let mut p = material(2500.0, kn, 0.5, 0.0);
    p.kt_over_kn = 1.0;
    let mut particles = Vec::new();
    let half = 0.5 * side as f64 * d;
    for i in 0..side {
        for j in 0..side {
            for k in 0..layers {
                let x = Vec3::new(
                    (i as f64 + 0.5) * d - half,
                    (j as f64 + 0.5) * d - half,
                    (k as f64 + 0.5) * d,
                );
                particles.push(particle(x, Vec3::ZERO, 0.5 * d));
            }
        }
    }
    let top = layers as f64 * d;
    let mut piston = plane(Vec3::new(0.0, 0.0, top + 1e-5), Vec3::NEG_Z);
    piston.name = "piston".into();
    // the bed's stiffness under the piston is 16 kn/(n + 1): a gain for a 2 ms loop
    let k_bed = (side * side) as f64 * kn / (layers + 1) as f64;
    let gain = 1.0 / (2e-3 * k_bed);
    piston.motion = Motion::ForceServo(ForceServo {
        direction: Vec3::NEG_Z,
        target_force: 0.0,
        gain,
        integral_gain: gain / 5e-3,
        max_speed: 5e-3,
        approach_speed: 1e-2,
        approach_below: 0.0,
        angular: Vec3::ZERO,
    });
    let mut floor = plane(Vec3::ZERO, Vec3::Z);
    floor.name = "floor".into();
    let mut s = scenario(
        p.clone(),
        p,
        particles,
        vec![floor, piston],
        None,
        Integrator::Gfx,
        DtSpec::Fixed(2e-6),
    );
    s.physics.spin = false;
    s.time.duration = 1.0;
    // the vessel's cross-section is the stack's: π D²/4 = side² d²
    let diameter = (4.0 * (side * side) as f64 * d * d / std::f64::consts::PI).sqrt();
    s.tester = Some(TesterSpec::Ft4Compressibility(Ft4CompressibilitySpec {
        piston: "piston".into(),
        vessel_diameter: diameter,
        normal_stresses: stresses,
        hold: HoldSpec {
            min_time: 0.05,
            max_time: 0.4,
            window: 0.02,
            height_tolerance: 1e-7,
            stress_tolerance: 1e-3,
        },
        sample_interval: 1e-3,
        reference: ReferenceHeight::Split,
    }));
    s
}

#[test]
fn a_simple_cubic_stack_compresses_by_the_analytic_strain() {
    let (side, layers, d, kn) = (4, 5, 2e-3, 1e4);
    let stresses = vec![500.0, 1000.0, 2000.0];
    let dir = tempfile::tempdir().unwrap();
    let loaded = LoadedScenario {
        scenario: stack(side, layers, d, kn, stresses.clone()),
        path: "stack.ron".into(),
    };
    let opts = RunOptions {
        out: dir.path().to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    };
    let s = run(loaded, &opts).unwrap();
    assert_eq!(s.status, "completed");
    let steps = s.tester["compressibility_steps"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(steps.len(), 3, "{steps:?}");
    let h0 = layers as f64 * d;
    let split = s.tester["compressibility_split_height_mm"]
        .as_f64()
        .unwrap();
    assert!((split - 1e3 * h0).abs() < 1e-9, "{split}");
    for (step, sigma) in steps.iter().zip(&stresses) {
        assert_eq!(step["settled"], true, "{step}");
        let h = 1e-3 * step["bed_height_mm"].as_f64().unwrap();
        let exact = (layers + 1) as f64 * sigma * d * d / kn;
        let measured = h0 - h;
        println!(
            "σ = {sigma} Pa: compression {measured:.6e} m, analytic {exact:.6e} m ({:+.3} %)",
            100.0 * (measured / exact - 1.0)
        );
        assert!(
            (measured / exact - 1.0).abs() < 0.01,
            "σ = {sigma} Pa: {measured} m against {exact} m"
        );
        // the strain of the stack is σ d/kn per sphere, (n + 1)/n of it with the walls
        let strain = step["compressibility_of_split_percent"].as_f64().unwrap() / 100.0;
        let analytic = sigma * d / kn * (layers + 1) as f64 / layers as f64;
        assert!(
            (strain / analytic - 1.0).abs() < 0.01,
            "{strain} {analytic}"
        );
    }
}

#[test]
fn a_poured_bed_is_held_at_each_stress_and_compresses_more_at_each() {
    let dir = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_compressibility_quick.ron");
    let out = std::process::Command::new(EXE)
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.path())
        .args(["--quiet", "--threads", "2"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{stdout}");
    let summary = json(&dir.path().join("summary.json"));
    let steps = summary["compressibility_steps"].as_array().unwrap();
    assert_eq!(steps.len(), 9);
    let cps: Vec<f64> = steps
        .iter()
        .map(|s| s["compressibility_percent"].as_f64().unwrap())
        .collect();
    assert!(
        cps.windows(2).all(|w| w[1] > w[0]),
        "compressibility must rise with stress: {cps:?}"
    );
    assert!(cps[8] > 0.1 && cps[8] < 20.0, "{cps:?}");
    // once settled, every sample of a step's last window is within 2 % of its target
    let series = std::fs::read_to_string(dir.path().join("compressibility_series.csv")).unwrap();
    let rows: Vec<(f64, f64, usize)> = series
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
            )
        })
        .collect();
    let window = 0.01;
    for (k, step) in steps.iter().enumerate() {
        assert_eq!(step["settled"], true, "step {}: {step}", k + 1);
        let target = step["target_stress_kPa"].as_f64().unwrap();
        let of_step: Vec<&(f64, f64, usize)> = rows.iter().filter(|r| r.2 == k + 1).collect();
        let end = of_step.last().unwrap().0;
        let worst = of_step
            .iter()
            .filter(|r| r.0 >= end - window - 1e-9)
            .map(|r| (r.1 - target).abs() / target)
            .fold(0.0, f64::max);
        assert!(
            worst < 0.02,
            "step {} ({target} kPa): a sample {:.2} % off",
            k + 1,
            100.0 * worst
        );
    }
    for f in ["compressibility.csv", "plots/compressibility.png"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
}
