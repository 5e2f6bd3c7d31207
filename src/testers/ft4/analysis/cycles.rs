//! Energies per test cycle of an FT4 programme, and the FT4 Stability Index and Flow
//! Rate Index from them. Pure functions, SI units (J).

use super::energy::{Ft4Error, Ft4Sample, IntervalEnergy};
use crate::testers::ft4::programme::{Ft4Programme, SegmentKind, SegmentLabel};

/// The energy of one test traverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleEnergy {
    /// Test cycle, 1-based.
    pub cycle: u32,
    /// Index of the segment in the programme.
    pub segment: usize,
    /// TestDown or TestUp.
    pub kind: SegmentKind,
    /// Tip speed, m/s.
    pub tip_speed: f64,
    /// Physically correct energy over the traverse, J.
    pub energy: f64,
    /// Thesis-formula energy (eq. 3.3, 3.5, 3.8) over the traverse, J.
    pub energy_thesis_formula: f64,
}

/// Energy of every test traverse of `programme`: the sum of the intervals whose end
/// sample is labelled with the traverse and that move in its direction (no-travel
/// intervals, e.g. while the blade holds, are left out). `labels` has one entry per
/// sample, `intervals` and `thesis` one per interval.
pub fn cycle_energies(
    programme: &Ft4Programme,
    samples: &[Ft4Sample],
    labels: &[SegmentLabel],
    intervals: &[IntervalEnergy],
    thesis: &[IntervalEnergy],
) -> Result<Vec<CycleEnergy>, Ft4Error> {
    if labels.len() != samples.len() {
        return Err(Ft4Error::InvalidParameter(format!(
            "{} labels for {} samples: there must be one per sample",
            labels.len(),
            samples.len()
        )));
    }
    let n = samples.len().saturating_sub(1);
    if intervals.len() != n || thesis.len() != n {
        return Err(Ft4Error::InvalidParameter(format!(
            "{} and {} interval energies for {} samples: there must be one per interval",
            intervals.len(),
            thesis.len(),
            samples.len()
        )));
    }
    let mut out = Vec::new();
    for leg in programme.legs().iter().filter(|l| l.label.kind.is_test()) {
        let down = leg.label.kind == SegmentKind::TestDown;
        let (mut e, mut et) = (0.0, 0.0);
        for k in 0..n {
            let (a, b) = (&samples[k], &samples[k + 1]);
            let moving = if down {
                b.height < a.height
            } else {
                b.height > a.height
            };
            if labels[k + 1] == leg.label && moving {
                e += intervals[k].total();
                et += thesis[k].total();
            }
        }
        out.push(CycleEnergy {
            cycle: leg.label.cycle,
            segment: leg.label.segment,
            kind: leg.label.kind,
            tip_speed: leg.tip_speed,
            energy: e,
            energy_thesis_formula: et,
        });
    }
    Ok(out)
}

/// Energy of the `n`-th (1-based) downward test traverse, if there is one.
pub fn nth_downward(cycles: &[CycleEnergy], n: usize) -> Option<f64> {
    cycles
        .iter()
        .filter(|c| c.kind == SegmentKind::TestDown)
        .nth(n.checked_sub(1)?)
        .map(|c| c.energy)
}

/// Ratio of the `num`-th to the `den`-th downward test energy; None when either is
/// missing or the denominator is not positive.
fn ratio(cycles: &[CycleEnergy], num: usize, den: usize) -> Option<f64> {
    let (a, b) = (nth_downward(cycles, num)?, nth_downward(cycles, den)?);
    (b > 0.0 && a.is_finite()).then(|| a / b)
}

/// FT4 Stability Index SI = E7 / E1 (the 7th and 1st downward test energies).
pub fn stability_index(cycles: &[CycleEnergy]) -> Option<f64> {
    ratio(cycles, 7, 1)
}

