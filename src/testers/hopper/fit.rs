//! `powdersim hopper-fit DIR...`: the fits across hopper runs. Runs with an orifice give
//! Beverloo's C, k (exponent 2.5) and C, k, n (exponent free) from their discharge rates
//! against the orifice size; runs without one (Janssen silos of one diameter) give the
//! stress ratio K from their base loads against the fill height. DIR is a run's folder
//! or a sweep's (its `runs/*`); the fits go to DIR/hopper_fit.md (the first DIR).

use super::analysis::{
    beverloo_fit_fixed, beverloo_fit_fixed_in, beverloo_fit_free, janssen_base_mass, janssen_fit_k,
    BeverlooFit,
};
use crate::io::write_atomic;
use anyhow::Context;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One hopper run's summary fields the fits use (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct HopperRun {
    /// The run's folder.
    pub dir: PathBuf,
    /// Orifice diameter, m (0 without one).
    pub orifice: f64,
    /// Silo diameter, m.
    pub silo: f64,
    /// Mean particle diameter, m.
    pub particle: f64,
    /// Bulk density of the resting fill, kg/m³.
    pub bulk_density: f64,
    /// Fill height, m.
    pub fill_height: f64,
    /// Base load, N.
    pub base_load: f64,
    /// Wall friction.
    pub wall_friction: Option<f64>,
    /// Steady discharge rate, kg/s.
    pub rate: Option<f64>,
    /// Gravity, m/s².
    pub gravity: f64,
}

/// What the Beverloo fits may use (`hopper-fit --k-range`, `--min-orifice`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitOptions {
    /// Hold k in this range (e.g. the literature's 1.3–2.9) instead of 0 ≤ k < D0/d.
    pub k_range: Option<(f64, f64)>,
    /// Fit only the runs whose orifice is at least this many mean particle diameters
    /// (within 1 %, as a fill's mean diameter is not exactly the nominal one).
    pub min_orifice_over_d: Option<f64>,
}

/// The fits over a set of runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HopperFits {
    /// The options the fits were made with.
    pub options: FitOptions,
    /// The runs read (all of them; the Beverloo fits use those the options admit).
    pub runs: Vec<HopperRun>,
    /// Beverloo with the exponent fixed at 2.5 (≥ 2 runs with a rate).
    pub beverloo_fixed: Option<BeverlooFit>,
    /// Beverloo with the exponent free (≥ 3 runs with a rate).
    pub beverloo_free: Option<BeverlooFit>,
    /// Janssen's K over the runs without an orifice (≥ 1).
    pub janssen_k: Option<f64>,
}

/// Reads a run's summary.json; `None` when it is not a hopper run.
pub fn read_run(dir: &Path) -> anyhow::Result<Option<HopperRun>> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read it", path.display()))?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let num = |k: &str| v.get(k).and_then(Value::as_f64);
    let Some(orifice_mm) = num("hopper_orifice_diameter_mm") else {
        return Ok(None);
    };
    let need = |k: &str| {
        num(k).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no number `{k}` (is it a hopper run's summary?)",
                path.display()
            )
        })
    };
    Ok(Some(HopperRun {
        dir: dir.to_path_buf(),
        orifice: 1e-3 * orifice_mm,
        silo: 1e-3 * need("hopper_silo_diameter_mm")?,
        particle: 1e-3 * need("hopper_particle_diameter_mm")?,
        bulk_density: need("hopper_bulk_density_kg_m3")?,
        fill_height: 1e-3 * need("hopper_fill_height_mm")?,
        base_load: need("hopper_base_load_n")?,
        wall_friction: num("hopper_wall_friction"),
        rate: num("hopper_rate_kg_s"),
        gravity: need("hopper_gravity_m_s2")?,
    }))
}

