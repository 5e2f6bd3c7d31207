//! LOWESS smoothing (Cleveland 1979): tricube-weighted local linear fits with optional robustifying iterations.
//!
//! Used to draw smooth curves over raw samples (e.g. force or energy gradient
//! against height). For each point the `ceil(frac · n)` nearest neighbours in
//! x are fitted by weighted least squares with tricube weights
//! `(1 − (d/h)³)³`, h being the distance to the farthest of them; each
//! robustifying iteration reweights by the bisquare of the residuals over six
//! times their median absolute value.

/// Why LOWESS could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LowessError {
    /// `x` and `y` differ in length.
    #[error("lowess: x has {x} values but y has {y}; give one y per x")]
    LengthMismatch {
        /// Length of x.
        x: usize,
        /// Length of y.
        y: usize,
    },
    /// `frac` is outside (0, 1].
    #[error("lowess: frac = {0} must be in (0, 1] (the fraction of points in each local fit; 0.2–0.5 is typical)")]
    BadFraction(f64),
    /// An input value is NaN or infinite.
    #[error("lowess: {array}[{index}] is not finite")]
    NotFinite {
        /// `x` or `y`.
        array: &'static str,
        /// Index of the value.
        index: usize,
    },
}

/// Smooths `y(x)` with LOWESS; returns the fitted values in the order of `x` (which need not be sorted).
pub fn lowess(x: &[f64], y: &[f64], frac: f64, iterations: usize) -> Result<Vec<f64>, LowessError> {
    if x.len() != y.len() {
        return Err(LowessError::LengthMismatch {
            x: x.len(),
            y: y.len(),
        });
    }
    if !(frac > 0.0 && frac <= 1.0) {
        return Err(LowessError::BadFraction(frac));
    }
    for (array, v) in [("x", x), ("y", y)] {
        if let Some(index) = v.iter().position(|a| !a.is_finite()) {
            return Err(LowessError::NotFinite { array, index });
        }
    }
    let n = x.len();
    if n < 2 {
        return Ok(y.to_vec());
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let xs: Vec<f64> = order.iter().map(|&i| x[i]).collect();
    let ys: Vec<f64> = order.iter().map(|&i| y[i]).collect();
    let r = ((frac * n as f64).ceil() as usize).clamp(2, n);
    let mut robust = vec![1.0; n];
    let mut fit = fit_all(&xs, &ys, r, &robust);
    for _ in 0..iterations {
        let residuals: Vec<f64> = ys.iter().zip(&fit).map(|(a, b)| (a - b).abs()).collect();
        let mean = residuals.iter().sum::<f64>() / n as f64;
        let s = median(&residuals);
        if mean == 0.0 || 6.0 * s <= 1e-7 * mean {
            break; // (nearly) exact fit of most points: as in Cleveland's code, stop robustifying
        }
        for (w, e) in robust.iter_mut().zip(&residuals) {
            let u = e / (6.0 * s);
            *w = if u < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 };
        }
        fit = fit_all(&xs, &ys, r, &robust);
    }
    let mut out = vec![0.0; n];
    for (k, &i) in order.iter().enumerate() {
        out[i] = fit[k];
    }
    Ok(out)
}

/// Local fits at every (sorted) x with `r` neighbours and the given robustness weights.
fn fit_all(xs: &[f64], ys: &[f64], r: usize, robust: &[f64]) -> Vec<f64> {
    let n = xs.len();
    let mut lo = 0usize;
    (0..n)
        .map(|i| {
            // Slide the window [lo, lo + r) to hold the r nearest neighbours of xs[i].
            while lo + r < n && xs[i] - xs[lo] > xs[lo + r] - xs[i] {
                lo += 1;
            }
            local_fit(xs, ys, lo, lo + r, i, robust)
        })
        .collect()
}

