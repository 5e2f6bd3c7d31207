//! Time-averaged axial force and torque over the downward (BFE) test traverse, for the
//! speed-against-error study (issue 7): two smoother metrics beside the BFE.

use super::energy::Ft4Sample;
use crate::testers::ft4::programme::{SegmentKind, SegmentLabel};

/// Mean loads on the blade over a traverse (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraverseMeans {
    /// Time-averaged axial force, N (positive resisting the downward motion).
    pub axial_force: f64,
    /// Time-averaged torque, N·m (positive resisting the rotation).
    pub torque: f64,
    /// Time the average spans, s.
    pub duration: f64,
}

/// The cycle whose downward test is the BFE: `bfe_cycle` if given, else the first cycle
/// with a downward-test label.
pub fn bfe_test_cycle(labels: &[SegmentLabel], bfe_cycle: Option<u32>) -> Option<u32> {
    bfe_cycle.or_else(|| {
        labels
            .iter()
            .find(|l| l.kind == SegmentKind::TestDown)
            .map(|l| l.cycle)
    })
}

/// Trapezoidal time averages of the axial force and torque over the sample intervals of
/// the BFE downward test in which the blade moved down (both ends labelled as that
/// test; samples without labels count as one downward test). None when no interval
/// qualifies.
pub fn downward_test_means(
    samples: &[Ft4Sample],
    labels: &[SegmentLabel],
    bfe_cycle: Option<u32>,
) -> Option<TraverseMeans> {
    let cycle = if labels.is_empty() {
        None
    } else {
        Some(bfe_test_cycle(labels, bfe_cycle)?)
    };
    let in_test = |k: usize| match (cycle, labels.get(k)) {
        (None, _) => true,
        (Some(c), Some(l)) => l.kind == SegmentKind::TestDown && l.cycle == c,
        (Some(_), None) => false,
    };
    let (mut f, mut t, mut span) = (0.0, 0.0, 0.0);
    for (k, w) in samples.windows(2).enumerate() {
        let dt = w[1].time - w[0].time;
        if !(in_test(k) && in_test(k + 1) && w[1].height < w[0].height && dt > 0.0) {
            continue;
        }
        f += 0.5 * (w[0].axial_force + w[1].axial_force) * dt;
        t += 0.5 * (w[0].torque + w[1].torque) * dt;
        span += dt;
    }
    (span > 0.0).then(|| TraverseMeans {
        axial_force: f / span,
        torque: t / span,
        duration: span,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use powdersim_systems::Vec3;

    fn s(time: f64, height: f64, axial_force: f64, torque: f64) -> Ft4Sample {
        Ft4Sample {
            time,
            height,
            axial_force,
            force: Vec3::ZERO,
            torque,
            omega: 1.0,
        }
    }

    fn label(kind: SegmentKind, cycle: u32) -> SegmentLabel {
        SegmentLabel {
            segment: 0,
            kind,
            cycle,
        }
    }

    #[test]
    fn trapezoidal_means_of_the_downward_intervals_only() {
        // down for 2 s with F rising 0 → 2 N (mean 1) and τ = 3 mN·m, then a 1 s hold
        // with a large load that must not count
        let samples = [
            s(0.0, 0.03, 0.0, 0.003),
            s(1.0, 0.02, 1.0, 0.003),
            s(2.0, 0.01, 2.0, 0.003),
            s(3.0, 0.01, 100.0, 1.0),
        ];
        let m = downward_test_means(&samples, &[], None).unwrap();
        assert!((m.axial_force - 1.0).abs() < 1e-12, "{m:?}");
        assert!((m.torque - 0.003).abs() < 1e-12, "{m:?}");
        assert_eq!(m.duration, 2.0);
    }

    #[test]
    fn only_the_bfe_cycle_counts() {
        let samples = [
            s(0.0, 0.03, 1.0, 1.0),
            s(1.0, 0.02, 1.0, 1.0),
            s(2.0, 0.03, 5.0, 5.0),
            s(3.0, 0.02, 5.0, 5.0),
        ];
        let labels = [
            label(SegmentKind::TestDown, 1),
            label(SegmentKind::TestDown, 1),
            label(SegmentKind::TestDown, 2),
            label(SegmentKind::TestDown, 2),
        ];
        let first = downward_test_means(&samples, &labels, None).unwrap();
        assert_eq!((first.axial_force, first.duration), (1.0, 1.0));
        let second = downward_test_means(&samples, &labels, Some(2)).unwrap();
        assert_eq!(second.torque, 5.0);
        let up = [label(SegmentKind::TestUp, 1); 4];
        assert_eq!(downward_test_means(&samples, &up, None), None);
    }
}
