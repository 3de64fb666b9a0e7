//! Transfers between legs: a joint-space motion of both robots (12 joints) from rest at the
//! configuration A that ends leg k to rest at the configuration B that starts leg k + 1,
//! collision-free in the room, within joint limits, a stated fraction of the joint speeds and
//! the facility's joint acceleration limits (`accel_rad_s2` of each robot).
//!
//! # Algorithm
//!
//! A transfer is a sequence of rest configurations (A, waypoints …, B) joined by straight
//! lines in joint space. Each line is flown rest to rest with a synchronised quintic time
//! scaling `q(t) = q_a + s(t/T) (q_b − q_a)`, `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (zero velocity and
//! acceleration at both ends), its duration `T` the shortest whole number of
//! [`TransferSettings::sample_period_s`] for which every joint stays within its speed
//! (`15/8 |Δq|/T`) and acceleration (`10/√3 |Δq|/T²`) and the cubic Hermite curve a controller
//! flies between the written states keeps its acceleration within the limits too. Between
//! two states whose rates are both multiples of `q_b − q_a` that curve stays on the line, so
//! the path flown is exactly the polyline.
//!
//! The route, first that passes:
//!
//! 1. the straight line A → B;
//! 2. one robot at a time (GP12₁ to its B first, then GP12₂, or the other order);
//! 3. through the park configuration [`PARK`] (both robots at once; or one robot parks while
//!    the other moves, then joins);
//! 4. with both arms drawn in ([`Route::Retracted`]): L and U of both robots to the park
//!    configuration's, then S and the wrist (both robots at once, one after the other in
//!    either order, or through the park configuration), then L and U out to B's, the route
//!    an operator jogs by hand;
//! 5. a small RRT-Connect in 12-D from A and B (uniform samples in the joint box spanned by
//!    A, B and the park configuration, widened by 1.5 rad and cut to the limits less the
//!    margin; steps of [`TransferSettings::step_rad`]; seeded by [`TransferSettings::seed`]),
//!    then shortened greedily (from each waypoint, the farthest later one it joins by a
//!    line that passes).
//!
//! Every line is accepted only when [`check_motion`] passes on its timed states, with
//! `Constraints::new(facility, hemisphere, CollisionModel::default())`: every row of the legs
//! (limits, speeds, reach, floor, ceiling, walls, robot–robot, lamp, and the lamp phase row,
//! kept although a shadow during a transfer harms nothing, so that `verify` checks transfers
//! like legs), at the states and at the controller rate between them. The RRT screens a
//! node and a line (states at rest every 0.05 rad) with [`Constraints::check`] before it asks
//! [`check_motion`]. The whole transfer is checked once more by [`check_transfer`] before it
//! is returned.
//!
//! # Hemisphere change: the face swap
//!
//! When leg k + 1 is on the other hemisphere, the mock-up is remounted on its other face
//! (sec. 2.3.2). The transfer then goes A → [`PARK`] (collision model with the old face), holds
//! there [`TransferSettings::swap_hold_s`] seconds with both robots at rest while the face is
//! swapped, and goes [`PARK`] → B with the new face. The park configuration is the swap
//! configuration: GP12₁ turned away from GP12₂, GP12₂ with its flange pointing down and the
//! mock-up about 1.0 m above the floor, 0.8 m in front of its base, clear of GP12₁, the lamp
//! and the walls with either face mounted (checked by the tests), where a person reaches it.
//!
//! # Guarantees and limits
//!
//! - A returned transfer passes [`check_transfer`] (hence [`check_motion`]) at the rate of the
//!   settings, starts and ends at rest exactly (rates 0.0), and keeps every joint within
//!   `min(speed_fraction · speed, speed − δ_θ̇)` and the acceleration limits at every state and
//!   on the Hermite curve between states.
//! - Deterministic: the same inputs give the same transfer for any thread count (the RRT is
//!   sequential and seeded; [`check_motion`]'s answer does not depend on threads).
//! - Not optimal: routes stop at every waypoint, and the search is bounded
//!   ([`TransferSettings::max_iterations`]); when no route passes the result is
//!   [`TransferError::NoRoute`].
//! - A state is written every [`TransferSettings::sample_period_s`] (0.1 s): a transfer of
//!   more than 20 s of motion has more than 200 points, MotoROS2's goal limit; the plan
//!   writer cuts it into goals at its rest states ([`crate::plan::transfers`]).
//! - On the embedded run (12 legs, 11 gaps) nine gaps are straight lines of 1.7–4.7 s; the
//!   two face swaps take 131.1 and 136.9 s (120 s of them the hold), each side of their holds
//!   one robot at a time or with the arms drawn in: no gap needs the search.

