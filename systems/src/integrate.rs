//! Time integration: the thesis's first-order GFX scheme (eq. 2.4–2.5) and velocity
//! Verlet, as plain functions and the systems that apply them.

use crate::components::*;
use crate::resources::SimTime;
use crate::store::ParticleStore;
use crate::Vec3;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// GFX scheme: `x += h v + h²/2 a`, `v += h a` (eq. 2.4–2.5).
#[inline]
pub fn gfx_step(x: &mut Vec3, v: &mut Vec3, a: Vec3, h: f64) {
    *x += h * *v + 0.5 * h * h * a;
    *v += h * a;
}

/// Half a velocity kick, `v += h/2 a`.
#[inline]
pub fn half_kick(v: &mut Vec3, a: Vec3, h: f64) {
    *v += 0.5 * h * a;
}

/// Drift, `x += h v`.
#[inline]
pub fn drift(x: &mut Vec3, v: Vec3, h: f64) {
    *x += h * v;
}

/// Adds the gathered contact force of `slot` to the external force already in `f`
/// (gravity and body forces): the integrators read the store's contact results
/// directly, so no separate write-back pass over the particles is needed, and `Force`
/// ends the step holding the total (outputs and Verlet read it).
#[inline]
fn total_force(f: &mut Force, store: &ParticleStore, slot: &Slot) -> Vec3 {
    if let Some(c) = store.force.get(slot.0 as usize) {
        f.0 += *c;
    }
    f.0
}

/// As [`total_force`] for the torque (without the rolling couple).
#[inline]
fn total_torque(t: &mut Torque, store: &ParticleStore, slot: &Slot) -> Vec3 {
    if let Some(c) = store.torque.get(slot.0 as usize) {
        t.0 += *c;
    }
    t.0
}

/// The rolling-resistance couple of `slot` this step (zero when the plugin is off).
#[inline]
fn rolling_couple_of(store: &ParticleStore, slot: &Slot) -> Vec3 {
    store
        .couple
        .get(slot.0 as usize)
        .copied()
        .unwrap_or(Vec3::ZERO)
}

/// Particles per parallel task of the integrators (each particle is independent, so the
/// result does not depend on the split).
const MIN_PARTICLES_PER_TASK: usize = 1024;

/// Runs `update` on every particle of `q`, table by table, with rayon over each table's
/// component slices (bevy's contiguous iteration). The writes bypass change detection:
/// nothing filters on changes of the kinematic components, and marking 6000 ticks per
/// component per step would be serial work in the hottest loop. A query that is not
/// dense (never the case for these table components) falls back to a serial loop.
macro_rules! par_update {
    ($q:expr, ($($r:ident),*), ($($w:ident),*), $update:expr) => {{
        let update = $update;
        match $q.contiguous_iter_mut() {
            Ok(tables) => {
                for ($($r,)* $(mut $w,)*) in tables {
                    ($($r,)* $($w.bypass_change_detection(),)*)
                        .into_par_iter()
                        .with_min_len(MIN_PARTICLES_PER_TASK)
                        .for_each(|($($r,)* $($w,)*)| update($($r,)* $($w,)*));
                }
            }
            Err(_) => {
                for ($($r,)* $(mut $w,)*) in &mut $q {
                    update($($r,)* $($w.bypass_change_detection(),)*);
                }
            }
        }
    }};
}

/// GFX update of positions and velocities.
pub fn integrate_gfx(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    mut q: Query<(&Slot, &Mass, &mut Force, &mut Position, &mut Velocity)>,
) {
    let (h, store) = (time.dt, &*store);
    par_update!(
        q,
        (slot, m),
        (f, x, v),
        |slot: &Slot, m: &Mass, f: &mut Force, x: &mut Position, v: &mut Velocity| {
            let a = total_force(f, store, slot) * m.inv_mass;
            gfx_step(&mut x.0, &mut v.0, a, h);
        }
    );
}

/// GFX update of the spin, `ω += h T/I`.
pub fn integrate_spin_gfx(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    mut q: Query<(&Slot, &Mass, &mut Torque, &mut AngularVelocity)>,
) {
    let (h, store) = (time.dt, &*store);
    par_update!(
        q,
        (slot, m),
        (t, w),
        |slot: &Slot, m: &Mass, t: &mut Torque, w: &mut AngularVelocity| {
            t.0 += rolling_couple_of(store, slot);
            w.0 += h * m.inv_inertia * total_torque(t, store, slot);
        }
    );
}

