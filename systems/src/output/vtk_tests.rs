//! Tests of the `.vtp`/`.pvd` writers, with a minimal reader for exactly the files they write.

use super::*;
use glam::DVec3;

/// One `<DataArray>` read back: its attributes and values as f64.
struct ReadArray {
    name: String,
    vtk_type: String,
    components: usize,
    values: Vec<f64>,
}

/// Value of attribute `key` in an XML tag's text.
fn attr(tag: &str, key: &str) -> Option<String> {
    let pat = format!(" {key}=\"");
    let start = tag.find(&pat)? + pat.len();
    let len = tag[start..].find('"')?;
    Some(tag[start..start + len].to_owned())
}

/// Position of `needle` in `hay`.
fn find_bytes(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Reads every DataArray of a file written by this module (ASCII or appended raw).
fn read_vtp(bytes: &[u8]) -> (String, Vec<ReadArray>) {
    let xml_end = find_bytes(bytes, b"<AppendedData").unwrap_or(bytes.len());
    let xml = std::str::from_utf8(&bytes[..xml_end]).unwrap().to_owned();
    let base = find_bytes(bytes, b"   _").map(|i| i + 4);
    let mut arrays = Vec::new();
    let mut rest = xml.as_str();
    while let Some(i) = rest.find("<DataArray ") {
        let tag_end = rest[i..].find('>').unwrap() + i;
        let tag = &rest[i..tag_end];
        let vtk_type = attr(tag, "type").unwrap();
        let name = attr(tag, "Name").unwrap();
        let components: usize = attr(tag, "NumberOfComponents").unwrap().parse().unwrap();
        let values = if attr(tag, "format").unwrap() == "ascii" {
            let body_end = rest[tag_end..].find("</DataArray>").unwrap() + tag_end;
            rest[tag_end + 1..body_end]
                .split_whitespace()
                .map(|t| t.parse::<f64>().unwrap())
                .collect()
        } else {
            let off: usize = attr(tag, "offset").unwrap().parse().unwrap();
            let at = base.unwrap() + off;
            let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
            let data = &bytes[at + 8..at + 8 + len];
            match vtk_type.as_str() {
                "UInt32" => data
                    .chunks(4)
                    .map(|c| u32::from_le_bytes(c.try_into().unwrap()) as f64)
                    .collect(),
                "Float64" => data
                    .chunks(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
                "Int64" => data
                    .chunks(8)
                    .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                    .collect(),
                "UInt64" => data
                    .chunks(8)
                    .map(|c| u64::from_le_bytes(c.try_into().unwrap()) as f64)
                    .collect(),
                t => panic!("unexpected type {t}"),
            }
        };
        arrays.push(ReadArray {
            name,
            vtk_type,
            components,
            values,
        });
        rest = &rest[tag_end..];
    }
    (xml, arrays)
}

/// Finds the array called `name`.
fn get<'a>(arrays: &'a [ReadArray], name: &str) -> &'a ReadArray {
    arrays
        .iter()
        .find(|a| a.name == name)
        .unwrap_or_else(|| panic!("no array {name}"))
}

/// Owned data behind a small test frame.
struct Owned {
    pos: Vec<DVec3>,
    rad: Vec<f64>,
    vel: Vec<DVec3>,
    spin: Vec<DVec3>,
    fnorm: Vec<f64>,
    mat: Vec<u32>,
    group: Vec<u32>,
    ids: Vec<u64>,
}

impl Owned {
    /// Three particles with distinct, awkward values (tiny, negative, non-round).
    fn new() -> Self {
        Owned {
            pos: vec![
                DVec3::new(0.0, 1e-3, 2.5e-2),
                DVec3::new(-1.0, 0.1, 1e-300),
                DVec3::ONE,
            ],
            rad: vec![7e-4, 8.123456789e-4, 9e-4],
            vel: vec![
                DVec3::new(1.0, -2.0, 3.0),
                DVec3::ZERO,
                DVec3::new(0.1, 0.2, 0.3),
            ],
            spin: vec![DVec3::Z * 8.5106, DVec3::new(-1.0, 2.0, -3.0), DVec3::X],
            fnorm: vec![0.0, 1.5, 1e-9],
            mat: vec![0, 1, 2],
            group: vec![3, 4, 5],
            ids: vec![10, 11, u64::from(u32::MAX) + 5],
        }
    }

