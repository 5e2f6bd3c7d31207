//! Yield-locus analysis of an FT4 rotational shear-cell test.
//!
//! Method (ASTM D7891; Jenike, Bulletin 123, 1964; Schulze, "Powders and Bulk
//! Solids", ch. 3): the sample is pre-sheared to steady state at the
//! normal stress `σ_pre`, giving the steady shear stress `τ_pre` (the mean of
//! the pre-shear values). It is then sheared to incipient failure at lower
//! normal stresses `σ_i`, giving peak shear stresses `τ_i`.
//!
//! * The yield locus is the least-squares line `τ = c + σ·tanφ` through the
//!   shear points only; the pre-shear point is *not* used in the fit
//!   (Freeman, ASTM D7891). Its intercept `c` is the cohesion, reported as
//!   fitted (it may be slightly negative), with the coefficient of
//!   determination R².
//! * A Mohr circle with centre `p` on the σ axis is tangent to the line when
//!   its radius equals the distance from `(p, 0)` to the line:
//!   `R = (p + c/tanφ)·sinφ = p·sinφ + c·cosφ`.
//! * Unconfined yield strength `σ_c`: the circle through the origin (`p = R`)
//!   gives `R = c·cosφ/(1 − sinφ)`, so `σ_c = 2R = 2c(1 + sinφ)/cosφ`
//!   (clipped to 0 when `c ≤ 0`: no cohesion, no strength).
//! * Major principal (consolidation) stress `σ_1`: the circle through the
//!   pre-shear point and tangent to the locus. Inserting `R(p)` into
//!   `(σ_pre − p)² + τ_pre² = R²` gives the quadratic
//!   `(1 − sin²φ)p² − 2(σ_pre + c·sinφ·cosφ)p + σ_pre² + τ_pre² − c²cos²φ = 0`.
//!   The larger root is taken (the standard construction: its tangent point
//!   lies at or beyond the pre-shear point); `σ_1 = p + R`.
//! * Effective angle of internal friction: `sin φ_e = R/p` of the σ_1 circle;
//!   linearised angle of internal friction `φ_lin = atan(tanφ)`.
//! * Flow function `ffc = σ_1/σ_c`, classified after Jenike.

use std::fmt;

/// A point in the (normal stress, shear stress) plane, both in Pa.
#[derive(Clone, Debug, PartialEq)]
pub struct StressPoint {
    /// Normal stress σ, Pa (compressive positive).
    pub normal_stress_pa: f64,
    /// Shear stress τ, Pa.
    pub shear_stress_pa: f64,
}

impl StressPoint {
    /// The point (σ, τ), both in Pa.
    pub const fn new(normal_stress_pa: f64, shear_stress_pa: f64) -> Self {
        Self {
            normal_stress_pa,
            shear_stress_pa,
        }
    }
}

/// The fitted linear yield locus `τ = c + σ·tanφ`.
#[derive(Clone, Debug, PartialEq)]
pub struct YieldLocus {
    /// Slope tanφ (dimensionless, > 0).
    pub slope: f64,
    /// Intercept c (cohesion), Pa, as fitted (may be slightly negative).
    pub cohesion_pa: f64,
    /// Coefficient of determination R² of the fit (1 for collinear points).
    pub r_squared: f64,
}

impl YieldLocus {
    /// Linearised angle of internal friction φ_lin = atan(slope), radians.
    pub fn angle_of_internal_friction_rad(&self) -> f64 {
        self.slope.atan()
    }
}

/// A Mohr stress circle with its centre on the σ axis.
#[derive(Clone, Debug, PartialEq)]
pub struct MohrCircle {
    /// Centre p (mean of the principal stresses), Pa.
    pub centre_pa: f64,
    /// Radius R (maximum shear stress), Pa.
    pub radius_pa: f64,
    /// Point where the circle touches the yield locus.
    pub tangent_point: StressPoint,
}

impl MohrCircle {
    /// Major principal stress σ1 = p + R, Pa.
    pub fn major_principal_stress_pa(&self) -> f64 {
        self.centre_pa + self.radius_pa
    }
    /// Minor principal stress σ2 = p − R, Pa.
    pub fn minor_principal_stress_pa(&self) -> f64 {
        self.centre_pa - self.radius_pa
    }
}

