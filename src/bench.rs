//! `powdersim bench`: particle-steps per second on a settled dense bed (the FT4 bed:
//! r 0.7–0.9 mm in a 25 mm cylinder, dt 2e-6 s), for the stepping alone.

use crate::run::{RunOptions, Simulation};
use crate::scenario::MotionSpec;
use crate::scenario::*;
use crate::testers::ft4::motion::HelixDirection;
use powdersim_systems::fill::{FillRegion, RadiusDistribution};
use powdersim_systems::material::MaterialProps;
use powdersim_systems::neighbour::RebuildRule;
use powdersim_systems::Vec3;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Bench options.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Particles in the bed.
    pub particles: usize,
    /// Wall seconds of stepping to measure.
    pub seconds: f64,
    /// Seed of the fill.
    pub seed: u64,
    /// Add the FT4 blade (meshed), settled into the bed and turning down its helix.
    pub blade: bool,
    /// Switch rolling resistance on (the thesis's μr = 0.2).
    pub rolling: bool,
    /// With `rolling`: the EPSD model (Ai et al. 2011, default parameters) instead of
    /// constant torque.
    pub epsd: bool,
    /// Switch cohesion on (the thesis's strongest: kc,n = −1000 N/m, σc1 = 0.03).
    pub cohesion: bool,
    /// Switch particle spin off (no torques integrated, no contact torques needed).
    pub no_spin: bool,
    /// The Hertz–Mindlin law instead of LSD ([`BENCH_YOUNGS_MODULUS`], ν 0.25).
    pub hertz: bool,
}

/// Young's modulus of the bench material under `--hertz`, Pa: soft enough (E* 2.7 GPa)
/// that the LSD bed's contacts, about as stiff at their resting overlaps, stay settled at
/// the bench's dt of 2e-6 s.
pub const BENCH_YOUNGS_MODULUS: f64 = 5e9;

/// One bench measurement.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// particles × steps / wall seconds.
    pub particle_steps_per_second: f64,
    /// Particles stepped.
    pub particles: usize,
    /// Rayon threads.
    pub threads: usize,
    /// Steps measured.
    pub steps: u64,
    /// Wall seconds measured.
    pub wall_seconds: f64,
    /// Neighbour builds during the measurement.
    pub neighbour_builds: u64,
    /// Candidate pairs in the list at the end.
    pub candidate_pairs: usize,
    /// Height of the bed top, m.
    pub bed_top: f64,
    /// The cached bed used.
    pub bed: String,
    /// Wall seconds per stage of the step during the measurement.
    pub stage_seconds: std::collections::BTreeMap<String, f64>,
    /// Peak resident memory of the process (VmHWM), bytes, where the OS reports it.
    pub peak_rss_bytes: Option<u64>,
    /// `peak_rss_bytes` over the particle count.
    pub bytes_per_particle: Option<f64>,
    /// With `--scene`: the scene, its bed and where the blade was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<crate::bench_scene::SceneInfo>,
}

/// The bench material (the thesis's particle without rolling resistance or cohesion).
pub fn bench_material() -> MaterialProps {
    MaterialProps {
        density: 2500.0,
        kn: 1e5,
        kt_over_kn: 1.0,
        ct_over_cn: 1.0,
        mu: 0.75,
        restitution: 0.3,
        mu_r: 0.0,
        kc_n: 0.0,
        sigma_c0: 0.0,
        sigma_c1: 0.0,
        muc_r: 0.0,
        youngs_modulus: None,
        poisson_ratio: None,
    }
}

/// The largest plain bed poured into the 25 mm vessel; a larger one gets a wider vessel
/// of the same bed height, so that the cost per particle-step can be compared across N.
pub const VESSEL_BED: usize = 6000;

/// Radius of the bench vessel for `n` particles, m: 12.5 mm up to [`VESSEL_BED`] (and
/// always with the blade), then growing as sqrt(n) so the bed keeps its height.
pub fn bench_vessel_radius(n: usize, blade: bool) -> f64 {
    if blade || n <= VESSEL_BED {
        0.0125
    } else {
        0.0125 * (n as f64 / VESSEL_BED as f64).sqrt()
    }
}