use gp12_kin::Joints;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::constraints::{
    check_motion, CollisionModel, ConstraintError, Constraints, DistanceBackend, JointState,
    MotionReport, TimedState, Violation,
};
use crate::facility::{Facility, Robot};
use crate::leg::Hemisphere;
use crate::session::LegSession;

/// Peak of `s'(τ)` of the quintic scaling (at τ = 1/2).
const QUINTIC_PEAK_RATE: f64 = 15.0 / 8.0;
/// Peak of `|s''(τ)|` of the quintic scaling (at τ = (3 ∓ √3)/6): 10/√3.
const QUINTIC_PEAK_ACCEL: f64 = 5.773_502_691_896_258;
/// Spacing of the rest states the RRT screens along a line, rad (largest joint change).
const SCREEN_STEP_RAD: f64 = 0.05;
/// How far the RRT's sampling box reaches beyond A, B and the park configuration, rad.
const BOX_WIDENING_RAD: f64 = 1.5;

/// The park configuration `[GP12₁, GP12₂]`, rad (S, L, U, R, B, T in the thesis sign
/// convention): a detour waypoint and the configuration of the mock-up face swap. Both robots
/// L −10°, U 0, B −70°, R = T = 0 (upper arm leaning back, flange pointing down in front of the
/// wrist); GP12₁ turned S −90° (towards the north wall, away from GP12₂), GP12₂ S 0 (facing
/// GP12₁, its mock-up about 1.0 m above the floor and 0.8 m in front of its base).
pub const PARK: [Joints; 2] = [
    [
        -core::f64::consts::FRAC_PI_2,
        -0.174_532_925_199_432_95,
        0.0,
        0.0,
        -1.221_730_476_396_030_7,
        0.0,
    ],
    [
        0.0,
        -0.174_532_925_199_432_95,
        0.0,
        0.0,
        -1.221_730_476_396_030_7,
        0.0,
    ],
];

/// Settings of [`plan_transfer`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransferSettings {
    /// Fraction of each joint's facility speed a transfer may use, in (0, 1]; the speed is
    /// also kept below the speed row's limit `speed − δ_θ̇`. Default 0.5.
    pub speed_fraction: f64,
    /// Spacing of the written states, s (> 0; rounded to whole ns). Default 0.1.
    pub sample_period_s: f64,
    /// Controller rate at which motions are checked between states, Hz. Default 250.
    pub rate_hz: f64,
    /// How long both robots rest at [`TransferSettings::park`] for the mock-up face swap at a
    /// hemisphere change, s (≥ 0). Default 120.
    pub swap_hold_s: f64,
    /// Park and swap configuration `[GP12₁, GP12₂]`, rad. Default [`PARK`].
    pub park: [Joints; 2],
    /// Seed of the RRT's samples. Default 13.
    pub seed: u64,
    /// RRT iterations (samples) before [`TransferError::NoRoute`]. Default 2000.
    pub max_iterations: usize,
    /// RRT step: the largest 12-D Euclidean joint distance of one extension, rad (> 0).
    /// Default 0.4.
    pub step_rad: f64,
}

impl Default for TransferSettings {
    fn default() -> Self {
        TransferSettings {
            speed_fraction: 0.5,
            sample_period_s: 0.1,
            rate_hz: 250.0,
            swap_hold_s: 120.0,
            park: PARK,
            seed: 13,
            max_iterations: 2000,
            step_rad: 0.4,
        }
    }
}

