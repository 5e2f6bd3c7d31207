//! The binary-collision probe (issue 7): for two particles meeting head-on, the contact's
//! start and end (the gap crossing zero, interpolated linearly between steps) and the
//! normal relative velocity before and after, giving the restitution and the contact
//! time to compare with the analytic LSD collision (thesis eq. 1.14–1.16).

use bevy_ecs::prelude::*;
use powdersim_systems::components::{Particle, Position, Radius, Velocity};
use powdersim_systems::resources::SimTime;
use powdersim_systems::Vec3;

/// What the probe measured (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionResult {
    /// −vn_after / vn_before.
    pub restitution: f64,
    /// Contact end − start, s.
    pub contact_time: f64,
    /// Time of first touch, s.
    pub start: f64,
    /// Time of separation, s.
    pub end: f64,
    /// Normal relative velocity at the last sample before touch, m/s (negative: approaching).
    pub vn_before: f64,
    /// Normal relative velocity at the first sample after separation, m/s.
    pub vn_after: f64,
}

/// Watches the first contact of particles `a` and `b`.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct CollisionProbe {
    /// Id of the first particle.
    pub a: u64,
    /// Id of the second particle.
    pub b: u64,
    /// The previous sample (time, gap, normal relative velocity).
    pub prev: Option<(f64, f64, f64)>,
    /// Interpolated time of first touch and the approach velocity before it.
    pub start: Option<(f64, f64)>,
    /// Interpolated time of separation and the velocity after it.
    pub end: Option<(f64, f64)>,
    /// The particles already overlapped at the first sample (the probe cannot measure).
    pub began_in_contact: bool,
}

fn crossing(t0: f64, g0: f64, t1: f64, g1: f64) -> f64 {
    if g0 == g1 {
        t1
    } else {
        t0 + (t1 - t0) * g0 / (g0 - g1)
    }
}

impl CollisionProbe {
    /// A probe for the particles with ids `a` and `b`.
    pub fn new(a: u64, b: u64) -> Self {
        CollisionProbe {
            a,
            b,
            ..Default::default()
        }
    }

    /// Takes one sample: time `t`, surface gap (negative in contact) and normal relative
    /// velocity `vn` (negative approaching). Only the first contact is recorded.
    pub fn observe(&mut self, t: f64, gap: f64, vn: f64) {
        match (self.prev, self.start, self.end) {
            (None, _, _) if gap < 0.0 => self.began_in_contact = true,
            (Some((t0, g0, v0)), None, _) if gap < 0.0 && g0 >= 0.0 && !self.began_in_contact => {
                self.start = Some((crossing(t0, g0, t, gap), v0));
            }
            (Some((t0, g0, _)), Some(_), None) if gap >= 0.0 => {
                self.end = Some((crossing(t0, g0, t, gap), vn));
            }
            _ => {}
        }
        self.prev = Some((t, gap, vn));
    }

    /// The measurement, once the contact has begun and ended.
    pub fn result(&self) -> Option<CollisionResult> {
        let ((start, vn_before), (end, vn_after)) = (self.start?, self.end?);
        Some(CollisionResult {
            restitution: if vn_before != 0.0 {
                -vn_after / vn_before
            } else {
                f64::NAN
            },
            contact_time: end - start,
            start,
            end,
            vn_before,
            vn_after,
        })
    }
}

/// Gap and normal relative velocity of two spheres (normal from b to a).
pub fn gap_and_normal_velocity(
    xa: Vec3,
    va: Vec3,
    ra: f64,
    xb: Vec3,
    vb: Vec3,
    rb: f64,
) -> (f64, f64) {
    let d = xa - xb;
    let dist = d.length();
    let n = if dist > 0.0 { d / dist } else { Vec3::Z };
    (dist - ra - rb, (va - vb).dot(n))
}

/// Samples the probe's two particles after each step (positions and velocities at `t`).
pub fn sample_collision(
    time: Res<SimTime>,
    mut probe: ResMut<CollisionProbe>,
    q: Query<(&Particle, &Position, &Velocity, &Radius)>,
) {
    let (mut a, mut b) = (None, None);
    for (p, x, v, r) in &q {
        if p.id == probe.a {
            a = Some((x.0, v.0, r.0));
        } else if p.id == probe.b {
            b = Some((x.0, v.0, r.0));
        }
    }
    if let (Some((xa, va, ra)), Some((xb, vb, rb))) = (a, b) {
        let (gap, vn) = gap_and_normal_velocity(xa, va, ra, xb, vb, rb);
        probe.observe(time.t, gap, vn);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolated_contact_and_restitution() {
        let mut p = CollisionProbe::new(0, 1);
        // approach at −1 m/s, touch at t = 1.5, separate at t = 3.25 at +0.5 m/s
        p.observe(1.0, 0.5, -1.0);
        assert_eq!(p.result(), None);
        p.observe(2.0, -0.5, -0.2);
        p.observe(3.0, -0.25, 0.4);
        p.observe(4.0, 0.75, 0.5);
        p.observe(5.0, -0.5, -1.0); // a second contact is ignored
        let r = p.result().unwrap();
        assert_eq!((r.start, r.end), (1.5, 3.25));
        assert!((r.contact_time - 1.75).abs() < 1e-12);
        assert!((r.restitution - 0.5).abs() < 1e-12);
    }

    #[test]
    fn starting_in_contact_measures_nothing() {
        let mut p = CollisionProbe::new(0, 1);
        p.observe(0.0, -0.1, 1.0);
        p.observe(1.0, 0.1, 1.0);
        p.observe(2.0, -0.1, -1.0);
        p.observe(3.0, 0.1, 1.0);
        assert!(p.began_in_contact);
        assert_eq!(p.result(), None);
    }

    #[test]
    fn gap_and_velocity_of_head_on_spheres() {
        let (g, vn) = gap_and_normal_velocity(
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::new(0.0, 0.0, -1.0),
            1.0,
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, 1.0),
            1.5,
        );
        assert_eq!((g, vn), (0.5, -2.0));
    }
}
