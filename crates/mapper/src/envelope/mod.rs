//! The hosting envelope: which mission samples the facility can host at all, and why the
//! others cannot.
//!
//! A leg sample is *hostable* when some placement holds it on its own: x₁ anywhere in its
//! period, x₃ anywhere in its bounds, x₂ = 0, the mock-up face of the leg's hemisphere, the
//! IK branches of the mapper core, and every row of [`Constraints`] ≤ 0 (joint limits, speeds,
//! reach, floor, walls, ceiling, robot–robot, lamp phase and lamp collision, with the
//! facility's margins). A mission sample is hostable when one of the legs that hold it hosts
//! it next to a hostable neighbour in that leg: a piece has two samples at least, so a lone
//! hostable leg sample (its neighbours unhostable) cannot be mapped, and the mission sample
//! counts as its closer neighbour ([`MissionHosting::binding`], [`MissionHosting::worst`]).
//! A hostable sample is not yet a mapped one — a piece of a leg needs one placement for
//! all its samples, and a controller-rate motion between them — but an unhostable sample
//! cannot be mapped by any placement, so the leg solver leaves it out without solving.
//!
//! # Method
//!
//! Per leg sample, on a grid of [`EnvelopeSettings::x1_cells`] × [`EnvelopeSettings::x3_cells`]
//! placements:
//!
//! 1. IK of both robots gives the joint-limit and reach rows ([`Constraints::kinematic_worst`]),
//!    a lower bound of the largest row: a cell they reject costs two IK solutions.
//! 2. The other cells get forward kinematics, the IVK rates and every row, behind the broad
//!    phase of [`Constraints::screened_values`] (exact wherever a row could be violated).
//!    The feasible cells form the sample's [`CellSet`].
//! 3. When no cell is feasible, the cells are visited in increasing order of their lower
//!    bound and fully evaluated until the bound exceeds the best value found (branch and
//!    bound: the grid's minimum of the largest row, exactly). When that minimum is small
//!    (below `REFINE_BELOW`), the SQP of [`crate::optimise::sqp`] refines the point on the
//!    sample's rows alone, x₂ held at 0, no cost (a feasibility problem: a local minimiser of
//!    the violation, or a feasible point in a region narrower than a cell). A refined point
//!    with every row ≤ 0 makes the sample hostable; otherwise the family of the largest row at
//!    the best point is the sample's [`Binding`]: the constraint that binds closest.
//!
//! Samples are independent, so the result is the same for any thread count.
//!
//! # Pieces
//!
//! [`Envelope::pieces`] cuts a leg where the hostable samples run out or where no single
//! placement can hold the piece: the cell sets of its samples, each turned back by the drift
//! x₂ t a candidate x₂ gives, stop intersecting for every candidate. The intersection seeds
//! the piece's SQP.

use std::collections::BTreeMap;

use gp12_kin::{fk, ik, ivk_with_jacobian, jacobian, IkRequest, Joints};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::constraints::{
    CollisionModel, ConstraintError, Constraints, DistanceBackend, Family, RobotState,
};
use crate::facility::{Facility, Robot};
use crate::leg::Leg;
use crate::mapping::{MapError, MapperCore};
use crate::mission::Mission;
use crate::optimise::sqp::{self, EvalError, Problem, SearchBox, SqpSettings};
use crate::placement::X;

mod pieces;

pub use pieces::{HostedPiece, Stretch};

/// Settings of [`envelope`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvelopeSettings {
    /// x₁ cells over its range (default 36: 10° over the full turn).
    pub x1_cells: usize,
    /// x₃ values over its bounds, ends included (default 9).
    pub x3_cells: usize,
    /// Refine a sample no cell hosts with the SQP from its best cell (default true).
    pub refine: bool,
    /// Collision model of the rows (default: the leg solver's, capsules).
    pub collision: CollisionModel,
    /// Leg samples per work unit of the parallel loop (default 64).
    pub block: usize,
    /// Worker threads; `None` = rayon's current pool.
    #[serde(skip)]
    pub threads: Option<usize>,
}

impl Default for EnvelopeSettings {
    fn default() -> Self {
        EnvelopeSettings {
            x1_cells: 36,
            x3_cells: 9,
            refine: true,
            collision: CollisionModel::default(),
            block: 64,
            threads: None,
        }
    }
}

/// Errors of [`envelope`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EnvelopeError {
    /// A grid of fewer than 2 × 2 cells, or a zero block.
    #[error("envelope grid must have at least 2 x1 cells and 2 x3 values, and a block ≥ 1")]
    Grid,
    /// A leg the mapper core refuses.
    #[error("leg {leg}: {error}")]
    Leg {
        /// Leg id.
        leg: usize,
        /// What is wrong.
        error: MapError,
    },
    /// The constraints cannot be set up for this facility.
    #[error(transparent)]
    Constraints(#[from] ConstraintError),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(String),
}

/// The constraint family that binds closest at a sample no placement hosts (or, at a hostable
/// sample, the one with the least slack at the placement found).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Binding {
    /// A wrist centre out of reach (z7, z8).
    Reach,
    /// A joint limit (z1–z4).
    JointLimit,
    /// A joint speed (z5, z6).
    Speed,
    /// A joint speed at a near-singular pose (the rates' damped fallback was needed).
    Singularity,
    /// The floor (z9–z12 and the links' floor rows).
    Floor,
    /// The ceiling.
    Ceiling,
    /// The walls (z16–z23).
    Walls,
    /// The two robots too close (z13).
    RobotRobot,
    /// GP12₁ in the lamp's beam seen from the target: shadow, or the phase angle (z14).
    Shadow,
    /// A robot touching the lamp body or stand (z15).
    Lamp,
    /// The mission sample is in no leg (a single sample between cuts): nothing to host.
    NoLeg,
}

