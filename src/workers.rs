//! Keeps the other rayon workers polling for work while a run steps.
//!
//! A step is a chain of short parallel loops (50–600 µs each) with serial work between
//! them. An idle rayon worker goes to sleep after a few dozen rounds of looking for work
//! and is woken by a futex on the next loop, so at two threads the second worker joined
//! each loop late and the short loops (refresh, integrators) ran slower than on one
//! thread. While stepping, [`with_workers_polling`] gives every other worker a job that
//! keeps taking the stepping thread's parallel jobs as they appear, yielding its core
//! to the OS scheduler between them, until the stepping is done.

use std::sync::atomic::{AtomicBool, Ordering};

/// Runs `f` on the current thread while the other workers of the current rayon pool
/// poll for its parallel jobs instead of sleeping. With one thread it just runs `f`.
pub fn with_workers_polling<R>(f: impl FnOnce() -> R) -> R {
    let others = rayon::current_num_threads().saturating_sub(1);
    let owner = rayon::current_thread_index();
    if others == 0 || owner.is_none() {
        return f();
    }
    let stop = AtomicBool::new(false);
    rayon::in_place_scope(|scope| {
        for _ in 0..others {
            scope.spawn(|_| poll_until(&stop, owner));
        }
        // stop the pollers however `f` ends (a panic would otherwise leave the scope
        // waiting for them forever)
        let _stop = StopOnDrop(&stop);
        f()
    })
}

/// Sets the flag when dropped.
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// Executes pending jobs until `stop` is set. Returns at once on the stepping thread
/// itself, which may pick a poller from its own queue while it waits inside a parallel
/// loop: polling there would wait for itself.
fn poll_until(stop: &AtomicBool, owner: Option<usize>) {
    if rayon::current_thread_index() == owner {
        return;
    }
    while !stop.load(Ordering::Acquire) {
        if rayon::yield_now() != Some(rayon::Yield::Executed) {
            std::thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn parallel_loops_inside_complete_and_the_pollers_stop() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let sum = pool.install(|| {
                with_workers_polling(|| {
                    (0..200)
                        .map(|k| (0..10_000u64).into_par_iter().map(|i| i * k).sum::<u64>())
                        .sum::<u64>()
                })
            });
            let expected: u64 = (0..200u64).map(|k| k * (10_000 * 9_999 / 2)).sum();
            assert_eq!(sum, expected, "{threads} threads");
        }
    }

    #[test]
    fn a_panic_inside_stops_the_pollers() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let caught = pool.install(|| {
            std::panic::catch_unwind(|| with_workers_polling(|| panic!("stepping failed")))
        });
        assert!(caught.is_err());
    }
}
