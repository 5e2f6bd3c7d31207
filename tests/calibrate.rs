//! `powdersim calibrate`: on a known answer (the binary collision of collision_pair.ron
//! run at ε 0.5, kn 1e5 N/m made the "measurements") it recovers both parameters within
//! the acceptable ranges it reports, within its budget of 20 evaluations and 3 checks;
//! with one target for two parameters it says the calibration is not identifiable; it
//! resumes after Ctrl-C and shards to the unsharded points; bad calibration files are
//! refused naming the file, the field and the fix.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const EXE: &str = env!("CARGO_BIN_EXE_powdersim");

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

/// Runs `powdersim calibrate FILE --out OUT ARGS...`; returns (exit code, stdout+stderr).
fn calibrate(file: &Path, out: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new(EXE)
        .arg("calibrate")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--threads", "1"])
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code().unwrap_or(-1), text)
}

fn verdict(out: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(out.join("calibration.json")).unwrap()).unwrap()
}

/// The collision calibration with its text edited (`edits`: (from, to) replacements).
fn variant(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(scenarios().join("calibrate_collision.ron")).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from} not in the calibration file");
        text = text.replace(from, to);
    }
    text = text.replace(
        "scenario: \"collision_pair.ron\"",
        &format!(
            "scenario: {:?}",
            scenarios().join("collision_pair.ron").display().to_string()
        ),
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_known_collision_parameters_are_recovered_within_the_reported_ranges() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cal");
    let (code, text) = calibrate(&scenarios().join("calibrate_collision.ron"), &out, &[]);
    assert_eq!(code, 0, "{text}");
    let v = verdict(&out);
    assert_eq!(v["evaluations"], 23, "20 in the budget and 3 checks: {v}");
    assert_eq!(v["completed"], 23, "{v}");
    let s = &v["surrogate"];
    assert_eq!(s["identifiable"], true, "{s}");
    let known = [0.5, 1e5];
    for (j, truth) in known.iter().enumerate() {
        let p = &s["parameters"][j];
        let lo = p["acceptable"][0].as_f64().unwrap();
        let hi = p["acceptable"][1].as_f64().unwrap();
        let best = p["best"].as_f64().unwrap();
        assert!(
            lo <= *truth && *truth <= hi,
            "{}: {truth} outside the reported {lo}..{hi}",
            p["set"]
        );
        // determined, not merely bracketed by a wide range: the 2 % measurements allow
        // about ±4 % in ε and ±6 % in kn (contact time ∝ kn^-1/2)
        assert!(
            (hi - lo) / truth < 0.2,
            "{}: acceptable {lo}..{hi} is not narrow",
            p["set"]
        );
        assert!(
            (best / truth - 1.0).abs() < 0.03,
            "{}: best {best} vs {truth}",
            p["set"]
        );
    }
    // the re-run checks agree with the surrogate fitted without them
    assert!(s["checks_worst_sigma"].as_f64().unwrap() < 0.5, "{s}");
    // the restitution depends on ε alone: its sensitivity to kn is nil, to ε large
    let sens = &s["sensitivity_sigma_per_range"];
    assert!(
        sens[0][0].as_f64().unwrap().abs() > 20.0 && sens[0][1].as_f64().unwrap().abs() < 1.0,
        "{sens}"
    );
    for f in [
        "calibration.csv",
        "calibration.md",
        "points.csv",
        "plots/calibration.png",
        "plots/map_0_1.png",
        "plots/map_0_1.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("calibration.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        24,
        "a header and one row per evaluation"
    );
    assert!(csv.starts_with("evaluation,round,stage,materials.glass.restitution,materials.glass.kn,restitution,contact time,misfit"));
    assert!(
        text.contains("identifiable") && text.contains("calibration.md"),
        "{text}"
    );

    // run again: every evaluation is skipped and the tables are the same
    let (code, again) = calibrate(&scenarios().join("calibrate_collision.ron"), &out, &[]);
    assert_eq!(code, 0, "{again}");
    assert!(again.contains("0 completed, 23 skipped"), "{again}");
    assert_eq!(
        std::fs::read_to_string(out.join("calibration.csv")).unwrap(),
        csv
    );
}

