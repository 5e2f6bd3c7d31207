//! The drum report: drum.csv (every surface sample), drum_profile.csv (the last sample's
//! surface and fitted line), plots/drum.{png,svg} and the `drum_*` summary fields, in
//! degrees and mm (SI inside).

use super::analysis::{froude_number, regime};
use super::plugin::DrumSamples;
use super::DrumGeometry;
use crate::io::write_atomic;
use crate::plot::{Figure, Panel, Series, SIM_COLOR};
use crate::testers::profile::mean_sd;
use crate::testers::TesterReport;
use plotters::prelude::SeriesLabelPosition;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The drum's summary fields.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DrumReport {
    /// Angular velocity of the drum, rad/s.
    pub drum_rotation_rate_rad_per_s: f64,
    /// Drum radius, mm.
    pub drum_radius_mm: f64,
    /// Froude number ω²R/g.
    pub drum_froude: f64,
    /// The regime of that Froude number (Mellmann 2001).
    pub drum_regime: String,
    /// Surface samples taken.
    pub drum_samples: usize,
    /// Mean magnitude of the dynamic angle of repose over the samples, degrees.
    pub drum_angle_deg: Option<f64>,
    /// Its standard deviation over the samples, degrees.
    pub drum_angle_sd_deg: Option<f64>,
    /// Mean R² of the surface fits.
    pub drum_fit_r_squared: Option<f64>,
    /// Folder of the plot, if written.
    pub drum_plots: Option<String>,
}

/// Computes the report of `samples` and writes its files into `out`.
pub fn write_report(
    samples: &DrumSamples,
    d: &DrumGeometry,
    g: f64,
    out: &Path,
) -> anyhow::Result<TesterReport> {
    let angles: Vec<f64> = samples.angles.iter().map(|a| a.1.abs()).collect();
    let r2: Vec<f64> = samples.angles.iter().map(|a| a.2).collect();
    let fr = froude_number(d.omega, d.radius, g);
    let stats = mean_sd(&angles);
    let mut csv = String::from("time_s,angle_deg,r_squared\n");
    for (t, a, r) in &samples.angles {
        let _ = writeln!(csv, "{t:.6},{a:.4},{r:.5}");
    }
    write_atomic(&out.join("drum.csv"), csv.as_bytes())?;
    if let Some(fit) = &samples.last {
        let p = fit.profile_csv("s_mm");
        write_atomic(&out.join("drum_profile.csv"), p.as_bytes())?;
    }
    let plots = write_plot(samples, out)?;
    let report = DrumReport {
        drum_rotation_rate_rad_per_s: d.omega,
        drum_radius_mm: 1e3 * d.radius,
        drum_froude: fr,
        drum_regime: regime(fr).into(),
        drum_samples: angles.len(),
        drum_angle_deg: stats.map(|s| s.0),
        drum_angle_sd_deg: stats.map(|s| s.1),
        drum_fit_r_squared: mean_sd(&r2).map(|s| s.0),
        drum_plots: plots.clone(),
    };
    let mut console = vec![match stats {
        Some((m, sd)) => format!(
            "drum: ω {:.3} rad/s, Froude {fr:.3e} ({}), dynamic angle of repose {m:.2}° ± {sd:.2}° over {} samples",
            d.omega,
            regime(fr),
            angles.len()
        ),
        None => format!(
            "drum: ω {:.3} rad/s, Froude {fr:.3e} ({}); no surface sample (the run ended before tester.Drum.measure_from)",
            d.omega,
            regime(fr)
        ),
    }];
    if let Some(p) = plots {
        console.push(format!("plots: {p}"));
    }
    TesterReport::from_serialized(&report, console)
}

/// plots/drum.{png,svg}: the angle against time, and the last surface with its line.
fn write_plot(samples: &DrumSamples, out: &Path) -> anyhow::Result<Option<String>> {
    let Some(fit) = &samples.last else {
        return Ok(None);
    };
    let angle: Vec<(f64, f64)> = samples.angles.iter().map(|a| (a.0, a.1.abs())).collect();
    let fig = Figure {
        name: "drum".into(),
        panels: vec![
            Panel {
                title: "dynamic angle of repose".into(),
                x_label: "time (s)".into(),
                y_label: "angle (°)".into(),
                legend: SeriesLabelPosition::LowerRight,
                series: vec![Series {
                    label: String::new(),
                    color: SIM_COLOR,
                    smooth: angle.clone(),
                    points: angle,
                    line_name: "dynamic angle".into(),
                }],
            },
            Panel {
                title: format!("surface at the last sample ({:.1}°)", fit.angle_deg.abs()),
                x_label: "across the drum (mm)".into(),
                y_label: "height above the axis (mm)".into(),
                legend: SeriesLabelPosition::UpperLeft,
                series: fit.plot_series("fitted line"),
            },
        ],
    };
    Ok(Some(crate::plot::write_figure(out, &fig)?))
}
