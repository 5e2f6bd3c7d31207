//! Verification against the analytic LSD collision (thesis eq. 1.14–1.16): restitution
//! and contact duration of binary and sphere–plane impacts, oblique sliding impact, and
//! momentum conservation.
//!
//! End-of-contact rule: the contact lasts while the overlap δn > 0, and the damped normal
//! force `kn δn + Cn vn` may turn (slightly) attractive near the end — exactly the
//! linear damped oscillator that eq. 1.14–1.16 solve. The crossing times are found by
//! linear interpolation of the gap between steps.
//!
//! Contact-onset phase: the damped force jumps from 0 to `Cn vn` at first touch, so a
//! single impact carries an O(dt) error that depends on where in a step the touch falls
//! (measured: ±1.7 % on the ε = 0.3 sphere–plane restitution at t_col/50). Each case is
//! therefore run from 8 start heights spread over one step of travel; the mean is held
//! to the tolerance and the spread is printed.

mod common;
use common::*;
use powdersim::scenario::DtSpec;
use powdersim::systems::contact::lsd::collision_time;
use powdersim::systems::resources::Integrator;
use powdersim::systems::Vec3;

const R: f64 = 1e-3;
const RHO: f64 = 2500.0;
const KN: f64 = 1e5;

fn mass(r: f64) -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// Onset phases sampled per case.
const PHASES: usize = 8;

/// Runs an impact and returns (restitution, contact duration, analytic t_col), for
/// particle 0 approaching along −z at `v` (against particle 1 or a plane), started
/// `phase` (0..1) of one step's travel further away.
fn impact_k(
    e: f64,
    integrator: Integrator,
    with_plane: bool,
    k: f64,
    phase: f64,
) -> (f64, f64, f64) {
    let v = 0.1;
    // the step the scenario will derive: the shortest collision is particle–particle
    let dt_expected = collision_time(e, 0.5 * mass(R), KN) / k;
    let z0 = 1.05 * R + phase * v * dt_expected;
    let (particles, walls, m_red) = if with_plane {
        (
            vec![particle(
                Vec3::new(0.0, 0.0, z0),
                Vec3::new(0.0, 0.0, -v),
                R,
            )],
            vec![plane(Vec3::ZERO, Vec3::Z)],
            mass(R),
        )
    } else {
        (
            vec![
                particle(Vec3::new(0.0, 0.0, z0), Vec3::new(0.0, 0.0, -0.5 * v), R),
                particle(
                    Vec3::new(0.0, 0.0, -1.05 * R),
                    Vec3::new(0.0, 0.0, 0.5 * v),
                    R,
                ),
            ],
            vec![],
            0.5 * mass(R),
        )
    };
    let t_col = collision_time(e, m_red, KN);
    let s = scenario(
        material(RHO, KN, e, 0.0),
        material(RHO, KN, e, 0.0),
        particles,
        walls,
        None,
        integrator,
        DtSpec::CollisionFraction(k),
    );
    let mut sim = simulation(s);
    let dt = dt(&sim);
    assert!((dt - dt_expected).abs() < 1e-12 * dt);
    let gap = |st: &[(u64, Vec3, Vec3, Vec3)]| {
        if with_plane {
            st[0].1.z - R
        } else {
            (st[0].1 - st[1].1).length() - 2.0 * R
        }
    };
    let rel_v = |st: &[(u64, Vec3, Vec3, Vec3)]| {
        if with_plane {
            st[0].2.z
        } else {
            st[0].2.z - st[1].2.z
        }
    };
    let (mut t_in, mut t_out) = (None, None);
    let mut prev = gap(&states(&mut sim));
    let mut t = 0.0;
    for _ in 0..20_000 {
        sim.step();
        t += dt;
        let st = states(&mut sim);
        let g = gap(&st);
        if t_in.is_none() && g < 0.0 {
            t_in = Some(t - dt * g / (g - prev));
        }
        if t_in.is_some() && t_out.is_none() && g >= 0.0 {
            t_out = Some(t - dt * g / (g - prev));
        }
        prev = g;
        if t_out.is_some() && t > t_out.unwrap() + 5.0 * dt {
            break;
        }
    }
    let st = states(&mut sim);
    let restitution = rel_v(&st) / v;
    (
        restitution,
        t_out.expect("contact ended") - t_in.expect("contact began"),
        t_col,
    )
}

