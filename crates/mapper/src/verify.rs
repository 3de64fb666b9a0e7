//! Plan verification: every leg of a decoded plan re-checked in its facility, at every sample
//! and in continuous time between samples at a controller rate
//! ([`crate::constraints::check_motion`]: limits, speeds, reach, floor, ceiling, walls,
//! robot–robot, lamp phase and lamp collision, and the step consistency of every joint).
//! Distances are parry's at the plan samples and closed-form between them
//! ([`crate::constraints::DistanceBackend`]), both behind a broad phase that skips only pairs
//! whose bounds prove they cannot be violated; most instants between samples are proved in
//! continuous time and only the rest are evaluated one by one.
//!
//! The leg solver runs the same check on every piece before it accepts it, so a plan of the
//! pieces [`crate::run::map`] puts in it passes here; this pass checks the encoded bytes
//! themselves.
//!
//! The goals are checked as written ([`check_goals`]): each passes the checks of the
//! controller the plan was shaped for ([`goals::check_goal`]), its ramps (the goal points
//! before the leg's first sample and after its last) pass the same [`check_motion`] as the
//! legs and stay within the facility's joint accelerations (the cubic Hermite segments through
//! the points, largest at their ends), the goal joins the leg's first and last samples
//! exactly, and the motion the controller plays through the goal points (MotoROS2 on whole
//! milliseconds) stays within [`goals::RESAMPLE_TOLERANCE_RAD`] of the verified motion through
//! the samples ([`goals::deviation`]).
//!
//! The transfers between legs are checked like the legs (`check_transfers`): the goals of each
//! gap, joined in order, start at rest exactly at the last point of the leg's goal (its
//! ramp-out) and end at rest exactly at the first point of the next leg's goal (its ramp-in);
//! they pass the controller's goal checks, the facility's accelerations, and [`check_motion`]
//! at the controller rate, with the mock-up face of the leg before up to the end of the
//! face-swap hold and with that of the leg after from its start (a hemisphere change without a
//! hold at rest is an issue). Their violations are [`VerifyReport::transfer_violations`].
//!
//! The goals' joint names recorded in the run record ([`GoalSettings::names`]) must be the
//! facility's `goal_joint_names` (the decoder already holds every goal to the recorded names).

use thiserror::Error;

use crate::constraints::{
    check_motion, CollisionModel, ConstraintError, Constraints, MotionViolation, TimedState,
};
use crate::facility::{Facility, Robot};
use crate::plan as goals_msg;
use crate::plan::goals::{self, GoalSettings, GoalShape};
use crate::plan::transfers::at_rest;
use crate::plan::{Plan, ReadGoal, ReadLeg};
use crate::session::ramp::hermite_segment_peak;

/// A violation in a plan leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanViolation {
    /// The plan leg id.
    pub leg: usize,
    /// The violation (its `t` is plan time, s).
    pub violation: MotionViolation,
}

/// The result of [`verify_plan`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerifyReport {
    /// Every violation, leg by leg in time order.
    pub violations: Vec<PlanViolation>,
    /// States checked (samples and controller-rate instants).
    pub states: usize,
    /// Of the instants between samples, those inside pieces proved in continuous time.
    pub proved_states: usize,
    /// Every way a goal is not what its controller accepts or not the verified motion.
    pub goal_issues: Vec<GoalIssue>,
    /// Largest deviation of a goal's played motion from the verified one, rad.
    pub goal_deviation_rad: f64,
    /// Goals checked.
    pub goals: usize,
    /// Every violation of a transfer (its `leg` the leg the transfer leads to), in time order.
    pub transfer_violations: Vec<PlanViolation>,
    /// Transfers checked.
    pub transfers: usize,
    /// Of [`VerifyReport::states`], those of the transfers.
    pub transfer_states: usize,
    /// Of [`VerifyReport::goal_issues`], those of the transfers (their goals, joins, holds
    /// and accelerations).
    pub transfer_goal_issues: usize,
}

