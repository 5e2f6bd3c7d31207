//! Verification of sustained contact and of energy behaviour: a sphere on an incline
//! (rolling without slip below tan θ = 3.5 μ, sliding above), and an elastic,
//! frictionless gas in a box for each integrator.

mod common;
use common::*;
use powdersim::scenario::DtSpec;
use powdersim::systems::components::{AngularVelocity, Mass, Position, Radius, Velocity};
use powdersim::systems::resources::Integrator;
use powdersim::systems::Vec3;

const G: f64 = 9.81;

/// Acceleration along the incline, fitted between 20 % and 100 % of `t_end` (the first
/// part lets the contact springs load).
fn incline_acceleration(theta_deg: f64, mu: f64) -> f64 {
    let (r, rho, kn): (f64, f64, f64) = (2e-3, 2500.0, 1e5);
    let th = theta_deg.to_radians();
    let n = Vec3::new(-th.sin(), 0.0, th.cos());
    let down = -Vec3::new(th.cos(), 0.0, th.sin());
    let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let rest = m * G * th.cos() / kn;
    let mat = material(rho, kn, 0.3, mu);
    let s = scenario(
        mat.clone(),
        mat,
        vec![particle(n * (r - rest), Vec3::ZERO, r)],
        vec![plane(Vec3::ZERO, n)],
        Some(Vec3::new(0.0, 0.0, -G)),
        Integrator::Verlet,
        DtSpec::CollisionFraction(50.0),
    );
    let mut sim = simulation(s);
    let dt = dt(&sim);
    let t_end = 0.05;
    let steps = (t_end / dt) as usize;
    let mut v1 = 0.0;
    for i in 1..=steps {
        sim.step();
        if i == steps / 5 {
            v1 = states(&mut sim)[0].2.dot(down);
        }
    }
    let v2 = states(&mut sim)[0].2.dot(down);
    (v2 - v1) / (dt * (steps - steps / 5) as f64)
}

#[test]
fn sphere_rolls_below_and_slides_above_tan_theta_3_5_mu() {
    // rolling: tan 20° = 0.364 < 3.5·0.5
    let (th, mu) = (20.0f64, 0.5);
    let a = incline_acceleration(th, mu);
    let expect = 5.0 / 7.0 * G * th.to_radians().sin();
    println!("rolling θ={th}° μ={mu}: a = {a:.5} m/s² (5/7 g sin θ = {expect:.5})");
    assert!(
        ((a - expect) / expect).abs() < 0.02,
        "rolling {a} vs {expect}"
    );
    // sliding: tan 30° = 0.577 > 3.5·0.1
    let (th, mu) = (30.0f64, 0.1);
    let a = incline_acceleration(th, mu);
    let expect = G * (th.to_radians().sin() - mu * th.to_radians().cos());
    println!("sliding θ={th}° μ={mu}: a = {a:.5} m/s² (g(sin θ − μ cos θ) = {expect:.5})");
    assert!(
        ((a - expect) / expect).abs() < 0.02,
        "sliding {a} vs {expect}"
    );
}

/// Kinetic energy plus the spring energy ½ kn δ² stored in every overlap.
fn total_energy(sim: &mut powdersim::run::Simulation, kn: f64, half: f64) -> f64 {
    let w = sim.world();
    let parts: Vec<(Mass, f64, Vec3, Vec3, Vec3)> = w
        .query::<(&Mass, &Radius, &Position, &Velocity, &AngularVelocity)>()
        .iter(w)
        .map(|(m, r, x, v, o)| (*m, r.0, x.0, v.0, o.0))
        .collect();
    let mut e = 0.0;
    for (i, (m, r, x, v, o)) in parts.iter().enumerate() {
        e += powdersim::systems::stats::kinetic_energy(m, *r, *v, *o);
        for (_, rj, xj, _, _) in &parts[i + 1..] {
            let d = r + rj - (*x - *xj).length();
            if d > 0.0 {
                e += 0.5 * kn * d * d;
            }
        }
        for c in 0..3 {
            for d in [r - (x[c] + half), r - (half - x[c])] {
                if d > 0.0 {
                    e += 0.5 * kn * d * d;
                }
            }
        }
    }
    e
}

/// Relative energy change of an elastic frictionless gas over 1e5 steps.
fn gas_energy_drift(integrator: Integrator) -> (f64, u64) {
    let (r, kn, half) = (1e-3, 1e5, 0.01);
    let mut ps = Vec::new();
    let mut k = 12345u64;
    let mut rnd = || {
        k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (k >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..200 {
        let (a, b, c) = ((i % 6) as f64, ((i / 6) % 6) as f64, (i / 36) as f64);
        let x = Vec3::new(a, b, c) * 3.2e-3 - Vec3::splat(8e-3);
        ps.push(particle(x, Vec3::new(rnd(), rnd(), rnd()), r));
    }
    let gas = material(2500.0, kn, 1.0, 0.0);
    let walls = (0..3)
        .flat_map(|c| {
            let mut n = Vec3::ZERO;
            n[c] = 1.0;
            [plane(-n * half, n), plane(n * half, -n)]
        })
        .collect();
    let s = scenario(
        gas.clone(),
        gas,
        ps,
        walls,
        None,
        integrator,
        DtSpec::CollisionFraction(50.0),
    );
    let mut sim = simulation(s);
    let e0 = total_energy(&mut sim, kn, half);
    for _ in 0..100_000 {
        sim.step();
    }
    let e1 = total_energy(&mut sim, kn, half);
    let builds = sim
        .world()
        .resource::<powdersim::systems::resources::Counters>()
        .neighbour_builds;
    ((e1 - e0) / e0, builds)
}

#[test]
fn elastic_gas_energy_drift_per_integrator() {
    let (verlet, builds) = gas_energy_drift(Integrator::Verlet);
    let (gfx, _) = gas_energy_drift(Integrator::Gfx);
    println!("elastic gas, 200 particles, 1e5 steps at t_col/50 ({builds} list builds):");
    println!("  verlet: relative energy change {verlet:+.3e}");
    println!("  gfx:    relative energy change {gfx:+.3e} (first-order scheme: gains energy on every elastic contact)");
    assert!(verlet.abs() < 1e-4, "Verlet energy drift {verlet}");
    assert!(
        gfx > 10.0 * verlet.abs(),
        "gfx was expected to gain energy: {gfx}"
    );
}

#[test]
fn priming_includes_contact_forces() {
    // A sphere resting on a plane at its equilibrium overlap: after priming, the total
    // force (gravity + contact) that Verlet's first half-step uses is zero.
    let (r, rho, kn): (f64, f64, f64) = (1e-3, 2500.0, 1e5);
    let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let mat = material(rho, kn, 0.3, 0.5);
    let s = scenario(
        mat.clone(),
        mat,
        vec![particle(Vec3::new(0.0, 0.0, r - m * G / kn), Vec3::ZERO, r)],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        Some(Vec3::new(0.0, 0.0, -G)),
        Integrator::Verlet,
        DtSpec::CollisionFraction(50.0),
    );
    let mut sim = simulation(s);
    let w = sim.world();
    let f = w
        .query::<&powdersim::systems::components::Force>()
        .iter(w)
        .next()
        .unwrap()
        .0;
    assert!(
        f.length() < 1e-9 * m * G,
        "primed force {f:?} (m g = {})",
        m * G
    );
}
