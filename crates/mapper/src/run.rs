//! One call maps a mission: [`map`] pre-processes it into legs, solves them in parallel,
//! validates the pieces that can be flown and returns the plan model, with every piece left
//! out named and explained.
//!
//! ```text
//! Mission + Facility + MapSettings
//!   → preprocess::legs          legs in the Sun-fixed frame, scaled (thesis sec. 2.3.2)
//!   → envelope::envelope        what the room can host, per sample
//!   → optimise::legs::solve_hosted  per leg: envelope cut, SQP, slicer, continuous-time
//!                               certification (2.3.3)
//!   → validation                pieces in the plan against the mission (2.3.4)
//!   → MapRun { plan: PlanInput, pieces, .. }   → plan::encode → verify::verify_plan
//! ```
//!
//! The length scale δ_L has one home, [`PreprocessSettings::length_scale`]: [`map`] takes the
//! facility's mock-up at that scale (its mount follows, see
//! [`Mockup`](crate::facility::Mockup)) and checks the facility again, so the legs, the
//! constraints and the plan's scene all see the same mock-up. [`MapSettings::for_facility`]
//! starts from the scale the facility file states.

use std::collections::BTreeSet;

use nalgebra::Vector3;
use rayon::prelude::*;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::envelope::{self, Envelope, EnvelopeError, EnvelopeSettings};
use crate::facility::{Facility, FacilityError};
use crate::leg::{Hemisphere, Leg};
use crate::mission::Mission;
use crate::optimise::legs::{
    self, LegOutcome, LegProgress, LegStatus, SolveSettings, SolveSettingsError,
};
use crate::plan::goals::{GoalError, GoalSettings};
use crate::plan::{
    InputRecord, LegSummary, MissionRecord, PlanInput, PlanLeg, PlanSample, RunRecord, Scene,
    SkippedPiece, TransferRecord, RUN_RECORD_FORMAT,
};
use crate::preprocess::{self, PreprocessError, PreprocessSettings, PreprocessSettingsError};
use crate::session::{self, LegEnd, LegSession};
use crate::validation;

/// Tool name and version recorded in plans (the library and the `raffaello-map` command line
/// share the workspace version, so a plan is the same whichever of them wrote it).
pub const TOOL: &str = concat!("raffaello-map ", env!("CARGO_PKG_VERSION"));

/// The input record of the embedded Itokawa mission: its CSV export, hashed, so a plan says
/// which build's mission it was made from.
pub fn embedded_input() -> InputRecord {
    let text = crate::mission::export::csv(crate::mission::itokawa::mission());
    InputRecord::new(
        "embedded",
        "embedded Itokawa mission (raffaello_mapper::mission::itokawa)",
        text.as_bytes(),
    )
}

/// Settings of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapSettings {
    /// Pre-processing: δ_L (the run's length scale, see the module docs), δ_T, manoeuvre
    /// threshold, attitude source, hemisphere overlap.
    pub preprocess: PreprocessSettings,
    /// The leg solver: SQP, multistart, slicer, certification rate.
    pub solve: SolveSettings,
    /// Pause between legs in the plan, facility seconds (≥ 0).
    pub leg_gap_s: f64,
    /// Record each piece's wall-clock solve time in the plan (then the bytes differ run to
    /// run).
    pub record_timings: bool,
    /// The hosting envelope computed before the solver ([`crate::envelope`]).
    pub envelope: EnvelopeSettings,
    /// The controller the plan's goals are shaped for ([`crate::plan::goals`]); its `names`
    /// are the facility's `goal_joint_names` in the plan (set there by [`map`]).
    pub goals: GoalSettings,
}

impl Default for MapSettings {
    /// The defaults of `raffaello-map map`: δ_L = 1/2000, δ_T = 1/60, 10 s between legs.
    fn default() -> Self {
        MapSettings {
            preprocess: PreprocessSettings::default(),
            solve: SolveSettings::default(),
            leg_gap_s: 10.0,
            record_timings: false,
            envelope: EnvelopeSettings::default(),
            goals: GoalSettings::default(),
        }
    }
}

