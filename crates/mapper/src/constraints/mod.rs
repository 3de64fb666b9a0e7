//! The nonlinear constraints of thesis eq. 2.24 (z1–z23) plus the ceiling and the floor rows
//! of the links, per sample, with the margins of Table 2.7 taken from [`Facility::margins`].
//! Every value is ≤ 0 when feasible and is a continuous function of the robot state (hence
//! of x).
//!
//! # Rows of one sample, in order
//!
//! | family | eq. 2.24 | rows (points / capsules) | value |
//! |---|---|---|---|
//! | `JointUpper{r}` | z1, z3 | 6 | `θ − θ⁺ + δ_θ` (rad) |
//! | `JointLower{r}` | z2, z4 | 6 | `−θ + θ⁻ + δ_θ` |
//! | `Speed{r}` | z5, z6 | 6 | `|θ̇| − θ̇_max + δ_θ̇` (rad/s) |
//! | `Reach{r}` | z7, z8 | 1 | `reach_margin + δ_distance` (m) |
//! | `FloorEe{r}` | z9, z10 | 1 | `δ_distance − (z_EE − floor_z − ρ_EE)` |
//! | `FloorJ5{r}` | z11, z12 | 1 | `δ_distance − (z_J5 − floor_z − ρ_J5)` |
//! | `RobotRobot` | z13 | 49 / 64 | `δ_robot − d` (joint-point or capsule distance) |
//! | `Phase` | z14 | 7 | `δ_phase − (φ_i − asin(ρ_i/‖p_i − t‖))` (rad) |
//! | `Lamp` | z15 | 7 / 32 | `δ_distance − d` |
//! | `Walls{r}` | z16–19, z20–23 | 28 (wall-major) | `δ_distance − (n·(p − p_wall) − ρ_p)` |
//! | `Ceiling{r}` | — | 7 | `δ_ceiling − (ceiling_z − z_p − ρ_p)` |
//! | `FloorLinks{r}` | — | 4 (J2–J4, J6) | `δ_distance − (z_p − floor_z − ρ_p)` |
//!
//! r is the [`Robot::index`]: 0 is GP12₁, 1 is GP12₂; rows of GP12₁ come first in each pair
//! of families. Points `p` are the seven joint points J1..J6, EE of
//! [`crate::mapping::eval::RobotSample::points`]; the target centre `t` is GP12₂'s EE point.
//! The joint-point model has 183 rows (the thesis' 161 plus 14 ceiling and 8 floor rows), the
//! capsule model 223. With the floor rows of z9, z11 and `FloorLinks`, every moving joint
//! point — hence, with the radii, every link capsule and the payload — is kept off the floor,
//! not only J5 and the EE point as in the thesis. The layout and the row names are in
//! [`rows_per_sample`], [`family_of`] and [`constraint_names`].
//!
//! # Collision models
//!
//! - [`CollisionModel::JointPoints`] (the thesis): point–point distances, point–plane
//!   distances, all radii ρ = 0.
//! - [`CollisionModel::Capsules`] (default): each robot is 8 capsules — the base column (base
//!   origin → J1, `base_radius_m`), the six links between consecutive joint points
//!   (`link_radii_m`) and the payload as a ball at the EE point (GP12₁: the camera body,
//!   radius = the distance from the optical centre to the far corner of its box; GP12₂: the
//!   mock-up, radius = its largest semi-axis, both conservative). Robot–robot is all 8 × 8
//!   capsule pairs; the lamp is its body (capsule along the beam axis) and its stand (vertical
//!   capsule from the floor to the aperture centre), checked against all 8 capsules of both
//!   robots (the thesis checks GP12₁ only). Plane distances of a capsule are attained at an
//!   end, so the plane rows stay per point with ρ_p the largest radius of the capsules meeting
//!   at p; the phase rows subtract the angular radius of the capsules at each point. The same
//!   margins δ apply to surface distances, which is conservative with respect to the thesis.
//!
//! # Consumers
//!
//! One set-up, [`Constraints::new`] (the robots of a leg's hemisphere are built and kept
//! inside, so every row is evaluated for the robots the constraints were made for), serves
//! three callers:
//!
//! - the optimiser: [`Constraints::leg_values`] and [`Constraints::sample_values`] write every
//!   row of every sample, closed-form capsule distances ([`DistanceBackend::ClosedForm`]);
//! - the verifier's per-state check, [`Constraints::check`] and [`check_state`]: every row of
//!   an arbitrary joint state, reported as [`Violation`]s, with the [`DistanceBackend`] the
//!   caller names behind a safe broad phase;
//! - the continuous-time proof between plan samples ([`Constraints::certify_interval`],
//!   [`Constraints::row_upper_bounds`], [`Constraints::unproved_instants`]) of a
//!   [`HermiteInterval`]; [`check_motion`] combines the last two into the check of a whole
//!   motion, which the plan verifier and the leg solver share.
//!
//! [`collision`] is the parry boundary (the two distance backends).

