//! Forward kinematics of the chain (eq. 2.1–2.2) and the geometric Jacobian (eq. 2.12–2.13).
//!
//! Rotations are kept as three column vectors and multiplied on the right by the sparse
//! elementary rotations, which is what makes FK and the Jacobian a few dozen flops.

use nalgebra::{
    Isometry3, Matrix3, Matrix6, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};

use crate::fastmath::sin_cos;
use crate::{Fk, Gp12, Joints, KinError};

/// A rotation matrix as its three columns.
pub(crate) type Cols = [Vector3<f64>; 3];

/// `R · R_y(β)` for `(c, s) = (cos β, sin β)`.
#[inline(always)]
pub(crate) fn post_ry(r: &Cols, c: f64, s: f64) -> Cols {
    [r[0] * c - r[2] * s, r[1], r[0] * s + r[2] * c]
}

/// `R · R_x(β)` for `(c, s) = (cos β, sin β)`.
#[inline(always)]
pub(crate) fn post_rx(r: &Cols, c: f64, s: f64) -> Cols {
    [r[0], r[1] * c + r[2] * s, r[2] * c - r[1] * s]
}

/// `R · R_J5/J6` with `R_J5/J6 = [[0,0,1],[0,-1,0],[1,0,0]]`.
#[inline(always)]
pub(crate) fn post_r56(r: &Cols) -> Cols {
    [r[2], -r[1], r[0]]
}

#[inline(always)]
pub(crate) fn to_matrix(r: &Cols) -> Matrix3<f64> {
    Matrix3::from_columns(r)
}

#[inline(always)]
fn v3(l: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(l[0], l[1], l[2])
}

/// Every joint frame of one configuration, in the base frame B.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chain {
    /// `R_B/Ji` for i = 1..6 (index i − 1).
    pub(crate) r: [Cols; 6],
    /// `ᴮp_Ji` for i = 1..6 (index i − 1), m.
    pub(crate) p: [Vector3<f64>; 6],
}

/// Chain of eq. 2.1 in B: `T_B/J6 = T_B/J1(θ1) T_J1/J2(θ2) … T_J5/J6(θ6)`.
#[inline(always)]
pub(crate) fn chain(links: &[[f64; 3]; 6], q: &Joints) -> Chain {
    let (s1, c1) = sin_cos(q[0]);
    let (s2, c2) = sin_cos(q[1]);
    let (s3, c3) = sin_cos(q[2]);
    let (s4, c4) = sin_cos(q[3]);
    let (s5, c5) = sin_cos(q[4]);
    let (s6, c6) = sin_cos(q[5]);
    // R_B/J1 = R_z(θ1).
    let r1: Cols = [
        Vector3::new(c1, s1, 0.0),
        Vector3::new(-s1, c1, 0.0),
        Vector3::z(),
    ];
    let r2 = post_ry(&r1, c2, s2); // R_y(θ2)
    let r3 = post_ry(&r2, c3, -s3); // R_y(−θ3)
    let r4 = post_rx(&r3, c4, -s4); // R_x(−θ4)
    let r5 = post_ry(&r4, c5, -s5); // R_y(−θ5)
    let r6 = post_r56(&post_rx(&r5, c6, -s6)); // R_x(−θ6) R_J5/J6
    let p1 = v3(&links[0]);
    let p2 = p1 + mul(&r1, &links[1]);
    let p3 = p2 + mul(&r2, &links[2]);
    let p4 = p3 + mul(&r3, &links[3]);
    let p5 = p4 + mul(&r4, &links[4]);
    let p6 = p5 + mul(&r5, &links[5]);
    Chain {
        r: [r1, r2, r3, r4, r5, r6],
        p: [p1, p2, p3, p4, p5, p6],
    }
}

/// `R · l` for a rotation stored by columns.
#[inline(always)]
pub(crate) fn mul(r: &Cols, l: &[f64; 3]) -> Vector3<f64> {
    r[0] * l[0] + r[1] * l[1] + r[2] * l[2]
}

/// True when every value is finite: `x·0` is 0 for finite x and NaN otherwise, so one
/// branch-free sum answers for the whole slice (and cannot overflow).
#[inline(always)]
pub(crate) fn all_finite(xs: &[f64]) -> bool {
    xs.iter().fold(0.0, |acc, x| acc + x * 0.0) == 0.0
}

#[inline(always)]
pub(crate) fn joints_finite(q: &Joints) -> bool {
    all_finite(q)
}

#[inline(always)]
pub(crate) fn isometry_finite(t: &Isometry3<f64>) -> bool {
    all_finite(t.translation.vector.as_slice()) && all_finite(t.rotation.coords.as_slice())
}

/// Checks the model's constant poses and offsets.
#[inline(always)]
pub(crate) fn model_finite(robot: &Gp12) -> bool {
    all_finite(robot.links.as_flattened())
        && isometry_finite(&robot.t_g_b)
        && isometry_finite(&robot.t_j6_ee)
}

pub(crate) fn fk(robot: &Gp12, q: &Joints) -> Result<Fk, KinError> {
    if !joints_finite(q) || !model_finite(robot) {
        return Err(KinError::NonFiniteInput);
    }
    let ch = chain(&robot.links, q);
    let r_g_b = robot.t_g_b.rotation.to_rotation_matrix().into_inner();
    let o_g_b = robot.t_g_b.translation.vector;
    let mut points = [Point3::origin(); 7];
    for (dst, p) in points.iter_mut().zip(ch.p.iter()) {
        *dst = Point3::from(r_g_b * p + o_g_b);
    }
    // T_G/EE = T_G/B T_B/J6 T_J6/EE (eq. 2.2), composed as matrices, one quaternion at the end.
    let r_g_j6 = r_g_b * to_matrix(&ch.r[5]);
    let p_ee = points[5].coords + r_g_j6 * robot.t_j6_ee.translation.vector;
    let r_g_ee = r_g_j6 * robot.t_j6_ee.rotation.to_rotation_matrix().into_inner();
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_g_ee));
    let t_g_ee = Isometry3::from_parts(Translation3::from(p_ee), rot);
    points[6] = Point3::from(p_ee);
    Ok(Fk { t_g_ee, points })
}

pub(crate) fn jacobian(robot: &Gp12, q: &Joints) -> Result<Matrix6<f64>, KinError> {
    if !joints_finite(q) || !model_finite(robot) {
        return Err(KinError::NonFiniteInput);
    }
    let ch = chain(&robot.links, q);
    // EE point in B: ᴮp_EE = ᴮp_J6 + R_B/J6 ᴶ⁶p_EE.
    let p_ee = ch.p[5] + to_matrix(&ch.r[5]) * robot.t_j6_ee.translation.vector;
    // Joint axes in B (eq. 2.13 list): z, R_B/J1 y, −R_B/J2 y, −R_B/J3 x, −R_B/J4 y, −R_B/J5 x.
    let w = [
        Vector3::z(),
        ch.r[0][1],
        -ch.r[1][1],
        -ch.r[2][0],
        -ch.r[3][1],
        -ch.r[4][0],
    ];
    let r_g_b = robot.t_g_b.rotation.to_rotation_matrix();
    let mut j = Matrix6::zeros();
    for (i, (wi, pi)) in w.iter().zip(ch.p.iter()).enumerate() {
        let v = wi.cross(&(p_ee - pi));
        let wg = r_g_b * wi;
        let vg = r_g_b * v;
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&wg);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&vg);
    }
    Ok(j)
}