impl Binding {
    /// Every binding, in a fixed order.
    pub const ALL: [Binding; 11] = [
        Binding::Reach,
        Binding::JointLimit,
        Binding::Speed,
        Binding::Singularity,
        Binding::Floor,
        Binding::Ceiling,
        Binding::Walls,
        Binding::RobotRobot,
        Binding::Shadow,
        Binding::Lamp,
        Binding::NoLeg,
    ];

    /// The binding of a row family; `damped` says whether the robot's rates needed the damped
    /// fallback (a speed row there is a singularity).
    pub fn of(family: Family, damped: [bool; 2]) -> Binding {
        match family {
            Family::Reach { .. } => Binding::Reach,
            Family::JointUpper { .. } | Family::JointLower { .. } => Binding::JointLimit,
            Family::Speed { robot } if damped[robot.index()] => Binding::Singularity,
            Family::Speed { .. } => Binding::Speed,
            Family::FloorEe { .. } | Family::FloorJ5 { .. } | Family::FloorLinks { .. } => {
                Binding::Floor
            }
            Family::Ceiling { .. } => Binding::Ceiling,
            Family::Walls { .. } => Binding::Walls,
            Family::RobotRobot => Binding::RobotRobot,
            Family::Phase => Binding::Shadow,
            Family::Lamp => Binding::Lamp,
        }
    }

    /// Words for tables: `"reach"`, `"joint limit"`, …
    pub fn label(self) -> &'static str {
        match self {
            Binding::Reach => "reach",
            Binding::JointLimit => "joint limit",
            Binding::Speed => "joint speed",
            Binding::Singularity => "singularity",
            Binding::Floor => "floor",
            Binding::Ceiling => "ceiling",
            Binding::Walls => "walls",
            Binding::RobotRobot => "robot-robot",
            Binding::Shadow => "lamp shadow/phase",
            Binding::Lamp => "lamp collision",
            Binding::NoLeg => "in no leg",
        }
    }
}

impl core::fmt::Display for Binding {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.label())
    }
}

/// The placement grid of an envelope: x₁ cells over its range (the period when periodic) and
/// x₃ values over its bounds. Cell `c` is x₁ cell `c / x3_cells`, x₃ value `c % x3_cells`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// x₁ cells.
    pub x1_cells: usize,
    /// x₃ values.
    pub x3_cells: usize,
    /// x₁ range, rad.
    pub x1_rad: [f64; 2],
    /// Whether x₁ wraps.
    pub x1_periodic: bool,
    /// x₃ range.
    pub x3: [f64; 2],
}

impl Grid {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.x1_cells * self.x3_cells
    }

    /// Width of an x₁ cell, rad.
    pub fn x1_step(&self) -> f64 {
        let span = self.x1_rad[1] - self.x1_rad[0];
        if self.x1_periodic {
            span / self.x1_cells as f64
        } else {
            span / (self.x1_cells - 1) as f64
        }
    }

    /// Spacing of the x₃ values.
    pub fn x3_step(&self) -> f64 {
        (self.x3[1] - self.x3[0]) / (self.x3_cells - 1) as f64
    }

    /// (x₁, x₃) of cell `c`.
    pub fn point(&self, c: usize) -> [f64; 2] {
        let (i, k) = (c / self.x3_cells, c % self.x3_cells);
        [
            self.x1_rad[0] + self.x1_step() * i as f64,
            self.x3[0] + self.x3_step() * k as f64,
        ]
    }

    /// The cell nearest (x₁, x₃).
    pub fn nearest(&self, p: [f64; 2]) -> usize {
        let span = self.x1_rad[1] - self.x1_rad[0];
        let mut u = (p[0] - self.x1_rad[0]) / self.x1_step();
        if self.x1_periodic {
            u = u.rem_euclid(span / self.x1_step());
        }
        let i = (u.round() as usize).min(if self.x1_periodic {
            self.x1_cells
        } else {
            self.x1_cells - 1
        }) % self.x1_cells;
        let k = ((p[1] - self.x3[0]) / self.x3_step())
            .round()
            .clamp(0.0, (self.x3_cells - 1) as f64) as usize;
        i * self.x3_cells + k
    }
}

/// A set of grid cells (a bit set over [`Grid::cells`]).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellSet {
    bits: Vec<u64>,
    len: usize,
}

impl CellSet {
    /// The empty set over `len` cells.
    pub fn empty(len: usize) -> CellSet {
        CellSet {
            bits: vec![0; len.div_ceil(64)],
            len,
        }
    }

