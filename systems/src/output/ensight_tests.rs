//! Tests of the EnSight 6 writers against the spec's fixed-width layout.

use super::*;
use glam::DVec3;

/// Parses a line of consecutive 12-character real fields, as EnSight and VTK read them.
fn fields12(line: &str) -> Vec<f64> {
    assert_eq!(
        line.len() % 12,
        0,
        "line '{line}' is not a whole number of 12-char fields"
    );
    (0..line.len() / 12)
        .map(|k| line[12 * k..12 * k + 12].trim().parse().unwrap())
        .collect()
}

#[test]
fn e12_5_is_twelve_characters_with_two_digit_signed_exponent() {
    let cases = [
        (0.0, " 0.00000e+00"),
        (1.0, " 1.00000e+00"),
        (-1.23456e-4, "-1.23456e-04"),
        (123456.7, " 1.23457e+05"),
        (9.999996, " 1.00000e+01"),
        (-9.87654e99, "-9.87654e+99"),
        (1e-120, " 0.00000e+00"),
    ];
    for (x, want) in cases {
        assert_eq!(e12_5(x).unwrap(), want, "x = {x:e}");
    }
    assert!(e12_5(1e100).is_err());
    assert!(e12_5(f64::NAN).is_err());
    assert!(e12_5(f64::INFINITY).is_err());
}

#[test]
fn scalar_file_has_six_values_per_line() {
    let values: Vec<f64> = (0..13).map(|i| i as f64 * 0.5 - 2.0).collect();
    let text = scalar_per_node_text("particle radius [m]", &values).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 3);
    assert_eq!(lines[0], "particle radius [m]");
    assert_eq!(
        [lines[1].len(), lines[2].len(), lines[3].len()],
        [72, 72, 12]
    );
    let back: Vec<f64> = lines[1..].iter().flat_map(|l| fields12(l)).collect();
    assert_eq!(back, values);
    // Exactly six lines' worth: no partial trailing line.
    let six = scalar_per_node_text("d", &values[..6]).unwrap();
    assert_eq!(six.lines().count(), 2);
}

#[test]
fn vector_file_interleaves_components_two_vectors_per_line() {
    let v = [
        DVec3::new(1.0, 2.0, 3.0),
        DVec3::new(-4.0, 5.0, -6.0),
        DVec3::new(7e-3, 8e3, 9.0),
    ];
    let text = vector_per_node_text("particle velocity [m/s]", &v).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(fields12(lines[1]), vec![1.0, 2.0, 3.0, -4.0, 5.0, -6.0]);
    assert_eq!(fields12(lines[2]), vec![7e-3, 8e3, 9.0]);
}

#[test]
fn measured_file_layout() {
    let p = [DVec3::new(0.001, -0.002, 0.0525), DVec3::new(1.0, 2.0, 3.0)];
    let text = measured_positions_text("time 0.05 s", &p).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time 0.05 s");
    assert_eq!(lines[1], "particle coordinates");
    assert_eq!(lines[2], "       2");
    assert_eq!(lines.len(), 5);
    for (i, l) in lines[3..].iter().enumerate() {
        assert_eq!(l.len(), 8 + 36);
        assert_eq!(l[..8].trim().parse::<usize>().unwrap(), i);
        assert_eq!(fields12(&l[8..]), p[i].to_array().to_vec());
    }
}

#[test]
fn geometry_file_layout_with_two_tria3_parts() {
    let a = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let b = [
        DVec3::Z,
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
        DVec3::ONE,
    ];
    let empty = MeshFrame {
        name: "nothing",
        vertices: &[],
        triangles: &[],
    };
    let meshes = [
        MeshFrame {
            name: "vessel",
            vertices: &a,
            triangles: &[[0, 1, 2]],
        },
        empty,
        MeshFrame {
            name: "blade",
            vertices: &b,
            triangles: &[[0, 1, 2], [1, 3, 2]],
        },
    ];
    let text = geometry_text("time 0 s", &meshes).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head = [
        "EnSight 6 geometry written by powdersim",
        "time 0 s",
        "node id assign",
        "element id assign",
        "coordinates",
        "       7",
    ];
    assert_eq!(lines[..6], head);
    for l in &lines[6..13] {
        assert_eq!(l.len(), 36, "coordinate line '{l}'");
    }
    assert_eq!(fields12(lines[6 + 3]), vec![0.0, 0.0, 1.0]);
    let rest = [
        "part       1",
        "vessel",
        "tria3",
        "       1",
        "       1       2       3",
        "part       2",
        "blade",
        "tria3",
        "       2",
        "       4       5       6",
        "       5       7       6",
    ];
    assert_eq!(lines[13..], rest);
}

#[test]
fn geometry_rejects_bad_names_and_indices() {
    let a = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let long = "x".repeat(80);
    let m = [MeshFrame {
        name: &long,
        vertices: &a,
        triangles: &[[0, 1, 2]],
    }];
    assert!(geometry_text("d", &m)
        .unwrap_err()
        .to_string()
        .contains("79"));
    let m = [MeshFrame {
        name: "v",
        vertices: &a,
        triangles: &[[0, 1, 3]],
    }];
    assert!(geometry_text("d", &m)
        .unwrap_err()
        .to_string()
        .contains("vertex 3"));
    assert!(geometry_text("two\nlines", &[]).is_err());
}

