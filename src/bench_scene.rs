//! `powdersim bench --scene ft4`: the stepping rate of a real FT4 scene with the blade in
//! the bed, as users run it (spin, rolling resistance, the meshed blade turning on its helix,
//! FT4 sampling), not the bench's plain bed.
//!
//! The scene's own fill is run once and cached. The blade is then put into the settled bed
//! `depth` below its surface (the mean over columns of the highest particle top, as the run
//! reports it): the particles it would overlap are removed ("carved"), its helix is started
//! there, and after a warm-up of blade motion the stepping alone is timed. Outputs (logs,
//! restart files, VTK) are off: the run's figure over the blade-in-bed part
//! (`summary.json` `blade_in_bed_particle_steps_per_second`) is the bench's plus their cost.

use crate::bench::{measure, BenchResult};
use crate::run::{RunOptions, Simulation};
use crate::scenario::*;
use powdersim_systems::geometry::ContactScratch;
use powdersim_systems::restart::RestartFile;
use powdersim_systems::walls::kinematics::{state_at, RigidPose};
use powdersim_systems::walls::WallGeometry;
use powdersim_systems::{Quat, Vec3};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The thesis's FT4 scene (`scenarios/ft4_bfe_5977.ron`), built in so `--scene ft4` works
/// from any folder.
pub const FT4_SCENE: &str = include_str!("../scenarios/ft4_bfe_5977.ron");

/// Where the built-in scene's file lives in the repository (for messages).
const FT4_SCENE_PATH: &str = "scenarios/ft4_bfe_5977.ron";

/// Options of a scene bench.
#[derive(Clone, Debug)]
pub struct SceneBenchOptions {
    /// `ft4` (the built-in thesis scene) or the path of a scenario with an FT4 tester.
    pub scene: String,
    /// `--set` overrides applied to the scene.
    pub sets: Vec<String>,
    /// Depth of the blade's bottom below the bed surface, m.
    pub depth: f64,
    /// Wall seconds of stepping to measure.
    pub seconds: f64,
    /// Steps of blade motion before the measurement.
    pub warmup_steps: u64,
    /// Switch the rolling model to EPSD (default parameters).
    pub epsd: bool,
    /// A settled bed to use instead of the scene's own (cached) fill.
    pub bed: Option<PathBuf>,
}

/// What the scene bench put where.
#[derive(Clone, Debug, Serialize)]
pub struct SceneInfo {
    /// The scenario's name.
    pub scenario: String,
    /// The settled bed used (a restart file).
    pub bed: String,
    /// Bed surface before the blade was put in, m.
    pub bed_surface_m: f64,
    /// Height of the blade's bottom at the start of the warm-up, m.
    pub blade_start_m: f64,
    /// Height of the blade's bottom when the measurement ended, m.
    pub blade_end_m: f64,
    /// Particles removed where the blade was put.
    pub carved: usize,
    /// The bed with the blade's place carved out (restart file, kept), for a run of the
    /// same scene: `--set particles=Restart("…")` and the helix's `start_height`.
    pub carved_bed: String,
    /// The rolling model (`ConstantTorque`, `Epsd` or `None`).
    pub rolling_model: String,
    /// Steps of blade motion before the measurement.
    pub warmup_steps: u64,
    /// FT4 samples recorded during warm-up and measurement.
    pub ft4_samples: usize,
}

/// Loads the scene: the built-in `ft4` or a file, with overrides, validated.
pub fn load_scene(scene: &str, sets: &[String]) -> Result<LoadedScenario, ScenarioError> {
    if scene == "ft4" {
        load_text(FT4_SCENE, Path::new(FT4_SCENE_PATH), sets)
    } else {
        load(Path::new(scene), sets)
    }
}

