//! Energy gradient dE/dH (J/m ≡ mJ/mm) at every sample, for the FT4 series file and plots.
//!
//! [`super::energy::energy_gradient`] gives one point per moving interval at its
//! mid-height. [`sample_energy_gradient`] gives one value per sample instead: the
//! energy of the moving intervals on either side of the sample divided by their
//! travel, i.e. the travel-weighted mean of their gradients (a central difference of
//! the cumulative energy against the distance travelled). Intervals without travel
//! (the blade dwelling) are left out, as in `energy_gradient`; a sample with no
//! moving interval on either side has no gradient (`None`). Summing travel rather
//! than differencing heights keeps the value finite where the blade turns round.

use super::energy::{Ft4Error, Ft4Sample, IntervalEnergy};

/// dE/dH (J/m ≡ mJ/mm) at every sample from the adjacent moving intervals; `None` where neither moved.
pub fn sample_energy_gradient(
    samples: &[Ft4Sample],
    intervals: &[IntervalEnergy],
) -> Result<Vec<Option<f64>>, Ft4Error> {
    if intervals.len() + 1 != samples.len() {
        return Err(Ft4Error::InvalidParameter(format!(
            "{} interval energies for {} samples: there must be exactly one per interval",
            intervals.len(),
            samples.len()
        )));
    }
    // (energy, travel) of each interval, zero for one without travel
    let parts: Vec<(f64, f64)> = samples
        .windows(2)
        .zip(intervals)
        .map(|(w, e)| {
            let travel = (w[1].height - w[0].height).abs();
            if travel > 0.0 {
                (e.total(), travel)
            } else {
                (0.0, 0.0)
            }
        })
        .collect();
    Ok((0..samples.len())
        .map(|k| {
            let before = k.checked_sub(1).map(|i| parts[i]).unwrap_or((0.0, 0.0));
            let after = parts.get(k).copied().unwrap_or((0.0, 0.0));
            let travel = before.1 + after.1;
            (travel > 0.0).then(|| (before.0 + after.0) / travel)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::super::energy::{energy_gradient, interval_energies};
    use super::*;
    use powdersim_systems::Vec3 as DVec3;

    /// A sample at time t (s), height h (mm), axial force f (N), torque m (mN·m), ω = 1 rad/s.
    fn s(t: f64, h_mm: f64, f: f64, m_mnm: f64) -> Ft4Sample {
        Ft4Sample {
            time: t,
            height: 1e-3 * h_mm,
            axial_force: f,
            force: DVec3::Z * f,
            torque: 1e-3 * m_mnm,
            omega: 1.0,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    /// 30 → 28 → 25 mm, then a 1 s dwell at 25 mm, 1 s per interval at ω = 1 rad/s (1 rad each).
    fn series() -> Vec<Ft4Sample> {
        vec![
            s(0.0, 30.0, 1.0, 0.0),
            s(1.0, 28.0, 3.0, 2.0),
            s(2.0, 25.0, 2.0, 4.0),
            s(3.0, 25.0, 2.0, 4.0),
        ]
    }

    #[test]
    fn hand_computed_series() {
        // Interval 0: axial (1+3)/2 N × 2 mm = 4 mJ, torque (0+2)/2 mN·m × 1 rad = 1 mJ → 5 mJ / 2 mm = 2.5 mJ/mm.
        // Interval 1: axial (3+2)/2 × 3 mm = 7.5 mJ, torque (2+4)/2 × 1 rad = 3 mJ → 10.5 mJ / 3 mm = 3.5 mJ/mm.
        // Interval 2: a dwell (4 mJ of torque work, no travel): left out.
        let samples = series();
        let e = interval_energies(&samples).unwrap();
        assert!(close(e[0].total(), 5e-3) && close(e[1].total(), 10.5e-3));
        assert!(close(e[2].total(), 4e-3));
        let per_interval = energy_gradient(&samples, &e).unwrap();
        assert_eq!(per_interval.len(), 2);
        assert!(close(per_interval[0].height, 0.029) && close(per_interval[0].gradient, 2.5));
        assert!(close(per_interval[1].height, 0.0265) && close(per_interval[1].gradient, 3.5));
        // Per sample: 5/2; (5 + 10.5)/(2 + 3) = 3.1; 10.5/3 (the dwell left out); none at the dwell's end.
        let g = sample_energy_gradient(&samples, &e).unwrap();
        assert_eq!(g.len(), 4);
        assert!(close(g[0].unwrap(), 2.5), "{g:?}");
        assert!(close(g[1].unwrap(), 3.1), "{g:?}");
        assert!(close(g[2].unwrap(), 3.5), "{g:?}");
        assert_eq!(g[3], None);
    }

    #[test]
    fn finite_where_the_blade_turns_round() {
        // Down 2 mm then up 2 mm at a constant 1 N (no torque): the work is 2 mJ down, -2 mJ up
        // (the force now pushes along the motion), so the turning sample's mean is 0.
        let mut samples: Vec<_> = [30.0, 28.0, 30.0]
            .iter()
            .enumerate()
            .map(|(k, &h)| s(k as f64, h, 1.0, 0.0))
            .collect();
        samples.iter_mut().for_each(|x| x.omega = 0.0);
        let g = sample_energy_gradient(&samples, &interval_energies(&samples).unwrap()).unwrap();
        assert!(
            close(g[0].unwrap(), 1.0) && close(g[2].unwrap(), -1.0),
            "{g:?}"
        );
        assert!(close(g[1].unwrap(), 0.0), "{g:?}");
    }

    #[test]
    fn wrong_interval_count_is_an_error() {
        let samples = series();
        let e = interval_energies(&samples).unwrap();
        assert!(sample_energy_gradient(&samples, &e[..2]).is_err());
        assert!(sample_energy_gradient(&samples[..1], &[]).unwrap() == vec![None]);
    }
}
