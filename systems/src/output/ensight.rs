//! EnSight 6 ASCII output in the layout GFX used (thesis appendix B.2).
//!
//! A case file `<name>.case` sits in the output folder; the step files live in
//! its subfolder `output/`: `geometry_NNNN.geo` (the wall meshes as `tria3`
//! parts), `particle_NNNN.pos` (measured/particle positions) and per measured
//! node the scalars `.rad` (radius, m), `.col` (colour = group index), `.spn`
//! (spin = |angular velocity|, rad/s), `.frn` (normal force, N) and the vector
//! `.vel` (velocity, m/s). Steps are numbered from 1 with four digits, as in
//! the thesis (`filename start number: 1`).
//!
//! Fixed-width fields follow the EnSight 6 spec: counts and node numbers are
//! `i8`, reals `e12.5` (`-1.23450e-01`), variable files hold six values per
//! line (a vector's components interleaved, two vectors a line). Values
//! smaller than 1e-99 in magnitude are written as zero (a three-digit
//! exponent would not fit the field); values of 1e100 or more are an error.
//! Measured particle ids are written as 0..N-1, the order of the positions:
//! VTK/ParaView's EnSight reader uses the id as the point index, so 1-based
//! ids would shift every particle's variables by one.

use std::fmt::Write as _;
use std::fs;
use std::path::PathBuf;

use glam::DVec3;

use super::atomic::write_atomic;
use super::{MeshFrame, OutputError, ParticleFrame};

/// Largest node count whose 1-based numbers leave a blank in every `i8` field.
const MAX_NODES: usize = 9_999_999;
/// Largest particle count whose ids fit an `i8` field.
const MAX_PARTICLES: usize = 99_999_999;

/// Formats `x` as a Fortran `e12.5` field: exactly 12 characters, e.g. ` 1.23450e-01`.
pub fn e12_5(x: f64) -> Result<String, OutputError> {
    if !x.is_finite() {
        return Err(OutputError::invalid(
            "EnSight value",
            format!("{x} is not finite"),
        ));
    }
    let x = if x.abs() < 1e-99 { 0.0 } else { x };
    let s = format!("{x:.5e}");
    let (mant, exp) = s.split_once('e').expect("LowerExp always has an exponent");
    let exp: i32 = exp.parse().expect("LowerExp exponent is an integer");
    if exp.abs() > 99 {
        return Err(OutputError::invalid(
            "EnSight value",
            format!("{x:e} does not fit the 12-character e12.5 field (|x| must be below 1e100)"),
        ));
    }
    let sign = if exp < 0 { '-' } else { '+' };
    Ok(format!("{:>12}", format!("{mant}e{sign}{:02}", exp.abs())))
}

/// Appends `values` to `out` in `e12.5`, six to a line.
fn push_values(out: &mut String, values: impl Iterator<Item = f64>) -> Result<(), OutputError> {
    let mut k = 0usize;
    for v in values {
        out.push_str(&e12_5(v)?);
        k += 1;
        if k.is_multiple_of(6) {
            out.push('\n');
        }
    }
    if !k.is_multiple_of(6) {
        out.push('\n');
    }
    Ok(())
}

/// Checks that `line` is a valid one-line EnSight description (ASCII, at most 79 characters).
fn check_description(what: &str, line: &str) -> Result<(), OutputError> {
    if line.len() > 79 || !line.is_ascii() || line.contains(['\n', '\r']) {
        return Err(OutputError::invalid(
            what,
            format!("description '{line}' must be one line of at most 79 ASCII characters"),
        ));
    }
    Ok(())
}

/// The ASCII EnSight 6 geometry file: all mesh vertices as global nodes, one `tria3` part per mesh.
///
/// Meshes without triangles are skipped; parts are numbered from 1 in order.
pub fn geometry_text(description: &str, meshes: &[MeshFrame]) -> Result<String, OutputError> {
    let what = "EnSight geometry file";
    check_description(what, description)?;
    let meshes: Vec<&MeshFrame> = meshes.iter().filter(|m| !m.triangles.is_empty()).collect();
    let nodes: usize = meshes.iter().map(|m| m.vertices.len()).sum();
    if nodes > MAX_NODES {
        return Err(OutputError::invalid(
            what,
            format!("{nodes} wall vertices exceed the i8 field limit of {MAX_NODES}"),
        ));
    }
    let mut s = String::new();
    let _ = writeln!(s, "EnSight 6 geometry written by powdersim\n{description}");
    s.push_str("node id assign\nelement id assign\ncoordinates\n");
    let _ = writeln!(s, "{nodes:>8}");
    for m in &meshes {
        m.validate(what)?;
        check_description(what, m.name)?;
        for v in m.vertices {
            let _ = writeln!(s, "{}{}{}", e12_5(v.x)?, e12_5(v.y)?, e12_5(v.z)?);
        }
    }
    let mut first = 1usize;
    for (p, m) in meshes.iter().enumerate() {
        let _ = writeln!(
            s,
            "part{:>8}\n{}\ntria3\n{:>8}",
            p + 1,
            m.name,
            m.triangles.len()
        );
        for t in m.triangles {
            let [a, b, c] = t.map(|i| i as usize + first);
            let _ = writeln!(s, "{a:>8}{b:>8}{c:>8}");
        }
        first += m.vertices.len();
    }
    Ok(s)
}