use gp12_kin::{Gp12, Joints};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::facility::{Facility, Plane, Robot};
use crate::leg::Hemisphere;
use crate::mapping::eval::{LegEval, SampleEval};
use collision::Capsule;

mod check;
pub mod collision;
mod motion;
mod proof;
mod rows;

pub use check::{check_state, Violation};
pub use motion::{
    check_motion, to_ns, Check, MotionReport, MotionViolation, TimedState, STEP_TOLERANCE_RAD,
};
pub use proof::{
    hermite_state, joint_point_motion, uniform_fraction, HermiteInterval, LEAF_INSTANTS, PROOF_TOL,
};
pub use rows::{
    constraint_names, family_of, rows_per_sample, Family, FLOOR_LINK_POINTS, POINT_NAMES,
    SHAPE_NAMES,
};

/// How distances between the robots, the lamp and the room are modelled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CollisionModel {
    /// Link capsules, payload balls, lamp body and stand capsules (default).
    #[default]
    Capsules,
    /// The thesis' joint points (7 per robot), point–point and point–plane distances.
    JointPoints,
}

/// How capsule–capsule distances (robot–robot and lamp rows of the capsule model) are
/// computed; the two agree to 2e-5 m outside deep overlaps (`tests/constraints_geometry.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistanceBackend {
    /// The closed-form segment–segment distance ([`collision::signed_distance`]): the
    /// optimiser's rows and the proof, and the verifier between plan samples.
    ClosedForm,
    /// parry's contact query ([`collision::signed_distance_parry`], the closed form where parry
    /// does not answer): the verifier at plan samples, so the plan check does not rest on the
    /// optimiser's distance code alone.
    Parry,
}

/// parry's prediction distance, far beyond any room size: every pair is answered.
const PARRY_PREDICTION_M: f64 = 1e3;

impl DistanceBackend {
    /// Signed distance between two capsules, m (negative on overlap).
    pub fn signed_distance(self, a: &Capsule, b: &Capsule) -> f64 {
        match self {
            DistanceBackend::ClosedForm => collision::signed_distance(a, b),
            DistanceBackend::Parry => collision::signed_distance_parry(a, b, PARRY_PREDICTION_M)
                .unwrap_or_else(|| collision::signed_distance(a, b)),
        }
    }
}

/// One robot's joint positions and rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    /// Joint positions, rad.
    pub q: Joints,
    /// Joint rates, rad/s.
    pub qdot: Joints,
}

/// One robot's state as the row writers see it.
#[derive(Clone, Copy, Debug)]
pub struct RobotState<'a> {
    /// Joint positions, rad.
    pub q: &'a Joints,
    /// Joint rates, rad/s.
    pub qdot: &'a Joints,
    /// Signed reach margin, m.
    pub reach_margin: f64,
    /// J1..J6, EE in {G}.
    pub points: &'a [Point3<f64>; 7],
}

/// Constraint set-up errors.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ConstraintError {
    /// A facility value the constraints need is invalid (non-finite or negative radius...).
    #[error("invalid facility for the constraints: {0}")]
    Facility(&'static str),
    /// parry does not answer the capsule queries (should not happen).
    #[error("parry cannot answer capsule contact queries")]
    Unsupported,
    /// The kinematics failed on the state checked.
    #[error("kinematics failed: {0}")]
    Kinematics(gp12_kin::KinError),
    /// The output slice has the wrong length.
    #[error("constraint output has length {got}, expected {expected}")]
    Length {
        /// Given length.
        got: usize,
        /// Expected length.
        expected: usize,
    },
}

