//! How far each integrator can step a contact mode: the one-degree-of-freedom step of
//! each mode as the engine takes it, its amplification (spectral radius per step), and
//! the largest ω·dt at which it does not grow — with the limits measured on the engine
//! (tests/stability_limits.rs) recorded beside them.
//!
//! In units where the mode's ω = 1 and its damping ratio is ζ, one step of q = ω·dt is:
//! - a **position spring** (normal and cohesive modes, force from the integrated
//!   overlap): gfx `a = −x − 2ζv`, `x += q v + q²/2 a`, `v += q a`; Verlet drifts with the
//!   last step's force, evaluates the force at the predicted `v + q a` and kicks by half
//!   the change of force;
//! - a **rate spring** (the tangential spring, `δ += vt dt`): gfx `δ += q u`,
//!   `u += q (−δ − 2ζu)`; Verlet advances δ with the predicted slip `u + q a` and kicks
//!   as above;
//! - the **rolling spring** (EPSD, `Mk −= kr ωr dt`): as the gfx rate spring under both
//!   integrators, since Verlet applies the rolling couple once per step.
//!
//! Closed-form checks of the model: gfx position spring stable iff `q < 4ζ` and
//! `q ζ < 1` (undamped: never); gfx rate spring `q < 2(√(1+ζ²) − ζ)`; Verlet position
//! spring undamped `q < 2`; Verlet rate spring undamped `q < √2`.

use powdersim_systems::resources::Integrator;
use serde::Serialize;

/// How a mode's spring is integrated (which one-degree-of-freedom step models it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SpringKind {
    /// Force from the integrated overlap (normal, cohesive).
    Position,
    /// Spring accumulated from the slip rate the force stage sees (tangential).
    Rate,
    /// Rolling spring accumulated from the relative spin, its couple applied once.
    Rolling,
}

/// ω·dt below which `stability_limit` calls a mode unresolvable at any step.
pub const NO_STABLE_STEP: f64 = 1e-3;

// The limits below were measured on the engine by
// `cargo test --release -p powdersim --test stability_limits -- --ignored --nocapture`
// (`measure_limits`): a 1 mm sphere resting on a plane under gravity, one mode kicked,
// ω·dt bisected to where its amplitude grows fourfold over 20 000 steps. Each agrees
// with `stability_limit` to 0.1 %; `every_mode_is_bounded_below_its_limit_and_grows_above_it`
// fails if the engine's limit moves by 10 %.

/// gfx on the normal (and cohesive normal) spring: stable for ω·dt < 4ζ (ζ ≤ ½);
/// measured 1.432 at ε 0.3 (ζ 0.358), 0.365 at ε 0.75 (ζ 0.091), 1.976 on a cohesive
/// contact of ζ 0.506 (where ω·dt ζ < 1 binds), and no stable step at ε = 1.
pub const MEASURED_GFX_NORMAL_OVER_ZETA: f64 = 4.0;
/// Verlet on the undamped normal spring: measured 2.000 (1.028 at ε 0.3; the dashpot,
/// evaluated at the predicted velocity, lowers Verlet's limit, unlike gfx's).
pub const MEASURED_VERLET_NORMAL_UNDAMPED: f64 = 2.0;
/// gfx on the undamped tangential(–rotational) spring, with and without spin: measured
/// 2.000 (1.068 with Ct = Cn at ε 0.3, ζ_t 0.669).
pub const MEASURED_GFX_TANGENTIAL_UNDAMPED: f64 = 2.0;
/// Verlet on the undamped tangential(–rotational) spring: measured 1.414 = √2, with
/// and without spin (0.609 with Ct = Cn at ε 0.3): the spring is advanced with the
/// predicted slip, which doubles the step's curvature term.
pub const MEASURED_VERLET_TANGENTIAL_UNDAMPED: f64 = std::f64::consts::SQRT_2;
/// The undamped EPSD rolling spring (free-spin mode of a frictionless sphere, ω_r² =
/// kr/I): measured 2.000 under gfx and Verlet (1.171 for both at ηr 0.3, ζ 0.561).
pub const MEASURED_ROLLING_UNDAMPED: f64 = 2.0;

/// Largest ω·dt at which a resting bed stays at rest, as a fraction of the single
/// contact's limit: the 60-sphere bed of tests/stability_rest.rs (gfx, ε 0.3, spin on;
/// pair limit 1.068) holds still at ω_t·dt 0.53 (0.50 of it) and keeps moving at 0.66
/// (0.62); under Verlet (pair limit 0.609) a spun cohesive chain holds at 0.26 (0.43) and
/// not at 0.52 (0.85), a resting bed moves at 0.44 (0.72) (tests/rolling_cohesion.rs). A
/// sphere with many contacts has faster modes than one pair.
pub const BED_FRACTION_OF_LIMIT: f64 = 0.5;

