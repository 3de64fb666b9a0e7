//! Closed-form inverse kinematics (sec. 2.1.3): position problem, then orientation problem.
//!
//! Position problem. The wrist centre WC is the J5 origin (axes 4, 5, 6 meet there). With the
//! arm plane at azimuth θ1, write every in-plane vector `[x, 0, z]` of the J1 frame as the
//! complex number `z + i·x`; then `R_y(β)` is multiplication by `e^{iβ}` and the chain reads
//!
//! `P = e^{iθ2} (U + C e^{−iθ3})`, `U = l3`, `C = l4 + l5`, `P = WC − J2` (in J1),
//!
//! so `|P|² = a² + c² + 2ac·cos(θ3 + ω)` with `a = |U|`, `c = |C|`, `ω = arg U − arg C`
//! (−72.646° for the GP12: the 17.354° forearm offset). Elbow-up is `θ3 + ω = −acos k`
//! (the thesis branch, θ3 < 72.646°), elbow-down `θ3 + ω = +acos k`; then
//! `θ2 = arg P − arg(U + C e^{−iθ3})`. No `asin`/`acos` is evaluated: the angles come from
//! `atan2` of exact complex products, which keeps the round trip at machine precision.
//!
//! Orientation problem. With `R_B/J3 = R_z(θ1) R_y(θ2 − θ3)` known,
//! `M = R_B/J3ᵀ R_B/J6 R_J5/J6 = R_x(−θ4) R_y(−θ5) R_x(−θ6)` (an X–Y–X Euler sequence), so
//! `θ5 = ±atan2(√(M01² + M02²), M00)`, `θ4 = atan2(±M10, ±M20)`, `θ6 = atan2(±M01, ∓M02)`.

use core::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::chain::{isometry_finite, joints_finite, model_finite, post_ry, Cols};
use crate::fastmath::{atan2, round, sin_cos};
use crate::{
    Branch, Gp12, Ik, IkRequest, IkSolutions, Joints, KinError, Limits, Singularity, MAX_SOLUTIONS,
};

/// Wrist singularity threshold on `|sin θ5|` (exactly: on `√(M01² + M02²)`).
///
/// Below it only `θ4 + θ6` (or `θ4 − θ6` at θ5 = ±π) is determined: θ4 is kept at the previous
/// value (0 without one) and θ5, θ6 are solved exactly for that θ4. The orientation error this
/// introduces is at most the threshold itself, in rad.
pub const WRIST_SINGULAR_TOL: f64 = 1e-9;

/// Shoulder singularity threshold, m: horizontal distance of the wrist centre from the S axis.
///
/// Below it θ1 is kept at the previous value (0 without one); the wrist-centre position error
/// this introduces is at most the threshold itself.
pub const SHOULDER_SINGULAR_TOL: f64 = 1e-9;

/// Tolerance of the position-limit checks, rad (limits are inclusive, widened by this much).
pub const LIMIT_TOL: f64 = 1e-12;

/// Tolerance on `cos(θ3 + ω)` beyond ±1 still treated as reachable (the value is clamped).
const REACH_K_TOL: f64 = 1e-12;

#[derive(Clone, Copy, Debug)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    #[inline(always)]
    fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    #[inline(always)]
    fn conj(self) -> Self {
        Self::new(self.re, -self.im)
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
    #[inline(always)]
    fn norm(self) -> f64 {
        let n2 = self.re * self.re + self.im * self.im;
        if n2.is_finite() {
            n2.sqrt()
        } else {
            self.re.hypot(self.im)
        }
    }
    #[inline(always)]
    fn arg(self) -> f64 {
        atan2(self.im, self.re)
    }
}

/// Derived constants of the arm (computed per call: a handful of flops).
#[derive(Clone, Copy, Debug)]
struct Geom {
    l1: Vector3<f64>,
    l2x: f64,
    l2z: f64,
    u: C,
    cf: C,
    /// `e^{−iω}`.
    e_mw: C,
    l6x: f64,
    /// `a² + c²`.
    a2_c2: f64,
    /// `1 / (2ac)`.
    inv_2ac: f64,
    /// Maximum reach `a + c` (stretched elbow), m.
    d_max: f64,
    /// Minimum reach `|a − c|` (folded elbow), m.
    d_min: f64,
}