#[test]
fn case_file_matches_thesis_layout() {
    let text = case_text("output", 4, 1, &[0.0, 0.05, 0.1]);
    let want = "\
FORMAT
type: ensight

GEOMETRY
model: 1 output/geometry_****.geo
measured: 1 output/particle_****.pos

VARIABLE
scalar per measured node: 1 radius output/particle_****.rad
scalar per measured node: 1 colour output/particle_****.col
scalar per measured node: 1 spin output/particle_****.spn
scalar per measured node: 1 force_n output/particle_****.frn
vector per measured node: 1 velocity output/particle_****.vel

TIME
time set: 1
number of steps: 3
filename start number: 1
filename increment: 1
time values:
0.0
0.05
0.1
";
    assert!(text.starts_with('#'));
    assert!(text.ends_with(want), "{text}");
}

/// Owned data of a two-particle frame.
struct Data {
    pos: Vec<DVec3>,
    rad: Vec<f64>,
    vel: Vec<DVec3>,
    spin: Vec<DVec3>,
    fnorm: Vec<f64>,
    group: Vec<u32>,
    ids: Vec<u64>,
}

/// Two particles with a known spin magnitude (5 rad/s) and colours.
fn frame_data() -> Data {
    Data {
        pos: vec![DVec3::new(0.0, 0.0, 0.01), DVec3::new(0.002, 0.0, 0.01)],
        rad: vec![7e-4, 9e-4],
        vel: vec![DVec3::X, DVec3::NEG_Z],
        spin: vec![DVec3::new(3.0, 4.0, 0.0), DVec3::ZERO],
        fnorm: vec![0.5, 0.25],
        group: vec![0, 7],
        ids: vec![1, 2],
    }
}

#[test]
fn series_writes_step_files_and_rewrites_case() {
    let dir = tempfile::tempdir().unwrap();
    let mut series = EnsightSeries::new(dir.path(), "ensight.case").unwrap();
    let Data {
        pos,
        rad,
        vel,
        spin,
        fnorm,
        group,
        ids,
    } = frame_data();
    let frame = ParticleFrame {
        positions: &pos,
        radii: &rad,
        velocities: &vel,
        angular_velocities: &spin,
        normal_force: &fnorm,
        material: &group,
        group: &group,
        ids: &ids,
    };
    let v = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let walls = [MeshFrame {
        name: "vessel",
        vertices: &v,
        triangles: &[[0, 1, 2]],
    }];
    for (k, t) in [0.0, 0.05, 0.1].into_iter().enumerate() {
        assert_eq!(series.write_step(t, &frame, &walls).unwrap(), k + 1);
        let case = std::fs::read_to_string(series.case_path()).unwrap();
        assert!(case.contains(&format!("number of steps: {}", k + 1)));
    }
    for ext in ["pos", "rad", "col", "spn", "frn", "vel"] {
        assert!(series.step_path("particle", 3, ext).exists(), "{ext}");
    }
    assert!(dir.path().join("output/geometry_0002.geo").exists());
    let spn = std::fs::read_to_string(series.step_path("particle", 1, "spn")).unwrap();
    assert_eq!(fields12(spn.lines().nth(1).unwrap()), vec![5.0, 0.0]);
    let col = std::fs::read_to_string(series.step_path("particle", 1, "col")).unwrap();
    assert_eq!(fields12(col.lines().nth(1).unwrap()), vec![0.0, 7.0]);
    assert!(series
        .write_step(0.1, &frame, &walls)
        .unwrap_err()
        .to_string()
        .contains("later"));
    let bad = ParticleFrame {
        radii: &rad[..1],
        ..frame
    };
    assert!(series.write_step(0.2, &bad, &walls).is_err());
    assert_eq!(series.times(), [0.0, 0.05, 0.1]);
    let case = std::fs::read_to_string(series.case_path()).unwrap();
    assert!(case.contains("number of steps: 3"));
}

#[test]
fn series_refuses_step_numbers_that_overflow_the_wildcards() {
    let dir = tempfile::tempdir().unwrap();
    let mut series = EnsightSeries::new(dir.path(), "e.case")
        .unwrap()
        .with_padding(1)
        .unwrap();
    let frame = ParticleFrame {
        positions: &[],
        radii: &[],
        velocities: &[],
        angular_velocities: &[],
        normal_force: &[],
        material: &[],
        group: &[],
        ids: &[],
    };
    for k in 0..9 {
        series.write_step(k as f64, &frame, &[]).unwrap();
    }
    assert!(series
        .write_step(9.0, &frame, &[])
        .unwrap_err()
        .to_string()
        .contains("with_padding"));
    assert!(EnsightSeries::new(dir.path(), "bad name.case").is_err());
}

#[test]
fn an_ensight_case_is_continued_up_to_the_restart_time() {
    let dir = tempfile::tempdir().unwrap();
    let case = case_text("output", 5, 1, &[0.0, 0.02, 0.04]);
    std::fs::write(dir.path().join("ensight.case"), case).unwrap();
    let e = EnsightSeries::continue_up_to(dir.path(), "ensight.case", 5, 0.02).unwrap();
    assert_eq!(e.times(), &[0.0, 0.02]);
    let text = std::fs::read_to_string(dir.path().join("ensight.case")).unwrap();
    assert_eq!(text, case_text("output", 5, 1, &[0.0, 0.02]));
    // the next step is numbered after the kept ones
    assert!(e
        .step_path("particle", 3, "pos")
        .ends_with("output/particle_00003.pos"));
}
