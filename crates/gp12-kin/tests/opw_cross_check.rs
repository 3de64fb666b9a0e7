//! Cross-check against an independent implementation: `rs-opw-kinematics` 3 (OPW solver of
//! Brandstötter et al.), configured for the GP12.
//!
//! # Mapping of the GP12 (Table 2.1) onto the OPW parameters
//!
//! OPW's chain at zero has the forearm pointing up (+z) with joint 4 about the forearm z axis;
//! ours has it horizontal (+x) with joint 4 about −x, and the U, R, B, T axes negative.
//!
//! | OPW | value | from Table 2.1 |
//! |-----|-------|----------------|
//! | `c1` | 0.450 m | `l1z + l2z` (J2 height) |
//! | `a1` | 0.155 m | `l2x` (shoulder offset) |
//! | `b`  | 0       | no lateral offset |
//! | `c2` | 0.614 m | `l3z` (upper arm) |
//! | `c3` | 0.640 m | `l4x + l5x` (forearm along the R axis) |
//! | `a2` | −0.200 m | `−l4z` (forearm offset, sign because OPW's forearm frame is ours turned by `R_y(π/2)`) |
//! | `c4` | 0.100 m | `l6x` (wrist centre to flange) |
//!
//! Joints: `q_opw = sign · θ − offset` with `sign_corrections = [1, 1, −1, −1, −1, −1]` and
//! `offsets = [0, 0, −π/2, 0, 0, 0]`, i.e. `q3_opw = π/2 − θ3`, `q4..6_opw = −θ4..6`.
//! Derivation: OPW's J3 frame is `R_B/J3 · R_y(π/2)`, and
//! `R_y(π/2) R_z(a) R_y(b) R_z(c) = R_x(a) R_y(b) R_x(c) R_y(π/2)`; so OPW's flange frame is
//! ours times `R_J5/J6ᵀ R_y(π/2) = R_z(π)`: `T_opw = T_B/J6 · R_z(π)` (same approach axis z,
//! x and y flipped).
//!
//! The sets are compared modulo 2π: OPW returns at most 8 principal-valued branches, we
//! return every in-limit 2π turn, so both are reduced to wrapped angles first, and OPW's
//! branches are kept when some 2π turn of them lies within the limits.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use gp12_kin::*;
use rs_opw_kinematics::glam::{DQuat, DVec3};
use rs_opw_kinematics::kinematic_traits::{Kinematics, Pose};
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

fn gp12_opw() -> OPWKinematics {
    OPWKinematics::new(Parameters {
        a1: 0.155,
        a2: -0.200,
        b: 0.0,
        c1: 0.450,
        c2: 0.614,
        c3: 0.640,
        c4: 0.100,
        offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0],
        sign_corrections: [1, 1, -1, -1, -1, -1],
        dof: 6,
    })
}

fn rz_pi() -> Isometry3<f64> {
    Isometry3::rotation(Vector3::z() * PI)
}

fn to_opw(t: &Isometry3<f64>) -> Pose {
    let t = t * rz_pi();
    let q = t.rotation.coords;
    let p = t.translation.vector;
    Pose::from_parts(
        DVec3::new(p.x, p.y, p.z),
        DQuat::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

fn from_opw(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    let rot =
        UnitQuaternion::from_quaternion(gp12_kin::nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        rot,
    ) * rz_pi().inverse()
}

fn wrap(x: f64) -> f64 {
    let y = x.rem_euclid(TAU);
    if y > PI {
        y - TAU
    } else {
        y
    }
}

fn wrapped(q: &Joints) -> Joints {
    q.map(wrap)
}

fn wrapped_dist(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap(x - y).abs())
        .fold(0.0, f64::max)
}

fn has_turn_in_limits(robot: &Gp12, q: &Joints) -> bool {
    (0..6).all(|i| {
        let (lo, hi) = (robot.limits.lower[i] - 1e-9, robot.limits.upper[i] + 1e-9);
        let k = ((lo - q[i]) / TAU).ceil();
        q[i] + k * TAU <= hi
    })
}

#[test]
fn forward_agrees_with_opw() {
    let robot = Gp12::datasheet();
    let opw = gp12_opw();
    let mut rng = rng(31);
    for _ in 0..20_000 {
        let q = random_joints(&robot, &mut rng);
        let ours = fk(&robot, &q).unwrap().t_g_ee;
        let theirs = from_opw(&opw.forward(&q));
        let (dp, dr) = pose_err(&ours, &theirs);
        assert!(dp < 1e-12 && dr < 1e-12, "{q:?}: {dp:e} m {dr:e} rad");
    }
}

#[test]
fn all_solutions_match_opw_modulo_2pi() {
    let robot = Gp12::datasheet();
    let opw = gp12_opw();
    let mut rng = rng(32);
    let mut compared = 0;
    let mut opw_branches = 0;
    for _ in 0..20_000 {
        let q = random_joints(&robot, &mut rng);
        // Stay away from the singular sets, where branch counts legitimately differ.
        let wc = fk(&robot, &q).unwrap().points[4];
        if q[4].sin().abs() < 1e-3 || wc.coords.xy().norm() < 1e-3 {
            continue;
        }
        let t = fk(&robot, &q).unwrap().t_g_ee;
        let ours = ik_all(&robot, &t).unwrap();
        let mut a: Vec<Joints> = Vec::new();
        for s in ours.iter() {
            let w = wrapped(s);
            if !a.iter().any(|x| wrapped_dist(x, &w) < 1e-9) {
                a.push(w);
            }
        }
        let theirs: Vec<Joints> = opw
            .inverse(&to_opw(&t))
            .into_iter()
            .filter(|s| s.iter().all(|x| x.is_finite()))
            .map(|s| wrapped(&s))
            .collect();
        // Every OPW branch is an exact solution of the same pose (checks the mapping).
        for s in &theirs {
            let (dp, dr) = pose_err(&fk(&robot, s).unwrap().t_g_ee, &t);
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "OPW branch {s:?} is not a solution: {dp:e} {dr:e}"
            );
        }
        opw_branches += theirs.len();
        let b: Vec<&Joints> = theirs
            .iter()
            .filter(|s| has_turn_in_limits(&robot, s))
            .collect();
        for x in &a {
            assert!(
                b.iter().any(|y| wrapped_dist(x, y) < 1e-7),
                "ours {x:?} missing from OPW {b:?}"
            );
        }
        for y in &b {
            assert!(
                a.iter().any(|x| wrapped_dist(x, y) < 1e-7),
                "OPW {y:?} missing from ours {a:?}"
            );
        }
        compared += 1;
    }
    assert!(compared > 19_000, "{compared}");
    // OPW returns all 8 branches when the pose is reachable by every arm branch.
    assert!(opw_branches >= 4 * compared, "{opw_branches}");
}
