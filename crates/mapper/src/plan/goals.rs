//! Goals a controller accepts: the `JointTrajectory` messages of a plan shaped for the
//! controller that plays them, and the checks those controllers run on a goal.
//!
//! Each goal is one leg as a controller plays it: ramp-in from rest, the leg, ramp-out to
//! rest ([`crate::session`]). `header.stamp` is zero (play on receipt), `time_from_start` runs
//! from 0, the first and the last point have rates exactly 0.
//!
//! # Controllers
//!
//! The checks are those of the controllers' own sources (read at the commits named):
//!
//! - MotoROS2 (Yaskawa-Global/motoros2 at 2007fd6): `src/ActionServer_FJT.c`
//!   (`Ros_ActionServer_FJT_Goal_Received`: at most `MAX_NUMBER_OF_POINTS_PER_TRAJECTORY` = 200
//!   points, `src/ActionServer_FJT.h`, else `INIT_TRAJ_TOO_BIG`), `src/MotionControl.c`
//!   (`Ros_MotionControl_InitTrajectory`: at least 2 points; `Ros_MotionControl_Init`: names for
//!   all axes of the controller, positions and velocities for every joint at every point, no
//!   duplicate names, the first point at the robot's current position within 30 pulses and
//!   within its speed limits; `Ros_MotionControl_ConvertTrajectoryToJointMotionData`:
//!   `time_from_start` in whole milliseconds, not negative, 0 only at the first point, never
//!   decreasing, the last point's velocities within `EPSILON_TOLERANCE_DOUBLE` = 1e-3 of 0).
//!   Its default joint names (`config/motoros2_config.yaml`) are `joint_1` … `joint_6` on a
//!   single-group controller and `group_N/joint_M` on a multi-group one. It plays a goal with
//!   cubic Hermite segments between the points (positions and rates) on millisecond times.
//! - ros2_control's joint_trajectory_controller (ros-controls/ros2_controllers at 94e74de):
//!   `joint_trajectory_controller/src/joint_trajectory_controller.cpp`
//!   (`validate_trajectory_msg`, with the defaults `allow_partial_joints_goal = false`,
//!   `allow_nonzero_velocity_at_trajectory_end = false`, `allow_integration_in_goal_trajectories
//!   = false`): all the controller's joints named, no unknown names, points present, the last
//!   point's velocities within `f32::EPSILON` of 0, `time_from_start` strictly increasing,
//!   positions for every joint, velocities and accelerations empty or for every joint, no
//!   effort; a non-zero `header.stamp` is an absolute start time (a past one is refused when
//!   the goal would end before now). It interpolates positions and rates with cubic Hermite
//!   segments (`src/trajectory.cpp`, `interpolate_between_points`).
//!
//! # Point limit
//!
//! A leg longer than the controller's limit cannot be split into consecutive goals that join
//! without a stop: both controllers require a goal to end at rest. So the leg part of such a
//! goal is resampled: a subset of the leg's samples (each kept point an exact plan sample,
//! the first and the last always kept), chosen greedily so that the cubic Hermite through
//! the kept points stays within [`RESAMPLE_TOLERANCE_RAD`] of the Hermite through all
//! samples, measured at every sample and at [`DEVIATION_INSTANTS`] instants between each two.
//! The ramps are never resampled. A leg that needs more points than the limit at that
//! tolerance is an error ([`GoalError::TooManyPoints`]).

use gp12_kin::Joints;
use serde::{Deserialize, Serialize};

use super::{joint_names, Header, JointTrajectory, JointTrajectoryPoint, Stamp};
use crate::constraints::TimedState;
use crate::facility::Robot;