    /// Number of cells of the grid.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no cell is in the set.
    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|w| *w == 0)
    }

    /// Number of cells in the set.
    pub fn count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether cell `c` is in the set.
    pub fn contains(&self, c: usize) -> bool {
        c < self.len && self.bits[c / 64] >> (c % 64) & 1 == 1
    }

    /// Puts cell `c` in the set.
    pub fn insert(&mut self, c: usize) {
        if c < self.len {
            self.bits[c / 64] |= 1 << (c % 64);
        }
    }

    /// The cells in the set, in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len).filter(|&c| self.contains(c))
    }

    /// Intersects with `other` (same grid).
    pub fn intersect(&mut self, other: &CellSet) {
        for (a, b) in self.bits.iter_mut().zip(&other.bits) {
            *a &= b;
        }
    }

    /// The set moved by `shift` x₁ cells on `grid` (cell i goes to i + shift): wrapped when x₁
    /// is periodic, cells moved past the ends dropped otherwise.
    pub fn shifted(&self, grid: &Grid, shift: isize) -> CellSet {
        if shift == 0 {
            return self.clone();
        }
        let n1 = grid.x1_cells as isize;
        let mut out = CellSet::empty(self.len);
        for c in self.iter() {
            let (i, k) = ((c / grid.x3_cells) as isize, c % grid.x3_cells);
            let j = i + shift;
            let j = if grid.x1_periodic {
                j.rem_euclid(n1)
            } else if (0..n1).contains(&j) {
                j
            } else {
                continue;
            };
            out.insert(j as usize * grid.x3_cells + k);
        }
        out
    }
}

/// One leg sample in the envelope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleHosting {
    /// The smallest largest row found over the placements tried (≤ 0: hostable), in the
    /// row's unit.
    pub worst: f64,
    /// The family of the largest row at [`SampleHosting::best`].
    pub binding: Binding,
    /// The placement (x₁, x₃) at x₂ = 0 with that value.
    pub best: [f64; 2],
    /// The grid cells that host the sample.
    pub cells: CellSet,
}

impl SampleHosting {
    /// Whether a placement hosts the sample.
    pub fn hostable(&self) -> bool {
        self.worst <= 0.0
    }
}

/// One mission sample in the envelope.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionHosting {
    /// Whether a leg holding it hosts it next to a hostable neighbour (see the module docs).
    pub hostable: bool,
    /// The binding family (of the leg sample closest to being hosted when not hostable).
    pub binding: Binding,
    /// The smallest largest row over its leg samples (a lone hostable sample takes its closer
    /// neighbour's; +∞ when in no leg).
    pub worst: f64,
    /// Mission time since the epoch, s.
    pub t: f64,
    /// Range from the target centre, m (unscaled).
    pub range_m: f64,
    /// Phase angle Sun–target–spacecraft, deg.
    pub phase_deg: f64,
}

/// A run of consecutive mission samples that are all hostable or all not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HostRange {
    /// First and last mission sample (inclusive).
    pub samples: [usize; 2],
    /// Mission times of those samples, s since the epoch.
    pub t_s: [f64; 2],
    /// Whether the samples are hostable.
    pub hostable: bool,
    /// For a range not hostable: how many of its samples each family binds, most first.
    pub binding: Vec<(Binding, usize)>,
}

/// The hosting envelope of a mission in a facility.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// The placement grid.
    pub grid: Grid,
    /// Per leg (in the order of the legs given), per leg sample.
    pub legs: Vec<Vec<SampleHosting>>,
    /// Per mission sample.
    pub mission: Vec<MissionHosting>,
}

impl Envelope {
    /// Samples of the mission.
    pub fn mission_samples(&self) -> usize {
        self.mission.len()
    }

    /// Hostable mission samples.
    pub fn hostable(&self) -> usize {
        self.mission.iter().filter(|m| m.hostable).count()
    }

    /// Hostable share of the mission samples (0 for an empty mission).
    pub fn share(&self) -> f64 {
        if self.mission.is_empty() {
            0.0
        } else {
            self.hostable() as f64 / self.mission.len() as f64
        }
    }

    /// How many mission samples each family makes unhostable, most first (ties in
    /// [`Binding::ALL`] order).
    pub fn bindings(&self) -> Vec<(Binding, usize)> {
        count_bindings(
            self.mission
                .iter()
                .filter(|m| !m.hostable)
                .map(|m| m.binding),
        )
    }

    /// The mission as runs of hostable and unhostable samples.
    pub fn ranges(&self) -> Vec<HostRange> {
        let mut out: Vec<HostRange> = Vec::new();
        let mut start = 0;
        for k in 1..=self.mission.len() {
            let end_of_run =
                k == self.mission.len() || self.mission[k].hostable != self.mission[start].hostable;
            if end_of_run {
                let run = &self.mission[start..k];
                let hostable = run[0].hostable;
                out.push(HostRange {
                    samples: [start, k - 1],
                    t_s: [run[0].t, run[run.len() - 1].t],
                    hostable,
                    binding: if hostable {
                        Vec::new()
                    } else {
                        count_bindings(run.iter().map(|m| m.binding))
                    },
                });
                start = k;
            }
        }
        out
    }
}

/// How many times each binding occurs, most first (ties in [`Binding::ALL`] order).
pub(super) fn count_bindings(bindings: impl Iterator<Item = Binding>) -> Vec<(Binding, usize)> {
    let mut counts: BTreeMap<Binding, usize> = BTreeMap::new();
    for b in bindings {
        *counts.entry(b).or_default() += 1;
    }
    let mut v: Vec<(Binding, usize)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v
}

/// One placement of one sample, evaluated.
#[derive(Clone, Copy, Debug)]
struct Probe {
    /// Largest row (exact when > 0).
    worst: f64,
    /// Its binding.
    binding: Binding,
}