/// The run folders under `dir`: itself if it has a summary.json, else its `runs/*` (or
/// `*`) folders that have one, sorted.
pub fn run_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if dir.join("summary.json").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let base = if dir.join("runs").is_dir() {
        dir.join("runs")
    } else {
        dir.to_path_buf()
    };
    let mut out: Vec<PathBuf> = std::fs::read_dir(&base)
        .with_context(|| {
            format!(
                "{}: cannot list it (give a hopper run's folder or a sweep's)",
                base.display()
            )
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    out.sort();
    Ok(out)
}

/// Fits the runs in `dirs` (which must share one gravity).
pub fn fit_runs(dirs: &[PathBuf], options: &FitOptions) -> anyhow::Result<HopperFits> {
    let mut runs = Vec::new();
    for d in dirs {
        for r in run_dirs(d)? {
            if let Some(run) = read_run(&r)? {
                runs.push(run);
            }
        }
    }
    anyhow::ensure!(
        !runs.is_empty(),
        "no hopper runs under {} (no summary.json with hopper_* fields)",
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let g = runs[0].gravity;
    anyhow::ensure!(
        runs.iter().all(|r| (r.gravity - g).abs() < 1e-12),
        "the runs do not share one gravity: fit runs of one scenario family"
    );
    let flowing: Vec<&HopperRun> = runs
        .iter()
        .filter(|r| r.orifice > 0.0 && r.rate.is_some_and(|w| w > 0.0))
        .filter(|r| {
            options
                .min_orifice_over_d
                // within 1 %: a fill's mean diameter is not exactly the nominal one
                .is_none_or(|m| r.orifice >= 0.99 * m * r.particle)
        })
        .collect();
    let mean = |f: &dyn Fn(&HopperRun) -> f64| {
        flowing.iter().map(|r| f(r)).sum::<f64>() / flowing.len().max(1) as f64
    };
    let (rho_b, d) = (mean(&|r| r.bulk_density), mean(&|r| r.particle));
    let points: Vec<(f64, f64)> = flowing
        .iter()
        .map(|r| (r.orifice, r.rate.unwrap_or(0.0)))
        .collect();
    let resting: Vec<&HopperRun> = runs.iter().filter(|r| r.orifice == 0.0).collect();
    let janssen_k = match resting.first() {
        Some(first) => {
            anyhow::ensure!(
                resting.iter().all(|r| (r.silo - first.silo).abs() < 1e-9
                    && r.wall_friction == first.wall_friction),
                "the Janssen fit needs silos of one diameter and one wall friction"
            );
            let pts: Vec<(f64, f64, f64)> = resting
                .iter()
                .map(|r| (r.fill_height, r.base_load / g, r.bulk_density))
                .collect();
            first
                .wall_friction
                .and_then(|mu| janssen_fit_k(&pts, first.silo, mu))
        }
        None => None,
    };
    Ok(HopperFits {
        beverloo_fixed: match options.k_range {
            Some(range) => beverloo_fit_fixed_in(&points, rho_b, g, d, 2.5, range),
            None => (points.len() >= 2)
                .then(|| beverloo_fit_fixed(&points, rho_b, g, d, 2.5))
                .flatten(),
        },
        beverloo_free: beverloo_fit_free(&points, rho_b, g, d, options.k_range),
        janssen_k,
        runs,
        options: *options,
    })
}

/// The fits as Markdown (the runs, then the fitted coefficients).
pub fn markdown(f: &HopperFits, g: f64) -> String {
    let mut s = String::from("# Hopper fits\n\n");
    let flowing: Vec<&HopperRun> = f.runs.iter().filter(|r| r.orifice > 0.0).collect();
    if !flowing.is_empty() {
        s.push_str("| run | D0 (mm) | D0/d | silo (mm) | ρb (kg/m³) | W (kg/s) |\n|---|---:|---:|---:|---:|---:|\n");
        for r in &flowing {
            let _ = writeln!(
                s,
                "| {} | {:.2} | {:.2} | {:.1} | {:.0} | {} |",
                r.dir
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
                1e3 * r.orifice,
                r.orifice / r.particle,
                1e3 * r.silo,
                r.bulk_density,
                r.rate.map_or("—".into(), |w| format!("{w:.4e}"))
            );
        }
        s.push('\n');
        let o = &f.options;
        if o.k_range.is_some() || o.min_orifice_over_d.is_some() {
            let _ = writeln!(
                s,
                "Fitted{}{}.\n",
                o.min_orifice_over_d
                    .map_or(String::new(), |m| format!(" over the runs with D0/d ≥ {m}")),
                o.k_range.map_or(String::new(), |(lo, hi)| format!(
                    " with k held in {lo}–{hi}"
                ))
            );
        }
        for (name, fit) in [
            ("exponent fixed at 2.5", f.beverloo_fixed),
            ("exponent free", f.beverloo_free),
        ] {
            match fit {
                Some(b) => {
                    let range = b.exponent_range.map_or(String::new(), |(lo, hi)| {
                        format!(" (one sigma {lo:.2}–{hi:.2})")
                    });
                    let _ = writeln!(
                        s,
                        "Beverloo, {name}: C = {:.3}, k = {:.2}, n = {:.2}{range} (rms misfit {:.1} %; literature C \
                         0.55–0.65, k 1.3–2.9 with n 2.5)\n",
                        b.c,
                        b.k,
                        b.exponent,
                        100.0 * b.rms_relative_misfit
                    );
                }
                None => {
                    let _ = writeln!(s, "Beverloo, {name}: not enough runs with a rate (2 for a fixed exponent, 3 for a free one)\n");
                }
            }
        }
    }
    let resting: Vec<&HopperRun> = f.runs.iter().filter(|r| r.orifice == 0.0).collect();
    if !resting.is_empty() {
        s.push_str("| run | H (mm) | ρb (kg/m³) | base load (N) | load / weight | Janssen at the fit (N) |\n|---|---:|---:|---:|---:|---:|\n");
        for r in &resting {
            let area = std::f64::consts::PI * r.silo * r.silo / 4.0;
            let weight = r.bulk_density * area * r.fill_height * g;
            let model = match (f.janssen_k, r.wall_friction) {
                (Some(k), Some(mu)) => format!(
                    "{:.4}",
                    g * janssen_base_mass(r.fill_height, r.bulk_density, r.silo, mu, k)
                ),
                _ => "—".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {:.1} | {:.0} | {:.4} | {:.3} | {model} |",
                r.dir
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
                1e3 * r.fill_height,
                r.bulk_density,
                r.base_load,
                r.base_load / weight
            );
        }
        let _ = writeln!(
            s,
            "\nJanssen: K = {} (wall friction {}; literature 0.3–0.6)\n",
            f.janssen_k
                .map_or("— (no K in 0.01–10 fits)".into(), |k| format!("{k:.3}")),
            resting[0]
                .wall_friction
                .map_or("unknown".into(), |m| format!("{m}"))
        );
    }
    s
}

/// The command: fits the runs in `dirs`, prints the fits and writes hopper_fit.md into
/// the first folder.
pub fn run(dirs: &[PathBuf], options: &FitOptions) -> anyhow::Result<String> {
    let f = fit_runs(dirs, options)?;
    let g = f.runs[0].gravity;
    let md = markdown(&f, g);
    if let Some(first) = dirs.first() {
        let path = first.join("hopper_fit.md");
        write_atomic(&path, md.as_bytes())?;
        return Ok(format!("{md}written to {}", path.display()));
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testers::hopper::analysis::beverloo_rate;

    /// A sweep folder of five synthetic runs (d 2 mm, orifices 6–13 d) whose rates follow
    /// Beverloo with C 0.6, k 0.5 and n 2.9, except the 6 d one, made ten times slower.
    fn synthetic_sweep() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for (i, m) in [6.0, 7.5, 9.0, 11.0, 13.0].into_iter().enumerate() {
            let d0 = m * 0.002;
            let mut w = beverloo_rate(0.6, 0.5, 2.9, 1500.0, 9.81, d0, 0.002);
            if i == 0 {
                w *= 0.1;
            }
            let run = dir.path().join("runs").join(format!("{i:03}"));
            std::fs::create_dir_all(&run).unwrap();
            let s = serde_json::json!({
                "hopper_orifice_diameter_mm": 1e3 * d0,
                "hopper_silo_diameter_mm": 60.0,
                "hopper_particle_diameter_mm": 2.0,
                "hopper_bulk_density_kg_m3": 1500.0,
                "hopper_fill_height_mm": 60.0,
                "hopper_base_load_n": 1.0,
                "hopper_rate_kg_s": w,
                "hopper_gravity_m_s2": 9.81,
            });
            std::fs::write(run.join("summary.json"), s.to_string()).unwrap();
        }
        dir
    }

    #[test]
    fn the_options_choose_the_runs_and_hold_k() {
        let dir = synthetic_sweep();
        let dirs = [dir.path().to_path_buf()];
        // all five: the slow 6 d run spoils the fit
        let all = fit_runs(&dirs, &FitOptions::default()).unwrap();
        assert!(
            all.beverloo_free.unwrap().rms_relative_misfit > 0.05,
            "{all:?}"
        );
        // from 7 d: the four clean runs, fitted exactly
        let from7 = FitOptions {
            min_orifice_over_d: Some(7.0),
            ..Default::default()
        };
        let f = fit_runs(&dirs, &from7).unwrap();
        let free = f.beverloo_free.unwrap();
        assert!(
            (free.exponent - 2.9).abs() < 1e-3 && (free.k - 0.5).abs() < 1e-2,
            "{free:?}"
        );
        assert_eq!(f.runs.len(), 5, "every run is listed");
        // and with k held in 1.3–2.9: k on the bound, the exponent below 2.9
        let held = FitOptions {
            k_range: Some((1.3, 2.9)),
            ..from7
        };
        let f = fit_runs(&dirs, &held).unwrap();
        let (free, fixed) = (f.beverloo_free.unwrap(), f.beverloo_fixed.unwrap());
        assert!(
            (free.k - 1.3).abs() < 1e-6 && free.exponent < 2.85,
            "{free:?}"
        );
        assert!((1.3..=2.9).contains(&fixed.k), "{fixed:?}");
        let md = markdown(&f, 9.81);
        assert!(
            md.contains("D0/d ≥ 7") && md.contains("k held in 1.3–2.9"),
            "{md}"
        );
    }
}