impl Geom {
    fn new(links: &[[f64; 3]; 6]) -> Result<Self, KinError> {
        let [l1, l2, l3, l4, l5, l6] = links;
        // Planar arm (no lateral offsets) and a spherical wrist centred at the J5 origin.
        let planar = l2[1] == 0.0 && l3[1] == 0.0 && l4[1] == 0.0;
        let wrist = l5[1] == 0.0 && l5[2] == 0.0 && l6[1] == 0.0 && l6[2] == 0.0;
        let u = C::new(l3[2], l3[0]);
        let cf = C::new(l4[2] + l5[2], l4[0] + l5[0]);
        let a = u.norm();
        let c = cf.norm();
        if !planar || !wrist || a <= 0.0 || c <= 0.0 {
            return Err(KinError::UnsupportedGeometry);
        }
        let e_w = C::new(
            (u.re * cf.re + u.im * cf.im) / (a * c),
            (u.im * cf.re - u.re * cf.im) / (a * c),
        );
        Ok(Self {
            l1: Vector3::new(l1[0], l1[1], l1[2]),
            l2x: l2[0],
            l2z: l2[2],
            u,
            cf,
            e_mw: e_w.conj(),
            l6x: l6[0],
            a2_c2: a * a + c * c,
            inv_2ac: 1.0 / (2.0 * a * c),
            d_max: a + c,
            d_min: (a - c).abs(),
        })
    }
    /// The geometry of `links`; the datasheet links (the common case) are derived once.
    #[inline]
    fn of(links: &[[f64; 3]; 6]) -> Result<Self, KinError> {
        static DATASHEET: std::sync::OnceLock<Result<Geom, KinError>> = std::sync::OnceLock::new();
        if *links == crate::LINKS {
            *DATASHEET.get_or_init(|| Geom::new(&crate::LINKS))
        } else {
            Self::new(links)
        }
    }
}

/// Result of the θ1 step for one arm branch.
#[derive(Clone, Copy, Debug)]
struct ArmPlane {
    q1: f64,
    c1: f64,
    s1: f64,
    /// `WC − J2` in the arm plane, as `z + i·x`.
    p: C,
    /// `cos(θ3 + ω)`, unclamped.
    k: f64,
    margin: f64,
    shoulder: bool,
}

#[inline]
fn arm_plane(g: &Geom, wc: &Vector3<f64>, back: bool, q1_hold: f64) -> ArmPlane {
    let w = wc - g.l1;
    let rho = C::new(w.x, w.y).norm();
    let (q1, c1, s1, r, shoulder) = if rho < SHOULDER_SINGULAR_TOL {
        let q1 = if back { wrap(q1_hold + PI) } else { q1_hold };
        let (s1, c1) = sin_cos(q1);
        (q1, c1, s1, w.x * c1 + w.y * s1, true)
    } else {
        let inv = if back { -1.0 / rho } else { 1.0 / rho };
        let (c1, s1) = (w.x * inv, w.y * inv);
        let q1 = if back {
            atan2(-w.y, -w.x)
        } else {
            atan2(w.y, w.x)
        };
        (q1, c1, s1, if back { -rho } else { rho }, false)
    };
    let p = C::new(w.z - g.l2z, r - g.l2x);
    let d = p.norm();
    let d2 = p.re * p.re + p.im * p.im;
    let k = (d2 - g.a2_c2) * g.inv_2ac;
    let margin = (d - g.d_max).max(g.d_min - d);
    ArmPlane {
        q1,
        c1,
        s1,
        p,
        k,
        margin,
        shoulder,
    }
}

impl ArmPlane {
    fn exact(&self) -> bool {
        self.k.abs() <= 1.0 + REACH_K_TOL
    }
}

/// Result of the θ2, θ3 step.
#[derive(Clone, Copy, Debug)]
struct Elbow {
    q2: f64,
    q3: f64,
    /// `e^{i(θ2 − θ3)}`.
    e_phi: C,
    /// True when the elbow is stretched or folded (elbow-up = elbow-down).
    straight: bool,
}

#[inline]
fn elbow(g: &Geom, arm: &ArmPlane, up: bool) -> Elbow {
    let k = if arm.k.is_nan() {
        1.0
    } else {
        arm.k.clamp(-1.0, 1.0)
    };
    let sq = ((1.0 - k) * (1.0 + k)).max(0.0).sqrt();
    let e_t3w = C::new(k, if up { -sq } else { sq });
    let e_t3 = e_t3w.mul(g.e_mw);
    let dd = g.u.add(g.cf.mul(e_t3.conj()));
    let w = arm.p.mul(dd.conj());
    let n = w.norm();
    let e_t2 = if n > 0.0 && n.is_finite() {
        let inv = 1.0 / n;
        C::new(w.re * inv, w.im * inv)
    } else {
        C::new(1.0, 0.0)
    };
    Elbow {
        q2: e_t2.arg(),
        q3: e_t3.arg(),
        e_phi: e_t2.mul(e_t3.conj()),
        straight: sq == 0.0,
    }
}

