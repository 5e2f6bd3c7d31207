//! Reading FT4 export CSV files (per-height force and torque) and computing their flow energy.
//!
//! # File format
//!
//! * Lines starting with `#` (after optional blanks) are comments; blank lines are skipped.
//! * Separator: `;` if the first non-comment line contains one, else a tab if it
//!   contains one, else `,`. With `;` or tab separators a decimal comma is
//!   accepted (`55,05`); with `,` only a decimal point is.
//! * An optional header row (any first row that is not all numbers) names the
//!   columns, case-insensitively, with optional units in `()` or `[]`:
//!   a name containing `height` (units `mm` default, or `m`), `force` (`N`
//!   default, or `mN`) and `torque` (`mNm`/`mN·m`/`mN.m`/`mN m` default, or
//!   `Nm`/`N·m`/`N.m`), e.g. `Height (mm),Force (N),Torque (mNm)`. Other columns
//!   are ignored. Without a header the first three columns are height (mm),
//!   force (N), torque (mN·m), in that order.
//! * Force is the FT4's axial force on the blade, positive when resisting the
//!   downward traverse; torque is positive when resisting the rotation.
//!
//! Errors name the file, the 1-based line and, where it applies, the 1-based column.

use std::fmt;
use std::path::Path;

use powdersim_systems::Vec3 as DVec3;

use super::energy::{
    cumulative_energy, energy_gradient, helix_rotation_angle, interval_energies_with_angles,
    thesis_interval_energies_with_angles, traverse_energy, Ft4Error, Ft4Sample, GradientPoint,
    Traverse,
};

/// An error reading an FT4 export, located by file, line and column.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentError {
    /// File name as given.
    pub file: String,
    /// 1-based line number (0 when the file could not be read at all).
    pub line: usize,
    /// 1-based column (field) number, if the error is about one field.
    pub column: Option<usize>,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl fmt::Display for ExperimentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ", line {}", self.line)?;
        }
        if let Some(c) = self.column {
            write!(f, ", column {c}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ExperimentError {}

/// An FT4 export converted to SI: one entry per row, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ft4Export {
    /// Blade height above the vessel base (m).
    pub heights: Vec<f64>,
    /// Axial force on the blade (N), positive resisting the downward motion.
    pub forces: Vec<f64>,
    /// Torque on the blade (N·m), positive resisting the rotation.
    pub torques: Vec<f64>,
}

/// The blade's helical motion: geometry and speeds (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelixMotion {
    /// Blade radius (m).
    pub blade_radius: f64,
    /// Helix angle (rad).
    pub helix_angle: f64,
    /// Angular speed (rad/s).
    pub omega: f64,
    /// Axial speed (m/s).
    pub axial_speed: f64,
}

impl HelixMotion {
    /// The thesis's FT4 test: R = 11.75 mm, α = 5°, tip speed 100 mm/s, ω = v/R, axial speed v sin α.
    ///
    /// Note these speeds give ω / v_axial = 1/(R sin α), 0.38 % more than the
    /// exact helix's 1/(R tan α); energies from heights use the helix form.
    pub fn ft4_thesis() -> Self {
        let (r, alpha, tip) = (0.01175, 5f64.to_radians(), 0.1);
        HelixMotion {
            blade_radius: r,
            helix_angle: alpha,
            omega: tip / r,
            axial_speed: tip * alpha.sin(),
        }
    }
}

/// Flow energy of an FT4 export (J; J/m for the gradient).
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentEnergy {
    /// Cumulative physically correct energy at each row (J).
    pub cumulative: Vec<f64>,
    /// Physically correct energy over the downward rows, the BFE (J).
    pub bfe: f64,
    /// Physically correct energy over the upward rows (J).
    pub upward: f64,
    /// THESIS FORMULA (eq. 3.3, 3.5 with eq. 3.7's angle in radians) over the downward rows (J).
    pub thesis_bfe: f64,
    /// Energy gradient dE/dH at interval mid-heights (J/m ≡ mJ/mm).
    pub gradient: Vec<GradientPoint>,
}

