//! The hopper's physics checks as plain functions: the steady discharge rate of a mass
//! record, the Beverloo correlation and its fit over orifice sizes, and the Janssen
//! base load of a resting silo and the fit of its stress ratio K.
//!
//! Beverloo, Leniger & van de Velde (1961), Chem. Eng. Sci. 15:260:
//! W = C ρ_b √g (D0 − k d)^{5/2}, with C ≈ 0.55–0.65 and k ≈ 1.3–2.9 for spheres and
//! round grains (Nedderman 1992, *Statics and kinematics of granular materials*, §10.2).
//! Janssen (1895), as in Nedderman §3: the apparent mass on the base of a silo of
//! diameter D filled to H is M = ρ_b A λ (1 − e^{−H/λ}), λ = D / (4 μ_w K).

use crate::testers::profile::line_fit;

/// The steady discharge rate: the slope of the least-squares line through the
/// (time, discharged mass) samples with `from ≤ t ≤ to`: (rate kg/s, R², samples used);
/// `None` below 3 samples.
pub fn discharge_rate(samples: &[(f64, f64)], from: f64, to: f64) -> Option<(f64, f64, usize)> {
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|&(t, _)| t >= from && t <= to)
        .collect();
    let (a, _, r2) = line_fit(&pts)?;
    Some((a, r2, pts.len()))
}

/// Beverloo's rate W = C ρ_b √g (D0 − k d)^n, kg/s (0 when D0 ≤ k d).
pub fn beverloo_rate(c: f64, k: f64, exponent: f64, rho_b: f64, g: f64, d0: f64, d: f64) -> f64 {
    let open = d0 - k * d;
    if open <= 0.0 {
        return 0.0;
    }
    c * rho_b * g.sqrt() * open.powf(exponent)
}

/// A Beverloo fit over orifice sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeverlooFit {
    /// Discharge coefficient C.
    pub c: f64,
    /// Empty-annulus coefficient k.
    pub k: f64,
    /// Exponent n (2.5 when it was fixed).
    pub exponent: f64,
    /// Root-mean-square relative misfit of the rates.
    pub rms_relative_misfit: f64,
    /// With the exponent free and at least 5 points (2 degrees of freedom left for the
    /// scatter): the exponents whose best (C, k) fit raises the squared misfit in ln W by
    /// no more than one residual variance (σ² = SSE_min / (N − 3)): the one-sigma range
    /// the data allow.
    pub exponent_range: Option<(f64, f64)>,
}

/// Fits C and k with the exponent fixed at `exponent`: W^{1/n} is linear in D0
/// (slope a = (C ρ_b √g)^{1/n}, intercept −a k d). `points` are (D0 m, W kg/s); `d` the
/// mean particle diameter. `None` below 2 points or with a non-positive slope.
pub fn beverloo_fit_fixed(
    points: &[(f64, f64)],
    rho_b: f64,
    g: f64,
    d: f64,
    exponent: f64,
) -> Option<BeverlooFit> {
    let lin: Vec<(f64, f64)> = points
        .iter()
        .map(|&(d0, w)| (d0, w.max(0.0).powf(1.0 / exponent)))
        .collect();
    let (a, b) = if lin.len() == 2 {
        let a = (lin[1].1 - lin[0].1) / (lin[1].0 - lin[0].0);
        (a, lin[0].1 - a * lin[0].0)
    } else {
        let (a, b, _) = line_fit(&lin)?;
        (a, b)
    };
    if !(a > 0.0 && a.is_finite()) {
        return None;
    }
    let c = a.powf(exponent) / (rho_b * g.sqrt());
    let k = -b / (a * d);
    Some(BeverlooFit {
        c,
        k,
        exponent,
        rms_relative_misfit: misfit(points, c, k, exponent, rho_b, g, d),
        exponent_range: None,
    })
}

