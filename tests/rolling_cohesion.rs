//! Rolling resistance and cohesion (thesis eq. 1.19–1.23): stopping distance, a resting
//! sphere that stays at rest, the cohesive equilibrium and zone, and plugins that are
//! absent from the schedule when left out.

mod common;
use common::*;
use powdersim::scenario::{DtSpec, Scenario};
use powdersim::systems::resources::Integrator;
use powdersim::systems::Vec3;

const G: f64 = 9.81;

fn rolling_scenario(mu_r: f64, v0: f64, spin: Vec3) -> (Scenario, f64, f64) {
    rolling_scenario_with(mu_r, v0, spin, Integrator::Verlet)
}

fn rolling_scenario_with(
    mu_r: f64,
    v0: f64,
    spin: Vec3,
    integ: Integrator,
) -> (Scenario, f64, f64) {
    let (r, rho, kn): (f64, f64, f64) = (5e-3, 2500.0, 1e5);
    let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let mut mat = material(rho, kn, 0.3, 0.5);
    mat.mu_r = mu_r;
    let mut p = particle(
        Vec3::new(0.0, 0.0, r - m * G / kn),
        Vec3::new(v0, 0.0, 0.0),
        r,
    );
    p.angular_velocity = Vec3::new(0.0, v0 / r, 0.0) + spin;
    let mut s = scenario(
        mat.clone(),
        mat,
        vec![p],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        Some(Vec3::new(0.0, 0.0, -G)),
        integ,
        DtSpec::CollisionFraction(50.0),
    );
    s.physics.rolling_resistance = true;
    (s, r, m)
}

#[test]
fn rolling_sphere_stops_after_the_constant_torque_distance() {
    // a = 5/7 μr g, so the sphere rolls 7 v0² / (10 μr g) before it stops
    let (mu_r, v0) = (0.1, 0.1);
    let (s, _, _) = rolling_scenario(mu_r, v0, Vec3::ZERO);
    let mut sim = simulation(s);
    let t_stop = v0 / (5.0 / 7.0 * mu_r * G);
    let steps = (1.5 * t_stop / dt(&sim)) as usize;
    for _ in 0..steps {
        sim.step();
    }
    let st = states(&mut sim)[0];
    let expect = 7.0 * v0 * v0 / (10.0 * mu_r * G);
    println!(
        "stopped after {:.6} m (constant-torque model {expect:.6} m), final speed {:.2e} m/s",
        st.1.x,
        st.2.length()
    );
    assert!(
        ((st.1.x - expect) / expect).abs() < 0.02,
        "{} vs {expect}",
        st.1.x
    );
    assert!(
        st.2.length() < 1e-6 && st.3.length() < 1e-3,
        "it must have stopped: {:?} {:?}",
        st.2,
        st.3
    );
}

#[test]
fn resting_sphere_with_rolling_resistance_stays_at_rest() {
    // Both integrators: under Verlet the couple is applied once per step (not averaged
    // with the next step's), else the sphere creeps (4e-8 m over 1e5 steps, measured).
    for integ in [Integrator::Gfx, Integrator::Verlet] {
        // a spin of round-off size must be stopped, not flipped back and forth
        let (s, _, _) = rolling_scenario_with(0.2, 0.0, Vec3::new(1e-9, -2e-9, 0.0), integ);
        let mut sim = simulation(s);
        let x0 = states(&mut sim)[0].1;
        let mut worst: (f64, f64) = (0.0, 0.0);
        for _ in 0..100_000 {
            sim.step();
            let st = states(&mut sim)[0];
            worst = (
                worst.0.max((st.1 - x0).length()),
                worst.1.max(st.3.length()),
            );
        }
        println!(
            "{integ:?}: over 1e5 steps: largest displacement {:.2e} m, largest spin {:.2e} rad/s",
            worst.0, worst.1
        );
        assert!(
            worst.0 < 1e-12,
            "{integ:?}: the sphere crept by {} m",
            worst.0
        );
        assert!(states(&mut sim)[0].3.length() < 1e-12);
    }
}

