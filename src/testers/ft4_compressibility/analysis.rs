//! The analysis of an FT4 compressibility test: the curve and when a hold may end.
//!
//! Method (Freeman, Powder Technol. 174 (2007) 25–33; Freeman Technology, "FT4
//! Compressibility" method note): the conditioned bed is split to the vessel's
//! height `h0`, then a vented piston applies a series of normal stresses σ, each
//! held by a servo while the piston position is logged. In a cylindrical vessel
//! of fixed cross-section A the volume is `V = A·h`, so the compressibility is
//! `CPS % = 100·(V0 − V)/V0 = 100·(h0 − h)/h0` and the bulk density at a step
//! is `ρ = m/(A·h)` for bed mass m.
//!
//! Compressed powder creeps roughly as a power law of time, `Δh ∝ t^n` with
//! n < 1 (time consolidation; Schulze, "Powders and Bulk Solids", ch. 3), so it
//! never strictly stops: the hold time is a reported test setting, and
//! [`hold_settled`] only decides the earliest moment a step may end.
//!
//! The piston itself is a load-controlled body of the engine
//! (`powdersim_systems::walls::servo`); SI throughout (m, s, N, Pa, kg).

use std::fmt;

/// One hold of the test: the stress asked for, the stress measured, and the bed height.
#[derive(Clone, Debug, PartialEq)]
pub struct CompressionStep {
    /// Target normal stress, Pa.
    pub target_normal_stress_pa: f64,
    /// Mean normal stress measured over the settled part of the hold, Pa.
    pub measured_normal_stress_pa: f64,
    /// Bed height (piston position above the vessel floor) at the end of the hold, m.
    pub bed_height_m: f64,
}

impl CompressionStep {
    /// A step from target stress (Pa), measured stress (Pa) and bed height (m).
    pub const fn new(target_pa: f64, measured_pa: f64, bed_height_m: f64) -> Self {
        Self {
            target_normal_stress_pa: target_pa,
            measured_normal_stress_pa: measured_pa,
            bed_height_m,
        }
    }
}

/// Bed mass and vessel cross-section, for bulk densities.
#[derive(Clone, Debug, PartialEq)]
pub struct BedMassAndArea {
    /// Mass of the split bed, kg.
    pub bed_mass_kg: f64,
    /// Inner cross-section of the vessel, m².
    pub vessel_area_m2: f64,
}

/// One point of the compressibility curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CompressibilityPoint {
    /// Target normal stress, Pa.
    pub target_normal_stress_pa: f64,
    /// Measured normal stress, Pa.
    pub measured_normal_stress_pa: f64,
    /// Bed height at the end of the hold, m.
    pub bed_height_m: f64,
    /// Volume change 100·(h0 − h)/h0, % (negative if the bed rose).
    pub compressibility_percent: f64,
    /// Bulk density m/(A·h), kg/m³, when bed mass and area were given.
    pub bulk_density_kg_per_m3: Option<f64>,
}

/// What is wrong with the compressibility input.
#[derive(Clone, Debug, PartialEq)]
pub enum CompressibilityError {
    /// The named quantity is NaN, infinite, zero or negative but must be > 0.
    NotPositive(&'static str),
    /// The named quantity is NaN or infinite.
    NotFinite(&'static str),
    /// No steps or no samples were given.
    EmptySeries,
    /// Sample times do not increase strictly at this index.
    TimeNotIncreasing(usize),
}

impl fmt::Display for CompressibilityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositive(what) => write!(f, "{what} must be finite and > 0; check units (SI)"),
            Self::NotFinite(what) => write!(f, "{what} is NaN or infinite; drop the bad sample"),
            Self::EmptySeries => write!(f, "the series is empty; record at least one step"),
            Self::TimeNotIncreasing(i) => write!(f, "sample {i} is not later than the one before"),
        }
    }
}

impl std::error::Error for CompressibilityError {}

fn positive(value: f64, what: &'static str) -> Result<f64, CompressibilityError> {
    let ok = value.is_finite() && value > 0.0;
    ok.then_some(value)
        .ok_or(CompressibilityError::NotPositive(what))
}