/// Jenike's flowability class from the flow function ffc.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flowability {
    /// ffc < 1.
    NotFlowing,
    /// 1 ≤ ffc < 2.
    VeryCohesive,
    /// 2 ≤ ffc < 4.
    Cohesive,
    /// 4 ≤ ffc < 10.
    EasyFlowing,
    /// ffc ≥ 10 (including infinity for a cohesionless powder).
    FreeFlowing,
}

/// Full result of one shear-cell test.
#[derive(Clone, Debug, PartialEq)]
pub struct ShearCellAnalysis {
    /// Fitted yield locus.
    pub yield_locus: YieldLocus,
    /// Circle through the origin tangent to the locus (diameter = σ_c).
    pub unconfined_yield_circle: MohrCircle,
    /// Circle through the pre-shear point tangent to the locus (gives σ_1).
    pub consolidation_circle: MohrCircle,
    /// Unconfined yield strength σ_c (UYS), Pa; 0 when c ≤ 0.
    pub unconfined_yield_strength_pa: f64,
    /// Major principal (consolidation) stress σ_1 (MPS), Pa.
    pub major_principal_stress_pa: f64,
    /// Linearised angle of internal friction φ_lin, radians.
    pub angle_of_internal_friction_rad: f64,
    /// Effective angle of internal friction φ_e, radians; `None` when the
    /// consolidation circle reaches σ ≤ 0 (then sin φ_e = R/p ≥ 1).
    pub effective_angle_of_internal_friction_rad: Option<f64>,
    /// Flow function ffc = σ_1/σ_c; `f64::INFINITY` when σ_c = 0 (c ≤ 0).
    pub flow_function: f64,
    /// Jenike classification of `flow_function`.
    pub flowability: Flowability,
}

/// What is wrong with the shear-test input.
#[derive(Clone, Debug, PartialEq)]
pub enum YieldLocusError {
    /// Fewer than two shear points were given (the number given).
    TooFewPoints(usize),
    /// The pre-shear series is empty.
    EmptyPreShearSeries,
    /// The named stress is NaN or infinite.
    NonFiniteValue(&'static str),
    /// The named stress must be positive but is not.
    NonPositiveStress(&'static str),
    /// All shear points have the same normal stress; no line can be fitted.
    IdenticalNormalStresses,
    /// The fitted slope tanφ (the value) is not positive.
    NonPositiveSlope(f64),
    /// A shear point (its index) is not below the pre-shear normal stress.
    ShearPointNotBelowPreShear(usize),
    /// No circle through the pre-shear point is tangent to the locus.
    NoConsolidationCircle,
}

impl fmt::Display for YieldLocusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints(n) => write!(f, "{n} shear points given; measure at least 2"),
            Self::EmptyPreShearSeries => write!(f, "no pre-shear values; pass the steady samples"),
            Self::NonFiniteValue(what) => write!(f, "{what} is NaN or infinite; drop it"),
            Self::NonPositiveStress(what) => write!(f, "{what} must be > 0; check units, sign"),
            Self::IdenticalNormalStresses => write!(f, "one normal stress only; shear at two"),
            Self::NonPositiveSlope(s) => write!(f, "yield-locus slope {s} ≤ 0; check for outliers"),
            Self::ShearPointNotBelowPreShear(i) => write!(f, "shear point {i} is not below σ_pre"),
            Self::NoConsolidationCircle => write!(
                f,
                "pre-shear point lies above the yield locus, so no tangent Mohr circle passes \
                 through it; check that pre-shear reached steady state and the units"
            ),
        }
    }
}

impl std::error::Error for YieldLocusError {}

fn check_finite(value: f64, what: &'static str) -> Result<f64, YieldLocusError> {
    (value.is_finite().then_some(value)).ok_or(YieldLocusError::NonFiniteValue(what))
}

fn check_positive(value: f64, what: &'static str) -> Result<f64, YieldLocusError> {
    (check_finite(value, what)? > 0.0)
        .then_some(value)
        .ok_or(YieldLocusError::NonPositiveStress(what))
}

/// Steady pre-shear shear stress τ_pre as the mean of the pre-shear values, Pa.
pub fn mean_pre_shear_stress_pa(values_pa: &[f64]) -> Result<f64, YieldLocusError> {
    if values_pa.is_empty() {
        return Err(YieldLocusError::EmptyPreShearSeries);
    }
    let mean_pa = values_pa.iter().sum::<f64>() / values_pa.len() as f64;
    check_positive(mean_pa, "the mean pre-shear shear stress")
}

