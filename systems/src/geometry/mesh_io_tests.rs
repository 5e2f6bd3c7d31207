//! Tests of the mesh readers and writers, including hostile input.

use glam::DVec3;
use proptest::prelude::*;

use super::mesh::TriangleMesh;
use super::mesh_io::*;

fn tetra() -> TriangleMesh {
    TriangleMesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

/// The triangles of `m` as corner positions (independent of vertex numbering).
fn soup(m: &TriangleMesh) -> Vec<[DVec3; 3]> {
    (0..m.triangles.len()).map(|t| m.corners(t)).collect()
}

fn binary(mesh: &TriangleMesh, scale: f64) -> Vec<u8> {
    let mut out = Vec::new();
    write_stl_binary_to(mesh, &mut out, scale).unwrap();
    out
}

fn ascii(mesh: &TriangleMesh, scale: f64) -> Vec<u8> {
    let mut out = Vec::new();
    write_stl_ascii_to(mesh, &mut out, scale).unwrap();
    out
}

#[test]
fn binary_stl_round_trip_welds_and_scales() {
    let bytes = binary(&tetra(), 1000.0); // written in mm
    assert_eq!(bytes.len(), 84 + 4 * 50);
    let loaded = parse_stl(&bytes, "t.stl", 0.001).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(
        loaded.mesh.vertices.len(),
        4,
        "identical corners must be welded"
    );
    assert_eq!(loaded.mesh.triangles.len(), 4);
    assert!(loaded.mesh.is_watertight());
    assert!((loaded.mesh.signed_volume() - 1.0 / 6.0).abs() < 1e-9);
}

#[test]
fn ascii_stl_round_trip_is_exact() {
    let mut m = tetra();
    m.scale(DVec3::splat(0.0123456789)).unwrap();
    let loaded = parse_stl(&ascii(&m, 1.0), "t.stl", 1.0).unwrap();
    assert!(loaded.warnings.is_empty());
    assert_eq!(
        soup(&loaded.mesh),
        soup(&m),
        "LowerExp printing must round-trip f64"
    );
}

#[test]
fn binary_stl_whose_header_starts_with_solid() {
    let mut bytes = binary(&tetra(), 1.0);
    bytes[..12].copy_from_slice(b"solid  cube ");
    let loaded = parse_stl(&bytes, "solid.stl", 1.0).unwrap();
    assert_eq!(loaded.mesh.triangles.len(), 4);
    assert!(loaded.warnings[0].contains("read as binary"));
    // The same, truncated: the binary size check reports it.
    let err = parse_stl(&bytes[..bytes.len() - 7], "solid.stl", 1.0).unwrap_err();
    assert!(matches!(err, MeshError::StlSize { .. }), "{err}");
}

#[test]
fn truncated_binary_stl_is_an_error() {
    let bytes = binary(&tetra(), 1.0);
    for cut in [0, 10, 83, 84, 100, bytes.len() - 1] {
        let err = parse_stl(&bytes[..cut], "cut.stl", 1.0).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("cut.stl"), "{text}");
    }
    let err = parse_stl(&bytes[..bytes.len() - 1], "cut.stl", 1.0).unwrap_err();
    assert!(err.to_string().contains("claims 4 triangles"), "{err}");
}

#[test]
fn four_billion_triangle_claim_is_rejected_without_allocating() {
    let mut bytes = vec![0u8; 84 + 50];
    bytes[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = parse_stl(&bytes, "huge.stl", 1.0).unwrap_err();
    match err {
        MeshError::StlSize {
            claimed, needed, ..
        } => {
            assert_eq!(claimed, u32::MAX);
            assert_eq!(needed, 84 + 50 * u32::MAX as u64);
        }
        e => panic!("unexpected {e}"),
    }
}

#[test]
fn trailing_bytes_after_binary_triangles_warn() {
    let mut bytes = binary(&tetra(), 1.0);
    bytes.extend_from_slice(&[0u8; 13]);
    let loaded = parse_stl(&bytes, "t.stl", 1.0).unwrap();
    assert_eq!(loaded.mesh.triangles.len(), 4);
    assert!(loaded.warnings.iter().any(|w| w.contains("13 bytes")));
}

#[test]
fn nan_coordinates_are_errors() {
    let mut m = tetra();
    m.vertices[3] = DVec3::new(0.0, f64::NAN, 1.0);
    let mut out = Vec::new();
    write_stl_binary_to(&m, &mut out, 1.0).unwrap();
    let err = parse_stl(&out, "nan.stl", 1.0).unwrap_err();
    assert!(matches!(err, MeshError::NonFinite { .. }), "{err}");
    let text = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\n";
    let err = parse_stl(text, "nan.stl", 1.0).unwrap_err();
    assert!(err.to_string().contains("line 5"), "{err}");
    let err = parse_obj(b"v 0 0 0\nv inf 0 0\n", "nan.obj", 1.0).unwrap_err();
    assert!(err.to_string().contains("nan.obj: line 2"), "{err}");
    // Finite in the file but infinite after scaling.
    let err = parse_obj(b"v 1e300 0 0\n", "big.obj", 1e10).unwrap_err();
    assert!(matches!(err, MeshError::NonFinite { .. }));
}

#[test]
fn degenerate_triangles_are_removed_with_a_warning() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 2\n";
    let loaded = parse_obj(obj, "d.obj", 1.0).unwrap();
    assert_eq!(loaded.mesh.triangles, vec![[0, 1, 2]]);
    assert!(
        loaded.warnings[0].contains("removed 2 of 3"),
        "{:?}",
        loaded.warnings
    );
    let err = parse_obj(b"v 0 0 0\nv 1 0 0\nf 1 2 1\n", "d.obj", 1.0).unwrap_err();
    assert!(
        err.to_string().contains("all 1 triangles are degenerate"),
        "{err}"
    );
}