impl MapSettings {
    /// The defaults, at the length scale of `facility`'s mock-up.
    pub fn for_facility(facility: &Facility) -> Self {
        let mut s = MapSettings::default();
        s.preprocess.length_scale = facility.mockup.delta_l;
        s
    }

    /// Checks every value.
    ///
    /// # Errors
    ///
    /// [`RunError::Settings`], [`RunError::Solve`], [`RunError::LegGap`] or [`RunError::Goals`]
    /// naming the value.
    pub fn validate(&self) -> Result<(), RunError> {
        self.preprocess.validate()?;
        self.solve.validate()?;
        if !(self.leg_gap_s.is_finite() && self.leg_gap_s >= 0.0) {
            return Err(RunError::LegGap(self.leg_gap_s));
        }
        self.goals.validate()?;
        Ok(())
    }
}

/// Errors of [`map`]: the run could not start. Pieces that cannot be flown are not errors;
/// they are [`Piece`]s with a [`Piece::left_out`] reason.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RunError {
    /// Invalid pre-processing settings.
    #[error(transparent)]
    Settings(#[from] PreprocessSettingsError),
    /// A mission the pre-processing refuses.
    #[error(transparent)]
    Preprocess(#[from] PreprocessError),
    /// Invalid solver settings.
    #[error("invalid solver settings: {0}")]
    Solve(#[from] SolveSettingsError),
    /// The leg gap is negative or not finite.
    #[error("leg gap must be a finite number of seconds ≥ 0, is {0}")]
    LegGap(f64),
    /// The facility is not valid with its mock-up at the run's length scale.
    #[error("facility with the mock-up at length scale {length_scale}: {error}")]
    Facility {
        /// δ_L of the run.
        length_scale: f64,
        /// What is wrong.
        error: FacilityError,
    },
    /// The mission gives no leg to map.
    #[error("the mission gives no legs to map")]
    NoLegs,
    /// The hosting envelope could not be computed.
    #[error("hosting envelope: {0}")]
    Envelope(#[from] EnvelopeError),
    /// The goal settings are inconsistent.
    #[error("goals: {0}")]
    Goals(#[from] GoalError),
    /// No transfer joins two consecutive legs of the plan.
    #[error("transfer from leg {} to leg {}: {error}", .legs[0], .legs[1])]
    Transfer {
        /// Plan ids of the legs before and after the gap.
        legs: [usize; 2],
        /// Why.
        error: session::TransferError,
    },
}

/// One solved piece of a mission leg.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// The solver's outcome: leg, x, status, evaluation (without the samples dropped at the
    /// ramps' joins, [`Piece::ramp_dropped`]).
    pub outcome: LegOutcome,
    /// Why the piece is not in the plan, in words; `None` when it is.
    pub left_out: Option<String>,
    /// Mission samples of a flyable piece the ramps cost: those dropped at its ends so that
    /// the ramps join safely ([`session::leg_session`]), or all of them when no safe ramp
    /// exists. 0 for pieces that cannot be flown.
    pub ramp_dropped: usize,
}

impl Piece {
    /// Whether the piece is in the plan.
    pub fn in_plan(&self) -> bool {
        self.left_out.is_none()
    }

    /// Whether the piece is left out unsolved because the hosting envelope says no placement
    /// hosts its samples ([`LegStatus::NotHostable`]), rather than failing as a hostable
    /// piece: the first is what the room cannot do (the coverage counts it), the second what
    /// the run did not achieve.
    pub fn not_hostable(&self) -> bool {
        !self.in_plan() && matches!(self.outcome.status, LegStatus::NotHostable(_))
    }
}

/// How much of the mission the plan holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Coverage {
    /// Samples of the mission.
    pub mission_samples: usize,
    /// Mission samples the facility can host ([`Envelope::hostable`]).
    pub hostable: usize,
    /// Mission samples inside pieces in the plan (overlaps counted once).
    pub mapped: usize,
    /// Mission samples of flyable pieces left out of the plan for the ramps
    /// ([`Piece::ramp_dropped`], summed).
    pub ramp_dropped: usize,
}

/// Everything a run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct MapRun {
    /// The facility as mapped: the mock-up at the run's length scale.
    pub facility: Facility,
    /// The mission's legs, before the slicer.
    pub legs: Vec<Leg>,
    /// The hosting envelope of the legs.
    pub envelope: Envelope,
    /// Every solved piece in plan order (also those left out).
    pub pieces: Vec<Piece>,
    /// The plan of the pieces that can be flown, ready for [`crate::plan::encode`]. Its
    /// [`RunRecord::inputs`] is empty: a caller that read the mission from files records them
    /// there.
    pub plan: PlanInput,
}

impl MapRun {
    /// Mission samples covered by the plan.
    pub fn coverage(&self) -> Coverage {
        let mut seen = BTreeSet::new();
        for p in self.pieces.iter().filter(|p| p.in_plan()) {
            seen.extend(p.outcome.leg.samples.iter().map(|s| s.mission_index));
        }
        Coverage {
            mission_samples: self.plan.record.mission.samples,
            hostable: self.envelope.hostable(),
            mapped: seen.len(),
            ramp_dropped: self.pieces.iter().map(|p| p.ramp_dropped).sum(),
        }
    }

    /// The pieces left out of the plan.
    pub fn left_out(&self) -> impl Iterator<Item = &Piece> {
        self.pieces.iter().filter(|p| !p.in_plan())
    }
}

/// Maps `mission` in `facility`: pre-processing, the leg solver (parallel, see
/// [`SolveSettings::threads`]), validation of the pieces that can be flown, and the plan
/// model. `progress` is called after each piece's outcome, from the solver's threads.
///
/// # Behavior
///
/// A piece goes into the plan when its SQP converged, or stalled at a point feasible on every
/// sample, and the motion between its samples is certified at the controller rate
/// ([`crate::optimise::legs::Certify`]); every other piece is kept in [`MapRun::pieces`] with
/// its reason and listed in the plan's [`RunRecord::skipped`]. The result is the same for any
/// thread count.
///
/// # Errors
///
/// [`RunError`] when the run cannot start: invalid settings, a facility invalid at the run's
/// length scale, a mission the pre-processing refuses or that gives no legs.
///
/// # Performance
///
/// The embedded mission (2,881 samples, 12 legs cut into 20 pieces, 12 of them hostable and
/// solved) is measured by `cargo bench --bench default_run`.
pub fn map(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    progress: Option<&(dyn Fn(LegProgress) + Sync)>,
) -> Result<MapRun, RunError> {
    let hosted = envelope(mission, facility, settings)?;
    map_hosted(mission, settings, hosted, progress)
}

/// The rest of [`map`] after its envelope step: solves the legs of `hosted` (the result of
/// [`envelope`] on the same `mission` and `settings`), validates the pieces and builds the
/// plan model. A caller that looks at the envelope before solving (to stop when nothing is
/// hostable) calls [`envelope`] and then this, and computes the envelope once.
///
/// # Errors
///
/// [`RunError`] for invalid settings; [`RunError::Transfer`] when no transfer joins two
/// consecutive legs of the plan.
pub fn map_hosted(
    mission: &Mission,
    settings: &MapSettings,
    hosted: EnvelopeRun,
    progress: Option<&(dyn Fn(LegProgress) + Sync)>,
) -> Result<MapRun, RunError> {
    settings.validate()?;
    let EnvelopeRun {
        facility,
        legs,
        envelope,
    } = hosted;
    // The goals carry the facility's joint names: one goal's names must be distinct.
    settings
        .goals
        .clone()
        .with_facility_names(&facility)
        .validate()?;
    // The envelope cuts the legs and seeds their pieces; unhostable samples are not solved.
    let outcomes = legs::solve_hosted(&facility, &legs, &envelope, &settings.solve, progress);
    let rate_hz = settings.solve.certify.rate_hz;
    let (pieces, sessions): (Vec<Piece>, Vec<Option<LegSession>>) = outcomes
        .into_par_iter()
        .enumerate()
        .map(|(id, mut outcome)| {
            let mut left_out = left_out_reason(&outcome);
            let mut session = None;
            let mut ramp_dropped = 0;
            if left_out.is_none() {
                let n = outcome.leg.samples.len();
                match ramps(&facility, id, &mut outcome, rate_hz) {
                    Ok(s) => session = Some(s),
                    Err(why) => left_out = Some(why),
                }
                ramp_dropped = match session {
                    Some(_) => n - outcome.leg.samples.len(),
                    None => n,
                };
            }
            log_piece(&outcome, left_out.as_deref());
            let piece = Piece {
                left_out,
                outcome,
                ramp_dropped,
            };
            (piece, session)
        })
        .unzip();
    let plan = plan_input(mission, &facility, settings, &pieces, sessions)?;
    Ok(MapRun {
        facility,
        legs,
        envelope,
        pieces,
        plan,
    })
}

/// The hosting envelope of a mission at a run's settings, and what it was computed on.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeRun {
    /// The facility with the mock-up at the run's length scale.
    pub facility: Facility,
    /// The mission's legs.
    pub legs: Vec<Leg>,
    /// The envelope.
    pub envelope: Envelope,
}

