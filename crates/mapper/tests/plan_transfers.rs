//! Transfers in the default plan (the embedded mission in the embedded facility), read back
//! from the written bytes and checked here by this file's own code: one transfer per gap per
//! robot, each starting at rest exactly where and when the leg's goal (its ramp-out) ends and
//! ending at rest exactly where and when the next leg's goal (its ramp-in) starts; the gaps
//! with a face swap grew and hold 120 s at rest; the decoded plan verifies; MotoROS2 transfer
//! goals (per robot and combined) have at most 200 points and its joint names; a tampered
//! transfer (a point beyond a joint limit, a moved first point, a missing goal) is reported by
//! `verify`.

use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::{self, Controller, GoalShape, JointTrajectory, Plan, ReadGoal};
use raffaello_mapper::session::Route;
use raffaello_mapper::verify;

use crate::default_plan::plan_for;

/// A goal point at plan time: (ns, positions, velocities).
type Point = (u64, Vec<f64>, Vec<f64>);

fn points(g: &ReadGoal) -> Vec<Point> {
    g.trajectory
        .points
        .iter()
        .map(|p| {
            (
                g.start_ns + p.time_from_start.nanos(),
                p.positions.clone(),
                p.velocities.clone(),
            )
        })
        .collect()
}

fn rest_to_rest(g: &JointTrajectory, joints: usize) {
    assert_eq!((g.header.stamp.sec, g.header.stamp.nanosec), (0, 0));
    assert_eq!(g.joint_names.len(), joints);
    assert_eq!(g.points[0].time_from_start.nanos(), 0);
    assert_eq!(g.points[0].velocities, vec![0.0; joints], "starts at rest");
    assert_eq!(
        g.points.last().unwrap().velocities,
        vec![0.0; joints],
        "ends at rest"
    );
    for w in g.points.windows(2) {
        assert!(w[1].time_from_start.nanos() > w[0].time_from_start.nanos());
    }
}

/// The transfer goals of `topic` between the end of leg `k`'s goal on `leg_topic_index` and
/// the start of leg k + 1's.
fn gap_goals<'p>(p: &'p Plan, topic: &str, k: usize, r: usize) -> Vec<&'p ReadGoal> {
    let end = points(&p.legs[k].goals[r]).last().unwrap().0;
    let start = p.legs[k + 1].goals[r].start_ns;
    p.transfers
        .iter()
        .filter(|g| g.topic == topic && g.start_ns >= end && g.start_ns <= start)
        .collect()
}

#[test]
fn one_transfer_per_gap_joins_the_ramps_exactly_at_rest_and_the_plan_verifies() {
    let p = plan_for(Controller::Ros2Control, GoalShape::PerRobot);
    let gaps = p.legs.len() - 1;
    assert_eq!(gaps, 11);
    assert_eq!(p.record.transfers.len(), gaps);
    for r in 0..2 {
        let topic = plan::TRANSFER_TOPICS[r];
        assert_eq!(p.messages[topic] as usize, gaps, "{topic}");
        for k in 0..gaps {
            let g = gap_goals(&p, topic, k, r);
            assert_eq!(g.len(), 1, "gap {k} {topic}");
            rest_to_rest(&g[0].trajectory, 6);
            let t = points(g[0]);
            let before = points(&p.legs[k].goals[r]);
            let after = points(&p.legs[k + 1].goals[r]);
            // Exactly where and when the ramp-out ends and the ramp-in starts.
            assert_eq!(t.first(), before.last(), "gap {k} start {topic}");
            assert_eq!(t.last(), after.first(), "gap {k} end {topic}");
        }
    }
    let mut swaps = 0;
    for (k, rec) in p.record.transfers.iter().enumerate() {
        let (a, b) = (&p.legs[k].record, &p.legs[k + 1].record);
        assert_eq!(rec.legs, [a.summary.id, b.summary.id]);
        assert_eq!(
            rec.hemispheres,
            [a.summary.hemisphere, b.summary.hemisphere]
        );
        // The gap as written: last sample of leg k to the start (t = 0) of leg k + 1 (its first
        // sample is later when the ramp-in joins a sample further in).
        let written = b.start_ns - p.legs[k].samples.last().unwrap().ns;
        assert!(
            (written as f64 * 1e-9 - rec.gap_s).abs() < 1e-6,
            "gap {k}: {written} ns, record {} s",
            rec.gap_s
        );
        assert!(rec.gap_s >= p.record.leg_gap_s);
        if rec.hemispheres[0] != rec.hemispheres[1] {
            swaps += 1;
            assert!((rec.hold_s - 120.0).abs() < 1e-9, "{}", rec.hold_s);
            let [h0, h1] = rec.hold_ns.unwrap();
            assert_eq!(h1 - h0, 120_000_000_000);
            // Both robots rest at one configuration through the hold.
            for r in 0..2 {
                let g = gap_goals(&p, plan::TRANSFER_TOPICS[r], k, r);
                let t = points(g[0]);
                let t0 = t[0].0;
                let i = t.iter().position(|x| x.0 == t0 + h0).unwrap();
                assert_eq!(t[i + 1].0, t0 + h1);
                assert_eq!(t[i].1, t[i + 1].1);
                assert_eq!(t[i].2, vec![0.0; 6]);
                assert_eq!(t[i + 1].2, vec![0.0; 6]);
            }
            // The gap grew beyond the 10 s asked for.
            assert_eq!(rec.gap_requested_s, Some(p.record.leg_gap_s));
            assert!(rec.gap_s > rec.hold_s);
        } else {
            assert!(rec.hold_ns.is_none() && rec.hold_s == 0.0);
        }
    }
    assert_eq!(swaps, 2);
    // Every gap is found by a fixed route, no search: the face swaps go one robot at a time
    // or with both arms drawn in on each side of their holds.
    let routes: Vec<_> = p.record.transfers.iter().flat_map(|t| &t.routes).collect();
    assert!(
        !routes.iter().any(|r| matches!(r, Route::Searched { .. })),
        "{routes:?}"
    );
    assert!(routes.contains(&&Route::Retracted), "{routes:?}");
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let report = verify::verify_plan(&p, &f, 250.0).unwrap();
    assert!(report.ok(), "{:?}", report.goal_issues);
    assert_eq!(report.transfers, gaps);
}