#[test]
fn one_target_cannot_fix_two_parameters_and_the_report_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let file = variant(
        tmp.path(),
        "one_target.ron",
        &[
            ("        (name: \"contact time\", scenario: \"collision_pair.ron\", field: \"contact_time_s\", value: 2.32808e-5, uncertainty: 4.7e-7),\n", ""),
            ("budget: (initial: 8, total: 20, batch: 2, checks: 3)", "budget: (initial: 8, total: 12, batch: 2, checks: 2)"),
        ],
    );
    let out = tmp.path().join("cal");
    let (code, text) = calibrate(&file, &out, &[]);
    assert_eq!(code, 0, "{text}");
    let s = verdict(&out)["surrogate"].clone();
    assert_eq!(s["identifiable"], false, "{s}");
    let why = s["verdict"].to_string();
    assert!(why.contains("1 target cannot fix 2 parameters"), "{why}");
    assert!(
        why.contains("materials.glass.kn: the acceptable region spans"),
        "{why}"
    );
    // ε is still pinned by the restitution; kn is acceptable across nearly its range
    let eps = &s["parameters"][0]["acceptable"];
    assert!(
        eps[0].as_f64().unwrap() <= 0.5
            && eps[1].as_f64().unwrap() >= 0.5
            && eps[1].as_f64().unwrap() - eps[0].as_f64().unwrap() < 0.1,
        "{eps}"
    );
    let kn = &s["parameters"][1]["acceptable"];
    assert!(
        kn[0].as_f64().unwrap() < 2e4 && kn[1].as_f64().unwrap() > 5e5,
        "{kn}"
    );
}

/// Evaluations whose run completed (an interrupted run also leaves a summary.json, with
/// `"status": "interrupted"`, and is resumed rather than skipped).
fn summaries(out: &Path) -> usize {
    let mut n = 0;
    let Ok(groups) = std::fs::read_dir(out.join("evaluations")) else {
        return 0;
    };
    for g in groups.flatten() {
        if let Ok(runs) = std::fs::read_dir(g.path().join("runs")) {
            n += runs
                .flatten()
                .filter(|r| {
                    std::fs::read_to_string(r.path().join("summary.json"))
                        .ok()
                        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
                        .is_some_and(|v| v["status"] == "completed")
                })
                .count();
        }
    }
    n
}

#[test]
fn an_interrupted_calibration_resumes_and_shards_give_the_same_points() {
    let tmp = tempfile::tempdir().unwrap();
    // runs of ~0.3 s (the collision followed by 0.05 s of flight), a short budget
    let edits = [
        ("budget: (initial: 8, total: 20, batch: 2, checks: 3)", "budget: (initial: 6, total: 8, batch: 2, checks: 1)"),
        ("field: \"contact_time_s\", value: 2.32808e-5, uncertainty: 4.7e-7)", "field: \"contact_time_s\", value: 2.32808e-5, uncertainty: 4.7e-7, set: { \"time.duration\": 0.05 })"),
        ("field: \"restitution\", value: 0.49922, uncertainty: 0.01)", "field: \"restitution\", value: 0.49922, uncertainty: 0.01, set: { \"time.duration\": 0.05 })"),
    ];
    let file = variant(tmp.path(), "slow.ron", &edits);
    let reference = tmp.path().join("reference");
    let (code, text) = calibrate(&file, &reference, &["--jobs", "1"]);
    assert_eq!(code, 0, "{text}");
    let points = std::fs::read_to_string(reference.join("points.csv")).unwrap();
    assert_eq!(points.lines().count(), 1 + 9, "{points}");

    // Ctrl-C after two evaluations: exit 130, what finished is kept
    let out = tmp.path().join("interrupted");
    let mut child = Command::new(EXE)
        .arg("calibrate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--jobs", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while summaries(&out) < 2 && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "Ctrl-C exits 130");
    let kept = summaries(&out);
    assert!(
        (2..9).contains(&kept),
        "{kept} evaluations finished before the interrupt"
    );
    assert!(
        out.join("calibration.csv").exists(),
        "the table is written on interrupt"
    );
    let (code, text) = calibrate(&file, &out, &["--jobs", "1"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains(&format!("{kept} skipped")), "{text}");
    assert_eq!(
        std::fs::read_to_string(out.join("points.csv")).unwrap(),
        points
    );
    assert_eq!(
        std::fs::read_to_string(out.join("calibration.csv")).unwrap(),
        std::fs::read_to_string(reference.join("calibration.csv")).unwrap()
    );

    // two shards, alternately, one round per invocation
    let sharded = tmp.path().join("sharded");
    let mut done = false;
    for k in 0..12 {
        let shard = format!("{}/2", k % 2);
        let (code, text) = calibrate(&file, &sharded, &["--shard", &shard]);
        assert_eq!(code, 0, "{text}");
        if text.contains("; complete") {
            done = true;
            break;
        }
    }
    assert!(done, "the shards did not finish the calibration");
    assert_eq!(
        std::fs::read_to_string(sharded.join("points.csv")).unwrap(),
        points
    );
    let (code, text) = calibrate(&file, &sharded, &["--collect"]);
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        std::fs::read_to_string(sharded.join("calibration.csv")).unwrap(),
        std::fs::read_to_string(reference.join("calibration.csv")).unwrap()
    );
}

