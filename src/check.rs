//! `powdersim check`: validate a scenario without running it and report the numbers that
//! decide whether its time step is safe.

use crate::scenario::{self, LoadedScenario, ParticleSource};
use serde::Serialize;

/// dt/t_col above which `check` warns.
pub const WARN_DT_OVER_TCOL: f64 = 0.1;
/// dt/t_col above which `check` fails (fewer than 4 steps per collision).
pub const MAX_DT_OVER_TCOL: f64 = 0.25;

/// Largest ω_t·dt (stiffest tangential–rotational contact mode times the step) that
/// closed contacts stand under gfx: a spun cohesive chain locks into rigid rotation at
/// 0.52 and is driven unstable at 0.78 (tests/rolling_cohesion.rs); a resting bed comes
/// to rest at 0.53 and keeps moving at 0.66 and 0.88 (tests/stability_rest.rs).
pub const MAX_COHESIVE_TANGENTIAL_STEP_GFX: f64 = 0.55;
/// As [`MAX_COHESIVE_TANGENTIAL_STEP_GFX`] under Verlet, which is stable at 0.26 and not
/// at 0.52 (a resting bed keeps moving at 0.44 and blows up at 0.88).
pub const MAX_COHESIVE_TANGENTIAL_STEP_VERLET: f64 = 0.3;

/// Largest distance a body point may move per step, as a fraction of the smallest
/// particle radius, before `check` warns: 2 % of the radius is the 1 %-of-diameter
/// overlap that a contact is usually allowed, made in a single step.
pub const MAX_BODY_STEP_OVER_RMIN: f64 = 0.02;

/// Smallest particle radius the scenario creates (fill or list), m.
fn smallest_radius(loaded: &LoadedScenario) -> Option<f64> {
    match &loaded.scenario.particles {
        ParticleSource::Fill(f) => Some(f.radius.min()),
        ParticleSource::List(l) => l.iter().map(|p| p.radius).reduce(f64::min),
        ParticleSource::Restart(p) => crate::app::read_restart(&loaded.resolve(p))
            .ok()
            .and_then(|r| r.particles.iter().map(|q| q.r).reduce(f64::min)),
    }
}