/// The per-sample constraint evaluator, set up once per facility, leg hemisphere and model.
#[derive(Clone, Debug)]
pub struct Constraints {
    model: CollisionModel,
    rows: usize,
    /// Family and index within it of every row ([`family_of`], looked up once).
    table: Vec<(Family, usize)>,
    /// Both robots' kinematic models (limits, base poses, tools), in [`Robot::index`] order.
    robots: [Gp12; 2],
    /// Capsule radii per robot: base, 6 links, payload.
    radii: [[f64; 8]; 2],
    /// Effective radius at each joint point (capsule model; 0 for joint points).
    point_radii: [[f64; 7]; 2],
    walls: [Plane; 4],
    floor: Plane,
    ceiling: Plane,
    /// `|n × ω_S|` per robot for the planes in the order floor, ceiling, walls (ω_S the S
    /// axis, fixed by the base pose): how much turning S can move a point towards the plane
    /// ([`proof`]).
    s_axis_factors: [[f64; 6]; 2],
    lamp: Point3<f64>,
    lamp_body: Capsule,
    lamp_stand: Capsule,
    d_theta: f64,
    d_theta_dot: f64,
    d_distance: f64,
    d_robot: f64,
    d_phase: f64,
    d_ceiling: f64,
}

/// Largest row count of any model (223, capsules) rounded up: per-state checks and proofs
/// keep one sample's rows on the stack in a [`RowBuffer`].
const MAX_ROWS: usize = 256;

/// Stack storage for the rows of one sample, so that checking a state or proving a piece does
/// not allocate.
struct RowBuffer([f64; MAX_ROWS]);

impl RowBuffer {
    fn new() -> RowBuffer {
        RowBuffer([0.0; MAX_ROWS])
    }

    /// The first `n` (≤ [`MAX_ROWS`]) entries.
    fn rows(&mut self, n: usize) -> &mut [f64] {
        &mut self.0[..n]
    }
}

/// A bounding sphere: centre and radius, m.
type Sphere = (Point3<f64>, f64);

/// Bounding sphere of a capsule: centre at the axis midpoint, radius half the axis length
/// plus the capsule radius (every point of the capsule is inside it).
fn bounding_sphere(c: &Capsule) -> Sphere {
    let m = nalgebra::center(&c.a, &c.b);
    (m, 0.5 * (c.b - c.a).norm() + c.radius)
}

/// How the row writers answer capsule–capsule distances: a [`DistanceBackend`], with or
/// without the broad phase.
///
/// The broad phase (`screened`) answers a capsule pair whose bounding spheres ([`Sphere`]:
/// centre at the axis midpoint, radius half the axis plus the capsule radius) are farther
/// apart than the row's margin with the sphere distance, a lower bound of the true distance,
/// so the row value (`margin − distance`) is an upper bound that is already negative. Rows
/// that could be violated are computed by the backend, so the set of violations and their
/// values are those without the broad phase; only the values of clearly satisfied rows
/// differ. It is therefore used for checks only, never for the optimiser's rows.
#[derive(Clone, Copy, Debug)]
struct Distances {
    backend: DistanceBackend,
    screened: bool,
}

impl Distances {
    /// Every pair by `backend`.
    fn exact(backend: DistanceBackend) -> Distances {
        Distances {
            backend,
            screened: false,
        }
    }

    /// `backend` behind the broad phase.
    fn screened(backend: DistanceBackend) -> Distances {
        Distances {
            backend,
            screened: true,
        }
    }

    /// The bounding spheres of `shapes` when screened (unused placeholders otherwise).
    fn spheres<const N: usize>(&self, shapes: &[Capsule; N]) -> [Sphere; N] {
        if self.screened {
            std::array::from_fn(|k| bounding_sphere(&shapes[k]))
        } else {
            [(Point3::origin(), 0.0); N]
        }
    }

    /// Signed distance of `a` and `b` (bounding spheres `sa`, `sb`) for a row `margin −
    /// distance`.
    fn between(&self, a: &Capsule, sa: Sphere, b: &Capsule, sb: Sphere, margin: f64) -> f64 {
        if self.screened {
            let reach = sa.1 + sb.1 + margin;
            let d2 = (sa.0 - sb.0).norm_squared();
            if reach > 0.0 && d2 > reach * reach {
                return d2.sqrt() - sa.1 - sb.1;
            }
        }
        self.backend.signed_distance(a, b)
    }
}

/// A cursor over one sample's rows: the row writers push their values in row order.
struct RowWriter<'o> {
    out: &'o mut [f64],
    next: usize,
}

impl RowWriter<'_> {
    fn push(&mut self, v: f64) {
        self.out[self.next] = v;
        self.next += 1;
    }
}

