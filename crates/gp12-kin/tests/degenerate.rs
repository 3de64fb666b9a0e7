//! Unreachable and degenerate inputs: documented results, never NaN, never a panic.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use gp12_kin::*;

const CONT: IkRequest = IkRequest::Continuous {
    branch: Branch::BPlusTMinus,
    previous: None,
};

fn d_max() -> f64 {
    0.614 + (0.64f64 * 0.64 + 0.2 * 0.2).sqrt()
}

fn d_min() -> f64 {
    ((0.64f64 * 0.64 + 0.2 * 0.2).sqrt() - 0.614).abs()
}

fn finite(q: &Joints) -> bool {
    q.iter().all(|x| x.is_finite())
}

/// A flange pose (no tool, B = G) whose wrist centre is at `wc`.
fn pose_with_wc(wc: Vector3<f64>, rot: UnitQuaternion<f64>) -> Isometry3<f64> {
    let z = rot * Vector3::z();
    Isometry3::from_parts(Translation3::from(wc + z * 0.1), rot)
}

#[test]
fn beyond_reach_gives_the_stretched_arm_pointing_at_the_target() {
    let robot = Gp12::datasheet();
    let mut rng = rng(81);
    for _ in 0..2_000 {
        let rot = random_rotation(&mut rng);
        let dir = Vector3::new(
            rand::Rng::gen_range(&mut rng, -1.0..1.0),
            rand::Rng::gen_range(&mut rng, -1.0..1.0),
            rand::Rng::gen_range(&mut rng, -1.0..1.0),
        );
        let wc = Vector3::new(0.0, 0.0, 0.45)
            + dir.normalize() * rand::Rng::gen_range(&mut rng, 1.5..5.0);
        let t = pose_with_wc(wc, rot);
        let s = ik(&robot, &t, &CONT).unwrap();
        assert!(finite(&s.q));
        let f = fk(&robot, &s.q).unwrap();
        // J2 depends on θ1; the margin is |J2 → WC| − maximum reach, > 0.
        let j2 = f.points[1].coords;
        assert!((s.reach_margin - ((wc - j2).norm() - d_max())).abs() < 1e-12);
        assert!(s.reach_margin > 0.0);
        // Stretched elbow, and the wrist centre on the ray J2 → target at maximum reach.
        let q3s = std::f64::consts::FRAC_PI_2 - 0.2f64.atan2(0.64);
        assert!((s.q[2] - q3s).abs() < 1e-7, "{}", s.q[2]);
        let reached = f.points[4].coords;
        let expect = j2 + (wc - j2).normalize() * d_max();
        assert!(
            (reached - expect).norm() < 1e-9,
            "{}",
            (reached - expect).norm()
        );
        // The orientation is still met.
        let (_, dr) = pose_err(&f.t_g_ee, &t);
        assert!(dr < 1e-9);
        // No exact solution: the all-solutions mode is empty and reports the margin (over
        // both arm branches, the front one is the nearer).
        let all = ik_all(&robot, &t).unwrap();
        assert!(all.is_empty() && (all.reach_margin - s.reach_margin).abs() < 1e-12);
        let n = ik(&robot, &t, &IkRequest::Nearest { previous: [0.0; 6] }).unwrap();
        assert!(finite(&n.q) && n.reach_margin > 0.0);
    }
}

