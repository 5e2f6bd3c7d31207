//! The `powdersim` command line.

use clap::{Parser, Subcommand};
use powdersim::numfmt::eng;
use powdersim::run::RunOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "powdersim",
    version,
    about = "DEM simulation of powder testers (FT4 rheometer first)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: writes summary.json, log.csv, timing.csv and restart files into --out.
    Run {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override a scenario field, e.g. --set materials.powder.mu=0.05 (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run even if `check` finds the time step unsafe.
        #[arg(long)]
        force: bool,
        /// Continue the run in --out from its restart.json and run_state.json, or from its
        /// fill checkpoint if it stopped while settling (a run killed or interrupted
        /// midway; give the same scenario and --set as its start).
        #[arg(long)]
        resume: bool,
    },
    /// Validate a scenario without running it.
    Check {
        /// Scenario file (RON).
        scenario: PathBuf,
        /// Override a scenario field (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure particle-steps per second on a settled dense bed.
    Bench {
        /// Particles in the bed.
        #[arg(long, default_value_t = 6000)]
        particles: usize,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Wall seconds of stepping to measure.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
        /// Add the meshed FT4 blade, settled into the bed and turning down its helix.
        #[arg(long)]
        blade: bool,
        /// Switch rolling resistance on (μr = 0.2).
        #[arg(long)]
        rolling: bool,
        /// With --rolling or --scene: the EPSD rolling model instead of constant torque.
        #[arg(long)]
        epsd: bool,
        /// Switch cohesion on (kc,n = −1000 N/m, σc1 = 0.03).
        #[arg(long)]
        cohesion: bool,
        /// Switch particle spin off (the cost of spin is the difference).
        #[arg(long)]
        no_spin: bool,
        /// The Hertz–Mindlin contact law instead of LSD (E 5e9 Pa, ν 0.25 on the same bed).
        #[arg(long)]
        hertz: bool,
        /// Measure every feature variant in turn (plain, no spin, +rolling, +rolling EPSD,
        /// +cohesion, +blade, all on, Hertz–Mindlin) for --seconds each and print the cost of each against plain.
        #[arg(long, visible_alias = "costs", conflicts_with_all = ["blade", "rolling", "epsd", "cohesion", "no_spin", "hertz"])]
        plugin_costs: bool,
        /// With --plugin-costs: rounds over all variants (interleaved); each row keeps
        /// its fastest round.
        #[arg(long, default_value_t = 3, requires = "plugin_costs")]
        rounds: usize,
        /// Time a real FT4 scene instead of the plain bed: `ft4` (the thesis's 5977-sphere
        /// scene, scenarios/ft4_bfe_5977.ron) or a scenario file with an FT4 tester. Its fill
        /// runs once and is cached; the blade is put --depth below the bed surface (the
        /// particles it would overlap removed) and turns on its helix; spin, the scene's
        /// rolling model and FT4 sampling on, outputs off.
        #[arg(long, conflicts_with_all = ["plugin_costs", "blade", "cohesion", "no_spin", "rolling", "hertz"])]
        scene: Option<String>,
        /// With --scene: depth of the blade's bottom below the bed surface, mm.
        #[arg(long, default_value_t = 15.0, requires = "scene")]
        depth: f64,
        /// With --scene: steps of blade motion before the timing starts.
        #[arg(long, default_value_t = 2000, requires = "scene")]
        warmup_steps: u64,
        /// With --scene: a settled bed (restart file, e.g. a run's fill.restart.json) instead
        /// of the scene's own fill.
        #[arg(long, requires = "scene")]
        bed: Option<PathBuf>,
        /// With --scene: override a scenario field (`path=value`, RON), repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE", requires = "scene")]
        sets: Vec<String>,
    },
    /// Convert GFX Material.in (and Control.in) into a scenario, printed as RON on stdout.
    ImportGfx {
        /// GFX Material.in.
        material: PathBuf,
        /// GFX Control.in (default: the thesis's appendix A.1 values).
        control: Option<PathBuf>,
    },
    /// Run a grid or a list of parameter sets over a base scenario (resumable; README "Sweeps").
    Sweep {
        /// Sweep file (RON, `Sweep(...)`).
        sweep: PathBuf,
        /// Runs at a time (default: the file's `jobs`, else 1).
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
        /// Run only the sets whose index ≡ I (mod N), I from 0 (Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Rebuild sweep.csv and sweep.md from the runs' folders without running anything.
        #[arg(long, conflicts_with = "shard")]
        collect: bool,
        /// Threads per run (default: the cores divided by the runs at a time).
        #[arg(long)]
        threads: Option<usize>,
        /// Output folder (default: the file's `out`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario field in every run, after the file's `set` (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Start at most N runs, then stop with exit code 130 (resume with the same command).
        #[arg(long, value_name = "N")]
        max_runs: Option<usize>,
    },
    /// Find the parameters that reproduce measured targets (resumable, shardable; README
    /// "Calibration"): a Latin-hypercube design, then Bayesian optimisation on Gaussian
    /// processes of the targets, then the acceptable region and checks.
    Calibrate {
        /// Calibration file (RON, `Calibration(...)`).
        calibration: PathBuf,
        /// Runs at a time (default: the file's `jobs`, else 1).
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
        /// Threads per run (default: the cores divided by the runs at a time).
        #[arg(long)]
        threads: Option<usize>,
        /// Output folder (default: the file's `out`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only the evaluations whose index ≡ I (mod N), I from 0.
        #[arg(long, value_name = "I/N", conflicts_with = "collect")]
        shard: Option<String>,
        /// Rebuild calibration.csv and calibration.md from the runs' folders without running.
        #[arg(long)]
        collect: bool,
    },
    /// Run a scenario along a ladder of settings and tabulate wall time against error
    /// (resumable; README "Speed against error").
    Study {
        /// Study file (RON, `Study(...)`).
        study: PathBuf,
        /// Runs at a time (default: the file's `jobs`, else 1).
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
        /// Threads per run (default: the cores divided by the runs at a time).
        #[arg(long)]
        threads: Option<usize>,
        /// Output folder (default: the file's `out`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Rebuild study.md, study.csv and study.png from the runs' folders without running.
        #[arg(long)]
        collect: bool,
        /// Run only the rungs whose index ≡ I (mod N), e.g. `--shard $SLURM_ARRAY_TASK_ID/4`;
        /// the first shard to need the shared fill runs it, the others wait; `--collect`
        /// tabulates all shards afterwards.
        #[arg(long, conflicts_with = "collect")]
        shard: Option<String>,
    },
    /// Draw one frame of a run's VTK series (DIR/vtk/) as a PNG, without a display: the
    /// vessel cut open, the blade and the particles coloured by speed.
    Render {
        /// The run's output folder (or its vtk/ folder).
        dir: PathBuf,
        /// Simulated time to draw, s (the nearest frame; default: the last).
        #[arg(long)]
        time: Option<f64>,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Picture width, pixels.
        #[arg(long, default_value_t = 900)]
        width: u32,
        /// Picture height, pixels.
        #[arg(long, default_value_t = 800)]
        height: u32,
        /// Draw every particle (by default the bed is cut open with the vessel).
        #[arg(long)]
        whole_bed: bool,
    },
    /// Fit hopper runs: Beverloo's C, k (and exponent) over orifice sizes, Janssen's K over
    /// fill heights; writes hopper_fit.md into the first folder.
    HopperFit {
        /// Run folders or sweep folders (their runs/*).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Hold Beverloo's k in LO,HI (e.g. the literature's 1.3,2.9) in both fits.
        #[arg(long, value_name = "LO,HI", value_parser = parse_k_range)]
        k_range: Option<(f64, f64)>,
        /// Fit Beverloo only over the runs whose orifice is at least X particle diameters (within 1 %).
        #[arg(long, value_name = "X")]
        min_orifice: Option<f64>,
    },
    /// Write a procedural tester mesh as STL (in mm) to view it or replace it by a CAD file.
    Mesh {
        /// Which mesh (lengths in mm).
        #[command(subcommand)]
        kind: powdersim::mesh_cmd::MeshCommand,
    },
}

/// `--k-range LO,HI`: two numbers, 0 ≤ LO ≤ HI.
fn parse_k_range(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{s:?}: give two numbers LO,HI with 0 ≤ LO ≤ HI, e.g. 1.3,2.9");
    let (lo, hi) = s.split_once(',').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi {
        Ok((lo, hi))
    } else {
        Err(bad())
    }
}

/// Prints a bench result as one JSON line or as a short table.
fn print_bench(r: &powdersim::bench::BenchResult, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    if let Some(s) = &r.scene {
        println!(
            "scene {} ({} rolling): bed surface {:.2} mm, blade from {:.2} to {:.2} mm ({:.1} to {:.1} mm deep), \
             {} particles carved, {} FT4 samples",
            s.scenario,
            s.rolling_model,
            1e3 * s.bed_surface_m,
            1e3 * s.blade_start_m,
            1e3 * s.blade_end_m,
            1e3 * (s.bed_surface_m - s.blade_start_m),
            1e3 * (s.bed_surface_m - s.blade_end_m),
            s.carved,
            s.ft4_samples
        );
    }
    println!(
        "{} particles, {} threads: {:.3e} particle-steps/s ({} steps in {:.2} s, {} neighbour builds, {} candidate pairs)",
        r.particles, r.threads, r.particle_steps_per_second, r.steps, r.wall_seconds, r.neighbour_builds, r.candidate_pairs
    );
    for (stage, secs) in &r.stage_seconds {
        println!("  {stage:<16} {:6.1} %", 100.0 * secs / r.wall_seconds);
    }
    if let (Some(b), Some(per)) = (r.peak_rss_bytes, r.bytes_per_particle) {
        println!(
            "peak memory {:.1} MiB ({per:.0} bytes per particle)",
            b as f64 / 1048576.0
        );
    }
    Ok(())
}

/// Runs `f` on a worker of a rayon pool of `threads` threads (default: all cores), so the
/// step's parallel loops do not pay a cross-thread hand-off each time.
fn with_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    if threads == Some(0) {
        anyhow::bail!("--threads must be ≥ 1");
    }
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    let pool = b
        .build()
        .map_err(|e| anyhow::anyhow!("--threads: cannot start the thread pool: {e}"))?;
    Ok(pool.install(f))
}