/// Least-squares line `τ = c + σ·tanφ` through the shear points (the pre-shear
/// point is not part of the fit). Needs ≥ 2 points with σ > 0 and distinct σ.
pub fn fit_yield_locus(shear_points: &[StressPoint]) -> Result<YieldLocus, YieldLocusError> {
    if shear_points.len() < 2 {
        return Err(YieldLocusError::TooFewPoints(shear_points.len()));
    }
    for point in shear_points {
        check_positive(point.normal_stress_pa, "a shear-point normal stress")?;
        check_finite(point.shear_stress_pa, "a shear-point shear stress")?;
    }
    let n = shear_points.len() as f64;
    let mean_sigma = shear_points.iter().map(|p| p.normal_stress_pa).sum::<f64>() / n;
    let mean_tau = shear_points.iter().map(|p| p.shear_stress_pa).sum::<f64>() / n;
    let (mut s_xx, mut s_xy, mut s_yy) = (0.0, 0.0, 0.0);
    for point in shear_points {
        let dx = point.normal_stress_pa - mean_sigma;
        let dy = point.shear_stress_pa - mean_tau;
        s_xx += dx * dx;
        s_xy += dx * dy;
        s_yy += dy * dy;
    }
    if s_xx <= f64::EPSILON * mean_sigma * mean_sigma * n {
        return Err(YieldLocusError::IdenticalNormalStresses);
    }
    let slope = s_xy / s_xx;
    if !slope.is_finite() || slope <= 0.0 {
        return Err(YieldLocusError::NonPositiveSlope(slope));
    }
    // SS_res = S_yy − slope·S_xy for the least-squares line.
    let r_squared = (slope * s_xy / s_yy).min(1.0);
    Ok(YieldLocus {
        slope,
        cohesion_pa: mean_tau - slope * mean_sigma,
        r_squared,
    })
}

/// Standard error of the fitted cohesion (the intercept), Pa:
/// `s·sqrt(1/n + σ̄²/S_σσ)` with `s² = Σ residual²/(n − 2)`; `None` with fewer than three
/// points (a line through two points has no residual to judge it by).
pub fn cohesion_standard_error_pa(shear_points: &[StressPoint], locus: &YieldLocus) -> Option<f64> {
    let n = shear_points.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mean_sigma = shear_points.iter().map(|p| p.normal_stress_pa).sum::<f64>() / nf;
    let s_xx: f64 = shear_points
        .iter()
        .map(|p| (p.normal_stress_pa - mean_sigma).powi(2))
        .sum();
    let residuals: f64 = shear_points
        .iter()
        .map(|p| (p.shear_stress_pa - locus.cohesion_pa - locus.slope * p.normal_stress_pa).powi(2))
        .sum();
    let s2 = residuals / (nf - 2.0);
    Some((s2 * (1.0 / nf + mean_sigma * mean_sigma / s_xx)).sqrt())
}

/// Circle with centre `centre_pa` tangent to the locus; the tangent point is the
/// foot of the perpendicular from the centre: `(p − R sinφ, R cosφ)`.
fn tangent_circle(locus: &YieldLocus, centre_pa: f64) -> MohrCircle {
    let phi = locus.angle_of_internal_friction_rad();
    let radius_pa = centre_pa * phi.sin() + locus.cohesion_pa * phi.cos();
    MohrCircle {
        centre_pa,
        radius_pa,
        tangent_point: StressPoint::new(centre_pa - radius_pa * phi.sin(), radius_pa * phi.cos()),
    }
}

/// Circle through the origin tangent to the locus; its diameter is σ_c =
/// 2c(1 + sinφ)/cosφ. For c ≤ 0 it degenerates to the point circle at 0.
pub fn unconfined_yield_circle(locus: &YieldLocus) -> MohrCircle {
    let phi = locus.angle_of_internal_friction_rad();
    let cohesion_pa = locus.cohesion_pa.max(0.0);
    let clipped = YieldLocus {
        cohesion_pa,
        ..locus.clone()
    };
    tangent_circle(&clipped, cohesion_pa * phi.cos() / (1.0 - phi.sin()))
}

