//! The collision probe's summary.json fields: the measured restitution and contact time
//! and the analytic ones of the LSD law (thesis eq. 1.14–1.16) for the same pair.

use super::probe::CollisionProbe;
use bevy_ecs::prelude::*;
use powdersim_systems::components::{Mass, MaterialId, Particle};
use powdersim_systems::contact::lsd::collision_time;
use powdersim_systems::material::PairTable;
use serde::Serialize;

/// The probe's figures (SI), flattened into summary.json. The measured fields are None
/// when the contact did not begin and end within the run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CollisionReport {
    /// Measured restitution −vn_after / vn_before.
    pub restitution: Option<f64>,
    /// Measured contact duration, s.
    pub contact_time_s: Option<f64>,
    /// Time of first touch, s.
    pub contact_start_s: Option<f64>,
    /// Normal relative velocity before the contact, m/s.
    pub vn_before_m_per_s: Option<f64>,
    /// Normal relative velocity after the contact, m/s.
    pub vn_after_m_per_s: Option<f64>,
    /// The pair's restitution coefficient (the LSD damping is set from it, eq. 1.15).
    pub restitution_analytic: Option<f64>,
    /// Analytic contact duration π / sqrt(kn/m* − (Cn/2m*)²) (eq. 1.16), s.
    pub contact_time_analytic_s: Option<f64>,
}

/// The report of the world's collision probe, if it has one.
pub fn collision_report(world: &mut World) -> Option<CollisionReport> {
    let probe = world.get_resource::<CollisionProbe>()?.clone();
    let table = world.get_resource::<PairTable>()?.clone();
    let mut q = world.query::<(&Particle, &Mass, &MaterialId)>();
    let mut of = |id: u64| {
        q.iter(world)
            .find(|(p, ..)| p.id == id)
            .map(|(_, m, k)| (m.mass, k.0))
    };
    let analytic = match (of(probe.a), of(probe.b)) {
        (Some((ma, ka)), Some((mb, kb))) => {
            let p = table.get(ka, kb);
            Some((
                p.restitution,
                collision_time(p.restitution, ma * mb / (ma + mb), p.kn),
            ))
        }
        _ => None,
    };
    if probe.began_in_contact {
        eprintln!(
            "warning: tester.Collision: particles {} and {} overlap at the start; no collision measured (start them apart)",
            probe.a, probe.b
        );
    }
    let r = probe.result();
    Some(CollisionReport {
        restitution: r.map(|r| r.restitution),
        contact_time_s: r.map(|r| r.contact_time),
        contact_start_s: r.map(|r| r.start),
        vn_before_m_per_s: r.map(|r| r.vn_before),
        vn_after_m_per_s: r.map(|r| r.vn_after),
        restitution_analytic: analytic.map(|a| a.0),
        contact_time_analytic_s: analytic.map(|a| a.1),
    })
}