/// `M = R_B/J3ᵀ R_B/J6 R_J5/J6` as rows.
#[inline]
fn wrist_matrix(arm: &ArmPlane, el: &Elbow, r: &Matrix3<f64>) -> [[f64; 3]; 3] {
    let r1: Cols = [
        Vector3::new(arm.c1, arm.s1, 0.0),
        Vector3::new(-arm.s1, arm.c1, 0.0),
        Vector3::z(),
    ];
    let r3 = post_ry(&r1, el.e_phi.re, el.e_phi.im);
    let cols = [
        r.column(2).into_owned(),
        -r.column(1).into_owned(),
        r.column(0).into_owned(),
    ];
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = r3[i].dot(&cols[j]);
        }
    }
    m
}

/// `(θ4, θ5, θ6, singular)` of one wrist branch; `q4_hold` is used at the singularity.
#[inline]
fn wrist(m: &[[f64; 3]; 3], plus: bool, q4_hold: f64) -> (f64, f64, f64, bool) {
    let sw = C::new(m[0][1], m[0][2]).norm();
    if sw < WRIST_SINGULAR_TOL {
        let (s4, c4) = sin_cos(q4_hold);
        let n20 = s4 * m[1][0] + c4 * m[2][0];
        let n11 = c4 * m[1][1] - s4 * m[2][1];
        let n12 = c4 * m[1][2] - s4 * m[2][2];
        return (q4_hold, atan2(n20, m[0][0]), atan2(n12, n11), true);
    }
    let q5 = atan2(sw, m[0][0]);
    if plus {
        (atan2(m[1][0], m[2][0]), q5, atan2(m[0][1], -m[0][2]), false)
    } else {
        (
            atan2(-m[1][0], -m[2][0]),
            -q5,
            atan2(-m[0][1], m[0][2]),
            false,
        )
    }
}

/// Wraps to (−π, π].
#[inline]
fn wrap(x: f64) -> f64 {
    let y = x - TAU * (x / TAU).round();
    if y <= -PI {
        y + TAU
    } else if y > PI {
        y - TAU
    } else {
        y
    }
}

/// The turn `x + 2πk` nearest to `target`, ignoring limits.
#[inline]
fn nearest_turn_free(x: f64, target: f64) -> f64 {
    x + TAU * round((target - x) / TAU)
}

/// The turn `x + 2πk` within `[lo, hi]` nearest to `target`, if any.
///
/// The distance to `target` is convex in k, so the answer is the unconstrained nearest turn
/// clamped into the (contiguous) set of in-limit turns.
#[inline]
fn nearest_turn(x: f64, target: f64, lo: f64, hi: f64) -> Option<f64> {
    let (lo, hi) = (lo - LIMIT_TOL, hi + LIMIT_TOL);
    let mut y = x + TAU * round((target - x) / TAU);
    if y < lo {
        y += TAU * ((lo - y) / TAU).ceil();
    } else if y > hi {
        y -= TAU * ((y - hi) / TAU).ceil();
    }
    (y >= lo && y <= hi).then_some(y)
}

/// All turns `x + 2πk` within `[lo, hi]`, ascending, at most 4.
#[inline]
fn turns(x: f64, lo: f64, hi: f64) -> ([f64; 4], usize) {
    let mut out = [0.0; 4];
    let mut n = 0;
    let kmin = ((lo - LIMIT_TOL - x) / TAU).ceil();
    let kmax = ((hi + LIMIT_TOL - x) / TAU).floor();
    let mut k = kmin;
    while k <= kmax && n < out.len() {
        let y = x + TAU * k;
        if y >= lo - LIMIT_TOL && y <= hi + LIMIT_TOL {
            out[n] = y;
            n += 1;
        }
        k += 1.0;
    }
    (out, n)
}

impl Limits {
    /// True when every joint of `q` is within `[lower, upper]` (inclusive, widened by
    /// [`LIMIT_TOL`](crate::LIMIT_TOL)).
    pub fn contains(&self, q: &Joints) -> bool {
        (0..6).all(|i| q[i] >= self.lower[i] - LIMIT_TOL && q[i] <= self.upper[i] + LIMIT_TOL)
    }
}