/// A goal that its controller would refuse, or that does not play the verified motion.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalIssue {
    /// The plan leg id.
    pub leg: usize,
    /// The goal's topic.
    pub topic: String,
    /// What is wrong, in words.
    pub what: String,
}

impl VerifyReport {
    /// True when nothing is violated and every goal is accepted.
    pub fn ok(&self) -> bool {
        self.violations.is_empty()
            && self.goal_issues.is_empty()
            && self.transfer_violations.is_empty()
    }
}

/// Errors of [`verify_plan`].
#[derive(Clone, Debug, Error, PartialEq)]
pub enum VerifyError {
    /// The constraints could not be set up for a leg, or a state could not be evaluated.
    #[error("leg {leg}: {error}")]
    Leg {
        /// Plan leg id.
        leg: usize,
        /// What failed.
        error: ConstraintError,
    },
}

/// Checks every leg of `plan` in `facility` at `rate_hz` (see the module docs). The report is
/// the same for any thread count.
///
/// # Errors
/// [`VerifyError::Leg`] when a leg's constraints cannot be set up or a state is not finite.
pub fn verify_plan(
    plan: &Plan,
    facility: &Facility,
    rate_hz: f64,
) -> Result<VerifyReport, VerifyError> {
    let mut report = VerifyReport::default();
    // The goals carry the joint names of the facility they are verified in.
    for robot in Robot::BOTH {
        let (want, got) = (
            &facility.robots[robot].goal_joint_names,
            &plan.record.goals.names[robot],
        );
        if want != got {
            let say = |n: &Option<[String; 6]>| {
                n.as_ref()
                    .map_or_else(|| "the controller's".to_string(), |n| n.join(", "))
            };
            report.goal_issues.push(GoalIssue {
                leg: plan.legs.first().map_or(0, |l| l.record.summary.id),
                topic: String::new(),
                what: format!(
                    "GP12_{}'s goals carry the joint names {} but the facility's \
                     goal_joint_names are {}",
                    robot.number(),
                    say(got),
                    say(want)
                ),
            });
        }
    }
    for leg in &plan.legs {
        let id = leg.record.summary.id;
        let err = |error| VerifyError::Leg { leg: id, error };
        let h = leg.record.summary.hemisphere;
        let c = Constraints::new(facility, h, CollisionModel::default()).map_err(err)?;
        let r = check_motion(&c, &leg.samples, rate_hz).map_err(err)?;
        report.states += r.states;
        report.proved_states += r.proved_states;
        report.violations.extend(
            r.violations
                .into_iter()
                .map(|violation| PlanViolation { leg: id, violation }),
        );
        check_goals(&plan.record.goals, leg, facility, &c, rate_hz, &mut report).map_err(err)?;
    }
    check_transfers(plan, facility, rate_hz, &mut report)?;
    Ok(report)
}

