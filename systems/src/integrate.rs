//! Time integration: the thesis's first-order GFX scheme (eq. 2.4–2.5) and velocity
//! Verlet, as plain functions and the systems that apply them.

use crate::components::*;
use crate::resources::SimTime;
use crate::Vec3;
use bevy_ecs::prelude::*;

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

/// GFX update of positions and velocities.
pub fn integrate_gfx(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Force, &mut Position, &mut Velocity)>,
) {
    let h = time.dt;
    for (m, f, mut x, mut v) in &mut q {
        gfx_step(&mut x.0, &mut v.0, f.0 * m.inv_mass, h);
    }
}

/// GFX update of the spin, `ω += h T/I`.
pub fn integrate_spin_gfx(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Torque, &mut AngularVelocity)>,
) {
    let h = time.dt;
    for (m, t, mut w) in &mut q {
        w.0 += h * m.inv_inertia * t.0;
    }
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
    for (m, f, mut prev, mut x, mut v) in &mut q {
        let a = f.0 * m.inv_mass;
        x.0 += h * v.0 + 0.5 * h * h * a;
        v.0 += h * a;
        prev.force = f.0;
    }
}

/// Verlet second half: `v(t+h) = v(t) + h/2 (a(t) + a(t+h))`, from the predicted velocity.
pub fn verlet_kick(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Force, &PreviousForce, &mut Velocity)>,
) {
    let h = time.dt;
    for (m, f, prev, mut v) in &mut q {
        v.0 += 0.5 * h * (f.0 - prev.force) * m.inv_mass;
    }
}

/// Verlet first half of the spin (predicted ω, as for the velocity).
pub fn verlet_spin_first(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Torque, &mut PreviousForce, &mut AngularVelocity)>,
) {
    let h = time.dt;
    for (m, t, mut prev, mut w) in &mut q {
        w.0 += h * t.0 * m.inv_inertia;
        prev.torque = t.0;
    }
}

/// Verlet second half of the spin.
pub fn verlet_spin_second(
    time: Res<SimTime>,
    mut q: Query<(&Mass, &Torque, &PreviousForce, &mut AngularVelocity)>,
) {
    let h = time.dt;
    for (m, t, prev, mut w) in &mut q {
        w.0 += 0.5 * h * (t.0 - prev.torque) * m.inv_inertia;
    }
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