/// The ASCII EnSight 6 measured/particle positions file (`particle coordinates`, ids 0..N-1).
pub fn measured_positions_text(
    description: &str,
    positions: &[DVec3],
) -> Result<String, OutputError> {
    let what = "EnSight particle file";
    check_description(what, description)?;
    if positions.len() > MAX_PARTICLES {
        return Err(OutputError::invalid(
            what,
            format!(
                "{} particles exceed the i8 id field limit of {MAX_PARTICLES}",
                positions.len()
            ),
        ));
    }
    let mut s = format!(
        "{description}\nparticle coordinates\n{:>8}\n",
        positions.len()
    );
    for (i, p) in positions.iter().enumerate() {
        let _ = writeln!(s, "{i:>8}{}{}{}", e12_5(p.x)?, e12_5(p.y)?, e12_5(p.z)?);
    }
    Ok(s)
}

/// An ASCII EnSight 6 scalar-per-node file: a description line, then six `e12.5` values a line.
pub fn scalar_per_node_text(description: &str, values: &[f64]) -> Result<String, OutputError> {
    check_description("EnSight scalar file", description)?;
    let mut s = format!("{description}\n");
    push_values(&mut s, values.iter().copied())?;
    Ok(s)
}

/// An ASCII EnSight 6 vector-per-node file: components interleaved, six values (two vectors) a line.
pub fn vector_per_node_text(description: &str, values: &[DVec3]) -> Result<String, OutputError> {
    check_description("EnSight vector file", description)?;
    let mut s = format!("{description}\n");
    push_values(&mut s, values.iter().flat_map(|v| v.to_array()))?;
    Ok(s)
}

/// The measured variables: case-file name, file extension, file description.
const VARIABLES: [(&str, &str, &str); 5] = [
    ("radius", "rad", "particle radius [m]"),
    ("colour", "col", "particle colour (group index)"),
    ("spin", "spn", "particle spin |angular velocity| [rad/s]"),
    ("force_n", "frn", "particle normal force [N]"),
    ("velocity", "vel", "particle velocity [m/s]"),
];

/// The EnSight 6 case file in the GFX layout for these time values.
pub fn case_text(data_dir: &str, padding: usize, start: usize, times: &[f64]) -> String {
    let w = "*".repeat(padding);
    let mut s = String::from("# EnSight 6 case file written by powdersim (GFX layout)\n\nFORMAT\ntype: ensight\n\nGEOMETRY\n");
    let _ = writeln!(s, "model: 1 {data_dir}/geometry_{w}.geo");
    let _ = writeln!(s, "measured: 1 {data_dir}/particle_{w}.pos\n\nVARIABLE");
    for (name, ext, _) in VARIABLES {
        let kind = if ext == "vel" { "vector" } else { "scalar" };
        let _ = writeln!(
            s,
            "{kind} per measured node: 1 {name} {data_dir}/particle_{w}.{ext}"
        );
    }
    let _ = writeln!(s, "\nTIME\ntime set: 1\nnumber of steps: {}", times.len());
    let _ = writeln!(
        s,
        "filename start number: {start}\nfilename increment: 1\ntime values:"
    );
    for t in times {
        let _ = writeln!(s, "{t:?}");
    }
    s
}

/// An EnSight 6 time series: writes each step's files, then rewrites the case file atomically.
#[derive(Debug, Clone)]
pub struct EnsightSeries {
    /// Folder holding the case file.
    dir: PathBuf,
    /// Case file name, e.g. `ensight.case`.
    case_name: String,
    /// Subfolder (relative to `dir`) for the step files.
    data_dir: String,
    /// Digits in step file numbers (the number of `*` wildcards).
    padding: usize,
    /// Times of the steps written so far (s).
    times: Vec<f64>,
}

/// Number of the first step file, as in GFX's case files.
const START_NUMBER: usize = 1;

impl EnsightSeries {
    /// A series with case file `dir/case_name` and step files in `dir/output/`, four-digit numbers.
    pub fn new(dir: impl Into<PathBuf>, case_name: &str) -> Result<Self, OutputError> {
        let dir = dir.into();
        if case_name.is_empty() || case_name.contains(['/', '\\', ' ']) {
            return Err(OutputError::invalid(
                format!("EnSight case in '{}'", dir.display()),
                format!("case file name '{case_name}' must be a plain file name without spaces or slashes"),
            ));
        }
        let data = dir.join("output");
        fs::create_dir_all(&data).map_err(|e| OutputError::io(&data, e))?;
        Ok(EnsightSeries {
            dir,
            case_name: case_name.to_owned(),
            data_dir: "output".into(),
            padding: 4,
            times: Vec::new(),
        })
    }

