//! Goals a controller accepts, on the default plan (the embedded mission in the embedded
//! facility): every goal of `--controller motoros2` (per robot and combined) passes MotoROS2's
//! goal checks and every goal of `--controller ros2-control` the joint_trajectory_controller's,
//! each checked here on the decoded messages by this file's own code (not the crate's
//! checker); the ramps start and end at rest exactly, join the leg's first and last samples
//! exactly and stay within the facility's speed and acceleration limits measured on the
//! written points; the resampled MotoROS2 goals stay within the stated bound of the samples;
//! `verify` refuses goals a controller would refuse; a bad acceleration key in a facility file
//! is an error naming it.

use raffaello_mapper::constraints::TimedState;
use raffaello_mapper::facility::{Facility, FacilityErrorKind};
use raffaello_mapper::plan::goals::{self, RESAMPLE_TOLERANCE_RAD};
use raffaello_mapper::plan::{self, Controller, GoalShape, JointTrajectory, Plan};
use raffaello_mapper::verify;

use crate::default_plan::{default_run, plan_for};

/// MotoROS2's duration in whole milliseconds (sec·1000 + nanosec/1e6, truncated).
fn millis(p: &plan::JointTrajectoryPoint) -> i64 {
    i64::from(p.time_from_start.sec) * 1000 + i64::from(p.time_from_start.nanosec / 1_000_000)
}

/// The checks both controllers share with the plan's contract, written out here.
fn rest_to_rest(g: &JointTrajectory, joints: usize) {
    assert_eq!(g.header.stamp.sec, 0);
    assert_eq!(g.header.stamp.nanosec, 0);
    assert_eq!(g.joint_names.len(), joints);
    let first = &g.points[0];
    let last = g.points.last().unwrap();
    assert_eq!(first.time_from_start.nanos(), 0);
    assert_eq!(first.velocities, vec![0.0; joints], "starts at rest");
    assert_eq!(last.velocities, vec![0.0; joints], "ends at rest");
    for (i, p) in g.points.iter().enumerate() {
        assert_eq!(p.positions.len(), joints);
        assert_eq!(p.velocities.len(), joints);
        assert!(p.accelerations.is_empty() && p.effort.is_empty());
        if i > 0 {
            assert!(p.time_from_start.nanos() > g.points[i - 1].time_from_start.nanos());
        }
    }
}

#[test]
fn motoros2_goals_pass_its_checks_per_robot_and_combined() {
    let legs = default_run().plan.legs.len();
    assert!(legs >= 10, "{legs} legs in the default plan");
    for shape in [GoalShape::PerRobot, GoalShape::Combined] {
        let p = plan_for(Controller::Motoros2, shape);
        let mut resampled = 0;
        let mut goals_seen = 0;
        for leg in &p.legs {
            for (k, g) in leg.goals.iter().enumerate() {
                goals_seen += 1;
                let t = &g.trajectory;
                let names: Vec<String> = match shape {
                    GoalShape::PerRobot => {
                        assert_eq!(g.topic, format!("/gp12_{}/joint_trajectory", k + 1));
                        (1..=6).map(|j| format!("joint_{j}")).collect()
                    }
                    GoalShape::Combined => {
                        assert_eq!(g.topic, "/yrc1000/joint_trajectory");
                        (1..=2)
                            .flat_map(|n| (1..=6).map(move |j| format!("group_{n}/joint_{j}")))
                            .collect()
                    }
                };
                assert_eq!(t.joint_names, names, "MotoROS2 default names, all groups");
                rest_to_rest(t, names.len());
                // MotoROS2: 2..=200 points, whole-millisecond times, 0 only first, increasing.
                assert!((2..=200).contains(&t.points.len()), "{}", t.points.len());
                for (i, pt) in t.points.iter().enumerate().skip(1) {
                    assert!(millis(pt) > millis(&t.points[i - 1]), "point {i}");
                }
                if t.points.len() < leg.samples.len() {
                    resampled += 1;
                }
                // The crate's checker agrees.
                let robot = match shape {
                    GoalShape::PerRobot => raffaello_mapper::facility::Robot::from_index(k),
                    GoalShape::Combined => None,
                };
                let s = &p.record.goals;
                assert!(
                    goals::check_goal(Controller::Motoros2, &s.goal_names(robot), t).is_empty()
                );
            }
        }
        assert_eq!(
            goals_seen,
            legs * if shape == GoalShape::Combined { 1 } else { 2 }
        );
        // The default plan has legs of more than 200 samples: the limit bites.
        assert!(resampled >= 2, "{resampled} resampled goals");
        let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
        let r = verify::verify_plan(&p, &f, 250.0).unwrap();
        assert!(
            r.ok(),
            "{:?} {:?}",
            r.goal_issues.first(),
            r.violations.first()
        );
        assert!(r.goal_deviation_rad <= RESAMPLE_TOLERANCE_RAD);
        eprintln!(
            "motoros2 {shape:?}: {goals_seen} goals, {resampled} resampled, largest deviation \
             {:.2e} rad",
            r.goal_deviation_rad
        );
    }
}

