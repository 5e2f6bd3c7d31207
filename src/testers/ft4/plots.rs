//! The FT4 plots of a run, in DIR/plots/ as PNG and SVG: axial force, torque and
//! cumulative energy against penetration depth, the energy gradient against height,
//! and, when the scenario names an experiment, simulation against experiment. Each
//! shows the raw samples as points and a LOWESS curve; axes in mm, N, mN·m, mJ.

use super::experiment::Experiment;
use crate::io::write_atomic;
use crate::plot::{render_png, render_svg, Figure, Panel, Series, EXP_COLOR, SIM_COLOR};
use crate::testers::ft4::analysis::energy::{
    cumulative_energy, energy_gradient, interval_energies, traverse_energy, Ft4Sample, Traverse,
};
use plotters::chart::SeriesLabelPosition;
use std::path::{Path, PathBuf};

/// Fraction of the samples in each LOWESS fit of a simulated series.
const FRAC: f64 = 0.1;

/// File stems of the plots always written (with at least two samples).
pub const PLOT_NAMES: [&str; 4] = [
    "force_vs_depth",
    "torque_vs_depth",
    "energy_vs_depth",
    "energy_gradient_vs_height",
];

/// File stem of the simulation-against-experiment plot.
pub const EXPERIMENT_PLOT: &str = "simulation_vs_experiment";

/// A one-series panel.
fn panel(title: &str, x: &str, y: &str, legend: SeriesLabelPosition, s: Series) -> Panel {
    Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        legend,
        series: vec![s],
    }
}

/// The figures of a run (report units); none with fewer than two samples.
pub fn figures(
    samples: &[Ft4Sample],
    bed_height: f64,
    experiment: Option<&Experiment>,
) -> anyhow::Result<Vec<Figure>> {
    if samples.len() < 2 {
        return Ok(Vec::new());
    }
    let e = interval_energies(samples)?;
    let cum = cumulative_energy(&e);
    let depth = |s: &Ft4Sample| 1e3 * (bed_height - s.height);
    let by_depth = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        samples
            .iter()
            .enumerate()
            .map(|(k, s)| (depth(s), f(k)))
            .collect()
    };
    let sim = |pts| Series::with_lowess("", SIM_COLOR, pts, FRAC);
    let (ul, ur) = (
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
    );
    let depth_mm = "penetration depth (mm)";
    let gradient: Vec<(f64, f64)> = energy_gradient(samples, &e)?
        .iter()
        .map(|g| (1e3 * g.height, g.gradient))
        .collect();
    let one = |name: &str, p: Panel| Figure {
        name: name.into(),
        panels: vec![p],
    };
    let mut figs = vec![
        one(
            PLOT_NAMES[0],
            panel(
                "FT4 axial force on the blade",
                depth_mm,
                "axial force (N)",
                ul.clone(),
                sim(by_depth(&|k| samples[k].axial_force))?,
            ),
        ),
        one(
            PLOT_NAMES[1],
            panel(
                "FT4 torque on the blade",
                depth_mm,
                "torque (mN·m)",
                ul.clone(),
                sim(by_depth(&|k| 1e3 * samples[k].torque))?,
            ),
        ),
        one(
            PLOT_NAMES[2],
            panel(
                "FT4 cumulative flow energy",
                depth_mm,
                "energy (mJ)",
                ul.clone(),
                sim(by_depth(&|k| 1e3 * cum[k]))?,
            ),
        ),
        one(
            PLOT_NAMES[3],
            panel(
                "FT4 energy gradient",
                "height (mm)",
                "energy gradient (mJ/mm)",
                ur.clone(),
                sim(gradient.clone())?,
            ),
        ),
    ];
    if let Some(x) = experiment {
        let bfe = traverse_energy(samples, &e, Traverse::Down)?;
        figs.push(experiment_figure(samples, &cum, bfe, gradient, x)?);
    }
    Ok(figs)
}

/// Simulation against experiment: cumulative energy and energy gradient against height.
fn experiment_figure(
    samples: &[Ft4Sample],
    cum: &[f64],
    bfe: f64,
    gradient: Vec<(f64, f64)>,
    x: &Experiment,
) -> anyhow::Result<Figure> {
    let both = |sim: Vec<(f64, f64)>, exp: Vec<(f64, f64)>| -> anyhow::Result<Vec<Series>> {
        Ok(vec![
            Series::with_lowess("simulation", SIM_COLOR, sim, FRAC)?,
            Series::with_lowess("experiment", EXP_COLOR, exp, 0.2)?,
        ])
    };
    let sim_energy = samples
        .iter()
        .zip(cum)
        .map(|(s, e)| (1e3 * s.height, 1e3 * e))
        .collect();
    let exp_energy = x
        .export
        .heights
        .iter()
        .zip(&x.energy.cumulative)
        .map(|(h, e)| (1e3 * h, 1e3 * e))
        .collect();
    let exp_gradient = x
        .energy
        .gradient
        .iter()
        .map(|g| (1e3 * g.height, g.gradient))
        .collect();
    let file = x.path.file_name().unwrap_or_default().to_string_lossy();
    Ok(Figure {
        name: EXPERIMENT_PLOT.into(),
        panels: vec![
            Panel {
                title: format!(
                    "energy: BFE {:.1} mJ simulated, {:.1} mJ measured",
                    1e3 * bfe,
                    1e3 * x.energy.bfe
                ),
                x_label: "height (mm)".into(),
                y_label: "energy (mJ)".into(),
                legend: SeriesLabelPosition::UpperRight,
                series: both(sim_energy, exp_energy)?,
            },
            Panel {
                title: format!("energy gradient (experiment: {file})"),
                x_label: "height (mm)".into(),
                y_label: "energy gradient (mJ/mm)".into(),
                legend: SeriesLabelPosition::UpperRight,
                series: both(gradient, exp_gradient)?,
            },
        ],
    })
}

/// Writes every figure as `out/plots/NAME.png` and `.svg` (atomically); returns the folder, or `None` without samples.
pub fn write_plots(
    samples: &[Ft4Sample],
    bed_height: f64,
    experiment: Option<&Experiment>,
    out: &Path,
) -> anyhow::Result<Option<PathBuf>> {
    let figs = figures(samples, bed_height, experiment)?;
    if figs.is_empty() {
        return Ok(None);
    }
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the plots folder: {e}", dir.display()))?;
    for f in &figs {
        write_atomic(&dir.join(format!("{}.png", f.name)), &render_png(f)?)?;
        write_atomic(
            &dir.join(format!("{}.svg", f.name)),
            render_svg(f)?.as_bytes(),
        )?;
    }
    Ok(Some(dir))
}

/// [`write_plots`] for the end of a run: a failure is a warning (the run's results are kept); returns "DIR/plots/".
pub fn write_plots_or_warn(
    samples: &[Ft4Sample],
    bed_height: f64,
    experiment: Option<&Experiment>,
    out: &Path,
) -> Option<String> {
    match write_plots(samples, bed_height, experiment, out) {
        Ok(dir) => dir.map(|d| format!("{}/", d.display())),
        Err(e) => {
            eprintln!("warning: plots not written: {e:#}");
            None
        }
    }
}
