//! Import of the thesis's appendix A GFX files into a scenario.

use powdersim::gfx_import::{import, import_files, parse_material_in, GfxImport};
use powdersim::scenario::{self, DtSpec, ParticleSource};
use powdersim::systems::fill::{FillRegion, RadiusDistribution};
use powdersim::systems::neighbour::RebuildRule;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/gfx")
}

fn appendix() -> GfxImport {
    import_files(&dir().join("Material.in"), Some(&dir().join("Control.in"))).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn appendix_materials_match_a2() {
    let s = appendix().scenario;
    assert_eq!(s.materials.len(), 3);
    let p = &s.materials["particle"];
    assert_eq!(p.density, 2500.0);
    assert_eq!(p.kn, 1e5);
    assert_eq!(p.kt_over_kn, 1.0);
    assert_eq!(p.ct_over_cn, 1.0);
    assert_eq!(p.mu, 0.75);
    assert_eq!(p.restitution, 0.3);
    assert_eq!(p.mu_r, 0.2);
    assert_eq!(p.kc_n, -1000.0);
    assert_eq!(p.sigma_c0, 0.0);
    assert_eq!(p.sigma_c1, 0.03);
    assert_eq!(p.muc_r, 0.0);
    let b = &s.materials["blade"];
    assert_eq!(b.density, 7500.0);
    assert_eq!(b.kc_n, -100.0);
    assert_eq!(s.materials["cylinder"].density, 5000.0);
}

#[test]
fn appendix_control_values_match_a1() {
    let imp = appendix();
    let s = &imp.scenario;
    let ParticleSource::Fill(f) = &s.particles else {
        panic!("expected a fill")
    };
    assert_eq!(f.count, 5977);
    assert_eq!(f.material, "particle");
    assert_eq!(f.group, 6);
    assert_eq!(
        f.radius,
        RadiusDistribution::Uniform {
            min: 0.0007,
            max: 0.0009
        }
    );
    let FillRegion::Cylinder { radius, base, .. } = f.region else {
        panic!("expected a cylinder region")
    };
    assert!(close(radius, 0.0126));
    assert!(close(base.z, 0.01));
    assert!(close(s.time.duration, 6.25));
    assert_eq!(s.time.dt, DtSpec::Fixed(1e-6));
    assert_eq!(s.neighbour.rebuild, RebuildRule::Every(200));
    assert_eq!(s.physics.gravity.unwrap().z, -9.81);
    assert!(s.physics.spin);
    assert!(close(s.output.log_interval, 0.02));
    assert_eq!(s.output.restart_interval, Some(1.0));
    assert_eq!(s.walls.len(), 2);
    // A.1: rolling friction T, cohesive forces F, now mapped onto the plugins
    assert!(s.physics.rolling_resistance);
    assert!(!s.physics.cohesion);
    assert!(imp.unsupported.iter().any(|u| u.contains("bond")));
    assert!(imp.warnings.iter().any(|w| w.contains("muc_r")));
}

#[test]
fn ron_output_round_trips_and_validates() {
    let imp = appendix();
    let text = imp.to_ron();
    assert!(text.starts_with("//"));
    assert!(text.contains("rolling_resistance: true"));
    let back = scenario::parse(&text, Path::new("scenario.ron")).unwrap();
    assert_eq!(back, imp.scenario);
    assert_eq!(scenario::validate(&back), Vec::<String>::new());
}

#[test]
fn material_in_alone_uses_appendix_control() {
    let text = std::fs::read_to_string(dir().join("Material.in")).unwrap();
    let imp = import(&text, "Material.in", None).unwrap();
    assert_eq!(imp.scenario.time.dt, DtSpec::Fixed(1e-6));
    assert!(imp.notes.iter().any(|n| n.contains("appendix A.1")));
}

#[test]
fn truncated_material_in_names_the_line() {
    let text = std::fs::read_to_string(dir().join("Material.in")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = lines[..lines.len() - 2].join("\n");
    let e = parse_material_in(&cut, "Material.in").unwrap_err();
    assert_eq!(e.file, "Material.in");
    assert_eq!(e.line, lines.len() - 2);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("Material.in:{}:", lines.len() - 2)),
        "{msg}"
    );
    assert!(msg.contains("material 3 [cylinder]"), "{msg}");
    assert!(msg.contains("truncated"), "{msg}");
}

#[test]
fn bad_value_names_line_and_field() {
    let text = std::fs::read_to_string(dir().join("Material.in")).unwrap();
    let bad = text.replacen("0.75      0.3      0.2", "0.75      0.3", 1);
    let e = parse_material_in(&bad, "Material.in").unwrap_err();
    let line = text
        .lines()
        .position(|l| l.contains("0.75      0.3      0.2"))
        .unwrap()
        + 1;
    assert_eq!(e.line, line);
    assert!(e.message.contains("mu_c coef_rest mu_r"), "{}", e.message);
}

#[test]
fn unknown_group_material_is_an_error_in_control_in() {
    let m = std::fs::read_to_string(dir().join("Material.in")).unwrap();
    let c = std::fs::read_to_string(dir().join("Control.in")).unwrap();
    let bad = c.replacen(
        "1 1        ! group 1 : material",
        "9 1        ! group 1 : material",
        1,
    );
    let e = import(&m, "Material.in", Some((&bad, "Control.in"))).unwrap_err();
    assert_eq!(e.file, "Control.in");
    assert!(e.message.contains("material 9"), "{}", e.message);
}