    /// The series of `dir/case_name` as a run killed part-way left it, continued with
    /// `digits`-digit step numbers: the steps with a time up to `before` (s), the restart's, are kept
    /// and the case file rewritten with them; later ones are written again. A missing
    /// case file is an empty series.
    pub fn continue_up_to(
        dir: impl Into<PathBuf>,
        case_name: &str,
        digits: usize,
        before: f64,
    ) -> Result<Self, OutputError> {
        let mut series = EnsightSeries::new(dir, case_name)?.with_padding(digits)?;
        let path = series.case_path();
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(series),
            Err(e) => return Err(OutputError::io(&path, e)),
        };
        let mut times = Vec::new();
        let mut lines = text
            .lines()
            .enumerate()
            .skip_while(|(_, l)| l.trim() != "time values:");
        lines.next();
        for (i, line) in lines {
            let t: f64 = line.trim().parse().map_err(|_| {
                OutputError::invalid(
                    format!("'{}' line {}", path.display(), i + 1),
                    format!("'{line}' is not a time value: the series cannot be continued; run again from the start"),
                )
            })?;
            if t <= before {
                times.push(t);
            }
        }
        let case = case_text(&series.data_dir, series.padding, START_NUMBER, &times);
        write_atomic(&path, case.as_bytes())?;
        series.times = times;
        Ok(series)
    }

    /// Uses `digits` digits (1..=9) in step file numbers instead of four.
    pub fn with_padding(mut self, digits: usize) -> Result<Self, OutputError> {
        if !(1..=9).contains(&digits) || !self.times.is_empty() {
            return Err(OutputError::invalid(
                "EnSight series",
                format!("padding {digits} must be 1..=9 and set before the first step"),
            ));
        }
        self.padding = digits;
        Ok(self)
    }

    /// Path of the case file.
    pub fn case_path(&self) -> PathBuf {
        self.dir.join(&self.case_name)
    }

    /// Times of the steps written so far (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Path of the step file `stem_NNNN.ext` (e.g. `particle`, 3, `rad`) for step number `number`.
    pub fn step_path(&self, stem: &str, number: usize, ext: &str) -> PathBuf {
        let name = format!("{stem}_{number:0w$}.{ext}", w = self.padding);
        self.dir.join(&self.data_dir).join(name)
    }

    /// Writes one step (particles and wall meshes at `time`, s) and rewrites the case file.
    ///
    /// Returns the step's file number. Times must increase strictly. On error the
    /// case file still lists only the previous, complete steps.
    pub fn write_step(
        &mut self,
        time: f64,
        particles: &ParticleFrame,
        meshes: &[MeshFrame],
    ) -> Result<usize, OutputError> {
        let what = format!("EnSight step at t = {time} s");
        if !time.is_finite() || self.times.last().is_some_and(|&last| time <= last) {
            return Err(OutputError::invalid(
                what,
                format!("time {time} s must be finite and later than the previous step's"),
            ));
        }
        let number = START_NUMBER + self.times.len();
        if number >= 10usize.pow(self.padding as u32) {
            return Err(OutputError::invalid(
                what,
                format!(
                    "step number {number} needs more than {} digits: use with_padding",
                    self.padding
                ),
            ));
        }
        particles.validate(&what)?;
        let desc = format!("time {time:?} s");
        let geo = geometry_text(&desc, meshes)?;
        write_atomic(&self.step_path("geometry", number, "geo"), geo.as_bytes())?;
        let pos = measured_positions_text(&desc, particles.positions)?;
        write_atomic(&self.step_path("particle", number, "pos"), pos.as_bytes())?;
        let spin: Vec<f64> = particles
            .angular_velocities
            .iter()
            .map(|w| w.length())
            .collect();
        let colour: Vec<f64> = particles.group.iter().map(|&g| f64::from(g)).collect();
        let scalars: [&[f64]; 4] = [particles.radii, &colour, &spin, particles.normal_force];
        for ((_, ext, d), values) in VARIABLES.iter().zip(scalars) {
            let text = scalar_per_node_text(d, values)?;
            write_atomic(&self.step_path("particle", number, ext), text.as_bytes())?;
        }
        let (_, ext, d) = VARIABLES[4];
        let vel = vector_per_node_text(d, particles.velocities)?;
        write_atomic(&self.step_path("particle", number, ext), vel.as_bytes())?;
        let mut times = self.times.clone();
        times.push(time);
        let case = case_text(&self.data_dir, self.padding, START_NUMBER, &times);
        write_atomic(&self.case_path(), case.as_bytes())?;
        self.times = times;
        Ok(number)
    }
}

#[cfg(test)]
#[path = "ensight_tests.rs"]
mod tests;