#[test]
fn inside_minimum_reach_has_a_positive_margin() {
    // The wrist centre at J2 itself: inside the minimum reach |a − c| = 0.0565 m of the front
    // arm. The margin is max(d − d_max, d_min − d) = d_min − d > 0 for the front branch.
    let robot = Gp12::datasheet();
    let wc = Vector3::new(0.155, 0.0, 0.45 + 0.01);
    let t = pose_with_wc(wc, UnitQuaternion::identity());
    let s = ik(&robot, &t, &CONT).unwrap();
    assert!(finite(&s.q));
    assert!(
        (s.reach_margin - (d_min() - 0.01)).abs() < 1e-12,
        "{}",
        s.reach_margin
    );
    // The back arm reaches it (|J2' → WC| = 0.31 m): ik_all's margin is the best branch's.
    let all = ik_all(&robot, &t).unwrap();
    assert!(all.reach_margin < 0.0);
    for q in all.iter() {
        let (dp, dr) = pose_err(&fk(&robot, q).unwrap().t_g_ee, &t);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}

#[test]
fn wrist_centre_exactly_on_the_s_axis() {
    let robot = Gp12::datasheet();
    let wc = Vector3::new(0.0, 0.0, 1.3);
    let rot = UnitQuaternion::from_euler_angles(0.4, 0.5, 0.6);
    let t = pose_with_wc(wc, rot);
    for prev in [None, Some([0.8, 0.0, 0.0, 0.0, 0.0, 0.0])] {
        let s = ik(
            &robot,
            &t,
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: prev,
            },
        )
        .unwrap();
        assert_eq!(s.singular, Some(Singularity::Shoulder));
        assert_eq!(s.q[0], prev.map_or(0.0, |p| p[0]));
        let (dp, dr) = pose_err(&fk(&robot, &s.q).unwrap().t_g_ee, &t);
        assert!(dp < 1e-9 && dr < 1e-9, "{dp:e} {dr:e}");
    }
    let n = ik(
        &robot,
        &t,
        &IkRequest::Nearest {
            previous: [-0.7, 0.0, 0.0, 0.0, 0.3, 0.0],
        },
    )
    .unwrap();
    assert_eq!(n.singular, Some(Singularity::Shoulder));
    assert_eq!(n.q[0], -0.7);
    let all = ik_all(&robot, &t).unwrap();
    assert!(!all.is_empty());
    for q in all.iter() {
        assert_eq!(q[0], 0.0); // θ1 is free; the representative is 0 (π is beyond S limits)
        let (dp, dr) = pose_err(&fk(&robot, q).unwrap().t_g_ee, &t);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}

#[test]
fn wrist_singular_pose_keeps_previous_r() {
    let robot = mounted(Gp12::datasheet());
    let q = [0.3, 0.4, 0.2, -1.1, 0.0, 0.9];
    let t = fk(&robot, &q).unwrap().t_g_ee;
    for prev4 in [-2.0, 0.0, 1.5, 3.3] {
        let prev = [0.3, 0.4, 0.2, prev4, 0.1, 0.0];
        for branch in [Branch::BPlusTMinus, Branch::BMinus] {
            let s = ik(
                &robot,
                &t,
                &IkRequest::Continuous {
                    branch,
                    previous: Some(prev),
                },
            )
            .unwrap();
            assert_eq!(s.singular, Some(Singularity::Wrist));
            assert_eq!(s.q[3], prev4);
            assert!(s.q[4].abs() < 1e-9);
            // θ4 + θ6 is what the pose fixes.
            let sum = s.q[3] + s.q[5] - (q[3] + q[5]);
            assert!(
                (sum - std::f64::consts::TAU * (sum / std::f64::consts::TAU).round()).abs() < 1e-9
            );
            let (dp, dr) = pose_err(&fk(&robot, &s.q).unwrap().t_g_ee, &t);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
    // All-solutions mode: the singular branch (front, elbow-up) appears once per T turn with
    // the θ4 = 0 representative (its B± twins coincide); the other arm branches are regular.
    let all = ik_all(&robot, &t).unwrap();
    let singular: Vec<_> = all.iter().filter(|s| s[4].abs() < 1e-9).collect();
    assert!(!singular.is_empty() && singular.len() <= 3, "{singular:?}");
    assert!(singular.iter().all(|s| s[3] == 0.0));
}

#[test]
fn shoulder_and_wrist_singular_together_report_shoulder() {
    let robot = Gp12::datasheet();
    // Put the wrist centre on the S axis, then zero the wrist joints (WC does not move).
    let t = pose_with_wc(
        Vector3::new(0.0, 0.0, 1.2),
        UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
    );
    let mut q = ik(&robot, &t, &CONT).unwrap().q;
    q[3] = 0.0;
    q[4] = 0.0;
    q[5] = 0.0;
    let t = fk(&robot, &q).unwrap().t_g_ee;
    let s = ik(&robot, &t, &CONT).unwrap();
    assert_eq!(s.singular, Some(Singularity::Shoulder));
    assert!(s.q[4].abs() < 1e-9);
    let (dp, dr) = pose_err(&fk(&robot, &s.q).unwrap().t_g_ee, &t);
    assert!(dp < 1e-9 && dr < 1e-9);
}

#[test]
fn non_finite_inputs_are_errors() {
    let robot = Gp12::datasheet();
    let good = fk(&robot, &[0.1; 6]).unwrap().t_g_ee;
    let bad_t = Isometry3::from_parts(Translation3::new(f64::NAN, 0.0, 0.0), good.rotation);
    let bad_r = Isometry3::from_parts(
        good.translation,
        UnitQuaternion::new_unchecked(Quaternion::new(f64::INFINITY, 0.0, 0.0, 0.0)),
    );
    for t in [bad_t, bad_r] {
        assert_eq!(ik(&robot, &t, &CONT), Err(KinError::NonFiniteInput));
        assert_eq!(
            ik(&robot, &t, &IkRequest::Nearest { previous: [0.0; 6] }),
            Err(KinError::NonFiniteInput)
        );
        assert!(matches!(ik_all(&robot, &t), Err(KinError::NonFiniteInput)));
    }
    let nan_prev = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0];
    assert_eq!(
        ik(
            &robot,
            &good,
            &IkRequest::Continuous {
                branch: Branch::BMinus,
                previous: Some(nan_prev)
            }
        ),
        Err(KinError::NonFiniteInput)
    );
    assert_eq!(
        ik(&robot, &good, &IkRequest::Nearest { previous: nan_prev }),
        Err(KinError::NonFiniteInput)
    );
    assert_eq!(fk(&robot, &nan_prev), Err(KinError::NonFiniteInput));
    let bad_base = robot.with_base(bad_t);
    assert_eq!(fk(&bad_base, &[0.0; 6]), Err(KinError::NonFiniteInput));
    assert_eq!(ik(&bad_base, &good, &CONT), Err(KinError::NonFiniteInput));
    let mut bad_links = robot;
    bad_links.links[2][2] = f64::NAN;
    assert_eq!(ik(&bad_links, &good, &CONT), Err(KinError::NonFiniteInput));
    assert!(KinError::NonFiniteInput.to_string().contains("non-finite"));
}

#[test]
fn unsupported_link_structure_is_an_error() {
    let mut robot = Gp12::datasheet();
    robot.links[3][1] = 0.01; // lateral forearm offset: not a GP12
    let t = fk(&robot, &[0.0; 6]).unwrap().t_g_ee;
    assert_eq!(ik(&robot, &t, &CONT), Err(KinError::UnsupportedGeometry));
}

#[test]
fn absurd_magnitudes_do_not_produce_nan() {
    let robot = Gp12::datasheet();
    for x in [1e300, -1e300, 1e-300, 0.0] {
        let t = Isometry3::from_parts(Translation3::new(x, x, x), UnitQuaternion::identity());
        let s = ik(&robot, &t, &CONT).unwrap();
        assert!(finite(&s.q) && !s.reach_margin.is_nan(), "{x}: {s:?}");
        let n = ik(&robot, &t, &IkRequest::Nearest { previous: [0.0; 6] }).unwrap();
        assert!(finite(&n.q));
        let _ = ik_all(&robot, &t).unwrap();
    }
    // Huge (finite) joint angles are fine for FK and the Jacobian.
    let q = [1e300, -1e300, 1e10, 3e8, -7e12, 1e200];
    let f = fk(&robot, &q).unwrap();
    assert!(f
        .points
        .iter()
        .all(|p: &Point3<f64>| p.coords.iter().all(|x| x.is_finite())));
    assert!(jacobian(&robot, &q).unwrap().iter().all(|x| x.is_finite()));
    let m = manipulability(&jacobian(&robot, &q).unwrap());
    assert!(m.angular.iter().chain(&m.linear).all(|x| !x.is_nan()));
}