/// The larger circle through the pre-shear point tangent to the locus; its
/// major principal stress is σ_1 (MPS).
pub fn consolidation_circle(
    locus: &YieldLocus,
    pre_shear: &StressPoint,
) -> Result<MohrCircle, YieldLocusError> {
    let sigma_pre = check_positive(pre_shear.normal_stress_pa, "the pre-shear normal stress")?;
    let tau_pre = check_positive(pre_shear.shear_stress_pa, "the pre-shear shear stress")?;
    let phi = locus.angle_of_internal_friction_rad();
    let (sin_phi, c_cos_phi) = (phi.sin(), locus.cohesion_pa * phi.cos());
    // a·p² − 2b·p + d = 0 from (σ_pre − p)² + τ_pre² = (p sinφ + c cosφ)².
    let a = 1.0 - sin_phi * sin_phi;
    let b = sigma_pre + sin_phi * c_cos_phi;
    let d = sigma_pre * sigma_pre + tau_pre * tau_pre - c_cos_phi * c_cos_phi;
    let discriminant = b * b - a * d;
    // A pre-shear point exactly on the locus gives a double root; allow rounding.
    if discriminant.is_nan() || discriminant < -1e-12 * b * b {
        return Err(YieldLocusError::NoConsolidationCircle);
    }
    let circle = tangent_circle(locus, (b + discriminant.max(0.0).sqrt()) / a);
    if !(circle.radius_pa > 0.0 && circle.centre_pa > 0.0) {
        return Err(YieldLocusError::NoConsolidationCircle);
    }
    Ok(circle)
}

/// Jenike classification of a flow function (∞ allowed); NaN or ffc ≤ 0 is an error.
pub fn classify_flow_function(flow_function: f64) -> Result<Flowability, YieldLocusError> {
    if flow_function.is_nan() || flow_function <= 0.0 {
        return Err(YieldLocusError::NonPositiveStress("the flow function"));
    }
    Ok(match flow_function {
        f if f < 1.0 => Flowability::NotFlowing,
        f if f < 2.0 => Flowability::VeryCohesive,
        f if f < 4.0 => Flowability::Cohesive,
        f if f < 10.0 => Flowability::EasyFlowing,
        _ => Flowability::FreeFlowing,
    })
}

/// Complete analysis: fit, both Mohr circles, angles, ffc and its class.
/// Every shear point must lie below the pre-shear normal stress.
pub fn analyse_shear_test(
    pre_shear: &StressPoint,
    shear_points: &[StressPoint],
) -> Result<ShearCellAnalysis, YieldLocusError> {
    let sigma_pre = check_positive(pre_shear.normal_stress_pa, "the pre-shear normal stress")?;
    let yield_locus = fit_yield_locus(shear_points)?;
    let not_below_pre_shear = |p: &StressPoint| p.normal_stress_pa >= sigma_pre;
    if let Some(index) = shear_points.iter().position(not_below_pre_shear) {
        return Err(YieldLocusError::ShearPointNotBelowPreShear(index));
    }
    let consolidation_circle = consolidation_circle(&yield_locus, pre_shear)?;
    analysis_with(yield_locus, consolidation_circle)
}

/// [`analyse_shear_test`], but when the pre-shear point lies above the fitted locus (no
/// circle through it is tangent to the locus: noisy shear points), the consolidation
/// circle is [`end_point_circle`] instead. The flag says whether it was.
pub fn analyse_shear_test_or_end_point(
    pre_shear: &StressPoint,
    shear_points: &[StressPoint],
) -> Result<(ShearCellAnalysis, bool), YieldLocusError> {
    match analyse_shear_test(pre_shear, shear_points) {
        Err(YieldLocusError::NoConsolidationCircle) => {
            let locus = fit_yield_locus(shear_points)?;
            let circle = end_point_circle(&locus, pre_shear)?;
            Ok((analysis_with(locus, circle)?, true))
        }
        other => other.map(|a| (a, false)),
    }
}

/// The circle through the pre-shear point and tangent there to the line of the locus's
/// slope through it (the locus moved parallel up to its end point): centre
/// `σ_pre + τ_pre·tanφ`, radius `τ_pre/cosφ`. It is the standard consolidation circle
/// when the point lies on the locus, and stands in for it when the point lies above.
pub fn end_point_circle(
    locus: &YieldLocus,
    pre_shear: &StressPoint,
) -> Result<MohrCircle, YieldLocusError> {
    let sigma_pre = check_positive(pre_shear.normal_stress_pa, "the pre-shear normal stress")?;
    let tau_pre = check_positive(pre_shear.shear_stress_pa, "the pre-shear shear stress")?;
    let phi = locus.angle_of_internal_friction_rad();
    Ok(MohrCircle {
        centre_pa: sigma_pre + tau_pre * phi.tan(),
        radius_pa: tau_pre / phi.cos(),
        tangent_point: pre_shear.clone(),
    })
}

