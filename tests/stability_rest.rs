//! A resting bed over 1e6 steps (stability suite, issue 7): without spin it stays at
//! rest to round-off; with spin it comes to rest only when the time step resolves the
//! closed contacts' tangential–rotational mode, which `check` now warns about.

mod common;
use common::*;
use powdersim::run::{RunOptions, Simulation};
use powdersim::scenario::*;
use powdersim::systems::fill::{FillRegion, RadiusDistribution};
use powdersim::systems::resources::{Counters, EpsdParams, Integrator, RollingModel};
use powdersim::systems::Vec3;

/// The time step of the scenarios (fill_quick, bench, the thesis-size FT4 runs) for
/// particles of r 0.7–0.9 mm, ρ 2500 kg/m³, kn 1e5 N/m.
const DEFAULT_DT: f64 = 2e-6;

/// What a settled 60-particle bed did over the measured steps.
struct Rest {
    /// Largest particle speed seen (every 1000 steps), m/s.
    vmax: f64,
    /// Centre-of-mass displacement over the measured steps, m.
    drift: Vec3,
    /// Mean kinetic energy per particle at the end, J.
    kinetic_energy: f64,
    /// The warnings `check` gives the scenario.
    warnings: Vec<String>,
}

/// Pours 60 spheres (r 0.7–0.9 mm) into a 7 mm cylinder, settles them for up to
/// `settle_time`, then steps `steps` more with gfx at `dt`.
fn resting_bed(dt: DtSpec, spin: bool, steps: u32, settle_time: f64) -> Rest {
    resting_bed_with(dt, spin, steps, settle_time, None)
}

/// [`resting_bed`] with rolling resistance μr = 0.2 by `rolling` when given.
fn resting_bed_with(
    dt: DtSpec,
    spin: bool,
    steps: u32,
    settle_time: f64,
    rolling: Option<RollingModel>,
) -> Rest {
    let mut m = material(2500.0, 1e5, 0.3, 0.75);
    m.mu_r = if rolling.is_some() { 0.2 } else { 0.0 };
    let cylinder = WallSpec {
        name: "cylinder".into(),
        material: "w".into(),
        shape: WallShape::CylinderInside {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            radius: 3.5e-3,
            height: 0.03,
        },
        pose: Default::default(),
        motion: Default::default(),
        after_fill: false,
    };
    let mut s = scenario(
        m.clone(),
        m,
        vec![],
        vec![plane(Vec3::ZERO, Vec3::Z), cylinder],
        Some(Vec3::new(0.0, 0.0, -9.81)),
        Integrator::Gfx,
        dt,
    );
    s.physics.spin = spin;
    if let Some(model) = rolling {
        s.physics.rolling_resistance = true;
        s.physics.rolling_model = model;
    }
    let settle = SettleSpec {
        mean_kinetic_energy: 1e-14,
        max_time: settle_time,
        min_time: 0.1,
        check_interval: 0.005,
        ..Default::default()
    };
    s.particles = ParticleSource::Fill(FillSpec {
        region: FillRegion::Cylinder {
            base: Vec3::new(0.0, 0.0, 0.001),
            radius: 3.4e-3,
            height: 0.025,
        },
        count: 60,
        radius: RadiusDistribution::Uniform {
            min: 0.7e-3,
            max: 0.9e-3,
        },
        material: "p".into(),
        velocity: Vec3::new(0.0, 0.0, -0.1),
        group: 0,
        settle,
        split_height: None,
    });
    let loaded = LoadedScenario {
        scenario: s,
        path: "t.ron".into(),
    };
    let warnings = powdersim::check::check(&loaded).warnings;
    let mut sim = Simulation::new(loaded).unwrap();
    let opts = RunOptions {
        out: std::env::temp_dir(),
        progress: false,
        interrupt: Default::default(),
    };
    let settled = sim.settle(&settle, &opts);
    let (ended, t_settle, ke) = (
        settled.ended_by.name(),
        settled.time,
        settled.mean_kinetic_energy,
    );
    let com = |sim: &mut Simulation| {
        let st = states(sim);
        st.iter().map(|s| s.1).sum::<Vec3>() / st.len() as f64
    };
    let c0 = com(&mut sim);
    let mut vmax = 0.0f64;
    for step in 1..=steps {
        sim.step();
        if step % 1000 == 0 {
            let st = states(&mut sim);
            assert!(st.iter().all(|s| s.1.is_finite() && s.2.is_finite()));
            vmax = st.iter().map(|s| s.2.length()).fold(vmax, f64::max);
        }
    }
    let drift = com(&mut sim) - c0;
    let kinetic_energy = sim.mean_kinetic_energy();
    println!(
        "dt {dt:?}, spin {spin}: settled by {ended} after {t_settle:.3} s (mean KE {ke:.2e} J); \
         over {steps} steps the largest speed is {vmax:.3e} m/s, the centre of mass moved {drift:?} m, \
         mean kinetic energy at the end {kinetic_energy:.3e} J"
    );
    assert_eq!(
        states(&mut sim).len(),
        60,
        "no particle may leave the cylinder"
    );
    assert_eq!(sim.world().resource::<Counters>().particles_lost, 0);
    Rest {
        vmax,
        drift,
        kinetic_energy,
        warnings,
    }
}

