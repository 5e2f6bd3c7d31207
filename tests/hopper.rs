//! Hopper discharge and Janssen's silo on the quick scenarios (hopper_quick: 5000
//! spheres d ≈ 2 mm in a 44 mm silo; hopper_tall_quick: a 30 mm silo; hopper_janssen_
//! quick: a 20 mm silo without an orifice): Beverloo's correlation over orifice sizes,
//! the rate's independence of the fill height, and the Janssen saturation of the base
//! load (README "Hopper discharge").

use std::path::{Path, PathBuf};
use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_powdersim");

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// Runs `file` with `sets` into `out` on one thread; its summary.
fn run(file: &str, out: &Path, sets: &[String]) -> serde_json::Value {
    let mut cmd = Command::new(EXE);
    cmd.arg("run").arg(scenario(file)).arg("--out").arg(out);
    cmd.args(["--quiet", "--threads", "1"]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    println!("{file} {sets:?}:\n{stdout}");
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number {k}: {s}"))
}

/// `powdersim hopper-fit` over `dirs`: its output (and hopper_fit.md in the first).
fn hopper_fit(dirs: &[&Path]) -> String {
    let o = Command::new(EXE)
        .arg("hopper-fit")
        .args(dirs)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(dirs[0].join("hopper_fit.md").is_file());
    println!("{stdout}");
    stdout
}

/// Orifices of 7, 8, 9 and 10 particle diameters on hopper_quick (recycled, 0.5 s
/// fitted each). At 6 d the rate's spread between fills was 3.5 % over 0.3 s (1 % from
/// 7 d up), enough to move the fitted C by ±0.03; hence 7 d up and the longer window.
/// Measured on the fills of seeds 1, 2, 3 (README "Hopper discharge"): with n fixed at
/// 2.5, C 0.608, 0.597, 0.601 and k 1.78, 1.69, 1.73; with n free, n 2.63, 2.11, 2.52.
/// Over 7–10 d the free exponent is fixed only to ±0.3 by one fill: the band 2.3–2.7
/// holds on this fill (seed 1) and not on seed 2's.
#[test]
fn the_discharge_rate_follows_beverloo() {
    let root = tempfile::tempdir().unwrap();
    let holes = [0.007f64, 0.008, 0.009, 0.010];
    let dirs: Vec<PathBuf> = holes
        .iter()
        .map(|h| root.path().join(format!("h{h}")))
        .collect();
    let handles: Vec<_> = holes
        .iter()
        .zip(dirs.clone())
        .map(|(&h, dir)| {
            std::thread::spawn(move || {
                run(
                    "hopper_quick.ron",
                    &dir,
                    &[
                        format!("walls.0.shape.hole_radius={h}"),
                        format!("walls.1.shape.radius={}", h + 0.0005),
                        "time.duration=0.6".into(),
                    ],
                )
            })
        })
        .collect();
    let runs: Vec<serde_json::Value> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let mut last = 0.0;
    for (s, dir) in runs.iter().zip(&dirs) {
        assert_eq!(
            num(s, "particles_lost"),
            0.0,
            "recycling lost particles: {s}"
        );
        assert!(num(s, "hopper_rate_r_squared") > 0.99, "{s}");
        let w = num(s, "hopper_rate_kg_s");
        assert!(w > last, "the rate does not rise with the orifice: {s}");
        last = w;
        for f in ["hopper.csv", "plots/hopper.png", "plots/hopper.svg"] {
            assert!(dir.join(f).is_file(), "{f} not written");
        }
    }
    let refs: Vec<&Path> = dirs.iter().map(|d| d.as_path()).collect();
    let text = hopper_fit(&refs);
    let fits = powdersim::testers::hopper::fit::fit_runs(&dirs, &Default::default()).unwrap();
    let fixed = fits.beverloo_fixed.expect("no fixed-exponent fit");
    assert!(
        (0.55..=0.65).contains(&fixed.c),
        "C {} outside 0.55–0.65:\n{text}",
        fixed.c
    );
    assert!(
        (1.3..=2.9).contains(&fixed.k),
        "k {} outside 1.3–2.9:\n{text}",
        fixed.k
    );
    assert!(fixed.rms_relative_misfit < 0.03, "{text}");
    let free = fits.beverloo_free.expect("no free fit");
    println!(
        "free exponent {:.2} (k {:.2}, C {:.3})",
        free.exponent, free.k, free.c
    );
}

/// hopper_tall_quick (30 mm silo, 12 mm orifice, recycled) filled to ~1.2 and ~1.9
/// silo diameters. Measured (README): the rate changed by −3.6 % (seed 1) between the
/// two heights, within the 8 % between fills of one height at this small orifice. A
/// column draining like a liquid (W ∝ √H, Torricelli) would discharge 26 % faster from
/// the taller one; the test allows 10 %.
#[test]
fn the_rate_does_not_depend_on_the_fill_height() {
    let root = tempfile::tempdir().unwrap();
    let (low_dir, high_dir) = (root.path().join("low"), root.path().join("high"));
    let high = {
        let d = high_dir.clone();
        std::thread::spawn(move || {
            run(
                "hopper_tall_quick.ron",
                &d,
                &["particles.count=5400".into()],
            )
        })
    };
    let low = run("hopper_tall_quick.ron", &low_dir, &[]);
    let high = high.join().unwrap();
    let silo = num(&low, "hopper_silo_diameter_mm");
    let (h_low, h_high) = (
        num(&low, "hopper_fill_height_mm"),
        num(&high, "hopper_fill_height_mm"),
    );
    assert!(
        h_low > silo && h_high > 1.5 * silo,
        "fills {h_low} and {h_high} mm in a {silo} mm silo"
    );
    let (w_low, w_high) = (
        num(&low, "hopper_rate_kg_s"),
        num(&high, "hopper_rate_kg_s"),
    );
    let change = w_high / w_low - 1.0;
    println!(
        "rate {w_low:.4e} kg/s at {h_low:.1} mm, {w_high:.4e} kg/s at {h_high:.1} mm: {:+.1} %",
        100.0 * change
    );
    assert!(
        change.abs() < 0.10,
        "the rate moved {:+.1} % with the fill height",
        100.0 * change
    );
}

/// hopper_janssen_quick (20 mm silo, no orifice; the plate lowered 0.5 mm after the fill
/// to mobilise the wall friction) filled with 700, 1400 and 2800 spheres (~18, 34 and
/// 68 mm). Measured (README): base load 0.78, 0.58 and 0.34 of the weight, Janssen K
/// 0.39 over the three. Without wall friction the load is the whole weight (no K fits).
#[test]
fn the_base_load_saturates_as_janssen_says() {
    let root = tempfile::tempdir().unwrap();
    let dirs: Vec<PathBuf> = [700, 1400, 2800]
        .iter()
        .map(|n| root.path().join(format!("n{n}")))
        .collect();
    let handles: Vec<_> = [700, 1400, 2800]
        .iter()
        .zip(dirs.clone())
        .map(|(&n, dir)| {
            std::thread::spawn(move || {
                run(
                    "hopper_janssen_quick.ron",
                    &dir,
                    &[format!("particles.count={n}")],
                )
            })
        })
        .collect();
    let runs: Vec<serde_json::Value> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let ratio: Vec<f64> = runs
        .iter()
        .map(|s| num(s, "hopper_base_load_over_weight"))
        .collect();
    let load: Vec<f64> = runs.iter().map(|s| num(s, "hopper_base_load_n")).collect();
    let height: Vec<f64> = runs
        .iter()
        .map(|s| num(s, "hopper_fill_height_mm"))
        .collect();
    println!("heights {height:?} mm, loads {load:?} N, load / weight {ratio:?}");
    assert!(
        ratio[0] > ratio[1] && ratio[1] > ratio[2],
        "the wall carries no growing share: {ratio:?}"
    );
    // the second height step is twice the first: hydrostatic, its load step would be twice too
    let steps = (load[2] - load[1]) / (load[1] - load[0]);
    assert!(
        steps < 1.0,
        "the base load does not saturate: load steps ratio {steps:.2}"
    );
    let refs: Vec<&Path> = dirs.iter().map(|d| d.as_path()).collect();
    let text = hopper_fit(&refs);
    let k = powdersim::testers::hopper::fit::fit_runs(&dirs, &Default::default())
        .unwrap()
        .janssen_k
        .expect("no Janssen K fits");
    assert!(
        (0.3..=0.6).contains(&k),
        "Janssen K {k:.3} outside 0.3–0.6:\n{text}"
    );
}

/// A frictionless wall carries nothing: the base load is the fill's weight and no
/// Janssen K fits (what the saturation test would see if the wall friction were lost).
#[test]
fn without_wall_friction_the_base_carries_the_weight() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(
        "hopper_janssen_quick.ron",
        dir.path(),
        &[
            "particles.count=1400".into(),
            r#"pairs=[{"a": "glass", "b": "steel", "values": {"mu": 0.0}}]"#.into(),
        ],
    );
    let ratio = num(&s, "hopper_base_load_over_weight");
    assert!(
        (ratio - 1.0).abs() < 0.03,
        "a frictionless wall carried {:.1} % of the weight",
        100.0 * (1.0 - ratio)
    );
    assert!(s["hopper_janssen_k"].is_null(), "{s}");
}