/// The hosting envelope of `mission` in `facility` at `settings` (its length scale,
/// pre-processing, [`MapSettings::envelope`] and the solver's thread count): what [`map`]
/// computes before solving, without solving.
///
/// # Errors
///
/// As [`map`].
pub fn envelope(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
) -> Result<EnvelopeRun, RunError> {
    settings.validate()?;
    let facility = facility_at_length_scale(facility, settings.preprocess.length_scale)?;
    let legs = preprocess::legs(mission, &settings.preprocess)?;
    if legs.is_empty() {
        return Err(RunError::NoLegs);
    }
    tracing::info!(
        "{} legs from {} mission samples",
        legs.len(),
        mission.samples.len()
    );
    log_legs(mission, &settings.preprocess, &legs);
    let envelope = envelope_of(mission, &facility, &legs, settings)?;
    Ok(EnvelopeRun {
        facility,
        legs,
        envelope,
    })
}

/// The envelope step of a run, on the solver's threads, logged.
fn envelope_of(
    mission: &Mission,
    facility: &Facility,
    legs: &[Leg],
    settings: &MapSettings,
) -> Result<Envelope, RunError> {
    let es = EnvelopeSettings {
        threads: settings.solve.threads,
        collision: settings.solve.collision,
        ..settings.envelope
    };
    let e = envelope::envelope(mission, legs, facility, &es)?;
    tracing::info!(
        "hosting envelope: {} of {} mission samples hostable ({:.1} %)",
        e.hostable(),
        e.mission_samples(),
        100.0 * e.share()
    );
    Ok(e)
}

