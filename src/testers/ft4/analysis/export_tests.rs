//! Tests of the FT4 export reader and of the energy of the example export.

use super::*;

/// Relative closeness.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// The example export shipped in `scenarios/data/`.
fn example_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/data/ft4_example_export.csv")
}

#[test]
fn example_export_energy_matches_hand_computation() {
    let export = read_ft4_csv(&example_path()).unwrap();
    assert_eq!(export.heights.len(), 22);
    assert!(close(export.heights[0], 0.05505, 1e-12));
    assert!(close(export.torques[21], 4.7e-3, 1e-12));
    let e = export.energy(&HelixMotion::ft4_thesis()).unwrap();
    // Axial: ∫ 0.02 N/mm · d dd over 47 mm = 0.01 · 47² = 22.09 mJ.
    // Torque: ∫ 1e-4 N·m/mm · d · 1e-3 m/mm / (R tan 5°) dd = 1e-7 · 47²/2 / (0.01175 tan 5°) = 107.4425 mJ.
    let want = 0.02209 + 0.10744249164595661;
    assert!(close(e.bfe, want, 1e-9), "{}", e.bfe);
    assert!(close(*e.cumulative.last().unwrap(), want, 1e-9));
    assert_eq!(e.upward, 0.0);
    // Non-negative force and torque: the thesis variant (|F|, |T+T|, eq. 3.7 in radians) agrees.
    assert!(close(e.thesis_bfe, want, 1e-9));
    // Gradient at the last interval (mid-depth 45.825 mm): 0.02·45.825 + 1e-4·45.825·972.77 = 5.3743 mJ/mm.
    let g = e.gradient.last().unwrap();
    let d = 45.825;
    assert!(close(
        g.gradient,
        0.02 * d + 1e-4 * d / (0.01175 * 5f64.to_radians().tan()),
        1e-9
    ));
    assert!(close(g.height, 0.006225, 1e-9));
}

#[test]
fn header_with_units_in_any_order_and_case() {
    let text = "# comment\n\nTORQUE [N·m];force (mN);Height (m);Time (s)\n0,001;2000;0,05;0\n0,002;4000;0,04;1\n";
    let e = parse_ft4_csv(text, "t.csv").unwrap();
    assert_eq!(e.heights, vec![0.05, 0.04]);
    assert_eq!(e.forces, vec![2.0, 4.0]);
    assert_eq!(e.torques, vec![0.001, 0.002]);
    let text = "Height (mm)\tForce (N)\tTorque (mN·m)\n10\t1\t2\n5\t1\t2\n";
    let e = parse_ft4_csv(text, "t.tsv").unwrap();
    assert!(close(e.torques[1], 2e-3, 1e-12) && close(e.heights[1], 5e-3, 1e-12));
}

#[test]
fn headerless_columns_are_height_force_torque() {
    let e = parse_ft4_csv("55.05, 0.1, 2\n\"54.8\", 0.2, 3\n", "x.csv").unwrap();
    assert!(close(e.heights[1], 0.0548, 1e-12));
    assert_eq!(e.forces, vec![0.1, 0.2]);
    assert!(close(e.torques[1], 3e-3, 1e-12));
}

#[test]
fn errors_name_file_line_and_column() {
    let msg = parse_ft4_csv(
        "# c\nHeight (mm),force (N),torque (mNm)\n1,2,3\n1,x,3\n",
        "f.csv",
    )
    .unwrap_err()
    .to_string();
    assert_eq!(msg, "f.csv, line 4, column 2: force 'x' is not a number");
    let msg = parse_ft4_csv("1,2,3\n1,2\n", "g.csv")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("g.csv, line 2, column 3: missing torque"),
        "{msg}"
    );
    let msg = parse_ft4_csv("Height (in),Force (N),Torque (mNm)\n1,2,3\n", "h.csv")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("line 1, column 1") && msg.contains("unknown unit 'in'"),
        "{msg}"
    );
    let msg = parse_ft4_csv("Height (mm),Force (N)\n1,2\n", "i.csv")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("no 'torque' column"), "{msg}");
    assert!(parse_ft4_csv("# only comments\n", "j.csv").is_err());
    assert!(parse_ft4_csv("1,2,3\n", "k.csv")
        .unwrap_err()
        .to_string()
        .contains("at least two"));
    let msg = read_ft4_csv(Path::new("/no/such/file.csv"))
        .unwrap_err()
        .to_string();
    assert!(msg.starts_with("/no/such/file.csv: cannot read"), "{msg}");
}

#[test]
fn samples_get_time_from_axial_speed() {
    let export = Ft4Export {
        heights: vec![0.05, 0.04],
        forces: vec![1.0, 1.0],
        torques: vec![0.0, 0.0],
    };
    let m = HelixMotion::ft4_thesis();
    let s = export.to_samples(&m);
    // 10 mm at 8.71557 mm/s = 1.14737 s.
    assert!(close(
        s[1].time,
        0.01 / (0.1 * 5f64.to_radians().sin()),
        1e-12
    ));
    assert!(close(s[1].omega, 8.51063829787234, 1e-12));
}