/// The range of k a fit scans: `k_range` (the literature's 1.3–2.9, say) cut to below
/// the smallest orifice (D0 − k d > 0), else 0 ≤ k < min D0 / d; `None` when empty.
fn k_bounds(points: &[(f64, f64)], d: f64, k_range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let k_max = 0.98 * points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) / d;
    let (lo, hi) = k_range.unwrap_or((0.0, k_max));
    let (lo, hi) = (lo.max(0.0), hi.min(k_max));
    (lo <= hi && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// The k in [lo, hi] with the least `f(k)`: a 400-step scan, then golden section
/// about the best step.
fn argmin_k(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let steps = 400;
    let step = (hi - lo) / steps as f64;
    let best = (0..=steps)
        .map(|i| lo + step * i as f64)
        .min_by(|a, b| f(*a).total_cmp(&f(*b)))
        .unwrap_or(lo);
    golden_section((best - step).max(lo), (best + step).min(hi), 60, f)
}

/// The minimum of `f` on [a, b] by `iterations` golden-section steps (f unimodal there).
fn golden_section(mut a: f64, mut b: f64, iterations: usize, f: impl Fn(f64) -> f64) -> f64 {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..iterations {
        let (x1, x2) = (b - phi * (b - a), a + phi * (b - a));
        if f(x1) < f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    0.5 * (a + b)
}

/// Fits C and k with the exponent fixed at `exponent` and k held in `k_range`: the
/// least-squares line of [`beverloo_fit_fixed`] (W^{1/n} = a (D0 − k d)) with its k kept
/// in that range, so that it is that fit whenever its k falls inside. `None` below 2
/// points or when no k of the range leaves every orifice open.
pub fn beverloo_fit_fixed_in(
    points: &[(f64, f64)],
    rho_b: f64,
    g: f64,
    d: f64,
    exponent: f64,
    k_range: (f64, f64),
) -> Option<BeverlooFit> {
    if points.len() < 2 || points.iter().any(|&(d0, w)| !(d0 > 0.0 && w > 0.0)) {
        return None;
    }
    let (lo, hi) = k_bounds(points, d, Some(k_range))?;
    let lin: Vec<(f64, f64)> = points
        .iter()
        .map(|&(d0, w)| (d0, w.powf(1.0 / exponent)))
        .collect();
    // for one k the slope through the origin of y against D0 − k d, and its misfit
    let slope = |k: f64| {
        let (sxy, sxx) = lin.iter().fold((0.0, 0.0), |(a, b), &(d0, y)| {
            let x = d0 - k * d;
            (a + x * y, b + x * x)
        });
        sxy / sxx
    };
    let sse = |k: f64| {
        let a = slope(k);
        lin.iter()
            .map(|&(d0, y)| (y - a * (d0 - k * d)).powi(2))
            .sum::<f64>()
    };
    let k = argmin_k(lo, hi, sse);
    let a = slope(k);
    if !(a > 0.0 && a.is_finite()) {
        return None;
    }
    let c = a.powf(exponent) / (rho_b * g.sqrt());
    Some(BeverlooFit {
        c,
        k,
        exponent,
        rms_relative_misfit: misfit(points, c, k, exponent, rho_b, g, d),
        exponent_range: None,
    })
}

/// Fits C, k and the exponent: for each k the exponent and C follow from a straight
/// line through (ln(D0 − k d), ln W); k is the one with the least squared misfit in
/// ln W (scanned over `k_range`, or 0 ≤ k < min D0 / d without one, then refined by
/// golden section). Needs at least 3 points (with 3 the fit passes through them).
pub fn beverloo_fit_free(
    points: &[(f64, f64)],
    rho_b: f64,
    g: f64,
    d: f64,
    k_range: Option<(f64, f64)>,
) -> Option<BeverlooFit> {
    if points.len() < 3 || points.iter().any(|&(d0, w)| !(d0 > 0.0 && w > 0.0)) {
        return None;
    }
    let (k_lo, k_hi) = k_bounds(points, d, k_range)?;
    let at = |k: f64| -> Option<(f64, f64, f64)> {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .map(|&(d0, w)| ((d0 - k * d).ln(), w.ln()))
            .collect();
        let (n, ln_a, _) = line_fit(&pts)?;
        let sse: f64 = pts.iter().map(|&(x, y)| (y - (n * x + ln_a)).powi(2)).sum();
        Some((sse, n, ln_a))
    };
    let k = argmin_k(k_lo, k_hi, |k| at(k).map_or(f64::INFINITY, |v| v.0));
    let (sse_min, n, ln_a) = at(k)?;
    let c = ln_a.exp() / (rho_b * g.sqrt());
    let exponent_range = (points.len() >= 5).then(|| {
        let var = sse_min / (points.len() - 3) as f64;
        let ok: Vec<f64> = (0..=600)
            .map(|i| 1.0 + 4.0 * i as f64 / 600.0)
            .filter(|&m| sse_fixed_exponent(points, d, m, (k_lo, k_hi)) <= sse_min + var)
            .collect();
        (
            ok.first().copied().unwrap_or(n).min(n),
            ok.last().copied().unwrap_or(n).max(n),
        )
    });
    Some(BeverlooFit {
        c,
        k,
        exponent: n,
        rms_relative_misfit: misfit(points, c, k, n, rho_b, g, d),
        exponent_range,
    })
}

/// The least squared misfit in ln W over (C, k) with the exponent fixed at `n` (k
/// scanned over `lo..=hi`).
fn sse_fixed_exponent(points: &[(f64, f64)], d: f64, n: f64, (lo, hi): (f64, f64)) -> f64 {
    let sse = |k: f64| {
        let r: Vec<f64> = points
            .iter()
            .map(|&(d0, w)| w.ln() - n * (d0 - k * d).ln())
            .collect();
        let m = r.iter().sum::<f64>() / r.len() as f64;
        r.iter().map(|x| (x - m).powi(2)).sum::<f64>()
    };
    (0..=800)
        .map(|i| sse(lo + (hi - lo) * i as f64 / 800.0))
        .fold(f64::INFINITY, f64::min)
}

fn misfit(points: &[(f64, f64)], c: f64, k: f64, n: f64, rho_b: f64, g: f64, d: f64) -> f64 {
    let sum: f64 = points
        .iter()
        .map(|&(d0, w)| (beverloo_rate(c, k, n, rho_b, g, d0, d) / w - 1.0).powi(2))
        .sum();
    (sum / points.len() as f64).sqrt()
}

/// Janssen's apparent mass on the base of a silo of diameter `diameter` filled to
/// `height` with bulk density `rho_b`, wall friction `mu_w` and stress ratio `k`, kg.
pub fn janssen_base_mass(height: f64, rho_b: f64, diameter: f64, mu_w: f64, k: f64) -> f64 {
    let area = std::f64::consts::PI * diameter * diameter / 4.0;
    let lambda = diameter / (4.0 * mu_w * k);
    rho_b * area * lambda * (1.0 - (-height / lambda).exp())
}

/// The stress ratio K that best fits (fill height m, base mass kg, bulk density kg/m³)
/// of silos of one diameter and wall friction (least squares in the base mass over the
/// bulk density, as the model is proportional to it; golden section on ln K over
/// 0.01–10); `None` without points or at the range's end.
pub fn janssen_fit_k(points: &[(f64, f64, f64)], diameter: f64, mu_w: f64) -> Option<f64> {
    let positive = |x: f64| x > 0.0;
    if points.is_empty() || !positive(mu_w) || points.iter().any(|p| !positive(p.2)) {
        return None;
    }
    let sse = |ln_k: f64| -> f64 {
        let k = ln_k.exp();
        points
            .iter()
            .map(|&(h, m, rho_b)| {
                (m / rho_b - janssen_base_mass(h, 1.0, diameter, mu_w, k)).powi(2)
            })
            .sum()
    };
    let (lo0, hi0) = (0.01f64.ln(), 10f64.ln());
    let grid: Vec<f64> = (0..=200)
        .map(|i| lo0 + (hi0 - lo0) * i as f64 / 200.0)
        .collect();
    let best = (0..grid.len()).min_by(|&a, &b| sse(grid[a]).total_cmp(&sse(grid[b])))?;
    if best == 0 || best == grid.len() - 1 {
        return None;
    }
    Some(golden_section(grid[best - 1], grid[best + 1], 80, sse).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO_B: f64 = 1500.0;
    const G: f64 = 9.81;
    const D: f64 = 0.002;

    fn rates(c: f64, k: f64, n: f64) -> Vec<(f64, f64)> {
        [6.0, 7.5, 9.0, 11.0, 13.0]
            .iter()
            .map(|&m| (m * D, beverloo_rate(c, k, n, RHO_B, G, m * D, D)))
            .collect()
    }

    #[test]
    fn beverloo_rate_of_a_known_case() {
        // 0.58 · 1500 · √9.81 · (0.012 − 0.003)^2.5 = 2724.9 · 7.6843e-6 = 0.020939 kg/s
        let w = beverloo_rate(0.58, 1.5, 2.5, RHO_B, G, 0.012, D);
        assert!((w - 0.58 * 1500.0 * G.sqrt() * 0.009f64.powf(2.5)).abs() < 1e-15);
        assert!((w - 0.020_939).abs() < 1e-6, "{w}");
        assert_eq!(beverloo_rate(0.58, 1.5, 2.5, RHO_B, G, 0.002, D), 0.0);
    }

    #[test]
    fn fixed_exponent_fit_recovers_c_and_k() {
        let f = beverloo_fit_fixed(&rates(0.58, 1.6, 2.5), RHO_B, G, D, 2.5).unwrap();
        assert!(
            (f.c - 0.58).abs() < 1e-9 && (f.k - 1.6).abs() < 1e-9,
            "{f:?}"
        );
        assert!(f.rms_relative_misfit < 1e-12);
    }

    #[test]
    fn free_fit_recovers_the_exponent() {
        for (c, k, n) in [(0.58, 1.6, 2.5), (0.62, 2.2, 2.4), (0.5, 1.0, 2.7)] {
            let f = beverloo_fit_free(&rates(c, k, n), RHO_B, G, D, None).unwrap();
            assert!(
                (f.exponent - n).abs() < 1e-4
                    && (f.k - k).abs() < 1e-3
                    && (f.c / c - 1.0).abs() < 1e-3,
                "{c} {k} {n}: {f:?}"
            );
        }
        // 5 % scatter: still near, and the misfit says so
        let mut noisy = rates(0.58, 1.6, 2.5);
        for (i, p) in noisy.iter_mut().enumerate() {
            p.1 *= [1.03, 0.97, 1.02, 0.99, 1.01][i];
        }
        let f = beverloo_fit_free(&noisy, RHO_B, G, D, None).unwrap();
        assert!(
            f.rms_relative_misfit > 0.0 && f.rms_relative_misfit < 0.03,
            "{f:?}"
        );
    }

    #[test]
    fn a_k_range_holds_k_and_changes_nothing_when_the_best_k_is_inside_it() {
        // k 1.6 inside 1.3–2.9: the restricted fits find the unrestricted answer
        let inside = rates(0.58, 1.6, 2.5);
        let f = beverloo_fit_fixed_in(&inside, RHO_B, G, D, 2.5, (1.3, 2.9)).unwrap();
        assert!(
            (f.c - 0.58).abs() < 1e-6 && (f.k - 1.6).abs() < 1e-5,
            "{f:?}"
        );
        let f = beverloo_fit_free(&inside, RHO_B, G, D, Some((1.3, 2.9))).unwrap();
        assert!(
            (f.exponent - 2.5).abs() < 1e-4 && (f.k - 1.6).abs() < 1e-3,
            "{f:?}"
        );
        // made with k 0.5 and n 2.9: held at k ≥ 1.3 the fit sits on the bound, and a
        // larger k takes some of the curvature, so its exponent is lower than 2.9
        let below = rates(0.5, 0.5, 2.9);
        let f = beverloo_fit_free(&below, RHO_B, G, D, Some((1.3, 2.9))).unwrap();
        assert!((f.k - 1.3).abs() < 1e-6, "{f:?}");
        assert!(f.exponent < 2.9 - 0.05, "{f:?}");
        let free = beverloo_fit_free(&below, RHO_B, G, D, None).unwrap();
        assert!((free.k - 0.5).abs() < 1e-3 && (free.exponent - 2.9).abs() < 1e-4);
        let f = beverloo_fit_fixed_in(&below, RHO_B, G, D, 2.5, (1.3, 2.9)).unwrap();
        assert!((1.3..=2.9).contains(&f.k), "{f:?}");
        // on scattered rates whose best k is inside the range, the held fit is the free one
        let mut noisy = rates(0.58, 1.6, 2.5);
        for (i, p) in noisy.iter_mut().enumerate() {
            p.1 *= [1.03, 0.97, 1.02, 0.99, 1.01][i];
        }
        let (a, b) = (
            beverloo_fit_fixed(&noisy, RHO_B, G, D, 2.5).unwrap(),
            beverloo_fit_fixed_in(&noisy, RHO_B, G, D, 2.5, (0.0, 5.0)).unwrap(),
        );
        assert!(
            (a.k - b.k).abs() < 1e-6 && (a.c / b.c - 1.0).abs() < 1e-6,
            "{a:?} {b:?}"
        );
        // no k of the range leaves the 6 d orifice open
        assert!(beverloo_fit_fixed_in(&inside, RHO_B, G, D, 2.5, (6.5, 8.0)).is_none());
        assert!(beverloo_fit_free(&inside, RHO_B, G, D, Some((6.5, 8.0))).is_none());
    }

    #[test]
    fn janssen_saturates_and_its_k_is_recovered() {
        let (dia, mu) = (0.02, 0.5);
        // shallow: hydrostatic; deep: ρ_b A λ
        let area = std::f64::consts::PI * dia * dia / 4.0;
        let shallow = janssen_base_mass(1e-5, RHO_B, dia, mu, 0.45);
        assert!((shallow / (RHO_B * area * 1e-5) - 1.0).abs() < 1e-3);
        let deep = janssen_base_mass(1.0, RHO_B, dia, mu, 0.45);
        assert!((deep / (RHO_B * area * dia / (4.0 * mu * 0.45)) - 1.0).abs() < 1e-9);
        // each fill with its own bulk density
        let pts: Vec<(f64, f64, f64)> = [
            (0.01, 1400.0),
            (0.02, 1450.0),
            (0.04, 1500.0),
            (0.06, 1520.0),
        ]
        .iter()
        .map(|&(h, rho)| (h, janssen_base_mass(h, rho, dia, mu, 0.45), rho))
        .collect();
        let k = janssen_fit_k(&pts, dia, mu).unwrap();
        assert!((k - 0.45).abs() < 1e-6, "{k}");
        // a hydrostatic load (no wall support) has no K in range
        let hydro: Vec<(f64, f64, f64)> =
            pts.iter().map(|&(h, _, r)| (h, r * area * h, r)).collect();
        assert!(janssen_fit_k(&hydro, dia, mu).is_none());
    }

    #[test]
    fn rate_is_the_slope_over_the_window() {
        let s: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                (
                    i as f64 * 0.01,
                    if i < 10 {
                        0.0
                    } else {
                        0.02 * (i as f64 * 0.01 - 0.1)
                    },
                )
            })
            .collect();
        let (w, r2, n) = discharge_rate(&s, 0.15, 0.45).unwrap();
        assert!(
            (w - 0.02).abs() < 1e-12 && r2 > 0.999_999 && n == 31,
            "{w} {r2} {n}"
        );
    }
}
