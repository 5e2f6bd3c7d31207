//! Checks of the FT4 programme: the legs, their senses and labels, the closed-form
//! states, the split events and the errors.

use super::super::motion::Ft4Helix;
use super::*;
use powdersim_systems::walls::kinematics::state_at;

const FIVE_DEG: f64 = 0.08726646259971647;

fn seg(kind: SegmentKind, tip_speed: f64) -> Ft4Segment {
    Ft4Segment {
        kind,
        tip_speed,
        split_after: None,
    }
}

fn programme(segments: Vec<Ft4Segment>) -> Ft4Programme {
    Ft4Programme {
        helix_angle: FIVE_DEG,
        blade_radius: 0.01175,
        top: 0.033,
        bottom: 0.005,
        axis: Vec3::Z,
        start_at_bottom: false,
        segments,
    }
}

#[test]
fn legs_insert_returns_and_label_cycles() {
    use SegmentKind::*;
    let p = programme(vec![
        seg(Conditioning, 0.04),
        seg(TestDown, 0.1),
        seg(Conditioning, 0.04),
        seg(TestUp, 0.1),
    ]);
    let legs = p.legs();
    let got: Vec<(SegmentKind, usize, u32, f64, f64, f64)> = legs
        .iter()
        .map(|l| {
            (
                l.label.kind,
                l.label.segment,
                l.label.cycle,
                l.from,
                l.to,
                l.sense,
            )
        })
        .collect();
    let (t, b) = (0.033, 0.005);
    assert_eq!(
        got,
        vec![
            (Conditioning, 0, 1, t, b, -1.0), // slicing: down turning −axis
            (Conditioning, 0, 1, b, t, 1.0),  // and up turning +axis
            (TestDown, 1, 1, t, b, 1.0),      // the test screws in: +axis
            (Return, 2, 2, b, t, 1.0),        // back to the top, slicing
            (Conditioning, 2, 2, t, b, -1.0),
            (Conditioning, 2, 2, b, t, 1.0),
            (Return, 3, 2, t, b, -1.0), // down to where the upward test starts
            (TestUp, 3, 2, b, t, -1.0), // the test helix reversed
        ]
    );
    // durations from the FT4 axial speed; the legs follow each other without gaps
    let v = |tip: f64| tip * FIVE_DEG.sin();
    assert!((legs[0].duration - 0.028 / v(0.04)).abs() < 1e-12);
    assert!((legs[2].duration - 0.028 / v(0.1)).abs() < 1e-12);
    assert!((legs[3].duration - 0.028 / v(0.04)).abs() < 1e-12); // return at the next segment's speed
    for w in legs.windows(2) {
        assert_eq!(w[1].t_start, w[0].t_start + w[0].duration);
    }
    let end = p.duration();
    assert_eq!(end, legs[7].t_start + legs[7].duration);
    // labels of samples before the start and after the end
    assert_eq!(p.label_at(-1.0), Some(legs[0].label));
    assert_eq!(p.label_at(end + 1.0), Some(legs[7].label));
    assert_eq!(p.label_at(legs[2].t_start + 0.1), Some(legs[2].label));
}

#[test]
fn one_test_segment_moves_exactly_like_the_helix_motion() {
    for direction in [HelixDirection::Down, HelixDirection::Up] {
        let heights = match direction {
            HelixDirection::Down => (0.033, 0.005),
            HelixDirection::Up => (0.005, 0.033),
        };
        let helix = Ft4Helix {
            tip_speed: 0.1,
            helix_angle: FIVE_DEG,
            blade_radius: 0.01175,
            direction,
            start_height: heights.0,
            stop_height: heights.1,
            axis: Vec3::Z,
        }
        .motion();
        let p = Ft4Programme::from_helix(0.1, FIVE_DEG, 0.01175, direction, heights, Vec3::Z);
        p.validate().unwrap();
        assert_eq!(p.legs().len(), 1, "no return leg for a single traverse");
        let initial = RigidPose::from_translation(Vec3::new(0.001, 0.0, 0.0));
        for t in [-0.5, 0.0, 0.7, 1.9, 3.1, 3.2, 5.0] {
            let (a, b) = (state_at(&helix, &initial, t), p.state_at(&initial, t));
            assert!(
                (a.pose.translation - b.pose.translation).length() < 1e-12,
                "{t}"
            );
            assert!(a.pose.rotation.angle_between(b.pose.rotation) < 1e-9, "{t}");
            assert!(
                (a.linear_velocity - b.linear_velocity).length() < 1e-12,
                "{t}"
            );
            assert!(
                (a.angular_velocity - b.angular_velocity).length() < 1e-12,
                "{t}"
            );
        }
    }
}

