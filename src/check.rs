//! `powdersim check`: validate a scenario without running it and report the numbers that
//! decide whether its time step is safe.

use crate::scenario::{self, LoadedScenario, ParticleSource};
use serde::Serialize;

/// dt/t_col above which `check` warns.
pub const WARN_DT_OVER_TCOL: f64 = 0.1;
/// dt/t_col above which `check` fails (fewer than 4 steps per collision).
pub const MAX_DT_OVER_TCOL: f64 = 0.25;

/// What `check` found.
#[derive(Clone, Debug, Serialize)]
pub struct CheckReport {
    /// Scenario name.
    pub scenario: String,
    /// Shortest collision time, s.
    pub t_col: Option<f64>,
    /// Time step, s.
    pub dt: f64,
    /// dt / t_col.
    pub dt_over_t_col: Option<f64>,
    /// Number of particles (requested or in the restart file).
    pub particles: usize,
    /// Rough memory estimate, bytes.
    pub estimated_memory_bytes: u64,
    /// Warnings.
    pub warnings: Vec<String>,
    /// Errors (non-empty = check fails).
    pub errors: Vec<String>,
}

/// Checks a loaded scenario.
pub fn check(loaded: &LoadedScenario) -> CheckReport {
    let s = &loaded.scenario;
    let mut warnings = Vec::new();
    let mut errors = Vec::new();
    let (particles, t_col) = match &s.particles {
        ParticleSource::Fill(f) => (f.count, scenario::shortest_collision_time(s)),
        ParticleSource::List(l) => (l.len(), scenario::shortest_collision_time(s)),
        ParticleSource::Restart(p) => match crate::app::read_restart(&loaded.resolve(p)) {
            Ok(r) => {
                let mut kinds: Vec<(String, f64)> = Vec::new();
                for q in &r.particles {
                    match kinds.iter_mut().find(|(m, _)| *m == q.material) {
                        Some(k) => k.1 = k.1.min(q.r),
                        None => kinds.push((q.material.clone(), q.r)),
                    }
                }
                for (m, _) in &kinds {
                    if !s.materials.contains_key(m) {
                        errors.push(format!("the restart file uses material {m:?}, which the scenario does not define"));
                    }
                }
                kinds.retain(|(m, _)| s.materials.contains_key(m));
                (
                    r.particles.len(),
                    scenario::shortest_collision_time_for(s, &kinds),
                )
            }
            Err(e) => {
                errors.push(e.to_string());
                (0, None)
            }
        },
    };
    let dt = match scenario::time_step(s, t_col) {
        Ok(dt) => dt,
        Err(e) => {
            errors.push(e.to_string());
            0.0
        }
    };
    let ratio = t_col.map(|t| dt / t);
    if let Some(r) = ratio {
        if r > MAX_DT_OVER_TCOL {
            errors.push(format!(
                "time.dt: dt/t_col = {r:.3} is above {MAX_DT_OVER_TCOL}: fewer than {:.0} steps resolve the shortest \
                 collision, the contact integration is unstable or badly wrong; use dt ≤ {:.3e} s (CollisionFraction(20) or finer)",
                1.0 / MAX_DT_OVER_TCOL,
                t_col.unwrap_or(0.0) * MAX_DT_OVER_TCOL
            ));
        } else if r > WARN_DT_OVER_TCOL {
            warnings.push(format!(
                "time.dt: dt/t_col = {r:.3} (only {:.1} steps per collision): restitution and overlaps carry a time-step \
                 error of several per cent; dt ≤ t_col/20 is the usual choice",
                1.0 / r
            ));
        }
    }
    if s.time.duration > 0.0 && dt > 0.0 {
        let steps = s.time.duration / dt;
        if steps > 1e9 {
            warnings.push(format!("time: {steps:.3e} steps is a very long run"));
        }
    }
    CheckReport {
        scenario: s.name.clone(),
        t_col,
        dt,
        dt_over_t_col: ratio,
        particles,
        estimated_memory_bytes: (particles as u64) * 1500 + (16 << 20),
        warnings,
        errors,
    }
}