/// Weighted linear fit over `lo..hi`, evaluated at `xs[i]`.
fn local_fit(xs: &[f64], ys: &[f64], lo: usize, hi: usize, i: usize, robust: &[f64]) -> f64 {
    let x0 = xs[i];
    let h = (x0 - xs[lo]).max(xs[hi - 1] - x0);
    let (h_hi, h_lo) = (0.999 * h, 0.001 * h);
    let mut w = Vec::with_capacity(hi - lo);
    for j in lo..hi {
        let d = (xs[j] - x0).abs();
        let t = if d <= h_lo {
            1.0
        } else if d <= h_hi {
            (1.0 - (d / h).powi(3)).powi(3)
        } else {
            0.0
        };
        w.push(t * robust[j]);
    }
    let sw: f64 = w.iter().sum();
    if sw <= 0.0 {
        return ys[i];
    }
    let xm = (lo..hi).zip(&w).map(|(j, wj)| wj * xs[j]).sum::<f64>() / sw;
    let ym = (lo..hi).zip(&w).map(|(j, wj)| wj * ys[j]).sum::<f64>() / sw;
    let sxx: f64 = (lo..hi)
        .zip(&w)
        .map(|(j, wj)| wj * (xs[j] - xm).powi(2))
        .sum();
    let sxy: f64 = (lo..hi)
        .zip(&w)
        .map(|(j, wj)| wj * (xs[j] - xm) * (ys[j] - ym))
        .sum();
    let range = xs[hi - 1] - xs[lo];
    if sxx <= 1e-12 * sw * range * range {
        return ym;
    }
    ym + sxy / sxx * (x0 - xm)
}

/// Median of the values (mean of the two middle ones for an even count).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-0.5, 0.5) (64-bit LCG).
    fn noise(n: usize) -> Vec<f64> {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    /// Root mean square difference.
    fn rms(a: &[f64], b: &[f64]) -> f64 {
        (a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    }

    #[test]
    fn exact_on_a_straight_line_unsorted_and_uneven() {
        let x = [3.0, 0.0, 0.5, 7.25, 1.0, 2.2, 10.0, 4.4, 9.1];
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.75 * v).collect();
        for (frac, it) in [(0.3, 0), (0.5, 2), (1.0, 3)] {
            let fit = lowess(&x, &y, frac, it).unwrap();
            for (f, w) in fit.iter().zip(&y) {
                assert!((f - w).abs() < 1e-12, "frac {frac}: {f} vs {w}");
            }
        }
    }

    #[test]
    fn reduces_noise_on_a_sine() {
        let n = 400;
        let x: Vec<f64> = (0..n)
            .map(|i| i as f64 / n as f64 * std::f64::consts::TAU)
            .collect();
        let truth: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        let y: Vec<f64> = truth
            .iter()
            .zip(noise(n))
            .map(|(t, e)| t + 0.6 * e)
            .collect();
        let fit = lowess(&x, &y, 0.1, 2).unwrap();
        let (before, after) = (rms(&y, &truth), rms(&fit, &truth));
        assert!(after < 0.35 * before, "rms before {before}, after {after}");
    }

    #[test]
    fn robust_iterations_resist_an_outlier() {
        // Line + small noise, one outlier of +10 at x = 50; check the fit next to it.
        let x: Vec<f64> = (0..100).map(f64::from).collect();
        let mut y: Vec<f64> = x
            .iter()
            .zip(noise(100))
            .map(|(v, e)| 1.0 + 0.5 * v + 0.02 * e)
            .collect();
        y[50] += 10.0;
        let line = 1.0 + 0.5 * 49.0;
        let plain = lowess(&x, &y, 0.3, 0).unwrap();
        let robust = lowess(&x, &y, 0.3, 3).unwrap();
        assert!(
            (plain[49] - line).abs() > 0.2,
            "outlier should pull the plain fit: {}",
            plain[49]
        );
        assert!(
            (robust[49] - line).abs() < 0.02,
            "robust fit {} vs {line}",
            robust[49]
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            lowess(&[1.0], &[], 0.5, 0),
            Err(LowessError::LengthMismatch { .. })
        ));
        assert!(matches!(
            lowess(&[1.0, 2.0], &[1.0, 2.0], 0.0, 0),
            Err(LowessError::BadFraction(_))
        ));
        assert!(matches!(
            lowess(&[1.0, f64::NAN], &[1.0, 2.0], 0.5, 0),
            Err(LowessError::NotFinite {
                array: "x",
                index: 1
            })
        ));
        assert_eq!(lowess(&[1.0], &[5.0], 0.5, 1).unwrap(), vec![5.0]);
    }
}
