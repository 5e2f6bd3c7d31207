//! `powdersim sweep`: a tiny three-run sweep is stopped after its first run and resumed
//! (the finished run is skipped and left untouched, an interrupted one is rerun, the
//! table gets every row); two shards and `--collect` give the unsharded table; bad
//! sweep files are refused with messages that name the file, the field and the fix.

use powdersim::sweep::{SweepOptions, SweepReport};
use std::path::{Path, PathBuf};
use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_powdersim");

/// fill_quick.ron made tiny (40 particles, 0.01 s of settling, 0.004 s of run: well under
/// a second each), three values of μ.
fn tiny_sweep(dir: &Path) -> PathBuf {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    let text = format!(
        r#"// a tiny sweep for tests/sweep.rs
Sweep(
    base: {base:?},
    out: "unused",
    set: {{
        "particles.count": 40,
        "particles.settle.max_time": 0.01,
        "particles.settle.min_time": 0.0,
        "time.duration": 0.004,
    }},
    mode: Grid({{ "materials.powder.mu": [0.3, 0.5, 0.75] }}),
    metrics: ["particles_final", "steps", "max_overlap_ratio"],
)
"#,
        base = base.display().to_string()
    );
    let path = dir.join("tiny.sweep.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `powdersim sweep FILE --out OUT ARGS...`; returns (exit code, stdout).
fn sweep(file: &Path, out: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new(EXE)
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--threads", "1"])
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr);
    (o.status.code().unwrap_or(-1), format!("{stdout}{stderr}"))
}

/// sweep.csv as rows of cells (no quoted commas are needed to compare: the run column
/// is dropped), header first; `wall_s` is left out (it is a timing).
fn table(out: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut rows = text.lines().map(split_csv);
    let head = rows.next().unwrap();
    let wall = head
        .iter()
        .position(|h| h == "wall_s")
        .expect("wall_s column");
    std::iter::once(head)
        .chain(rows)
        .map(|mut r| {
            r.remove(wall);
            r
        })
        .collect()
}

fn split_csv(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

fn run_dirs(out: &Path) -> Vec<PathBuf> {
    let mut d: Vec<PathBuf> = std::fs::read_dir(out.join("runs"))
        .map(|rd| rd.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    d.sort();
    d
}

#[test]
fn a_stopped_sweep_resumes_skipping_the_finished_run_and_shards_collect_to_the_same_table() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tiny_sweep(tmp.path());
    let out = tmp.path().join("whole");

    // Stopped after its first run.
    let (code, text) = sweep(&file, &out, &["--max-runs", "1"]);
    assert_eq!(
        code, 130,
        "a sweep stopped with sets left exits 130:\n{text}"
    );
    let dirs = run_dirs(&out);
    assert_eq!(dirs.len(), 1, "only the first run started: {dirs:?}");
    let first = dirs[0].clone();
    assert!(first
        .file_name()
        .unwrap()
        .to_string_lossy()
        .starts_with("000_mu=0.3"));
    let t = table(&out);
    assert_eq!(
        t.len(),
        4,
        "header and one row per set even before they run: {t:?}"
    );
    let status: Vec<&str> = t[1..].iter().map(|r| r.last().unwrap().as_str()).collect();
    assert_eq!(status, ["completed", "pending", "pending"]);

    // The second run as a killed process leaves it: started, no complete summary.
    let second = out.join("runs").join(run_name(&out, 1));
    std::fs::create_dir_all(&second).unwrap();
    std::fs::write(
        second.join("run.json"),
        r#"{"status":"running","error":null,"exit_code":null}"#,
    )
    .unwrap();
    std::fs::write(second.join("log.csv"), "half a log").unwrap();
    assert_eq!(
        table_status(&out, &file),
        ["completed", "unfinished", "pending"]
    );

    // Resume: the finished run is skipped with its files untouched.
    let marker = first.join("marker.txt");
    std::fs::write(&marker, "left by the test").unwrap();
    let summary = first.join("summary.json");
    let (mtime, bytes) = (modified(&summary), std::fs::read(&summary).unwrap());
    let record = std::fs::read(first.join("run.json")).unwrap();
    let (code, text) = sweep(&file, &out, &[]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("2 to run here (1 completed before, skipped)"),
        "{text}"
    );
    assert_eq!(
        modified(&summary),
        mtime,
        "the skipped run's summary was rewritten"
    );
    assert_eq!(std::fs::read(&summary).unwrap(), bytes);
    assert_eq!(std::fs::read(first.join("run.json")).unwrap(), record);
    assert!(marker.exists(), "the skipped run's folder was cleared");
    assert_ne!(
        std::fs::read_to_string(second.join("log.csv")).unwrap(),
        "half a log",
        "the unfinished run was not rerun"
    );
    let whole = table(&out);
    assert_eq!(whole.len(), 4);
    let head = &whole[0];
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    for r in &whole[1..] {
        assert_eq!(r.last().unwrap(), "completed", "{r:?}");
        assert_eq!(r[col("particles_final")], "40");
        assert_eq!(r[col("steps")], "2000");
    }
    let mus: Vec<&str> = whole[1..]
        .iter()
        .map(|r| r[col("materials.powder.mu")].as_str())
        .collect();
    assert_eq!(mus, ["0.3", "0.5", "0.75"]);
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert_eq!(
        md.lines().filter(|l| l.ends_with("| completed |")).count(),
        3,
        "{md}"
    );

    // Two shards (every second set each) and --collect give the same table.
    let sharded = tmp.path().join("sharded");
    let (code, text) = sweep(&file, &sharded, &["--shard", "0/2"]);
    assert_eq!(code, 0, "{text}");
    let names: Vec<String> = run_dirs(&sharded)
        .iter()
        .map(|d| d.file_name().unwrap().to_string_lossy()[..3].to_string())
        .collect();
    assert_eq!(names, ["000", "002"], "shard 0/2 runs the sets 0, 2");
    assert!(
        text.contains("this invocation: 2 sets, 2 completed, 0 skipped"),
        "{text}"
    );
    let (code, text) = sweep(&file, &sharded, &["--shard", "1/2"]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("this invocation: 1 sets, 1 completed, 0 skipped"),
        "shard 1/2 takes set 1 alone:\n{text}"
    );
    let (code, text) = sweep(&file, &sharded, &["--collect"]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("collected 3 parameter sets: 3 completed"),
        "{text}"
    );
    assert_eq!(
        table(&sharded),
        whole,
        "sharded + collected table differs from the unsharded one"
    );
}

/// The folder name of set `index` (from the planned runs, as the sweep names it).
fn run_name(out: &Path, index: usize) -> String {
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    split_csv(csv.lines().nth(index + 1).unwrap())[1].clone()
}

fn table_status(out: &Path, file: &Path) -> Vec<String> {
    let (code, text) = sweep(file, out, &["--collect"]);
    assert_eq!(code, 0, "{text}");
    table(out)[1..]
        .iter()
        .map(|r| r.last().unwrap().clone())
        .collect()
}

fn modified(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

/// Plans (or with `--collect`, tabulates) a sweep file's text in-process; returns the error.
fn error_of(text: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.ron");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    std::fs::write(&file, text.replace("BASE", &base.display().to_string())).unwrap();
    let opts = SweepOptions {
        file,
        jobs: None,
        shard: None,
        collect: true,
        threads: None,
        out: Some(tmp.path().join("out")),
        sets: vec![],
        max_runs: None,
        exe: EXE.into(),
        interrupt: Default::default(),
    };
    let r: anyhow::Result<SweepReport> = powdersim::sweep::run(&opts);
    format!("{:#}", r.expect_err("a bad sweep file must be refused"))
}

#[test]
fn bad_sweep_files_get_errors_naming_the_file_the_field_and_the_fix() {
    let cases: [(&str, &[&str]); 7] = [
        (
            r#"Sweep(base: "BASE", out: "o", mode: Grid({"materials.powder.muu": [0.3]}))"#,
            &[
                "bad.ron",
                "mode.Grid[\"materials.powder.muu\"]",
                "no field `muu`",
                "--set",
            ],
        ),
        (
            r#"Sweep(base: "BASE", out: "o", mode: Grid({"materials.powder.mu": []}))"#,
            &[
                "bad.ron",
                "mode.Grid[\"materials.powder.mu\"]",
                "empty list of values",
                "at least one value",
            ],
        ),
        (
            r#"Sweep(base: "BASE", out: "o", mode: List([]))"#,
            &["bad.ron", "List([]) has no parameter sets", "add e.g."],
        ),
        (
            r#"Sweep(base: "BASE", out: "o", mode: List([{"seed": 2}, {"time.durration": 1.0}]))"#,
            &[
                "bad.ron",
                "mode.List[1][\"time.durration\"]",
                "no field `durration`",
            ],
        ),
        (
            r#"Sweep(base: "BASE", out: "o", set: {"physics.gravityy": 1}, mode: List([{"seed": 2}]))"#,
            &[
                "bad.ron",
                "set[\"physics.gravityy\"]",
                "no field `gravityy`",
            ],
        ),
        (
            r#"Sweep(base: "BASE", out: "o", mode: List([{"time.duration": -1.0}]))"#,
            &[
                "bad.ron",
                "parameter set 0",
                "invalid scenario",
                "time.duration",
            ],
        ),
        (
            r#"Sweep(base: "nowhere.ron", out: "o", mode: List([{"seed": 2}]))"#,
            &[
                "bad.ron",
                "base",
                "nowhere.ron",
                "relative to the sweep file",
            ],
        ),
    ];
    for (text, wanted) in cases {
        let e = error_of(text);
        for w in wanted {
            assert!(e.contains(w), "error for {text}\n  lacks {w:?}:\n  {e}");
        }
    }
    let e = error_of("Scenario(name: \"x\")");
    assert!(
        e.contains("powdersim run"),
        "a scenario given as a sweep: {e}"
    );
    let e = powdersim::sweep::Shard::parse("2/2")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("below the count 2") && e.contains("SLURM_ARRAY_TASK_ID"),
        "{e}"
    );
}