/// MotoROS2's largest goal, points (`MAX_NUMBER_OF_POINTS_PER_TRAJECTORY`).
pub const MOTOROS2_MAX_POINTS: usize = 200;
/// MotoROS2's smallest goal, points (`MIN_NUMBER_OF_POINTS_PER_TRAJECTORY`).
pub const MOTOROS2_MIN_POINTS: usize = 2;
/// MotoROS2's tolerance on the last point's velocities (`EPSILON_TOLERANCE_DOUBLE`), rad/s.
pub const MOTOROS2_END_VELOCITY_TOLERANCE: f64 = 1e-3;
/// joint_trajectory_controller's tolerance on the last point's velocities
/// (`std::numeric_limits<float>::epsilon()`), rad/s.
pub const JTC_END_VELOCITY_TOLERANCE: f64 = f32::EPSILON as f64;
/// Largest deviation of the motion a controller plays through a resampled goal from the
/// motion through all the plan's samples, rad (per joint).
pub const RESAMPLE_TOLERANCE_RAD: f64 = 1e-4;
/// Instants between two samples at which deviations are measured.
pub const DEVIATION_INSTANTS: usize = 7;
/// Topic of the combined 12-joint goals (`--goals combined`, MotoROS2 with both arms as groups
/// of one YRC1000).
pub const COMBINED_TOPIC: &str = "/yrc1000/joint_trajectory";

/// The controller that plays the goals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Controller {
    /// Yaskawa's MotoROS2 on the YRC1000.
    Motoros2,
    /// ros2_control's joint_trajectory_controller (with its defaults).
    #[default]
    Ros2Control,
    /// No controller in particular: per-robot goals with the plan's joint names, every sample.
    None,
}

impl Controller {
    /// The most points a goal may have, if the controller limits them.
    pub fn point_limit(self) -> Option<usize> {
        match self {
            Controller::Motoros2 => Some(MOTOROS2_MAX_POINTS),
            Controller::Ros2Control | Controller::None => None,
        }
    }

    /// The name on the command line and in the run record.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Motoros2 => "motoros2",
            Controller::Ros2Control => "ros2-control",
            Controller::None => "none",
        }
    }
}

/// How the goals of a leg are cut.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalShape {
    /// One 6-joint goal per robot and leg, on `/gp12_N/joint_trajectory`.
    #[default]
    PerRobot,
    /// One 12-joint goal per leg on [`COMBINED_TOPIC`] (MotoROS2 only).
    Combined,
}

/// The controller, the shape of the goals and the joint names they carry, recorded in the
/// run record.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSettings {
    /// Who plays the goals.
    pub controller: Controller,
    /// How they are cut.
    pub shape: GoalShape,
    /// Joint names per robot (S … T) that replace the controller's defaults in every goal,
    /// `None` for a robot that keeps them: the facility's `goal_joint_names`, which
    /// [`crate::run::map`] puts here ([`GoalSettings::with_facility_names`]) and
    /// [`crate::verify::verify_plan`] holds the record to. Absent from the record when neither
    /// robot has any.
    #[serde(default, skip_serializing_if = "no_names")]
    pub names: [Option<[String; 6]>; 2],
}

/// True when no robot has its own goal joint names.
fn no_names(names: &[Option<[String; 6]>; 2]) -> bool {
    names.iter().all(Option::is_none)
}

/// Errors of shaping goals.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GoalError {
    /// A combined goal for a controller other than MotoROS2.
    #[error("combined goals are for MotoROS2 only (controller {0})")]
    CombinedNeedsMotoros2(&'static str),
    /// A goal joint name that is empty or not distinct among the names one goal carries (six
    /// per robot, twelve combined).
    #[error("facility key `{key}`: goal joint name `{name}` {why}")]
    JointName {
        /// The facility key of the name, e.g. `robots[1].goal_joint_names[0]`.
        key: String,
        /// The name.
        name: String,
        /// What is wrong with it.
        why: String,
    },
    /// The leg needs more points than the controller takes, even resampled.
    #[error(
        "leg {leg}: {points} goal points at a resampling tolerance of {RESAMPLE_TOLERANCE_RAD} \
         rad, more than the controller's {limit}"
    )]
    TooManyPoints {
        /// Plan leg id.
        leg: usize,
        /// Points needed.
        points: usize,
        /// The limit.
        limit: usize,
    },
}