/// The transfer checks of every gap (see the module docs), into `report`: goals accepted by
/// the controller, continuous from the rest at the end of the leg's goal (its ramp-out) to the
/// rest at the start of the next leg's goal (its ramp-in), at rest at both ends, times
/// increasing, [`check_motion`] with the face of the leg before up to the end of the face-swap
/// hold and with the face of the leg after from its start, and the facility's accelerations
/// on the Hermite segments. A plan whose run record lists no transfers has none to check; one
/// that lists them must have them all.
fn check_transfers(
    plan: &Plan,
    facility: &Facility,
    rate_hz: f64,
    report: &mut VerifyReport,
) -> Result<(), VerifyError> {
    let settings = &plan.record.goals;
    let records = &plan.record.transfers;
    let mut issue = |leg: usize, topic: &str, what: String| {
        report.transfer_goal_issues += 1;
        report.goal_issues.push(GoalIssue {
            leg,
            topic: topic.to_string(),
            what,
        })
    };
    if records.is_empty() {
        if !plan.transfers.is_empty() {
            issue(
                0,
                &plan.transfers[0].topic,
                "transfer goals but no transfer in the run record".into(),
            );
        }
        return Ok(());
    }
    if records.len() + 1 != plan.legs.len() {
        issue(
            0,
            "",
            format!(
                "{} transfers in the run record for {} legs",
                records.len(),
                plan.legs.len()
            ),
        );
        return Ok(());
    }
    let per_goal = match settings.shape {
        GoalShape::PerRobot => 2,
        GoalShape::Combined => 1,
    };
    let mut used = 0;
    let mut issues = Vec::new();
    let mut violations = Vec::new();
    for (k, rec) in records.iter().enumerate() {
        let (before, after) = (&plan.legs[k], &plan.legs[k + 1]);
        let id = after.record.summary.id;
        let mut push = |topic: &str, what: String| issues.push((id, topic.to_string(), what));
        let mut ignore = |_: &str, _: String| {};
        let (Some(b), Some(a)) = (
            goal_states(settings, &before.goals, &mut ignore),
            goal_states(settings, &after.goals, &mut ignore),
        ) else {
            // The legs' own checks say what is wrong with their goals.
            continue;
        };
        let (Some(&end), Some(&start)) = (b.last(), a.first()) else {
            continue;
        };
        let goals: Vec<&ReadGoal> = plan
            .transfers
            .iter()
            .filter(|g| g.start_ns >= end.ns && g.start_ns <= start.ns)
            .collect();
        used += goals.len();
        let topic = goals.first().map_or_else(String::new, |g| g.topic.clone());
        if rec.gap != k || rec.legs != [before.record.summary.id, id] {
            push(
                &topic,
                format!("the run record's transfer {k} names another gap"),
            );
        }
        if rec.hemispheres
            != [
                before.record.summary.hemisphere,
                after.record.summary.hemisphere,
            ]
        {
            push(
                &topic,
                "the transfer's faces are not the legs' hemispheres".into(),
            );
        }
        if goals.is_empty() || goals.len() % per_goal != 0 {
            push(
                &topic,
                format!("gap {k}: {} transfer goal messages", goals.len()),
            );
            continue;
        }
        let mut states: Vec<TimedState> = Vec::new();
        let mut whole = true;
        for part in goals.chunks(per_goal) {
            for (r, g) in part.iter().enumerate() {
                let robot = match settings.shape {
                    GoalShape::PerRobot => Robot::from_index(r),
                    GoalShape::Combined => None,
                };
                for what in goals::check_goal(
                    settings.controller,
                    &settings.goal_names(robot),
                    &g.trajectory,
                ) {
                    push(&g.topic, what);
                }
            }
            let part: Vec<ReadGoal> = part.iter().map(|g| (*g).clone()).collect();
            match goal_states(settings, &part, &mut push) {
                Some(s) => {
                    let skip = usize::from(states.last() == s.first() && !s.is_empty());
                    states.extend_from_slice(&s[skip..]);
                }
                None => whole = false,
            }
        }
        if !whole || states.is_empty() {
            continue;
        }
        report.transfers += 1;
        let (first, last) = (states[0], states[states.len() - 1]);
        // Position and time: a leg goal that does not end (start) at rest is the leg's issue;
        // the transfer's own rest is checked below.
        if (first.ns, first.q) != (end.ns, end.q) || (last.ns, last.q) != (start.ns, start.q) {
            push(
                &topic,
                format!(
                    "gap {k}: the transfer does not join the rest after leg {}'s ramp-out and \
                     the rest before leg {id}'s ramp-in exactly",
                    before.record.summary.id
                ),
            );
        }
        if !at_rest(&first) || !at_rest(&last) {
            push(
                &topic,
                format!("gap {k}: the transfer does not start and end at rest"),
            );
        }
        if states.windows(2).any(|w| w[1].ns <= w[0].ns) {
            push(&topic, format!("gap {k}: transfer times not increasing"));
            continue;
        }
        let [h0, h1] = rec.hemispheres;
        let mut sides: Vec<(crate::leg::Hemisphere, Vec<TimedState>)> = Vec::new();
        match rec.hold_ns {
            None if h0 == h1 => sides.push((h0, states.clone())),
            None => {
                push(
                    &topic,
                    format!("gap {k}: a hemisphere change without a face-swap hold"),
                );
                continue;
            }
            Some([s0, s1]) => {
                let (t0, t1) = (first.ns + s0, first.ns + s1);
                let i0 = states.iter().position(|s| s.ns == t0);
                let i1 = states.iter().position(|s| s.ns == t1);
                match (i0, i1) {
                    (Some(i0), Some(i1))
                        if i1 == i0 + 1
                            && at_rest(&states[i0])
                            && at_rest(&states[i1])
                            && states[i0].q == states[i1].q =>
                    {
                        sides.push((h0, states[..=i1].to_vec()));
                        sides.push((h1, states[i0..].to_vec()));
                    }
                    _ => {
                        push(&topic, format!("gap {k}: the face-swap hold is not a rest of both robots at one configuration"));
                        continue;
                    }
                }
            }
        }
        for (h, part) in sides {
            let err = |error| VerifyError::Leg { leg: id, error };
            let c = Constraints::new(facility, h, CollisionModel::default()).map_err(err)?;
            let r = check_motion(&c, &part, rate_hz).map_err(err)?;
            report.states += r.states;
            report.transfer_states += r.states;
            report.proved_states += r.proved_states;
            violations.extend(
                r.violations
                    .into_iter()
                    .map(|violation| PlanViolation { leg: id, violation }),
            );
        }
        let accel = facility.robots.clone().map(|r| r.accel_rad_s2);
        if let Some(what) = accel_excess(&states, &accel) {
            push(&topic, format!("gap {k}: transfer {what}"));
        }
    }
    if used != plan.transfers.len() {
        issues.push((
            0,
            plan.transfers[0].topic.clone(),
            format!(
                "{} transfer goal messages outside every gap",
                plan.transfers.len() - used
            ),
        ));
    }
    report.transfer_violations.extend(violations);
    report.transfer_goal_issues += issues.len();
    for (leg, topic, what) in issues {
        report.goal_issues.push(GoalIssue { leg, topic, what });
    }
    Ok(())
}