/// IK of both robots at one placement.
#[derive(Clone, Copy, Debug)]
struct Kinematic {
    q: [Joints; 2],
    reach: [f64; 2],
    /// The largest joint-limit or reach row: a lower bound of the largest row.
    lower: Probe,
    /// Whether both robots were solved.
    complete: bool,
}

/// What the grid's cells share over all samples: the turn `Rot(ᴳŝ, x₁)` of each x₁ cell and
/// the target centre of each x₃ value.
#[derive(Clone, Debug)]
struct GridCache {
    turns: Vec<UnitQuaternion<f64>>,
    turn_matrices: Vec<Matrix3<f64>>,
    targets: Vec<Vector3<f64>>,
}

impl GridCache {
    fn new(grid: &Grid, facility: &Facility) -> GridCache {
        let k = facility.lamp.sun_g();
        let turns: Vec<UnitQuaternion<f64>> = (0..grid.x1_cells)
            .map(|i| UnitQuaternion::from_axis_angle(&k, grid.point(i * grid.x3_cells)[0]))
            .collect();
        GridCache {
            turn_matrices: turns
                .iter()
                .map(|q| *q.to_rotation_matrix().matrix())
                .collect(),
            turns,
            targets: (0..grid.x3_cells)
                .map(|j| facility.target_centre(grid.point(j)[1]).coords)
                .collect(),
        }
    }
}

/// A leg sample's part of the commanded poses at x₂ = 0, for every cell: `R_F/S R_S/C` and
/// `R_F/S R_S/T` as quaternions and `R_F/S ˢr_C`, so a cell's poses are one quaternion
/// product and one rotation each (`R_G/S = Rot(ᴳŝ, x₁) R_F/S`, see [`crate::mapping`]).
#[derive(Clone, Copy, Debug)]
struct SampleFrame {
    q_f_c: UnitQuaternion<f64>,
    q_f_t: UnitQuaternion<f64>,
    r_f: Vector3<f64>,
}

impl SampleFrame {
    fn new(core: &MapperCore<'_>, i: usize) -> SampleFrame {
        let s = &core.leg().samples[i];
        let r_f_s = core.r_f_s();
        SampleFrame {
            q_f_c: UnitQuaternion::from_rotation_matrix(&(r_f_s * s.r_s_c)),
            q_f_t: UnitQuaternion::from_rotation_matrix(&(r_f_s * s.r_s_t)),
            r_f: r_f_s * s.r_s,
        }
    }

    /// EE poses `[GP12₁, GP12₂]` of grid cell `c`.
    fn poses(&self, cache: &GridCache, grid: &Grid, c: usize) -> [Isometry3<f64>; 2] {
        let (i, j) = (c / grid.x3_cells, c % grid.x3_cells);
        let turn = cache.turns[i];
        let p_t = cache.targets[j];
        let p_c = p_t + cache.turn_matrices[i] * self.r_f;
        [
            Isometry3::from_parts(Translation3::from(p_c), turn * self.q_f_c),
            Isometry3::from_parts(Translation3::from(p_t), turn * self.q_f_t),
        ]
    }
}

/// A bound of a robot's reach row from its EE position alone, before IK: the wrist centre
/// is within `offset` (|l₆| + |tool translation|) of the EE point, and J2 lies on a circle
/// of radius `radial` about the S axis at `shoulder`, so the J2–wrist-centre distance d of
/// [`gp12_kin::ik`]'s reach margin `max(d − d_max, d_min − d)` is within
/// `|p − shoulder| ± (offset + radial)`.
#[derive(Clone, Copy, Debug)]
struct ReachShell {
    shoulder: Point3<f64>,
    spread: f64,
    d_max: f64,
    d_min: f64,
    margin: f64,
}

impl ReachShell {
    fn new(robot: &gp12_kin::Gp12, margin: f64) -> ReachShell {
        let l = robot.links;
        let norm = |v: [f64; 3]| Vector3::from(v).norm();
        let l3 = norm(l[2]);
        let l45 = (Vector3::from(l[3]) + Vector3::from(l[4])).norm();
        ReachShell {
            shoulder: robot.t_g_b * Point3::new(0.0, 0.0, l[0][2] + l[1][2]),
            spread: norm(l[5]) + robot.t_j6_ee.translation.vector.norm() + l[1][0].hypot(l[1][1]),
            d_max: l3 + l45,
            d_min: (l3 - l45).abs(),
            margin,
        }
    }

    /// A lower bound of the reach row (`reach_margin + δ_distance`) at EE pose `pose`.
    fn bound(&self, pose: &Isometry3<f64>) -> f64 {
        let d = (Point3::from(pose.translation.vector) - self.shoulder).norm();
        ((d - self.spread) - self.d_max).max(self.d_min - (d + self.spread)) + self.margin
    }
}

/// The per-leg machinery: the mapper core, the constraints and a row buffer.
struct Prober<'c, 'a> {
    core: &'c MapperCore<'a>,
    cons: &'c Constraints,
    rows: Vec<f64>,
    shells: [ReachShell; 2],
    /// The off-grid placement the refinement found for a sample (leg index, x₁, x₃): the
    /// next sample tries it before its own SQP. Consecutive samples of a block only, so the
    /// result does not depend on how blocks are spread over threads.
    carried: Option<(usize, [f64; 2])>,
}