/// A bad file: its name, the edits that make it, what the error must say.
type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a [&'a str]);

#[test]
fn bad_calibration_files_are_refused_naming_the_file_the_field_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [Case; 7] = [
        (
            "range.ron",
            &[("min: 0.1, max: 0.9", "min: 0.9, max: 0.1")],
            &[
                "range.ron",
                "parameters[0] (materials.glass.restitution)",
                "must be below max",
            ],
        ),
        (
            "log.ron",
            &[(
                "min: 1e4, max: 1e6, log: true",
                "min: 0.0, max: 1e6, log: true",
            )],
            &["parameters[1]", "log needs min > 0"],
        ),
        (
            "budget.ron",
            &[("total: 20", "total: 5")],
            &["budget.total", "below budget.initial"],
        ),
        (
            "path.ron",
            &[("materials.glass.kn", "materials.glass.stiffness")],
            &["path.ron", "targets[0]", "stiffness"],
        ),
        (
            "one_seed.ron",
            &[("seed: 1,", "seed: 1, noise_seeds: [4],")],
            &["one_seed.ron", "noise_seeds", "at least 2"],
        ),
        (
            "twice.ron",
            &[("seed: 1,", "seed: 1, noise_seeds: [4, 5, 4],")],
            &["noise_seeds", "4 is given twice"],
        ),
        (
            "field.ron",
            &[("field: \"contact_time_s\"", "field: \"contact_duration\"")],
            &[
                "targets[1] (contact time)",
                "\"contact_duration\" is not in the summary.json",
                "contact_time_s",
            ],
        ),
    ];
    for (name, edits, needles) in cases {
        let file = variant(tmp.path(), name, edits);
        let (code, text) = calibrate(&file, &tmp.path().join(format!("out_{name}")), &[]);
        assert_ne!(code, 0, "{name} was accepted:\n{text}");
        assert!(!text.contains("panicked"), "{name}: {text}");
        for n in needles {
            assert!(text.contains(n), "{name}: no {n:?} in:\n{text}");
        }
    }
    // an output folder that holds another calibration's points
    let out = tmp.path().join("shared");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join("points.csv"),
        "evaluation,round,stage,materials.glass.mu\n0,0,design,0.3\n",
    )
    .unwrap();
    let (code, text) = calibrate(&scenarios().join("calibrate_collision.ron"), &out, &[]);
    assert_ne!(code, 0, "{text}");
    assert!(
        text.contains("points.csv")
            && text.contains("another calibration")
            && text.contains("--out"),
        "{text}"
    );
}