fn finite(value: f64, what: &'static str) -> Result<f64, CompressibilityError> {
    let ok = value.is_finite();
    ok.then_some(value)
        .ok_or(CompressibilityError::NotFinite(what))
}

/// Volume change 100·(h0 − h)/h0, % , for a fixed-area vessel (h0, h in m, > 0).
pub fn compressibility_percent(
    initial_bed_height_m: f64,
    bed_height_m: f64,
) -> Result<f64, CompressibilityError> {
    let h0 = positive(initial_bed_height_m, "the initial bed height")?;
    let h = positive(bed_height_m, "the bed height")?;
    Ok(100.0 * (h0 - h) / h0)
}

/// Bulk density ρ = m/(A·h), kg/m³.
pub fn bulk_density_kg_per_m3(
    bed: &BedMassAndArea,
    bed_height_m: f64,
) -> Result<f64, CompressibilityError> {
    let mass = positive(bed.bed_mass_kg, "the bed mass")?;
    let area = positive(bed.vessel_area_m2, "the vessel area")?;
    Ok(mass / (area * positive(bed_height_m, "the bed height")?))
}

/// The compressibility curve of a test: one point per step, in the given order;
/// densities only when `bed` is given.
pub fn compressibility_curve(
    initial_bed_height_m: f64,
    steps: &[CompressionStep],
    bed: Option<&BedMassAndArea>,
) -> Result<Vec<CompressibilityPoint>, CompressibilityError> {
    if steps.is_empty() {
        return Err(CompressibilityError::EmptySeries);
    }
    let to_point = |step: &CompressionStep| {
        let h = step.bed_height_m;
        let measured = step.measured_normal_stress_pa;
        Ok(CompressibilityPoint {
            target_normal_stress_pa: positive(step.target_normal_stress_pa, "a target stress")?,
            measured_normal_stress_pa: positive(measured, "a measured stress")?,
            bed_height_m: h,
            compressibility_percent: compressibility_percent(initial_bed_height_m, h)?,
            bulk_density_kg_per_m3: bed.map(|bed| bulk_density_kg_per_m3(bed, h)).transpose()?,
        })
    };
    steps.iter().map(to_point).collect()
}

/// Whether a hold may end: over the last `window_s` the bed height (samples of
/// `(t s, h m)`, time strictly increasing) spanned less than `tolerance_rel·h`
/// (max − min, against the latest h). `Ok(false)` while the samples do not yet
/// cover the whole window.
pub fn hold_settled(
    samples: &[(f64, f64)],
    window_s: f64,
    tolerance_rel: f64,
) -> Result<bool, CompressibilityError> {
    positive(window_s, "the settling window")?;
    positive(tolerance_rel, "the settling tolerance")?;
    let Some(&(t_last, h_last)) = samples.last() else {
        return Err(CompressibilityError::EmptySeries);
    };
    for (i, &(t, h)) in samples.iter().enumerate() {
        finite(t, "a sample time")?;
        positive(h, "a sampled bed height")?;
        if i > 0 && t <= samples[i - 1].0 {
            return Err(CompressibilityError::TimeNotIncreasing(i));
        }
    }
    let window_start_s = t_last - window_s;
    if samples[0].0 > window_start_s {
        return Ok(false);
    }
    // The last sample at or before the window start, so the window is fully covered.
    let first = samples.partition_point(|&(t, _)| t <= window_start_s) - 1;
    let heights = samples[first..].iter().map(|&(_, h)| h);
    let (low, high) = heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
        (lo.min(h), hi.max(h))
    });
    Ok(high - low < tolerance_rel * h_last)
}

#[cfg(test)]
mod tests {
    use super::*;
    use CompressibilityError as E;

    fn assert_rel(actual: f64, expected: f64, rel: f64) {
        let ok = (actual - expected).abs() <= rel * expected.abs();
        assert!(ok, "{actual} vs {expected}");
    }

