//! The stability limits of each contact mode under each integrator, measured on the
//! engine (issue 13, item 2): one sphere (r 1 mm, ρ 2500 kg/m³, kn 1e5 N/m) resting on
//! a plane under gravity, one mode excited with a small kick, and its amplitude
//! followed over 4000 steps. `measure_limits` (ignored; run with
//! `cargo test --release -p powdersim --test stability_limits -- --ignored --nocapture`)
//! bisects ω·dt to the edge of growth and prints it beside the model of
//! `powdersim::stability::limits`; the other tests check that at 0.9× the model's limit
//! the mode does not grow and at 1.1× it does.

mod common;
use common::*;
use powdersim::run::Simulation;
use powdersim::scenario::*;
use powdersim::stability::limits::{stability_limit, SpringKind};
use powdersim::stability::modes;
use powdersim::systems::resources::{EpsdParams, Integrator, RollingModel};
use powdersim::systems::Vec3;

const R: f64 = 1e-3;
const RHO: f64 = 2500.0;
const KN: f64 = 1e5;
const G: f64 = 9.81;
/// Rolling resistance of the rolling cases: large, so that the rolling mode (ω_r =
/// 2.3e5 rad/s) is 2.4 times faster than the normal one and the normal mode stays below
/// its own limit wherever the rolling one is measured.
const MU_R: f64 = 1.0;
/// Steps per checking run and per measuring run, and the length of the windows whose
/// largest amplitudes are compared.
const STEPS: usize = 4000;
const MEASURE_STEPS: usize = 20000;
const WINDOW: usize = 400;
/// Amplitude growth over a run that counts as unstable: 4× is beyond what the largest
/// sample of a window can vary by for a bounded mode sampled near a 1:3 or 1:4
/// resonance (ω·dt ≈ √3, √2), where a window sees only a few points of the orbit.
const GROWTH: f64 = 4.0;

/// Which mode a case excites.
#[derive(Clone, Copy, Debug)]
enum Excite {
    /// A downward kick of 1e-8 m/s: the normal spring (with `kc_n`, the cohesive one).
    Normal,
    /// A sideways kick of 1e-6 m/s on a contact that never slides (μ = 1e6): the
    /// tangential–rotational mode (translation only without spin).
    Tangential,
    /// A spin of 1e-5 rad/s about a horizontal axis on a frictionless plane with the
    /// EPSD rolling spring (factor 2.25, μr = [`MU_R`]): the free-spin rolling mode.
    Rolling,
}

/// One measurement case.
#[derive(Clone, Copy, Debug)]
struct Case {
    integrator: Integrator,
    excite: Excite,
    restitution: f64,
    ct_over_cn: f64,
    kt_over_kn: f64,
    spin: bool,
    /// EPSD damping ratio ηr (rolling cases).
    eta_r: f64,
    /// Cohesive spring kc,n, N/m (0: no cohesion).
    kc_n: f64,
}

impl Case {
    fn new(integrator: Integrator, excite: Excite) -> Case {
        Case {
            integrator,
            excite,
            restitution: 0.3,
            ct_over_cn: 0.0,
            kt_over_kn: 1.0,
            spin: true,
            eta_r: 0.0,
            kc_n: 0.0,
        }
    }

    fn mass(&self) -> f64 {
        RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
    }

    /// (ω, ζ, spring kind) of the excited mode, from the mode functions.
    fn mode(&self) -> (f64, f64, SpringKind) {
        let (m, inf) = (self.mass(), f64::INFINITY);
        let i = modes::sphere_inertia(m, R);
        let gamma = modes::normal_damping_ratio(self.restitution);
        match self.excite {
            Excite::Normal if self.kc_n < 0.0 => (
                modes::cohesive_frequency(KN, self.kc_n, m, inf),
                modes::cohesive_damping_ratio(gamma, KN, self.kc_n),
                SpringKind::Position,
            ),
            Excite::Normal => (
                modes::normal_frequency(KN, m, inf),
                gamma,
                SpringKind::Position,
            ),
            Excite::Tangential => {
                let kt = self.kt_over_kn * KN;
                let w = modes::tangential_frequency(kt, (m, R, i), (inf, inf, inf), self.spin);
                let wn = modes::normal_frequency(KN, m, inf);
                (
                    w,
                    modes::tangential_damping_ratio(self.ct_over_cn, gamma, KN, kt, w, wn),
                    SpringKind::Rate,
                )
            }
            Excite::Rolling => {
                let kr = powdersim::systems::contact::epsd::rolling_stiffness(2.25, KN, MU_R, R);
                (
                    modes::rolling_frequency(kr, i, inf),
                    modes::rolling_damping_ratio(self.eta_r, i + m * R * R, i, inf),
                    SpringKind::Rolling,
                )
            }
        }
    }

