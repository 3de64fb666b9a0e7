//! The mapper core (thesis sec. 2.3.3, "Trajectory mapping", and sec. 2.3.1, "Reference
//! frames"): for a leg in {S} and x = (x₁, x₂, x₃), place the scene in the room and solve
//! both robots.
//!
//! # Frames
//!
//! {F}, {R} and {O} share the orientation of {G}; they differ by the rotations that place the
//! cloud:
//!
//! ```text
//! R_F/S        constant: takes the leg's Sun direction ˢŝ onto ᴳŝ = −beam (towards the lamp),
//!              the minimal rotation between the two (a half turn if they are opposite)
//! R_R/F        = Rot(ᴳŝ, x₁)          rotation about the lamp axis (eq. 2.16)
//! R_O/R(t)     = Rot(ᴳŝ, x₂ t)        drift about the lamp axis, t = facility time
//! R_G/O        = I
//! R_G/S(t)     = R_O/R(t) R_R/F R_F/S = Rot(ᴳŝ, x₁ + x₂ t) R_F/S
//! ```
//!
//! The target centre is fixed at `p_T = p_lamp + beam · x₃ · max_distance`. Then
//!
//! ```text
//! camera (GP12₁ EE = {C}):  p_C = p_T + R_G/S ˢr_C,   R_G/C = R_G/S R_S/C
//! mock-up (GP12₂ EE = {T}): p_T,                      R_G/T = R_G/S R_S/T
//! ```
//!
//! # Velocities (transport theorem)
//!
//! With Ω = x₂ ᴳŝ, `d/dt R_G/S = [Ω]× R_G/S`, so for ˢv_C = d(ˢr_C)/dt (velocity relative to
//! {S}) and the angular velocities ˢω_S/T, ˢω_S/C of the leg (relative to {S}, in {S}):
//!
//! ```text
//! ᴳv_C = R_G/S ˢv_C + Ω × (R_G/S ˢr_C)
//! ᴳω_C = R_G/S ˢω_S/C + Ω,   ᴳω_T = R_G/S ˢω_S/T + Ω,   ᴳv_T = 0
//! ```
//!
//! (`d/dt (R_G/S R_S/C) = [Ω]× R_G/C + R_G/S [ˢω]× R_S/C = [Ω + R_G/S ˢω]× R_G/C`.)
//! The EE twists `[ω; v]` in {G} at the EE point feed the inverse velocity kinematics.

pub mod eval;

use core::fmt;

use gp12_kin::{fk, ik, jacobian, manipulability, Branch, Gp12, IkRequest, KinError};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use crate::facility::{Facility, FacilityError, Robot};
use crate::geometry::{align, rodrigues};
use crate::leg::{Leg, LegSample};
use crate::mapping::eval::{LegEval, RobotSample, SampleEval};
use crate::placement::X;

/// Errors of the mapper core.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MapError {
    /// The leg has no samples.
    EmptyLeg,
    /// A leg sample holds a non-finite number.
    NonFiniteSample {
        /// Index of the sample in the leg.
        sample: usize,
    },
    /// x holds a non-finite number.
    NonFiniteX,
    /// The sample subset is not strictly increasing or indexes past the leg.
    BadIndices {
        /// Position in the `indices` slice of the offending entry.
        position: usize,
    },
    /// The facility description is invalid.
    Facility(FacilityError),
    /// The kinematics refused an input.
    Kinematics {
        /// Leg sample index.
        sample: usize,
        /// The robot whose kinematics failed.
        robot: Robot,
        /// The kinematics error.
        error: KinError,
    },
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapError::EmptyLeg => f.write_str("the leg has no samples"),
            MapError::NonFiniteSample { sample } => {
                write!(f, "leg sample {sample} holds a non-finite value")
            }
            MapError::NonFiniteX => f.write_str("x holds a non-finite value"),
            MapError::BadIndices { position } => write!(
                f,
                "sample indices must be strictly increasing and inside the leg (entry {position})"
            ),
            MapError::Facility(e) => write!(f, "invalid facility: {e}"),
            MapError::Kinematics {
                sample,
                robot,
                error,
            } => write!(
                f,
                "kinematics of GP12_{} at sample {sample}: {error}",
                robot.number()
            ),
        }
    }
}

