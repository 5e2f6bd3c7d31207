//! FT4 flow energy as pure functions on a sample series (SI inside: J, m, N, N·m, s).
//!
//! **Physically correct energy** (what the FT4 instrument computes,
//! `E = ∫ (T/(R tan α) + F) dH`): per sample interval the axial-force work
//! (trapezoid of the axial force × the axial travel) plus the torque work
//! (trapezoid of the torque × the angle actually rotated, ω Δt for a time
//! series, or a given |Δθ| for per-height data).
//!
//! **Thesis formula** (thesis eq. 3.3, 3.5, 3.8), kept only so numbers can be
//! compared with the thesis: it uses the force *magnitude* |F| instead of the
//! axial force, |T_i + T_{i+1}|/2, and the angle ω Δt cos α / sin α, which is
//! cot 5° ≈ 11.43 times the angle actually rotated (it substitutes the tip's
//! travel for the axial travel). Functions computing it are named `thesis_*`.
//!
//! Sign conventions of [`Ft4Sample`]: `axial_force` is the axial component of
//! the force *on the blade*, positive upwards (so positive resists a downward
//! motion); `torque` is the torque on the blade about its axis, positive when
//! it resists the rotation. Work done by the blade on the powder is then
//! `-F̄ Δh` (positive going down against an upward force, and going up against a
//! downward one) plus `T̄ |Δθ|`.
//!
//! Units at the edges: J/m reported as mJ/mm is the same number; J/kg reported
//! as mJ/g is the same number; multiply joules by 1000 for mJ.

use powdersim_systems::Vec3 as DVec3;

/// One sample of the blade's state and load (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ft4Sample {
    /// Time (s).
    pub time: f64,
    /// Height of the blade tip (its lowest point) above the vessel base (m).
    pub height: f64,
    /// Axial force on the blade (N), positive upwards, i.e. resisting a downward motion.
    pub axial_force: f64,
    /// Total force on the blade (N), used only by the thesis formula's |F|.
    pub force: DVec3,
    /// Torque on the blade about its axis (N·m), positive when resisting the rotation.
    pub torque: f64,
    /// Angular speed of the blade about its axis (rad/s); its sign is ignored.
    pub omega: f64,
}

/// Why an FT4 energy could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Ft4Error {
    /// Fewer samples than the computation needs.
    #[error("an FT4 series needs at least {needed} samples, got {got}")]
    TooFewSamples {
        /// Minimum number of samples.
        needed: usize,
        /// Number given.
        got: usize,
    },
    /// A sample holds a NaN or infinity.
    #[error("FT4 sample {index}: {field} is {value}, not a finite number")]
    NotFinite {
        /// Zero-based sample index.
        index: usize,
        /// Field name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Time decreases between two samples.
    #[error("FT4 sample {index}: time {time} s is earlier than the previous sample's {previous} s; samples must be in time order")]
    TimeGoesBack {
        /// Zero-based sample index.
        index: usize,
        /// Its time (s).
        time: f64,
        /// The previous sample's time (s).
        previous: f64,
    },
    /// A parameter is out of range (the message says which and why).
    #[error("{0}")]
    InvalidParameter(String),
}

/// Energy of one sample interval, split by origin (J).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct IntervalEnergy {
    /// Work of the axial force (J).
    pub axial: f64,
    /// Work of the torque (J).
    pub rotational: f64,
}

impl IntervalEnergy {
    /// Axial plus rotational work (J).
    pub fn total(&self) -> f64 {
        self.axial + self.rotational
    }
}

/// Direction of a blade traverse.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Traverse {
    /// Blade moving down (height decreasing): the confined test, BFE.
    Down,
    /// Blade moving up (height increasing): the unconfined test, SE.
    Up,
}

