//! FT4 test programmes: a list of blade traverses (conditioning, downward test, upward
//! test), each at its own tip speed, run one after another by one blade.
//!
//! Every traverse follows the FT4 helix between two heights, `top` (above the bed) and
//! `bottom` (above the floor): ω = tip_speed / blade_radius about the axis and axial
//! speed tip_speed·sin α. The rotation sense decides what the blade does:
//! - test down (confined, BFE): descending with ω along +axis (as [`Motion::Ft4Helix`]
//!   `Down`), the blade screws into the powder;
//! - test up (unconfined, SE): ascending with ω along −axis, the same helix reversed;
//! - conditioning (down, then up) and the automatic return legs: the other sense, the
//!   "+5°" slicing helix (descending with ω along −axis, ascending with ω along +axis).
//!
//! The blade starts at `top` (or `bottom` with `start_at_bottom`); when a segment starts
//! at the other end from where the blade is, a slicing return leg at that segment's tip
//! speed is inserted. Cycle `k` is the k-th test traverse together with the conditioning
//! and return legs that lead into it. Pure functions, SI units; closed form in time.
//!
//! [`Motion::Ft4Helix`]: super::motion::Ft4Helix

use super::motion::{ft4_axial_speed, helix_angular_speed, HelixDirection};
use powdersim_systems::walls::kinematics::{BodyState, RigidPose, UNIT_AXIS_TOLERANCE};
use powdersim_systems::Quat as DQuat;
use powdersim_systems::Vec3;
use serde::{Deserialize, Serialize};

/// What a programme segment (or an inserted leg) does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SegmentKind {
    /// Conditioning: down from `top` to `bottom`, then back up, on the slicing helix.
    Conditioning,
    /// Downward (confined) test from `top` to `bottom`: the BFE traverse.
    TestDown,
    /// Upward (unconfined) test from `bottom` to `top`: the SE traverse.
    TestUp,
    /// A slicing move to where the next segment starts (inserted, never measured).
    Return,
}

impl SegmentKind {
    /// True for the measured test traverses.
    pub fn is_test(self) -> bool {
        matches!(self, SegmentKind::TestDown | SegmentKind::TestUp)
    }
}

/// One entry of a programme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ft4Segment {
    /// Conditioning, TestDown or TestUp (Return is inserted by itself).
    pub kind: SegmentKind,
    /// Blade tip speed, m/s (FT4 test: 0.1).
    pub tip_speed: f64,
    /// Split the bed at this height (m) when the segment ends (the blade is then at the
    /// top): particles whose centre lies above it are removed.
    #[serde(default)]
    pub split_after: Option<f64>,
}

/// A programme of FT4 traverses between `bottom` and `top`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ft4Programme {
    /// Helix angle, rad, in (0, π/2) (FT4: 5°).
    pub helix_angle: f64,
    /// Blade radius, m (FT4: 11.75 mm).
    pub blade_radius: f64,
    /// Upper end of every traverse (the body origin's height along `axis`), m.
    pub top: f64,
    /// Lower end of every traverse, m (above the floor by more than a particle diameter).
    pub bottom: f64,
    /// Unit rotation axis pointing up (default +z).
    #[serde(default = "default_axis")]
    pub axis: Vec3,
    /// Start at `bottom` instead of `top`.
    #[serde(default)]
    pub start_at_bottom: bool,
    /// The segments, run in order from t = 0.
    pub segments: Vec<Ft4Segment>,
}

fn default_axis() -> Vec3 {
    Vec3::Z
}

/// The label of a sample: which segment and cycle the blade was in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SegmentLabel {
    /// Index of the segment in [`Ft4Programme::segments`] (a return leg: the segment it leads into).
    pub segment: usize,
    /// What the blade was doing.
    pub kind: SegmentKind,
    /// Test cycle (1-based): the k-th test traverse and the legs leading into it.
    pub cycle: u32,
}

/// One straight helical leg of the expanded programme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// Label of the leg's samples.
    pub label: SegmentLabel,
    /// Tip speed, m/s.
    pub tip_speed: f64,
    /// Height at the start, m.
    pub from: f64,
    /// Height at the end, m.
    pub to: f64,
    /// Rotation sense along the axis (+1 or −1).
    pub sense: f64,
    /// Start time, s.
    pub t_start: f64,
    /// Duration, s.
    pub duration: f64,
    /// Angle turned about the axis before the leg began (signed), rad.
    pub angle_before: f64,
}

