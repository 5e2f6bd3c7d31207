//! When a fill has settled: the mean kinetic energy per particle below a threshold and,
//! optionally, a bed that has stopped compacting: its surface
//! ([`crate::bed::bed_surface`]) held still over a time window to within a relative
//! rate of its depth per second (the rate at which its packing fraction still changes).
//! A plain state machine fed at each check.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The compaction criterion: over the last `window` seconds the bed surface stayed
/// within a band `rate` × `window` × the bed's depth high.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Compaction {
    /// Largest compaction rate allowed: the surface's speed over the bed's depth, 1/s
    /// (0.01 = the packing changes by 1 % per second).
    pub rate: f64,
    /// Length of the window, s.
    pub window: f64,
}

/// What ended a settle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SettleEnd {
    /// The kinetic-energy criterion alone (no compaction criterion was asked for).
    KineticEnergy,
    /// The kinetic-energy and the compaction criteria together.
    KineticEnergyAndCompaction,
    /// `max_time` passed first.
    MaxTime,
    /// The run was interrupted or halted.
    Interrupted,
}

impl SettleEnd {
    /// The name reported in summary.json and on the console.
    pub fn name(self) -> &'static str {
        match self {
            SettleEnd::KineticEnergy => "kinetic_energy",
            SettleEnd::KineticEnergyAndCompaction => "kinetic_energy+compaction",
            SettleEnd::MaxTime => "max_time",
            SettleEnd::Interrupted => "interrupted",
        }
    }
}

/// The surface's mean speed over the last `window` seconds of `history` ((time s,
/// surface m) in time order): the height of the band the surface stayed in since the
/// latest check at least `window` before the last one, over the time since that check,
/// m/s. None until the history covers a whole window.
pub fn surface_rate(history: &VecDeque<(f64, f64)>, window: f64) -> Option<f64> {
    let &(now, _) = history.back()?;
    // tolerate round-off in the check times
    let start = history
        .iter()
        .rposition(|&(t, _)| t <= now - window + 1e-9 * window.max(1e-300))?;
    let span = now - history[start].0;
    if span <= 0.0 {
        return None;
    }
    let (lo, hi) = history
        .iter()
        .skip(start)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, h)| {
            (lo.min(h), hi.max(h))
        });
    Some((hi - lo) / span)
}

/// The bed's level at a check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedLevel {
    /// Surface height, m.
    pub surface: f64,
    /// Depth of the bed: the surface above the lowest particle bottom, m.
    pub depth: f64,
}

/// The settle criteria and the surface heights seen at the checks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettleWatch {
    /// Mean kinetic energy per particle below which the bed may count as settled, J.
    pub mean_kinetic_energy: f64,
    /// Time before which the bed never counts as settled, s.
    pub min_time: f64,
    /// The compaction criterion, if asked for.
    pub compaction: Option<Compaction>,
    /// (time s, surface m) of the checks that may still fall in the window.
    history: VecDeque<(f64, f64)>,
    /// The compaction rate at the latest check, 1/s.
    last_rate: Option<f64>,
}

impl SettleWatch {
    /// A watch with no checks yet.
    pub fn new(mean_kinetic_energy: f64, min_time: f64, compaction: Option<Compaction>) -> Self {
        SettleWatch {
            mean_kinetic_energy,
            min_time,
            compaction,
            history: VecDeque::new(),
            last_rate: None,
        }
    }

    /// Whether the criterion needs the bed surface at each check.
    pub fn needs_surface(&self) -> bool {
        self.compaction.is_some()
    }

    /// The compaction rate at the latest check ([`surface_rate`] over the bed's depth),
    /// 1/s (None before a whole window was seen, or without the compaction criterion).
    pub fn last_rate(&self) -> Option<f64> {
        self.last_rate
    }