/// Checks a series: enough samples, all finite, time non-decreasing.
pub fn validate_samples(samples: &[Ft4Sample], needed: usize) -> Result<(), Ft4Error> {
    if samples.len() < needed {
        return Err(Ft4Error::TooFewSamples {
            needed,
            got: samples.len(),
        });
    }
    for (index, s) in samples.iter().enumerate() {
        let fields = [
            ("time", s.time),
            ("height", s.height),
            ("axial_force", s.axial_force),
            ("force.x", s.force.x),
            ("force.y", s.force.y),
            ("force.z", s.force.z),
            ("torque", s.torque),
            ("omega", s.omega),
        ];
        if let Some(&(field, value)) = fields.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Ft4Error::NotFinite {
                index,
                field,
                value,
            });
        }
        if index > 0 && s.time < samples[index - 1].time {
            let previous = samples[index - 1].time;
            return Err(Ft4Error::TimeGoesBack {
                index,
                time: s.time,
                previous,
            });
        }
    }
    Ok(())
}

/// Physically correct energy of the interval a→b, with the angle rotated = mean |ω| × Δt.
pub fn interval_energy(a: &Ft4Sample, b: &Ft4Sample) -> IntervalEnergy {
    let angle = 0.5 * (a.omega.abs() + b.omega.abs()) * (b.time - a.time);
    interval_energy_with_angle(a, b, angle)
}

/// Physically correct energy of the interval a→b for a given rotated angle |Δθ| (rad).
pub fn interval_energy_with_angle(a: &Ft4Sample, b: &Ft4Sample, angle: f64) -> IntervalEnergy {
    IntervalEnergy {
        axial: -0.5 * (a.axial_force + b.axial_force) * (b.height - a.height),
        rotational: 0.5 * (a.torque + b.torque) * angle.abs(),
    }
}

/// THESIS FORMULA (eq. 3.3, 3.5, 3.8) for the interval a→b: (|F_a|+|F_b|)/2 · |Δh| plus
/// |T_a+T_b|/2 · ω Δt cot α, with ω the mean |ω| and α the helix angle (rad).
pub fn thesis_interval_energy(a: &Ft4Sample, b: &Ft4Sample, helix_angle: f64) -> IntervalEnergy {
    let omega = 0.5 * (a.omega.abs() + b.omega.abs());
    let angle = omega * (b.time - a.time) * helix_angle.cos() / helix_angle.sin();
    thesis_interval_energy_with_angle(a, b, angle)
}

/// THESIS FORMULA (eq. 3.3, 3.5) for the interval a→b with a given angle α_i (rad).
pub fn thesis_interval_energy_with_angle(
    a: &Ft4Sample,
    b: &Ft4Sample,
    angle: f64,
) -> IntervalEnergy {
    IntervalEnergy {
        axial: 0.5 * (a.force.length() + b.force.length()) * (b.height - a.height).abs(),
        rotational: 0.5 * (a.torque + b.torque).abs() * angle.abs(),
    }
}

/// Physically correct energies of every interval of a time series (ω Δt angles).
pub fn interval_energies(samples: &[Ft4Sample]) -> Result<Vec<IntervalEnergy>, Ft4Error> {
    validate_samples(samples, 2)?;
    Ok(samples
        .windows(2)
        .map(|w| interval_energy(&w[0], &w[1]))
        .collect())
}

/// THESIS FORMULA energies of every interval of a time series (eq. 3.3, 3.5, 3.8).
pub fn thesis_interval_energies(
    samples: &[Ft4Sample],
    helix_angle: f64,
) -> Result<Vec<IntervalEnergy>, Ft4Error> {
    validate_samples(samples, 2)?;
    check_helix(helix_angle)?;
    Ok(samples
        .windows(2)
        .map(|w| thesis_interval_energy(&w[0], &w[1], helix_angle))
        .collect())
}

/// Physically correct energies with one given rotated angle per interval (rad).
pub fn interval_energies_with_angles(
    samples: &[Ft4Sample],
    angles: &[f64],
) -> Result<Vec<IntervalEnergy>, Ft4Error> {
    check_angles(samples, angles)?;
    Ok(samples
        .windows(2)
        .zip(angles)
        .map(|(w, &a)| interval_energy_with_angle(&w[0], &w[1], a))
        .collect())
}

/// THESIS FORMULA energies (eq. 3.3, 3.5) with one given angle per interval (rad).
pub fn thesis_interval_energies_with_angles(
    samples: &[Ft4Sample],
    angles: &[f64],
) -> Result<Vec<IntervalEnergy>, Ft4Error> {
    check_angles(samples, angles)?;
    Ok(samples
        .windows(2)
        .zip(angles)
        .map(|(w, &a)| thesis_interval_energy_with_angle(&w[0], &w[1], a))
        .collect())
}