/// The pre-processing's cuts and legs, at debug level: the manoeuvre threshold and cuts, and
/// per leg its mission samples, why it starts and ends there, its hemisphere and duration.
fn log_legs(mission: &Mission, settings: &PreprocessSettings, legs: &[Leg]) {
    if !tracing::enabled!(tracing::Level::DEBUG) {
        return;
    }
    let (threshold, source) = match settings.manoeuvre_threshold {
        Some(t) => (t, "given"),
        None => (preprocess::default_manoeuvre_threshold(mission), "default"),
    };
    let cuts = preprocess::manoeuvre_cuts(mission, threshold);
    tracing::debug!(
        "manoeuvre threshold {threshold:.3e} m²/s ({source}): {} manoeuvre cuts, before mission \
         samples {cuts:?}",
        cuts.len()
    );
    for slice in preprocess::slice(mission, settings) {
        let (a, b) = slice.range;
        let why = format!(
            "{:?} to {:?}, core {}-{}",
            slice.start_reason, slice.end_reason, slice.core.0, slice.core.1
        );
        match legs.iter().find(|l| l.mission_range == (a, b)) {
            Some(leg) => tracing::debug!(
                "leg {}: mission samples {a}-{b} ({why}), {:?}, {} samples, {:.1} s at δ_T {:.4e}",
                leg.id,
                leg.hemisphere,
                leg.samples.len(),
                leg.samples.last().map_or(0.0, |s| s.t),
                leg.scaling.delta_t
            ),
            None => tracing::debug!("mission samples {a}-{b} ({why}): a single sample, no leg"),
        }
    }
}