impl Ft4Export {
    /// Samples for the energy functions: time from the travel at `motion.axial_speed`, ω = `motion.omega`.
    pub fn to_samples(&self, motion: &HelixMotion) -> Vec<Ft4Sample> {
        let mut time = 0.0;
        let mut prev = self.heights.first().copied().unwrap_or(0.0);
        self.heights
            .iter()
            .zip(&self.forces)
            .zip(&self.torques)
            .map(|((&h, &f), &t)| {
                time += (h - prev).abs() / motion.axial_speed.abs();
                prev = h;
                Ft4Sample {
                    time,
                    height: h,
                    axial_force: f,
                    force: DVec3::Z * f,
                    torque: t,
                    omega: motion.omega,
                }
            })
            .collect()
    }

    /// Flow energy with the angle per height step |Δh|/(R tan α) (the FT4's own formula), and the thesis variant.
    pub fn energy(&self, motion: &HelixMotion) -> Result<ExperimentEnergy, Ft4Error> {
        let samples = self.to_samples(motion);
        let angles: Vec<f64> = samples
            .windows(2)
            .map(|w| {
                helix_rotation_angle(
                    w[1].height - w[0].height,
                    motion.blade_radius,
                    motion.helix_angle,
                )
            })
            .collect();
        let e = interval_energies_with_angles(&samples, &angles)?;
        let thesis = thesis_interval_energies_with_angles(&samples, &angles)?;
        Ok(ExperimentEnergy {
            cumulative: cumulative_energy(&e),
            bfe: traverse_energy(&samples, &e, Traverse::Down)?,
            upward: traverse_energy(&samples, &e, Traverse::Up)?,
            thesis_bfe: traverse_energy(&samples, &thesis, Traverse::Down)?,
            gradient: energy_gradient(&samples, &e)?,
        })
    }
}

/// Reads and parses an FT4 export CSV file (see the module doc for the format).
pub fn read_ft4_csv(path: &Path) -> Result<Ft4Export, ExperimentError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ExperimentError {
        file: file.clone(),
        line: 0,
        column: None,
        message: format!(
            "cannot read the file: {e}; check the path and that it is a UTF-8 text file"
        ),
    })?;
    parse_ft4_csv(&text, &file)
}

/// Column positions and unit factors to SI.
struct Layout {
    /// (0-based column index, factor to SI) for height, force, torque.
    cols: [(usize, f64); 3],
}

/// Parses FT4 export CSV text; `file` names the source in errors.
pub fn parse_ft4_csv(text: &str, file: &str) -> Result<Ft4Export, ExperimentError> {
    let err = |line: usize, column: Option<usize>, message: String| ExperimentError {
        file: file.to_owned(),
        line,
        column,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with('#')
        });
    let Some((first_no, first)) = lines.next() else {
        return Err(err(
            0,
            None,
            "no data rows: expected columns height (mm), force (N), torque (mN·m)".into(),
        ));
    };
    let sep = if first.contains(';') {
        ';'
    } else if first.contains('\t') {
        '\t'
    } else {
        ','
    };
    let decimal_comma = sep != ',';
    let fields: Vec<&str> = first.split(sep).collect();
    let header = fields
        .iter()
        .any(|f| parse_number(f, decimal_comma).is_none());
    let layout = if header {
        header_layout(&fields).map_err(|(c, m)| err(first_no, c, m))?
    } else {
        Layout {
            cols: [(0, 1e-3), (1, 1.0), (2, 1e-3)],
        }
    };
    let mut out = Ft4Export::default();
    let rows = (!header)
        .then_some((first_no, first))
        .into_iter()
        .chain(lines);
    for (no, line) in rows {
        let fields: Vec<&str> = line.split(sep).collect();
        let mut vals = [0.0; 3];
        for (k, &(col, factor)) in layout.cols.iter().enumerate() {
            let name = ["height", "force", "torque"][k];
            let raw = fields.get(col).ok_or_else(|| {
                err(
                    no,
                    Some(col + 1),
                    format!(
                        "missing {name} value: the row has {} fields separated by '{}'",
                        fields.len(),
                        sep.escape_default()
                    ),
                )
            })?;
            let v = parse_number(raw, decimal_comma).ok_or_else(|| {
                let hint = if sep == ',' && raw.trim().is_empty() {
                    " (a decimal comma needs ';' or tab separators)"
                } else {
                    ""
                };
                err(
                    no,
                    Some(col + 1),
                    format!("{name} '{}' is not a number{hint}", raw.trim()),
                )
            })?;
            vals[k] = v * factor;
        }
        out.heights.push(vals[0]);
        out.forces.push(vals[1]);
        out.torques.push(vals[2]);
    }
    if out.heights.len() < 2 {
        return Err(err(
            first_no,
            None,
            format!(
                "{} data row(s): at least two are needed to compute an energy",
                out.heights.len()
            ),
        ));
    }
    Ok(out)
}