#[test]
fn states_are_continuous_across_legs_and_turn_the_right_way() {
    use SegmentKind::*;
    let p = programme(vec![seg(Conditioning, 0.05), seg(TestDown, 0.1)]);
    let initial = RigidPose::IDENTITY;
    let legs = p.legs();
    for l in &legs {
        let (a, b) = (
            p.state_at(&initial, l.t_start - 1e-9),
            p.state_at(&initial, l.t_start + 1e-9),
        );
        assert!((a.pose.translation - b.pose.translation).length() < 1e-9);
        assert!(a.pose.rotation.angle_between(b.pose.rotation) < 1e-7);
        // mid-leg: height halfway, spin along sense·axis, moving towards `to`
        let m = p.state_at(&initial, l.t_start + 0.5 * l.duration);
        assert!((m.pose.translation.z - 0.5 * (l.from + l.to)).abs() < 1e-12);
        assert_eq!(m.angular_velocity.z.signum(), l.sense);
        assert_eq!(m.linear_velocity.z.signum(), (l.to - l.from).signum());
        assert!((m.angular_velocity.z.abs() - l.tip_speed / 0.01175).abs() < 1e-9);
    }
    // conditioning turns one way and back the same amount: the test starts unrotated
    let s = p.state_at(&initial, legs[2].t_start);
    assert!(s.pose.rotation.angle_between(DQuat::IDENTITY) < 1e-9);
    assert_eq!(legs[2].label.kind, TestDown);
    // after the end: at rest at the bottom
    let end = p.state_at(&initial, p.duration() + 1.0);
    assert_eq!(end.pose.translation.z, 0.005);
    assert_eq!(end.linear_velocity, Vec3::ZERO);
    assert_eq!(p.velocities().len(), 3);
}

#[test]
fn splits_happen_when_their_segment_ends() {
    use SegmentKind::*;
    let mut p = programme(vec![
        seg(Conditioning, 0.05),
        seg(TestDown, 0.1),
        seg(Conditioning, 0.05),
        seg(TestDown, 0.1),
    ]);
    p.segments[0].split_after = Some(0.03);
    p.segments[2].split_after = Some(0.028);
    let legs = p.legs();
    // the first split when the first conditioning's upward leg ends; the second when the
    // second conditioning ends (after the return leg and both its legs)
    assert_eq!(
        p.split_events(),
        vec![(legs[2].t_start, 0.03), (legs[6].t_start, 0.028)]
    );
    assert_eq!(legs[6].label.kind, TestDown);
    p.validate().unwrap();
}

#[test]
fn bad_programmes_name_the_field() {
    use SegmentKind::*;
    let cases: Vec<(Ft4Programme, &str)> = vec![
        (programme(vec![]), "segments: empty"),
        (programme(vec![seg(TestDown, 0.0)]), "segments[0].tip_speed"),
        (programme(vec![seg(Return, 0.1)]), "segments[0].kind"),
        (
            Ft4Programme {
                top: 0.001,
                ..programme(vec![seg(TestDown, 0.1)])
            },
            "top",
        ),
        (
            Ft4Programme {
                helix_angle: 2.0,
                ..programme(vec![seg(TestDown, 0.1)])
            },
            "helix_angle",
        ),
        (
            Ft4Programme {
                axis: Vec3::new(0.0, 0.0, 2.0),
                ..programme(vec![seg(TestDown, 0.1)])
            },
            "axis",
        ),
        (
            programme(vec![Ft4Segment {
                split_after: Some(0.03),
                ..seg(TestDown, 0.1)
            }]),
            "segments[0].split_after",
        ),
        (
            programme(vec![Ft4Segment {
                split_after: Some(0.05),
                ..seg(Conditioning, 0.1)
            }]),
            "segments[0].split_after must lie",
        ),
    ];
    for (p, want) in cases {
        let e = p.validate().unwrap_err();
        assert!(e.starts_with(want), "{want}: {e}");
    }
}