/// Upper bound of how far a point of wall `w` moves in one step of `dt` (None for a
/// fixed body).
fn body_step_displacement(
    loaded: &LoadedScenario,
    i: usize,
    w: &crate::scenario::WallSpec,
    dt: f64,
) -> Result<Option<f64>, String> {
    use powdersim_systems::walls::kinematics::{ft4_axial_speed, helix_angular_speed, Motion};
    use powdersim_systems::Vec3;
    let segments: Vec<(Vec3, Vec3)> = match &w.motion {
        Motion::Fixed => return Ok(None),
        Motion::Constant { linear, angular } => vec![(*linear, *angular)],
        Motion::Phases(p) => p.iter().map(|p| (p.linear, p.angular)).collect(),
        Motion::Ft4Helix {
            tip_speed,
            helix_angle,
            blade_radius,
            axis,
            ..
        } => vec![(
            *axis * ft4_axial_speed(*tip_speed, *helix_angle),
            *axis * helix_angular_speed(*tip_speed, *blade_radius),
        )],
        Motion::Ft4Programme(p) => p.velocities(),
    };
    let geometry = crate::app::wall_geometry(loaded, i, w).map_err(|e| e.to_string())?;
    let vertices: Vec<Vec3> = match &geometry {
        powdersim_systems::walls::WallGeometry::Mesh(m) => m.trimesh().vertices().to_vec(),
        powdersim_systems::walls::WallGeometry::Analytic(_) => Vec::new(),
    };
    let rot =
        powdersim_systems::Quat::from_axis_angle(w.pose.axis.normalize_or(Vec3::Z), w.pose.angle);
    let speed = segments
        .iter()
        .map(|(lin, ang)| {
            let a = ang.normalize_or_zero();
            let reach = vertices
                .iter()
                .map(|p| {
                    let q = rot * *p;
                    (q - q.dot(a) * a).length()
                })
                .fold(0.0, f64::max);
            lin.length() + ang.length() * reach
        })
        .fold(0.0, f64::max);
    Ok(Some(speed * dt))
}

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
    let (particles, kinds) = match &s.particles {
        ParticleSource::Fill(f) => (f.count, scenario::particle_kinds(s).unwrap_or_default()),
        ParticleSource::List(l) => (l.len(), scenario::particle_kinds(s).unwrap_or_default()),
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
                (r.particles.len(), kinds)
            }
            Err(e) => {
                errors.push(e.to_string());
                (0, Vec::new())
            }
        },
    };
    let t_col = scenario::shortest_collision_time_for(s, &kinds);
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
    // Contacts that stay closed (cohesive ones, and those of any bed resting under
    // gravity) must resolve their stiffest tangential mode, not only the collision.
    if (s.physics.cohesion || s.physics.gravity.is_some()) && dt > 0.0 {
        if let Some(w_dt) = scenario::largest_tangential_step(s, &kinds, dt) {
            let limit = match s.physics.integrator {
                powdersim_systems::resources::Integrator::Gfx => MAX_COHESIVE_TANGENTIAL_STEP_GFX,
                powdersim_systems::resources::Integrator::Verlet => {
                    MAX_COHESIVE_TANGENTIAL_STEP_VERLET
                }
            };
            let mode = if s.physics.spin {
                "tangential–rotational"
            } else {
                "tangential"
            };
            if w_dt > limit && s.physics.cohesion {
                warnings.push(format!(
                    "time.dt: cohesion keeps contacts closed, and their {mode} mode is resolved at ω_t·dt = \
                     {w_dt:.2}, above {limit} for this integrator: a cohesive bed then gains energy and never settles \
                     (spins pumped to tens of rad/s); use dt ≤ {:.2e} s",
                    dt * limit / w_dt
                ));
            } else if w_dt > limit {
                warnings.push(format!(
                    "time.dt: the contacts of a bed at rest stay closed, and their {mode} mode is resolved at \
                     ω_t·dt = {w_dt:.2}, above {limit} for this integrator: a resting bed then never comes to rest \
                     (speeds of 1e-4 to 1e-2 m/s persist and it slowly compacts; tests/stability_rest.rs) and an \
                     FT4 BFE is far from its converged value (README, \"Speed against error\"); use dt ≤ {:.2e} s{}",
                    dt * limit / w_dt,
                    if s.physics.spin { " or switch spin off" } else { "" }
                ));
            }
        }
    }
    if let Some(rmin) = smallest_radius(loaded) {
        for (i, w) in s.walls.iter().enumerate() {
            match body_step_displacement(loaded, i, w, dt) {
                Ok(Some(step)) if step > MAX_BODY_STEP_OVER_RMIN * rmin => warnings.push(format!(
                    "walls[{i}] ({}): a point of the body moves up to {step:.3e} m per step, {:.1} % of the smallest \
                     radius ({rmin:.3e} m; above {:.0} % the body can push into or through particles within one \
                     step): reduce dt or the body speed",
                    w.name,
                    100.0 * step / rmin,
                    100.0 * MAX_BODY_STEP_OVER_RMIN
                )),
                Err(e) => errors.push(e),
                _ => {}
            }
        }
    }
    if s.time.duration > 0.0 && dt > 0.0 {
        let steps = s.time.duration / dt;
        if steps > 1e9 {
            warnings.push(format!("time: {steps:.3e} steps is a very long run"));
        }
    }
    for w in &s.walls {
        if let Some(p) = crate::ft4_report::blade_programme(&w.motion) {
            let end = p.duration();
            if s.time.duration < end {
                warnings.push(format!(
                    "time.duration: the run ends at {} s, before the blade {:?} ends its traverses at {end:.4} s: \
                     the rest of its programme is not run (set time.duration ≥ {end:.4})",
                    s.time.duration, w.name
                ));
            }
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