impl GoalSettings {
    /// Checks the combination.
    ///
    /// # Errors
    ///
    /// [`GoalError::CombinedNeedsMotoros2`].
    pub fn validate(&self) -> Result<(), GoalError> {
        if self.shape == GoalShape::Combined && self.controller != Controller::Motoros2 {
            return Err(GoalError::CombinedNeedsMotoros2(self.controller.name()));
        }
        // The names of one goal: each robot's, and both robots' together when combined.
        let mut seen: Vec<(Robot, usize, String)> = Vec::with_capacity(12);
        for robot in Robot::BOTH {
            if self.shape == GoalShape::PerRobot {
                seen.clear();
            }
            for (j, name) in self.joint_names(robot).into_iter().enumerate() {
                let key = format!("robots[{}].goal_joint_names[{j}]", robot.index());
                let why = if name.trim().is_empty() {
                    Some("is empty".to_string())
                } else {
                    seen.iter().find(|s| s.2 == name).map(|(r, i, _)| {
                        let whose = if *r == robot {
                            format!("joint {i}'s")
                        } else {
                            format!("GP12_{}'s joint {i}'s", r.number())
                        };
                        format!(
                            "is also {whose}: the {} names of a goal must be distinct",
                            if self.shape == GoalShape::Combined {
                                12
                            } else {
                                6
                            }
                        )
                    })
                };
                if let Some(why) = why {
                    return Err(GoalError::JointName { key, name, why });
                }
                seen.push((robot, j, name));
            }
        }
        Ok(())
    }

    /// The same settings with the facility's goal joint names (`goal_joint_names` of each
    /// robot, `None` where it states none) in [`GoalSettings::names`].
    pub fn with_facility_names(mut self, facility: &crate::facility::Facility) -> Self {
        self.names = facility.robots.clone().map(|r| r.goal_joint_names);
        self
    }

    /// Joint names of `robot` in its goals: its own [`GoalSettings::names`] when given, else
    /// the controller's defaults: the plan's (`gp12_N/joint_s` …) for ros2-control and none;
    /// MotoROS2's `joint_1` … `joint_6` (each arm on its own single-group controller) or
    /// `group_N/joint_1` … (both arms as groups of one controller).
    pub fn joint_names(&self, robot: Robot) -> [String; 6] {
        if let Some(names) = &self.names[robot] {
            return names.clone();
        }
        match (self.controller, self.shape) {
            (Controller::Motoros2, GoalShape::PerRobot) => {
                std::array::from_fn(|j| format!("joint_{}", j + 1))
            }
            (Controller::Motoros2, GoalShape::Combined) => {
                std::array::from_fn(|j| format!("group_{}/joint_{}", robot.number(), j + 1))
            }
            _ => joint_names(robot),
        }
    }

    /// The names a goal carries, in order: one robot's, or both (GP12₁ first) when combined.
    pub fn goal_names(&self, robot: Option<Robot>) -> Vec<String> {
        match robot {
            Some(r) => self.joint_names(r).to_vec(),
            None => Robot::BOTH
                .iter()
                .flat_map(|&r| self.joint_names(r))
                .collect(),
        }
    }

    /// Goals per leg: 2 per robot, 1 combined.
    pub fn goals_per_leg(&self) -> usize {
        match self.shape {
            GoalShape::PerRobot => 2,
            GoalShape::Combined => 1,
        }
    }
}

/// Position of joint `j` of robot `r` on the cubic Hermite segment `a → b` at plan time `t`
/// (ns, as f64).
fn hermite_q(a: &TimedState, b: &TimedState, ta: f64, tb: f64, t: f64, r: usize, j: usize) -> f64 {
    let h = tb - ta;
    let s = ((t - ta) / h).clamp(0.0, 1.0);
    let h_s = h * 1e-9;
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * a.q[r][j]
        + (s3 - 2.0 * s2 + s) * h_s * a.qdot[r][j]
        + (-2.0 * s3 + 3.0 * s2) * b.q[r][j]
        + (s3 - s2) * h_s * b.qdot[r][j]
}

/// A motion through timed states, each at its own time (a controller's view of a goal).
#[derive(Clone, Debug, PartialEq)]
pub struct Played {
    /// The states.
    pub states: Vec<TimedState>,
    /// The time each state is played at, ns (as f64): its own, or MotoROS2's whole
    /// milliseconds.
    pub times: Vec<f64>,
}

impl Played {
    /// The states played at their own times.
    pub fn exact(states: Vec<TimedState>) -> Self {
        let times = states.iter().map(|s| s.ns as f64).collect();
        Self { states, times }
    }