/// `powdersim check` on hopper_quick with `sets`: (exit code, output).
fn check(sets: &[&str]) -> (i32, String) {
    let mut cmd = Command::new(EXE);
    cmd.arg("check").arg(scenario("hopper_quick.ron"));
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    let msg = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!msg.contains("panicked"), "panic: {msg}");
    (o.status.code().unwrap_or(-1), msg)
}

/// A hopper section that cannot work is refused with the field and the fix.
#[test]
fn bad_hopper_sections_are_named() {
    for (sets, expect) in [
        (vec!["walls.1.motion=Fixed"], "the gate never moves"),
        (
            vec![
                "walls.0.shape.hole_radius=0.023",
                "walls.1.shape.radius=0.0235",
            ],
            "must be narrower than the silo",
        ),
        (
            vec!["walls.1.shape.radius=0.005"],
            "at least as wide as the orifice",
        ),
        (
            vec!["tester.Hopper.silo=vessel"],
            "no wall is called \"vessel\"",
        ),
        (vec!["tester.Hopper.plate=silo"], "is not a Plane"),
        (
            vec!["walls.0.shape.point=[0.003, 0.0, 0.0]"],
            "centred on the silo's axis",
        ),
        (
            vec!["walls.0.shape.hole_radius=-0.001"],
            "hole radius must be > 0",
        ),
    ] {
        let (code, msg) = check(&sets);
        assert_ne!(code, 0, "{sets:?} passed check:\n{msg}");
        assert!(
            msg.contains(expect),
            "{sets:?}: expected {expect:?} in:\n{msg}"
        );
    }
    let (code, msg) = check(&[]);
    assert_eq!(code, 0, "{msg}");
}