impl Prober<'_, '_> {
    /// IK of both robots at placement `x` of leg sample `i`: the joints, reach margins and
    /// the lower bound of the largest row from the joint-limit and reach rows.
    fn kinematic(
        &self,
        x: &X,
        i: usize,
    ) -> Result<([Joints; 2], [f64; 2], Probe, crate::mapping::Commanded), MapError> {
        let cmd = self.core.commanded(x, i)?;
        let k = self.solve_ik(&[cmd.t_g_c, cmd.t_g_t], i, false)?;
        Ok((k.q, k.reach, k.lower, cmd))
    }

    /// IK of both robots for EE poses `[GP12₁, GP12₂]` at leg sample `i`, GP12₂ first; with
    /// `early_exit`, GP12₁ is not solved when GP12₂'s rows already fail (then
    /// [`Kinematic::complete`] is false and the bound is GP12₂'s alone, still a lower bound).
    fn solve_ik(
        &self,
        poses: &[Isometry3<f64>; 2],
        i: usize,
        early_exit: bool,
    ) -> Result<Kinematic, MapError> {
        let branches = self.core.branches();
        let mut k = Kinematic {
            q: [[0.0; 6]; 2],
            reach: [0.0; 2],
            lower: Probe {
                worst: f64::NEG_INFINITY,
                binding: Binding::Reach,
            },
            complete: true,
        };
        for robot in [Robot::Target, Robot::Camera] {
            let r = robot.index();
            let sol = ik(
                &self.core.robots()[r],
                &poses[r],
                &IkRequest::Continuous {
                    branch: branches[r],
                    previous: None,
                },
            )
            .map_err(|error| MapError::Kinematics {
                sample: i,
                robot,
                error,
            })?;
            k.q[r] = sol.q;
            centre_turns(&mut k.q[r], &self.core.robots()[r].limits);
            k.reach[r] = sol.reach_margin;
            let (w, family) = self.cons.kinematic_worst(robot, &k.q[r], sol.reach_margin);
            if w > k.lower.worst {
                k.lower = Probe {
                    worst: w,
                    binding: Binding::of(family, [false; 2]),
                };
            }
            if early_exit && k.lower.worst > 0.0 && robot == Robot::Target {
                k.complete = false;
                break;
            }
        }
        Ok(k)
    }

    /// Every row at placement `x` of leg sample `i` (screened).
    fn full(&mut self, x: &X, i: usize, exact: bool) -> Result<Probe, MapError> {
        let (q, reach, _, cmd) = self.kinematic(x, i)?;
        self.complete(&q, &reach, &cmd, i, exact)
    }

    /// Every row, from IK joints `q` and reach margins `reach` at the commanded `cmd`, into
    /// the row buffer; screened unless `exact`.
    fn complete(
        &mut self,
        q: &[Joints; 2],
        reach: &[f64; 2],
        cmd: &crate::mapping::Commanded,
        i: usize,
        exact: bool,
    ) -> Result<Probe, MapError> {
        let twists = [cmd.twist_c, cmd.twist_t];
        let mut qdot = [[0.0; 6]; 2];
        let mut points = [[Point3::origin(); 7]; 2];
        let mut damped = [false; 2];
        for robot in Robot::BOTH {
            let r = robot.index();
            let model = &self.core.robots()[r];
            let err = |error| MapError::Kinematics {
                sample: i,
                robot,
                error,
            };
            let j = jacobian(model, &q[r]).map_err(err)?;
            let v = ivk_with_jacobian(&j, &twists[r]).map_err(err)?;
            qdot[r] = v.qdot;
            damped[r] = v.damped;
            points[r] = fk(model, &q[r]).map_err(err)?.points;
        }
        let state = Robot::BOTH.map(|robot| {
            let r = robot.index();
            RobotState {
                q: &q[r],
                qdot: &qdot[r],
                reach_margin: reach[r],
                points: &points[r],
            }
        });
        // The buffer has the constraints' row count, so this cannot fail on length.
        let written = if exact {
            self.cons
                .sample_values(state, DistanceBackend::ClosedForm, &mut self.rows)
        } else {
            self.cons.screened_values(state, &mut self.rows)
        };
        if written.is_err() {
            return Ok(Probe {
                worst: f64::INFINITY,
                binding: Binding::Reach,
            });
        }
        let (row, worst) =
            self.rows
                .iter()
                .copied()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |a, (k, v)| {
                    if v > a.1 || v.is_nan() && !a.1.is_nan() {
                        (k, v)
                    } else {
                        a
                    }
                });
        let family = self
            .cons
            .family_of_row(row)
            .map_or(Family::RobotRobot, |f| f.0);
        Ok(Probe {
            worst: if worst.is_nan() { f64::INFINITY } else { worst },
            binding: Binding::of(family, damped),
        })
    }

    /// The envelope of leg sample `i` on `grid`.
    fn sample(
        &mut self,
        grid: &Grid,
        cache: &GridCache,
        points: &[X],
        i: usize,
        refine: bool,
    ) -> Result<SampleHosting, MapError> {
        let mut cells = CellSet::empty(points.len());
        let mut bounds: Vec<(f64, usize)> = Vec::with_capacity(points.len());
        let mut best: Option<(Probe, [f64; 2])> = None;
        let better = |p: &Probe, best: &Option<(Probe, [f64; 2])>| {
            best.as_ref().is_none_or(|b| p.worst < b.0.worst)
        };
        let frame = SampleFrame::new(self.core, i);
        for (c, x) in points.iter().enumerate() {
            let poses = frame.poses(cache, grid, c);
            let shell = self.shells[Robot::Target]
                .bound(&poses[Robot::Target.index()])
                .max(self.shells[Robot::Camera].bound(&poses[Robot::Camera.index()]));
            if shell > 0.0 {
                bounds.push((shell, c));
                continue;
            }
            let k = self.solve_ik(&poses, i, true)?;
            if k.lower.worst > 0.0 {
                bounds.push((k.lower.worst, c));
                continue;
            }
            let cmd = self.core.commanded(x, i)?;
            let p = self.complete(&k.q, &k.reach, &cmd, i, false)?;
            if p.worst <= 0.0 {
                cells.insert(c);
            }
            if better(&p, &best) {
                best = Some((p, [x[0], x[2]]));
            }
        }
        if !cells.is_empty() {
            let (p, at) = best.expect("a feasible cell was evaluated");
            return Ok(SampleHosting {
                worst: p.worst,
                binding: p.binding,
                best: at,
                cells,
            });
        }
        // Branch and bound over the cells IK rejected: their bound is a lower bound of their
        // largest row.
        bounds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(bound, c) in &bounds {
            if best.as_ref().is_some_and(|b| bound >= b.0.worst) {
                break;
            }
            let x = points[c];
            // The bound may be GP12₂'s alone: both robots' bound first, then every row.
            let (q, reach, lower, cmd) = self.kinematic(&x, i)?;
            if best.as_ref().is_some_and(|b| lower.worst >= b.0.worst) {
                continue;
            }
            let p = self.complete(&q, &reach, &cmd, i, false)?;
            if better(&p, &best) {
                best = Some((p, [x[0], x[2]]));
            }
        }
        let (mut p, mut at) = best.unwrap_or((
            Probe {
                worst: f64::INFINITY,
                binding: Binding::Reach,
            },
            [points[0][0], points[0][2]],
        ));
        if refine {
            (p, at) = self.refine(i, p, at)?;
        }
        Ok(SampleHosting {
            worst: p.worst,
            binding: p.binding,
            best: at,
            cells,
        })
    }
}