    /// The model's limit on ω·dt.
    fn model_limit(&self) -> f64 {
        let (_, zeta, kind) = self.mode();
        stability_limit(self.integrator, kind, zeta)
    }

    fn simulation(&self, dt: f64) -> Simulation {
        let mut m = material(RHO, KN, self.restitution, 1e6);
        m.ct_over_cn = self.ct_over_cn;
        m.kt_over_kn = self.kt_over_kn;
        m.kc_n = self.kc_n;
        if let Excite::Rolling = self.excite {
            m.mu = 0.0;
            m.mu_r = MU_R;
        }
        let overlap = self.mass() * G / (KN + self.kc_n);
        let mut p = particle(Vec3::new(0.0, 0.0, R - overlap), Vec3::ZERO, R);
        match self.excite {
            Excite::Normal => p.velocity = Vec3::new(0.0, 0.0, -1e-8),
            Excite::Tangential => p.velocity = Vec3::new(1e-6, 0.0, 0.0),
            Excite::Rolling => p.angular_velocity = Vec3::new(0.0, 1e-5, 0.0),
        }
        let mut s = scenario(
            m.clone(),
            m,
            vec![p],
            vec![plane(Vec3::ZERO, Vec3::Z)],
            Some(Vec3::new(0.0, 0.0, -G)),
            self.integrator,
            DtSpec::Fixed(dt),
        );
        s.physics.spin = self.spin;
        s.physics.cohesion = self.kc_n < 0.0;
        if let Excite::Rolling = self.excite {
            s.physics.rolling_resistance = true;
            s.physics.rolling_model = RollingModel::Epsd(EpsdParams {
                stiffness_factor: 2.25,
                damping_ratio: self.eta_r,
            });
        }
        simulation(s)
    }

    /// Squared amplitude of the excited mode in a state (normal: ω² (z − z_eq)² + v²;
    /// tangential: the contact's slip speed²; rolling: spin²).
    fn amplitude2(&self, x: Vec3, v: Vec3, w: Vec3) -> f64 {
        match self.excite {
            Excite::Normal => {
                let (omega, _, _) = self.mode();
                let z_eq = R - self.mass() * G / (KN + self.kc_n);
                (omega * (x.z - z_eq)).powi(2) + v.z * v.z
            }
            Excite::Tangential => (v.x - R * w.y).powi(2) + (v.y + R * w.x).powi(2),
            Excite::Rolling => w.x * w.x + w.y * w.y,
        }
    }

    /// Measured amplitude growth per step at ω·dt = `q`: the ratio of the largest
    /// amplitude in the last window to that in the first, to the power 1/steps between
    /// them. A mode that falls a millionfold counts as decaying (0.0); one that grows a
    /// thousandfold (long before its contact opens or its spring saturates) as growing
    /// at the rate so far.
    fn growth(&self, q: f64, steps: usize) -> f64 {
        let (omega, _, _) = self.mode();
        let mut sim = self.simulation(q / omega);
        let st = &states(&mut sim)[0];
        let start = self.amplitude2(st.1, st.2, st.3);
        let (mut first, mut window) = (0.0f64, 0.0f64);
        for step in 1..=steps {
            sim.step();
            let st = &states(&mut sim)[0];
            let a2 = self.amplitude2(st.1, st.2, st.3);
            assert!(
                a2.is_finite(),
                "{self:?} at q {q}: not finite at step {step}"
            );
            if a2 > 1e6 * start {
                return (a2 / start).sqrt().powf(1.0 / step as f64);
            }
            window = window.max(a2);
            if step % WINDOW == 0 {
                if window < 1e-12 * start {
                    return 0.0;
                }
                if step == WINDOW {
                    first = window;
                } else if step == steps {
                    return (window / first).sqrt().powf(1.0 / (steps - WINDOW) as f64);
                }
                window = 0.0;
            }
        }
        unreachable!("STEPS is a multiple of WINDOW")
    }

    /// Whether the mode grows by [`GROWTH`] over a run of `steps`.
    fn grows(&self, q: f64, steps: usize) -> bool {
        self.growth(q, steps) > GROWTH.powf(1.0 / (steps - WINDOW) as f64)
    }
}