impl TransferSettings {
    /// Checks every value.
    ///
    /// # Errors
    /// [`TransferError::Settings`] naming the field.
    pub fn validate(&self) -> Result<(), TransferError> {
        let bad = |field| Err(TransferError::Settings(field));
        if !(self.speed_fraction > 0.0 && self.speed_fraction <= 1.0) {
            return bad("speed_fraction");
        }
        if !(self.sample_period_s.is_finite() && self.sample_period_s >= 1e-3) {
            return bad("sample_period_s");
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return bad("rate_hz");
        }
        if !(self.swap_hold_s.is_finite() && self.swap_hold_s >= 0.0) {
            return bad("swap_hold_s");
        }
        if !self.park.iter().flatten().all(|q| q.is_finite()) {
            return bad("park");
        }
        if !(self.step_rad.is_finite() && self.step_rad > 0.0) {
            return bad("step_rad");
        }
        Ok(())
    }
}

/// How a transfer (or one side of its face swap) gets from its start to its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Route {
    /// The straight line in joint space.
    Straight,
    /// One robot moves while the other rests, then the other.
    OneAtATime,
    /// Through the park configuration (of both robots, or of one while the other moves).
    ViaPark,
    /// Both arms drawn in first (L and U to the park configuration's), then S and the wrist
    /// moved with the arms in, then out: the route an operator jogs by hand.
    Retracted,
    /// Found by the RRT-Connect search and shortened.
    Searched {
        /// RRT iterations used.
        iterations: usize,
    },
    /// No motion: start and end are the same configuration.
    Stay,
}

/// A planned transfer: timed states of both robots from rest at A to rest at B.
#[derive(Clone, Debug, PartialEq)]
pub struct Transfer {
    /// Hemisphere of the leg before (the mock-up face until the hold).
    pub from: Hemisphere,
    /// Hemisphere of the leg after (the face after the hold).
    pub to: Hemisphere,
    /// The states, from `ns` 0 at rest at A to rest at B, strictly increasing times.
    pub states: Vec<TimedState>,
    /// At a hemisphere change, the index `i` of the hold: `states[i]` and `states[i + 1]` are
    /// the park configuration at rest, [`TransferSettings::swap_hold_s`] apart (the face swap).
    pub hold: Option<usize>,
    /// The rest configurations the motion stops at, in order: A, waypoints, B (the park
    /// configuration once at a hold).
    pub waypoints: Vec<[Joints; 2]>,
    /// The route of each side: one entry, or two at a hemisphere change (before and after
    /// the hold).
    pub routes: Vec<Route>,
}

impl Transfer {
    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.states.last().map_or(0.0, |s| s.t())
    }
}

/// Errors of [`plan_transfer`] and [`check_transfer`].
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum TransferError {
    /// A setting is out of range.
    #[error("invalid transfer setting `{0}`")]
    Settings(&'static str),
    /// The constraints could not be set up, or a state could not be evaluated.
    #[error("transfer constraints: {0}")]
    Constraints(#[from] ConstraintError),
    /// A configuration the transfer must rest at violates a constraint at rest.
    #[error("the {which} configuration violates {} constraint row(s) at rest (first: {})", .violations.len(), .violations.first().map_or(String::new(), |v| v.family.label().to_string()))]
    Configuration {
        /// `"start"`, `"end"` or `"park"`.
        which: &'static str,
        /// The rows it violates.
        violations: Vec<Violation>,
    },
    /// No route passed the checks within the search bound.
    #[error(
        "no collision-free transfer found ({hemisphere:?} face) after {iterations} RRT iterations"
    )]
    NoRoute {
        /// The face of the side that failed.
        hemisphere: Hemisphere,
        /// RRT iterations spent.
        iterations: usize,
    },
    /// The assembled transfer failed its final check (should not happen: every line passed).
    #[error("the assembled transfer fails its check: {0} violation(s)")]
    Unverified(usize),
}