/// Parses one field as a finite number, accepting surrounding quotes and blanks, and a decimal comma if allowed.
fn parse_number(raw: &str, decimal_comma: bool) -> Option<f64> {
    let t = raw.trim().trim_matches('"').trim();
    let owned;
    let t = if decimal_comma && t.contains(',') {
        owned = t.replace(',', ".");
        owned.as_str()
    } else {
        t
    };
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Finds the height, force and torque columns and their unit factors in a header row.
fn header_layout(fields: &[&str]) -> Result<Layout, (Option<usize>, String)> {
    let mut found: [Option<(usize, f64)>; 3] = [None; 3];
    for (i, f) in fields.iter().enumerate() {
        let lower = f.trim().trim_matches('"').to_lowercase();
        let (name, unit) = split_unit(&lower);
        let Some(k) = ["height", "force", "torque"]
            .iter()
            .position(|n| name.contains(n))
        else {
            continue;
        };
        if found[k].is_some() {
            return Err((
                Some(i + 1),
                format!(
                    "a second '{}' column: keep only one",
                    ["height", "force", "torque"][k]
                ),
            ));
        }
        let factor = unit_factor(k, unit).ok_or_else(|| {
            let allowed = ["mm, m", "N, mN", "mNm, mN·m, Nm, N·m"][k];
            (
                Some(i + 1),
                format!(
                    "unknown unit '{}' in column '{}': use one of {allowed}",
                    unit.unwrap_or(""),
                    f.trim()
                ),
            )
        })?;
        found[k] = Some((i, factor));
    }
    let mut cols = [(0, 0.0); 3];
    for k in 0..3 {
        cols[k] = found[k].ok_or_else(|| (None, format!("the header has no '{}' column; expected e.g. 'Height (mm),Force (N),Torque (mNm)'", ["height", "force", "torque"][k])))?;
    }
    Ok(Layout { cols })
}

/// Splits `name (unit)` or `name [unit]` into the name and the unit, if any.
fn split_unit(s: &str) -> (&str, Option<&str>) {
    match s.find(['(', '[']) {
        Some(i) => (
            s[..i].trim(),
            Some(s[i + 1..].trim_end_matches([')', ']']).trim()),
        ),
        None => (s.trim(), None),
    }
}

/// Factor from the unit to SI for column kind `k` (0 height, 1 force, 2 torque); `None` if unknown.
fn unit_factor(k: usize, unit: Option<&str>) -> Option<f64> {
    let u: String = unit
        .unwrap_or("")
        .chars()
        .filter(|c| !c.is_whitespace() && !matches!(c, '·' | '.' | '*' | '⋅'))
        .collect();
    match (k, u.as_str()) {
        (0, "" | "mm") => Some(1e-3),
        (0, "m") => Some(1.0),
        (1, "" | "n") => Some(1.0),
        (1, "mn") => Some(1e-3),
        (2, "" | "mnm") => Some(1e-3),
        (2, "nm") => Some(1.0),
        _ => None,
    }
}

#[cfg(test)]
#[path = "export_tests.rs"]
mod tests;
