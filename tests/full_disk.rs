//! A full disk (issue 18, item 4): a run whose output folder is an 800 KiB tmpfs fills it
//! with its VTK frames (400 KiB until the fill was checkpointed: its checkpoint, kept
//! until the main run's first restart file, then filled the disk before the first frame).
//! It must stop with a clear error naming the file and the cause, and leave every file
//! it wrote whole (CSV rows complete, JSON and VTK files closed),
//! and a restart file that reads wherever it had room for one. Needs `mount -t tmpfs`
//! (root, as on this project's machines and CI); where mounting is refused it says so and
//! checks nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A tmpfs mounted for the test, unmounted when dropped (also when an assertion fails).
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(at).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(at.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Every file below `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Whether a file the run wrote is whole, by its kind.
fn check_whole(p: &Path) {
    let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let text = String::from_utf8_lossy(&bytes);
    let name = p.display();
    match p.extension().and_then(|e| e.to_str()) {
        Some("csv") => {
            assert!(
                text.is_empty() || text.ends_with('\n'),
                "{name}: last row cut"
            );
            let mut lines = text.lines().filter(|l| !l.starts_with('#'));
            if let Some(header) = lines.next() {
                let n = header.split(',').count();
                for l in lines {
                    assert_eq!(l.split(',').count(), n, "{name}: a short row: {l}");
                }
            }
        }
        Some("json") => {
            serde_json::from_str::<serde_json::Value>(&text)
                .unwrap_or_else(|e| panic!("{name} is not whole JSON: {e}"));
        }
        Some("vtp") | Some("pvd") => {
            // binary appended data: the closing tag is the last text
            let tail = String::from_utf8_lossy(&bytes[bytes.len().saturating_sub(64)..]);
            assert!(
                tail.trim_end().ends_with("</VTKFile>"),
                "{name}: not closed"
            );
        }
        _ => {}
    }
}

#[test]
fn a_full_disk_stops_the_run_with_a_clear_error_and_whole_files() {
    let scratch = tempfile::tempdir().unwrap();
    let Some(fs) = Tmpfs::mount(&scratch.path().join("tiny"), "800k") else {
        eprintln!("skipped: this machine does not allow mounting a tmpfs");
        return;
    };
    let out = fs.0.join("run");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_coarse.ron");
    let mut c = Command::new(env!("CARGO_BIN_EXE_powdersim"));
    c.arg("run").arg(&scenario).arg("--out").arg(&out);
    c.args(["--quiet", "--threads", "1"]);
    for s in [
        "particles.Fill.count=300",
        "particles.Fill.settle.max_time=0.05",
        "particles.Fill.settle.min_time=0.02",
        "particles.Fill.split_height=null",
        "time.duration=0.1",
        "output.vtk=0.005",
        "output.restart_interval=0.02",
    ] {
        c.args(["--set", s]);
    }
    let r = c.output().unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    // a run that failed while stepping exits 1 (bad input before the run exits 2)
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line in\n{stderr}"));
    assert!(
        error.contains(&out.display().to_string())
            && error.contains("No space left on device")
            && error.contains("the disk is full")
            && error.contains("choose another output folder"),
        "{error}"
    );
    let written = files(&out);
    assert!(written.len() > 3, "{written:?}");
    for p in &written {
        check_whole(p);
    }
    if out.join("restart.json").exists() {
        let back = powdersim::restart_file::read_restart(&out.join("restart.json"));
        assert!(back.is_ok(), "{:?}", back.err());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["status"]
            .as_str()
            .unwrap()
            .starts_with("failed: output:"),
        "{summary}"
    );
}