    /// The positions at plan time `t` ns, held at the ends outside the span.
    pub fn at(&self, t: f64) -> [Joints; 2] {
        let n = self.states.len();
        let k = self.times.partition_point(|&x| x <= t);
        if k == 0 {
            return self.states[0].q;
        }
        if k >= n {
            return self.states[n - 1].q;
        }
        let (a, b) = (&self.states[k - 1], &self.states[k]);
        let (ta, tb) = (self.times[k - 1], self.times[k]);
        std::array::from_fn(|r| std::array::from_fn(|j| hermite_q(a, b, ta, tb, t, r, j)))
    }
}

/// Largest `|q_played − q_verified|` over joints, at every state of `verified` and
/// [`DEVIATION_INSTANTS`] instants between each two, within `verified`'s span.
pub fn deviation(played: &Played, verified: &[TimedState]) -> f64 {
    let v = Played::exact(verified.to_vec());
    let mut worst: f64 = 0.0;
    let mut at = |t: f64| {
        let a = played.at(t);
        let b = v.at(t);
        for r in 0..2 {
            for j in 0..6 {
                worst = worst.max((a[r][j] - b[r][j]).abs());
            }
        }
    };
    for w in verified.windows(2) {
        let (ta, tb) = (w[0].ns as f64, w[1].ns as f64);
        for i in 0..=DEVIATION_INSTANTS {
            at(ta + (tb - ta) * i as f64 / (DEVIATION_INSTANTS + 1) as f64);
        }
    }
    if let Some(last) = verified.last() {
        at(last.ns as f64);
    }
    worst
}

/// The goal states of one leg's session: `ramp_in`, the leg's samples `leg`, `ramp_out` (all
/// in plan time; the ramps share their join with the leg), every one when they fit in
/// `limit`, else the ramps and a resampled leg (see the module docs).
///
/// # Errors
///
/// [`GoalError::TooManyPoints`] when the resampled goal still exceeds `limit`.
pub fn goal_states(
    leg_id: usize,
    ramp_in: &[TimedState],
    leg: &[TimedState],
    ramp_out: &[TimedState],
    limit: Option<usize>,
) -> Result<Vec<TimedState>, GoalError> {
    let ramps = ramp_in.len().saturating_sub(1) + ramp_out.len().saturating_sub(1);
    let full = ramps + leg.len();
    let kept: Vec<TimedState> = match limit {
        Some(limit) if full > limit => decimate(leg),
        _ => leg.to_vec(),
    };
    let mut out = Vec::with_capacity(ramps + kept.len());
    out.extend_from_slice(&ramp_in[..ramp_in.len().saturating_sub(1)]);
    out.extend_from_slice(&kept);
    out.extend_from_slice(ramp_out.get(1..).unwrap_or_default());
    if let Some(limit) = limit {
        if out.len() > limit {
            return Err(GoalError::TooManyPoints {
                leg: leg_id,
                points: out.len(),
                limit,
            });
        }
    }
    Ok(out)
}

/// The greedy subset of `leg` (first and last kept) within [`RESAMPLE_TOLERANCE_RAD`].
fn decimate(leg: &[TimedState]) -> Vec<TimedState> {
    let n = leg.len();
    if n <= 2 {
        return leg.to_vec();
    }
    // Half the tolerance: the check of the written goal also counts MotoROS2's millisecond
    // times, which shift the points by less than 1 ms.
    let tol = 0.5 * RESAMPLE_TOLERANCE_RAD;
    let mut kept = vec![leg[0]];
    let mut i = 0;
    while i < n - 1 {
        let mut j = i + 1;
        while j + 1 < n {
            let cand = Played::exact(vec![leg[i], leg[j + 1]]);
            if deviation(&cand, &leg[i..=j + 1]) > tol {
                break;
            }
            j += 1;
        }
        kept.push(leg[j]);
        i = j;
    }
    kept
}

