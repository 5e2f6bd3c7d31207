//! Sampling the FT4 blade during a run: at a fixed interval (thesis: 0.005 s) the
//! blade's height, axial force, force vector, torque about its axis and angular speed,
//! as [`Ft4Sample`]s for the energy functions, each labelled with the programme segment,
//! its kind and the test cycle the blade was in ([`SegmentLabel`]).

use super::energy::{Ft4Sample, IntervalEnergy};
use crate::testers::ft4::programme::{Ft4Programme, SegmentKind, SegmentLabel};
use bevy_ecs::prelude::*;
use powdersim_systems::resources::{PhysicsSettings, SimTime};
use powdersim_systems::walls::stage::force_time;
use powdersim_systems::walls::{BodyLoad, BodyVelocity, Pose, WallBody};
use powdersim_systems::Vec3;

/// Which body is the blade, how often it is sampled, and the samples so far.
#[derive(Resource, Clone, Debug)]
pub struct Ft4Sampler {
    /// Index of the blade body.
    pub blade: u16,
    /// Unit axis of the vessel (the blade's rotation axis), pointing up.
    pub axis: Vec3,
    /// Sampling interval, s.
    pub interval: f64,
    /// Time of the next sample, s.
    pub next: f64,
    /// Samples.
    pub samples: Vec<Ft4Sample>,
    /// The blade's programme (a single helix is a one-segment programme), for the labels.
    pub programme: Option<Ft4Programme>,
    /// One label per sample.
    pub labels: Vec<SegmentLabel>,
    /// The work the blade has done on the particles since the main run started, summed
    /// every step from its load and velocity (`−F·v` axial, `−T·ω` rotational), J.
    pub work: IntervalEnergy,
    /// [`Ft4Sampler::work`] at each sample.
    pub work_at_sample: Vec<IntervalEnergy>,
}

/// The label of a sample at time `t`: from the programme, or segment 0 of cycle 1 (a
/// downward test) without one.
pub fn sample_label(programme: Option<&Ft4Programme>, t: f64) -> SegmentLabel {
    programme
        .and_then(|p| p.label_at(t))
        .unwrap_or(SegmentLabel {
            segment: 0,
            kind: SegmentKind::TestDown,
            cycle: 1,
        })
}

/// One sample from the blade's pose, velocity and load (the load of the step just taken,
/// evaluated at `time`).
pub fn blade_sample(
    time: f64,
    axis: Vec3,
    pose: &Pose,
    v: &BodyVelocity,
    load: &BodyLoad,
) -> Ft4Sample {
    let spin = v.angular.dot(axis);
    // resisting the rotation = opposite to the spin's sense
    let sense = if spin < 0.0 { -1.0 } else { 1.0 };
    Ft4Sample {
        time,
        height: pose.translation.dot(axis),
        axial_force: load.force.dot(axis),
        force: load.force,
        torque: -sense * load.torque.dot(axis),
        omega: spin.abs(),
    }
}

/// The work the blade does on the particles in one step of length `dt` under `load` at
/// velocity `v` (J): `−F·v dt` (the translation) and `−T·ω dt` (the rotation, torque
/// about the velocity origin), the rectangle rule on the step's power.
pub fn step_work(v: &BodyVelocity, load: &BodyLoad, dt: f64) -> IntervalEnergy {
    IntervalEnergy {
        axial: -load.force.dot(v.linear) * dt,
        rotational: -load.torque.dot(v.angular) * dt,
    }
}

/// Adds the blade's work of the step to the running total and records a blade sample
/// (with the total) when the interval is due.
pub fn sample_ft4_blade(
    time: Res<SimTime>,
    physics: Res<PhysicsSettings>,
    mut sampler: ResMut<Ft4Sampler>,
    q: Query<(&WallBody, &Pose, &BodyVelocity, &BodyLoad)>,
) {
    // the load of this step was computed at the force time of the step just taken
    let t = force_time(
        &SimTime {
            t: time.t - time.dt,
            ..*time
        },
        &physics,
    );
    let blade = q.iter().find(|(w, ..)| w.index == sampler.blade);
    if let Some((_, _, v, load)) = blade {
        let step = step_work(v, load, time.dt);
        sampler.work.axial += step.axial;
        sampler.work.rotational += step.rotational;
    }
    if sampler.interval <= 0.0 || t + 0.5 * time.dt < sampler.next {
        return;
    }
    let axis = sampler.axis;
    if let Some((_, pose, v, load)) = blade {
        let s = blade_sample(t, axis, pose, v, load);
        let label = sample_label(sampler.programme.as_ref(), t);
        let work = sampler.work;
        sampler.samples.push(s);
        sampler.labels.push(label);
        sampler.work_at_sample.push(work);
    }
    while sampler.next <= t + 0.5 * time.dt {
        sampler.next += sampler.interval;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A blade going down at 8.7 mm/s and turning +z at 8.5 rad/s, and a powder that
    /// pushes it up with 2 N (and 0.1 N sideways) and brakes it with 3 mN·m.
    fn descending_blade_and_resisting_load() -> (BodyVelocity, BodyLoad) {
        let v = BodyVelocity {
            linear: Vec3::new(0.0, 0.0, -0.0087),
            angular: Vec3::new(0.0, 0.0, 8.5),
            origin: Vec3::ZERO,
        };
        let load = BodyLoad {
            force: Vec3::new(0.1, 0.0, 2.0),
            torque: Vec3::new(0.0, 0.0, -0.003),
            power: 0.0,
        };
        (v, load)
    }

    #[test]
    fn step_work_is_positive_when_the_powder_resists_and_splits_by_origin() {
        let (v, load) = descending_blade_and_resisting_load();
        let w = step_work(&v, &load, 1e-6);
        assert!((w.axial - 2.0 * 0.0087 * 1e-6).abs() < 1e-18, "{w:?}");
        assert!((w.rotational - 0.003 * 8.5 * 1e-6).abs() < 1e-18, "{w:?}");
        // a powder that pushes the blade along gets work back: negative
        let along = BodyLoad {
            force: -load.force,
            torque: -load.torque,
            power: 0.0,
        };
        assert!(step_work(&v, &along, 1e-6).total() < 0.0);
    }

    #[test]
    fn resisting_signs() {
        // blade going down, turning +z; the powder pushes up and brakes the rotation
        let pose = Pose {
            translation: Vec3::new(0.0, 0.0, 0.03),
            ..Default::default()
        };
        let (v, load) = descending_blade_and_resisting_load();
        let s = blade_sample(1.0, Vec3::Z, &pose, &v, &load);
        assert_eq!(
            (s.height, s.axial_force, s.torque, s.omega),
            (0.03, 2.0, 0.003, 8.5)
        );
        // upward test: the spin reverses, and so does the braking torque
        let v_up = BodyVelocity {
            angular: Vec3::new(0.0, 0.0, -8.5),
            ..v
        };
        let load_up = BodyLoad {
            torque: Vec3::new(0.0, 0.0, 0.003),
            ..load
        };
        assert_eq!(
            blade_sample(1.0, Vec3::Z, &pose, &v_up, &load_up).torque,
            0.003
        );
    }
}