/// One solved piece, at debug level: status, iterations, time, cost, and where it goes.
fn log_piece(o: &LegOutcome, left_out: Option<&str>) {
    tracing::debug!(
        "piece {} (leg {}, {:?}, mission samples {}-{}, {} samples, solved on {}): {:?} after \
         {} iterations and {} evaluations in {:.3} s; cost {:.4}, max constraint {:.3e}, {} \
         back-off re-solves; {}",
        o.label,
        o.leg.id,
        o.leg.hemisphere,
        o.leg.mission_range.0,
        o.leg.mission_range.1,
        o.leg.samples.len(),
        o.solved_samples,
        o.status,
        o.iterations,
        o.evaluations,
        o.solve_time.as_secs_f64(),
        o.cost,
        o.max_constraint,
        o.motion.map_or(0, |m| m.rounds),
        match left_out {
            None => "in the plan".to_string(),
            Some(why) => format!("left out: {why}"),
        }
    );
}

/// `facility` with its mock-up at `length_scale` (seated on its support: the mount follows),
/// checked: the facility [`map`] maps in.
///
/// # Errors
///
/// [`RunError::Facility`] when the facility is not valid at that scale.
pub fn facility_at_length_scale(
    facility: &Facility,
    length_scale: f64,
) -> Result<Facility, RunError> {
    let mut f = facility.clone();
    if (length_scale - f.mockup.delta_l).abs() > 1e-12 * length_scale {
        tracing::info!(
            "length scale {length_scale} differs from the facility mock-up's {}: the mock-up is \
             taken at the run's scale, seated on its support (the mount follows)",
            f.mockup.delta_l
        );
    }
    f.mockup.delta_l = length_scale;
    f.validate().map_err(|error| RunError::Facility {
        length_scale,
        error,
    })?;
    Ok(f)
}

/// Why a piece cannot be flown, in words; `None` when it goes into the plan: converged, or
/// stalled at a point feasible on every sample (the solver demotes a stalled point that
/// violates anything; this check does not rely on it).
pub fn left_out_reason(o: &LegOutcome) -> Option<String> {
    let flyable = !o.eval.samples.is_empty()
        && matches!(o.status, LegStatus::Converged | LegStatus::Stalled)
        && o.max_constraint <= 0.0;
    if flyable {
        return None;
    }
    Some(match &o.status {
        LegStatus::Infeasible => "infeasible".into(),
        LegStatus::IterationLimit => "iteration limit".into(),
        LegStatus::EvaluationLimit => "evaluation limit".into(),
        LegStatus::NotCertified => match o.motion.and_then(|m| m.first) {
            Some(v) => format!(
                "not certified between samples ({} = {:.3e} at t = {:.3} s{})",
                v.check.label(),
                v.value,
                v.t,
                match o.motion.map(|m| m.rounds) {
                    Some(r) if r > 0 => format!(", after {r} back-off re-solves"),
                    _ => String::new(),
                }
            ),
            None => "not certified between samples".into(),
        },
        LegStatus::TooShort => "a single sample beside a cut".into(),
        LegStatus::NotHostable(b) => {
            format!("not hostable: no placement hosts these samples ({b} binds)")
        }
        LegStatus::Failed(m) => format!("failed: {m}"),
        LegStatus::Converged | LegStatus::Stalled => "infeasible on its samples".into(),
    })
}

/// The ramps of a flyable piece (plan id `id`), with the samples outside safe joins dropped
/// from `o` (leg, evaluation and mission range: the coverage counts what the plan holds);
/// the reason in words when it has none ([`session::leg_session`]).
fn ramps(
    facility: &Facility,
    id: usize,
    o: &mut LegOutcome,
    rate_hz: f64,
) -> Result<LegSession, String> {
    let states: Vec<LegEnd> = o
        .eval
        .samples
        .iter()
        .map(|s| LegEnd {
            q: s.robots.map(|r| r.q),
            qdot: s.robots.map(|r| r.qdot),
        })
        .collect();
    if states.len() != o.leg.samples.len() || states.len() < 2 {
        return Err("fewer than 2 samples to ramp into".into());
    }
    let t = session::leg_session(facility, o.leg.hemisphere, id, &states, rate_hz)
        .map_err(|e| e.to_string())?;
    let [a, b] = t.trim;
    if a + b > 0 {
        let n = states.len();
        o.leg.samples.truncate(n - b);
        o.leg.samples.drain(..a);
        o.eval.samples.truncate(n - b);
        o.eval.samples.drain(..a);
        let first = o.leg.samples[0].mission_index;
        let last = o.leg.samples[o.leg.samples.len() - 1].mission_index;
        tracing::info!(
            "piece {}: the ramps join {a} sample(s) after its start and {b} before its end (a \
             constraint binds at the cut); mission samples {first}-{last} kept",
            o.label
        );
        o.leg.mission_range = (first, last);
    }
    Ok(t.session)
}