/// Plans a transfer in `facility` from rest at `a` (end of a leg on `from`) to rest at `b`
/// (start of a leg on `to`); see the module docs for the algorithm and its guarantees.
///
/// # Errors
/// [`TransferError::Settings`], [`TransferError::Configuration`] when A, B or (at a
/// hemisphere change) the park configuration violates a row at rest,
/// [`TransferError::NoRoute`] when no route passes, [`TransferError::Constraints`] on set-up
/// or non-finite input.
pub fn plan_transfer(
    facility: &Facility,
    from: (Hemisphere, [Joints; 2]),
    to: (Hemisphere, [Joints; 2]),
    settings: &TransferSettings,
) -> Result<Transfer, TransferError> {
    settings.validate()?;
    let (h_a, a) = from;
    let (h_b, b) = to;
    let planner_a = Planner::new(facility, h_a, settings)?;
    planner_a.at_rest(&a, "start")?;
    let mut routes = Vec::new();
    let mut waypoints;
    let mut states;
    let mut hold = None;
    if h_a == h_b {
        planner_a.at_rest(&b, "end")?;
        let (path, route) = planner_a.route(a, b)?;
        routes.push(route);
        states = planner_a.timed(&path, 0);
        waypoints = path;
    } else {
        let planner_b = Planner::new(facility, h_b, settings)?;
        planner_b.at_rest(&b, "end")?;
        let park = settings.park;
        planner_a.at_rest(&park, "park")?;
        planner_b.at_rest(&park, "park")?;
        let (first, r1) = planner_a.route(a, park)?;
        let (second, r2) = planner_b.route(park, b)?;
        routes.extend([r1, r2]);
        states = planner_a.timed(&first, 0);
        let i = states.len() - 1;
        let hold_end = states[i].ns + to_ns_span(settings.swap_hold_s).max(1);
        states.push(rest(hold_end, park));
        hold = Some(i);
        states.extend(planner_b.timed(&second, hold_end).into_iter().skip(1));
        waypoints = first;
        waypoints.extend(second.into_iter().skip(1));
    }
    let transfer = Transfer {
        from: h_a,
        to: h_b,
        states,
        hold,
        waypoints,
        routes,
    };
    let report = check_transfer(facility, &transfer, settings.rate_hz)?;
    if !report.violations.is_empty() {
        return Err(TransferError::Unverified(report.violations.len()));
    }
    Ok(transfer)
}

/// The transfers of every gap between consecutive legs, each from the rest after leg k's
/// ramp-out ([`LegSession::rest_after`]) to the rest before leg k + 1's ramp-in
/// ([`LegSession::rest_before`]); `legs` are the legs in plan order with their hemispheres.
/// The gaps are planned in parallel (rayon), each on its own; the result is the same for any
/// thread count.
pub fn plan_transfers(
    facility: &Facility,
    legs: &[(Hemisphere, LegSession)],
    settings: &TransferSettings,
) -> Vec<Result<Transfer, TransferError>> {
    legs.par_windows(2)
        .map(|w| {
            let (from, to) = (&w[0], &w[1]);
            plan_transfer(
                facility,
                (from.0, from.1.rest_after()),
                (to.0, to.1.rest_before()),
                settings,
            )
        })
        .collect()
}

/// The gap the plan needs between the last sample of a leg (`before`) and the first of the
/// next (`after`) when `transfer` joins them: ramp-out, transfer and ramp-in, s.
pub fn gap_needed_s(before: &LegSession, transfer: &Transfer, after: &LegSession) -> f64 {
    let ns = before.ramp_out.duration_ns
        + transfer.states.last().map_or(0, |s| s.ns)
        + after.ramp_in.duration_ns;
    ns as f64 * 1e-9
}

/// Checks `transfer` in `facility` at `rate_hz` with [`check_motion`]: the states up to the
/// end of the hold with the face of [`Transfer::from`], the states from the start of the hold
/// with that of [`Transfer::to`] (the hold is checked with both faces); all of them with the
/// one face when there is no hold. The violations of both sides are concatenated.
///
/// # Errors
/// [`TransferError::Constraints`] on set-up or non-finite states, [`TransferError::Settings`]
/// when the hold index is out of range.
pub fn check_transfer(
    facility: &Facility,
    transfer: &Transfer,
    rate_hz: f64,
) -> Result<MotionReport, TransferError> {
    let model = CollisionModel::default();
    let s = &transfer.states;
    let mut sides: Vec<(Hemisphere, &[TimedState])> = Vec::new();
    match transfer.hold {
        None => sides.push((transfer.from, s)),
        Some(i) if i + 1 < s.len() => {
            sides.push((transfer.from, &s[..=i + 1]));
            sides.push((transfer.to, &s[i..]));
        }
        Some(_) => return Err(TransferError::Settings("hold")),
    }
    let mut report = MotionReport::default();
    for (h, part) in sides {
        let c = Constraints::new(facility, h, model)?;
        let r = check_motion(&c, part, rate_hz)?;
        report.violations.extend(r.violations);
        report.states += r.states;
        report.proved_states += r.proved_states;
    }
    Ok(report)
}