/// Flange pose in B, `T_B/J6 = T_G/B⁻¹ T_G/EE T_J6/EE⁻¹`, as `(R_B/J6, ᴮp_J6)`.
fn flange_in_base(robot: &Gp12, t_g_ee: &Isometry3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    // Rotation: one quaternion product chain, one conversion. Position:
    // ᴮp_J6 = R_B/G (ᴳp_EE − ᴳp_B) − R_B/J6 ᴶ⁶p_EE.
    let q_b_g = robot.t_g_b.rotation.inverse();
    let q = q_b_g * t_g_ee.rotation * robot.t_j6_ee.rotation.inverse();
    let r = q.to_rotation_matrix().into_inner();
    let p = q_b_g * (t_g_ee.translation.vector - robot.t_g_b.translation.vector)
        - r * robot.t_j6_ee.translation.vector;
    (r, p)
}

/// Validated inputs of every IK mode.
struct Problem {
    g: Geom,
    r: Matrix3<f64>,
    wc: Vector3<f64>,
}

fn problem(robot: &Gp12, t_g_ee: &Isometry3<f64>) -> Result<Problem, KinError> {
    if !isometry_finite(t_g_ee) || !model_finite(robot) {
        return Err(KinError::NonFiniteInput);
    }
    let g = Geom::of(&robot.links)?;
    let (r, p) = flange_in_base(robot, t_g_ee);
    // Flange z axis = R_B/J5 x: WC = p_J6 − l6x · z_flange.
    let wc = p - r.column(2) * g.l6x;
    Ok(Problem { g, r, wc })
}

fn singularity(shoulder: bool, wrist: bool) -> Option<Singularity> {
    if shoulder {
        Some(Singularity::Shoulder)
    } else if wrist {
        Some(Singularity::Wrist)
    } else {
        None
    }
}

pub(crate) fn ik(robot: &Gp12, t_g_ee: &Isometry3<f64>, req: &IkRequest) -> Result<Ik, KinError> {
    match req {
        IkRequest::Continuous { branch, previous } => {
            if let Some(p) = previous {
                if !joints_finite(p) {
                    return Err(KinError::NonFiniteInput);
                }
            }
            let pb = problem(robot, t_g_ee)?;
            Ok(continuous(robot, &pb, *branch, previous.as_ref()))
        }
        IkRequest::Nearest { previous } => {
            if !joints_finite(previous) {
                return Err(KinError::NonFiniteInput);
            }
            let pb = problem(robot, t_g_ee)?;
            Ok(nearest(robot, &pb, previous))
        }
    }
}

fn continuous(robot: &Gp12, pb: &Problem, branch: Branch, prev: Option<&Joints>) -> Ik {
    let lim = &robot.limits;
    let arm = arm_plane(&pb.g, &pb.wc, false, prev.map_or(0.0, |p| p[0]));
    let el = elbow(&pb.g, &arm, true);
    let m = wrist_matrix(&arm, &el, &pb.r);
    let plus = matches!(branch, Branch::BPlusTMinus);
    let (mut q4, q5, mut q6, wsing) = wrist(&m, plus, prev.map_or(0.0, |p| p[3]));
    match prev {
        Some(p) => {
            if !wsing {
                q4 = nearest_turn(q4, p[3], lim.lower[3], lim.upper[3])
                    .unwrap_or_else(|| nearest_turn_free(q4, p[3]));
            }
            q6 = nearest_turn(q6, p[5], lim.lower[5], lim.upper[5])
                .unwrap_or_else(|| nearest_turn_free(q6, p[5]));
        }
        None => {
            // T−: the non-positive representative, in (−2π, 0].
            if q6 > 0.0 {
                q6 -= TAU;
            }
            if !(lim.lower[5] - LIMIT_TOL..=lim.upper[5] + LIMIT_TOL).contains(&q6) {
                q6 = nearest_turn(q6, q6, lim.lower[5], lim.upper[5]).unwrap_or(q6);
            }
        }
    }
    Ik {
        q: [arm.q1, el.q2, el.q3, q4, q5, q6],
        reach_margin: arm.margin,
        singular: singularity(arm.shoulder, wsing),
    }
}