fn cohesive_pair(gap: f64) -> Scenario {
    let r = 1e-3;
    let mut mat = material(2500.0, 1e5, 0.3, 0.5);
    mat.kc_n = -1000.0;
    mat.sigma_c1 = 0.03; // zone 0.03 R per particle
    let mut s = scenario(
        mat.clone(),
        mat,
        vec![
            particle(Vec3::new(0.0, 0.0, r + 0.5 * gap), Vec3::ZERO, r),
            particle(Vec3::new(0.0, 0.0, -r - 0.5 * gap), Vec3::ZERO, r),
        ],
        vec![],
        None,
        Integrator::Verlet,
        DtSpec::CollisionFraction(50.0),
    );
    s.physics.cohesion = true;
    s
}

#[test]
fn cohesive_spheres_rest_where_pull_balances_repulsion() {
    let (r, kn, kc) = (1e-3, 1e5, 1000.0);
    let zone = 2.0 * 0.03 * r;
    let mut sim = simulation(cohesive_pair(0.0));
    for _ in 0..60_000 {
        sim.step();
    }
    let st = states(&mut sim);
    let overlap = 2.0 * r - (st[0].1 - st[1].1).length();
    // kn δ = |kc| (δ + Δδc)  ⇒  δ = |kc| Δδc / (kn − |kc|)
    let expect = kc * zone / (kn - kc);
    println!("equilibrium overlap {overlap:.6e} m (expected {expect:.6e} m)");
    assert!(((overlap - expect) / expect).abs() < 0.01);
}

#[test]
fn cohesion_stops_beyond_the_zone() {
    let zone = 2.0 * 0.03 * 1e-3;
    for (gap, attracts) in [(0.99 * zone, true), (1.01 * zone, false)] {
        let mut sim = simulation(cohesive_pair(gap));
        for _ in 0..20 {
            sim.step();
        }
        let v = states(&mut sim)[0].2.z;
        println!("gap {gap:.3e} m: velocity {v:.3e} m/s");
        assert_eq!(v < 0.0, attracts, "gap {gap}: v = {v}");
        if !attracts {
            assert_eq!(v, 0.0);
        }
    }
}

/// Names of the systems in the app's Step schedule.
fn step_systems(sim: &mut powdersim::run::Simulation) -> Vec<String> {
    sim.step();
    let schedules = sim.world().resource::<bevy_ecs::schedule::Schedules>();
    let s = schedules.get(powdersim::systems::sets::Step).unwrap();
    s.systems()
        .unwrap()
        .map(|(_, sys)| sys.name().to_string())
        .collect()
}

#[test]
fn left_out_plugins_match_zero_coefficients_and_are_not_scheduled() {
    // a small bed with walls, friction and spin
    let run = |on: bool| {
        let mut mat = material(2500.0, 1e5, 0.3, 0.5);
        let mut ps = Vec::new();
        for i in 0..100u64 {
            let (a, b, c) = ((i % 5) as f64, ((i / 5) % 5) as f64, (i / 25) as f64);
            ps.push(particle(
                Vec3::new(
                    -3.6e-3 + 1.8e-3 * a,
                    -3.6e-3 + 1.8e-3 * b,
                    1e-3 + 1.85e-3 * c,
                ),
                Vec3::new(0.0, 0.0, -0.1),
                0.8e-3,
            ));
        }
        mat.mu_r = 0.0;
        mat.kc_n = 0.0;
        mat.sigma_c1 = 0.03;
        let mut s = scenario(
            mat.clone(),
            mat,
            ps,
            vec![plane(Vec3::ZERO, Vec3::Z)],
            Some(Vec3::new(0.0, 0.0, -G)),
            Integrator::Gfx,
            DtSpec::Fixed(2e-6),
        );
        s.physics.rolling_resistance = on;
        s.physics.cohesion = on;
        let mut sim = simulation(s);
        let names = step_systems(&mut sim);
        for _ in 0..3000 {
            sim.step();
        }
        (states(&mut sim), names)
    };
    let (with, names_on) = run(true);
    let (without, names_off) = run(false);
    assert_eq!(with, without, "zero coefficients must change nothing");
    let has = |names: &[String], s: &str| names.iter().any(|n| n.contains(s));
    assert!(has(&names_on, "rolling_resistance") && has(&names_on, "cohesion_contacts"));
    assert!(
        !has(&names_off, "rolling_resistance") && !has(&names_off, "cohesion_contacts"),
        "{names_off:?}"
    );
}