/// Nanoseconds of a span of `s` seconds (rounded, ≥ 0).
fn to_ns_span(s: f64) -> u64 {
    crate::constraints::to_ns(s)
}

/// Both robots at rest at `q` at `ns`.
fn rest(ns: u64, q: [Joints; 2]) -> TimedState {
    TimedState {
        ns,
        q,
        qdot: [[0.0; 6]; 2],
    }
}

type Config = [Joints; 2];

fn flat(q: &Config) -> [f64; 12] {
    std::array::from_fn(|k| q[k / 6][k % 6])
}

fn unflat(v: &[f64; 12]) -> Config {
    std::array::from_fn(|r| std::array::from_fn(|j| v[6 * r + j]))
}

fn distance(a: &Config, b: &Config) -> f64 {
    let (a, b) = (flat(a), flat(b));
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The quintic scaling `s(τ)` and `s'(τ)`.
fn quintic(tau: f64) -> (f64, f64) {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    (
        t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * tau + t2),
    )
}

/// One side of a transfer: the constraints of one face, the limits and the settings.
struct Planner<'s> {
    cons: Constraints,
    /// The mock-up face the constraints were made for.
    face: Hemisphere,
    settings: &'s TransferSettings,
    /// Speed limit of each joint, rad/s.
    speed: [Joints; 2],
    /// Acceleration limit of each joint (the facility's), rad/s².
    accel: [Joints; 2],
    /// Lower and upper joint limits less the margin δ_θ, rad.
    lower: Config,
    upper: Config,
    /// The sample period, ns.
    period_ns: u64,
}