#[test]
fn ascii_stl_syntax_errors_name_the_line() {
    let text =
        b"solid x\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vortex 1 0 0\n";
    let err = parse_stl(text, "bad.stl", 1.0).unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("bad.stl:5: expected"), "{msg}");
    assert!(msg.contains("re-export"), "{msg}");
    let truncated = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";
    assert!(parse_stl(truncated, "t.stl", 1.0).is_err());
    let empty = parse_stl(b"solid x\nendsolid x\n", "e.stl", 1.0).unwrap_err();
    assert!(matches!(empty, MeshError::Empty { .. }));
}

#[test]
fn obj_polygons_negative_indices_and_statements() {
    let obj = b"# a unit square and a pentagon\nmtllib x.mtl\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\n\
f 1/1/1 2/1/1 3/1/1 4/1/1\nv 0 0 1\nv 1 0 1\nv 1.5 0.5 1\nv 1 1 1\nv 0 1 1\nf -5//1 -4//1 -3//1 -2//1 -1//1 # pentagon\nfoo bar\n";
    let loaded = parse_obj(obj, "p.obj", 2.0).unwrap();
    assert_eq!(loaded.mesh.triangles.len(), 2 + 3);
    assert_eq!(loaded.mesh.triangles[2], [4, 5, 6]);
    assert_eq!(loaded.mesh.vertices[6], DVec3::new(3.0, 1.0, 2.0));
    assert!(
        loaded.warnings[0].contains("line 17"),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn obj_errors() {
    let cases: &[(&[u8], &str)] = &[
        (b"", "no usable triangles"),
        (b"# nothing\nv 0 0 0\n", "no usable triangles"),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "e.obj:4: vertex index 0",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "e.obj:4: vertex index 7",
        ),
        (b"v 0 0 0\nf -1 -2 -3\n", "e.obj:2: relative index -2"),
        (b"v 0 0\n", "e.obj:1: expected three"),
        (b"v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3"),
        (b"v 0 0 x\n", "\"x\" is not a number"),
        (b"v 0 0 0\n\xff\xfe\n", "e.obj:2: not text"),
    ];
    for (bytes, expected) in cases {
        let err = parse_obj(bytes, "e.obj", 1.0).unwrap_err().to_string();
        assert!(err.contains(expected), "{err:?} lacks {expected:?}");
    }
}

#[test]
fn bad_scale_is_an_error() {
    for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(parse_stl(&binary(&tetra(), 1.0), "s.stl", s).is_err());
        assert!(parse_obj(b"v 0 0 0\n", "s.obj", s).is_err());
    }
}

#[test]
fn files_read_write_and_report_paths() {
    let dir = std::env::temp_dir().join(format!("powdersim-mesh-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let b = dir.join("t.stl");
    let a = dir.join("t_ascii.STL");
    write_stl_binary(&tetra(), &b, 1.0).unwrap();
    write_stl_ascii(&tetra(), &a, 1.0).unwrap();
    assert_eq!(read_mesh(&b, 1.0).unwrap().mesh.triangles.len(), 4);
    assert_eq!(soup(&read_mesh(&a, 1.0).unwrap().mesh), soup(&tetra()));
    let obj = dir.join("t.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(read_mesh(&obj, 1.0).unwrap().mesh.triangles.len(), 1);
    let missing = dir.join("missing.stl");
    let err = read_mesh(&missing, 1.0).unwrap_err().to_string();
    assert!(
        err.contains("missing.stl") && err.contains("check that the path"),
        "{err}"
    );
    let err = read_mesh(dir.join("x.ply"), 1.0).unwrap_err().to_string();
    assert!(err.contains("x.ply") && err.contains(".obj"), "{err}");
    let mut bad = tetra();
    bad.triangles.push([0, 1, 9]);
    assert!(write_stl_binary(&bad, dir.join("bad.stl"), 1.0).is_err());
    let err = write_stl_binary(&tetra(), dir.join("no/such/dir.stl"), 1.0).unwrap_err();
    assert!(err.to_string().contains("cannot write"));
    std::fs::remove_dir_all(&dir).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn readers_never_panic_on_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..1200)) {
        let _ = parse_stl(&bytes, "r.stl", 1.0);
        let _ = parse_obj(&bytes, "r.obj", 1.0);
    }

    #[test]
    fn readers_never_panic_on_plausible_prefixes(
        count in any::<u32>(),
        body in proptest::collection::vec(any::<u8>(), 0..600),
        text in "(solid|facet|normal|outer|loop|vertex|endloop|endfacet|endsolid|v|f|-?[0-9]{1,3}|/|nan|1e999| |\n){0,80}",
    ) {
        let mut bin = b"solid ".to_vec();
        bin.resize(80, b' ');
        bin.extend_from_slice(&count.to_le_bytes());
        bin.extend_from_slice(&body);
        let _ = parse_stl(&bin, "p.stl", 1.0);
        let _ = parse_stl(text.as_bytes(), "p.stl", 1.0);
        let _ = parse_obj(text.as_bytes(), "p.obj", 1.0);
    }
}