impl Constraints {
    /// Sets up the constraints in `facility` (margins, room, lamp, link radii, payload sizes)
    /// for both robots of a leg on `hemisphere` ([`Facility::kinematics`]: limits, base poses,
    /// tools), which the constraints keep for every later check and proof.
    ///
    /// # Errors
    /// Non-finite or negative sizes, or parry refusing capsule queries.
    pub fn new(
        facility: &Facility,
        hemisphere: Hemisphere,
        model: CollisionModel,
    ) -> Result<Constraints, ConstraintError> {
        if !collision::parry_supports_capsules() {
            return Err(ConstraintError::Unsupported);
        }
        let robots = facility.kinematics(hemisphere);
        let radii = capsule_radii(facility)?;
        let mut point_radii = [[0.0; 7]; 2];
        if model == CollisionModel::Capsules {
            for (p, r) in point_radii.iter_mut().zip(&radii) {
                for k in 0..7 {
                    // Point k joins capsule k (ending at it) and k+1 (starting at it).
                    p[k] = r[k].max(r[k + 1]);
                }
            }
        }
        let [floor, ceiling] = facility.room.floor_ceiling();
        let walls = facility.room.walls();
        let planes = [&floor, &ceiling, &walls[0], &walls[1], &walls[2], &walls[3]];
        let s_axis_factors = robots.map(|robot| {
            let s_axis = robot.t_g_b.rotation * Vector3::z();
            planes.map(|p| p.normal.cross(&s_axis).norm())
        });
        let lamp = facility.lamp.position();
        let (b0, b1) = facility.lamp.body_segment();
        let lamp_body = Capsule::new(b0, b1, facility.lamp.body_radius_m);
        let foot = Point3::new(lamp.x, lamp.y, facility.room.floor_z);
        let lamp_stand = Capsule::new(foot, lamp, facility.lamp.stand_radius_m);
        let mg = &facility.margins;
        let vals = [
            mg.theta_deg,
            mg.theta_dot_rad_s,
            mg.distance_m,
            mg.robot_m,
            mg.phase_deg,
            mg.ceiling_m,
            lamp_body.radius,
            lamp_stand.radius,
        ];
        if vals.iter().any(|v| !v.is_finite())
            || !(lamp_body.radius >= 0.0 && lamp_stand.radius >= 0.0)
        {
            return Err(ConstraintError::Facility("margins or lamp"));
        }
        let table = rows::families(model)
            .into_iter()
            .flat_map(|(f, n)| (0..n).map(move |i| (f, i)))
            .collect();
        Ok(Constraints {
            model,
            rows: rows_per_sample(model),
            table,
            robots,
            radii,
            point_radii,
            walls,
            floor,
            ceiling,
            s_axis_factors,
            lamp,
            lamp_body,
            lamp_stand,
            d_theta: mg.theta_deg.to_radians(),
            d_theta_dot: mg.theta_dot_rad_s,
            d_distance: mg.distance_m,
            d_robot: mg.robot_m,
            d_phase: mg.phase_deg.to_radians(),
            d_ceiling: mg.ceiling_m,
        })
    }

    /// The collision model.
    pub fn model(&self) -> CollisionModel {
        self.model
    }

    /// Rows per sample.
    pub fn rows_per_sample(&self) -> usize {
        self.rows
    }

    /// Both robots' kinematic models, in [`Robot::index`] order.
    pub fn robots(&self) -> &[Gp12; 2] {
        &self.robots
    }

    /// The 8 capsules of `robot` (capsule model) from its joint points.
    pub fn capsules(&self, robot: Robot, points: &[Point3<f64>; 7]) -> [Capsule; 8] {
        let i = robot.index();
        let r = &self.radii[i];
        let base = Point3::from(self.robots[i].t_g_b.translation.vector);
        let mut c = [Capsule::ball(points[6], r[7]); 8];
        c[0] = Capsule::new(base, points[0], r[0]);
        for k in 0..6 {
            c[k + 1] = Capsule::new(points[k], points[k + 1], r[k + 1]);
        }
        c
    }

    /// The lamp's two capsules in {G}: its body (aperture → back end along the beam axis) and
    /// its stand (from the floor under the aperture centre up to it).
    pub fn lamp_capsules(&self) -> [Capsule; 2] {
        [self.lamp_body, self.lamp_stand]
    }

