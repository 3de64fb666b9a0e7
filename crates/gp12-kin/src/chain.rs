//! Forward kinematics of the chain (eq. 2.1–2.2) and the geometric Jacobian (eq. 2.12–2.13).
//!
//! Fast path. Joints 2, 3 and 5 are parallel (±y), so after θ1 the arm is planar: with the
//! GP12 link structure (no lateral offsets in `l2..l4`, `l5` and `l6` along x) every point up
//! to the wrist centre lies in the xz plane of J1, and the joint frames in J1 are
//! `R_J1/J3 = R_y(φ)` (φ = θ2 − θ3), `R_J1/J4 = R_y(φ) R_x(−θ4)`, `R_J1/J5 = R_J1/J4 R_y(−θ5)`,
//! written out entry by entry from the sines and cosines. The only frame rotated into G is
//! `R_G/J1 = R_G/B R_z(θ1)`, built from the quaternion `q_G/B ⊗ q_z(θ1)`; the EE orientation
//! is the quaternion product `q_G/B ⊗ q_z(θ1) ⊗ q_y(φ) ⊗ q_x(−θ4) ⊗ q_y(−θ5) ⊗ q_x(−θ6) ⊗
//! q_J5/J6 ⊗ q_J6/EE` of half-angle elementary quaternions (no matrix → quaternion
//! conversion). Full-angle sines and cosines come from the half angles by the double-angle
//! formulas, so FK needs six `sin_cos`.
//!
//! Any other link structure goes through [`chain`], the generic product of elementary
//! rotations in B (also the reference the fast path is unit-tested against).
//!
//! Input checks. NaN and ±∞ propagate through `+`, `−`, `×` (∞·0 = NaN, ∞ − ∞ = NaN), and
//! every input of the fast path reaches the EE point or the EE quaternion through those
//! operations only, so a finite EE pose proves every input finite; the full input scan runs
//! only when the result is not finite (to tell a non-finite input from an overflow).

use nalgebra::{
    Isometry3, Matrix3, Matrix6, Point3, Quaternion, Rotation3, Translation3, UnitQuaternion,
    Vector3,
};

use crate::fastmath::{all_fast, sin_cos, sin_cos_f2, F2};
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