/// The bench scenario: `n` particles poured into a cylinder ([`bench_vessel_radius`])
/// and settled.
pub fn bench_scenario(n: usize, seed: u64, blade: bool) -> Scenario {
    let r_vessel = bench_vessel_radius(n, blade);
    let widening = (r_vessel / 0.0125).powi(2);
    let per_layer = if blade { 95.0 } else { 120.0 } * widening;
    let height = ((n as f64 / per_layer).ceil() + 2.0) * 1.8e-3 + 0.002;
    let half_width = r_vessel + 0.0075;
    let mut materials = std::collections::BTreeMap::new();
    materials.insert("powder".to_string(), bench_material());
    materials.insert("wall".to_string(), bench_material());
    Scenario {
        name: format!("bench_{n}"),
        description: "settled dense bed for powdersim bench".into(),
        seed,
        materials,
        pairs: vec![],
        // gravity, spin on, gfx; rolling and cohesion are switched by the bench flags
        physics: PhysicsSpec::default(),
        time: TimeSpec {
            duration: 0.0,
            dt: DtSpec::Fixed(2e-6),
        },
        neighbour: NeighbourSpec {
            skin_over_rmin: 0.3,
            rebuild: RebuildRule::Displacement,
        },
        domain: DomainSpec {
            min: Vec3::new(-half_width, -half_width, -0.01),
            max: Vec3::new(half_width, half_width, height + 0.02),
        },
        walls: vec![
            WallSpec {
                name: "floor".into(),
                material: "wall".into(),
                shape: WallShape::Plane {
                    point: Vec3::ZERO,
                    normal: Vec3::Z,
                    radius: None,
                    hole_radius: None,
                },
                pose: Default::default(),
                motion: Default::default(),
                after_fill: false,
            },
            WallSpec {
                name: "vessel".into(),
                material: "wall".into(),
                shape: WallShape::CylinderInside {
                    base: Vec3::ZERO,
                    axis: Vec3::Z,
                    radius: r_vessel,
                    height: height + 0.01,
                },
                pose: Default::default(),
                motion: Default::default(),
                after_fill: false,
            },
        ]
        .into_iter()
        .chain(blade.then(bench_blade))
        .collect(),
        particles: ParticleSource::Fill(FillSpec {
            region: FillRegion::Cylinder {
                base: Vec3::ZERO,
                radius: r_vessel,
                height,
            },
            count: n,
            radius: RadiusDistribution::Uniform {
                min: 0.7e-3,
                max: 0.9e-3,
            },
            material: "powder".into(),
            velocity: Vec3::new(0.0, 0.0, -0.1),
            group: 0,
            settle: SettleSpec {
                mean_kinetic_energy: 1e-10,
                max_time: 0.5,
                min_time: 0.15,
                check_interval: 0.005,
                ..Default::default()
            },
            split_height: None,
        }),
        guards: Default::default(),
        output: OutputSpec {
            log_interval: 0.0,
            // a wide bed's pour takes hours: checkpointed, so a stopped one goes on
            restart_interval: (n > VESSEL_BED).then_some(0.01),
            vtk: None,
            ensight: None,
        },
        tester: None,
    }
}

/// Height of the blade's bottom edge in the bench bed, m.
pub const BENCH_BLADE_HEIGHT: f64 = 0.02;

/// The FT4 blade wall (fixed; the bench gives it the helix after the bed settled).
pub fn bench_blade() -> WallSpec {
    WallSpec {
        name: "blade".into(),
        material: "wall".into(),
        shape: WallShape::Ft4Blade(Default::default()),
        pose: PoseSpec {
            translation: Vec3::new(0.0, 0.0, BENCH_BLADE_HEIGHT),
            ..Default::default()
        },
        motion: MotionSpec::Fixed,
        after_fill: false,
    }
}

fn cache_path(n: usize, seed: u64, blade: bool) -> PathBuf {
    let b = match (blade, n > VESSEL_BED) {
        (true, _) => "-blade",
        (false, true) => "-wide",
        (false, false) => "",
    };
    std::env::temp_dir()
        .join("powdersim-bench")
        .join(format!("bed-{n}-seed{seed}{b}-v3.restart.json"))
}

/// Returns the cached settled bed for `n` particles, making it first if needed.
pub fn settled_bed(n: usize, seed: u64, blade: bool, progress: bool) -> anyhow::Result<PathBuf> {
    let path = cache_path(n, seed, blade);
    if path.exists() {
        return Ok(path);
    }
    let dir = path.parent().map(PathBuf::from).unwrap_or_default();
    std::fs::create_dir_all(&dir)?;
    eprintln!(
        "bench: settling a {n}-particle bed once (cached in {})",
        path.display()
    );
    let loaded = LoadedScenario {
        scenario: bench_scenario(n, seed, blade),
        path: dir.join("bench.ron"),
    };
    let opts = RunOptions {
        out: dir.join(format!("fill-{n}{}", if blade { "-blade" } else { "" })),
        progress,
        interrupt: Default::default(),
    };
    // a pour stopped midway (a wide bed's) goes on from its fill checkpoint
    let summary = if crate::fill_checkpoint::exists(&opts.out) {
        eprintln!(
            "bench: continuing the pour from its fill checkpoint in {}",
            opts.out.display()
        );
        crate::run::resume(loaded, &opts)?
    } else {
        crate::run::run(loaded, &opts)?
    };
    if summary.status != "completed" {
        anyhow::bail!(
            "{}: the bench bed's pour ended '{}' (run the bench again to go on)",
            opts.out.display(),
            summary.status
        );
    }
    std::fs::copy(opts.out.join("fill.restart.json"), &path)?;
    Ok(path)
}