/// The wall index of the FT4 tester's blade, checked to move on an FT4 helix.
fn blade_index(loaded: &LoadedScenario) -> Result<usize, ScenarioError> {
    let file = loaded.path.display();
    let Some(TesterSpec::Ft4(t)) = &loaded.scenario.tester else {
        return Err(ScenarioError(format!(
            "{file}: tester: bench --scene needs a scenario with an FT4 tester (tester: Some(Ft4(...)))"
        )));
    };
    let i = loaded
        .scenario
        .walls
        .iter()
        .position(|w| w.name == t.blade)
        .ok_or_else(|| {
            ScenarioError(format!(
                "{file}: tester.Ft4.blade: no wall is named '{}'",
                t.blade
            ))
        })?;
    if !matches!(loaded.scenario.walls[i].motion, MotionSpec::Ft4Helix { .. }) {
        return Err(ScenarioError(format!(
            "{file}: walls[{i}] ({}).motion: bench --scene needs the blade on Ft4Helix(...), the motion it \
             starts at the chosen depth",
            t.blade
        )));
    }
    Ok(i)
}

/// A short hash of the scene's fill (what decides the settled bed), for the cache name.
fn fill_key(s: &Scenario) -> String {
    let mut fill = s.clone();
    fill.tester = None;
    fill.output = quiet_output();
    fill.time.duration = 0.0;
    let text = serde_json::to_string(&fill).unwrap_or_default();
    format!("{}-{:016x}", s.name, fnv1a(&text))
}

/// FNV-1a of `text`: stable across builds and machines (std's hasher is not).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// No logs, restart files or visual output.
fn quiet_output() -> OutputSpec {
    OutputSpec {
        log_interval: 0.0,
        restart_interval: None,
        vtk: None,
        ensight: None,
    }
}

/// The scene's settled bed: `--bed`, the scenario's own restart source, or its fill run
/// once and cached in the temporary folder.
fn settled_bed(
    loaded: &LoadedScenario,
    opts: &SceneBenchOptions,
    progress: bool,
) -> anyhow::Result<PathBuf> {
    if let Some(b) = &opts.bed {
        return Ok(b.clone());
    }
    if let ParticleSource::Restart(p) = &loaded.scenario.particles {
        return Ok(loaded.resolve(p));
    }
    let dir = std::env::temp_dir().join("powdersim-bench");
    let path = dir.join(format!("scene-{}.restart.json", fill_key(&loaded.scenario)));
    if path.exists() {
        return Ok(path);
    }
    std::fs::create_dir_all(&dir)?;
    eprintln!(
        "bench: running the fill of {} once (cached in {}; --bed FILE uses a settled bed you have)",
        loaded.scenario.name,
        path.display()
    );
    let mut fill = loaded.clone();
    fill.scenario.tester = None;
    fill.scenario.output = quiet_output();
    fill.scenario.time.duration = 0.0;
    let out = dir.join(format!("fill-{}", fill_key(&loaded.scenario)));
    let run_opts = RunOptions {
        out: out.clone(),
        progress,
        interrupt: Default::default(),
    };
    crate::run::run(fill, &run_opts)?;
    std::fs::copy(out.join("fill.restart.json"), &path)?;
    Ok(path)
}

/// The blade's pose at the start of its helix, as the run spawns it.
fn start_pose(w: &WallSpec) -> RigidPose {
    let initial = RigidPose::new(
        w.pose.translation,
        Quat::from_axis_angle(w.pose.axis.normalize_or(Vec3::Z), w.pose.angle),
    );
    state_at(&w.motion.to_motion(), &initial, 0.0).pose
}

/// Removes from `file` the particles that `geometry` at `pose` would overlap or enclose
/// (and their contact history); returns how many.
pub fn carve(file: &mut RestartFile, geometry: &WallGeometry, pose: &RigidPose) -> usize {
    let WallGeometry::Mesh(mesh) = geometry else {
        return 0;
    };
    let mut scratch = ContactScratch::default();
    let mut hits = Vec::new();
    let before = file.particles.len();
    file.particles.retain(|p| {
        let local = pose.inverse_transform_point(p.x);
        !mesh.takes_sphere(local, p.r, &mut scratch, &mut hits)
    });
    let kept: std::collections::HashSet<u64> = file.particles.iter().map(|p| p.id).collect();
    file.pairs
        .retain(|c| kept.contains(&c.a) && kept.contains(&c.b));
    file.wall_contacts.retain(|c| kept.contains(&c.particle));
    before - file.particles.len()
}

