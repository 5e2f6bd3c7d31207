//! Hand-computed checks of the FT4 energy functions; each would fail if a factor were wrong.

use super::*;

/// 5° in radians.
const FIVE_DEG: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// A sample with only the given fields set (force vector = axial force along z).
fn s(time: f64, height: f64, axial_force: f64, torque: f64, omega: f64) -> Ft4Sample {
    Ft4Sample {
        time,
        height,
        axial_force,
        force: DVec3::Z * axial_force,
        torque,
        omega,
    }
}

/// Relative closeness.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn constant_force_2n_over_10mm_is_20mj() {
    // 2 N upward (resisting) while descending from 30 mm to 20 mm, in 1 and in 10 steps.
    for n in [1usize, 10] {
        let samples: Vec<_> = (0..=n)
            .map(|k| s(k as f64, 0.03 - 0.01 * k as f64 / n as f64, 2.0, 0.0, 0.0))
            .collect();
        let e = interval_energies(&samples).unwrap();
        let total: f64 = e.iter().map(|i| i.total()).sum();
        assert!(close(total, 0.020, 1e-12), "{total}");
        assert!(close(
            basic_flowability_energy(&samples).unwrap(),
            0.020,
            1e-12
        ));
        assert!(close(*cumulative_energy(&e).last().unwrap(), 0.020, 1e-12));
    }
}

#[test]
fn trapezoid_of_linear_force() {
    // Force rising 1 N → 3 N over 10 mm down: mean 2 N → 20 mJ (a left-point rule would give 10 mJ).
    let samples = [s(0.0, 0.02, 1.0, 0.0, 0.0), s(1.0, 0.01, 3.0, 0.0, 0.0)];
    assert!(close(
        interval_energies(&samples).unwrap()[0].axial,
        0.020,
        1e-12
    ));
}

#[test]
fn constant_torque_1mnm_at_8_5106_rad_s_for_1s_is_8_5106mj() {
    let samples = [
        s(0.0, 0.03, 0.0, 1e-3, 8.5106),
        s(1.0, 0.03, 0.0, 1e-3, 8.5106),
    ];
    let e = interval_energies(&samples).unwrap();
    assert!(
        close(e[0].rotational, 8.5106e-3, 1e-12),
        "{}",
        e[0].rotational
    );
    assert_eq!(e[0].axial, 0.0);
    // Thesis eq. 3.8 multiplies the angle by cot 5° = 11.430052302761343: 97.27660 mJ.
    let t = thesis_interval_energies(&samples, FIVE_DEG).unwrap();
    assert!(
        close(t[0].rotational, 97.276_603_127_880_7e-3, 1e-12),
        "{}",
        t[0].rotational
    );
    assert!(close(
        t[0].rotational / e[0].rotational,
        11.430052302761343,
        1e-12
    ));
}

#[test]
fn thesis_uses_force_magnitude_and_absolute_torque_sum() {
    // |F| = |(1.5, 0, 2.0)| = 2.5 N over 10 mm → 25 mJ (thesis) vs 2 N axial → 20 mJ (correct).
    let mut a = s(0.0, 0.02, 2.0, -1e-3, 1.0);
    a.force = DVec3::new(1.5, 0.0, 2.0);
    let mut b = s(1.0, 0.01, 2.0, -1e-3, 1.0);
    b.force = a.force;
    let t = thesis_interval_energy(&a, &b, FIVE_DEG);
    let c = interval_energy(&a, &b);
    assert!(close(t.axial, 0.025, 1e-12) && close(c.axial, 0.020, 1e-12));
    // Assisting torque −1 mN·m over 1 rad: correct −1 mJ, thesis +|T|·cot5° = +11.43 mJ.
    assert!(close(c.rotational, -1e-3, 1e-12));
    assert!(close(t.rotational, 11.430052302761343e-3, 1e-12));
}

#[test]
fn upward_traverse_sign_and_specific_energy() {
    // Going up 10 mm against a −2 N (downward, resisting) force: +20 mJ; bed 10 g → SE 2 mJ/g.
    let samples = [s(0.0, 0.01, -2.0, 0.0, 0.0), s(1.0, 0.02, -2.0, 0.0, 0.0)];
    let e = interval_energies(&samples).unwrap();
    assert!(close(e[0].axial, 0.020, 1e-12));
    assert!(close(specific_energy(&samples, 0.010).unwrap(), 2.0, 1e-12));
    assert_eq!(traverse_energy(&samples, &e, Traverse::Down).unwrap(), 0.0);
    // A force pushing the blade up while it rises does negative work.
    let helped = [s(0.0, 0.01, 2.0, 0.0, 0.0), s(1.0, 0.02, 2.0, 0.0, 0.0)];
    assert!(close(
        interval_energies(&helped).unwrap()[0].axial,
        -0.020,
        1e-12
    ));
    assert!(specific_energy(&samples, 0.0).is_err());
}