/// Checks the samples and that there is one finite angle per interval.
fn check_angles(samples: &[Ft4Sample], angles: &[f64]) -> Result<(), Ft4Error> {
    validate_samples(samples, 2)?;
    if angles.len() + 1 != samples.len() {
        return Err(Ft4Error::InvalidParameter(format!(
            "{} angles given for {} samples: give one angle per interval ({})",
            angles.len(),
            samples.len(),
            samples.len() - 1
        )));
    }
    match angles.iter().position(|a| !a.is_finite()) {
        Some(i) => Err(Ft4Error::InvalidParameter(format!(
            "angle {i} is {}, not finite",
            angles[i]
        ))),
        None => Ok(()),
    }
}

/// Checks that a helix angle (rad) is strictly between 0 and π/2.
fn check_helix(helix_angle: f64) -> Result<(), Ft4Error> {
    if helix_angle > 0.0 && helix_angle < std::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(Ft4Error::InvalidParameter(format!("helix angle {helix_angle} rad must be between 0 and π/2 (the FT4's is 5° = 0.0873 rad)")))
    }
}

/// Cumulative energy (J) at every sample: 0 at the first, then the running sum of the intervals.
pub fn cumulative_energy(intervals: &[IntervalEnergy]) -> Vec<f64> {
    std::iter::once(0.0)
        .chain(intervals.iter().scan(0.0, |e, i| {
            *e += i.total();
            Some(*e)
        }))
        .collect()
}

/// One point of the energy gradient curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradientPoint {
    /// Mid-height of the interval (m).
    pub height: f64,
    /// dE/dH over the interval (J/m, the same number as mJ/mm).
    pub gradient: f64,
}

/// Energy gradient dE/dH per interval (J/m ≡ mJ/mm) at the interval mid-heights; intervals without travel are skipped.
pub fn energy_gradient(
    samples: &[Ft4Sample],
    intervals: &[IntervalEnergy],
) -> Result<Vec<GradientPoint>, Ft4Error> {
    check_intervals(samples, intervals)?;
    Ok(samples
        .windows(2)
        .zip(intervals)
        .filter(|(w, _)| w[1].height != w[0].height)
        .map(|(w, e)| GradientPoint {
            height: 0.5 * (w[0].height + w[1].height),
            gradient: e.total() / (w[1].height - w[0].height).abs(),
        })
        .collect())
}

/// Checks that there is one interval energy per sample interval.
fn check_intervals(samples: &[Ft4Sample], intervals: &[IntervalEnergy]) -> Result<(), Ft4Error> {
    if intervals.len() + 1 != samples.len() {
        return Err(Ft4Error::InvalidParameter(format!(
            "{} interval energies for {} samples: there must be exactly one per interval",
            intervals.len(),
            samples.len()
        )));
    }
    Ok(())
}

/// Sum of the interval energies (J) over the intervals moving in `direction` (no-travel intervals excluded).
pub fn traverse_energy(
    samples: &[Ft4Sample],
    intervals: &[IntervalEnergy],
    direction: Traverse,
) -> Result<f64, Ft4Error> {
    check_intervals(samples, intervals)?;
    Ok(samples
        .windows(2)
        .zip(intervals)
        .filter(|(w, _)| match direction {
            Traverse::Down => w[1].height < w[0].height,
            Traverse::Up => w[1].height > w[0].height,
        })
        .map(|(_, e)| e.total())
        .sum())
}

/// The interval energies between consecutive values of a running work total (J), e.g.
/// the blade's work summed every step and read at each sample.
pub fn intervals_of_running_work(work: &[IntervalEnergy]) -> Vec<IntervalEnergy> {
    work.windows(2)
        .map(|w| IntervalEnergy {
            axial: w[1].axial - w[0].axial,
            rotational: w[1].rotational - w[0].rotational,
        })
        .collect()
}

/// Basic Flowability Energy (J): physically correct energy over the downward traverse.
pub fn basic_flowability_energy(samples: &[Ft4Sample]) -> Result<f64, Ft4Error> {
    traverse_energy(samples, &interval_energies(samples)?, Traverse::Down)
}