/// The messages of one goal: per robot (two, GP12₁ first) or combined (one), stamp zero,
/// `time_from_start` from the first state.
pub fn goal_messages(settings: &GoalSettings, states: &[TimedState]) -> Vec<JointTrajectory> {
    let t0 = states.first().map_or(0, |s| s.ns);
    let header = Header {
        stamp: Stamp::from_nanos(0),
        frame_id: String::new(),
    };
    let point = |s: &TimedState, robots: &[usize]| JointTrajectoryPoint {
        positions: robots.iter().flat_map(|&r| s.q[r]).collect(),
        velocities: robots.iter().flat_map(|&r| s.qdot[r]).collect(),
        accelerations: Vec::new(),
        effort: Vec::new(),
        time_from_start: Stamp::from_nanos(s.ns - t0),
    };
    let goal = |robot: Option<Robot>| {
        let robots: Vec<usize> = match robot {
            Some(r) => vec![r.index()],
            None => vec![0, 1],
        };
        JointTrajectory {
            header: header.clone(),
            joint_names: settings.goal_names(robot),
            points: states.iter().map(|s| point(s, &robots)).collect(),
        }
    };
    match settings.shape {
        GoalShape::PerRobot => Robot::BOTH.iter().map(|&r| goal(Some(r))).collect(),
        GoalShape::Combined => vec![goal(None)],
    }
}

/// Whole milliseconds of a duration as MotoROS2 reads it (`Ros_Duration_Msg_To_Millis`:
/// seconds × 1000 + nanoseconds / 10⁶, truncated).
pub fn motoros2_millis(d: &Stamp) -> i64 {
    i64::from(d.sec) * 1000 + i64::from(d.nanosec / 1_000_000)
}

/// Every reason `controller` would refuse `goal`, and every way it breaks the plan's own
/// contract (stamp zero, first point at `time_from_start` 0, first and last rates exactly 0),
/// in words; empty when it is accepted. `names` are the joints the controller drives (in any
/// order for the JTC; MotoROS2 needs all of them).
pub fn check_goal(controller: Controller, names: &[String], goal: &JointTrajectory) -> Vec<String> {
    let mut out = Vec::new();
    let pts = &goal.points;
    let n = goal.joint_names.len();
    // The plan's contract, for every controller.
    if goal.header.stamp.nanos() != 0 {
        out.push(format!(
            "header.stamp is {} ns, not 0",
            goal.header.stamp.nanos()
        ));
    }
    let Some(first) = pts.first() else {
        out.push("no points".into());
        return out;
    };
    let last = &pts[pts.len() - 1];
    if first.time_from_start.nanos() != 0 {
        out.push("the first point is not at time_from_start 0".into());
    }
    if first.velocities.len() != n || first.velocities.iter().any(|&v| v != 0.0) {
        out.push("the first point is not at rest (velocities not exactly 0)".into());
    }
    if last.velocities.len() != n || last.velocities.iter().any(|&v| v != 0.0) {
        out.push("the last point is not at rest (velocities not exactly 0)".into());
    }
    for (i, p) in pts.iter().enumerate() {
        if p.positions.len() != n {
            out.push(format!(
                "point {i}: {} positions for {n} joints",
                p.positions.len()
            ));
        }
        if !p.velocities.is_empty() && p.velocities.len() != n {
            out.push(format!(
                "point {i}: {} velocities for {n} joints",
                p.velocities.len()
            ));
        }
        if !p.accelerations.is_empty() && p.accelerations.len() != n {
            out.push(format!(
                "point {i}: {} accelerations for {n} joints",
                p.accelerations.len()
            ));
        }
        if !p.effort.is_empty() {
            out.push(format!("point {i}: effort given"));
        }
        if i > 0 && p.time_from_start.nanos() <= pts[i - 1].time_from_start.nanos() {
            out.push(format!("point {i}: time_from_start not after the previous"));
        }
    }
    let mut sorted = goal.joint_names.clone();
    sorted.sort();
    sorted.dedup();
    if sorted.len() != n {
        out.push("duplicate joint names".into());
    }
    for name in &goal.joint_names {
        if !names.contains(name) {
            out.push(format!("unknown joint name {name}"));
        }
    }
    if n != names.len() {
        out.push(format!(
            "{n} joints named, the controller drives {}",
            names.len()
        ));
    }
    match controller {
        Controller::Motoros2 => {
            if pts.len() > MOTOROS2_MAX_POINTS {
                out.push(format!(
                    "{} points, more than MotoROS2's {MOTOROS2_MAX_POINTS} (INIT_TRAJ_TOO_BIG)",
                    pts.len()
                ));
            }
            if pts.len() < MOTOROS2_MIN_POINTS {
                out.push("fewer than 2 points (INIT_TRAJ_TOO_SMALL)".into());
            }
            for (i, p) in pts.iter().enumerate() {
                if p.velocities.len() != n {
                    out.push(format!(
                        "point {i}: velocities missing (MotoROS2 needs them)"
                    ));
                }
                let ms = motoros2_millis(&p.time_from_start);
                if ms == 0 && i != 0 {
                    out.push(format!(
                        "point {i}: time_from_start 0 ms (INIT_TRAJ_INVALID_TIME)"
                    ));
                }
                if i > 0 && ms < motoros2_millis(&pts[i - 1].time_from_start) {
                    out.push(format!(
                        "point {i}: time goes back (INIT_TRAJ_BACKWARD_TIME)"
                    ));
                }
            }
            if last
                .velocities
                .iter()
                .any(|v| v.abs() > MOTOROS2_END_VELOCITY_TOLERANCE)
            {
                out.push("last point velocity not 0 (INIT_TRAJ_INVALID_ENDING_VELOCITY)".into());
            }
        }
        Controller::Ros2Control => {
            if last
                .velocities
                .iter()
                .any(|v| v.abs() > JTC_END_VELOCITY_TOLERANCE)
            {
                out.push("velocity of the last point is not zero (JTC)".into());
            }
        }
        Controller::None => {}
    }
    out
}