/// The analysis of a fitted locus with its consolidation circle.
fn analysis_with(
    yield_locus: YieldLocus,
    consolidation_circle: MohrCircle,
) -> Result<ShearCellAnalysis, YieldLocusError> {
    let unconfined_yield_circle = unconfined_yield_circle(&yield_locus);
    let unconfined_yield_strength_pa = unconfined_yield_circle.major_principal_stress_pa();
    let major_principal_stress_pa = consolidation_circle.major_principal_stress_pa();
    let flow_function = if unconfined_yield_strength_pa > 0.0 {
        major_principal_stress_pa / unconfined_yield_strength_pa
    } else {
        f64::INFINITY
    };
    let sin_effective = consolidation_circle.radius_pa / consolidation_circle.centre_pa;
    Ok(ShearCellAnalysis {
        angle_of_internal_friction_rad: yield_locus.angle_of_internal_friction_rad(),
        effective_angle_of_internal_friction_rad: (sin_effective < 1.0)
            .then(|| sin_effective.asin()),
        flowability: classify_flow_function(flow_function)?,
        yield_locus,
        unconfined_yield_circle,
        consolidation_circle,
        unconfined_yield_strength_pa,
        major_principal_stress_pa,
        flow_function,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use YieldLocusError as E;

    fn points(pairs: &[(f64, f64)]) -> Vec<StressPoint> {
        pairs.iter().map(|&(s, t)| StressPoint::new(s, t)).collect()
    }

    fn assert_rel(actual: f64, expected: f64, rel: f64) {
        let ok = (actual - expected).abs() <= rel * expected.abs();
        assert!(ok, "{actual} vs {expected}");
    }

    /// Distance from the circle centre (p, 0) to the line tanφ·σ − τ + c = 0.
    fn distance_to_locus(locus: &YieldLocus, circle: &MohrCircle) -> f64 {
        let numerator = locus.slope * circle.centre_pa + locus.cohesion_pa;
        numerator / (1.0 + locus.slope * locus.slope).sqrt()
    }

    /// Exact line τ = 1000 + 0.5σ: tanφ = 0.5, sinφ = 1/√5, cosφ = 2/√5.
    fn exact_line() -> Vec<StressPoint> {
        points(&[(3000.0, 2500.0), (6000.0, 4000.0), (9000.0, 5500.0)])
    }

    #[test]
    fn exact_line_gives_exact_fit_and_unconfined_yield_strength() {
        let locus = fit_yield_locus(&exact_line()).unwrap();
        assert_rel(locus.slope, 0.5, 1e-12);
        assert_rel(locus.cohesion_pa, 1000.0, 1e-9);
        assert_rel(locus.r_squared, 1.0, 1e-12);
        // σ_c = 2c(1 + 1/√5)/(2/√5) = c(√5 + 1) = 3236.0679775 Pa.
        let circle = unconfined_yield_circle(&locus);
        assert_rel(circle.major_principal_stress_pa(), 3236.067977499789, 1e-9);
        assert!(circle.minor_principal_stress_pa().abs() < 1e-9);
        assert_rel(distance_to_locus(&locus, &circle), circle.radius_pa, 1e-9);
    }

    #[test]
    fn consolidation_circle_is_the_larger_tangent_circle_through_pre_shear() {
        // σ_pre = 12 kPa, τ_pre = 6.8 kPa (the extrapolated locus gives 7 kPa).
        // a = 1 − 1/5 = 0.8; b = 12000 + c·sinφ·cosφ = 12000 + 400 = 12400;
        // d = 12000² + 6800² − c²cos²φ = 144e6 + 46.24e6 − 0.8e6 = 189.44e6;
        // b² − a·d = 153.76e6 − 151.552e6 = 2.208e6, √ = 1485.93405;
        // p = (12400 + 1485.93405)/0.8 = 17357.4176 (smaller root: 13642.58);
        // R = p/√5 + 2000/√5 = 8656.9003; σ1 = p + R = 26014.3179 Pa;
        // ffc = 26014.3179/3236.0680 = 8.03887; φ_e = asin(R/p) = 29.91691°.
        let pre_shear = StressPoint::new(12000.0, 6800.0);
        let analysis = analyse_shear_test(&pre_shear, &exact_line()).unwrap();
        let circle = &analysis.consolidation_circle;
        assert_rel(circle.centre_pa, 17357.41756210067, 1e-9);
        assert_rel(circle.radius_pa, 8656.90030754107, 1e-9);
        assert_rel(analysis.major_principal_stress_pa, 26014.317869641738, 1e-9);
        let through_pre_shear = (12000.0 - circle.centre_pa).hypot(6800.0);
        assert_rel(through_pre_shear, circle.radius_pa, 1e-9);
        let locus = &analysis.yield_locus;
        assert_rel(distance_to_locus(locus, circle), circle.radius_pa, 1e-9);
        assert!(circle.tangent_point.normal_stress_pa >= pre_shear.normal_stress_pa);
        assert_rel(analysis.flow_function, 8.038866318791175, 1e-9);
        assert_eq!(analysis.flowability, Flowability::EasyFlowing);
        let phi_e = analysis.effective_angle_of_internal_friction_rad.unwrap();
        assert_rel(phi_e.to_degrees(), 29.91690965998783, 1e-9);
        let phi_lin = analysis.angle_of_internal_friction_rad;
        assert_rel(phi_lin, 0.5_f64.atan(), 1e-12);
    }

    #[test]
    fn cohesionless_locus_has_zero_strength_and_infinite_flow_function() {
        // τ = 0.6σ; the pre-shear point (8000, 4800) lies on the line, so the circle
        // touches it there: p = σ_pre + τ_pre·tanφ = 10880, R = √(2880² + 4800²).
        let shear = points(&[(2000.0, 1200.0), (4000.0, 2400.0), (6000.0, 3600.0)]);
        let pre_shear = StressPoint::new(8000.0, 4800.0);
        let analysis = analyse_shear_test(&pre_shear, &shear).unwrap();
        assert_eq!(analysis.unconfined_yield_strength_pa, 0.0);
        assert_eq!(analysis.flow_function, f64::INFINITY);
        assert_eq!(analysis.flowability, Flowability::FreeFlowing);
        assert_rel(analysis.consolidation_circle.centre_pa, 10880.0, 1e-6);
        let radius = analysis.consolidation_circle.radius_pa;
        assert_rel(radius, 2880.0_f64.hypot(4800.0), 1e-6);
        let phi_e = analysis.effective_angle_of_internal_friction_rad.unwrap();
        assert_rel(phi_e, 0.6_f64.atan(), 1e-6);
    }

    #[test]
    fn noisy_points_give_hand_computed_least_squares() {
        // Means 6000, 4000; S_xx = 18e6, S_xy = 4.8e6 + 4.5e6 = 9.3e6, S_yy = 4.82e6;
        // slope = 9.3/18 = 0.516667, c = 4000 − 0.516667·6000 = 900;
        // residuals −50, 100, −50 → SS_res = 15000, R² = 1 − 15000/4.82e6.
        let noisy = points(&[(3000.0, 2400.0), (6000.0, 4100.0), (9000.0, 5500.0)]);
        let locus = fit_yield_locus(&noisy).unwrap();
        assert_rel(locus.slope, 9.3 / 18.0, 1e-12);
        assert_rel(locus.cohesion_pa, 900.0, 1e-9);
        assert_rel(locus.r_squared, 1.0 - 15000.0 / 4.82e6, 1e-12);
    }

    #[test]
    fn jenike_classes_and_pre_shear_mean() {
        use Flowability::*;
        let expected = [(0.5, NotFlowing), (1.0, VeryCohesive), (3.9, Cohesive)];
        let more = [
            (4.0, EasyFlowing),
            (10.0, FreeFlowing),
            (1e300, FreeFlowing),
        ];
        for (ffc, class) in expected.into_iter().chain(more) {
            assert_eq!(classify_flow_function(ffc), Ok(class));
        }
        let mean = mean_pre_shear_stress_pa(&[6700.0, 6800.0, 6900.0]).unwrap();
        assert_rel(mean, 6800.0, 1e-12);
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let good = exact_line();
        assert_eq!(fit_yield_locus(&[]), Err(E::TooFewPoints(0)));
        assert_eq!(fit_yield_locus(&good[..1]), Err(E::TooFewPoints(1)));
        let nan = points(&[(3000.0, f64::NAN), (6000.0, 4000.0)]);
        assert!(matches!(fit_yield_locus(&nan), Err(E::NonFiniteValue(_))));
        let negative = points(&[(-3000.0, 2500.0), (6000.0, 4000.0)]);
        let result = fit_yield_locus(&negative);
        assert!(matches!(result, Err(E::NonPositiveStress(_))));
        let same = points(&[(3000.0, 2500.0), (3000.0, 2600.0)]);
        assert_eq!(fit_yield_locus(&same), Err(E::IdenticalNormalStresses));
        let falling = points(&[(3000.0, 2500.0), (6000.0, 2000.0)]);
        let result = fit_yield_locus(&falling);
        assert!(matches!(result, Err(E::NonPositiveSlope(_))));
        let result = analyse_shear_test(&StressPoint::new(8000.0, 5000.0), &good);
        assert_eq!(result, Err(E::ShearPointNotBelowPreShear(2)));
        let result = analyse_shear_test(&StressPoint::new(12000.0, 0.0), &good);
        assert!(matches!(result, Err(E::NonPositiveStress(_))));
        let result = analyse_shear_test(&StressPoint::new(12000.0, 9000.0), &good);
        assert_eq!(result, Err(E::NoConsolidationCircle));
        assert!(classify_flow_function(f64::NAN).is_err());
        assert_eq!(mean_pre_shear_stress_pa(&[]), Err(E::EmptyPreShearSeries));
        assert!(E::NoConsolidationCircle.to_string().contains("check"));
    }

    #[test]
    fn the_cohesion_standard_error_is_the_intercepts() {
        // points (1, 2), (2, 3), (3, 5) kPa: slope 1.5, intercept 1/3 kPa; residuals
        // 1/6, −1/3, 1/6 → Σ = 1/6, s² = 1/6; σ̄ = 2, S_σσ = 2 → se² = (1/6)(1/3 + 2) = 7/18
        let k = 1000.0;
        let pts = [
            StressPoint::new(1.0 * k, 2.0 * k),
            StressPoint::new(2.0 * k, 3.0 * k),
            StressPoint::new(3.0 * k, 5.0 * k),
        ];
        let locus = fit_yield_locus(&pts).unwrap();
        assert!((locus.cohesion_pa - k / 3.0).abs() < 1e-9);
        let se = cohesion_standard_error_pa(&pts, &locus).unwrap();
        assert!((se - k * (7.0f64 / 18.0).sqrt()).abs() < 1e-9, "{se}");
        assert_eq!(cohesion_standard_error_pa(&pts[..2], &locus), None);
    }

    #[test]
    fn the_end_point_circle_is_the_consolidation_circle_for_a_point_on_the_locus() {
        // locus τ = 0.5 + 0.6σ kPa; the pre-shear point (10, 6.5) lies on it
        let k = 1000.0;
        let pts = [
            StressPoint::new(3.0 * k, 2.3 * k),
            StressPoint::new(6.0 * k, 4.1 * k),
        ];
        let locus = fit_yield_locus(&pts).unwrap();
        let pre = StressPoint::new(10.0 * k, 6.5 * k);
        let standard = consolidation_circle(&locus, &pre).unwrap();
        let end = end_point_circle(&locus, &pre).unwrap();
        assert!((standard.centre_pa - end.centre_pa).abs() < 1e-5 * k);
        assert!((standard.radius_pa - end.radius_pa).abs() < 1e-5 * k);
        // hand: tanφ = 0.6, cosφ = 1/sqrt(1.36): centre 10 + 6.5·0.6 = 13.9, R = 6.5·sqrt(1.36)
        assert!((end.centre_pa - 13.9 * k).abs() < 1e-9 * k);
        assert!((end.radius_pa - 6.5 * k * 1.36f64.sqrt()).abs() < 1e-9 * k);
        // a point above the locus: no standard circle, the end-point one is used
        let above = StressPoint::new(10.0 * k, 7.5 * k);
        assert_eq!(
            analyse_shear_test(&above, &pts),
            Err(YieldLocusError::NoConsolidationCircle)
        );
        let (a, fallback) = analyse_shear_test_or_end_point(&above, &pts).unwrap();
        assert!(fallback);
        assert!(
            (a.major_principal_stress_pa - (10.0 + 4.5 + 7.5 * 1.36f64.sqrt()) * k).abs()
                < 1e-6 * k
        );
        let (_, fallback) = analyse_shear_test_or_end_point(&pre, &pts).unwrap();
        assert!(!fallback);
    }
}
