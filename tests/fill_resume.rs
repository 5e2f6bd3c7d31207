//! A run stopped during its fill goes on settling from its last fill checkpoint with
//! `--resume` (it once poured again from the start: an hour lost on the thesis bed at
//! 6.5e-7 s). Killed with SIGKILL at a random moment of the settle, or stopped by Ctrl-C,
//! the resumed run's settled bed, log, FT4 series and final state equal the
//! uninterrupted run's bit for bit, and its summary says where the fill was continued.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const EXE: &str = env!("CARGO_BIN_EXE_powdersim");

/// 300 particles settling for 0.2 s (the kinetic-energy criterion never passes: about
/// 9 000 steps) under velocity Verlet (whose forces a resumed fill must not prime
/// again), a fill checkpoint every 0.01 s and a log row every 0.005 s, then the blade
/// (which enters after the fill) a little way into the bed.
const SETS: &[&str] = &[
    "particles.Fill.count=300",
    "particles.Fill.settle.max_time=0.2",
    "particles.Fill.settle.min_time=0.02",
    "particles.Fill.settle.mean_kinetic_energy=1e-30",
    "particles.Fill.split_height=null",
    "output.restart_interval=0.01",
    "output.log_interval=0.005",
    "physics.integrator=Verlet",
    "time.duration=0.06",
    "walls.2.motion.Ft4Helix.start_height=0.024",
    "walls.2.motion.Ft4Helix.stop_height=0.004",
    "walls.2.motion.Ft4Helix.tip_speed=0.5",
];

fn command(out: &Path) -> Command {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_coarse.ron");
    let mut c = Command::new(EXE);
    c.arg("run").arg(scenario).arg("--out").arg(out);
    c.args(["--quiet", "--threads", "1"]);
    for s in SETS {
        c.args(["--set", s]);
    }
    c.stdout(Stdio::null()).stderr(Stdio::piped());
    c
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Starts the run in `out`, waits for its first fill checkpoint, stops it with `signal`
/// while it is still settling, and returns false if it had finished its fill first.
fn stop_during_fill(out: &Path, signal: &str) -> bool {
    let _ = std::fs::remove_dir_all(out);
    let child = command(out).spawn().unwrap();
    let t0 = Instant::now();
    while !out.join("fill_state.json").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no fill checkpoint"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // a random moment after it: up to about half the settle
    let wait = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos()
        % 400;
    std::thread::sleep(Duration::from_millis(wait as u64));
    let _ = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status();
    let out_err = child.wait_with_output().unwrap();
    if out.join("fill.restart.json").exists() {
        return false;
    }
    if signal == "-INT" {
        let err = String::from_utf8_lossy(&out_err.stderr);
        assert!(err.contains("goes on settling it"), "{err}");
        assert_eq!(json(&out.join("summary.json"))["status"], "interrupted");
    }
    assert!(
        !out.join("restart.json").exists(),
        "a main-run restart file"
    );
    true
}

#[test]
fn a_fill_stopped_midway_is_continued_to_the_uninterrupted_result_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let straight = dir.path().join("straight");
    let st = command(&straight).status().unwrap();
    assert!(st.success());
    assert!(
        !straight.join("fill_state.json").exists()
            && !straight.join("fill_checkpoint.restart.json").exists(),
        "the fill checkpoint outlived the main run's first restart file"
    );
    for signal in ["-KILL", "-INT"] {
        let stopped = dir.path().join(&signal[1..]);
        let mut tries = 0;
        while !stop_during_fill(&stopped, signal) {
            tries += 1;
            assert!(
                tries < 5,
                "the fill always ended before it could be stopped"
            );
        }
        if signal == "-INT" {
            // the same folder with another scenario is refused, naming the field
            let other = command(&stopped)
                .args(["--set", "time.duration=0.07", "--resume"])
                .output()
                .unwrap();
            assert!(!other.status.success());
            let err = String::from_utf8_lossy(&other.stderr);
            assert!(
                err.contains("fill_state.json") && err.contains("time.duration"),
                "{err}"
            );
        }
        let st = command(&stopped).arg("--resume").output().unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        let (a, b) = (
            json(&straight.join("summary.json")),
            json(&stopped.join("summary.json")),
        );
        assert_eq!(b["status"], "completed", "{b}");
        let at = b["fill"]["resumed_at"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert_eq!(
            at.len(),
            1,
            "{signal}: not continued from a checkpoint: {b}"
        );
        let t = at[0].as_f64().unwrap();
        assert!(
            t > 0.0 && t < 0.2,
            "{signal}: continued from settle time {t}"
        );
        for k in [
            "ended_by",
            "settle_time",
            "mean_kinetic_energy",
            "particles",
            "bed_top",
            "bed_surface",
        ] {
            assert_eq!(a["fill"][k], b["fill"][k], "{signal}: fill.{k}");
        }
        assert_eq!(a["bfe_mJ"], b["bfe_mJ"], "{signal}");
        for f in ["log.csv", "ft4.csv"] {
            assert!(
                std::fs::read(straight.join(f)).unwrap() == std::fs::read(stopped.join(f)).unwrap(),
                "{signal}: {f} differs from the uninterrupted run's"
            );
        }
        for f in ["fill.restart.json", "restart.json"] {
            let (ra, rb) = (json(&straight.join(f)), json(&stopped.join(f)));
            for k in ["time", "counters", "particles", "pairs", "wall_contacts"] {
                assert_eq!(ra[k], rb[k], "{signal}: {f} {k}");
            }
        }
    }
}