fn nearest(robot: &Gp12, pb: &Problem, prev: &Joints) -> Ik {
    let lim = &robot.limits;
    // (tier, squared distance): tier 0 exact and in limits, 1 exact, 2 stretched (unreachable).
    let mut best: Option<((u8, f64), Ik)> = None;
    for back in [false, true] {
        let arm = arm_plane(&pb.g, &pb.wc, back, prev[0]);
        for up in [true, false] {
            let el = elbow(&pb.g, &arm, up);
            if !up && el.straight {
                continue;
            }
            let m = wrist_matrix(&arm, &el, &pb.r);
            for plus in [true, false] {
                let (q4, q5, q6, wsing) = wrist(&m, plus, prev[3]);
                if !plus && wsing {
                    continue;
                }
                let raw = [arm.q1, el.q2, el.q3, q4, q5, q6];
                let mut q = [0.0; 6];
                let mut in_limits = arm.exact();
                for i in 0..6 {
                    q[i] = match nearest_turn(raw[i], prev[i], lim.lower[i], lim.upper[i]) {
                        Some(v) => v,
                        None => {
                            in_limits = false;
                            nearest_turn_free(raw[i], prev[i])
                        }
                    };
                }
                if !in_limits {
                    for i in 0..6 {
                        q[i] = nearest_turn_free(raw[i], prev[i]);
                    }
                }
                let tier = if in_limits {
                    0
                } else if arm.exact() {
                    1
                } else {
                    2
                };
                let dist: f64 = (0..6).map(|i| (q[i] - prev[i]).powi(2)).sum();
                let key = (tier, dist);
                let better = match &best {
                    None => true,
                    Some((bk, _)) => key.0 < bk.0 || (key.0 == bk.0 && key.1 < bk.1),
                };
                if better {
                    best = Some((
                        key,
                        Ik {
                            q,
                            reach_margin: arm.margin,
                            singular: singularity(arm.shoulder, wsing),
                        },
                    ));
                }
            }
        }
    }
    match best {
        Some((_, ik)) => ik,
        // Unreachable in practice (the front elbow-up B+ candidate always exists); keep a
        // well-defined answer anyway.
        None => continuous(robot, pb, Branch::BPlusTMinus, Some(prev)),
    }
}

pub(crate) fn ik_all(robot: &Gp12, t_g_ee: &Isometry3<f64>) -> Result<IkSolutions, KinError> {
    let pb = problem(robot, t_g_ee)?;
    let lim = &robot.limits;
    let mut out = IkSolutions {
        q: [[0.0; 6]; MAX_SOLUTIONS],
        len: 0,
        reach_margin: f64::INFINITY,
    };
    for back in [false, true] {
        let arm = arm_plane(&pb.g, &pb.wc, back, 0.0);
        out.reach_margin = out.reach_margin.min(arm.margin);
        if !arm.exact() {
            continue;
        }
        for up in [true, false] {
            let el = elbow(&pb.g, &arm, up);
            if !up && el.straight {
                continue;
            }
            let m = wrist_matrix(&arm, &el, &pb.r);
            for plus in [true, false] {
                let (q4, q5, q6, wsing) = wrist(&m, plus, 0.0);
                if !plus && wsing {
                    continue;
                }
                let raw = [arm.q1, el.q2, el.q3, q4, q5, q6];
                let mut lists = [([0.0; 4], 0usize); 6];
                for i in 0..6 {
                    lists[i] = turns(raw[i], lim.lower[i], lim.upper[i]);
                }
                push_product(&mut out, &lists);
            }
        }
    }
    Ok(out)
}

/// Pushes the Cartesian product of the per-joint turn lists (truncated at `MAX_SOLUTIONS`).
fn push_product(out: &mut IkSolutions, lists: &[([f64; 4], usize); 6]) {
    if lists.iter().any(|l| l.1 == 0) {
        return;
    }
    let mut idx = [0usize; 6];
    loop {
        if out.len >= MAX_SOLUTIONS {
            return;
        }
        let mut q = [0.0; 6];
        for i in 0..6 {
            q[i] = lists[i].0[idx[i]];
        }
        out.q[out.len] = q;
        out.len += 1;
        // Odometer increment, last joint fastest.
        let mut j = 5;
        loop {
            idx[j] += 1;
            if idx[j] < lists[j].1 {
                break;
            }
            idx[j] = 0;
            if j == 0 {
                return;
            }
            j -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_turns() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        let (t, n) = turns(0.5, -455f64.to_radians(), 455f64.to_radians());
        assert_eq!(n, 3);
        assert!((t[0] - (0.5 - TAU)).abs() < 1e-12 && (t[2] - (0.5 + TAU)).abs() < 1e-12);
        assert_eq!(nearest_turn(0.5, 100.0, -1.0, 1.0), Some(0.5));
        assert_eq!(nearest_turn(3.0, 0.0, -1.0, 1.0), None);
        assert!((nearest_turn_free(0.5, 13.0) - (0.5 + 2.0 * TAU)).abs() < 1e-12);
    }
}