    /// Borrows as a frame.
    fn frame(&self) -> ParticleFrame<'_> {
        ParticleFrame {
            positions: &self.pos,
            radii: &self.rad,
            velocities: &self.vel,
            angular_velocities: &self.spin,
            normal_force: &self.fnorm,
            material: &self.mat,
            group: &self.group,
            ids: &self.ids,
        }
    }
}

/// Flattens vectors to components.
fn flat(v: &[DVec3]) -> Vec<f64> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

#[test]
fn particles_round_trip_in_both_encodings() {
    let o = Owned::new();
    for enc in [VtkEncoding::Ascii, VtkEncoding::AppendedRaw] {
        let bytes = particles_vtp_bytes(&o.frame(), enc).unwrap();
        let (xml, arrays) = read_vtp(&bytes);
        assert!(
            xml.contains("NumberOfPoints=\"3\" NumberOfVerts=\"3\""),
            "{xml}"
        );
        assert_eq!(get(&arrays, "radius").values, o.rad, "{enc:?}");
        assert_eq!(get(&arrays, "velocity").components, 3);
        assert_eq!(get(&arrays, "velocity").values, flat(&o.vel));
        assert_eq!(get(&arrays, "angular_velocity").values, flat(&o.spin));
        assert_eq!(get(&arrays, "Points").values, flat(&o.pos));
        assert_eq!(get(&arrays, "normal_force").values, o.fnorm);
        assert_eq!(get(&arrays, "material").vtk_type, "UInt32");
        assert_eq!(get(&arrays, "group").values, vec![3.0, 4.0, 5.0]);
        assert_eq!(
            get(&arrays, "id").values,
            o.ids.iter().map(|&i| i as f64).collect::<Vec<_>>()
        );
        assert_eq!(get(&arrays, "connectivity").values, vec![0.0, 1.0, 2.0]);
        assert_eq!(get(&arrays, "offsets").values, vec![1.0, 2.0, 3.0]);
    }
}

#[test]
fn empty_particle_frame_is_valid() {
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
    let (_, arrays) = read_vtp(&particles_vtp_bytes(&frame, VtkEncoding::AppendedRaw).unwrap());
    assert!(get(&arrays, "radius").values.is_empty());
}

#[test]
fn mismatched_lengths_and_nan_are_clear_errors() {
    let mut o = Owned::new();
    o.rad.pop();
    let msg = particles_vtp_bytes(&o.frame(), VtkEncoding::Ascii)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("radii has 2 entries but positions has 3"),
        "{msg}"
    );
    let mut o = Owned::new();
    o.vel[1].y = f64::NAN;
    let msg = particles_vtp_bytes(&o.frame(), VtkEncoding::Ascii)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("velocities[1]"), "{msg}");
}

#[test]
fn mesh_round_trip_and_bad_index() {
    let verts = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.5)];
    let tris = [[0, 1, 2], [1, 3, 2]];
    let mesh = MeshFrame {
        name: "blade",
        vertices: &verts,
        triangles: &tris,
    };
    for enc in [VtkEncoding::Ascii, VtkEncoding::AppendedRaw] {
        let (xml, arrays) = read_vtp(&mesh_vtp_bytes(&mesh, enc).unwrap());
        assert!(
            xml.contains("NumberOfPoints=\"4\" NumberOfVerts=\"0\""),
            "{xml}"
        );
        assert!(xml.contains("NumberOfPolys=\"2\""), "{xml}");
        assert_eq!(get(&arrays, "Points").values, flat(&verts));
        assert_eq!(
            get(&arrays, "connectivity").values,
            vec![0.0, 1.0, 2.0, 1.0, 3.0, 2.0]
        );
        assert_eq!(get(&arrays, "offsets").values, vec![3.0, 6.0]);
    }
    let bad = MeshFrame {
        name: "blade",
        vertices: &verts,
        triangles: &[[0, 1, 4]],
    };
    let msg = mesh_vtp_bytes(&bad, VtkEncoding::Ascii)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("triangle 0 refers to vertex 4"), "{msg}");
}