#[test]
fn ros2_control_goals_pass_the_jtc_checks_and_carry_every_sample() {
    let p = plan_for(Controller::Ros2Control, GoalShape::PerRobot);
    for leg in &p.legs {
        assert_eq!(leg.goals.len(), 2);
        for (r, g) in leg.goals.iter().enumerate() {
            let t = &g.trajectory;
            let names: Vec<String> = ["s", "l", "u", "r", "b", "t"]
                .iter()
                .map(|a| format!("gp12_{}/joint_{a}", r + 1))
                .collect();
            assert_eq!(t.joint_names, names);
            rest_to_rest(t, 6);
            // JTC: last velocity within f32 epsilon (here exactly 0), stamp 0 (play now).
            assert!(t
                .points
                .last()
                .unwrap()
                .velocities
                .iter()
                .all(|v| v.abs() <= f32::EPSILON as f64));
            // Every sample of the leg is a goal point, at its own plan time.
            let at: Vec<(u64, &plan::JointTrajectoryPoint)> = t
                .points
                .iter()
                .map(|pt| (g.start_ns + pt.time_from_start.nanos(), pt))
                .collect();
            for s in &leg.samples {
                let (_, pt) = at
                    .iter()
                    .find(|(ns, _)| *ns == s.ns)
                    .expect("sample in goal");
                assert_eq!(pt.positions, s.q[r].to_vec());
                assert_eq!(pt.velocities, s.qdot[r].to_vec());
            }
        }
    }
}

/// Both robots' goal points of a leg as timed states (per-robot goals).
fn goal_states(leg: &plan::ReadLeg) -> Vec<TimedState> {
    let [a, b] = [&leg.goals[0], &leg.goals[1]];
    a.trajectory
        .points
        .iter()
        .zip(&b.trajectory.points)
        .map(|(pa, pb)| {
            let j = |v: &[f64]| -> [f64; 6] { std::array::from_fn(|k| v[k]) };
            TimedState {
                ns: a.start_ns + pa.time_from_start.nanos(),
                q: [j(&pa.positions), j(&pb.positions)],
                qdot: [j(&pa.velocities), j(&pb.velocities)],
            }
        })
        .collect()
}