impl<'s> Planner<'s> {
    fn new(
        facility: &Facility,
        hemisphere: Hemisphere,
        settings: &'s TransferSettings,
    ) -> Result<Planner<'s>, TransferError> {
        let cons = Constraints::new(facility, hemisphere, CollisionModel::default())?;
        let margin = facility.margins.theta_deg.to_radians();
        let limits = cons.robots().map(|r| r.limits);
        let speed = limits.map(|l| {
            l.speed
                .map(|v| (settings.speed_fraction * v).min(v - facility.margins.theta_dot_rad_s))
        });
        if !speed.iter().flatten().all(|v| *v > 0.0) {
            return Err(TransferError::Settings("speed_fraction"));
        }
        let accel = facility.robots.clone().map(|r| r.accel_rad_s2);
        if !accel.iter().flatten().all(|a| a.is_finite() && *a > 0.0) {
            return Err(TransferError::Settings("facility accel_rad_s2"));
        }
        Ok(Planner {
            cons,
            face: hemisphere,
            settings,
            speed,
            accel,
            lower: limits.map(|l| l.lower.map(|x| x + margin)),
            upper: limits.map(|l| l.upper.map(|x| x - margin)),
            period_ns: to_ns_span(settings.sample_period_s).max(1),
        })
    }

    /// The rows `q` violates at rest (closed-form distances).
    fn violations(
        &self,
        q: &Config,
        backend: DistanceBackend,
    ) -> Result<Vec<Violation>, TransferError> {
        let state = q.map(|q| JointState { q, qdot: [0.0; 6] });
        let mut out = Vec::new();
        self.cons.check(&state, backend, &mut out)?;
        Ok(out)
    }

    fn at_rest(&self, q: &Config, which: &'static str) -> Result<(), TransferError> {
        let violations = self.violations(q, DistanceBackend::Parry)?;
        if violations.is_empty() {
            Ok(())
        } else {
            Err(TransferError::Configuration { which, violations })
        }
    }

    /// The timed states of the line `a → b` from `t0` ns, rest to rest (only `a` when the two
    /// are equal).
    fn line(&self, a: &Config, b: &Config, t0: u64) -> Vec<TimedState> {
        let delta: Config = std::array::from_fn(|r| std::array::from_fn(|j| b[r][j] - a[r][j]));
        let mut t_min: f64 = 0.0;
        for ((dr, vr), ar) in delta.iter().zip(&self.speed).zip(&self.accel) {
            for ((d, v), acc) in dr.iter().zip(vr).zip(ar) {
                let by_speed = QUINTIC_PEAK_RATE * d.abs() / v;
                let by_accel = (QUINTIC_PEAK_ACCEL * d.abs() / acc).sqrt();
                t_min = t_min.max(by_speed).max(by_accel);
            }
        }
        if t_min == 0.0 {
            return vec![rest(t0, *a)];
        }
        let h = self.period_ns as f64 * 1e-9;
        let mut n = ((t_min / h).ceil() as u64).max(2);
        loop {
            let states = self.sampled(a, &delta, b, t0, n);
            if self.hermite_accel_ok(&states) {
                return states;
            }
            n += (n / 20).max(1);
        }
    }

    /// The line `a → b` in `n` periods from `t0`.
    fn sampled(&self, a: &Config, delta: &Config, b: &Config, t0: u64, n: u64) -> Vec<TimedState> {
        let span = (n * self.period_ns) as f64 * 1e-9;
        (0..=n)
            .map(|k| {
                let ns = t0 + k * self.period_ns;
                if k == 0 {
                    return rest(ns, *a);
                }
                if k == n {
                    return rest(ns, *b);
                }
                let (s, ds) = quintic(k as f64 / n as f64);
                TimedState {
                    ns,
                    q: std::array::from_fn(|r| std::array::from_fn(|j| a[r][j] + s * delta[r][j])),
                    qdot: std::array::from_fn(|r| std::array::from_fn(|j| ds / span * delta[r][j])),
                }
            })
            .collect()
    }

    /// Whether the cubic Hermite curve through `states` keeps every joint within its
    /// acceleration limit (its acceleration is linear on each interval: the ends bound it).
    fn hermite_accel_ok(&self, states: &[TimedState]) -> bool {
        states.windows(2).all(|w| {
            let h = w[1].ns.saturating_sub(w[0].ns) as f64 * 1e-9;
            (0..2).all(|r| {
                (0..6).all(|j| {
                    let dq = w[1].q[r][j] - w[0].q[r][j];
                    let (v0, v1) = (w[0].qdot[r][j], w[1].qdot[r][j]);
                    let a0 = (6.0 * dq - h * (4.0 * v0 + 2.0 * v1)) / (h * h);
                    let a1 = (-6.0 * dq + h * (2.0 * v0 + 4.0 * v1)) / (h * h);
                    let lim = self.accel[r][j];
                    a0.abs() <= lim && a1.abs() <= lim
                })
            })
        })
    }

    /// The timed states through `path` (rest at every waypoint) from `t0` ns.
    fn timed(&self, path: &[Config], t0: u64) -> Vec<TimedState> {
        let mut out = vec![rest(t0, path[0])];
        for w in path.windows(2) {
            let t = out.last().map_or(t0, |s| s.ns);
            out.extend(self.line(&w[0], &w[1], t).into_iter().skip(1));
        }
        out
    }

    /// Whether the line `a → b` passes [`check_motion`].
    fn line_ok(&self, a: &Config, b: &Config) -> Result<bool, TransferError> {
        let states = self.line(a, b, 0);
        let r = check_motion(&self.cons, &states, self.settings.rate_hz)?;
        Ok(r.violations.is_empty())
    }

    /// The cheap screen of a line: rest states every [`SCREEN_STEP_RAD`] pass
    /// [`Constraints::check`] (ends excluded).
    fn line_screened(&self, a: &Config, b: &Config) -> Result<bool, TransferError> {
        let (fa, fb) = (flat(a), flat(b));
        let longest = fa
            .iter()
            .zip(&fb)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let n = (longest / SCREEN_STEP_RAD).ceil() as usize;
        for k in 1..n {
            let s = k as f64 / n as f64;
            let q = unflat(&std::array::from_fn(|i| fa[i] + s * (fb[i] - fa[i])));
            if !self.violations(&q, DistanceBackend::ClosedForm)?.is_empty() {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Whether every line of `path` passes.
    fn path_ok(&self, path: &[Config]) -> Result<bool, TransferError> {
        for w in path.windows(2) {
            if !self.line_screened(&w[0], &w[1])? || !self.line_ok(&w[0], &w[1])? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// The first route from `a` to `b` that passes (module docs), as its rest configurations.
    fn route(&self, a: Config, b: Config) -> Result<(Vec<Config>, Route), TransferError> {
        if a == b {
            return Ok((vec![a], Route::Stay));
        }
        if self.line_ok(&a, &b)? {
            return Ok((vec![a, b], Route::Straight));
        }
        let p = self.settings.park;
        // GP12₁ from `c`, GP12₂ from `t`.
        let mix = |c: &Config, t: &Config| -> Config {
            let mut q = *c;
            q[Robot::Target] = t[Robot::Target];
            q
        };
        // Both arms' L and U from the park configuration.
        let retract = |c: &Config| -> Config {
            let mut q = *c;
            for r in Robot::BOTH {
                q[r][1] = p[r][1];
                q[r][2] = p[r][2];
            }
            q
        };
        let (ra, rb) = (retract(&a), retract(&b));
        let candidates: [(Route, Vec<Config>); 9] = [
            (Route::OneAtATime, vec![a, mix(&b, &a), b]),
            (Route::OneAtATime, vec![a, mix(&a, &b), b]),
            (Route::ViaPark, vec![a, p, b]),
            (Route::ViaPark, vec![a, mix(&p, &a), mix(&p, &b), b]),
            (Route::ViaPark, vec![a, mix(&a, &p), mix(&b, &p), b]),
            (Route::Retracted, vec![a, ra, rb, b]),
            (Route::Retracted, vec![a, ra, mix(&rb, &ra), rb, b]),
            (Route::Retracted, vec![a, ra, mix(&ra, &rb), rb, b]),
            (Route::Retracted, vec![a, ra, p, rb, b]),
        ];
        for (route, mut path) in candidates {
            path.dedup();
            let inner_ok = path[1..path.len() - 1]
                .iter()
                .map(|q| {
                    self.violations(q, DistanceBackend::Parry)
                        .map(|v| v.is_empty())
                })
                .collect::<Result<Vec<_>, _>>()?
                .into_iter()
                .all(|ok| ok);
            if inner_ok && self.path_ok(&path)? {
                return Ok((path, route));
            }
        }
        self.search(a, b)
    }

    /// RRT-Connect from `a` and `b`, then the greedy shortening.
    fn search(&self, a: Config, b: Config) -> Result<(Vec<Config>, Route), TransferError> {
        let mut rng = SplitMix64(self.settings.seed);
        let (lo, hi) = self.sampling_box(&[a, b, self.settings.park]);
        let mut trees = [Tree::new(a), Tree::new(b)];
        let step = self.settings.step_rad;
        for it in 0..self.settings.max_iterations {
            let sample = unflat(&std::array::from_fn(|i| {
                lo[i] + rng.unit() * (hi[i] - lo[i])
            }));
            let (grow, other) = if it % 2 == 0 { (0, 1) } else { (1, 0) };
            let Some(new) = self.extend(&mut trees[grow], &sample, step)? else {
                continue;
            };
            let target = trees[grow].nodes[new].0;
            // Connect the other tree towards the new node, step by step.
            loop {
                match self.extend(&mut trees[other], &target, step)? {
                    Some(k) if trees[other].nodes[k].0 == target => {
                        let from_grow = trees[grow].path_to(new);
                        let from_other = trees[other].path_to(k);
                        let (mut start, end) = if grow == 0 {
                            (from_grow, from_other)
                        } else {
                            (from_other, from_grow)
                        };
                        // `start` runs a → meeting point, `end` b → meeting point.
                        start.extend(end.into_iter().rev().skip(1));
                        let path = self.shorten(start)?;
                        return Ok((path, Route::Searched { iterations: it + 1 }));
                    }
                    Some(_) => continue,
                    None => break,
                }
            }
        }
        Err(TransferError::NoRoute {
            hemisphere: self.face,
            iterations: self.settings.max_iterations,
        })
    }

    /// Extends `tree` from its node nearest `towards` by at most `step`; the new node's index
    /// when the node and the line to it pass.
    fn extend(
        &self,
        tree: &mut Tree,
        towards: &Config,
        step: f64,
    ) -> Result<Option<usize>, TransferError> {
        let near = tree.nearest(towards);
        let from = tree.nodes[near].0;
        let d = distance(&from, towards);
        if d == 0.0 {
            return Ok(None);
        }
        let new = if d <= step {
            *towards
        } else {
            let (f, t) = (flat(&from), flat(towards));
            let s = step / d;
            unflat(&std::array::from_fn(|i| f[i] + s * (t[i] - f[i])))
        };
        if !self
            .violations(&new, DistanceBackend::ClosedForm)?
            .is_empty()
            || !self.line_screened(&from, &new)?
            || !self.line_ok(&from, &new)?
        {
            return Ok(None);
        }
        tree.nodes.push((new, near));
        Ok(Some(tree.nodes.len() - 1))
    }

    /// Greedy shortening: from each waypoint, the farthest later one it joins by a line that
    /// passes (the next one always does: it is an edge of the search).
    fn shorten(&self, path: Vec<Config>) -> Result<Vec<Config>, TransferError> {
        let mut out = vec![path[0]];
        let mut i = 0;
        while i + 1 < path.len() {
            let mut next = i + 1;
            for j in (i + 2..path.len()).rev() {
                if self.line_screened(&path[i], &path[j])? && self.line_ok(&path[i], &path[j])? {
                    next = j;
                    break;
                }
            }
            out.push(path[next]);
            i = next;
        }
        Ok(out)
    }

    /// The box spanned by `configs`, widened by [`BOX_WIDENING_RAD`] and cut to the limits
    /// less the margin.
    fn sampling_box(&self, configs: &[Config]) -> ([f64; 12], [f64; 12]) {
        let (lower, upper) = (flat(&self.lower), flat(&self.upper));
        let mut lo = [f64::INFINITY; 12];
        let mut hi = [f64::NEG_INFINITY; 12];
        for c in configs {
            for (i, v) in flat(c).into_iter().enumerate() {
                lo[i] = lo[i].min(v);
                hi[i] = hi[i].max(v);
            }
        }
        for i in 0..12 {
            lo[i] = (lo[i] - BOX_WIDENING_RAD).max(lower[i]);
            hi[i] = (hi[i] + BOX_WIDENING_RAD).min(upper[i]).max(lo[i]);
        }
        (lo, hi)
    }
}

/// A search tree: configurations and parent indices (the root is its own parent).
struct Tree {
    nodes: Vec<(Config, usize)>,
}

impl Tree {
    fn new(root: Config) -> Tree {
        Tree {
            nodes: vec![(root, 0)],
        }
    }

    /// Index of the node nearest `q` (the first of equals).
    fn nearest(&self, q: &Config) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (k, (n, _)) in self.nodes.iter().enumerate() {
            let d = distance(n, q);
            if d < best.0 {
                best = (d, k);
            }
        }
        best.1
    }

    /// Root → node `k`.
    fn path_to(&self, mut k: usize) -> Vec<Config> {
        let mut out = vec![self.nodes[k].0];
        while k != 0 {
            k = self.nodes[k].1;
            out.push(self.nodes[k].0);
        }
        out.reverse();
        out
    }
}

/// SplitMix64: a small, portable, seeded generator (the same numbers on every platform).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quintic_rests_at_both_ends_and_its_peaks_are_the_constants() {
        assert_eq!(quintic(0.0), (0.0, 0.0));
        assert_eq!(quintic(1.0), (1.0, 0.0));
        let n = 200_000;
        let (mut rate, mut accel) = (0.0f64, 0.0f64);
        let h = 1.0 / n as f64;
        for k in 0..n {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            rate = rate.max(quintic(t0).1);
            // s'' by a difference of s' (second order at the midpoint).
            accel = accel.max(((quintic(t1).1 - quintic(t0).1) / h).abs());
        }
        assert!((rate - QUINTIC_PEAK_RATE).abs() < 1e-9, "{rate}");
        assert!((accel - QUINTIC_PEAK_ACCEL).abs() < 1e-6, "{accel}");
        assert!((QUINTIC_PEAK_ACCEL - 10.0 / 3f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn the_generator_is_the_published_splitmix64() {
        // First outputs of SplitMix64 seeded with 0 (Vigna's reference implementation).
        let mut g = SplitMix64(0);
        assert_eq!(g.next(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(g.next(), 0x6e78_9e6a_a1b9_65f4);
        let u = SplitMix64(13).unit();
        assert!((0.0..1.0).contains(&u));
    }
}