    /// One check at time `t` with the mean kinetic energy `ke` and the bed's level
    /// (needed with the compaction criterion; a check without one never ends the
    /// settle then). Returns what ended the settle, if it has.
    pub fn check(&mut self, t: f64, ke: f64, level: Option<BedLevel>) -> Option<SettleEnd> {
        if let (Some(c), Some(l)) = (self.compaction, level) {
            self.history.push_back((t, l.surface));
            // keep one check before the window, which anchors it
            while self.history.len() > 2 && self.history[1].0 <= t - c.window {
                self.history.pop_front();
            }
            self.last_rate = surface_rate(&self.history, c.window)
                .filter(|_| l.depth > 0.0)
                .map(|v| v / l.depth);
        }
        let calm = t >= self.min_time && ke < self.mean_kinetic_energy;
        if !calm {
            return None;
        }
        match self.compaction {
            None => Some(SettleEnd::KineticEnergy),
            Some(c) => self
                .last_rate
                .filter(|r| *r < c.rate && level.is_some())
                .map(|_| SettleEnd::KineticEnergyAndCompaction),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_compaction_the_kinetic_energy_alone_ends_it_after_min_time() {
        let mut w = SettleWatch::new(1e-10, 0.1, None);
        assert_eq!(w.check(0.05, 1e-12, None), None, "before min_time");
        assert_eq!(w.check(0.10, 1e-9, None), None, "too lively");
        assert_eq!(w.check(0.11, 1e-11, None), Some(SettleEnd::KineticEnergy));
        assert_eq!(w.last_rate(), None);
        assert!(!w.needs_surface());
    }

    #[test]
    fn a_compacting_bed_keeps_settling_until_its_surface_stops() {
        // 2 % of the depth per second: 1 mm/s on a 50 mm bed
        let c = Compaction {
            rate: 0.02,
            window: 0.05,
        };
        let mut w = SettleWatch::new(1e-10, 0.0, Some(c));
        assert!(w.needs_surface());
        // calm (KE below the threshold) but sinking at 5 mm/s until t = 0.3 s, then still
        let level = |t: f64| {
            let surface = 0.05 - 5e-3 * t.min(0.3);
            Some(BedLevel {
                surface,
                depth: surface,
            })
        };
        let mut ended = None;
        for k in 1..=200 {
            let t = 0.005 * k as f64;
            if let Some(e) = w.check(t, 1e-12, level(t)) {
                ended = Some((t, e));
                break;
            }
            if t < 0.3 {
                let want = 5e-3 / level(t).unwrap().depth;
                assert!(
                    w.last_rate().is_none_or(|r| (r - want).abs() < 1e-9),
                    "{t}: {:?}",
                    w.last_rate()
                );
            }
        }
        let (t, e) = ended.expect("settles once the surface stops");
        assert_eq!(e, SettleEnd::KineticEnergyAndCompaction);
        // the window must first hold no more than 2 %/s × 0.05 s × 48.5 mm = 0.0485 mm of
        // motion: the surface moved 5 mm/s × (0.3 − (t − 0.05)) s in the window
        assert!(t > 0.3 && t <= 0.35 + 1e-9, "ended at {t}");
        assert!(w.last_rate().unwrap() < 0.02);
    }

    #[test]
    fn the_window_must_be_full_before_the_compaction_criterion_can_pass() {
        let c = Compaction {
            rate: 1.0,
            window: 0.02,
        };
        let mut w = SettleWatch::new(1e-10, 0.0, Some(c));
        let l = Some(BedLevel {
            surface: 0.01,
            depth: 0.01,
        });
        assert_eq!(w.check(0.005, 0.0, l), None);
        assert_eq!(w.check(0.010, 0.0, l), None);
        assert_eq!(w.check(0.015, 0.0, l), None);
        // a check without a level (no particles) never ends it
        assert_eq!(w.check(0.025, 0.0, None), None);
        assert_eq!(
            w.check(0.030, 0.0, l),
            Some(SettleEnd::KineticEnergyAndCompaction)
        );
        assert_eq!(w.last_rate(), Some(0.0));
    }

    #[test]
    fn surface_rate_is_the_band_over_the_window() {
        let h: VecDeque<(f64, f64)> = [(0.0, 1.0), (0.1, 1.002), (0.2, 0.999), (0.3, 1.0)].into();
        // since t = 0.2 (the latest check at least 0.1 s before 0.3): band 0.001 over 0.1 s
        assert!((surface_rate(&h, 0.1).unwrap() - 0.01).abs() < 1e-9);
        // since t = 0.0: band 0.003 over 0.3 s
        assert!((surface_rate(&h, 0.3).unwrap() - 0.01).abs() < 1e-9);
        assert_eq!(surface_rate(&h, 0.5), None);
        assert_eq!(surface_rate(&VecDeque::new(), 0.1), None);
    }
}
