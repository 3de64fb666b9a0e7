//! Exact, allocation-free kinematics of the Yaskawa MOTOMAN GP12.
//!
//! (Interface fixed by the workspace lead; bodies are being written in this session.)
#![deny(missing_docs)]

pub use nalgebra;

use nalgebra::{Isometry3, Matrix3, Matrix6, Point3, Vector6};

mod chain;
mod fastmath;
mod ik;
mod velocity;

pub use ik::{LIMIT_TOL, SHOULDER_SINGULAR_TOL, WRIST_SINGULAR_TOL};
pub use velocity::{IVK_DAMPING_MAX, IVK_SIGMA_THRESHOLD};

/// Number of joints of the GP12.
pub const N_JOINTS: usize = 6;

/// Industrial joint names, in joint order J1..J6.
pub const JOINT_NAMES: [&str; N_JOINTS] = ["S", "L", "U", "R", "B", "T"];

/// Link offsets of Table 2.1, metres, each in its parent joint frame (`l_J1..l_J6`).
pub const LINKS: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.150],
    [0.155, 0.0, 0.300],
    [0.0, 0.0, 0.614],
    [0.140, 0.0, 0.200],
    [0.500, 0.0, 0.0],
    [0.100, 0.0, 0.0],
];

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

impl Limits {
    /// Table 1.10: datasheet position limits; speeds converted exactly from the datasheet's
    /// 260, 230, 260, 470, 470, 700 °/s.
    pub fn datasheet() -> Self {
        let d = f64::to_radians;
        Self {
            lower: [d(-170.0), d(-90.0), d(-85.0), d(-200.0), d(-150.0), d(-455.0)],
            upper: [d(170.0), d(155.0), d(150.0), d(200.0), d(150.0), d(455.0)],
            speed: [d(260.0), d(230.0), d(260.0), d(470.0), d(470.0), d(700.0)],
        }
    }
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
        Self {
            links: LINKS,
            limits: Limits::datasheet(),
            t_g_b: Isometry3::identity(),
            t_j6_ee: Isometry3::identity(),
        }
    }
    /// RAFFAELLO GP12₁ limits (Table 2.2), base = identity, no tool.
    pub fn raffaello_1() -> Self {
        let mut robot = Self::datasheet();
        robot.limits.lower[4] = (-140.0f64).to_radians();
        robot.limits.upper[4] = 140.0f64.to_radians();
        robot
    }
    /// RAFFAELLO GP12₂ limits (Table 2.3), base = identity, no tool.
    pub fn raffaello_2() -> Self {
        let mut robot = Self::datasheet();
        robot.limits.lower[4] = (-90.0f64).to_radians();
        robot.limits.upper[4] = 90.0f64.to_radians();
        robot
    }
    /// Industrial joint names `["S", "L", "U", "R", "B", "T"]`.
    pub fn joint_names() -> [&'static str; N_JOINTS] {
        JOINT_NAMES
    }
    /// The fixed flange rotation `R_J5/J6 = [[0,0,1],[0,−1,0],[1,0,0]]` (sec. 2.1.1).
    pub fn r_j5_j6() -> Matrix3<f64> {
        Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0)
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
    /// The `links` of the model do not have the GP12 structure the closed-form IK needs
    /// (planar arm: zero y offsets in `l2..l4`; spherical wrist: `l5`, `l6` along x).
    UnsupportedGeometry,
    /// A finite input of absurd magnitude overflowed `f64` in the computation.
    Overflow,
}

impl core::fmt::Display for KinError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            KinError::NonFiniteInput => f.write_str("non-finite input"),
            KinError::UnsupportedGeometry => {
                f.write_str("link offsets do not have the GP12 structure required by the closed-form IK")
            }
            KinError::Overflow => f.write_str("numerical overflow"),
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
    /// Iterator over the solutions.
    pub fn iter(&self) -> core::slice::Iter<'_, Joints> {
        self.as_slice().iter()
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
pub fn fk(robot: &Gp12, q: &Joints) -> Result<Fk, KinError> {
    chain::fk(robot, q)
}

/// One IK solution (sec. 2.1.3).
pub fn ik(robot: &Gp12, t_g_ee: &Isometry3<f64>, req: &IkRequest) -> Result<Ik, KinError> {
    ik::ik(robot, t_g_ee, req)
}

/// All in-limit IK solutions.
pub fn ik_all(robot: &Gp12, t_g_ee: &Isometry3<f64>) -> Result<IkSolutions, KinError> {
    ik::ik_all(robot, t_g_ee)
}

/// Geometric Jacobian in G at the EE point, rows `[ω; v]` (eq. 2.12–2.13).
pub fn jacobian(robot: &Gp12, q: &Joints) -> Result<Matrix6<f64>, KinError> {
    chain::jacobian(robot, q)
}

/// Inverse velocity kinematics (eq. 2.10): joint rates for the EE twist `[ω; v]` in G.
pub fn ivk(robot: &Gp12, q: &Joints, twist: &Vector6<f64>) -> Result<Ivk, KinError> {
    velocity::ivk(robot, q, twist)
}

/// Manipulability indices of a Jacobian (eq. 2.14).
pub fn manipulability(j: &Matrix6<f64>) -> Manipulability {
    velocity::manipulability(j)
}