impl Prober<'_, '_> {
    /// The sample no cell hosts, off the grid: first the placement the previous sample's
    /// refinement found (consecutive samples move little), then the SQP from the better of it
    /// and the best cell `at` (violation `p`) — a local minimiser of the violation, or a
    /// feasible point in a region narrower than a cell. Skipped when `p` violates a row by
    /// [`REFINE_BELOW`] or more.
    fn refine(
        &mut self,
        i: usize,
        mut p: Probe,
        mut at: [f64; 2],
    ) -> Result<(Probe, [f64; 2]), MapError> {
        if p.worst >= REFINE_BELOW {
            return Ok((p, at));
        }
        if let Some((prev, x)) = self.carried.take() {
            if prev + 1 == i {
                let q = self.full(&[x[0], 0.0, x[1]], i, false)?;
                if q.worst <= 0.0 {
                    self.carried = Some((i, x));
                    return Ok((q, x));
                }
                if q.worst < p.worst {
                    (p, at) = (q, x);
                }
            }
        }
        let x0 = [at[0], 0.0, at[1]];
        let report = {
            let mut problem = SampleProblem {
                prober: self,
                sample: i,
            };
            sqp::solve(&mut problem, &x0, &refine_settings())
        };
        if let Ok(r) = report {
            let q = self.full(&r.x, i, false)?;
            if q.worst < p.worst {
                p = q;
                at = [r.x[0], r.x[2]];
            }
        }
        if p.worst <= 0.0 {
            self.carried = Some((i, at));
        }
        Ok((p, at))
    }
}

/// A sample whose best cell (or carried placement) violates a row by this much or more
/// (rad, rad/s or m) is not refined. On the 70-day mission at 1/2000 every sample the SQP
/// made feasible had started below 0.01 (212 of 373 there; none of the 3,400 from 0.01 to
/// 0.3): the SQP finds feasible pockets narrower than a cell, not placements far from the
/// best one. The threshold keeps a factor of three over that.
const REFINE_BELOW: f64 = 0.03;

/// The SQP of a sample no cell hosts: few iterations, feasibility only.
fn refine_settings() -> SqpSettings {
    SqpSettings {
        max_iterations: 25,
        max_evaluations: 120,
        ..SqpSettings::default()
    }
}

/// One sample's feasibility problem for the SQP: no cost, every row (exact distances) backed
/// off by the SQP's feasibility tolerance, x₂ held at 0 (its bounds pinched to ±1e-12 rad/s).
struct SampleProblem<'p, 'c, 'a> {
    prober: &'p mut Prober<'c, 'a>,
    sample: usize,
}

/// x₂'s half-width in [`SampleProblem`]: the SQP needs a box with lower < upper.
const PINNED_X2: f64 = 1e-12;