impl std::error::Error for MapError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MapError::Facility(e) => Some(e),
            MapError::Kinematics { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// The frame chain `R_G/S(t)` at one sample, for validation and plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frames {
    /// Facility time of the sample, s.
    pub t: f64,
    /// `R_F/S` (constant).
    pub r_f_s: Rotation3<f64>,
    /// `R_R/F = Rot(ᴳŝ, x₁)`.
    pub r_r_f: Rotation3<f64>,
    /// `R_O/R(t) = Rot(ᴳŝ, x₂ t)`.
    pub r_o_r: Rotation3<f64>,
    /// `R_G/S(t) = R_O/R R_R/F R_F/S` (`R_G/O = I`).
    pub r_g_s: Rotation3<f64>,
    /// Sun direction in {G} (= in {F}, {R}, {O}): `−beam`, unit.
    pub sun_g: Unit<Vector3<f64>>,
    /// Angular velocity of the cloud (of {S}, {O}) in {G}: `x₂ ᴳŝ`, rad/s.
    pub omega_g: Vector3<f64>,
    /// Target centre in {G}, m.
    pub target_g: Point3<f64>,
}

/// Commanded end-effector poses and twists of both robots at one sample (task space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Commanded {
    /// Camera pose `T_G/C` (GP12₁ EE).
    pub t_g_c: Isometry3<f64>,
    /// Mock-up pose `T_G/T` (GP12₂ EE).
    pub t_g_t: Isometry3<f64>,
    /// Camera twist `[ᴳω_C; ᴳv_C]`.
    pub twist_c: Vector6<f64>,
    /// Mock-up twist `[ᴳω_T; 0]`.
    pub twist_t: Vector6<f64>,
}

/// The mapper core for one leg in one facility.
#[derive(Clone, Debug)]
pub struct MapperCore<'a> {
    facility: &'a Facility,
    leg: &'a Leg,
    robots: [Gp12; 2],
    branches: [Branch; 2],
    r_f_s: Matrix3<f64>,
    sun_g: Unit<Vector3<f64>>,
}

fn sample_finite(s: &LegSample) -> bool {
    let v = [s.r_s, s.v_s, s.w_s_t, s.w_s_c, s.w_s_n];
    s.t.is_finite()
        && v.iter().all(|v| v.iter().all(|x| x.is_finite()))
        && s.r_s_t.matrix().iter().all(|x| x.is_finite())
        && s.r_s_c.matrix().iter().all(|x| x.is_finite())
        && s.r_s_n.matrix().iter().all(|x| x.is_finite())
}

fn iso(p: &Vector3<f64>, r: &Matrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}