impl Ft4Programme {
    /// The programme equivalent to a single [`super::motion::Ft4Helix`].
    pub fn from_helix(
        tip_speed: f64,
        helix_angle: f64,
        blade_radius: f64,
        direction: HelixDirection,
        heights: (f64, f64),
        axis: Vec3,
    ) -> Self {
        let (start, stop) = heights;
        let (kind, top, bottom) = match direction {
            HelixDirection::Down => (SegmentKind::TestDown, start, stop),
            HelixDirection::Up => (SegmentKind::TestUp, stop, start),
        };
        Self {
            helix_angle,
            blade_radius,
            top,
            bottom,
            axis,
            start_at_bottom: direction == HelixDirection::Up,
            segments: vec![Ft4Segment {
                kind,
                tip_speed,
                split_after: None,
            }],
        }
    }

    /// Checks the numbers; the error names the field and says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let a = self.helix_angle;
        if !(a.is_finite() && a > 0.0 && a < std::f64::consts::FRAC_PI_2) {
            return Err(format!(
                "helix_angle must lie strictly between 0 and π/2 rad, got {a} (5° = 0.0872665)"
            ));
        }
        if !(self.blade_radius.is_finite() && self.blade_radius > 0.0) {
            return Err(format!(
                "blade_radius must be finite and > 0 m, got {}",
                self.blade_radius
            ));
        }
        if !(self.top.is_finite() && self.bottom.is_finite() && self.top > self.bottom) {
            return Err(format!(
                "top ({} m) must be finite and above bottom ({} m)",
                self.top, self.bottom
            ));
        }
        let len = self.axis.length();
        if !self.axis.is_finite() || (len - 1.0).abs() > UNIT_AXIS_TOLERANCE {
            return Err(format!(
                "axis must be a unit vector, got {} (length {len})",
                self.axis
            ));
        }
        if self.segments.is_empty() {
            return Err(
                "segments: empty (list at least one, e.g. (kind: TestDown, tip_speed: 0.1))".into(),
            );
        }
        for (i, s) in self.segments.iter().enumerate() {
            if !(s.tip_speed.is_finite() && s.tip_speed > 0.0) {
                return Err(format!(
                    "segments[{i}].tip_speed must be finite and > 0 m/s, got {}",
                    s.tip_speed
                ));
            }
            if s.kind == SegmentKind::Return {
                return Err(format!(
                    "segments[{i}].kind: Return legs are inserted by themselves; use Conditioning, TestDown or TestUp"
                ));
            }
            if let Some(h) = s.split_after {
                if s.kind == SegmentKind::TestDown {
                    return Err(format!(
                        "segments[{i}].split_after: a TestDown segment ends with the blade at the bottom, inside the bed; split after a Conditioning or TestUp segment"
                    ));
                }
                if !(h.is_finite() && h > 0.0 && h < self.top) {
                    return Err(format!(
                        "segments[{i}].split_after must lie between 0 and top ({} m), got {h}",
                        self.top
                    ));
                }
            }
        }
        Ok(())
    }

    /// Calls `f` on every leg in time order until it returns false (no allocation).
    pub fn for_each_leg(&self, mut f: impl FnMut(&Leg) -> bool) {
        let mut height = if self.start_at_bottom {
            self.bottom
        } else {
            self.top
        };
        let (mut t, mut angle, mut tests) = (0.0, 0.0, 0u32);
        for (i, s) in self.segments.iter().enumerate() {
            let cycle = tests + 1;
            let label = |kind| SegmentLabel {
                segment: i,
                kind,
                cycle,
            };
            // (kind, to, sense) of this segment's legs
            let legs: [Option<(SegmentKind, f64, f64)>; 2] = match s.kind {
                SegmentKind::TestDown => [Some((s.kind, self.bottom, 1.0)), None],
                SegmentKind::TestUp => [Some((s.kind, self.top, -1.0)), None],
                _ => [
                    Some((s.kind, self.bottom, -1.0)),
                    Some((s.kind, self.top, 1.0)),
                ],
            };
            let first_from = match s.kind {
                SegmentKind::TestUp => self.bottom,
                _ => self.top,
            };
            let mut run = |kind, to: f64, sense: f64, from: f64| {
                let duration = (to - from).abs() / ft4_axial_speed(s.tip_speed, self.helix_angle);
                let leg = Leg {
                    label: label(kind),
                    tip_speed: s.tip_speed,
                    from,
                    to,
                    sense,
                    t_start: t,
                    duration,
                    angle_before: angle,
                };
                t += duration;
                angle += sense * helix_angular_speed(s.tip_speed, self.blade_radius) * duration;
                f(&leg)
            };
            if height != first_from {
                // slicing sense: descending −axis, ascending +axis
                let sense = if first_from < height { -1.0 } else { 1.0 };
                if !run(SegmentKind::Return, first_from, sense, height) {
                    return;
                }
                height = first_from;
            }
            for (kind, to, sense) in legs.into_iter().flatten() {
                if !run(kind, to, sense, height) {
                    return;
                }
                height = to;
            }
            if s.kind.is_test() {
                tests += 1;
            }
        }
    }

    /// The legs in time order.
    pub fn legs(&self) -> Vec<Leg> {
        let mut v = Vec::new();
        self.for_each_leg(|l| {
            v.push(*l);
            true
        });
        v
    }

    /// Total duration of the programme, s.
    pub fn duration(&self) -> f64 {
        let mut end = 0.0;
        self.for_each_leg(|l| {
            end = l.t_start + l.duration;
            true
        });
        end
    }

    /// The leg running at time `t` (the first before t = 0, the last after the end).
    pub fn leg_at(&self, t: f64) -> Option<Leg> {
        let mut found = None;
        self.for_each_leg(|l| {
            found = Some(*l);
            t >= l.t_start + l.duration
        });
        found
    }

    /// The label of a sample taken at time `t`.
    pub fn label_at(&self, t: f64) -> Option<SegmentLabel> {
        self.leg_at(t).map(|l| l.label)
    }

    /// Pose and velocities at time `t` of a blade whose pose at rest is `initial` (its
    /// lateral position and orientation; the height is the programme's). Call
    /// [`Ft4Programme::validate`] first: an invalid programme gives meaningless states.
    pub fn state_at(&self, initial: &RigidPose, t: f64) -> BodyState {
        let axis = self.axis;
        let place = |height: f64, angle: f64| RigidPose {
            translation: initial.translation + axis * (height - axis.dot(initial.translation)),
            rotation: (DQuat::from_axis_angle(axis, angle) * initial.rotation).normalize(),
        };
        let Some(leg) = self.leg_at(t) else {
            return at_rest(place(self.top, 0.0));
        };
        if t < 0.0 {
            return at_rest(place(leg.from, 0.0));
        }
        let tau = t - leg.t_start;
        if tau >= leg.duration {
            let omega = helix_angular_speed(leg.tip_speed, self.blade_radius);
            return at_rest(place(
                leg.to,
                leg.angle_before + leg.sense * omega * leg.duration,
            ));
        }
        let omega = leg.sense * helix_angular_speed(leg.tip_speed, self.blade_radius);
        let v = ft4_axial_speed(leg.tip_speed, self.helix_angle) * (leg.to - leg.from).signum();
        BodyState {
            pose: place(leg.from + v * tau, leg.angle_before + omega * tau),
            linear_velocity: axis * v,
            angular_velocity: axis * omega,
        }
    }

    /// (linear, angular) velocities of every leg, for step-size checks.
    pub fn velocities(&self) -> Vec<(Vec3, Vec3)> {
        self.legs()
            .iter()
            .map(|l| {
                let v = ft4_axial_speed(l.tip_speed, self.helix_angle) * (l.to - l.from).signum();
                let w = l.sense * helix_angular_speed(l.tip_speed, self.blade_radius);
                (self.axis * v, self.axis * w)
            })
            .collect()
    }

    /// (end time s, split height m) of every segment that asks for a split.
    pub fn split_events(&self) -> Vec<(f64, f64)> {
        let mut end = vec![0.0; self.segments.len()];
        self.for_each_leg(|l| {
            if l.label.kind != SegmentKind::Return {
                end[l.label.segment] = l.t_start + l.duration;
            }
            true
        });
        self.segments
            .iter()
            .zip(end)
            .filter_map(|(s, t)| s.split_after.map(|h| (t, h)))
            .collect()
    }
}

fn at_rest(pose: RigidPose) -> BodyState {
    BodyState {
        pose,
        linear_velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
    }
}

#[cfg(test)]
#[path = "programme_tests.rs"]
mod tests;