/// The motion `controller` plays through the goal `states` starting at plan time `t0_ns`:
/// MotoROS2 reads whole milliseconds, the JTC nanoseconds.
pub fn played(controller: Controller, states: &[TimedState]) -> Played {
    let t0 = states.first().map_or(0, |s| s.ns);
    let times = states
        .iter()
        .map(|s| match controller {
            Controller::Motoros2 => {
                let d = Stamp::from_nanos(s.ns - t0);
                (t0 as f64) + motoros2_millis(&d) as f64 * 1e6
            }
            _ => s.ns as f64,
        })
        .collect();
    Played {
        states: states.to_vec(),
        times,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(ns: u64, q: f64, v: f64) -> TimedState {
        TimedState {
            ns,
            q: [[q; 6], [-q; 6]],
            qdot: [[v; 6], [-v; 6]],
        }
    }

    #[test]
    fn combined_needs_motoros2_and_names_follow_the_controller() {
        let bad = GoalSettings {
            controller: Controller::Ros2Control,
            shape: GoalShape::Combined,
            ..GoalSettings::default()
        };
        assert!(bad.validate().is_err());
        let m = GoalSettings {
            controller: Controller::Motoros2,
            shape: GoalShape::Combined,
            ..GoalSettings::default()
        };
        m.validate().unwrap();
        let names = m.goal_names(None);
        assert_eq!(names.len(), 12);
        assert_eq!(names[0], "group_1/joint_1");
        assert_eq!(names[11], "group_2/joint_6");
        let p = GoalSettings {
            controller: Controller::Motoros2,
            shape: GoalShape::PerRobot,
            ..GoalSettings::default()
        };
        assert_eq!(p.joint_names(Robot::Target)[2], "joint_3");
        assert_eq!(
            GoalSettings::default().joint_names(Robot::Target)[0],
            "gp12_2/joint_s"
        );
    }

    #[test]
    fn named_goals_carry_the_names_and_refuse_duplicates() {
        let six = |p: &str| -> [String; 6] { std::array::from_fn(|j| format!("{p}{j}")) };
        let mut s = GoalSettings {
            controller: Controller::Motoros2,
            shape: GoalShape::Combined,
            names: [Some(six("a")), None],
        };
        s.validate().unwrap();
        let names = s.goal_names(None);
        assert_eq!(names[..6], six("a"));
        assert_eq!(names[6], "group_2/joint_1");
        // A goal with the controller's default names for GP12_1 is refused.
        let states: Vec<TimedState> = (0..3).map(|k| st(k * 100_000_000, 0.0, 0.0)).collect();
        let mut g = goal_messages(&s, &states).remove(0);
        assert!(check_goal(s.controller, &names, &g).is_empty());
        g.joint_names[0] = "group_1/joint_1".into();
        let issues = check_goal(s.controller, &names, &g);
        assert!(
            issues.iter().any(|i| i.contains("unknown joint name")),
            "{issues:?}"
        );
        // Twelve distinct with combined goals; per robot each arm's six.
        s.names = [Some(six("a")), Some(six("a"))];
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("robots[1].goal_joint_names[0]"), "{e}");
        s.shape = GoalShape::PerRobot;
        s.validate().unwrap();
        let mut dup = six("a");
        dup[4] = "a1".into();
        s.names = [None, Some(dup)];
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("robots[1].goal_joint_names[4]"), "{e}");
        s.names = [Some(std::array::from_fn(|_| String::new())), None];
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("robots[0].goal_joint_names[0]") && e.contains("empty"),
            "{e}"
        );
    }

    #[test]
    fn decimation_keeps_the_ends_and_stays_within_the_tolerance() {
        // A smooth cosine sampled every second: q = 0.3 cos(t / 20).
        let leg: Vec<TimedState> = (0..300)
            .map(|k| {
                let t = k as f64;
                st(
                    k * 1_000_000_000,
                    0.3 * (t / 20.0).cos(),
                    -0.015 * (t / 20.0).sin(),
                )
            })
            .collect();
        let kept = decimate(&leg);
        assert!(kept.len() < 150, "{}", kept.len());
        assert_eq!(kept[0], leg[0]);
        assert_eq!(kept.last(), leg.last());
        // The true curve, independently: the deviation from the cosine itself at many times.
        let p = Played::exact(kept);
        let mut worst: f64 = 0.0;
        for i in 0..29_900 {
            let t = i as f64 * 0.01;
            let q = p.at(t * 1e9)[0][0];
            worst = worst.max((q - 0.3 * (t / 20.0).cos()).abs());
        }
        assert!(worst <= RESAMPLE_TOLERANCE_RAD, "{worst}");
    }

    #[test]
    fn the_checks_catch_what_the_controllers_refuse() {
        let s = GoalSettings {
            controller: Controller::Motoros2,
            shape: GoalShape::PerRobot,
            ..GoalSettings::default()
        };
        let states: Vec<TimedState> = (0..5)
            .map(|k| {
                st(
                    k * 100_000_000,
                    0.01 * k as f64,
                    if k == 0 || k == 4 { 0.0 } else { 0.1 },
                )
            })
            .collect();
        let goals = goal_messages(&s, &states);
        let names = s.goal_names(Some(Robot::Camera));
        assert!(check_goal(Controller::Motoros2, &names, &goals[0]).is_empty());
        let mut g = goals[0].clone();
        g.points[4].velocities[2] = 2e-3;
        g.header.stamp = Stamp::from_nanos(5);
        let issues = check_goal(Controller::Motoros2, &names, &g);
        assert!(
            issues
                .iter()
                .any(|i| i.contains("INIT_TRAJ_INVALID_ENDING_VELOCITY")),
            "{issues:?}"
        );
        assert!(
            issues.iter().any(|i| i.contains("header.stamp")),
            "{issues:?}"
        );
        let mut g = goals[0].clone();
        let p = g.points[1].clone();
        g.points = std::iter::repeat_n(p, 201).collect();
        let issues = check_goal(Controller::Motoros2, &names, &g);
        assert!(
            issues.iter().any(|i| i.contains("INIT_TRAJ_TOO_BIG")),
            "{issues:?}"
        );
        let mut g = goals[0].clone();
        g.joint_names[0] = "gp12_1/joint_s".into();
        assert!(!check_goal(Controller::Motoros2, &names, &g).is_empty());
        // The JTC refuses 1e-6 rad/s at the end, MotoROS2 does not.
        let mut g = goals[0].clone();
        g.points[4].velocities[0] = 1e-6;
        let jtc = check_goal(Controller::Ros2Control, &names, &g);
        assert!(jtc.iter().any(|i| i.contains("(JTC)")), "{jtc:?}");
    }
}