/// Three cohesive spheres in a row, the first spinning at `w0` about an axis across the
/// row; no gravity.
fn chain_scenario(integrator: Integrator, dt: f64, w0: f64) -> Scenario {
    let (r, kn, kc, zone) = (1e-3, 1e5, 1000.0, 2.0 * 0.03 * 1e-3);
    let mut mat = material(2500.0, kn, 0.3, 0.75);
    mat.kc_n = -kc;
    mat.sigma_c1 = 0.03;
    mat.mu_r = 0.2;
    let gap = 2.0 * r - kc * zone / (kn - kc); // centre distance at the cohesive equilibrium
    let mut ps: Vec<_> = (0..3)
        .map(|k| particle(Vec3::new(0.0, 0.0, k as f64 * gap), Vec3::ZERO, r))
        .collect();
    ps[0].angular_velocity = Vec3::new(0.0, w0, 0.0);
    let mut s = scenario(
        mat.clone(),
        mat,
        ps,
        vec![],
        None,
        integrator,
        DtSpec::Fixed(dt),
    );
    s.physics.cohesion = true;
    s.physics.rolling_resistance = true;
    s
}

/// The three spins of [`chain_scenario`] after `steps` steps of `dt`.
fn cohesive_chain(integrator: Integrator, dt: f64, w0: f64, steps: usize) -> Vec<Vec3> {
    let mut sim = simulation(chain_scenario(integrator, dt, w0));
    for _ in 0..steps {
        sim.step();
    }
    states(&mut sim).iter().map(|s| s.3).collect()
}

#[test]
fn a_spun_cohesive_chain_locks_into_rigid_rotation_with_its_angular_momentum() {
    // Friction and rolling resistance stop all relative motion; what is left is the rigid
    // rotation that carries the initial angular momentum I ω0:
    // ω = I ω0 / (3 I + 2 m d²), I = 2/5 m r², d = centre distance.
    let (r, w0) = (1e-3, 100.0);
    let d = 2.0 * r - 1000.0 * 0.06e-3 / (1e5 - 1000.0);
    let expect = 0.4 * r * r * w0 / (1.2 * r * r + 2.0 * d * d);
    // gfx at dt = 2e-6 s puts the stiffest tangential–rotational pair mode at
    // ω_t dt = 0.52; Verlet, whose stability limit is lower, runs at 1e-6 s (0.26).
    for (integ, dt) in [(Integrator::Gfx, 2e-6), (Integrator::Verlet, 1e-6)] {
        let spins = cohesive_chain(integ, dt, w0, (0.2 / dt) as usize);
        println!("{integ:?}: spins {spins:?}, rigid rotation {expect:.5} rad/s");
        for w in &spins {
            assert!(
                ((w.y - expect) / expect).abs() < 2e-3 && w.x.abs() + w.z.abs() < 1e-9,
                "{integ:?}: {spins:?} vs {expect}"
            );
        }
    }
    // At dt = 3e-6 s (ω_t dt = 0.78) the middle sphere, with two rolling contacts, used to
    // keep counter-rotating: each contact's couple was capped at what stops its relative
    // spin alone, so the two together reversed it every step. With the cap shared among
    // a particle's contacts (contact/rolling_pass.rs) the chain locks here too.
    let spins = cohesive_chain(Integrator::Gfx, 3e-6, w0, 70_000);
    println!("gfx at 3e-6 s: spins {spins:?}");
    for w in &spins {
        assert!(
            ((w.y - expect) / expect).abs() < 2e-3,
            "{spins:?} vs {expect}"
        );
    }
    // `check` warns about the unstable step and not about the stable ones
    let warns = |integ, dt| {
        let loaded = powdersim::scenario::LoadedScenario {
            scenario: chain_scenario(integ, dt, w0),
            path: "chain.ron".into(),
        };
        let report = powdersim::check::check(&loaded);
        report.warnings.iter().any(|w| w.contains("ω_t·dt"))
    };
    assert!(warns(Integrator::Gfx, 3e-6) && warns(Integrator::Verlet, 2e-6));
    assert!(!warns(Integrator::Gfx, 2e-6) && !warns(Integrator::Verlet, 1e-6));
}
