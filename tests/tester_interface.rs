//! The tester interface itself: a toy tester defined here, with no change anywhere else,
//! runs through `powdersim::run::run_with_tester`, and the driver calls each of its hooks:
//! its plugin samples, its split happens at its time, its state goes into run_state.json,
//! its "tool in bed" starts the in-bed speed, and its report's file and summary fields
//! are written. The samples are checked against free fall, so a hook that is not called
//! (or a plugin not scheduled) fails the test.

mod common;

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use common::*;
use powdersim::run::{run_with_tester, RunOptions};
use powdersim::scenario::{DtSpec, LoadedScenario, Scenario, ScenarioError};
use powdersim::simulation::Simulation;
use powdersim::systems::components::{Particle, Position};
use powdersim::systems::resources::{Integrator, SimTime};
use powdersim::systems::sets::{Step, StepSet};
use powdersim::systems::Vec3;
use powdersim::testers::{Fields, Tester, TesterReport};
use std::path::Path;

const G: f64 = 9.81;
/// Time of the toy's split, s, and its height, m.
const SPLIT: (f64, f64) = (0.1, 0.14);

/// The toy tester: samples the height of particle 0 every `interval`, asks for one split.
struct HeightProbe {
    interval: f64,
}

/// The probe's samples: (t, z of particle 0).
#[derive(Resource, Default)]
struct HeightSamples {
    next: f64,
    rows: Vec<(f64, f64)>,
}

fn sample_height(
    time: Res<SimTime>,
    mut s: ResMut<HeightSamples>,
    q: Query<(&Particle, &Position)>,
) {
    if time.t + 1e-12 < s.next {
        return;
    }
    if let Some((_, x)) = q.iter().find(|(p, _)| p.id == 0) {
        s.rows.push((time.t, x.0.z));
    }
    s.next += 0.01;
}

struct HeightProbePlugin;

impl Plugin for HeightProbePlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(HeightSamples::default());
        app.add_systems(Step, sample_height.in_set(StepSet::Statistics));
    }
}

impl Tester for HeightProbe {
    fn validate(&self, _s: &Scenario) -> Vec<String> {
        if self.interval > 0.0 {
            Vec::new()
        } else {
            vec!["tester.HeightProbe.interval: must be > 0 s".into()]
        }
    }
    fn build(&self, app: &mut App, _loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        app.add_plugins(HeightProbePlugin);
        Ok(())
    }
    fn splits(&self, _world: &World) -> Vec<(f64, f64)> {
        vec![SPLIT]
    }
    fn tool_in_bed(&self, world: &World) -> bool {
        world.resource::<SimTime>().t >= 0.05
    }
    fn save_state(&self, world: &World) -> Fields {
        let mut f = Fields::new();
        let n = world.resource::<HeightSamples>().rows.len();
        f.insert("toy_samples_saved".into(), n.into());
        f
    }
    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let rows = &sim.world().resource::<HeightSamples>().rows;
        let mut csv = String::from("time_s,height_m\n");
        for (t, z) in rows {
            csv.push_str(&format!("{t:.6},{z:.9e}\n"));
        }
        std::fs::write(out.join("toy.csv"), csv)?;
        let mut fields = Fields::new();
        fields.insert("toy_samples".into(), rows.len().into());
        Ok(TesterReport {
            fields,
            console: vec![format!("toy: {} samples", rows.len())],
        })
    }
}

/// Ten particles in a column, falling freely from 0.10–0.28 m for 0.2 s.
fn falling_column() -> LoadedScenario {
    let m = material(2500.0, 1e5, 0.5, 0.5);
    let particles = (0..10)
        .map(|i| particle(Vec3::new(0.0, 0.0, 0.1 + 0.02 * i as f64), Vec3::ZERO, 1e-3))
        .collect();
    let mut s = scenario(
        m.clone(),
        m,
        particles,
        vec![],
        Some(Vec3::new(0.0, 0.0, -G)),
        Integrator::Verlet,
        DtSpec::Fixed(1e-5),
    );
    s.time.duration = 0.2;
    s.output.restart_interval = Some(0.05);
    LoadedScenario {
        scenario: s,
        path: "toy.ron".into(),
    }
}

fn options(out: &Path) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    }
}

#[test]
fn a_tester_defined_outside_the_registry_runs_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_with_tester(
        falling_column(),
        &options(dir.path()),
        &HeightProbe { interval: 0.01 },
    )
    .unwrap();
    assert_eq!(s.status, "completed");
    // its plugin ran: one sample at t = dt and every 0.01 s to 0.2 s, each on the free-fall parabola
    let csv = std::fs::read_to_string(dir.path().join("toy.csv")).unwrap();
    let rows: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let (t, z) = l.split_once(',').unwrap();
            (t.parse().unwrap(), z.parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 21, "{csv}");
    for (t, z) in &rows {
        let exact = 0.1 - 0.5 * G * t * t;
        assert!(
            (z - exact).abs() < 1e-6,
            "t = {t}: z = {z}, free fall {exact}"
        );
    }
    // its report: the summary fields at the top level and the console lines
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["toy_samples"], 21);
    assert_eq!(s.tester_console, vec!["toy: 21 samples".to_string()]);
    // its split at t = 0.1 s: the five particles above 0.14 m then are gone
    assert_eq!((s.particles_initial, s.particles_final), (10, 5));
    // its tool-in-bed signal: the in-bed speed is reported from t = 0.05 s
    assert!(
        summary["blade_in_bed_particle_steps_per_second"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // its state in run_state.json: the last restart write (t = 0.2 s) had all samples
    let state: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("run_state.json")).unwrap()).unwrap();
    let last = state["states"].as_array().unwrap().last().unwrap();
    assert_eq!(last["toy_samples_saved"], 21);
}

#[test]
fn a_tester_that_refuses_its_settings_refuses_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let e = run_with_tester(
        falling_column(),
        &options(dir.path()),
        &HeightProbe { interval: 0.0 },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("toy.ron") && e.contains("tester.HeightProbe.interval: must be > 0 s"),
        "{e}"
    );
    assert!(!dir.path().join("summary.json").exists());
}