fn twist(w: &Vector3<f64>, v: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

impl<'a> MapperCore<'a> {
    /// Prepares the core: checks the facility and the leg, builds both robot models (the
    /// mock-up face follows the leg's hemisphere) and `R_F/S`.
    ///
    /// # Errors
    ///
    /// [`MapError::Facility`] for an invalid facility, [`MapError::EmptyLeg`],
    /// [`MapError::NonFiniteSample`].
    pub fn new(facility: &'a Facility, leg: &'a Leg) -> Result<Self, MapError> {
        facility.validate().map_err(MapError::Facility)?;
        if leg.samples.is_empty() {
            return Err(MapError::EmptyLeg);
        }
        if let Some(i) = leg.samples.iter().position(|s| !sample_finite(s)) {
            return Err(MapError::NonFiniteSample { sample: i });
        }
        if !leg.sun_s.iter().all(|x| x.is_finite()) {
            return Err(MapError::NonFiniteSample { sample: 0 });
        }
        let robots = facility.kinematics(leg.hemisphere);
        let sun_g = facility.lamp.sun_g();
        let r_f_s = align(&leg.sun_s, &sun_g);
        Ok(Self {
            facility,
            leg,
            robots,
            branches: [Branch::BPlusTMinus; 2],
            r_f_s,
            sun_g,
        })
    }

    /// The same core with other continuous IK branches `[GP12₁, GP12₂]` (default: the thesis
    /// convention B+/T− for both).
    pub fn with_branches(mut self, branches: [Branch; 2]) -> Self {
        self.branches = branches;
        self
    }

    /// The continuous IK branches `[GP12₁, GP12₂]` the core solves with.
    pub fn branches(&self) -> [Branch; 2] {
        self.branches
    }

    /// Both robot models, `[GP12₁ with the camera, GP12₂ with the leg's mock-up face]`.
    pub fn robots(&self) -> &[Gp12; 2] {
        &self.robots
    }

    /// The facility.
    pub fn facility(&self) -> &'a Facility {
        self.facility
    }

    /// The leg.
    pub fn leg(&self) -> &'a Leg {
        self.leg
    }

    /// `R_F/S` (constant for the leg).
    pub fn r_f_s(&self) -> Rotation3<f64> {
        Rotation3::from_matrix_unchecked(self.r_f_s)
    }

    /// The frame chain at leg sample `sample`.
    ///
    /// # Panics
    ///
    /// If `sample` is not a valid index of the leg (like slice indexing).
    pub fn frames(&self, x: &X, sample: usize) -> Frames {
        self.frames_at(x, self.leg.samples[sample].t)
    }

    /// The frame chain at facility time `t`.
    pub fn frames_at(&self, x: &X, t: f64) -> Frames {
        let r_r_f = rodrigues(&self.sun_g, x[0]);
        let r_o_r = rodrigues(&self.sun_g, x[1] * t);
        Frames {
            t,
            r_f_s: Rotation3::from_matrix_unchecked(self.r_f_s),
            r_r_f: Rotation3::from_matrix_unchecked(r_r_f),
            r_o_r: Rotation3::from_matrix_unchecked(r_o_r),
            r_g_s: Rotation3::from_matrix_unchecked(r_o_r * r_r_f * self.r_f_s),
            sun_g: self.sun_g,
            omega_g: self.sun_g.into_inner() * x[1],
            target_g: self.facility.target_centre(x[2]),
        }
    }

    fn r_g_s(&self, x: &X, t: f64) -> Matrix3<f64> {
        rodrigues(&self.sun_g, x[0] + x[1] * t) * self.r_f_s
    }

    fn commanded_raw(&self, x: &X, s: &LegSample, p_t: &Vector3<f64>) -> Commanded {
        let r_g_s = self.r_g_s(x, s.t);
        let omega = self.sun_g.into_inner() * x[1];
        let r_c = r_g_s * s.r_s;
        let p_c = p_t + r_c;
        let v_c = r_g_s * s.v_s + omega.cross(&r_c);
        let w_c = r_g_s * s.w_s_c + omega;
        let w_t = r_g_s * s.w_s_t + omega;
        let r_g_c = r_g_s * s.r_s_c.matrix();
        let r_g_t = r_g_s * s.r_s_t.matrix();
        Commanded {
            t_g_c: iso(&p_c, &r_g_c),
            t_g_t: iso(p_t, &r_g_t),
            twist_c: twist(&w_c, &v_c),
            twist_t: twist(&w_t, &Vector3::zeros()),
        }
    }

    /// Commanded EE poses and twists of both robots at leg sample `sample` (the /tf of the
    /// camera and the mock-up).
    ///
    /// # Errors
    ///
    /// [`MapError::NonFiniteX`], [`MapError::BadIndices`] when `sample` is past the leg.
    pub fn commanded(&self, x: &X, sample: usize) -> Result<Commanded, MapError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(MapError::NonFiniteX);
        }
        let s = self
            .leg
            .samples
            .get(sample)
            .ok_or(MapError::BadIndices { position: 0 })?;
        let p_t = self.facility.target_centre(x[2]).coords;
        Ok(self.commanded_raw(x, s, &p_t))
    }

    /// Evaluates the leg at `x`: for every sample (or the strictly increasing subset
    /// `indices`), the commanded EE poses and twists, the continuous-branch IK of both robots
    /// (seeded by the previously evaluated sample), the IVK joint rates, reach margins,
    /// manipulability and the 7 joint points from FK.
    ///
    /// `out.samples` is cleared and refilled; its capacity is reused, so repeated calls are
    /// allocation-free once it has grown to the leg length.
    ///
    /// # Errors
    ///
    /// [`MapError::NonFiniteX`], [`MapError::BadIndices`], [`MapError::Kinematics`].
    /// Unreachable poses are not errors: they show as a positive reach margin.
    pub fn evaluate(
        &self,
        x: &X,
        indices: Option<&[usize]>,
        out: &mut LegEval,
    ) -> Result<(), MapError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(MapError::NonFiniteX);
        }
        let n = self.leg.samples.len();
        if let Some(idx) = indices {
            for (pos, &i) in idx.iter().enumerate() {
                if i >= n || (pos > 0 && i <= idx[pos - 1]) {
                    return Err(MapError::BadIndices { position: pos });
                }
            }
        }
        out.x = *x;
        out.samples.clear();
        let count = indices.map_or(n, <[usize]>::len);
        out.samples.reserve(count);
        let p_t = self.facility.target_centre(x[2]);
        let mut previous: [Option<gp12_kin::Joints>; 2] = [None, None];
        for k in 0..count {
            let i = indices.map_or(k, |idx| idx[k]);
            let s = &self.leg.samples[i];
            let cmd = self.commanded_raw(x, s, &p_t.coords);
            let targets = [(&cmd.t_g_c, &cmd.twist_c), (&cmd.t_g_t, &cmd.twist_t)];
            let mut robots = [RobotSample {
                q: [0.0; 6],
                qdot: [0.0; 6],
                reach_margin: 0.0,
                mu: gp12_kin::Manipulability {
                    angular: [0.0; 3],
                    linear: [0.0; 3],
                },
                points: [Point3::origin(); 7],
                t_g_ee: Isometry3::identity(),
                twist: Vector6::zeros(),
                damped: false,
            }; 2];
            for which in Robot::BOTH {
                let r = which.index();
                let (pose, tw) = targets[r];
                let robot = &self.robots[r];
                let err = |error| MapError::Kinematics {
                    sample: i,
                    robot: which,
                    error,
                };
                let sol = ik(
                    robot,
                    pose,
                    &IkRequest::Continuous {
                        branch: self.branches[r],
                        previous: previous[r],
                    },
                )
                .map_err(err)?;
                let mut sol = sol;
                if let Some(prev) = &previous[r] {
                    keep_turn(&mut sol.q, prev);
                }
                let j = jacobian(robot, &sol.q).map_err(err)?;
                let vel = gp12_kin::ivk_with_jacobian(&j, tw).map_err(err)?;
                let f = fk(robot, &sol.q).map_err(err)?;
                previous[r] = Some(sol.q);
                robots[r] = RobotSample {
                    q: sol.q,
                    qdot: vel.qdot,
                    reach_margin: sol.reach_margin,
                    mu: manipulability(&j),
                    points: f.points,
                    t_g_ee: *pose,
                    twist: *tw,
                    damped: vel.damped,
                };
            }
            out.samples.push(SampleEval {
                t: s.t,
                index: i,
                robots,
                target_g: p_t,
            });
        }
        for robot in Robot::BOTH {
            centre_wrist_turns(out, robot.index(), &self.robots[robot.index()].limits);
        }
        Ok(())
    }
}

