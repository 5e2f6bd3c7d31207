//! `time.dt: Stable(safety)`: the step from every active contact mode, which mode limits
//! it for the thesis's materials, and the errors for a bad safety factor.

use powdersim::scenario::{self, DtSpec, LoadedScenario, Scenario};
use powdersim::stability::{active_modes, scenario_size_ranges, Mode};
use powdersim::systems::resources::{EpsdParams, Integrator, RollingModel};
use std::path::Path;

/// The thesis's scene (ft4_bfe_5977: ε 0.3, kt = kn, Ct = Cn, μr 0.2, r 0.7–0.9 mm).
fn thesis() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_bfe_5977.ron");
    scenario::load(&path, &[]).unwrap().scenario
}

fn limiting(s: &Scenario) -> Mode {
    let modes = active_modes(s, &scenario_size_ranges(s).unwrap());
    modes.iter().find(|m| m.limiting).unwrap().mode
}

fn stable_dt(s: &Scenario) -> f64 {
    let modes = active_modes(s, &scenario_size_ranges(s).unwrap());
    scenario::time_step(s, None, &modes).unwrap()
}

#[test]
fn stable_parses_from_ron_and_from_a_set() {
    let text =
        include_str!("../scenarios/fill_quick.ron").replace("dt: Fixed(2e-6)", "dt: Stable(0.5)");
    assert!(text.contains("Stable(0.5)"));
    let s = scenario::parse(&text, Path::new("x.ron")).unwrap();
    assert_eq!(s.time.dt, DtSpec::Stable(0.5));
    let set = scenario::apply_overrides(&thesis(), &[r#"time.dt={"Stable":0.25}"#.into()]).unwrap();
    assert_eq!(set.time.dt, DtSpec::Stable(0.25));
}

#[test]
fn the_thesis_materials_are_limited_by_the_tangential_mode_with_spin() {
    let mut s = thesis();
    s.time.dt = DtSpec::Stable(0.5);
    assert_eq!(limiting(&s), Mode::Tangential);
    // by hand: r 0.7 mm, m = 2500·4/3·π·(0.7e-3)³ = 3.5919e-6 kg; ω_t = sqrt(7 kt/m)
    // = 4.4146e5 rad/s; ζ_t = γ(0.3) √3.5 = 0.66949; gfx limit 2(√(1+ζ²) − ζ) = 1.06786;
    // dt = 0.5 · 1.06786 / 4.4146e5 = 1.2095e-6 s
    let dt = stable_dt(&s);
    assert!((dt - 1.2095e-6).abs() < 1e-3 * 1.2095e-6, "{dt}");
    // Verlet's tangential step is shorter (its rate spring is stable to √2 undamped)
    s.physics.integrator = Integrator::Verlet;
    assert_eq!(limiting(&s), Mode::Tangential);
    assert!(stable_dt(&s) < dt);
}

#[test]
fn without_spin_the_normal_and_tangential_modes_allow_almost_the_same_step() {
    // Spin off, kt = kn: ω_t = ω_n for every pair; with Ct = Cn both have ζ = γ = 0.358,
    // and gfx allows 4ζ = 1.431 on the normal spring and 2(√(1+ζ²) − ζ) = 1.408 on the
    // tangential one: the tangential still limits, by 1.6 %.
    let mut s = thesis();
    s.physics.spin = false;
    let modes = active_modes(&s, &scenario_size_ranges(&s).unwrap());
    let dt = |m: Mode| modes.iter().find(|r| r.mode == m).unwrap().dt_allowed;
    assert!((dt(Mode::Normal) / dt(Mode::Tangential) - 1.431 / 1.408).abs() < 2e-3);
    assert_eq!(limiting(&s), Mode::Tangential);
    // a softer tangential spring (kt = kn/2) leaves the normal mode limiting
    for m in s.materials.values_mut() {
        m.kt_over_kn = 0.5;
    }
    assert_eq!(limiting(&s), Mode::Normal);
}

#[test]
fn a_stiff_epsd_spring_limits_the_step() {
    let mut s = thesis();
    s.physics.rolling_model = RollingModel::Epsd(EpsdParams::default());
    let modes = active_modes(&s, &scenario_size_ranges(&s).unwrap());
    assert!(modes.iter().any(|m| m.mode == Mode::Rolling));
    assert_eq!(limiting(&s), Mode::Tangential);
    s.physics.rolling_model = RollingModel::Epsd(EpsdParams {
        stiffness_factor: 500.0,
        damping_ratio: 0.3,
    });
    assert_eq!(limiting(&s), Mode::Rolling);
    // by hand, the stiffest pair is a 0.7 mm sphere on a wall: kr = 500 kn μr² R² =
    // 0.98 N·m/rad, I = 2/5 m R² = 7.0401e-13 kg·m², ω_r = sqrt(kr/I) = 1.1798e6 rad/s,
    // ζ = 0.3 √3.5 = 0.56125
    let r = modes_of(&s)
        .into_iter()
        .find(|m| m.mode == Mode::Rolling)
        .unwrap();
    let (m, rad) = (
        2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.7e-3f64.powi(3),
        0.7e-3,
    );
    let kr = 500.0 * 1e5 * 0.04 * rad * rad;
    let w = (kr / (0.4 * m * rad * rad)).sqrt();
    assert!((r.omega / w - 1.0).abs() < 1e-12, "{} vs {w}", r.omega);
    assert!((w / 1.1798e6 - 1.0).abs() < 1e-4, "{w}");
    assert!((r.damping_ratio - 0.3 * 3.5f64.sqrt()).abs() < 1e-12);
    assert!(r.pair.contains("wall"), "{}", r.pair);
    // the rolling mode is off without rolling resistance, or with constant torque
    s.physics.rolling_resistance = false;
    assert!(modes_of(&s).iter().all(|m| m.mode != Mode::Rolling));
}

fn modes_of(s: &Scenario) -> Vec<powdersim::stability::ModeReport> {
    active_modes(s, &scenario_size_ranges(s).unwrap())
}

#[test]
fn cohesion_adds_a_softer_normal_mode() {
    let mut s = thesis();
    s.physics.cohesion = true;
    for m in s.materials.values_mut() {
        m.kc_n = -1000.0;
    }
    let modes = modes_of(&s);
    let get = |k: Mode| modes.iter().find(|m| m.mode == k).unwrap();
    let (n, c) = (get(Mode::Normal), get(Mode::Cohesive));
    assert!((c.omega / n.omega - (99000.0f64 / 1e5).sqrt()).abs() < 1e-9);
    assert!(c.dt_allowed > n.dt_allowed && !c.limiting);
}

#[test]
fn a_bad_safety_factor_is_an_error_naming_time_dt() {
    for bad in [0.0, -1.0, f64::NAN, 1.5, f64::INFINITY] {
        let mut s = thesis();
        s.time.dt = DtSpec::Stable(bad);
        let problems = scenario::validate(&s);
        assert!(
            problems
                .iter()
                .any(|p| p.starts_with("time.dt: Stable(") && p.contains("(0, 1]")),
            "{bad}: {problems:?}"
        );
    }
    let mut s = thesis();
    s.time.dt = DtSpec::Stable(1.0);
    assert!(scenario::validate(&s).is_empty());
}

#[test]
fn gfx_with_undamped_contacts_has_no_stable_step_and_says_so() {
    let mut s = thesis();
    for m in s.materials.values_mut() {
        m.restitution = 1.0;
    }
    s.time.dt = DtSpec::Stable(0.5);
    let e = scenario::time_step(&s, None, &modes_of(&s))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("time.dt: Stable(0.5)") && e.contains("Verlet"),
        "{e}"
    );
    s.physics.integrator = Integrator::Verlet;
    assert!(scenario::time_step(&s, None, &modes_of(&s)).is_ok());
    // check reports it as an error, and prints the modes
    let r = powdersim::check::check(&LoadedScenario {
        scenario: s,
        path: "t.ron".into(),
    });
    assert!(r.errors.is_empty(), "{:?}", r.errors);
    assert!(!r.modes.is_empty() && r.modes.iter().filter(|m| m.limiting).count() == 1);
}

#[test]
fn check_prints_the_mode_table_and_its_json_carries_it() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        include_str!("../scenarios/ft4_bfe_5977.ron").replace("dt: Fixed(2e-6)", "dt: Stable(0.5)");
    let p = dir.path().join("s.ron");
    std::fs::write(&p, text).unwrap();
    let run = |json: bool| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_powdersim"));
        c.arg("check").arg(&p);
        if json {
            c.arg("--json");
        }
        let out = c.output().unwrap();
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let text = run(false);
    assert!(
        text.contains("tangential") && text.contains("<- limits") && text.contains("ω (rad/s)"),
        "{text}"
    );
    assert!(!text.contains("warning: time.dt"), "{text}");
    let json: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let modes = json["modes"].as_array().unwrap();
    assert!(
        modes
            .iter()
            .any(|m| m["mode"] == "Tangential" && m["limiting"] == true),
        "{modes:?}"
    );
    assert!(modes
        .iter()
        .all(|m| m["omega"].as_f64().unwrap() > 0.0 && m["dt_allowed"].is_number()));
}