impl Problem for SampleProblem<'_, '_, '_> {
    fn n_constraints(&self) -> usize {
        self.prober.rows.len()
    }

    fn bounds(&self) -> SearchBox {
        let b = &self.prober.core.facility().bounds;
        SearchBox {
            lower: [b.x1_rad[0], -PINNED_X2, b.x3[0]],
            upper: [b.x1_rad[1], PINNED_X2, b.x3[1]],
            periodic: [b.x1_periodic, false, false],
            scale: [1.0, PINNED_X2, 0.5],
        }
    }

    fn eval(&mut self, x: &X, c: &mut [f64]) -> Result<f64, EvalError> {
        let x = [x[0], 0.0, x[2]];
        self.prober.full(&x, self.sample, true)?;
        // Backed off by the SQP's tolerance, so that its feasible points are feasible.
        let backoff = refine_settings().feasibility_tolerance;
        for (c, r) in c.iter_mut().zip(&self.prober.rows) {
            *c = r + backoff;
        }
        Ok(0.0)
    }
}

/// Puts the R and T axes (joints 4 and 6, whose ranges exceed a turn) on the turn farthest
/// from their limits: a sample on its own may start a piece on any turn, and the turn IK
/// picks may sit inside a limit's margin where another is clear of it.
fn centre_turns(q: &mut Joints, limits: &gp12_kin::Limits) {
    for j in [3, 5] {
        let slack = |v: f64| (v - limits.lower[j]).min(limits.upper[j] - v);
        let mut best = q[j];
        for k in -3..=3 {
            let v = q[j] + f64::from(k) * std::f64::consts::TAU;
            if slack(v) > slack(best) {
                best = v;
            }
        }
        q[j] = best;
    }
}

/// The grid of `facility`'s x bounds.
pub fn grid(facility: &Facility, settings: &EnvelopeSettings) -> Grid {
    let b = &facility.bounds;
    Grid {
        x1_cells: settings.x1_cells,
        x3_cells: settings.x3_cells,
        x1_rad: b.x1_rad,
        x1_periodic: b.x1_periodic,
        x3: b.x3,
    }
}

/// The hosting envelope of `legs` (from [`crate::preprocess::legs`] of `mission`) in
/// `facility` (with its mock-up at the legs' length scale, see
/// [`crate::run::facility_at_length_scale`]).
///
/// # Errors
///
/// [`EnvelopeError`] for a bad grid, a leg the mapper core refuses, constraints that cannot
/// be set up, or a thread pool that cannot be built.
pub fn envelope(
    mission: &Mission,
    legs: &[Leg],
    facility: &Facility,
    settings: &EnvelopeSettings,
) -> Result<Envelope, EnvelopeError> {
    if settings.x1_cells < 2 || settings.x3_cells < 2 || settings.block == 0 {
        return Err(EnvelopeError::Grid);
    }
    let grid = grid(facility, settings);
    let points: Vec<X> = (0..grid.cells())
        .map(|c| {
            let p = grid.point(c);
            [p[0], 0.0, p[1]]
        })
        .collect();
    let cache = GridCache::new(&grid, facility);
    let cores = legs
        .iter()
        .map(|leg| {
            let core = MapperCore::new(facility, leg)
                .map_err(|error| EnvelopeError::Leg { leg: leg.id, error })?;
            let cons = Constraints::new(facility, leg.hemisphere, settings.collision)?;
            Ok((core, cons))
        })
        .collect::<Result<Vec<_>, EnvelopeError>>()?;
    let units: Vec<(usize, usize, usize)> = legs
        .iter()
        .enumerate()
        .flat_map(|(l, leg)| {
            let n = leg.samples.len();
            (0..n)
                .step_by(settings.block)
                .map(move |a| (l, a, (a + settings.block).min(n)))
        })
        .collect();
    let run = || -> Result<Vec<Vec<SampleHosting>>, EnvelopeError> {
        units
            .par_iter()
            .map(|&(l, a, b)| {
                let (core, cons) = &cores[l];
                let mut prober = Prober {
                    core,
                    cons,
                    rows: vec![0.0; cons.rows_per_sample()],
                    shells: core
                        .robots()
                        .map(|r| ReachShell::new(&r, facility.margins.distance_m)),
                    carried: None,
                };
                (a..b)
                    .map(|i| {
                        prober
                            .sample(&grid, &cache, &points, i, settings.refine)
                            .map_err(|error| EnvelopeError::Leg {
                                leg: legs[l].id,
                                error,
                            })
                    })
                    .collect()
            })
            .collect()
    };
    let blocks = match settings.threads {
        None => run(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| EnvelopeError::Threads(e.to_string()))?
            .install(run),
    }?;
    let mut per_leg: Vec<Vec<SampleHosting>> = legs.iter().map(|_| Vec::new()).collect();
    for (&(l, _, _), block) in units.iter().zip(blocks) {
        per_leg[l].extend(block);
    }
    let mission_hosting = aggregate(mission, legs, &per_leg);
    Ok(Envelope {
        grid,
        legs: per_leg,
        mission: mission_hosting,
    })
}

