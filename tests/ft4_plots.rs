//! The FT4 report on a synthetic series with an experiment: ft4.csv's energy and gradient
//! columns against hand calculations, summary's experiment BFE, and the plot files
//! (PNG decodes at the right size and is not blank; SVG carries the axis labels).

use powdersim::scenario::{load, LoadedScenario, TesterSpec};
use powdersim::testers::ft4::analysis::energy::Ft4Sample;
use powdersim::testers::ft4::experiment::load_experiment;
use powdersim::testers::ft4::plots::{EXPERIMENT_PLOT, PLOT_NAMES};
use powdersim::testers::ft4::report::write_report;
use powdersim_systems::Vec3 as DVec3;

/// Axial force per depth below the bed, N/m (0.1 N/mm).
const A: f64 = 100.0;
/// Torque per depth, N·m/m (0.5 mN·m/mm).
const B: f64 = 0.5;
/// Angular speed, rad/s, and axial speed, m/s (0.1 mm per 10 ms sample).
const OMEGA: f64 = 8.0;
const V: f64 = 0.01;
/// Bed top, m.
const BED: f64 = 0.030;

/// Blade from 33 mm down to 5 mm in 0.1 mm steps; force and torque rise linearly below the bed.
fn series() -> Vec<Ft4Sample> {
    (0..=280)
        .map(|k| {
            let height = 0.033 - 1e-4 * k as f64;
            let depth = (BED - height).max(0.0);
            Ft4Sample {
                time: 0.01 * k as f64,
                height,
                axial_force: A * depth,
                force: DVec3::new(0.3 * A * depth, 0.0, A * depth),
                torque: B * depth,
                omega: OMEGA,
            }
        })
        .collect()
}

/// ft4_coarse with `tester.Ft4.experiment` set.
fn quick_with_experiment(file: &str) -> Result<LoadedScenario, String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_coarse.ron");
    // the export's blade works the bed from 52.05 mm down to 5.05 mm: the traverse must cover it
    load(
        &path,
        &[
            format!("tester.Ft4.experiment={file}"),
            "walls.2.motion.Ft4Helix.start_height=0.05505".into(),
            "walls.2.motion.Ft4Helix.stop_height=0.00505".into(),
        ],
    )
    .map_err(|e| e.to_string())
}