/// Runs the scene bench with the current rayon pool.
pub fn bench_scene(opts: &SceneBenchOptions, progress: bool) -> anyhow::Result<BenchResult> {
    let mut loaded = load_scene(&opts.scene, &opts.sets)?;
    let blade = blade_index(&loaded)?;
    let bed = settled_bed(&loaded, opts, progress)?;
    let mut file = crate::restart_file::read_restart(&bed)?;
    let tops: Vec<(Vec3, f64)> = file.particles.iter().map(|p| (p.x, p.r)).collect();
    let surface = powdersim_systems::bed::bed_surface(&tops)
        .ok_or_else(|| anyhow::anyhow!("{}: the settled bed has no particles", bed.display()))?;
    let blade_start = surface - opts.depth;
    let s = &mut loaded.scenario;
    let w = &mut s.walls[blade];
    if let MotionSpec::Ft4Helix {
        start_height,
        stop_height,
        direction,
        ..
    } = &mut w.motion
    {
        let below = match direction {
            crate::testers::ft4::motion::HelixDirection::Down => *stop_height,
            crate::testers::ft4::motion::HelixDirection::Up => f64::NEG_INFINITY,
        };
        if blade_start.is_nan() || blade_start <= below.max(0.0) {
            anyhow::bail!(
                "--depth {:.1} mm: the blade would start at {:.2} mm, below its helix's end ({:.2} mm) or the \
                 floor, in a bed whose surface is at {:.2} mm: use a smaller --depth",
                1e3 * opts.depth,
                1e3 * blade_start,
                1e3 * below.max(0.0),
                1e3 * surface
            );
        }
        *start_height = blade_start;
    }
    w.after_fill = false;
    let geometry = crate::app::wall_geometry(&loaded, blade, &loaded.scenario.walls[blade])?;
    let carved = carve(
        &mut file,
        &geometry,
        &start_pose(&loaded.scenario.walls[blade]),
    );
    // kept, so that `powdersim run` can start from the same bed (README, "Speed")
    let carved_path = std::env::temp_dir().join("powdersim-bench").join(format!(
        "bed-{:016x}-blade-at-{:.0}um.restart.json",
        fnv1a(
            &std::fs::canonicalize(&bed)
                .unwrap_or(bed.clone())
                .display()
                .to_string()
        ),
        1e6 * blade_start
    ));
    std::fs::create_dir_all(carved_path.parent().unwrap_or(Path::new(".")))?;
    crate::io::write_atomic(&carved_path, &serde_json::to_vec(&file)?)?;
    let s = &mut loaded.scenario;
    s.particles = ParticleSource::Restart(carved_path.display().to_string());
    s.output = quiet_output();
    if opts.epsd {
        s.physics.rolling_model =
            powdersim_systems::resources::RollingModel::Epsd(Default::default());
    }
    let rolling_model = if !s.physics.rolling_resistance {
        "None".to_string()
    } else {
        match s.physics.rolling_model {
            powdersim_systems::resources::RollingModel::Epsd(_) => "Epsd".into(),
            _ => "ConstantTorque".into(),
        }
    };
    let scenario_name = s.name.clone();
    let blade_name = s.walls[blade].name.clone();
    let mut sim = Simulation::new(loaded)?;
    let m = measure(&mut sim, opts.warmup_steps, opts.seconds);
    let blade_end = sim
        .wall_pose(&blade_name)
        .map_or(f64::NAN, |p| p.translation.z);
    let ft4_samples = sim
        .world()
        .get_resource::<crate::testers::ft4::analysis::sampler::Ft4Sampler>()
        .map_or(0, |s| s.samples.len());
    let mut r = m.result(&mut sim, bed.display().to_string());
    r.scene = Some(SceneInfo {
        scenario: scenario_name,
        bed: bed.display().to_string(),
        bed_surface_m: surface,
        blade_start_m: blade_start,
        blade_end_m: blade_end,
        carved,
        carved_bed: carved_path.display().to_string(),
        rolling_model,
        warmup_steps: opts.warmup_steps,
        ft4_samples,
    });
    Ok(r)
}