    /// Values of one sample's rows into `out` (length [`Constraints::rows_per_sample`]), with
    /// the capsule distances of `backend` for every pair.
    ///
    /// # Errors
    /// Wrong output length.
    pub fn sample_values(
        &self,
        state: [RobotState<'_>; 2],
        backend: DistanceBackend,
        out: &mut [f64],
    ) -> Result<(), ConstraintError> {
        self.write_rows(&state, out, Distances::exact(backend))
    }

    /// Values of one sample's rows into `out` (length [`Constraints::rows_per_sample`]) behind
    /// the broad phase of [`Constraints::check`]: every row that could be violated has its
    /// exact value (closed-form distances), a capsule pair whose bounding spheres are clearly
    /// apart gets the sphere distance (its row is then a negative upper bound). For screening
    /// many states, e.g. the hosting envelope; the optimiser uses [`Constraints::leg_values`].
    ///
    /// # Errors
    /// Wrong output length.
    pub fn screened_values(
        &self,
        state: [RobotState<'_>; 2],
        out: &mut [f64],
    ) -> Result<(), ConstraintError> {
        self.write_rows(
            &state,
            out,
            Distances::screened(DistanceBackend::ClosedForm),
        )
    }

    /// The family and the index within it of per-sample row `row` (see [`family_of`]).
    pub fn family_of_row(&self, row: usize) -> Option<(Family, usize)> {
        self.table.get(row).copied()
    }

    /// The largest of `robot`'s joint-limit and reach rows (z1–z4, z7/z8) for joints `q` and
    /// reach margin `reach_margin`, and its family: the rows that need IK only, so a screen can
    /// reject a state before forward kinematics, rates and distances. Equal to the largest of
    /// those rows in [`Constraints::sample_values`].
    pub fn kinematic_worst(&self, robot: Robot, q: &Joints, reach_margin: f64) -> (f64, Family) {
        let limits = &self.robots[robot.index()].limits;
        let mut worst = (reach_margin + self.d_distance, Family::Reach { robot });
        for ((&q, &hi), &lo) in q.iter().zip(&limits.upper).zip(&limits.lower) {
            let upper = q - hi + self.d_theta;
            if upper > worst.0 {
                worst = (upper, Family::JointUpper { robot });
            }
            let lower = -q + lo + self.d_theta;
            if lower > worst.0 {
                worst = (lower, Family::JointLower { robot });
            }
        }
        worst
    }

    /// Values of every sample of `eval` into `out` (sample-major, `samples × rows`): the
    /// optimiser's rows, closed-form distances.
    ///
    /// # Errors
    /// Wrong output length.
    pub fn leg_values(&self, eval: &LegEval, out: &mut [f64]) -> Result<(), ConstraintError> {
        let n = self.rows;
        if out.len() != n * eval.samples.len() {
            return Err(ConstraintError::Length {
                got: out.len(),
                expected: n * eval.samples.len(),
            });
        }
        let distances = Distances::exact(DistanceBackend::ClosedForm);
        for (s, o) in eval.samples.iter().zip(out.chunks_exact_mut(n)) {
            self.write_rows(&state_of(s), o, distances)?;
        }
        Ok(())
    }

    /// Every row of one state into `out`, in the order of [`rows::families`].
    fn write_rows(
        &self,
        st: &[RobotState<'_>; 2],
        out: &mut [f64],
        distances: Distances,
    ) -> Result<(), ConstraintError> {
        if out.len() != self.rows {
            return Err(ConstraintError::Length {
                got: out.len(),
                expected: self.rows,
            });
        }
        let mut w = RowWriter { out, next: 0 };
        self.joint_limit_rows(st, &mut w);
        self.speed_rows(st, &mut w);
        self.reach_rows(st, &mut w);
        self.floor_point_rows(st, 6, &mut w);
        self.floor_point_rows(st, 4, &mut w);
        let caps = match self.model {
            CollisionModel::Capsules => {
                Some(Robot::BOTH.map(|r| self.capsules(r, st[r.index()].points)))
            }
            CollisionModel::JointPoints => None,
        };
        self.robot_robot_rows(st, caps.as_ref(), distances, &mut w);
        self.phase_rows(st, &mut w);
        self.lamp_rows(st, caps.as_ref(), distances, &mut w);
        self.wall_rows(st, &mut w);
        self.ceiling_rows(st, &mut w);
        self.floor_link_rows(st, &mut w);
        debug_assert_eq!(w.next, self.rows);
        Ok(())
    }

    /// z1–z4: `θ − θ⁺ + δ_θ` then `−θ + θ⁻ + δ_θ`, per robot.
    fn joint_limit_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for (s, robot) in st.iter().zip(&self.robots) {
            for j in 0..6 {
                w.push(s.q[j] - robot.limits.upper[j] + self.d_theta);
            }
            for j in 0..6 {
                w.push(-s.q[j] + robot.limits.lower[j] + self.d_theta);
            }
        }
    }

    /// z5, z6: `|θ̇| − θ̇_max + δ_θ̇`.
    fn speed_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for (s, robot) in st.iter().zip(&self.robots) {
            for j in 0..6 {
                w.push(s.qdot[j].abs() - robot.limits.speed[j] + self.d_theta_dot);
            }
        }
    }

    /// z7, z8: `reach_margin + δ_distance`.
    fn reach_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for s in st {
            w.push(s.reach_margin + self.d_distance);
        }
    }