/// The plan model of the pieces in the plan (with their ramps), and the run record.
fn plan_input(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    pieces: &[Piece],
    sessions: Vec<Option<LegSession>>,
) -> Result<PlanInput, RunError> {
    // The pieces in the plan are validated in parallel (rayon), in plan order; the target
    // rates of the mission are computed once for all of them.
    let rates = preprocess::target_angular_velocity(mission);
    let mut validated: Vec<Option<PlanLeg>> = pieces
        .par_iter()
        .zip(sessions)
        .enumerate()
        .map(|(id, (piece, session))| {
            let o = &piece.outcome;
            match (piece.in_plan(), session) {
                (true, Some(session)) => Some(plan_leg(
                    id,
                    o,
                    mission,
                    &rates,
                    facility,
                    settings.record_timings,
                    session,
                )),
                _ => None,
            }
        })
        .collect();
    let mut legs = Vec::new();
    let mut skipped = Vec::new();
    for (piece, validated) in pieces.iter().zip(validated.iter_mut()) {
        let o = &piece.outcome;
        match &piece.left_out {
            Some(reason) => {
                // Thesis sec. 2.3.3: a piece still infeasible after the slicer is skipped. A
                // piece no placement hosts was never solved: the envelope said so before the
                // run (its samples are in the coverage), so it is no warning, one per piece.
                if matches!(o.status, LegStatus::NotHostable(_)) {
                    tracing::debug!("leg {}: {reason}, left out of the plan", o.label);
                } else {
                    tracing::warn!("leg {}: {reason}, left out of the plan", o.label);
                }
                skipped.push(SkippedPiece {
                    label: o.label.clone(),
                    mission_range: [o.leg.mission_range.0, o.leg.mission_range.1],
                    status: o.status.clone(),
                    reason: reason.clone(),
                });
            }
            None => {
                if o.status == LegStatus::Stalled {
                    tracing::warn!(
                        "leg {}: the SQP stalled at a feasible point (KKT test not met); kept \
                         in the plan",
                        o.label
                    );
                }
                legs.extend(validated.take());
            }
        }
    }
    let sessions: Vec<&LegSession> = legs.iter().map(|l| &l.session).collect();
    let (leg_gap_s, leg_gap_requested_s) = leg_gap(settings.leg_gap_s, &sessions);
    let (transfers, transfer_records) = plan_gaps(facility, settings, &legs, leg_gap_s)?;
    Ok(PlanInput {
        record: RunRecord {
            format: RUN_RECORD_FORMAT,
            tool: TOOL.into(),
            inputs: Vec::<InputRecord>::new(),
            mission: MissionRecord {
                name: mission.name.clone(),
                epoch0: mission.epoch0.clone(),
                samples: mission.samples.len(),
            },
            preprocess: settings.preprocess,
            // The thread count changes nothing in the results: the plan is the same for any.
            solve: SolveSettings {
                threads: None,
                ..settings.solve.clone()
            },
            envelope: EnvelopeSettings {
                threads: None,
                ..settings.envelope
            },
            leg_gap_s,
            leg_gap_requested_s,
            transfers: transfer_records,
            goals: settings.goals.clone().with_facility_names(facility),
            skipped,
            // A caller that chose the lamp with `lamp::search` records it here.
            lamp: None,
        },
        facility_toml: facility.to_toml(),
        scene: [Hemisphere::North, Hemisphere::South].map(|h| Scene::from_facility(facility, h)),
        legs,
        transfers,
    })
}