/// hopper_quick (orifice 8 d) for 0.2 s with a restart file every 0.06 s: the first one
/// after the gate has stopped (it drops for 0.05 s), so a resume finds it at rest away
/// from its t = 0 pose.
fn short_discharge(out: &Path) -> Command {
    let mut cmd = Command::new(EXE);
    cmd.arg("run")
        .arg(scenario("hopper_quick.ron"))
        .arg("--out")
        .arg(out);
    cmd.args(["--quiet", "--threads", "1"]);
    for s in [
        "walls.0.shape.hole_radius=0.008",
        "walls.1.shape.radius=0.0085",
        "time.duration=0.2",
        "output.restart_interval=0.06",
    ] {
        cmd.args(["--set", s]);
    }
    cmd.stdout(std::process::Stdio::null());
    cmd
}

/// Killed with SIGKILL while particles are being recycled and resumed, the discharge
/// ends as the uninterrupted one bit for bit: the record (samples, recycled mass, the
/// start) is in run_state.json, the placements are seeded by the step, and the gate
/// that dropped away acts where it is, not where it was at t = 0 (a resume once left
/// the wall store's plane at t = 0 until the end, closing the orifice again).
#[test]
fn a_killed_discharge_resumed_ends_as_the_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let straight = dir.path().join("straight");
    assert!(short_discharge(&straight).status().unwrap().success());
    let killed = dir.path().join("killed");
    let mut resumed = false;
    for attempt in 0..6u64 {
        let _ = std::fs::remove_dir_all(&killed);
        let mut child = short_discharge(&killed).spawn().unwrap();
        let t0 = std::time::Instant::now();
        // particles have been recycled and a restart file of that state exists
        let recycling = || {
            killed.join("restart.json").exists()
                && std::fs::read_to_string(killed.join("run_state.json"))
                    .is_ok_and(|s| !s.contains("\"recycled\":0,"))
        };
        while !recycling() {
            if child.try_wait().unwrap().is_some() || t0.elapsed().as_secs() > 300 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        std::thread::sleep(std::time::Duration::from_millis(300 * attempt));
        child.kill().ok();
        child.wait().unwrap();
        if killed.join("summary.json").exists() {
            continue;
        }
        let st = short_discharge(&killed).arg("--resume").status().unwrap();
        assert!(st.success(), "the resumed run failed");
        resumed = true;
        break;
    }
    assert!(resumed, "the run always finished before it could be killed");
    let read =
        |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert_eq!(
        read(straight.join("hopper.csv")),
        read(killed.join("hopper.csv"))
    );
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&read(straight.join("summary.json"))).unwrap(),
        serde_json::from_str(&read(killed.join("summary.json"))).unwrap(),
    );
    assert!(num(&a, "hopper_rate_kg_s") > 0.0);
    for (k, v) in a.as_object().unwrap() {
        if k.starts_with("hopper_") && k != "hopper_plots" {
            assert_eq!(Some(v), b.get(k), "summary.json {k}");
        }
    }
    assert!(!b["resumed_from"].as_array().unwrap().is_empty(), "{b}");
}