#[test]
fn motoros2_transfer_goals_have_at_most_200_points_and_verify() {
    for shape in [GoalShape::PerRobot, GoalShape::Combined] {
        let p = plan_for(Controller::Motoros2, shape);
        let (topics, joints): (Vec<&str>, usize) = match shape {
            GoalShape::PerRobot => (plan::TRANSFER_TOPICS[..2].to_vec(), 6),
            GoalShape::Combined => (vec![plan::TRANSFER_TOPICS[2]], 12),
        };
        let mut n = 0;
        for g in &p.transfers {
            assert!(topics.contains(&g.topic.as_str()), "{}", g.topic);
            assert!(
                g.trajectory.points.len() <= 200,
                "{} points",
                g.trajectory.points.len()
            );
            rest_to_rest(&g.trajectory, joints);
            let want: Vec<String> = match shape {
                GoalShape::PerRobot => (1..=6).map(|j| format!("joint_{j}")).collect(),
                GoalShape::Combined => (1..=2)
                    .flat_map(|r| (1..=6).map(move |j| format!("group_{r}/joint_{j}")))
                    .collect(),
            };
            assert_eq!(g.trajectory.joint_names, want);
            n += 1;
        }
        // At least one goal per gap and robot; the face swaps are cut at their hold.
        assert!(n >= 11 * topics.len() + 2 * topics.len(), "{n} goals");
        let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
        let report = verify::verify_plan(&p, &f, 250.0).unwrap();
        assert!(report.ok(), "{shape:?}: {:?}", report.goal_issues);
        assert_eq!(report.transfers, 11);
    }
}

#[test]
fn verify_reports_a_tampered_transfer() {
    let p = plan_for(Controller::Ros2Control, GoalShape::PerRobot);
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let check = |p: &Plan| verify::verify_plan(p, &f, 50.0).unwrap();
    let clean = check(&p);
    assert!(clean.ok() && clean.transfer_violations.is_empty());
    let into = p.legs[2].record.summary.id;
    // A point of GP12_2's transfer in gap 1 moved beyond the S joint's limit (±180° and more
    // on any GP12): a violation of the transfer, at the leg it leads to.
    let mut bad = p.clone();
    let i = bad
        .transfers
        .iter()
        .position(|g| g.topic == plan::TRANSFER_TOPICS[1] && g.start_ns > p.legs[1].samples[0].ns)
        .unwrap();
    let pts = &mut bad.transfers[i].trajectory.points;
    let mid = pts.len() / 2;
    pts[mid].positions[0] = 4.0;
    let r = check(&bad);
    assert!(!r.ok());
    assert!(!r.transfer_violations.is_empty());
    assert!(r.transfer_violations.iter().all(|v| v.leg == into));
    assert!(
        r.transfer_violations.iter().any(|v| v
            .violation
            .check
            .label()
            .contains("joint upper GP12_2")),
        "{:?}",
        r.transfer_violations
    );
    // The first point moved by 1 mrad: the transfer no longer joins the ramp-out.
    let mut bad = p.clone();
    bad.transfers[i].trajectory.points[0].positions[2] += 1e-3;
    let r = check(&bad);
    assert!(
        r.goal_issues.iter().any(|g| g.what.contains("join")),
        "{:?}",
        r.goal_issues
    );
    // A transfer goal left out.
    let mut bad = p.clone();
    bad.transfers.remove(i);
    assert!(!check(&bad).ok());
}