/// The transfers of every gap between the plan's legs ([`session::plan_transfers`], checked
/// at the certification rate) and their records: each gap is `leg_gap_s`, or longer (rounded
/// up to 0.1 s, said at warn level) when ramp-out, transfer and ramp-in need more than
/// `leg_gap_s` less [`MIN_TRANSFER_REST_S`].
fn plan_gaps(
    facility: &Facility,
    settings: &MapSettings,
    legs: &[PlanLeg],
    leg_gap_s: f64,
) -> Result<(Vec<session::Transfer>, Vec<TransferRecord>), RunError> {
    let transfer_settings = session::TransferSettings {
        rate_hz: settings.solve.certify.rate_hz,
        ..session::TransferSettings::default()
    };
    let pairs: Vec<(Hemisphere, LegSession)> = legs
        .iter()
        .map(|l| (l.summary.hemisphere, l.session.clone()))
        .collect();
    let planned = session::plan_transfers(facility, &pairs, &transfer_settings);
    let mut transfers = Vec::with_capacity(planned.len());
    let mut records = Vec::with_capacity(planned.len());
    for (k, t) in planned.into_iter().enumerate() {
        let ids = [legs[k].summary.id, legs[k + 1].summary.id];
        let t = t.map_err(|error| RunError::Transfer { legs: ids, error })?;
        let need = session::gap_needed_s(&legs[k].session, &t, &legs[k + 1].session);
        let (gap_s, gap_requested_s) = if need + MIN_TRANSFER_REST_S <= leg_gap_s {
            (leg_gap_s, None)
        } else {
            let grown = ((need + MIN_TRANSFER_REST_S) * 10.0).ceil() / 10.0;
            tracing::warn!(
                "gap {k} (legs {} → {}): ramps and transfer{} need {need:.1} s: the leg gap \
                 grows from {leg_gap_s} s to {grown} s",
                ids[0],
                ids[1],
                if t.hold.is_some() {
                    " with the face swap"
                } else {
                    ""
                },
            );
            (grown, Some(leg_gap_s))
        };
        let hold_ns = t.hold.map(|i| [t.states[i].ns, t.states[i + 1].ns]);
        records.push(TransferRecord {
            gap: k,
            legs: ids,
            hemispheres: [t.from, t.to],
            routes: t.routes.clone(),
            hold_ns,
            hold_s: hold_ns.map_or(0.0, |[a, b]| (b - a) as f64 * 1e-9),
            duration_s: t.duration_s(),
            gap_s,
            gap_requested_s,
        });
        transfers.push(t);
    }
    Ok((transfers, records))
}

/// The least rest at the end of a transfer when the gap is longer than it needs, s: a gap
/// whose ramps and transfer leave less than this grows (no two goal points closer than a
/// controller's millisecond).
pub const MIN_TRANSFER_REST_S: f64 = 0.01;

/// The leg gap of the plan: `asked`, or the longest ramp-out + ramp-in pair when that is
/// longer (rounded up to 0.1 s; said at warn level), and the gap asked for when it grew.
fn leg_gap(asked: f64, sessions: &[&LegSession]) -> (f64, Option<f64>) {
    let need = session::required_gap_s(sessions);
    if need <= asked {
        return (asked, None);
    }
    let grown = (need * 10.0).ceil() / 10.0;
    tracing::warn!(
        "the leg gap grows from {asked} s to {grown} s: the ramps out of one leg and into the \
         next need {need:.1} s"
    );
    (grown, Some(asked))
}

