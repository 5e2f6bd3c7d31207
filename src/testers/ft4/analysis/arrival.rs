//! The bed the blade meets: its surface, packing and residual motion
//! ([`powdersim_systems::bed::measure`]) at the last FT4 sample before the blade first touches
//! particles (a non-zero load), so that the particles the blade strikes do not count as
//! the bed's own motion. The bed is measured at each sample until then.

use super::energy::Ft4Sample;
use super::sampler::Ft4Sampler;
use bevy_ecs::prelude::*;
use powdersim_systems::bed::{measure, BedState};
use powdersim_systems::components::{Position, Radius, Velocity};

/// The bed when the blade arrived.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Arrival {
    /// Time of the sample, s.
    pub time: f64,
    /// Blade height at the sample, m.
    pub blade_height: f64,
    /// The bed then.
    pub bed: BedState,
}

/// Where the bed is measured and what was found.
#[derive(Resource, Clone, Debug, Default)]
pub struct BladeArrival {
    /// Vessel cross-section, m².
    pub area: f64,
    /// Height of the vessel floor, m.
    pub floor: f64,
    /// Samples of the sampler already looked at.
    pub seen: usize,
    /// The bed at the latest sample with the blade clear of the particles.
    pub before: Option<Arrival>,
    /// The bed when the blade arrived: at the last sample before the first one with the
    /// blade touching particles (at that one if the blade touched from the start).
    pub arrival: Option<Arrival>,
}

impl BladeArrival {
    /// Forgets what was seen (the sampler's series starts again).
    pub fn reset(&mut self) {
        self.seen = 0;
        self.before = None;
        self.arrival = None;
    }
}

/// Whether the blade touches particles in a sample: any load on it at all.
pub fn touches(s: &Ft4Sample) -> bool {
    s.force.length_squared() > 0.0 || s.torque != 0.0
}

/// Measures the bed at each new sample until the blade touches particles, and keeps
/// the last measurement before that as the arrival.
pub fn record_blade_arrival(
    sampler: Res<Ft4Sampler>,
    mut arrival: ResMut<BladeArrival>,
    q: Query<(&Position, &Radius, &Velocity)>,
) {
    let n = sampler.samples.len();
    let fresh = arrival.seen.min(n)..n;
    arrival.seen = n;
    if arrival.arrival.is_some() || fresh.is_empty() {
        return;
    }
    let touched = sampler.samples[fresh.clone()].iter().any(touches);
    if touched && arrival.before.is_some() {
        arrival.arrival = arrival.before;
        return;
    }
    let s = sampler.samples[fresh.end - 1];
    let mut particles: Vec<_> = q.iter().map(|(x, r, v)| (x.0, r.0, v.0)).collect();
    // a fixed order for the sums, whatever the entities' order (a run continued from a
    // restart file spawns them anew)
    particles.sort_by(|a, b| {
        (a.0.x.total_cmp(&b.0.x))
            .then(a.0.y.total_cmp(&b.0.y))
            .then(a.0.z.total_cmp(&b.0.z))
    });
    let now = measure(&particles, arrival.area, arrival.floor).map(|bed| Arrival {
        time: s.time,
        blade_height: s.height,
        bed,
    });
    if touched {
        arrival.arrival = now;
    } else {
        arrival.before = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use powdersim_systems::Vec3;

    #[test]
    fn a_sample_touches_when_any_load_is_on_the_blade() {
        let mut s = Ft4Sample {
            time: 0.0,
            height: 0.05,
            axial_force: 0.0,
            force: Vec3::ZERO,
            torque: 0.0,
            omega: 8.5,
        };
        assert!(!touches(&s));
        s.force = Vec3::new(1e-9, 0.0, 0.0);
        assert!(touches(&s));
        s.force = Vec3::ZERO;
        s.torque = -1e-9;
        assert!(touches(&s));
    }
}
