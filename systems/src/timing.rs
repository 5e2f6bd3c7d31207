//! Wall time per system set: marker systems between the sets of the `Step` chain.

use bevy_ecs::prelude::*;
use std::time::{Duration, Instant};

/// Names of the timed stages, in schedule order (the time between mark k and k+1).
pub const STAGE_NAMES: [&str; 8] = [
    "kinematics",
    "drift",
    "neighbours",
    "external_forces",
    "contacts",
    "integrate",
    "checks",
    "statistics",
];

/// Accumulated wall time per stage.
#[derive(Resource, Clone, Debug)]
pub struct StageTimings {
    /// Total per stage.
    pub total: [Duration; 8],
    /// Time of the last mark.
    pub last: Instant,
}

impl Default for StageTimings {
    fn default() -> Self {
        StageTimings {
            total: [Duration::ZERO; 8],
            last: Instant::now(),
        }
    }
}

/// Marker set `k` sits just before stage `k` (and mark 8 after the last stage).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TimingMark(pub u8);

/// Starts the clock at the beginning of the step.
pub fn mark_start(mut t: ResMut<StageTimings>) {
    t.last = Instant::now();
}

/// Charges the time since the previous mark to stage `K - 1`.
pub fn mark<const K: usize>(mut t: ResMut<StageTimings>) {
    let now = Instant::now();
    let d = now - t.last;
    t.total[K - 1] += d;
    t.last = now;
}