/// One piece of the plan: its summary, validation, samples and ramps.
fn plan_leg(
    id: usize,
    o: &LegOutcome,
    mission: &Mission,
    rates: &[Vector3<f64>],
    facility: &Facility,
    record_timings: bool,
    session: LegSession,
) -> PlanLeg {
    let validation =
        validation::validate_leg_with_mission_rates(facility, &o.leg, &o.eval, mission, rates);
    let samples = o
        .eval
        .samples
        .iter()
        .map(|s| PlanSample {
            t: s.t,
            q: s.robots.map(|r| r.q),
            qdot: s.robots.map(|r| r.qdot),
            t_g_ee: s.robots.map(|r| r.t_g_ee),
            points: s.robots.map(|r| r.points),
        })
        .collect();
    PlanLeg {
        summary: LegSummary {
            id,
            label: o.label.clone(),
            parent: o.parent,
            depth: o.depth as u32,
            hemisphere: o.leg.hemisphere,
            mission_range: [o.leg.mission_range.0, o.leg.mission_range.1],
            scaling: o.leg.scaling,
            x: o.x,
            cost: o.cost,
            max_constraint: o.max_constraint,
            status: o.status.clone(),
            iterations: o.iterations,
            evaluations: o.evaluations,
            solved_samples: o.solved_samples,
            full_resolution_resolve: o.full_resolution_resolve,
            motion: o.motion,
            solve_time_s: record_timings.then_some(o.solve_time.as_secs_f64()),
        },
        validation,
        samples,
        session,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_through_json_and_are_checked() {
        let s = MapSettings::default();
        s.validate().unwrap();
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<MapSettings>(&text).unwrap(), s);
        // Missing fields take their defaults; unknown ones are refused.
        let partial: MapSettings = serde_json::from_str(r#"{"leg_gap_s": 2.5}"#).unwrap();
        assert_eq!(partial.leg_gap_s, 2.5);
        assert_eq!(partial.solve, SolveSettings::default());
        assert!(serde_json::from_str::<MapSettings>(r#"{"leg_gap": 2.5}"#).is_err());
        for gap in [-1.0, f64::NAN, f64::INFINITY] {
            let bad = MapSettings {
                leg_gap_s: gap,
                ..MapSettings::default()
            };
            assert!(matches!(bad.validate(), Err(RunError::LegGap(_))), "{gap}");
        }
        let mut bad = MapSettings::default();
        bad.preprocess.length_scale = 0.0;
        assert!(matches!(bad.validate(), Err(RunError::Settings(_))));
    }

    #[test]
    fn the_facility_is_taken_at_the_runs_length_scale() {
        let f = Facility::raffaello();
        assert_eq!(
            MapSettings::for_facility(&f).preprocess.length_scale,
            f.mockup.delta_l
        );
        let at = facility_at_length_scale(&f, 1.0 / 2000.0).unwrap();
        assert_eq!(at.mockup.delta_l, 1.0 / 2000.0);
        // A scale the facility refuses is an error before any solving, naming the scale.
        let e = facility_at_length_scale(&f, -0.5).unwrap_err();
        assert!(matches!(e, RunError::Facility { .. }), "{e}");
        assert!(e.to_string().contains("-0.5"), "{e}");
    }

    #[test]
    fn the_leg_gap_grows_when_the_ramps_need_more() {
        let q = [[0.1; 6], [0.2; 6]];
        let mut v = [[1e-3; 6]; 2];
        let slow = session::LegEnd { q, qdot: v };
        v[1][0] = 3.0; // 3 rad/s on GP12_2's S axis at 1 rad/s²: a 4.6 s ramp or longer
        let fast = session::LegEnd { q, qdot: v };
        let accel = Facility::raffaello().robots.map(|r| r.accel_rad_s2);
        let a = session::leg_session_unchecked(&accel, 0, &slow, &fast).unwrap();
        let b = session::leg_session_unchecked(&accel, 1, &fast, &slow).unwrap();
        let need = a.ramp_out.duration_s() + b.ramp_in.duration_s();
        assert!(need > 9.0, "{need}");
        assert_eq!(leg_gap(20.0, &[&a, &b]), (20.0, None));
        let (grown, asked) = leg_gap(5.0, &[&a, &b]);
        assert_eq!(asked, Some(5.0));
        assert!(grown >= need && grown < need + 0.1 + 1e-9, "{grown} {need}");
    }

    #[test]
    fn the_embedded_input_hashes_the_embedded_mission() {
        let a = embedded_input();
        assert_eq!(a.role, "embedded");
        assert_eq!(a.sha256.len(), 64);
        assert_eq!(a, embedded_input());
    }
}