/// Chain of eq. 2.1 in B: `T_B/J6 = T_B/J1(θ1) T_J1/J2(θ2) … T_J5/J6(θ6)`, any link offsets.
#[inline]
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
/// branch-free sum answers for the whole slice (and cannot overflow). Four independent
/// partial sums keep the dependency chain short.
#[inline(always)]
pub(crate) fn all_finite(xs: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = xs.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    for (k, x) in chunks.remainder().iter().enumerate() {
        acc[k] += x * 0.0;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0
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

/// True when the links have the GP12 structure of the fast path: `l1` on the S axis, zero y
/// in `l2`, `l3`, `l4`, and `l5`, `l6` along x (the closed-form IK needs all but the first).
/// Exact zeros only (either sign), tested on the bit patterns.
#[inline(always)]
pub(crate) fn planar_links(l: &[[f64; 3]; 6]) -> bool {
    let bits = l[0][0].to_bits()
        | l[0][1].to_bits()
        | l[1][1].to_bits()
        | l[2][1].to_bits()
        | l[3][1].to_bits()
        | l[4][1].to_bits()
        | l[4][2].to_bits()
        | l[5][1].to_bits()
        | l[5][2].to_bits();
    bits << 1 == 0
}

/// A quaternion `w + xi + yj + zk` as `[w, x, y, z]`.
pub(crate) type Quat = [f64; 4];

#[inline(always)]
pub(crate) fn quat_of(q: &UnitQuaternion<f64>) -> Quat {
    let c = &q.coords;
    [c[3], c[0], c[1], c[2]]
}

/// Hamilton product `a ⊗ b`.
#[inline(always)]
pub(crate) fn qmul(a: &Quat, b: &Quat) -> Quat {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// `a ⊗ (c + s·k)`.
#[inline(always)]
pub(crate) fn qmul_z(a: &Quat, c: f64, s: f64) -> Quat {
    let [w, x, y, z] = *a;
    [w * c - z * s, x * c + y * s, y * c - x * s, w * s + z * c]
}

/// Columns of the rotation matrix of a unit quaternion, in the homogeneous form
/// (`w² + x² − y² − z²` rather than `1 − 2(y² + z²)`): a quaternion off unit norm by δ then
/// gives `(1 + δ)·R`, a scaled rotation, instead of a sheared one. The IK depends on this: at
/// the wrist singularity θ4 + θ6 comes from the small entries of `R_B/J3ᵀ R_B/J6`, and a shear
/// of a few ulp there costs 10× in the round trip.
#[inline(always)]
pub(crate) fn quat_cols(q: &Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = *q;
    let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
    let (x2, y2) = (x + x, y + y);
    let (xy, xz, yz) = (x2 * y, x2 * z, y2 * z);
    let (wx, wy, wz) = (w * x2, w * y2, (w + w) * z);
    let (d0, d1) = (ww - yy, xx - zz);
    [
        [d0 + d1, xy + wz, xz - wy],
        [xy - wz, (ww - xx) + (yy - zz), yz + wx],
        [xz + wy, yz - wx, d0 - d1],
    ]
}

/// `q v q*` for a unit quaternion: `v + w t + u × t` with `t = 2 u × v`.
#[inline(always)]
pub(crate) fn quat_rotate(q: &Quat, v: &[f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = *q;
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

/// `o + a·c0 + b·c2` (an in-plane J1 vector rotated into G and offset).
#[inline(always)]
fn plane(o: &[f64; 3], g: &[[f64; 3]; 3], a: f64, b: f64) -> [f64; 3] {
    [
        o[0] + a * g[0][0] + b * g[2][0],
        o[1] + a * g[0][1] + b * g[2][1],
        o[2] + a * g[0][2] + b * g[2][2],
    ]
}

/// `o + R v` for `R` stored by columns.
#[inline(always)]
fn affine(o: &[f64; 3], g: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        o[0] + v[0] * g[0][0] + v[1] * g[1][0] + v[2] * g[2][0],
        o[1] + v[0] * g[0][1] + v[1] * g[1][1] + v[2] * g[2][1],
        o[2] + v[0] * g[0][2] + v[1] * g[1][2] + v[2] * g[2][2],
    ]
}

/// The planar arm in the J1 frame: everything FK and the Jacobian share.
///
/// Points are relative to the B origin, in the axes of J1 (`R_z(θ1)ᵀ` of B vectors); J1..J5
/// lie in its xz plane (`l1` is on the S axis, see [`planar_links`]).
#[derive(Clone, Copy, Debug)]
struct Arm {
    /// Columns of `R_G/J1`.
    g: [[f64; 3]; 3],
    /// In-plane `(x, z)` of J1..J5.
    a: [[f64; 2]; 5],
    /// J6 origin (3D, relative to the B origin, J1 axes).
    a6: [f64; 3],
    /// `R_J1/J5 e_x`.
    x5: [f64; 3],
}

/// The arm part of the fast path from `q_G/J1` and the full-angle `(sin, cos)` of θ2,
/// φ = θ2 − θ3, θ4, θ5.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn arm(
    robot: &Gp12,
    q_g1: Quat,
    s2: f64,
    c2: f64,
    sp: f64,
    cp: f64,
    s4: f64,
    c4: f64,
    s5: f64,
    c5: f64,
) -> Arm {
    let l = &robot.links;
    let g = quat_cols(&q_g1);
    // R_y(β) [x, 0, z] = [c x + s z, 0, −s x + c z].
    let a1 = [0.0, l[0][2]];
    let a2 = [l[1][0], a1[1] + l[1][2]];
    let a3 = [
        a2[0] + (c2 * l[2][0] + s2 * l[2][2]),
        a2[1] + (c2 * l[2][2] - s2 * l[2][0]),
    ];
    let a4 = [
        a3[0] + (cp * l[3][0] + sp * l[3][2]),
        a3[1] + (cp * l[3][2] - sp * l[3][0]),
    ];
    let a5 = [a4[0] + l[4][0] * cp, a4[1] - l[4][0] * sp];
    // R_J1/J5 e_x = R_y(φ) R_x(−θ4) [c5, 0, s5].
    let c4s5 = c4 * s5;
    let x5 = [cp * c5 + sp * c4s5, s4 * s5, cp * c4s5 - sp * c5];
    let a6 = [
        a5[0] + l[5][0] * x5[0],
        l[5][0] * x5[1],
        a5[1] + l[5][0] * x5[2],
    ];
    Arm {
        g,
        a: [a1, a2, a3, a4, a5],
        a6,
        x5,
    }
}

/// A quaternion as the lane pairs `(w, x)`, `(y, z)`.
#[derive(Clone, Copy, Debug)]
struct Q2(F2, F2);

/// Sign masks: flip the low lane, the high lane, both.
#[inline(always)]
fn masks() -> (F2, F2, F2) {
    (F2::new(-0.0, 0.0), F2::new(0.0, -0.0), F2::splat(-0.0))
}

impl Q2 {
    #[inline(always)]
    fn of(q: &UnitQuaternion<f64>) -> Self {
        let c = &q.coords;
        Q2(F2::new(c[3], c[0]), F2::new(c[1], c[2]))
    }
    /// `q ⊗ (c + s·i)`: `(w c − x s, x c + w s)`, `(y c + z s, z c − y s)`.
    #[inline(always)]
    fn mul_x(self, c: F2, s_ms: F2) -> Self {
        // s_ms = (−s, s)
        let Q2(a, b) = self;
        Q2(a * c + a.swap() * s_ms, b * c - b.swap() * s_ms)
    }
    /// `q ⊗ (c + s·j)`: `(w c − y s, x c − z s)`, `(y c + w s, z c + x s)`.
    #[inline(always)]
    fn mul_y(self, c: F2, s: F2) -> Self {
        let Q2(a, b) = self;
        Q2(a * c - b * s, b * c + a * s)
    }
    /// `q ⊗ (c + s·k)`: `(w c − z s, x c + y s)`, `(y c − x s, z c + w s)`.
    #[inline(always)]
    fn mul_z(self, c: F2, s_ms: F2) -> Self {
        // s_ms = (−s, s)
        let Q2(a, b) = self;
        Q2(a * c + b.swap() * s_ms, b * c + a.swap() * s_ms)
    }
    /// `q ⊗ (i + k)` (the `R_J5/J6` factor without its 1/√2).
    #[inline(always)]
    fn mul_56(self) -> Self {
        let Q2(a, b) = self;
        let (nl, _, _) = masks();
        Q2(
            a.swap().flip(nl) + b.swap().flip(nl),
            F2::hilo(b, a) - F2::hilo(a, b),
        )
    }
    /// The Hamilton product `self ⊗ t`, in the operation order of [`qmul`].
    #[inline(always)]
    fn mul(self, t: Q2) -> Self {
        let (nl, nh, nn) = masks();
        let Q2(a, b) = self;
        let (ta, tb) = (t.0, t.1);
        let (aw, ax) = (F2::lolo(a, a), F2::hihi(a, a));
        let (ay, az) = (F2::lolo(b, b), F2::hihi(b, b));
        let lo = ((aw * ta + ax * ta.swap().flip(nl)) + ay * tb.flip(nl)) + az * tb.swap().flip(nn);
        let hi = ((aw * tb + ax * tb.swap().flip(nl)) + ay * ta.flip(nh)) + az * ta.swap();
        Q2(lo, hi)
    }
    #[inline(always)]
    fn quat(self) -> Quat {
        [self.0.lo(), self.0.hi(), self.1.lo(), self.1.hi()]
    }
}

pub(crate) fn fk(robot: &Gp12, q: &Joints) -> Result<Fk, KinError> {
    if !planar_links(&robot.links) || !all_fast(q) {
        return fk_general(robot, q);
    }
    // Half angles of θ1, φ = θ2 − θ3, θ4, θ5, θ6 and the full θ2, two lanes at a time.
    let (s0, c0) = sin_cos_f2(F2::new(0.5 * q[0], q[1])); // (θ1/2, θ2)
    let (s1, c1) = sin_cos_f2(F2::new(0.5 * (q[1] - q[2]), 0.5 * q[3])); // (φ/2, θ4/2)
    let (s2, c2) = sin_cos_f2(F2::splat(0.5) * F2::new(q[4], q[5])); // (θ5/2, θ6/2)
                                                                     // Double angles (sin, cos) = (2 sh ch, (ch − sh)(ch + sh)) of (φ, θ4) and (θ5, θ6).
    let two = F2::splat(2.0);
    let (sd1, cd1) = (two * s1 * c1, (c1 - s1) * (c1 + s1));
    let (sd2, cd2) = (two * s2 * c2, (c2 - s2) * (c2 + s2));
    let (s2_, c2_) = (s0.hi(), c0.hi());
    let (sp, s4, cp, c4) = (sd1.lo(), sd1.hi(), cd1.lo(), cd1.hi());
    let (s5, c5) = (sd2.lo(), cd2.lo());
    // Orientation: q_G/J6 = q_G/J1 ⊗ q_y(φ) ⊗ q_x(−θ4) ⊗ q_y(−θ5) ⊗ q_x(−θ6) ⊗ q_J5/J6, with
    // q_J5/J6 = (i + k)/√2 (π about (x + z)/√2); the 1/√2 is folded into the θ6 factor.
    let (nl, _, nn) = masks();
    let splat_lo = |v: F2| F2::lolo(v, v);
    let splat_hi = |v: F2| F2::hihi(v, v);
    let q_gb = Q2::of(&robot.t_g_b.rotation);
    let q1 = q_gb.mul_z(splat_lo(c0), splat_lo(s0).flip(nl));
    let arm = arm(robot, q1.quat(), s2_, c2_, sp, cp, s4, c4, s5, c5);
    let qa = q1.mul_y(splat_lo(c1), splat_lo(s1));
    let qb = qa.mul_x(splat_hi(c1), splat_hi(s1).flip(nn).flip(nl)); // −θ4
    let qc = qb.mul_y(splat_lo(c2), splat_lo(s2).flip(nn)); // −θ5
    let h = F2::splat(core::f64::consts::FRAC_1_SQRT_2);
    let (c6h, s6h) = (h * splat_hi(c2), h * splat_hi(s2));
    let qd = qc.mul_x(c6h, s6h.flip(nn).flip(nl)); // −θ6, ×1/√2
    let q_g6 = qd.mul_56();
    let Q2(ea, eb) = q_g6.mul(Q2::of(&robot.t_j6_ee.rotation));
    // Canonical sign: w ≥ 0 (xor with the sign of w is the product by ±1).
    let sg = F2::lolo(ea, ea).and_sign();
    let (ea, eb) = (ea.flip(sg), eb.flip(sg));
    let (w, x, y, z) = (ea.lo(), ea.hi(), eb.lo(), eb.hi());
    let g = &arm.g;
    let o: [f64; 3] = robot.t_g_b.translation.vector.into();
    let o = &o;
    let p = |v: [f64; 3]| Point3::new(v[0], v[1], v[2]);
    let p6 = affine(o, g, &arm.a6);
    let t = quat_rotate(&q_g6.quat(), &robot.t_j6_ee.translation.vector.into());
    let pe = [p6[0] + t[0], p6[1] + t[1], p6[2] + t[2]];
    let sum =
        (pe[0] * 0.0 + pe[1] * 0.0) + (pe[2] * 0.0 + w * 0.0) + ((x * 0.0 + y * 0.0) + z * 0.0);
    if sum != 0.0 && (!joints_finite(q) || !model_finite(robot)) {
        return Err(KinError::NonFiniteInput);
    }
    let points = [
        p(plane(o, g, arm.a[0][0], arm.a[0][1])),
        p(plane(o, g, arm.a[1][0], arm.a[1][1])),
        p(plane(o, g, arm.a[2][0], arm.a[2][1])),
        p(plane(o, g, arm.a[3][0], arm.a[3][1])),
        p(plane(o, g, arm.a[4][0], arm.a[4][1])),
        p(p6),
        p(pe),
    ];
    let rot = UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z));
    let t_g_ee = Isometry3::from_parts(Translation3::new(pe[0], pe[1], pe[2]), rot);
    Ok(Fk { t_g_ee, points })
}

/// FK for any link offsets, through the generic chain.
#[inline(never)]
fn fk_general(robot: &Gp12, q: &Joints) -> Result<Fk, KinError> {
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
    // Same sign convention as the fast path: w ≥ 0.
    let rot = if rot.w < 0.0 {
        UnitQuaternion::new_unchecked(-rot.into_inner())
    } else {
        rot
    };
    let t_g_ee = Isometry3::from_parts(Translation3::from(p_ee), rot);
    points[6] = Point3::from(p_ee);
    Ok(Fk { t_g_ee, points })
}

pub(crate) fn jacobian(robot: &Gp12, q: &Joints) -> Result<Matrix6<f64>, KinError> {
    if !planar_links(&robot.links) || !all_fast(q) {
        return jacobian_general(robot, q);
    }
    let (s0, c0) = sin_cos_f2(F2::new(0.5 * q[0], q[1]));
    let (s1, c1) = sin_cos_f2(F2::new(q[1] - q[2], q[3]));
    let (s2v, c2v) = sin_cos_f2(F2::new(q[4], q[5]));
    let (sh1, s2, sp, s4, s5, s6) = (s0.lo(), s0.hi(), s1.lo(), s1.hi(), s2v.lo(), s2v.hi());
    let (ch1, c2, cp, c4, c5, c6) = (c0.lo(), c0.hi(), c1.lo(), c1.hi(), c2v.lo(), c2v.hi());
    let q_g1 = qmul_z(&quat_of(&robot.t_g_b.rotation), ch1, sh1);
    let arm = arm(robot, q_g1, s2, c2, sp, cp, s4, c4, s5, c5);
    let g = &arm.g;
    // In J1 axes: R_J1/J4 e_y = [−s4 sφ, c4, −s4 cφ]; R_J1/J5 e_z = −x4 s5 + z4 c5 with
    // x4 = [cφ, 0, −sφ], z4 = R_J1/J4 e_z = [c4 sφ, s4, c4 cφ].
    let y4 = [-s4 * sp, c4, -s4 * cp];
    let c4c5 = c4 * c5;
    let z5 = [sp * c4c5 - cp * s5, s4 * c5, cp * c4c5 + sp * s5];
    // R_J1/J6 t = z5 (tx c6 + ty s6) + y4 (tx s6 − ty c6) + x5 tz (R_J5/J6 and R_x(−θ6)).
    let t = &robot.t_j6_ee.translation.vector;
    let (u, v, w) = (t[0] * c6 + t[1] * s6, t[0] * s6 - t[1] * c6, t[2]);
    let x5 = &arm.x5;
    let e = [
        arm.a6[0] + (z5[0] * u + y4[0] * v + x5[0] * w),
        arm.a6[1] + (z5[1] * u + y4[1] * v + x5[1] * w),
        arm.a6[2] + (z5[2] * u + y4[2] * v + x5[2] * w),
    ];
    // EE point relative to each joint point, J1 axes (J1..J5 have y = 0).
    let dy = e[1];
    let dp = |k: usize| [e[0] - arm.a[k][0], e[2] - arm.a[k][1]];
    let (d1, d2, d3, d4, d5) = (dp(0), dp(1), dp(2), dp(3), dp(4));
    let d6 = [e[0] - arm.a6[0], e[1] - arm.a6[1], e[2] - arm.a6[2]];
    // Axes in J1: z, y, −y, −x4 = [−cφ, 0, sφ], −y4, −x5.
    let w4 = [-cp, 0.0, sp];
    let w5 = [-y4[0], -y4[1], -y4[2]];
    let w6 = [-x5[0], -x5[1], -x5[2]];
    let cross = |a: &[f64; 3], b: &[f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    // v_i = ω_i × (p_EE − p_i), J1 axes.
    let v1 = [-dy, d1[0], 0.0];
    let v2 = [d2[1], 0.0, -d2[0]];
    let v3 = [-d3[1], 0.0, d3[0]];
    let v4 = [-sp * dy, sp * d4[0] + cp * d4[1], -cp * dy];
    let v5 = cross(&w5, &[d5[0], dy, d5[1]]);
    let v6 = cross(&w6, &d6);
    let rot = |v: &[f64; 3]| affine(&[0.0; 3], g, v);
    let rot_xy = |a: f64, b: f64| {
        // R_G/J1 [a, b, 0]
        [
            a * g[0][0] + b * g[1][0],
            a * g[0][1] + b * g[1][1],
            a * g[0][2] + b * g[1][2],
        ]
    };
    let rot_xz = |a: f64, b: f64| plane(&[0.0; 3], g, a, b);
    let cols: [[f64; 3]; 12] = [
        g[2],
        rot_xy(v1[0], v1[1]),
        g[1],
        rot_xz(v2[0], v2[2]),
        [-g[1][0], -g[1][1], -g[1][2]],
        rot_xz(v3[0], v3[2]),
        rot_xz(w4[0], w4[2]),
        rot(&v4),
        rot(&w5),
        rot(&v5),
        rot(&w6),
        rot(&v6),
    ];
    let mut j = Matrix6::zeros();
    for i in 0..6 {
        let (w, v) = (&cols[2 * i], &cols[2 * i + 1]);
        j[(0, i)] = w[0];
        j[(1, i)] = w[1];
        j[(2, i)] = w[2];
        j[(3, i)] = v[0];
        j[(4, i)] = v[1];
        j[(5, i)] = v[2];
    }
    // Every input but the base translation and the tool rotation (which the Jacobian does
    // not use) reaches v1 = ω1 × (p_EE − p_J1) or v2 = ω2 × (p_EE − p_J2): the links, θ2..θ6
    // and the tool point through p_EE − p_J1 (x, y) and p_EE − p_J2 (x, z), θ1 and the base
    // rotation through R_G/J1; see the module docs.
    let (c1, c2) = (&cols[1], &cols[3]);
    let (tb, rt) = (
        &robot.t_g_b.translation.vector,
        &robot.t_j6_ee.rotation.coords,
    );
    let z = |x: f64| x * 0.0;
    let sum = ((z(c1[0]) + z(c1[1])) + (z(c1[2]) + z(c2[0])))
        + ((z(c2[1]) + z(c2[2])) + (z(tb[0]) + z(tb[1])))
        + ((z(tb[2]) + z(rt[0])) + (z(rt[1]) + z(rt[2])))
        + z(rt[3]);
    if sum != 0.0 && (!joints_finite(q) || !model_finite(robot)) {
        return Err(KinError::NonFiniteInput);
    }
    Ok(j)
}

/// Jacobian for any link offsets, through the generic chain.
#[inline(never)]
fn jacobian_general(robot: &Gp12, q: &Joints) -> Result<Matrix6<f64>, KinError> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn mounted(rng: &mut impl Rng) -> Gp12 {
        let mut r = || rng.gen_range(-3.0..3.0);
        let base = Isometry3::from_parts(
            Translation3::new(r(), r(), r()),
            UnitQuaternion::from_euler_angles(r(), r(), r()),
        );
        let tool = Isometry3::from_parts(
            Translation3::new(0.1 * r(), 0.1 * r(), 0.1 * r()),
            UnitQuaternion::from_euler_angles(r(), r(), r()),
        );
        let mut robot = Gp12::datasheet().with_base(base).with_tool(tool);
        // Other (fast-path) link lengths.
        robot.links[0][2] = 0.15 + 0.01 * r();
        robot.links[2][0] = 0.01 * r();
        robot.links[3][2] = 0.2 + 0.01 * r();
        robot
    }

    /// The fast path against the generic chain (`fk_general`, `jacobian_general`).
    #[test]
    fn fast_path_matches_generic_chain() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut worst_p, mut worst_r, mut worst_j) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let robot = mounted(&mut rng);
            assert!(planar_links(&robot.links));
            let q: Joints = core::array::from_fn(|_| rng.gen_range(-8.0..8.0));
            let (a, b) = (fk(&robot, &q).unwrap(), fk_general(&robot, &q).unwrap());
            for (pa, pb) in a.points.iter().zip(&b.points) {
                worst_p = worst_p.max((pa - pb).norm());
            }
            assert!(a.t_g_ee.rotation.w >= 0.0 && b.t_g_ee.rotation.w >= 0.0);
            let dq = (a.t_g_ee.rotation.coords - b.t_g_ee.rotation.coords).norm();
            worst_r = worst_r.max(dq);
            assert!((a.t_g_ee.rotation.norm() - 1.0).abs() < 1e-14);
            let (ja, jb) = (
                jacobian(&robot, &q).unwrap(),
                jacobian_general(&robot, &q).unwrap(),
            );
            worst_j = worst_j.max((ja - jb).abs().max());
        }
        eprintln!(
            "worst fast/generic: points {worst_p:e} m, quaternion {worst_r:e}, J {worst_j:e}"
        );
        assert!(worst_p < 1e-14 && worst_r < 1e-14 && worst_j < 1e-14);
    }

    #[test]
    fn structure_test_is_exact() {
        let mut l = crate::LINKS;
        assert!(planar_links(&l));
        l[4][2] = -0.0;
        assert!(planar_links(&l));
        l[4][2] = 1e-300;
        assert!(!planar_links(&l));
        l[4][2] = f64::NAN;
        assert!(!planar_links(&l));
    }

    /// Every single non-finite input is reported by the fast paths.
    #[test]
    fn fast_path_reports_every_non_finite_input() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let robot = mounted(&mut rng);
        let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..6 {
                let mut qb = q;
                qb[i] = bad;
                assert_eq!(fk(&robot, &qb), Err(KinError::NonFiniteInput));
                assert_eq!(jacobian(&robot, &qb), Err(KinError::NonFiniteInput));
            }
            for i in 0..18 {
                let mut r = robot;
                r.links.as_flattened_mut()[i] = bad;
                assert_eq!(fk(&r, &q), Err(KinError::NonFiniteInput), "link {i}");
                assert_eq!(jacobian(&r, &q), Err(KinError::NonFiniteInput), "link {i}");
            }
            for i in 0..7 {
                for tool in [false, true] {
                    let mut r = robot;
                    let t = if tool { &mut r.t_j6_ee } else { &mut r.t_g_b };
                    if i < 3 {
                        t.translation.vector[i] = bad;
                    } else {
                        t.rotation.as_mut_unchecked().coords[i - 3] = bad;
                    }
                    assert_eq!(fk(&r, &q), Err(KinError::NonFiniteInput), "{tool} {i}");
                    assert_eq!(
                        jacobian(&r, &q),
                        Err(KinError::NonFiniteInput),
                        "{tool} {i}"
                    );
                }
            }
        }
        // A finite model whose result overflows is not an input error.
        let mut r = robot;
        r.t_g_b.translation.vector[0] = f64::MAX;
        r.links[1][0] = f64::MAX;
        assert!(fk(&r, &q).is_ok());
    }
}