/// The timed states of a leg's goal(s) as written: both robots at each goal point, at plan
/// time; `None` (with the issue said) when per-robot goals disagree on their points or a goal
/// lacks a value.
fn goal_states(
    settings: &GoalSettings,
    goals: &[ReadGoal],
    issue: &mut dyn FnMut(&str, String),
) -> Option<Vec<TimedState>> {
    let joints = |v: &[f64], at: usize| -> Option<[f64; 6]> {
        v.get(at..at + 6).map(|s| std::array::from_fn(|j| s[j]))
    };
    let parts: Vec<(usize, usize, &goals_msg::JointTrajectory, u64)> = match settings.shape {
        GoalShape::PerRobot => goals
            .iter()
            .enumerate()
            .map(|(r, g)| (r, 0, &g.trajectory, g.start_ns))
            .collect(),
        GoalShape::Combined => goals
            .iter()
            .flat_map(|g| {
                [
                    (0, 0, &g.trajectory, g.start_ns),
                    (1, 6, &g.trajectory, g.start_ns),
                ]
            })
            .collect(),
    };
    if parts.len() != 2 {
        issue(
            "",
            format!("{} goal parts, expected both robots", parts.len()),
        );
        return None;
    }
    let (a, b) = (&parts[0], &parts[1]);
    if a.2.points.len() != b.2.points.len() || a.3 != b.3 {
        issue("", "the robots' goals differ in points or start".into());
        return None;
    }
    let mut out = Vec::with_capacity(a.2.points.len());
    for (pa, pb) in a.2.points.iter().zip(&b.2.points) {
        if pa.time_from_start != pb.time_from_start {
            issue("", "the robots' goal points are at different times".into());
            return None;
        }
        let (Some(q0), Some(v0), Some(q1), Some(v1)) = (
            joints(&pa.positions, a.1),
            joints(&pa.velocities, a.1),
            joints(&pb.positions, b.1),
            joints(&pb.velocities, b.1),
        ) else {
            issue("", "a goal point lacks positions or velocities".into());
            return None;
        };
        out.push(TimedState {
            ns: a.3 + pa.time_from_start.nanos(),
            q: [q0, q1],
            qdot: [v0, v1],
        });
    }
    Some(out)
}