/// Runs the bench with the current rayon pool.
pub fn bench(opts: &BenchOptions, progress: bool) -> anyhow::Result<BenchResult> {
    let bed = settled_bed(opts.particles, opts.seed, opts.blade, progress)?;
    let mut s = bench_scenario(opts.particles, opts.seed, opts.blade);
    for m in s.materials.values_mut() {
        if opts.rolling {
            m.mu_r = 0.2;
        }
        if opts.cohesion {
            m.kc_n = -1000.0;
            m.sigma_c1 = 0.03;
        }
        if opts.hertz {
            m.youngs_modulus = Some(BENCH_YOUNGS_MODULUS);
            m.poisson_ratio = Some(0.25);
        }
    }
    if opts.hertz {
        s.physics.contact = powdersim_systems::resources::ContactLaw::HertzMindlin;
    }
    s.physics.rolling_resistance = opts.rolling;
    if opts.epsd {
        s.physics.rolling_model =
            powdersim_systems::resources::RollingModel::Epsd(Default::default());
    }
    s.physics.cohesion = opts.cohesion;
    s.physics.spin = !opts.no_spin;
    if let Some(b) = s.walls.iter_mut().find(|w| w.name == "blade") {
        b.motion = MotionSpec::Ft4Helix {
            tip_speed: 0.1,
            helix_angle: 5f64.to_radians(),
            blade_radius: 0.01175,
            direction: HelixDirection::Down,
            start_height: BENCH_BLADE_HEIGHT,
            stop_height: 0.002,
            axis: Vec3::Z,
        };
    }
    s.particles = ParticleSource::Restart(bed.display().to_string());
    let loaded = LoadedScenario {
        scenario: s,
        path: bed.clone(),
    };
    let mut sim = Simulation::new(loaded)?;
    let m = measure(&mut sim, 200, opts.seconds);
    Ok(m.result(&mut sim, bed.display().to_string()))
}

/// What one timed stretch of stepping gave.
pub struct Measured {
    steps: u64,
    wall: f64,
    builds: u64,
    particles: usize,
}

/// Steps `sim` `warmup` times, then times whole hundreds of steps until `seconds` of wall
/// time have passed (per-stage timings reset after the warm-up).
pub fn measure(sim: &mut Simulation, warmup: u64, seconds: f64) -> Measured {
    let particles = sim.particle_count();
    for _ in 0..warmup {
        sim.step();
    }
    sim.world()
        .insert_resource(powdersim_systems::timing::StageTimings::default());
    let builds0 = sim
        .world()
        .resource::<powdersim_systems::resources::Counters>()
        .neighbour_builds;
    let start = Instant::now();
    let mut steps = 0u64;
    crate::workers::with_workers_polling(|| loop {
        for _ in 0..100 {
            sim.step();
        }
        steps += 100;
        if start.elapsed().as_secs_f64() >= seconds {
            break;
        }
    });
    let wall = start.elapsed().as_secs_f64();
    let builds = sim
        .world()
        .resource::<powdersim_systems::resources::Counters>()
        .neighbour_builds
        - builds0;
    Measured {
        steps,
        wall,
        builds,
        particles,
    }
}

impl Measured {
    /// The bench result of this measurement of `sim` on the bed `bed`.
    pub fn result(&self, sim: &mut Simulation, bed: String) -> BenchResult {
        let pairs = sim
            .world()
            .resource::<powdersim_systems::neighbour::system::ContactLists>()
            .pairs
            .len();
        let bed_top = sim.bed_top();
        let timings = sim
            .world()
            .resource::<powdersim_systems::timing::StageTimings>()
            .clone();
        let stage_seconds = powdersim_systems::timing::STAGE_NAMES
            .iter()
            .zip(timings.total.iter())
            .map(|(n, d)| (n.to_string(), d.as_secs_f64()))
            .collect();
        BenchResult {
            stage_seconds,
            particle_steps_per_second: self.particles as f64 * self.steps as f64 / self.wall,
            particles: self.particles,
            threads: rayon::current_num_threads(),
            steps: self.steps,
            wall_seconds: self.wall,
            neighbour_builds: self.builds,
            candidate_pairs: pairs,
            bed_top,
            bed,
            peak_rss_bytes: peak_rss(),
            bytes_per_particle: peak_rss().map(|b| b as f64 / self.particles.max(1) as f64),
            scene: None,
        }
    }
}

/// The process's peak resident set (VmHWM in /proc/self/status), bytes.
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_larger_bed_gets_a_wider_vessel_of_the_same_height() {
        let fill_height = |n: usize| match bench_scenario(n, 1, false).particles {
            ParticleSource::Fill(f) => f.region.bounds().1.z,
            _ => unreachable!(),
        };
        assert_eq!(bench_vessel_radius(6000, false), 0.0125);
        assert!((bench_vessel_radius(24_000, false) - 0.025).abs() < 1e-15);
        assert_eq!(bench_vessel_radius(500_000, true), 0.0125);
        assert!((fill_height(24_000) - fill_height(6000)).abs() < 2e-3);
        assert!((fill_height(500_000) - fill_height(6000)).abs() < 2e-3);
        let s = bench_scenario(500_000, 1, false);
        assert!(s.domain.max.x > bench_vessel_radius(500_000, false));
        assert!(
            crate::scenario::validate(&s).is_empty(),
            "{:?}",
            crate::scenario::validate(&s)
        );
    }
}