#[test]
fn files_are_written_to_disk() {
    let dir = tempfile::tempdir().unwrap();
    let o = Owned::new();
    let p = dir.path().join("particles_0000.vtp");
    write_particles_vtp(&p, &o.frame(), VtkEncoding::AppendedRaw).unwrap();
    let (_, arrays) = read_vtp(&std::fs::read(&p).unwrap());
    assert_eq!(get(&arrays, "radius").values, o.rad);
    let m = dir.path().join("walls_0000.vtp");
    let verts = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let mesh = MeshFrame {
        name: "w",
        vertices: &verts,
        triangles: &[[0, 1, 2]],
    };
    write_mesh_vtp(&m, &mesh, VtkEncoding::Ascii).unwrap();
    assert!(std::fs::read_to_string(&m).unwrap().contains("<Polys>"));
}

#[test]
fn pvd_rewritten_on_every_add_with_times() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("particles.pvd");
    let mut pvd = PvdSeries::new(&path);
    let times = [0.0, 0.05, 0.1, 6.25];
    for (k, t) in times.iter().enumerate() {
        pvd.add(*t, &format!("particles_{k:04}.vtp")).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches("<DataSet ").count(), k + 1);
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let read: Vec<f64> = text
        .lines()
        .filter(|l| l.contains("<DataSet "))
        .map(|l| attr(l, "timestep").unwrap().parse().unwrap())
        .collect();
    assert_eq!(read, times);
    assert!(text.contains("file=\"particles_0003.vtp\""));
    assert!(text.starts_with("<?xml") && text.trim_end().ends_with("</VTKFile>"));
}

#[test]
fn pvd_rejects_bad_entries_and_escapes_names() {
    let dir = tempfile::tempdir().unwrap();
    let mut pvd = PvdSeries::new(dir.path().join("s.pvd"));
    pvd.add_part(1.0, 1, "a&b.vtp").unwrap();
    assert!(pvd
        .add(0.5, "x.vtp")
        .unwrap_err()
        .to_string()
        .contains("earlier"));
    assert!(pvd.add(f64::NAN, "x.vtp").is_err());
    assert!(pvd.add(2.0, "").is_err());
    assert_eq!(pvd.entries().len(), 1);
    let text = std::fs::read_to_string(pvd.path()).unwrap();
    assert!(
        text.contains("file=\"a&amp;b.vtp\"") && text.contains("part=\"1\""),
        "{text}"
    );
}

#[test]
fn a_pvd_series_is_continued_up_to_the_restart_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.pvd");
    let mut pvd = PvdSeries::new(&path);
    for (k, t) in [0.0, 0.02, 0.04, 0.06].iter().enumerate() {
        pvd.add_part(*t, k as u32 % 2, &format!("a&b_{k}.vtp"))
            .unwrap();
    }
    // continued from a restart at 0.04 s: the entries up to it, names and parts as written
    let kept = PvdSeries::continue_up_to(&path, 0.04).unwrap();
    assert_eq!(kept.entries(), &pvd.entries()[..3]);
    assert_eq!(
        std::fs::read_to_string(&path)
            .unwrap()
            .matches("<DataSet ")
            .count(),
        3
    );
    // a missing file is an empty series; a broken one an error naming its line
    assert!(PvdSeries::continue_up_to(dir.path().join("none.pvd"), 1.0)
        .unwrap()
        .entries()
        .is_empty());
    std::fs::write(
        &path,
        "<Collection>\n<DataSet timestep=\"x\" part=\"0\" file=\"a\"/>\n",
    )
    .unwrap();
    let e = PvdSeries::continue_up_to(&path, 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2") && e.contains("timestep"), "{e}");
}
