//! Exact, allocation-free kinematics of the Yaskawa MOTOMAN GP12.
//!
//! (Interface fixed by the workspace lead; bodies are being written in this session.)
#![deny(missing_docs)]

pub use nalgebra;

use nalgebra::{Isometry3, Matrix6, Point3, Vector6};

/// Joint vector `[S, L, U, R, B, T]` in radians, in the thesis sign convention.
pub type Joints = [f64; 6];

/// Position and speed limits of the six axes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Limits {
    /// Lower position limit of each axis, rad.
    pub lower: Joints,
    /// Upper position limit of each axis, rad.
    pub upper: Joints,
    /// Maximum speed of each axis, rad/s.
    pub speed: Joints,
}

/// An immutable GP12 model: geometry, limits, base pose `T_G/B` and tool `T_J6/EE`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gp12 {
    /// Link offsets `l_J1..l_J6` of Table 2.1, metres, each in its parent joint frame.
    pub links: [[f64; 3]; 6],
    /// Joint limits.
    pub limits: Limits,
    /// Base pose in the ground frame, `T_G/B`.
    pub t_g_b: Isometry3<f64>,
    /// Tool pose in the J6 (flange) frame, `T_J6/EE`.
    pub t_j6_ee: Isometry3<f64>,
}

impl Gp12 {
    /// Datasheet model (Table 2.1 offsets, Table 1.10 limits), base = identity, no tool.
    pub fn datasheet() -> Self {
        unimplemented!("being written")
    }
    /// RAFFAELLO GP12₁ limits (Table 2.2), base = identity, no tool.
    pub fn raffaello_1() -> Self {
        unimplemented!("being written")
    }
    /// RAFFAELLO GP12₂ limits (Table 2.3), base = identity, no tool.
    pub fn raffaello_2() -> Self {
        unimplemented!("being written")
    }
    /// The same robot with base pose `T_G/B`.
    pub fn with_base(self, t_g_b: Isometry3<f64>) -> Self {
        Self { t_g_b, ..self }
    }
    /// The same robot with tool `T_J6/EE`.
    pub fn with_tool(self, t_j6_ee: Isometry3<f64>) -> Self {
        Self { t_j6_ee, ..self }
    }
}

/// Forward kinematics result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fk {
    /// End-effector pose in G, `T_G/EE`.
    pub t_g_ee: Isometry3<f64>,
    /// J1..J6 origins and the EE point, in G.
    pub points: [Point3<f64>; 7],
}

/// Error values of the kinematics functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum KinError {
    /// An input contained NaN or an infinity.
    NonFiniteInput,
}

impl core::fmt::Display for KinError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            KinError::NonFiniteInput => f.write_str("non-finite input"),
        }
    }
}

impl std::error::Error for KinError {}

/// Wrist configuration selector of the continuous IK branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Branch {
    /// The thesis convention: B positive, T negative.
    #[default]
    BPlusTMinus,
    /// B negative (the flipped wrist).
    BMinus,
}

/// How `ik` picks one solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkRequest {
    /// Continuous branch for trajectories; `previous` resolves singularities and T turns.
    Continuous {
        /// Wrist branch.
        branch: Branch,
        /// Previous sample's joints, if any.
        previous: Option<Joints>,
    },
    /// The in-limit solution nearest to `previous`.
    Nearest {
        /// Reference joints.
        previous: Joints,
    },
}

/// Kind of singularity met by IK.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Singularity {
    /// θ5 ≈ 0: only θ4 + θ6 is determined.
    Wrist,
    /// Wrist centre on the S axis: θ1 undetermined.
    Shoulder,
}

/// One IK answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ik {
    /// Joint solution (the stretched limit configuration when unreachable).
    pub q: Joints,
    /// Signed reach margin, m: distance of the wrist centre beyond maximum reach (< 0 reachable).
    pub reach_margin: f64,
    /// Singularity met, if any.
    pub singular: Option<Singularity>,
}

/// Maximum number of solutions `ik_all` returns.
pub const MAX_SOLUTIONS: usize = 64;

/// All in-limit IK solutions of one pose, stack-allocated.
#[derive(Clone, Copy, Debug)]
pub struct IkSolutions {
    q: [Joints; MAX_SOLUTIONS],
    len: usize,
    /// Signed reach margin of the pose, m.
    pub reach_margin: f64,
}

impl IkSolutions {
    /// The solutions.
    pub fn as_slice(&self) -> &[Joints] {
        &self.q[..self.len]
    }
    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when no in-limit solution exists.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Manipulability indices (eq. 2.14) of `A_ω = J_ω J_ωᵀ` and `A_v = J_v J_vᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Manipulability {
    /// `[μ1, μ2, μ3]` of `A_ω`.
    pub angular: [f64; 3],
    /// `[μ1, μ2, μ3]` of `A_v`.
    pub linear: [f64; 3],
}

/// Inverse velocity kinematics result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ivk {
    /// Joint rates, rad/s.
    pub qdot: Joints,
    /// True when the damped least-squares fallback was used.
    pub damped: bool,
}

/// Forward kinematics (eq. 2.1–2.2).
pub fn fk(_robot: &Gp12, _q: &Joints) -> Result<Fk, KinError> {
    unimplemented!("being written")
}

/// One IK solution (sec. 2.1.3).
pub fn ik(_robot: &Gp12, _t_g_ee: &Isometry3<f64>, _req: &IkRequest) -> Result<Ik, KinError> {
    unimplemented!("being written")
}

/// All in-limit IK solutions.
pub fn ik_all(_robot: &Gp12, _t_g_ee: &Isometry3<f64>) -> Result<IkSolutions, KinError> {
    unimplemented!("being written")
}

/// Geometric Jacobian in G at the EE point, rows `[ω; v]` (eq. 2.12–2.13).
pub fn jacobian(_robot: &Gp12, _q: &Joints) -> Result<Matrix6<f64>, KinError> {
    unimplemented!("being written")
}

/// Inverse velocity kinematics (eq. 2.10): joint rates for the EE twist `[ω; v]` in G.
pub fn ivk(_robot: &Gp12, _q: &Joints, _twist: &Vector6<f64>) -> Result<Ivk, KinError> {
    unimplemented!("being written")
}

/// Manipulability indices of a Jacobian (eq. 2.14).
pub fn manipulability(_j: &Matrix6<f64>) -> Manipulability {
    unimplemented!("being written")
}
