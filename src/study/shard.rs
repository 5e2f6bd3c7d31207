//! Sharded studies (`powdersim study FILE --shard I/N`, e.g. one Slurm array task per
//! shard): a shard runs the rungs whose index ≡ I (mod N), as `sweep --shard` does, and
//! `--collect` tabulates them all afterwards. The shared fill, which every rung on it
//! needs, is run once: by whichever invocation takes its lock (`OUT/fill.lock`, and
//! `OUT/fill_seedN.lock` for a seeded fill) first, while the others wait for it.

use super::StudyError;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The shared fill's lock file, in the study's output folder.
pub const LOCK: &str = "fill.lock";

/// This host's name (for the lock's owner line), or "unknown".
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// Whether the lock was left by a process of this host that no longer runs (a killed
/// study): only such a lock is removed without asking.
fn is_stale(lock: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(lock) else {
        return false;
    };
    let mut words = text.split_whitespace();
    match (words.next(), words.next(), words.next(), words.next()) {
        (Some("pid"), Some(pid), Some("on"), Some(h)) if h == host() => pid
            .parse::<u32>()
            .is_ok_and(|p| !Path::new(&format!("/proc/{p}")).exists()),
        _ => false,
    }
}

/// Runs `run_fill` under the lock `OUT/NAME.lock` unless `is_done()`; while another
/// invocation holds the lock, polls every `poll` until the fill is done (or the lock is
/// released without it, then tries to take it itself).
pub fn with_fill_lock(
    out: &Path,
    name: &str,
    is_done: &dyn Fn() -> bool,
    run_fill: &mut dyn FnMut() -> anyhow::Result<()>,
    interrupt: &AtomicBool,
    poll: Duration,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot create the study's output folder: {e} (choose a writable --out)",
            out.display()
        )
    })?;
    let lock = out.join(format!("{name}.lock"));
    let mut announced = false;
    loop {
        if is_done() {
            return Ok(());
        }
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                let _ = writeln!(f, "pid {} on {}", std::process::id(), host());
                drop(f);
                let r = if is_done() { Ok(()) } else { run_fill() };
                let _ = std::fs::remove_file(&lock);
                return r;
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                if is_stale(&lock) {
                    let _ = std::fs::remove_file(&lock);
                    continue;
                }
                if !announced {
                    println!(
                        "study: waiting for the shared fill that another invocation is running ({}; \
                         if none is running it, remove that file and run again)",
                        lock.display()
                    );
                    announced = true;
                }
                if interrupt.load(Ordering::Relaxed) {
                    return Err(StudyError(format!(
                        "interrupted while waiting for the shared fill ({} is held by another invocation)",
                        lock.display()
                    ))
                    .into());
                }
                std::thread::sleep(poll);
            }
            Err(e) => {
                return Err(anyhow::anyhow!(
                    "{}: cannot create the fill lock: {e} (choose a writable --out)",
                    lock.display()
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn one_of_several_invocations_runs_the_fill_the_others_wait_for_it() {
        let dir = tempfile::tempdir().unwrap();
        let done = AtomicBool::new(false);
        let runs = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    with_fill_lock(
                        dir.path(),
                        "fill",
                        &|| done.load(Ordering::SeqCst),
                        &mut || {
                            runs.fetch_add(1, Ordering::SeqCst);
                            std::thread::sleep(Duration::from_millis(50));
                            done.store(true, Ordering::SeqCst);
                            Ok(())
                        },
                        &stop,
                        Duration::from_millis(5),
                    )
                    .unwrap();
                });
            }
        });
        assert_eq!(runs.load(Ordering::SeqCst), 1);
        assert!(!dir.path().join(LOCK).exists(), "the lock was left behind");
    }

    #[test]
    fn a_lock_left_by_a_dead_process_of_this_host_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        // pid 4194304 is above Linux's largest (2^22), so it cannot be running
        std::fs::write(
            dir.path().join(LOCK),
            format!("pid 4194304 on {}\n", host()),
        )
        .unwrap();
        let mut ran = false;
        with_fill_lock(
            dir.path(),
            "fill",
            &|| false,
            &mut || {
                ran = true;
                Ok(())
            },
            &AtomicBool::new(false),
            Duration::from_millis(1),
        )
        .unwrap();
        assert!(ran);
        // a lock of another host is respected: interrupted while waiting, not taken
        std::fs::write(dir.path().join(LOCK), "pid 1 on another-host\n").unwrap();
        let e = with_fill_lock(
            dir.path(),
            "fill",
            &|| false,
            &mut || panic!("took another host's lock"),
            &AtomicBool::new(true),
            Duration::from_millis(1),
        )
        .unwrap_err();
        assert!(e.to_string().contains("fill.lock"), "{e}");
    }
}