fn warns_about_resting_contacts(w: &[String]) -> bool {
    w.iter()
        .any(|w| w.contains("a bed at rest") && w.contains("ω_t·dt"))
}

#[test]
fn a_resting_bed_does_not_creep_over_a_million_steps() {
    // Spin off, dt = 2e-6 s: ω_t·dt = 0.47 for the smallest pair, below half its limit (0.70).
    // Round-off level: a centre at |x| ≤ L = 0.03 m is known to an ulp, L·2⁻⁵² =
    // 6.7e-18 m; a contact whose overlap is off by an ulp rings at ω_n = sqrt(2 kn / m)
    // = 2.4e5 rad/s (r 0.7 mm) with a speed of ω_n·ulp = 1.6e-12 m/s. The largest speed
    // must stay below ten times that, and the centre of mass must not move by more than
    // that speed for the whole 2 s: 3e-12 m. Measured: 1.8e-13 m/s and 1.3e-16 m.
    let r = resting_bed(DtSpec::Fixed(DEFAULT_DT), false, 1_000_000, 0.4);
    let (m_min, ulp) = (
        2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.7e-3f64.powi(3),
        0.03 * f64::EPSILON,
    );
    let level = (2.0 * 1e5 / m_min).sqrt() * ulp;
    assert!(
        !warns_about_resting_contacts(&r.warnings),
        "{:?}",
        r.warnings
    );
    assert!(
        r.vmax < 10.0 * level,
        "{} m/s creeps beyond 10 × {level:.2e} m/s",
        r.vmax
    );
    assert!(r.drift.length() < level * 1e6 * DEFAULT_DT, "{:?}", r.drift);
}

#[test]
fn a_resting_bed_with_spin_needs_the_tangential_step_that_check_asks_for() {
    // With spin the stiffest closed-contact mode is √3.5 times faster: at dt = 2e-6 s
    // ω_t·dt = 0.88 and the bed never comes to rest (measured over 1e6 steps: speeds
    // 2e-4 to 3e-2 m/s, the centre of mass sinking 61 µm as the bed compacts); `check`
    // warns. At the dt it advises, time.dt: Stable(0.5) (1.2095e-6 s: half the pair's
    // tangential limit 1.068/ω_t, ω_t·dt 0.53), the bed holds still; what moves is a
    // sphere rolling freely along the floor (μr = 0), so only the height is asserted.
    let coarse = resting_bed(DtSpec::Fixed(DEFAULT_DT), true, 100_000, 0.4);
    assert!(
        warns_about_resting_contacts(&coarse.warnings),
        "{:?}",
        coarse.warnings
    );
    assert!(
        coarse.drift.z < -1e-7,
        "the bed was expected to compact: {:?}",
        coarse.drift
    );
    let fine = resting_bed(DtSpec::Stable(0.5), true, 100_000, 0.4);
    assert!(
        !warns_about_resting_contacts(&fine.warnings),
        "{:?}",
        fine.warnings
    );
    assert!(fine.drift.z.abs() < 1e-9, "{:?}", fine.drift);
}

#[test]
fn a_resting_bed_with_epsd_rolling_comes_to_rest() {
    // Spin on and EPSD rolling resistance (μr 0.2, ηr 0.3): at a dt that resolves the
    // tangential–rotational mode (Stable(0.5), 1.21e-6 s) the kinetic energy decays to
    // round-off (measured 2.6e-36 J per particle, drift 1e-12 m over 2e5 steps); at the
    // thesis's 2e-6 s (ω_t·dt 0.88) the figure is printed (measured 4.4e-14 J, speeds
    // up to 3.4e-2 m/s, the bed sinking 29 µm over the 2e5 steps).
    let epsd = Some(RollingModel::Epsd(EpsdParams::default()));
    let fine = resting_bed_with(DtSpec::Stable(0.5), true, 200_000, 0.4, epsd);
    let coarse = resting_bed_with(DtSpec::Fixed(DEFAULT_DT), true, 200_000, 0.4, epsd);
    println!(
        "EPSD bed: mean kinetic energy {:.3e} J at Stable(0.5) (1.21e-6 s), {:.3e} J at 2e-6 s",
        fine.kinetic_energy, coarse.kinetic_energy
    );
    assert!(fine.kinetic_energy < 1e-25, "{:.3e} J", fine.kinetic_energy);
    assert!(fine.drift.length() < 1e-9, "{:?}", fine.drift);
}