/// Verlet first half: `x += h v + h²/2 a(t)` and the velocity the force stage sees is
/// the prediction `v + h a(t)` (Groot–Warren λ = 1), so velocity-dependent forces
/// (damping) are evaluated at the new time rather than half a step late.
pub fn verlet_drift(
    time: Res<SimTime>,
    mut q: Query<(
        &Mass,
        &Force,
        &mut PreviousForce,
        &mut Position,
        &mut Velocity,
    )>,
) {
    let h = time.dt;
    par_update!(
        q,
        (m, f),
        (prev, x, v),
        |m: &Mass, f: &Force, prev: &mut PreviousForce, x: &mut Position, v: &mut Velocity| {
            let a = f.0 * m.inv_mass;
            x.0 += h * v.0 + 0.5 * h * h * a;
            v.0 += h * a;
            prev.force = f.0;
        }
    );
}

/// Verlet second half: `v(t+h) = v(t) + h/2 (a(t) + a(t+h))`, from the predicted velocity.
pub fn verlet_kick(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    mut q: Query<(&Slot, &Mass, &PreviousForce, &mut Force, &mut Velocity)>,
) {
    let (h, store) = (time.dt, &*store);
    par_update!(
        q,
        (slot, m, prev),
        (f, v),
        |slot: &Slot, m: &Mass, prev: &PreviousForce, f: &mut Force, v: &mut Velocity| {
            let f_new = total_force(f, store, slot);
            v.0 += 0.5 * h * (f_new - prev.force) * m.inv_mass;
        }
    );
}

/// Verlet first half of the spin (predicted ω, as for the velocity).
pub fn verlet_spin_first(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Torque, &mut PreviousForce, &mut AngularVelocity)>,
) {
    let h = time.dt;
    par_update!(
        q,
        (m, t),
        (prev, w),
        |m: &Mass, t: &Torque, prev: &mut PreviousForce, w: &mut AngularVelocity| {
            w.0 += h * t.0 * m.inv_inertia;
            prev.torque = t.0;
        }
    );
}

/// Verlet second half of the spin. The rolling couple is not averaged over the step
/// like the smooth torques: it was capped to stop the (predicted) relative spin within
/// this step, so it is applied once, as `h C / I`. Averaged, half of it would act now and
/// half in the next step's prediction, and a resting sphere would creep. `Torque` under
/// Verlet therefore holds the smooth part only.
pub fn verlet_spin_second(
    time: Res<SimTime>,
    store: Res<ParticleStore>,
    mut q: Query<(
        &Slot,
        &Mass,
        &PreviousForce,
        &mut Torque,
        &mut AngularVelocity,
    )>,
) {
    let (h, store) = (time.dt, &*store);
    par_update!(
        q,
        (slot, m, prev),
        (t, w),
        |slot: &Slot, m: &Mass, prev: &PreviousForce, t: &mut Torque, w: &mut AngularVelocity| {
            let t_new = total_torque(t, store, slot);
            let couple = rolling_couple_of(store, slot);
            w.0 += (0.5 * h * (t_new - prev.torque) + h * couple) * m.inv_inertia;
        }
    );
}

/// Advances the clock by one step (last system of the integrate stage).
pub fn advance_time(mut time: ResMut<SimTime>) {
    time.step += 1;
    time.t += time.dt;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gfx_is_exact_for_constant_acceleration() {
        let (mut x, mut v) = (Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0));
        let a = Vec3::new(0.0, 0.0, -9.81);
        let h = 1e-3;
        for _ in 0..1000 {
            gfx_step(&mut x, &mut v, a, h);
        }
        assert!((x.z - (-0.5 * 9.81)).abs() < 1e-12);
        assert!((x.x - 1.0).abs() < 1e-12);
        assert!((v.z + 9.81).abs() < 1e-12);
    }

    #[test]
    fn verlet_is_exact_for_constant_acceleration() {
        let (mut x, mut v) = (Vec3::ZERO, Vec3::ZERO);
        let a = Vec3::new(0.0, 0.0, -9.81);
        let h = 1e-3;
        for _ in 0..1000 {
            half_kick(&mut v, a, h);
            drift(&mut x, v, h);
            half_kick(&mut v, a, h);
        }
        assert!((x.z + 0.5 * 9.81).abs() < 1e-12);
    }
}