/// Mean and spread of restitution and duration errors over the onset phases.
fn phase_averaged(e: f64, integ: Integrator, with_plane: bool, k: f64) -> (f64, f64, f64, f64) {
    let (mut se, mut st, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
    for p in 0..PHASES {
        let (got_e, dur, t_col) = impact_k(e, integ, with_plane, k, p as f64 / PHASES as f64);
        let err = (got_e - e) / e;
        se += err;
        st += (dur - t_col) / t_col;
        lo = lo.min(err);
        hi = hi.max(err);
    }
    (se / PHASES as f64, st / PHASES as f64, lo, hi)
}

#[test]
fn binary_and_wall_collisions_match_eq_1_14_to_1_16() {
    let mut failures = Vec::new();
    for with_plane in [false, true] {
        for e in [0.05, 0.3, 0.9] {
            for integ in [Integrator::Verlet, Integrator::Gfx] {
                let (err_e, err_t, lo, hi) = phase_averaged(e, integ, with_plane, 50.0);
                println!(
                    "{} ε={e} {integ:?} at t_col/50: restitution {:+.3} % (single impacts {:+.2} … {:+.2} %), duration {:+.3} %",
                    if with_plane { "sphere–plane" } else { "binary" },
                    100.0 * err_e,
                    100.0 * lo,
                    100.0 * hi,
                    100.0 * err_t
                );
                if integ == Integrator::Verlet && (err_e.abs() >= 0.01 || err_t.abs() >= 0.01) {
                    failures.push(format!(
                        "plane={with_plane} ε={e}: restitution {err_e:+.4}, duration {err_t:+.4}"
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn gfx_collision_error_is_first_order_in_dt() {
    // gfx at t_col/50 is measured above; halving dt must roughly halve its restitution error.
    let e = 0.3;
    let err = |k: f64| {
        let v = 0.1;
        let s = scenario(
            material(RHO, KN, e, 0.0),
            material(RHO, KN, e, 0.0),
            vec![particle(
                Vec3::new(0.0, 0.0, 1.05 * R),
                Vec3::new(0.0, 0.0, -v),
                R,
            )],
            vec![plane(Vec3::ZERO, Vec3::Z)],
            None,
            Integrator::Gfx,
            DtSpec::CollisionFraction(k),
        );
        let mut sim = simulation(s);
        let approach = (0.05 * R / v / dt(&sim)) as usize;
        for _ in 0..approach + (3.0 * k) as usize {
            sim.step();
        }
        (states(&mut sim)[0].2.z / v - e).abs()
    };
    let (e50, e100) = (err(50.0), err(100.0));
    println!("gfx restitution error: {e50:.3e} at t_col/50, {e100:.3e} at t_col/100");
    assert!(
        e100 < 0.7 * e50 && e100 > 0.3 * e50,
        "not first order: {e50} {e100}"
    );
}

#[test]
fn oblique_sliding_impact_on_a_plane() {
    // vn = 0.1 m/s, vt = 0.5 m/s, μ = 0.3, ε = 0.9 (little tension at the end of contact): the contact slides throughout, so the tangential
    // impulse is μ times the normal one: Δvt = μ(1+ε)vn and ω = 5 Δvt / (2R).
    let (e, mu, vn, vt) = (0.9, 0.3, 0.1, 0.5);
    let mut p = material(RHO, KN, e, mu);
    p.mu = mu;
    let s = scenario(
        p.clone(),
        p,
        vec![particle(
            Vec3::new(0.0, 0.0, 1.02 * R),
            Vec3::new(vt, 0.0, -vn),
            R,
        )],
        vec![plane(Vec3::ZERO, Vec3::Z)],
        None,
        Integrator::Verlet,
        DtSpec::CollisionFraction(100.0),
    );
    let mut sim = simulation(s);
    for _ in 0..2000 {
        sim.step();
    }
    let st = states(&mut sim)[0];
    let dvt = vt - st.2.x;
    let expect = mu * (1.0 + e) * vn;
    let spin = st.3.y.abs();
    println!(
        "Δvt = {dvt:.6} (expected {expect:.6}), ω = {spin:.4} (expected {:.4})",
        2.5 * dvt / R
    );
    assert!(
        ((dvt - expect) / expect).abs() < 0.02,
        "Δvt {dvt} vs {expect}"
    );
    assert!(((spin - 2.5 * dvt / R) / spin).abs() < 0.02);
    assert!(
        st.3.y > 0.0,
        "spin direction: the floor's friction spins the sphere forward (about +y)"
    );
}

#[test]
fn momentum_is_conserved_in_particle_collisions() {
    // 27 particles on a jittered lattice with random velocities, no walls, no gravity.
    let mut ps = Vec::new();
    let mut k = 0u64;
    for i in 0..3 {
        for j in 0..3 {
            for l in 0..3 {
                k = k
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let f = |s: u32| ((k >> s) & 0xffff) as f64 / 65535.0 - 0.5;
                ps.push(particle(
                    Vec3::new(i as f64, j as f64, l as f64) * 2.05 * R,
                    Vec3::new(f(0), f(16), f(32)) * 0.5,
                    R * (0.8 + 0.4 * (f(48) + 0.5)),
                ));
            }
        }
    }
    let s = scenario(
        material(RHO, KN, 0.5, 0.5),
        material(RHO, KN, 0.5, 0.5),
        ps,
        vec![],
        None,
        Integrator::Verlet,
        DtSpec::CollisionFraction(50.0),
    );
    let mut sim = simulation(s);
    let momentum = |sim: &mut Simulation| {
        let w = sim.world();
        let mut q = w.query::<(
            &powdersim::systems::components::Mass,
            &powdersim::systems::components::Velocity,
        )>();
        q.iter(w).fold(Vec3::ZERO, |acc, (m, v)| acc + m.mass * v.0)
    };
    let p0 = momentum(&mut sim);
    let scale = {
        let w = sim.world();
        let mut q = w.query::<(
            &powdersim::systems::components::Mass,
            &powdersim::systems::components::Velocity,
        )>();
        q.iter(w).map(|(m, v)| m.mass * v.0.length()).sum::<f64>()
    };
    let builds0 = sim
        .world()
        .resource::<powdersim::systems::resources::Counters>()
        .neighbour_builds;
    for _ in 0..3000 {
        sim.step();
    }
    let contacts = sim
        .world()
        .resource::<powdersim::systems::resources::Counters>()
        .max_overlap_ratio;
    let p1 = momentum(&mut sim);
    let drift = (p1 - p0).length() / scale;
    println!("relative momentum change {drift:.3e} (largest overlap ratio {contacts:.3e}, builds {builds0}..)");
    assert!(contacts > 0.0, "the particles must have collided");
    assert!(drift < 1e-13, "momentum drift {drift}");
}

use powdersim::run::Simulation;