    /// z9, z10 (`point` 6, the EE) or z11, z12 (`point` 4, J5): `δ_distance − (z_p − floor_z
    /// − ρ_p)`.
    fn floor_point_rows(&self, st: &[RobotState<'_>; 2], point: usize, w: &mut RowWriter<'_>) {
        for (s, rho) in st.iter().zip(&self.point_radii) {
            w.push(self.d_distance - (self.floor.distance(&s.points[point]) - rho[point]));
        }
    }

    /// z13: `δ_robot − d` for every GP12₁ × GP12₂ pair of joint points or capsules.
    fn robot_robot_rows(
        &self,
        st: &[RobotState<'_>; 2],
        caps: Option<&[[Capsule; 8]; 2]>,
        distances: Distances,
        w: &mut RowWriter<'_>,
    ) {
        let (cam, tgt) = (Robot::Camera.index(), Robot::Target.index());
        match caps {
            None => {
                for a in st[cam].points {
                    for b in st[tgt].points {
                        w.push(self.d_robot - (a - b).norm());
                    }
                }
            }
            Some(caps) => {
                let (c0, c1) = (&caps[cam], &caps[tgt]);
                let (s0, s1) = (distances.spheres(c0), distances.spheres(c1));
                for (a, sa) in c0.iter().zip(s0) {
                    for (b, sb) in c1.iter().zip(s1) {
                        w.push(self.d_robot - distances.between(a, sa, b, sb, self.d_robot));
                    }
                }
            }
        }
    }

    /// z14, the no-shadow condition: `δ_phase − (φ_i − α_i)` per GP12₁ point, with φ_i the
    /// angle at the target centre between the lamp and the point and α_i the angular radius
    /// `asin(ρ_i / ‖p_i − t‖)` of the capsules at the point (π/2 when the target is inside
    /// them; 0 for joint points).
    fn phase_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        let cam = Robot::Camera.index();
        let t = st[Robot::Target].points[6];
        let to_lamp: Vector3<f64> = self.lamp - t;
        for (p, &rho) in st[cam].points.iter().zip(&self.point_radii[cam]) {
            let b = p - t;
            let phi = to_lamp.cross(&b).norm().atan2(to_lamp.dot(&b));
            let nb = b.norm();
            let ang = if rho > 0.0 {
                if nb > rho {
                    (rho / nb).asin()
                } else {
                    core::f64::consts::FRAC_PI_2
                }
            } else {
                0.0
            };
            w.push(self.d_phase - (phi - ang));
        }
    }

    /// z15: `δ_distance − d` from the lamp, GP12₁'s joint points (the thesis) or every
    /// capsule of both robots against the lamp body and stand.
    fn lamp_rows(
        &self,
        st: &[RobotState<'_>; 2],
        caps: Option<&[[Capsule; 8]; 2]>,
        distances: Distances,
        w: &mut RowWriter<'_>,
    ) {
        match caps {
            None => {
                for p in st[Robot::Camera].points {
                    w.push(self.d_distance - (p - self.lamp).norm());
                }
            }
            Some(caps) => {
                let [lb, ls] = distances.spheres(&[self.lamp_body, self.lamp_stand]);
                let margin = self.d_distance;
                for c in caps {
                    for (s, ss) in c.iter().zip(distances.spheres(c)) {
                        w.push(margin - distances.between(s, ss, &self.lamp_body, lb, margin));
                        w.push(margin - distances.between(s, ss, &self.lamp_stand, ls, margin));
                    }
                }
            }
        }
    }

    /// z16–z23: `δ_distance − (n·(p − p_wall) − ρ_p)`, per robot wall-major.
    fn wall_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for (s, rho) in st.iter().zip(&self.point_radii) {
            for wall in &self.walls {
                for (p, r) in s.points.iter().zip(rho) {
                    w.push(self.d_distance - (wall.distance(p) - r));
                }
            }
        }
    }

    /// Ceiling: `δ_ceiling − (ceiling_z − z_p − ρ_p)` for every point.
    fn ceiling_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for (s, rho) in st.iter().zip(&self.point_radii) {
            for (p, r) in s.points.iter().zip(rho) {
                w.push(self.d_ceiling - (self.ceiling.distance(p) - r));
            }
        }
    }