/// THESIS FORMULA BFE (J): eq. 3.9 summing eq. 3.3 + 3.5 with eq. 3.8's angle over the downward traverse.
pub fn thesis_basic_flowability_energy(
    samples: &[Ft4Sample],
    helix_angle: f64,
) -> Result<f64, Ft4Error> {
    traverse_energy(
        samples,
        &thesis_interval_energies(samples, helix_angle)?,
        Traverse::Down,
    )
}

/// Specific Energy (J/kg ≡ mJ/g): physically correct energy over the upward traverse divided by the bed mass (kg).
pub fn specific_energy(samples: &[Ft4Sample], bed_mass: f64) -> Result<f64, Ft4Error> {
    check_positive("bed mass (kg)", bed_mass)?;
    Ok(traverse_energy(samples, &interval_energies(samples)?, Traverse::Up)? / bed_mass)
}

/// Errors unless `value` is finite and strictly positive.
fn check_positive(name: &str, value: f64) -> Result<(), Ft4Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Ft4Error::InvalidParameter(format!(
            "{name} is {value}; it must be a positive number"
        )))
    }
}

/// Mass (kg) of a bed of solid spheres with these radii (m) and one material density (kg/m³).
pub fn bed_mass_of_spheres(radii: &[f64], density: f64) -> Result<f64, Ft4Error> {
    check_positive("particle density (kg/m³)", density)?;
    if let Some(i) = radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(Ft4Error::InvalidParameter(format!(
            "particle radius {i} is {}; radii must be positive",
            radii[i]
        )));
    }
    let volume: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    Ok(volume * density)
}

/// Conditioned bulk density (kg/m³): bed mass / (vessel cross-section × bed height).
pub fn conditioned_bulk_density(
    bed_mass: f64,
    vessel_diameter: f64,
    bed_height: f64,
) -> Result<f64, Ft4Error> {
    check_positive("bed mass (kg)", bed_mass)?;
    check_positive("vessel diameter (m)", vessel_diameter)?;
    check_positive("bed height (m)", bed_height)?;
    let area = std::f64::consts::PI * 0.25 * vessel_diameter * vessel_diameter;
    Ok(bed_mass / (area * bed_height))
}

/// Angle (rad) the blade rotates while travelling |Δh| along a helix of angle α at radius R: |Δh| / (R tan α).
///
/// This is also thesis eq. 3.7 before its conversion to degrees.
pub fn helix_rotation_angle(dh: f64, blade_radius: f64, helix_angle: f64) -> f64 {
    dh.abs() / (blade_radius * helix_angle.tan())
}

/// Angle (rad) rotated while travelling |Δh| at axial speed `axial_speed` and angular speed `omega`: |Δh| |ω| / |v|.
pub fn rotation_angle_from_speeds(dh: f64, omega: f64, axial_speed: f64) -> f64 {
    dh.abs() * omega.abs() / axial_speed.abs()
}

/// THESIS FORMULA eq. 3.7 as printed: α_i = cot α · 360/(2π r) · x_i, in DEGREES (feeding it to eq. 3.5 would add a factor 180/π).
pub fn thesis_eq37_angle_degrees(dh: f64, blade_radius: f64, helix_angle: f64) -> f64 {
    helix_angle.cos() / helix_angle.sin() * 360.0 / (2.0 * std::f64::consts::PI * blade_radius)
        * dh.abs()
}

/// Rotated angle (rad) of every interval from the height steps alone (helix geometry, [`helix_rotation_angle`]).
pub fn angles_from_heights(
    samples: &[Ft4Sample],
    blade_radius: f64,
    helix_angle: f64,
) -> Result<Vec<f64>, Ft4Error> {
    validate_samples(samples, 2)?;
    check_positive("blade radius (m)", blade_radius)?;
    check_helix(helix_angle)?;
    Ok(samples
        .windows(2)
        .map(|w| helix_rotation_angle(w[1].height - w[0].height, blade_radius, helix_angle))
        .collect())
}

#[cfg(test)]
#[path = "energy_tests.rs"]
mod tests;