#[test]
fn ramps_rest_join_exactly_and_stay_within_speed_and_acceleration_limits() {
    let p = plan_for(Controller::Ros2Control, GoalShape::PerRobot);
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let mut peak_accel: f64 = 0.0;
    let mut ramp_time: f64 = 0.0;
    for leg in &p.legs {
        let states = goal_states(leg);
        let (first, last) = (leg.samples[0], *leg.samples.last().unwrap());
        let i0 = states.iter().position(|s| s.ns == first.ns).unwrap();
        let i1 = states.iter().position(|s| s.ns == last.ns).unwrap();
        assert_eq!(states[i0], first, "ramp-in joins the first sample exactly");
        assert_eq!(states[i1], last, "ramp-out joins the last sample exactly");
        assert!(i0 >= 1 && i1 + 1 < states.len(), "both ramps present");
        assert_eq!(states[0].qdot, [[0.0; 6]; 2]);
        assert_eq!(states.last().unwrap().qdot, [[0.0; 6]; 2]);
        ramp_time = ramp_time.max((first.ns - states[0].ns) as f64 * 1e-9);
        for ramp in [&states[..=i0], &states[i1..]] {
            for w in ramp.windows(2) {
                let h = (w[1].ns - w[0].ns) as f64 * 1e-9;
                for r in 0..2 {
                    let lim = &f.robots[r];
                    for j in 0..6 {
                        // q(s) = a + b s + c s² + d s³ through (p0, v0) → (p1, v1) over h.
                        let (p0, v0, p1, v1) =
                            (w[0].q[r][j], w[0].qdot[r][j], w[1].q[r][j], w[1].qdot[r][j]);
                        let c = (3.0 * (p1 - p0) / h - 2.0 * v0 - v1) / h;
                        let d = (2.0 * (p0 - p1) / h + v0 + v1) / (h * h);
                        // Acceleration 2c + 6ds is linear: largest at an end.
                        let acc = (2.0 * c).abs().max((2.0 * c + 6.0 * d * h).abs());
                        assert!(acc <= lim.accel_rad_s2[j], "accel {acc} joint {j}");
                        peak_accel = peak_accel.max(acc / lim.accel_rad_s2[j]);
                        // Speed v0 + 2cs + 3ds²: ends and the vertex.
                        let mut v: f64 = v0.abs().max(v1.abs());
                        if d != 0.0 {
                            let s = -c / (3.0 * d);
                            if s > 0.0 && s < h {
                                v = v.max((v0 + 2.0 * c * s + 3.0 * d * s * s).abs());
                            }
                        }
                        assert!(v <= lim.speed_rad_s[j], "speed {v} joint {j}");
                    }
                }
            }
        }
    }
    assert!(peak_accel > 0.0 && peak_accel <= 1.0, "{peak_accel}");
    // Short ramps: a few seconds at most, well inside the 10 s gap.
    assert!(ramp_time <= 5.0, "{ramp_time}");
    assert_eq!(p.record.leg_gap_s, 10.0);
    assert_eq!(p.record.leg_gap_requested_s, None);
}

/// Cubic Hermite through `pts` (times ns as f64) at `t`, joint `j` of robot `r`.
fn hermite(pts: &[(f64, TimedState)], t: f64, r: usize, j: usize) -> f64 {
    let k = pts
        .partition_point(|(x, _)| *x <= t)
        .clamp(1, pts.len() - 1);
    let ((ta, a), (tb, b)) = (&pts[k - 1], &pts[k]);
    let h = (tb - ta) * 1e-9;
    let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * a.q[r][j]
        + (s3 - 2.0 * s2 + s) * h * a.qdot[r][j]
        + (-2.0 * s3 + 3.0 * s2) * b.q[r][j]
        + (s3 - s2) * h * b.qdot[r][j]
}

#[test]
fn resampled_goals_stay_within_the_stated_bound_of_the_samples() {
    let p = plan_for(Controller::Motoros2, GoalShape::PerRobot);
    let mut worst: f64 = 0.0;
    for leg in &p.legs {
        let t0 = leg.goals[0].start_ns as f64;
        // MotoROS2 plays each point at its whole milliseconds.
        let goal: Vec<(f64, TimedState)> = goal_states(leg)
            .into_iter()
            .zip(&leg.goals[0].trajectory.points)
            .map(|(s, pt)| (t0 + millis(pt) as f64 * 1e6, s))
            .collect();
        let samples: Vec<(f64, TimedState)> =
            leg.samples.iter().map(|s| (s.ns as f64, *s)).collect();
        for w in samples.windows(2) {
            for i in 0..4 {
                let t = w[0].0 + (w[1].0 - w[0].0) * i as f64 / 4.0;
                for r in 0..2 {
                    for j in 0..6 {
                        let d = hermite(&goal, t, r, j) - hermite(&samples, t, r, j);
                        worst = worst.max(d.abs());
                    }
                }
            }
        }
    }
    assert!(worst <= RESAMPLE_TOLERANCE_RAD, "{worst}");
    assert!(worst > 0.0, "some goal is resampled");
    eprintln!("largest deviation of the played MotoROS2 goals: {worst:.2e} rad");
}