/// Moves robot `r`'s R and T axes (joints 4 and 6) by the whole number of turns that centres
/// their path over the leg within `limits`. The first sample's IK picks a turn without
/// knowing where the leg goes, and [`keep_turn`] follows it; a wrist that winds one way over
/// the leg (the mock-up following the target's spin) may then run out of range on one side
/// with turns to spare on the other. A whole turn changes no pose, rate or point; the shift
/// is the one with the most slack at the path's extremes, none when the current turn has as
/// much, so legs that fit keep their joints.
fn centre_wrist_turns(out: &mut LegEval, r: usize, limits: &gp12_kin::Limits) {
    use core::f64::consts::TAU;
    for j in [3, 5] {
        let (lo, hi) = out
            .samples
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                let q = s.robots[r].q[j];
                (a.min(q), b.max(q))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let slack = |k: f64| (lo + k * TAU - limits.lower[j]).min(limits.upper[j] - (hi + k * TAU));
        let mut best = 0.0;
        for k in [-3.0, -2.0, -1.0, 1.0, 2.0, 3.0] {
            if slack(k) > slack(best) {
                best = k;
            }
        }
        if best != 0.0 {
            for s in &mut out.samples {
                s.robots[r].q[j] += best * TAU;
            }
        }
    }
}

/// Keeps the R and T axes (joints 4 and 6, whose ranges exceed a full turn) on the turn
/// nearest the previous sample. Continuous IK picks an in-limit turn; when the trajectory runs
/// into a limit that choice jumps by 2π between samples, which the joint-limit rows would not
/// see and the robot would fly as a full turn of the wrist. Kept on its turn, the joint shows
/// the overrun as a joint-limit violation, continuous in x, that the optimiser can steer away
/// from and the verifier rejects.
fn keep_turn(q: &mut gp12_kin::Joints, previous: &gp12_kin::Joints) {
    use core::f64::consts::TAU;
    for j in [3, 5] {
        let turns = ((previous[j] - q[j]) / TAU).round();
        if turns != 0.0 {
            q[j] += turns * TAU;
        }
    }
}

/// Largest change of any joint between consecutive evaluated samples, `[GP12₁, GP12₂]`, rad.
///
/// The continuous IK keeps each joint inside its limits; when a joint (typically T, ±455°)
/// would leave them, the solution jumps by a turn. Such a jump is not visible in the joint
/// limits or the IVK rates, so check this against a threshold (e.g. the speed limit times
/// the sample spacing) before accepting a plan.
pub fn max_joint_step(eval: &LegEval) -> [f64; 2] {
    let mut out = [0.0_f64; 2];
    for w in eval.samples.windows(2) {
        for (r, o) in out.iter_mut().enumerate() {
            for j in 0..6 {
                *o = o.max((w[1].robots[r].q[j] - w[0].robots[r].q[j]).abs());
            }
        }
    }
    out
}