    /// Floor of the links: `δ_distance − (z_p − floor_z − ρ_p)` at [`FLOOR_LINK_POINTS`].
    fn floor_link_rows(&self, st: &[RobotState<'_>; 2], w: &mut RowWriter<'_>) {
        for (s, rho) in st.iter().zip(&self.point_radii) {
            for k in FLOOR_LINK_POINTS {
                let d = self.floor.distance(&s.points[k]) - rho[k];
                w.push(self.d_distance - d);
            }
        }
    }
}

/// Capsule radii of both robots (base column, six links, payload), checked finite and ≥ 0.
/// The payload of GP12₁ is the camera body, a ball reaching the far corner of its box from the
/// optical centre; that of GP12₂ the mock-up, a ball of its largest semi-axis.
pub(crate) fn capsule_radii(facility: &Facility) -> Result<[[f64; 8]; 2], ConstraintError> {
    let cam = facility.camera.body_size_m;
    let cam_r = (cam[0] * cam[0] + 0.25 * cam[1] * cam[1] + 0.25 * cam[2] * cam[2]).sqrt();
    let semi = facility.mockup.semi_axes();
    let mock_r = semi.x.abs().max(semi.y.abs()).max(semi.z.abs());
    let radii = Robot::BOTH.map(|robot| {
        let m = &facility.robots[robot];
        let mut r = [0.0; 8];
        r[0] = m.base_radius_m;
        r[1..7].copy_from_slice(&m.link_radii_m);
        r[7] = match robot {
            Robot::Camera => cam_r,
            Robot::Target => mock_r,
        };
        r
    });
    if radii
        .iter()
        .flatten()
        .any(|r| !(r.is_finite() && *r >= 0.0))
    {
        return Err(ConstraintError::Facility("capsule radius"));
    }
    Ok(radii)
}

/// The constraint view of an evaluated sample.
pub fn state_of(s: &SampleEval) -> [RobotState<'_>; 2] {
    Robot::BOTH.map(|robot| {
        let r = s.robot(robot);
        RobotState {
            q: &r.q,
            qdot: &r.qdot,
            reach_margin: r.reach_margin,
            points: &r.points,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_fits_the_row_buffer() {
        for model in [CollisionModel::Capsules, CollisionModel::JointPoints] {
            assert!(rows_per_sample(model) <= MAX_ROWS, "{model:?}");
        }
    }

    #[test]
    fn the_backends_agree_on_separated_capsules() {
        let a = Capsule::new(Point3::origin(), Point3::new(1.0, 0.0, 0.0), 0.1);
        let b = Capsule::new(
            Point3::new(0.3, 0.5, 0.2),
            Point3::new(0.6, 0.4, -0.3),
            0.05,
        );
        let closed = DistanceBackend::ClosedForm.signed_distance(&a, &b);
        let parry = DistanceBackend::Parry.signed_distance(&a, &b);
        assert!(
            closed > 0.2 && (closed - parry).abs() < 2e-5,
            "{closed} {parry}"
        );
    }

    #[test]
    fn the_robots_are_those_of_the_hemisphere() {
        let f = Facility::raffaello();
        for h in [Hemisphere::North, Hemisphere::South] {
            let c = Constraints::new(&f, h, CollisionModel::default()).unwrap();
            assert_eq!(c.robots(), &f.kinematics(h));
        }
        let north = Constraints::new(&f, Hemisphere::North, CollisionModel::default()).unwrap();
        let south = Constraints::new(&f, Hemisphere::South, CollisionModel::default()).unwrap();
        let t = Robot::Target.index();
        assert_ne!(north.robots()[t].t_j6_ee, south.robots()[t].t_j6_ee);
    }
}