#[test]
fn report_columns_experiment_bfe_and_plot_files() {
    let loaded = quick_with_experiment("data/ft4_example_export.csv").expect("valid scenario");
    let Some(TesterSpec::Ft4(spec)) = &loaded.scenario.tester else {
        panic!("ft4_coarse has an FT4 tester")
    };
    let experiment = load_experiment(&loaded, spec)
        .unwrap()
        .expect("an experiment");
    let dir = tempfile::tempdir().unwrap();
    let samples = series();
    let r = write_report(
        powdersim::testers::ft4::report::Ft4Series {
            samples: &samples,
            labels: &[],
            work: &[],
            programme: None,
            bfe_cycle: None,
        },
        &powdersim::testers::ft4::report::Ft4Bed {
            mass: 0.1,
            surface: BED,
            top_max: BED + 1e-3,
            packing: 0.55,
            arrival: None,
        },
        0.025,
        5f64.to_radians(),
        Some(&experiment),
        dir.path(),
    )
    .unwrap();

    // Experiment (see the file's header): axial 0.01·47² = 22.09 mJ plus torque
    // 1e-7·47²/2/(R tan 5°) J = 107.44 mJ, with R = 11.75 mm from the scenario's blade.
    let bfe_x = r.bfe_experiment_mJ.expect("bfe_experiment_mJ");
    assert!((bfe_x - 129.53).abs() < 0.01, "experiment BFE {bfe_x} mJ");

    // Simulation: dE/dH = (A + B ω / v) × depth = 500 N/m per m of depth = 0.5 mJ/mm per mm,
    // so at depth d mm the gradient is 0.5 d mJ/mm and the energy 0.25 d² mJ (25 mm: 156.25 mJ).
    let per_mm = A * 1e-3 + B * OMEGA / V * 1e-3;
    let bfe = r.bfe_mJ.unwrap();
    assert!(
        (bfe - 0.5 * per_mm * 25.0 * 25.0).abs() < 1e-6,
        "BFE {bfe} mJ"
    );
    let csv = std::fs::read_to_string(dir.path().join("ft4.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (depth_c, energy_c, grad_c) = (
        col("penetration_mm"),
        col("energy_mJ"),
        col("energy_gradient_mJ_per_mm"),
    );
    // the numeric columns (the programme labels segment,cycle,kind follow them)
    let numeric = col("segment");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .take(numeric)
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), samples.len());
    for row in &rows {
        let d = row[depth_c];
        let (energy, gradient) = (row[energy_c], row[grad_c]);
        let want_e = 0.5 * per_mm * d.max(0.0).powi(2);
        assert!(
            (energy - want_e).abs() < 1e-6 * want_e.max(1.0),
            "depth {d} mm: energy {energy}, want {want_e}"
        );
        if d > 0.05 && d < 24.95 {
            let want_g = per_mm * d;
            assert!(
                (gradient - want_g).abs() < 1e-5 * want_g,
                "depth {d} mm: gradient {gradient}, want {want_g}"
            );
        } else if d < -0.05 {
            assert_eq!(gradient, 0.0, "above the bed at {d} mm");
        }
    }

    // Plots.
    let plots = dir.path().join("plots");
    assert_eq!(r.plots, Some(format!("{}/", plots.display())));
    let labels = [
        (
            PLOT_NAMES[0],
            &["penetration depth (mm)", "axial force (N)"][..],
            1,
        ),
        (
            PLOT_NAMES[1],
            &["penetration depth (mm)", "torque (mN·m)"][..],
            1,
        ),
        (
            PLOT_NAMES[2],
            &["penetration depth (mm)", "energy (mJ)"][..],
            1,
        ),
        (
            PLOT_NAMES[3],
            &["height (mm)", "energy gradient (mJ/mm)"][..],
            1,
        ),
        (
            EXPERIMENT_PLOT,
            &[
                "height (mm)",
                "energy (mJ)",
                "energy gradient (mJ/mm)",
                "experiment LOWESS",
                "simulation samples",
            ][..],
            2,
        ),
    ];
    for (name, want, panels) in labels {
        let png = std::fs::read(plots.join(format!("{name}.png"))).unwrap();
        let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
            .unwrap_or_else(|e| panic!("{name}.png does not decode: {e}"))
            .to_rgb8();
        assert_eq!(img.dimensions(), (800 * panels, 560), "{name}.png");
        let dark = img
            .pixels()
            .filter(|p| p.0.iter().all(|&c| c < 100))
            .count();
        let blue = img.pixels().filter(|p| p.0[2] > 150 && p.0[0] < 80).count();
        assert!(
            dark > 2000 && blue > 500,
            "{name}.png looks blank: {dark} dark, {blue} blue pixels"
        );
        let svg = std::fs::read_to_string(plots.join(format!("{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{name}.svg");
        for label in want {
            assert!(svg.contains(label), "{name}.svg lacks the label {label:?}");
        }
    }
}

#[test]
fn an_export_outside_the_traverse_fails_at_load_naming_both_ranges() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_coarse.ron");
    // ft4_coarse's blade runs from 33 mm to 5 mm; the export's loads it from 49.7 mm
    let e = load(
        &path,
        &["tester.Ft4.experiment=data/ft4_example_export.csv".to_string()],
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("tester.Ft4.experiment")
            && e.contains("ft4_example_export.csv")
            && e.contains("from 49.70 to 5.05 mm in the export")
            && e.contains("(33.00 to 5.00 mm)"),
        "{e}"
    );
}

#[test]
fn a_missing_experiment_file_fails_at_load_naming_the_field() {
    let e = quick_with_experiment("data/no_such_export.csv").unwrap_err();
    assert!(
        e.contains("tester.Ft4.experiment") && e.contains("no_such_export.csv"),
        "{e}"
    );
    let ok = quick_with_experiment("data/ft4_example_export.csv");
    assert!(ok.is_ok(), "{ok:?}");
}