/// Ctrl-C during the fill leaves no main-run restart file (an unsettled bed is no state
/// for the main run to start from) but a fill checkpoint, and `--resume` goes on settling
/// from it: it once wrote a restart at the first main-run step, and the resumed run
/// discharged a bed that had settled for 0.04 s of its 0.15 s (bulk density 1014
/// instead of 1394 kg/m³). tests/fill_resume.rs checks the continued fill bit for bit.
#[test]
fn a_run_interrupted_in_its_fill_goes_on_settling_when_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let cmd = || {
        let mut c = Command::new(EXE);
        c.arg("run")
            .arg(scenario("hopper_quick.ron"))
            .arg("--out")
            .arg(&out)
            .args(["--quiet", "--threads", "1"]);
        // a settle that runs to its max_time (0.4 s, ~10 000 steps), then a short discharge
        for s in [
            "particles.Fill.settle.mean_kinetic_energy=1e-30",
            "time.duration=0.12",
            "tester.Hopper.measure_from=0.05",
        ] {
            c.args(["--set", s]);
        }
        c.stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let mut child = cmd().spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    child.wait().unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(s["fill"]["ended_by"], "interrupted", "{s}");
    assert!(
        !out.join("restart.json").exists(),
        "a restart file of an unsettled bed"
    );
    assert!(cmd().arg("--resume").status().unwrap().success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "completed", "{s}");
    assert_eq!(
        s["fill"]["ended_by"], "max_time",
        "the resumed run did not fill: {s}"
    );
    assert_eq!(
        s["fill"]["settle_time"]
            .as_f64()
            .map(|t| (0.4..0.4 + 1e-4).contains(&t)),
        Some(true),
        "the resumed fill did not settle to its max_time: {s}"
    );
    assert_eq!(
        s["fill"]["resumed_at"].as_array().map(|a| a.len()),
        Some(1),
        "the fill was not continued from its checkpoint: {s}"
    );
}