/// A small poured bed (fill_quick with 150 spheres in a low region): its bed top varies
/// from fill seed to fill seed.
fn small_fill(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(scenarios().join("fill_quick.ron")).unwrap();
    for (from, to) in [
        ("count: 1500", "count: 150"),
        ("height: 0.03)", "height: 0.01)"),
        (
            "max_time: 0.5, min_time: 0.05",
            "max_time: 0.1, min_time: 0.02",
        ),
        ("duration: 0.05", "duration: 0.002"),
    ] {
        assert!(text.contains(from), "{from} not in fill_quick.ron");
        text = text.replace(from, to);
    }
    let path = dir.join("small_fill.ron");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_noise_floor_is_measured_over_fill_seeds_and_weighs_the_misfit() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = small_fill(tmp.path());
    let file = tmp.path().join("noise.ron");
    std::fs::write(
        &file,
        format!(
            r#"Calibration(
    name: "noise", out: "unused",
    parameters: [(set: "materials.powder.mu", min: 0.2, max: 0.8)],
    targets: [(name: "bed top", scenario: {:?}, field: "fill.bed_top", value: 0.0031, uncertainty: 0.0002)],
    budget: (initial: 3, total: 3, checks: 0),
    noise_seeds: [1, 2, 3],
)"#,
            scenario.display().to_string()
        ),
    )
    .unwrap();
    let out = tmp.path().join("cal");
    let (code, text) = calibrate(&file, &out, &[]);
    assert_eq!(code, 0, "{text}");
    // the three noise runs, at the centre of the range (μ 0.5), one per seed
    let mut tops = Vec::new();
    for e in std::fs::read_dir(out.join("noise").join("0_small_fill").join("runs")).unwrap() {
        let dir = e.unwrap().path();
        if let Ok(b) = std::fs::read(dir.join("summary.json")) {
            let v: Value = serde_json::from_slice(&b).unwrap();
            tops.push(v["fill"]["bed_top"].as_f64().unwrap());
        }
    }
    assert_eq!(tops.len(), 3, "{tops:?}");
    let mean = tops.iter().sum::<f64>() / 3.0;
    let sd = (tops.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert!(sd > 1e-6, "the seeds should give different beds: {tops:?}");
    let v = verdict(&out);
    let t = &v["targets"][0];
    assert_eq!(t["noise_measured"], true, "{v}");
    let noise = t["noise"].as_f64().unwrap();
    assert!(
        (noise / sd - 1.0).abs() < 1e-9,
        "noise {noise} against the runs' sd {sd}"
    );
    let sigma = t["sigma"].as_f64().unwrap();
    assert!(
        (sigma - (0.0002f64.powi(2) + sd * sd).sqrt()).abs() < 1e-12,
        "{t}"
    );
    // each evaluation's misfit divides by that σ
    let csv = std::fs::read_to_string(out.join("calibration.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let (yc, mc) = (col("bed top"), col("misfit"));
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let y: f64 = f[yc].parse().unwrap();
        let m: f64 = f[mc].parse().unwrap();
        // (the CSV holds 4 significant digits)
        let expected = ((y - 0.0031) / sigma).powi(2);
        assert!(
            (m - expected).abs() < 0.01 * expected + 1e-3,
            "{line}: misfit {m} against {expected}"
        );
    }
    let md = std::fs::read_to_string(out.join("calibration.md")).unwrap();
    assert!(md.contains("over seeds [1, 2, 3]"), "{md}");
    // again: nothing reruns, the noise is read back from the runs
    let (code, text) = calibrate(&file, &out, &[]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("0 completed, 6 skipped"), "{text}");
    assert_eq!(
        verdict(&out)["targets"][0]["noise"],
        v["targets"][0]["noise"]
    );
}

#[test]
fn the_shipped_calibrations_load_and_plan_their_runs() {
    let tmp = tempfile::tempdir().unwrap();
    // every shipped calibration file, found by name, so that a new one is covered too
    let mut files: Vec<String> = std::fs::read_dir(scenarios())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("calibrate_") && n.ends_with(".ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "shipped calibrations: {files:?}");
    for f in &files {
        let loaded = powdersim::calibrate::spec::load(&scenarios().join(f))
            .unwrap_or_else(|e| panic!("{f}: {e:#}"));
        let points = powdersim::calibrate::design_points(&loaded.calibration);
        assert_eq!(points.len(), loaded.calibration.budget.initial, "{f}");
        // every run's scenario with its overrides and parameter values is checked here
        let groups = powdersim::calibrate::plan_groups(&loaded, tmp.path(), &points)
            .unwrap_or_else(|e| panic!("{f}: {e:#}"));
        assert!(groups.iter().all(|g| g.runs.len() == points.len()), "{f}");
        let noise = powdersim::calibrate::noise::plan(&loaded, tmp.path())
            .unwrap_or_else(|e| panic!("{f}: {e:#}"));
        assert!(
            noise
                .iter()
                .all(|g| g.runs.len() == loaded.calibration.noise_seeds.len()),
            "{f}"
        );
    }
}