/// One step of the mode's one-degree-of-freedom model: the new state from `s`
/// (position or spring, velocity or slip, last acceleration) at `q = ω dt`.
fn step(integrator: Integrator, kind: SpringKind, q: f64, zeta: f64, s: [f64; 3]) -> [f64; 3] {
    let [x, v, a0] = s;
    match (kind, integrator) {
        (SpringKind::Position, Integrator::Gfx) => {
            let a = -x - 2.0 * zeta * v;
            [x + q * v + 0.5 * q * q * a, v + q * a, 0.0]
        }
        (SpringKind::Position, Integrator::Verlet) => {
            let x1 = x + q * v + 0.5 * q * q * a0;
            let vp = v + q * a0;
            let a1 = -x1 - 2.0 * zeta * vp;
            [x1, vp + 0.5 * q * (a1 - a0), a1]
        }
        (SpringKind::Rate, Integrator::Verlet) => {
            let up = v + q * a0;
            let d1 = x + q * up;
            let a1 = -d1 - 2.0 * zeta * up;
            [d1, up + 0.5 * q * (a1 - a0), a1]
        }
        (SpringKind::Rate, Integrator::Gfx) | (SpringKind::Rolling, _) => {
            let d1 = x + q * v;
            [d1, v + q * (-d1 - 2.0 * zeta * v), 0.0]
        }
    }
}

/// Spectral radius of one step (the amplitude factor per step of the fastest-growing
/// solution; > 1 is unstable), from the step's matrix raised to 2⁴⁰ by squaring.
pub fn growth_per_step(integrator: Integrator, kind: SpringKind, q: f64, zeta: f64) -> f64 {
    let mut m = [[0.0; 3]; 3];
    for (c, e) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .into_iter()
        .enumerate()
    {
        let col = step(integrator, kind, q, zeta, e);
        for r in 0..3 {
            m[r][c] = col[r];
        }
    }
    let mut log_scale = 0.0f64;
    let mut power = 1.0f64;
    for _ in 0..40 {
        let mut sq = [[0.0; 3]; 3];
        for (r, row) in sq.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|k| m[r][k] * m[k][c]).sum();
            }
        }
        let norm = sq.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        if norm == 0.0 {
            return 0.0;
        }
        sq.iter_mut().flatten().for_each(|v| *v /= norm);
        log_scale = 2.0 * log_scale + norm.ln();
        power *= 2.0;
        m = sq;
    }
    (log_scale / power).exp()
}

/// The largest ω·dt (the first instability from q = 0) of a mode with damping ratio
/// `zeta` under `integrator`; 0 if it grows at every step (below [`NO_STABLE_STEP`]).
pub fn stability_limit(integrator: Integrator, kind: SpringKind, zeta: f64) -> f64 {
    let unstable = |q: f64| growth_per_step(integrator, kind, q, zeta) > 1.0 + 1e-9;
    let (mut lo, mut hi) = (0.0, f64::NAN);
    let mut q = 0.02;
    while q <= 4.0 {
        if unstable(q) {
            hi = q;
            break;
        }
        lo = q;
        q += 0.02;
    }
    if hi.is_nan() {
        return 4.0;
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    if lo < NO_STABLE_STEP {
        0.0
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Integrator::{Gfx, Verlet};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6 * b.abs().max(1.0)
    }

    #[test]
    fn undamped_limits_match_the_closed_forms_and_the_measurements() {
        assert_eq!(stability_limit(Gfx, SpringKind::Position, 0.0), 0.0);
        assert!(close(
            stability_limit(Verlet, SpringKind::Position, 0.0),
            MEASURED_VERLET_NORMAL_UNDAMPED
        ));
        assert!(close(
            stability_limit(Gfx, SpringKind::Rate, 0.0),
            MEASURED_GFX_TANGENTIAL_UNDAMPED
        ));
        assert!(close(
            stability_limit(Verlet, SpringKind::Rate, 0.0),
            MEASURED_VERLET_TANGENTIAL_UNDAMPED
        ));
        for i in [Gfx, Verlet] {
            assert!(close(
                stability_limit(i, SpringKind::Rolling, 0.0),
                MEASURED_ROLLING_UNDAMPED
            ));
        }
    }

    #[test]
    fn damped_gfx_limits_match_the_closed_forms() {
        for z in [0.05, 0.2, 0.358, 0.45] {
            let l = stability_limit(Gfx, SpringKind::Position, z);
            assert!(close(l, MEASURED_GFX_NORMAL_OVER_ZETA * z), "ζ {z}: {l}");
            let t = stability_limit(Gfx, SpringKind::Rate, z);
            assert!(close(t, 2.0 * ((1.0 + z * z).sqrt() - z)), "ζ {z}: {t}");
        }
        // beyond ζ = 1/2 the other bound, q ζ < 1, takes over
        assert!(close(stability_limit(Gfx, SpringKind::Position, 0.8), 1.25));
    }

    #[test]
    fn growth_is_one_for_a_symplectic_step_and_above_one_past_the_limit() {
        assert!((growth_per_step(Gfx, SpringKind::Rate, 1.0, 0.0) - 1.0).abs() < 1e-9);
        assert!(growth_per_step(Gfx, SpringKind::Rate, 2.1, 0.0) > 1.01);
        // gfx gains sqrt(1 + q²/2) per step on an undamped position spring
        let g = growth_per_step(Gfx, SpringKind::Position, 0.3, 0.0);
        assert!((g - (1.0f64 + 0.045).sqrt()).abs() < 1e-9, "{g}");
    }
}