/// Per mission sample: hostable in any leg holding it, else the leg sample closest to it.
fn aggregate(
    mission: &Mission,
    legs: &[Leg],
    per_leg: &[Vec<SampleHosting>],
) -> Vec<MissionHosting> {
    let mut out: Vec<MissionHosting> = mission
        .samples
        .iter()
        .map(|s| MissionHosting {
            hostable: false,
            binding: Binding::NoLeg,
            worst: f64::INFINITY,
            t: s.t,
            range_m: s.r_n.norm(),
            phase_deg: s.sun_n.into_inner().angle(&s.r_n).to_degrees(),
        })
        .collect();
    for (leg, hosting) in legs.iter().zip(per_leg) {
        for (k, s) in leg.samples.iter().enumerate() {
            let Some(m) = out.get_mut(s.mission_index) else {
                continue;
            };
            let (hostable, binding, worst) = in_a_piece(hosting, k);
            let replace = if m.hostable {
                false
            } else {
                hostable || worst < m.worst
            };
            if replace {
                m.hostable = hostable;
                m.binding = binding;
                m.worst = worst;
            }
        }
    }
    out
}

/// Leg sample `k` as a piece of its leg can hold it: (hostable, binding, worst). A piece has
/// two samples at least, so a hostable sample with no hostable neighbour in its leg is not
/// mappable: it counts as its closer neighbour (not hostable, that neighbour's binding and
/// value).
fn in_a_piece(hosting: &[SampleHosting], k: usize) -> (bool, Binding, f64) {
    let Some(h) = hosting.get(k) else {
        return (false, Binding::NoLeg, f64::INFINITY);
    };
    if !h.hostable() {
        return (false, h.binding, h.worst);
    }
    let mut closest: Option<&SampleHosting> = None;
    for j in [k.checked_sub(1), k.checked_add(1)].into_iter().flatten() {
        let Some(n) = hosting.get(j) else {
            continue;
        };
        if n.hostable() {
            return (true, h.binding, h.worst);
        }
        if closest.is_none_or(|c| n.worst < c.worst) {
            closest = Some(n);
        }
    }
    match closest {
        Some(n) => (false, n.binding, n.worst),
        None => (false, Binding::NoLeg, f64::INFINITY),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preprocess::{self, PreprocessSettings};
    use crate::run::facility_at_length_scale;

    /// The embedded mission's legs at the default scale, in the facility at that scale.
    fn setup() -> (Facility, Vec<Leg>) {
        let settings = PreprocessSettings::default();
        let facility =
            facility_at_length_scale(&Facility::raffaello(), settings.length_scale).unwrap();
        let legs = preprocess::legs(crate::mission::itokawa::mission(), &settings).unwrap();
        (facility, legs)
    }

    /// Every (leg, sample, cell) triple of a coarse sweep: every fifth leg sample, every
    /// seventh cell.
    fn sweep(legs: &[Leg], grid: &Grid) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        for (l, leg) in legs.iter().enumerate() {
            for i in (0..leg.samples.len()).step_by(5) {
                for c in (0..grid.cells()).step_by(7) {
                    out.push((l, i, c));
                }
            }
        }
        out
    }

    #[test]
    fn cell_poses_are_the_commanded_poses() {
        let (facility, legs) = setup();
        let grid = grid(&facility, &EnvelopeSettings::default());
        let cache = GridCache::new(&grid, &facility);
        let cores: Vec<MapperCore<'_>> = legs
            .iter()
            .map(|leg| MapperCore::new(&facility, leg).unwrap())
            .collect();
        let mut checked = 0;
        for (l, i, c) in sweep(&legs, &grid) {
            let core = &cores[l];
            let p = grid.point(c);
            let cmd = core.commanded(&[p[0], 0.0, p[1]], i).unwrap();
            let fast = SampleFrame::new(core, i).poses(&cache, &grid, c);
            for (f, slow) in fast.iter().zip([cmd.t_g_c, cmd.t_g_t]) {
                let dp = (f.translation.vector - slow.translation.vector).norm();
                let dr = f.rotation.angle_to(&slow.rotation);
                assert!(
                    dp < 1e-12 && dr < 1e-12,
                    "leg {l} sample {i} cell {c}: {dp} m, {dr} rad"
                );
            }
            checked += 1;
        }
        assert!(checked > 1000);
    }

    #[test]
    fn the_reach_shell_bounds_the_reach_row_from_below() {
        let (facility, legs) = setup();
        let grid = grid(&facility, &EnvelopeSettings::default());
        let cache = GridCache::new(&grid, &facility);
        let margin = facility.margins.distance_m;
        let cores: Vec<MapperCore<'_>> = legs
            .iter()
            .map(|leg| MapperCore::new(&facility, leg).unwrap())
            .collect();
        let (mut checked, mut tight) = (0, f64::NEG_INFINITY);
        for (l, i, c) in sweep(&legs, &grid) {
            let core = &cores[l];
            let robots = core.robots();
            let shells = robots.map(|r| ReachShell::new(&r, margin));
            let poses = SampleFrame::new(core, i).poses(&cache, &grid, c);
            for r in 0..2 {
                let request = IkRequest::Continuous {
                    branch: core.branches()[r],
                    previous: None,
                };
                let Ok(sol) = ik(&robots[r], &poses[r], &request) else {
                    continue;
                };
                let row = sol.reach_margin + margin;
                let bound = shells[r].bound(&poses[r]);
                assert!(
                    bound <= row + 1e-12,
                    "leg {l} sample {i} cell {c} robot {r}: bound {bound} > row {row}"
                );
                tight = tight.max(bound - row);
                checked += 1;
            }
        }
        assert!(checked > 2000, "{checked}");
        // A bound far below every row would screen nothing.
        assert!(
            tight > -0.2,
            "the bound is never within 0.2 m of the row: {tight}"
        );
    }
}