/// The cases measured: each mode under each integrator, undamped and damped.
fn cases() -> Vec<(&'static str, Case)> {
    use Excite::*;
    use Integrator::{Gfx, Verlet};
    let c = Case::new;
    vec![
        ("normal, ε 0.3", c(Gfx, Normal)),
        (
            "normal, ε 0.75",
            Case {
                restitution: 0.75,
                ..c(Gfx, Normal)
            },
        ),
        (
            "normal, ε 1",
            Case {
                restitution: 1.0,
                ..c(Verlet, Normal)
            },
        ),
        ("normal, ε 0.3", c(Verlet, Normal)),
        (
            "cohesive normal, kc,n −5e4, ε 0.3",
            Case {
                kc_n: -5e4,
                ..c(Gfx, Normal)
            },
        ),
        (
            "cohesive normal, kc,n −5e4, ε 0.3",
            Case {
                kc_n: -5e4,
                ..c(Verlet, Normal)
            },
        ),
        ("tangential–rotational, undamped", c(Gfx, Tangential)),
        ("tangential–rotational, undamped", c(Verlet, Tangential)),
        (
            "tangential–rotational, Ct = Cn, ε 0.3",
            Case {
                ct_over_cn: 1.0,
                ..c(Gfx, Tangential)
            },
        ),
        (
            "tangential–rotational, Ct = Cn, ε 0.3",
            Case {
                ct_over_cn: 1.0,
                ..c(Verlet, Tangential)
            },
        ),
        // kt = 4 kn keeps the normal mode (ω_n = ω_t/2) below its own limit
        (
            "tangential, spin off, kt = 4 kn, undamped",
            Case {
                spin: false,
                kt_over_kn: 4.0,
                ..c(Gfx, Tangential)
            },
        ),
        (
            "tangential, spin off, kt = 4 kn, undamped",
            Case {
                spin: false,
                kt_over_kn: 4.0,
                ..c(Verlet, Tangential)
            },
        ),
        ("rolling EPSD, ηr 0", c(Gfx, Rolling)),
        ("rolling EPSD, ηr 0", c(Verlet, Rolling)),
        (
            "rolling EPSD, ηr 0.3",
            Case {
                eta_r: 0.3,
                ..c(Gfx, Rolling)
            },
        ),
        (
            "rolling EPSD, ηr 0.3",
            Case {
                eta_r: 0.3,
                ..c(Verlet, Rolling)
            },
        ),
    ]
}

/// Bisects ω·dt between a stable and a growing step.
fn measured_limit(case: &Case) -> f64 {
    let (mut lo, mut hi) = (0.02, 3.5);
    if case.grows(lo, MEASURE_STEPS) {
        return 0.0;
    }
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        if case.grows(mid, MEASURE_STEPS) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
#[ignore = "measurement: prints the limits (about a minute in release)"]
fn measure_limits() {
    println!("| mode | integrator | ζ | measured ω·dt limit | model |");
    println!("|---|---|---|---|---|");
    for (name, case) in cases() {
        let (_, zeta, _) = case.mode();
        println!(
            "| {name} | {:?} | {zeta:.3} | {:.3} | {:.3} |",
            case.integrator,
            measured_limit(&case),
            case.model_limit()
        );
    }
    // gfx on an undamped normal spring: no stable step
    let undamped = Case {
        restitution: 1.0,
        ..Case::new(Integrator::Gfx, Excite::Normal)
    };
    println!(
        "| normal, ε 1 | Gfx | 0 | {:.3} | {:.3} |",
        measured_limit(&undamped),
        undamped.model_limit()
    );
}

#[test]
fn every_mode_is_bounded_below_its_limit_and_grows_above_it() {
    for (name, case) in cases() {
        let limit = case.model_limit();
        assert!(limit > 0.1, "{name}: {limit}");
        let (below, above) = (
            case.growth(0.9 * limit, STEPS),
            case.growth(1.1 * limit, STEPS),
        );
        println!("{name}, {:?}: limit {limit:.3}, growth per step {below:.6} at 0.9×, {above:.6} at 1.1×", case.integrator);
        assert!(
            !case.grows(0.9 * limit, STEPS),
            "{name} {:?}: grows at 0.9 × {limit}: {below}",
            case.integrator
        );
        assert!(
            case.grows(1.1 * limit, STEPS),
            "{name} {:?}: bounded at 1.1 × {limit}: {above}",
            case.integrator
        );
    }
}

#[test]
fn gfx_gains_energy_on_an_undamped_normal_spring_at_any_step() {
    let case = Case {
        restitution: 1.0,
        ..Case::new(Integrator::Gfx, Excite::Normal)
    };
    assert_eq!(case.model_limit(), 0.0);
    // the model: sqrt(1 + q²/2) per step
    for q in [0.05, 0.2] {
        let g = case.growth(q, STEPS);
        let expect = (1.0 + 0.5 * q * q).sqrt();
        assert!(
            (g - expect).abs() < 0.05 * (expect - 1.0),
            "q {q}: {g} vs {expect}"
        );
    }
}
