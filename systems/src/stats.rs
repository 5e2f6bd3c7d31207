//! Logged quantities (the GFX log file): particle count, overlaps, mean speeds, kinetic
//! energy, the bed surface, sampled at a cadence into a series the run driver writes out.

use crate::components::{AngularVelocity, Mass, Position, Radius, Velocity};
use crate::neighbour::system::ContactLists;
use crate::resources::SimTime;
use crate::store::ParticleStore;
use bevy_ecs::prelude::*;
use serde::Serialize;

/// One row of log.csv.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LogRow {
    /// Time, s.
    pub time: f64,
    /// Particles in the domain.
    pub particles: usize,
    /// Particles that have left the domain so far.
    pub particles_lost: u64,
    /// Contacts (touching pairs and wall contacts).
    pub contacts: usize,
    /// Mean overlap / (Ri + Rj) over touching pairs.
    pub mean_overlap_ratio: f64,
    /// Largest overlap / (Ri + Rj) over touching pairs.
    pub max_overlap_ratio: f64,
    /// Mean |v|, m/s.
    pub mean_speed: f64,
    /// Mean |ω|, rad/s.
    pub mean_spin: f64,
    /// Total kinetic energy (translation + rotation), J.
    pub kinetic_energy: f64,
    /// Bed surface ([`crate::bed::bed_surface`]), m; NaN without particles.
    pub bed_surface: f64,
}

/// Sampling cadence and collected rows of the log.
#[derive(Resource, Clone, Debug, Default)]
pub struct LogSeries {
    /// Interval between rows, s (0 = never).
    pub interval: f64,
    /// Time of the next row, s.
    pub next: f64,
    /// Rows not yet written by the driver.
    pub rows: Vec<LogRow>,
    /// Time of the latest row taken, s (rows may already have been written out).
    pub last_row_time: Option<f64>,
}

/// The particle components a log row reads.
pub type LogItems = (
    &'static Mass,
    &'static Radius,
    &'static Velocity,
    &'static AngularVelocity,
    &'static Position,
);

/// Kinetic energy of a sphere: ½ m v² + ½ I ω².
pub fn kinetic_energy(m: &Mass, r: f64, v: crate::Vec3, w: crate::Vec3) -> f64 {
    0.5 * m.mass * v.length_squared() + 0.5 * 0.4 * m.mass * r * r * w.length_squared()
}

/// Mean and largest overlap ratio over touching pairs, and the number of contacts.
pub fn overlap_stats(store: &ParticleStore, lists: &ContactLists) -> (usize, f64, f64) {
    let (mut n, mut sum, mut max) = (0usize, 0.0, 0.0f64);
    let p = &lists.pairs;
    for i in 0..p.rows().min(store.len()) {
        for k in p.row(i) {
            if p.touching[k] {
                let j = p.partner[k] as usize;
                let (ri, rj) = (store.radius[i], store.radius[j]);
                // over the smaller diameter, like the contact pass and the guards
                let ov = (ri + rj - (store.pos[j] - store.pos[i]).length()) / (2.0 * ri.min(rj));
                n += 1;
                sum += ov;
                max = max.max(ov);
            }
        }
    }
    let wall_contacts: usize = lists.walls.history.iter().map(|h| h.count as usize).sum();
    (
        n + wall_contacts,
        if n > 0 { sum / n as f64 } else { 0.0 },
        max,
    )
}

/// Computes one log row from the current state.
pub fn log_row(
    time: f64,
    store: &ParticleStore,
    lists: &ContactLists,
    q: &Query<LogItems>,
) -> LogRow {
    let (contacts, mean_ov, max_ov) = overlap_stats(store, lists);
    let (mut n, mut sv, mut sw, mut ke) = (0usize, 0.0, 0.0, 0.0);
    let mut spheres = Vec::new();
    for (m, r, v, w, x) in q {
        spheres.push((x.0, r.0));
        n += 1;
        sv += v.0.length();
        sw += w.0.length();
        ke += kinetic_energy(m, r.0, v.0, w.0);
    }
    let nf = n.max(1) as f64;
    LogRow {
        time,
        particles: n,
        particles_lost: 0,
        contacts,
        mean_overlap_ratio: mean_ov,
        max_overlap_ratio: max_ov,
        mean_speed: sv / nf,
        mean_spin: sw / nf,
        kinetic_energy: ke,
        bed_surface: crate::bed::bed_surface(&spheres).unwrap_or(f64::NAN),
    }
}

/// Appends a log row when the cadence is due.
pub fn sample_log(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    lists: Res<ContactLists>,
    q: Query<LogItems>,
    mut log: ResMut<LogSeries>,
    counters: Res<crate::resources::Counters>,
) {
    if log.interval <= 0.0 || time.t + 0.5 * time.dt < log.next {
        return;
    }
    push_row(
        &mut log,
        time.t,
        &store,
        &lists,
        &q,
        counters.particles_lost,
    );
    log.next += log.interval;
    while log.next <= time.t {
        log.next += log.interval;
    }
}

/// Appends a row for the current state unless the last row already has this time: the
/// run driver calls it at the end of a run, so log.csv always ends with the final state
/// (its particle and lost counts equal summary.json's).
pub fn log_final_row(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    lists: Res<ContactLists>,
    q: Query<LogItems>,
    mut log: ResMut<LogSeries>,
    counters: Res<crate::resources::Counters>,
) {
    if log.interval <= 0.0 || log.last_row_time == Some(time.t) {
        return;
    }
    push_row(
        &mut log,
        time.t,
        &store,
        &lists,
        &q,
        counters.particles_lost,
    );
}

/// Appends the row of the current state (with the lost count) and notes its time.
fn push_row(
    log: &mut LogSeries,
    time: f64,
    store: &ParticleStore,
    lists: &ContactLists,
    q: &Query<LogItems>,
    particles_lost: u64,
) {
    let mut row = log_row(time, store, lists, q);
    row.particles_lost = particles_lost;
    log.rows.push(row);
    log.last_row_time = Some(time);
}