/// FT4 Flow Rate Index FRI = E11 / E8 (10 mm/s against 100 mm/s in the standard programme).
pub fn flow_rate_index(cycles: &[CycleEnergy]) -> Option<f64> {
    ratio(cycles, 11, 8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testers::ft4::programme::Ft4Segment;

    fn cycle(n: u32, kind: SegmentKind, energy: f64) -> CycleEnergy {
        CycleEnergy {
            cycle: n,
            segment: 2 * n as usize - 1,
            kind,
            tip_speed: 0.1,
            energy,
            energy_thesis_formula: 0.0,
        }
    }

    #[test]
    fn stability_and_flow_rate_indices_from_hand_made_energies() {
        // E1..E11 (J): seven at 100 mm/s, then 100, 70, 40, 10 mm/s
        let e = [
            0.40, 0.41, 0.42, 0.43, 0.44, 0.45, 0.46, 0.50, 0.55, 0.60, 0.80,
        ];
        let mut cycles: Vec<_> = e
            .iter()
            .enumerate()
            .map(|(i, &x)| cycle(i as u32 + 1, SegmentKind::TestDown, x))
            .collect();
        assert_eq!(stability_index(&cycles), Some(0.46 / 0.40));
        assert_eq!(flow_rate_index(&cycles), Some(0.80 / 0.50));
        // an upward traverse in between does not count as a downward cycle
        cycles.insert(3, cycle(4, SegmentKind::TestUp, 9.0));
        assert_eq!(stability_index(&cycles), Some(0.46 / 0.40));
        assert_eq!(nth_downward(&cycles, 4), Some(0.43));
        // too few cycles, or a zero first energy: no index
        assert_eq!(flow_rate_index(&cycles[..10]), None);
        assert_eq!(stability_index(&cycles[..6]), None);
        cycles[0].energy = 0.0;
        assert_eq!(stability_index(&cycles), None);
        assert_eq!(nth_downward(&cycles, 0), None);
    }

    #[test]
    fn cycle_energies_sum_each_labelled_traverse() {
        let p = Ft4Programme {
            helix_angle: 5f64.to_radians(),
            blade_radius: 0.01175,
            top: 0.02,
            bottom: 0.01,
            axis: powdersim_systems::Vec3::Z,
            start_at_bottom: false,
            segments: [SegmentKind::TestDown, SegmentKind::TestUp]
                .map(|kind| Ft4Segment {
                    kind,
                    tip_speed: 0.1,
                    split_after: None,
                })
                .to_vec(),
        };
        let l = |segment, kind, cycle| SegmentLabel {
            segment,
            kind,
            cycle,
        };
        let (d, u) = (l(0, SegmentKind::TestDown, 1), l(1, SegmentKind::TestUp, 2));
        let h = [0.02, 0.015, 0.01, 0.01, 0.015, 0.02];
        let labels = [d, d, d, u, u, u];
        let samples: Vec<Ft4Sample> = h
            .iter()
            .enumerate()
            .map(|(i, &height)| Ft4Sample {
                time: i as f64,
                height,
                axial_force: 0.0,
                force: powdersim_systems::Vec3::ZERO,
                torque: 0.0,
                omega: 0.0,
            })
            .collect();
        let e: Vec<IntervalEnergy> = (1..=5)
            .map(|k| IntervalEnergy {
                axial: k as f64,
                rotational: 0.5,
            })
            .collect();
        let c = cycle_energies(&p, &samples, &labels, &e, &e).unwrap();
        assert_eq!(c.len(), 2);
        // down: intervals 1 and 2; interval 3 has no travel; up: intervals 4 and 5
        assert_eq!(
            (c[0].kind, c[0].cycle, c[0].energy),
            (SegmentKind::TestDown, 1, 4.0)
        );
        assert_eq!(
            (c[1].kind, c[1].cycle, c[1].energy),
            (SegmentKind::TestUp, 2, 10.0)
        );
        assert!(cycle_energies(&p, &samples, &labels[1..], &e, &e).is_err());
        assert!(cycle_energies(&p, &samples, &labels, &e[1..], &e).is_err());
    }
}
