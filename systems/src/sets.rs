//! The `Step` schedule and the order of its system sets — one step, readable in one place.

use crate::resources::Priming;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel, SingleThreadedExecutor};

/// The schedule that advances the simulation by one time step.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Step;

/// The stages of a step, run in this order.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StepSet {
    /// Move kinematic bodies to the new time.
    Kinematics,
    /// Verlet's first half-kick and drift (empty under gfx).
    Drift,
    /// Copy particle state into the dense working copy; rebuild candidate lists if needed.
    Neighbours,
    /// Clear forces, add gravity and body forces.
    ExternalForces,
    /// Particle–particle and particle–wall forces (see [`ContactStage`]).
    Contacts,
    /// Advance velocities and positions.
    Integrate,
    /// Guards: NaN, overlap, escapes.
    Checks,
    /// Body loads, energies, sampled series.
    Statistics,
}

/// Sub-stages of [`StepSet::Contacts`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ContactStage {
    /// The LSD pair and wall passes (they overwrite the per-contact results).
    Lsd,
    /// Terms added on top of LSD: cohesion, rolling resistance.
    Extra,
    /// Sum the per-contact results into particle forces and torques; body loads.
    Gather,
}

/// Builds the empty `Step` schedule: single-threaded executor (rayon works inside the
/// systems), ambiguities are errors, and the stage sets chained.
pub fn step_schedule() -> Schedule {
    let mut s = Schedule::new(Step);
    s.set_executor(SingleThreadedExecutor::new());
    s.set_build_settings(ScheduleBuildSettings {
        ambiguity_detection: LogLevel::Error,
        ..Default::default()
    });
    use crate::timing::{mark, mark_start, TimingMark as M};
    s.configure_sets(
        (
            M(0),
            StepSet::Kinematics,
            M(1),
            StepSet::Drift,
            M(2),
            StepSet::Neighbours,
            M(3),
            StepSet::ExternalForces,
            M(4),
            StepSet::Contacts,
            M(5),
            StepSet::Integrate,
            M(6),
            StepSet::Checks,
            M(7),
            StepSet::Statistics,
            M(8),
        )
            .chain(),
    );
    let advancing = |p: Res<Priming>| !p.0;
    for set in [
        StepSet::Kinematics,
        StepSet::Drift,
        StepSet::Integrate,
        StepSet::Checks,
        StepSet::Statistics,
    ] {
        s.configure_sets(set.run_if(advancing));
    }
    s.add_systems((
        mark_start.in_set(M(0)),
        mark::<1>.in_set(M(1)),
        mark::<2>.in_set(M(2)),
        mark::<3>.in_set(M(3)),
        mark::<4>.in_set(M(4)),
        mark::<5>.in_set(M(5)),
        mark::<6>.in_set(M(6)),
        mark::<7>.in_set(M(7)),
        mark::<8>.in_set(M(8)),
    ));
    s.configure_sets(
        (ContactStage::Lsd, ContactStage::Extra, ContactStage::Gather)
            .chain()
            .in_set(StepSet::Contacts),
    );
    s
}