fn main() -> ExitCode {
    tracing_subscriber_init();
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn tracing_subscriber_init() {
    // warnings from the engine go to stderr through `tracing`'s fallback: keep it simple
}

fn real_main(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run {
            scenario,
            out,
            sets,
            threads,
            quiet,
            force,
            resume,
        } => {
            let loaded = powdersim::scenario::load(&scenario, &sets)?;
            let report = powdersim::check::check(&loaded);
            for w in &report.warnings {
                eprintln!("warning: {w}");
            }
            if !report.errors.is_empty() {
                for e in &report.errors {
                    eprintln!("error: {e}");
                }
                if !force {
                    eprintln!("refusing to run (pass --force to run anyway)");
                    return Ok(ExitCode::from(2));
                }
            }
            let interrupt = Arc::new(AtomicBool::new(false));
            let flag = interrupt.clone();
            let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
            let opts = RunOptions {
                out: out.clone(),
                progress: !quiet,
                interrupt,
            };
            let s = with_pool(threads, || {
                if resume {
                    powdersim::run::resume(loaded, &opts)
                } else {
                    powdersim::run::run(loaded, &opts)
                }
            })??;
            for r in &s.resumed_from {
                println!(
                    "resumed from t = {:.6} s (step {} of the main run)",
                    r.time_s, r.step
                );
            }
            println!(
                "{}: {} after {} steps ({:.4} s simulated) in {:.1} s wall, {:.3e} particle-steps/s on {} threads",
                s.scenario, s.status, s.steps, s.simulated_time, s.wall_seconds, s.particle_steps_per_second, s.threads
            );
            if let Some(r) = s.blade_in_bed_particle_steps_per_second {
                println!("with the blade in the bed: {r:.3e} particle-steps/s");
            }
            println!(
                "particles: {} at start, {} at end, {} lost; largest overlap {:.2} % of the diameter",
                s.particles_initial,
                s.particles_final,
                s.particles_lost,
                100.0 * s.max_overlap_ratio
            );
            if let Some(f) = &s.fill {
                println!("{}", powdersim::run::fill_line(f));
            }
            for line in &s.tester_console {
                println!("{line}");
            }
            let (vtk, ensight) = s.visual_frames;
            if vtk > 0 {
                println!(
                    "VTK series ({vtk} frames, open in ParaView): {}",
                    out.join("vtk/particles.pvd").display()
                );
            }
            if ensight > 0 {
                println!(
                    "EnSight 6 case ({ensight} steps): {}",
                    out.join("ensight/ensight.case").display()
                );
            }
            if s.status.starts_with("failed") {
                eprintln!("error: {}", s.status);
            }
            println!("outputs in {}", out.display());
            Ok(match s.status.as_str() {
                "completed" => ExitCode::SUCCESS,
                "interrupted" => ExitCode::from(130),
                _ => ExitCode::from(1),
            })
        }
        Command::Check {
            scenario,
            sets,
            json,
        } => {
            let loaded = powdersim::scenario::load(&scenario, &sets)?;
            let r = powdersim::check::check(&loaded);
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!("scenario {}: {} particles", r.scenario, r.particles);
                match (r.t_col, r.dt_over_t_col) {
                    (Some(t), Some(q)) => {
                        println!(
                            "collision time {t:.4e} s, dt {:.4e} s, dt/t_col {} ({} steps per collision)",
                            r.dt,
                            eng(q, 4),
                            eng(1.0 / q, 3)
                        )
                    }
                    _ => println!("dt {:.4e} s (collision time unknown)", r.dt),
                }
                if let Some(t) = r.rayleigh_time {
                    println!(
                        "Hertz–Mindlin: Rayleigh time {t:.4e} s (dt is {} % of it); the collision time is Hertz's at physics.hertz_impact_speed",
                        eng(100.0 * r.dt / t, 3)
                    );
                }
                print!("{}", powdersim::check::mode_table(&r));
                println!(
                    "estimated memory {} MiB",
                    eng(r.estimated_memory_bytes as f64 / 1048576.0, 4)
                );
                for w in &r.warnings {
                    println!("warning: {w}");
                }
                for e in &r.errors {
                    println!("error: {e}");
                }
            }
            Ok(if r.errors.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(2)
            })
        }
        Command::Bench {
            particles,
            threads,
            seconds,
            json,
            blade,
            rolling,
            epsd,
            cohesion,
            no_spin,
            hertz,
            plugin_costs,
            rounds,
            scene,
            depth,
            warmup_steps,
            bed,
            sets,
        } => {
            if epsd && !rolling && scene.is_none() {
                anyhow::bail!(
                    "--epsd needs --rolling (or --scene, whose rolling resistance is on)"
                );
            }
            if let Some(scene) = scene {
                if !(depth.is_finite() && depth > 0.0) {
                    anyhow::bail!("--depth {depth}: must be a positive number of millimetres");
                }
                let opts = powdersim::bench_scene::SceneBenchOptions {
                    scene,
                    sets,
                    depth: depth * 1e-3,
                    seconds,
                    warmup_steps,
                    epsd,
                    bed,
                };
                let r = with_pool(threads, || {
                    powdersim::bench_scene::bench_scene(&opts, !json)
                })??;
                print_bench(&r, json)?;
                return Ok(ExitCode::SUCCESS);
            }
            let opts = powdersim::bench::BenchOptions {
                particles,
                seconds,
                seed: 1,
                blade,
                rolling,
                epsd,
                cohesion,
                no_spin,
                hertz,
            };
            if hertz && (rolling || cohesion) {
                anyhow::bail!("--hertz: rolling resistance and cohesion are not available with Hertz–Mindlin yet; drop --rolling/--cohesion");
            }
            if plugin_costs {
                let r = with_pool(threads, || {
                    powdersim::bench_costs::plugin_costs(&opts, rounds, !json)
                })??;
                if json {
                    println!("{}", serde_json::to_string(&r)?);
                } else {
                    print!("{}", powdersim::bench_costs::cost_table(&r));
                }
                return Ok(ExitCode::SUCCESS);
            }
            let r = with_pool(threads, || powdersim::bench::bench(&opts, !json))??;
            print_bench(&r, json)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::ImportGfx { material, control } => {
            let imp = powdersim::gfx_import::import_files(&material, control.as_deref())?;
            for u in &imp.unsupported {
                eprintln!("warning: unsupported: {u}");
            }
            for w in &imp.warnings {
                eprintln!("warning: {w}");
            }
            print!("{}", imp.to_ron());
            Ok(ExitCode::SUCCESS)
        }
        Command::Sweep {
            sweep,
            jobs,
            shard,
            collect,
            threads,
            out,
            sets,
            max_runs,
        } => {
            let opts = powdersim::sweep::SweepOptions {
                file: sweep,
                jobs,
                shard: shard
                    .map(|s| powdersim::sweep::Shard::parse(&s))
                    .transpose()?,
                collect,
                threads,
                out,
                sets,
                max_runs,
                exe: std::env::current_exe()?,
                interrupt: Arc::new(AtomicBool::new(false)),
            };
            Ok(ExitCode::from(powdersim::sweep::cli(&opts)?))
        }
        Command::Calibrate {
            calibration,
            jobs,
            threads,
            out,
            shard,
            collect,
        } => {
            let opts = powdersim::calibrate::CalibrateOptions {
                file: calibration,
                jobs,
                threads,
                out,
                shard: shard
                    .map(|s| powdersim::sweep::Shard::parse(&s))
                    .transpose()?,
                collect,
                exe: std::env::current_exe()?,
                interrupt: Arc::new(AtomicBool::new(false)),
            };
            Ok(ExitCode::from(powdersim::calibrate::cli(&opts)?))
        }
        Command::Study {
            study,
            jobs,
            threads,
            out,
            collect,
            shard,
        } => {
            let opts = powdersim::study::StudyOptions {
                file: study,
                jobs,
                threads,
                out,
                collect,
                shard: shard
                    .map(|s| powdersim::sweep::Shard::parse(&s))
                    .transpose()?,
                exe: std::env::current_exe()?,
                interrupt: Arc::new(AtomicBool::new(false)),
            };
            Ok(ExitCode::from(powdersim::study::cli(&opts)?))
        }
        Command::Render {
            dir,
            time,
            out,
            width,
            height,
            whole_bed,
        } => {
            let opts = powdersim::render::RenderOptions {
                dir,
                time,
                width,
                height,
                whole_bed,
            };
            let t = powdersim::render::render(&opts, &out)?;
            println!("{} (t = {t} s, {width}×{height})", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::HopperFit {
            dirs,
            k_range,
            min_orifice,
        } => {
            let options = powdersim::testers::hopper::fit::FitOptions {
                k_range,
                min_orifice_over_d: min_orifice,
            };
            println!("{}", powdersim::testers::hopper::fit::run(&dirs, &options)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Mesh { kind } => {
            println!("{}", powdersim::mesh_cmd::run(&kind)?);
            Ok(ExitCode::SUCCESS)
        }
    }
}