#[test]
fn verify_refuses_goals_a_controller_would_refuse() {
    let p = plan_for(Controller::Motoros2, GoalShape::PerRobot);
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let issues = |p: &Plan| verify::verify_plan(p, &f, 50.0).unwrap().goal_issues;
    assert!(issues(&p).is_empty());
    // A last point still moving (MotoROS2 allows 1e-3 rad/s; the plan's contract is 0).
    let mut bad = p.clone();
    let pts = &mut bad.legs[2].goals[1].trajectory.points;
    pts.last_mut().unwrap().velocities[3] = 2e-3;
    let i = issues(&bad);
    assert!(
        i.iter()
            .any(|g| g.what.contains("INIT_TRAJ_INVALID_ENDING_VELOCITY")),
        "{i:?}"
    );
    assert!(i.iter().all(|g| g.leg == bad.legs[2].record.summary.id));
    // A stamp: the JTC would read it as an absolute start time.
    let mut bad = p.clone();
    bad.legs[0].goals[0].trajectory.header.stamp = plan::Stamp::from_nanos(530_000_000_000);
    assert!(issues(&bad).iter().any(|g| g.what.contains("header.stamp")));
    // The ros2-control goals (every sample) are too long for MotoROS2.
    let mut long = plan_for(Controller::Ros2Control, GoalShape::PerRobot);
    long.record.goals.controller = Controller::Motoros2;
    let i = issues(&long);
    assert!(
        i.iter().any(|g| g.what.contains("INIT_TRAJ_TOO_BIG")),
        "{i:?}"
    );
    // A goal point moved off the verified motion by 1e-3 rad.
    let mut bad = p.clone();
    let pts = &mut bad.legs[1].goals[0].trajectory.points;
    let mid = pts.len() / 2;
    pts[mid].positions[0] += 1e-3;
    assert!(issues(&bad).iter().any(|g| g.what.contains("deviates")));
}

#[test]
fn a_bad_acceleration_key_is_an_error_naming_it_and_a_missing_one_takes_the_default() {
    let f = Facility::raffaello();
    let text = f.to_toml();
    assert!(
        text.contains("accel_rad_s2 = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]"),
        "{text}"
    );
    assert_eq!(Facility::from_toml_str(&text, "t").unwrap(), f);
    // The second robot's U axis at -1 rad/s².
    let second = text.rfind("accel_rad_s2 = ").unwrap();
    let end = second + text[second..].find('\n').unwrap();
    let bad = format!(
        "{}accel_rad_s2 = [1.0, 1.0, -1.0, 2.0, 2.0, 2.0]{}",
        &text[..second],
        &text[end..]
    );
    let e = Facility::from_toml_str(&bad, "bad.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::Invalid, "{e}");
    assert_eq!(e.key(), "robots[1].accel_rad_s2[2]", "{e}");
    assert!(e.to_string().contains("robots[1].accel_rad_s2[2]"), "{e}");
    // Not a number.
    let bad = text.replacen("accel_rad_s2 = [1.0,", "accel_rad_s2 = [\"fast\",", 1);
    let e = Facility::from_toml_str(&bad, "bad.toml").unwrap_err();
    assert!(e.to_string().contains("accel_rad_s2"), "{e}");
    // Absent: the embedded values.
    let without: String = text
        .lines()
        .filter(|l| !l.starts_with("accel_rad_s2"))
        .map(|l| format!("{l}\n"))
        .collect();
    let g = Facility::from_toml_str(&without, "old.toml").unwrap();
    assert_eq!(g.robots[0].accel_rad_s2, f.robots[0].accel_rad_s2);
}