#[test]
fn bfe_counts_only_downward_intervals() {
    // Down 10 mm at 2 N (20 mJ), dwell with torque (not counted), up 5 mm against −4 N (20 mJ).
    let samples = [
        s(0.0, 0.02, 2.0, 0.0, 0.0),
        s(1.0, 0.01, 2.0, 0.0, 0.0),
        s(2.0, 0.01, 2.0, 1e-3, 1.0),
        s(3.0, 0.015, -4.0, 0.0, 0.0),
    ];
    let e = interval_energies(&samples).unwrap();
    assert!(close(
        traverse_energy(&samples, &e, Traverse::Down).unwrap(),
        0.020,
        1e-12
    ));
    // Dwell: mean torque 0.5 mN·m × mean ω 0.5 rad/s × 1 s = 0.25 mJ.
    assert!(close(e[1].rotational, 0.25e-3, 1e-12));
    assert!(close(e[2].axial, 0.5 * (2.0 - 4.0) * -0.005, 1e-12));
    let cum = cumulative_energy(&e);
    assert_eq!(cum.len(), 4);
    assert_eq!(cum[0], 0.0);
}

#[test]
fn energy_gradient_in_mj_per_mm() {
    // 2 N constant, 30 → 20 → 10 mm: 2 J/m = 2 mJ/mm at mid-heights 25 mm and 15 mm.
    let samples = [
        s(0.0, 0.03, 2.0, 0.0, 0.0),
        s(1.0, 0.02, 2.0, 0.0, 0.0),
        s(2.0, 0.01, 2.0, 0.0, 0.0),
    ];
    let g = energy_gradient(&samples, &interval_energies(&samples).unwrap()).unwrap();
    assert_eq!(g.len(), 2);
    assert!(close(g[0].height, 0.025, 1e-12) && close(g[1].height, 0.015, 1e-12));
    assert!(g.iter().all(|p| close(p.gradient, 2.0, 1e-12)));
    assert!(energy_gradient(&samples, &[]).is_err());
}

#[test]
fn helix_angles_per_height() {
    // 10 mm of travel at R = 11.75 mm, α = 5°: 0.01 / (0.01175 tan 5°) = 9.72770 rad = 557.356°.
    let a = helix_rotation_angle(-0.01, 0.01175, FIVE_DEG);
    assert!(close(a, 9.72770408745646, 1e-12), "{a}");
    let deg = thesis_eq37_angle_degrees(0.01, 0.01175, FIVE_DEG);
    assert!(close(deg, 557.3563885634151, 1e-12), "{deg}");
    assert!(close(deg.to_radians(), a, 1e-12));
    // Speeds: ω / v_axial = 8.5106382 / 8.7155743e-3 = 976.486 rad/m (thesis motion, ω = v/R, v_ax = v sin 5°).
    assert!(close(
        rotation_angle_from_speeds(0.001, 8.5106382, 8.7155743e-3),
        0.9764862196172202,
        1e-9
    ));
    let samples = [s(0.0, 0.02, 0.0, 1e-3, 0.0), s(0.0, 0.01, 0.0, 1e-3, 0.0)];
    let angles = angles_from_heights(&samples, 0.01175, FIVE_DEG).unwrap();
    let e = interval_energies_with_angles(&samples, &angles).unwrap();
    assert!(close(e[0].rotational, 1e-3 * 9.72770408745646, 1e-12));
    let t = thesis_interval_energies_with_angles(&samples, &angles).unwrap();
    assert!(close(t[0].rotational, e[0].rotational, 1e-12));
    assert!(interval_energies_with_angles(&samples, &[]).is_err());
    assert!(angles_from_heights(&samples, 0.01175, 0.0).is_err());
}

#[test]
fn bed_mass_and_bulk_density() {
    // One sphere r = 1 mm, 1000 kg/m³: 4/3 π 1e-9 · 1000 = 4.18879e-6 kg.
    assert!(close(
        bed_mass_of_spheres(&[1e-3], 1000.0).unwrap(),
        4.1887902047863905e-6,
        1e-12
    ));
    // 10 g in a 25 mm vessel to 52 mm: 0.01 / (π 0.0125² 0.052) = 391.766 kg/m³.
    assert!(close(
        conditioned_bulk_density(0.01, 0.025, 0.052).unwrap(),
        391.76601376466544,
        1e-12
    ));
    assert!(conditioned_bulk_density(0.01, 0.0, 0.052).is_err());
    assert!(bed_mass_of_spheres(&[1e-3, -1.0], 1000.0)
        .unwrap_err()
        .to_string()
        .contains("radius 1"));
}

#[test]
fn bad_series_are_errors() {
    assert!(matches!(
        interval_energies(&[]),
        Err(Ft4Error::TooFewSamples { .. })
    ));
    let nan = [
        s(0.0, 0.02, f64::NAN, 0.0, 0.0),
        s(1.0, 0.01, 2.0, 0.0, 0.0),
    ];
    let msg = interval_energies(&nan).unwrap_err().to_string();
    assert!(
        msg.contains("sample 0") && msg.contains("axial_force"),
        "{msg}"
    );
    let back = [s(1.0, 0.02, 2.0, 0.0, 0.0), s(0.5, 0.01, 2.0, 0.0, 0.0)];
    assert!(matches!(
        interval_energies(&back),
        Err(Ft4Error::TimeGoesBack { index: 1, .. })
    ));
    assert!(thesis_interval_energies(&back[..1], FIVE_DEG).is_err());
}
