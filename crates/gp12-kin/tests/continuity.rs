//! Continuity of the continuous IK branch along smooth Cartesian paths.
//!
//! "No jump larger than the path warrants": each joint step must match the first-order
//! prediction `J⁻¹ Δx` of the step (from the independent IVK), up to a second-order margin.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use gp12_kin::*;

fn twist_between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Vector6<f64> {
    let w = (b.rotation * a.rotation.inverse()).scaled_axis();
    let v = b.translation.vector - a.translation.vector;
    Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

#[test]
fn smooth_paths_give_smooth_joints() {
    let robot = mounted(Gp12::raffaello_2());
    let mut rng = rng(71);
    let mut done = 0;
    while done < 30 {
        let q0 = random_joints(&robot, &mut rng);
        if q0[4] < 0.3 {
            continue;
        }
        let start = fk(&robot, &q0).unwrap().t_g_ee;
        let dir = Vector3::new(0.3, -0.2, 0.1);
        let w = Vector3::new(-0.4, 0.3, 0.5);
        let pose = |t: f64| {
            Isometry3::from_parts(
                Translation3::from(start.translation.vector + dir * t),
                UnitQuaternion::from_scaled_axis(w * t) * start.rotation,
            )
        };
        let n = 400;
        // Start on the continuous branch itself (q0 may be a back or elbow-down solution).
        let mut prev = ik(
            &robot,
            &pose(0.0),
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: Some(q0),
            },
        )
        .unwrap()
        .q;
        let mut ok = true;
        let mut steps = Vec::new();
        for k in 1..=n {
            let (ta, tb) = ((k - 1) as f64 / n as f64, k as f64 / n as f64);
            let s = ik(
                &robot,
                &pose(tb),
                &IkRequest::Continuous {
                    branch: Branch::BPlusTMinus,
                    previous: Some(prev),
                },
            )
            .unwrap();
            let j = jacobian(&robot, &prev).unwrap();
            if s.reach_margin > -0.02 || j.svd(false, false).singular_values.min() < 0.03 {
                ok = false; // left the regular workspace: not a test of continuity
                break;
            }
            let pred = ivk(&robot, &prev, &twist_between(&pose(ta), &pose(tb)))
                .unwrap()
                .qdot;
            let unwrapped: Joints = core::array::from_fn(|i| prev[i] + pred[i]);
            if !robot.limits.contains(&unwrapped) {
                ok = false; // the path runs into a joint limit (R or T then wraps by 2π)
                break;
            }
            steps.push((prev, s.q, pred));
            prev = s.q;
        }
        if !ok {
            continue;
        }
        done += 1;
        for (a, b, pred) in steps {
            for i in 0..6 {
                let d = b[i] - a[i];
                assert!(
                    (d - pred[i]).abs() <= 0.05 * pred[i].abs() + 1e-4,
                    "joint {i}: step {d} vs predicted {}",
                    pred[i]
                );
            }
        }
    }
}

#[test]
fn t_unwraps_past_pi_and_stops_at_its_limit_turn() {
    // Spin the flange about its own z axis by 2.3 turns: only T moves, continuously, past ±π,
    // from +7 rad to −7.45 rad (T range ±455° = ±7.94 rad).
    let robot = Gp12::datasheet();
    let q0 = [0.2, 0.3, -0.1, 0.4, 0.8, 7.0];
    let start = fk(&robot, &q0).unwrap().t_g_ee;
    let n = 2000;
    let total = 2.3 * std::f64::consts::TAU;
    let mut prev = q0;
    for k in 1..=n {
        let a = total * k as f64 / n as f64;
        let t = start * Isometry3::rotation(Vector3::z() * a);
        let s = ik(
            &robot,
            &t,
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: Some(prev),
            },
        )
        .unwrap();
        for (i, (a, b)) in s.q.iter().zip(&q0).take(5).enumerate() {
            assert!((a - b).abs() < 1e-9, "joint {i} moved");
        }
        // z_flange = −(T axis), so a positive spin about z_flange is a negative T step.
        let step = total / n as f64;
        assert!(
            (s.q[5] - prev[5] + step).abs() < 1e-9,
            "{} -> {}",
            prev[5],
            s.q[5]
        );
        prev = s.q;
    }
    assert!((prev[5] - (q0[5] - total)).abs() < 1e-9);
    assert!(prev[5] < -std::f64::consts::TAU);
    // Going on would leave the ±455° range: the in-limit turn nearest previous is taken,
    // which is the documented (and only possible) 2π jump.
    let t = start * Isometry3::rotation(Vector3::z() * (total + 1.0));
    let s = ik(
        &robot,
        &t,
        &IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: Some(prev),
        },
    )
    .unwrap();
    assert!(s.q[5] >= robot.limits.lower[5]);
    assert!((s.q[5] - (prev[5] - 1.0 + std::f64::consts::TAU)).abs() < 1e-9);
}

#[test]
fn passing_through_the_wrist_singularity_keeps_r() {
    // Pose path whose θ5 goes exactly through 0 in the middle: at the singular sample θ4 is
    // held at its previous value, θ6 takes θ4 + θ6; no NaN anywhere.
    let robot = Gp12::datasheet();
    let mut prev = [0.1, 0.2, 0.1, 0.6, 0.02, -0.3];
    for k in -10i32..=10 {
        let q = [0.1, 0.2, 0.1, 0.6, 0.002 * k as f64, -0.3];
        let t = fk(&robot, &q).unwrap().t_g_ee;
        let s = ik(
            &robot,
            &t,
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: Some(prev),
            },
        )
        .unwrap();
        assert!(s.q.iter().all(|x| x.is_finite()));
        let (dp, dr) = pose_err(&fk(&robot, &s.q).unwrap().t_g_ee, &t);
        assert!(dp < 1e-9 && dr < 1e-9);
        if k == 0 {
            assert_eq!(s.singular, Some(Singularity::Wrist));
            assert_eq!(s.q[3], prev[3]);
        }
        prev = s.q;
    }
}