    // 40 mm bed, 20 g, A = 1e-3 m² → ρ0 = 0.02/(1e-3·0.04) = 500 kg/m³.
    const BED: BedMassAndArea = BedMassAndArea {
        bed_mass_kg: 0.02,
        vessel_area_m2: 1e-3,
    };

    #[test]
    fn curve_matches_hand_values_and_is_monotonic() {
        let steps = [
            CompressionStep::new(1000.0, 1010.0, 0.0396),
            CompressionStep::new(2000.0, 1990.0, 0.0392),
            CompressionStep::new(4000.0, 4020.0, 0.0386),
            CompressionStep::new(8000.0, 7990.0, 0.0380),
        ];
        let curve = compressibility_curve(0.04, &steps, Some(&BED)).unwrap();
        // 100·(40 − 39.6)/40 = 1 %, then 2 %, 3.5 %, 5 %.
        for (point, percent) in curve.iter().zip([1.0, 2.0, 3.5, 5.0]) {
            assert_rel(point.compressibility_percent, percent, 1e-9);
        }
        // ρ = 0.02/(1e-3·0.0392) = 510.204 kg/m³.
        assert_rel(
            curve[1].bulk_density_kg_per_m3.unwrap(),
            510.2040816326531,
            1e-12,
        );
        assert_eq!(curve[2].measured_normal_stress_pa, 4020.0);
        for pair in curve.windows(2) {
            assert!(pair[1].compressibility_percent > pair[0].compressibility_percent);
            assert!(pair[1].bulk_density_kg_per_m3 > pair[0].bulk_density_kg_per_m3);
        }
        let without_mass = compressibility_curve(0.04, &steps, None).unwrap();
        assert_eq!(without_mass[0].bulk_density_kg_per_m3, None);
    }

    #[test]
    fn bad_curve_input_is_an_error() {
        let step = CompressionStep::new(1000.0, 1000.0, 0.039);
        let not_positive = |h0, h| matches!(compressibility_percent(h0, h), Err(E::NotPositive(_)));
        assert!(not_positive(0.0, 0.039) && not_positive(-0.04, 0.039));
        assert!(not_positive(0.04, f64::NAN) && not_positive(0.04, 0.0));
        assert_eq!(compressibility_curve(0.04, &[], None), Err(E::EmptySeries));
        let zero_stress = CompressionStep::new(0.0, 1000.0, 0.039);
        assert!(compressibility_curve(0.04, &[zero_stress], None).is_err());
        let no_mass = BedMassAndArea {
            bed_mass_kg: 0.0,
            ..BED
        };
        assert!(compressibility_curve(0.04, &[step], Some(&no_mass)).is_err());
        assert!(E::EmptySeries.to_string().contains("at least one"));
    }

    #[test]
    fn creeping_bed_settles_only_once_the_creep_rate_is_small() {
        // h = 0.04 − 1e-4·t^0.3: the change over the last 1 s ≈ 3e-5·t^−0.7 m,
        // below 1e-4·h ≈ 4e-6 m once t > (7.5)^(1/0.7) ≈ 17.8 s.
        let creep = |t: f64| 0.04 - 1e-4 * t.powf(0.3);
        let times = (0..=3000).map(|i| i as f64 * 0.01);
        let samples: Vec<(f64, f64)> = times.map(|t| (t, creep(t))).collect();
        assert!(!hold_settled(&samples[..1001], 1.0, 1e-4).unwrap());
        assert!(hold_settled(&samples, 1.0, 1e-4).unwrap());
        let short_history = hold_settled(&samples[..50], 1.0, 1.0);
        assert_eq!(short_history, Ok(false), "window not yet covered");
        assert_eq!(hold_settled(&[], 1.0, 1e-4), Err(E::EmptySeries));
        let backwards = [(0.0, 0.04), (1.0, 0.04), (1.0, 0.04)];
        let result = hold_settled(&backwards, 0.5, 1e-4);
        assert_eq!(result, Err(E::TimeNotIncreasing(2)));
        assert!(hold_settled(&samples, 0.0, 1e-4).is_err());
        assert!(hold_settled(&[(f64::NAN, 0.04)], 1.0, 1e-4).is_err());
    }
}