/// The goal checks of one leg (see the module docs), into `report`.
///
/// # Errors
/// Kinematic errors of the ramp check.
pub fn check_goals(
    settings: &GoalSettings,
    leg: &ReadLeg,
    facility: &Facility,
    c: &Constraints,
    rate_hz: f64,
    report: &mut VerifyReport,
) -> Result<(), ConstraintError> {
    let id = leg.record.summary.id;
    let mut issues = Vec::new();
    let controller = settings.controller;
    let topic_of = |k: usize| {
        leg.goals
            .get(k)
            .map_or_else(String::new, |g| g.topic.clone())
    };
    for (k, g) in leg.goals.iter().enumerate() {
        let robot = match settings.shape {
            GoalShape::PerRobot => Robot::from_index(k),
            GoalShape::Combined => None,
        };
        let names = settings.goal_names(robot);
        for what in goals::check_goal(controller, &names, &g.trajectory) {
            issues.push((g.topic.clone(), what));
        }
    }
    report.goals += leg.goals.len();
    let states = {
        let mut push = |_: &str, what: String| issues.push((topic_of(0), what));
        goal_states(settings, &leg.goals, &mut push)
    };
    if let (Some(states), Some(first), Some(last)) =
        (states, leg.samples.first(), leg.samples.last())
    {
        let i0 = states.iter().position(|s| s.ns == first.ns);
        let i1 = states.iter().rposition(|s| s.ns == last.ns);
        match (i0, i1) {
            (Some(i0), Some(i1)) if states[i0] == *first && states[i1] == *last && i0 <= i1 => {
                let accel = facility.robots.clone().map(|r| r.accel_rad_s2);
                for ramp in [&states[..=i0], &states[i1..]] {
                    let r = check_motion(c, ramp, rate_hz)?;
                    report.states += r.states;
                    report.proved_states += r.proved_states;
                    report.violations.extend(
                        r.violations
                            .into_iter()
                            .map(|violation| PlanViolation { leg: id, violation }),
                    );
                    if let Some(what) = accel_excess(ramp, &accel) {
                        issues.push((topic_of(0), what));
                    }
                }
                let played = goals::played(controller, &states[i0..=i1]);
                let d = goals::deviation(&played, &leg.samples);
                report.goal_deviation_rad = report.goal_deviation_rad.max(d);
                if d > goals::RESAMPLE_TOLERANCE_RAD {
                    issues.push((
                        topic_of(0),
                        format!(
                            "the played motion deviates {d:.3e} rad from the verified one (bound \
                             {} rad)",
                            goals::RESAMPLE_TOLERANCE_RAD
                        ),
                    ));
                }
            }
            _ => issues.push((
                topic_of(0),
                "the goal does not pass exactly through the leg's first and last samples".into(),
            )),
        }
    }
    report
        .goal_issues
        .extend(issues.into_iter().map(|(topic, what)| GoalIssue {
            leg: id,
            topic,
            what,
        }));
    Ok(())
}

/// The first joint whose acceleration on the cubic Hermite segments through `ramp` exceeds
/// `accel` (rad/s², per robot and joint), in words.
fn accel_excess(ramp: &[TimedState], accel: &[[f64; 6]; 2]) -> Option<String> {
    ramp.windows(2).find_map(|w| {
        let h = w[1].ns.saturating_sub(w[0].ns) as f64 * 1e-9;
        let peak = hermite_segment_peak(h, (&w[0].q, &w[0].qdot), (&w[1].q, &w[1].qdot));
        (0..2)
            .flat_map(|r| (0..6).map(move |j| (r, j)))
            .find_map(|(r, j)| {
                let a = peak[r][j];
                // NaN counts as an excess.
                (a.is_nan() || a > accel[r][j]).then(|| {
                    format!(
                    "ramp at {:.3} s: GP12_{} joint {j} accelerates at {a:.3e} rad/s², limit {}",
                    w[0].t(),
                    r + 1,
                    accel[r][j]
                )
                })
            })
    })
}
