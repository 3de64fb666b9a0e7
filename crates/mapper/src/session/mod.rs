//! The session a controller plays: each leg entered from rest by a ramp-in and left to rest
//! by a ramp-out ([`ramp`]), both outside the mission window (in the gap between legs), so the
//! leg's own samples are untouched.
//!
//! [`leg_session`] plans the two ramps of a leg within the facility's acceleration limits
//! (`accel_rad_s2` of each robot) and checks them with the same continuous-time check as the
//! legs ([`check_motion`]: limits, speeds, room, robot–robot, lamp, in the leg's hemisphere)
//! at the controller rate. A ramp that violates anything is planned again shorter (its rest
//! point closer to the leg) or longer; if none is safe, the ramp joins the leg one sample
//! further in (the samples outside the join leave the plan, see [`leg_session`]); if no join
//! within [`MAX_TRIM_SAMPLES`] is safe, the leg has no session and the error says why. No
//! unsafe ramp is ever returned.
//!
//! The rest states are where whatever moves the robots between legs starts and ends:
//! [`LegSession::rest_before`] (the start of the ramp-in) and [`LegSession::rest_after`] (the
//! end of the ramp-out). [`plan_transfer`] moves both robots from the rest after one leg to
//! the rest before the next (collision-free, with the mock-up face swap as a hold at a
//! hemisphere change; see its module docs).

pub mod ramp;
mod transfer;

use gp12_kin::Joints;
use thiserror::Error;

use crate::constraints::{
    check_motion, CollisionModel, ConstraintError, Constraints, MotionViolation, TimedState,
};
use crate::facility::Facility;
use crate::leg::Hemisphere;
pub use ramp::{Ramp, RampError, RampKind, RampPoint, MAX_RAMP_S, MIN_RAMP_S, RAMP_STEP_S};
pub use transfer::{
    check_transfer, gap_needed_s, plan_transfer, plan_transfers, Route, Transfer, TransferError,
    TransferSettings, PARK,
};

/// A state of both robots at rest (rates 0): joint positions `[GP12₁, GP12₂]`, rad.
pub type RestState = [Joints; 2];

/// The ramps of one leg.
#[derive(Clone, Debug, PartialEq)]
pub struct LegSession {
    /// From rest to the leg's first state; ends at the leg's first sample.
    pub ramp_in: Ramp,
    /// From the leg's last state to rest; starts at the leg's last sample.
    pub ramp_out: Ramp,
}

impl LegSession {
    /// Where the robots must be, at rest, before the leg: the start of the ramp-in.
    pub fn rest_before(&self) -> RestState {
        self.ramp_in.rest()
    }

    /// Where the robots are, at rest, after the leg: the end of the ramp-out.
    pub fn rest_after(&self) -> RestState {
        self.ramp_out.rest()
    }
}

/// Why a leg has no session.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SessionError {
    /// The ramp cannot be planned within the acceleration limits.
    #[error("leg {leg}: ramp-{}: {error}", kind_word(*.kind))]
    Ramp {
        /// Plan leg id.
        leg: usize,
        /// Which ramp.
        kind: RampKind,
        /// What failed.
        error: RampError,
    },
    /// The constraints could not be set up or evaluated.
    #[error("leg {leg}: ramp check: {error}")]
    Constraint {
        /// Plan leg id.
        leg: usize,
        /// What failed.
        error: ConstraintError,
    },
    /// Fewer than 2 samples: nothing to ramp into.
    #[error("leg {leg}: {samples} sample(s), a session needs at least 2")]
    TooShort {
        /// Plan leg id.
        leg: usize,
        /// Its samples.
        samples: usize,
    },
    /// Every ramp the acceleration limits allow violates a constraint.
    #[error(
        "leg {leg}: no safe ramp-{} (the first tried, {duration_s} s, violates {} by {:.3e} at \
         t = {:.3} s)",
        kind_word(*.kind), .violation.check.label(), .violation.value, .violation.t
    )]
    Unsafe {
        /// Plan leg id.
        leg: usize,
        /// Which ramp.
        kind: RampKind,
        /// Duration of the first ramp tried, s.
        duration_s: f64,
        /// Its first violation (time from the ramp's start).
        violation: MotionViolation,
    },
}

fn kind_word(kind: RampKind) -> &'static str {
    match kind {
        RampKind::In => "in",
        RampKind::Out => "out",
    }
}

/// A leg end as the ramps see it: both robots' positions and rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegEnd {
    /// Joint positions `[GP12₁, GP12₂]`, rad.
    pub q: [Joints; 2],
    /// Joint rates, rad/s.
    pub qdot: [Joints; 2],
}

/// Most samples [`leg_session`] drops at either end of a leg to find a safe join.
pub const MAX_TRIM_SAMPLES: usize = 8;

/// A leg's session and the samples dropped to find safe joins.
#[derive(Clone, Debug, PartialEq)]
pub struct TrimmedSession {
    /// The ramps.
    pub session: LegSession,
    /// Samples dropped at the start and at the end of the leg: the ramp-in joins sample
    /// `trim[0]`, the ramp-out sample `n − 1 − trim[1]`.
    pub trim: [usize; 2],
}

/// The ramps of leg `leg` (plan id, for errors) on `hemisphere`, whose states are `states`
/// (every sample, in order), planned within `facility`'s acceleration limits and checked at
/// `rate_hz` (see the module docs).
///
/// A leg the envelope or the slicer cut where a constraint binds starts or ends on that
/// constraint, moving away from it (or towards it): no ramp with a continuous rate can join
/// it there without crossing the constraint. The solver gives a piece's ends the slack its
/// first ramps need where it can ([`crate::optimise::certify`]); where it cannot, the ramp
/// joins a later first sample (an earlier last one), up to [`MAX_TRIM_SAMPLES`] in, and the
/// samples outside the joins are dropped from the leg ([`TrimmedSession::trim`]); the samples
/// kept are untouched.
///
/// # Errors
///
/// [`SessionError`]: fewer than 2 samples, no ramp within the limits, constraints that cannot
/// be set up, or no safe ramp within [`MAX_TRIM_SAMPLES`] of either end.
pub fn leg_session(
    facility: &Facility,
    hemisphere: Hemisphere,
    leg: usize,
    states: &[LegEnd],
    rate_hz: f64,
) -> Result<TrimmedSession, SessionError> {
    let n = states.len();
    if n < 2 {
        return Err(SessionError::TooShort { leg, samples: n });
    }
    let c = Constraints::new(facility, hemisphere, CollisionModel::default())
        .map_err(|error| SessionError::Constraint { leg, error })?;
    let accel = facility.robots.clone().map(|r| r.accel_rad_s2);
    let max_trim = MAX_TRIM_SAMPLES.min(n.saturating_sub(2));
    let mut first_error = None;
    let mut ramp_in = None;
    for (k, first) in states.iter().enumerate().take(max_trim + 1) {
        match safe_ramp(&c, RampKind::In, first, &accel, leg, rate_hz) {
            Ok(r) => {
                ramp_in = Some((k, r));
                break;
            }
            Err(e @ SessionError::Unsafe { .. }) => {
                first_error.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    let Some((k_in, ramp_in)) = ramp_in else {
        return Err(first_error.expect("at least one join was tried"));
    };
    let mut first_error = None;
    let max_out = max_trim.min(n.saturating_sub(2 + k_in));
    for k in 0..=max_out {
        match safe_ramp(&c, RampKind::Out, &states[n - 1 - k], &accel, leg, rate_hz) {
            Ok(ramp_out) => {
                return Ok(TrimmedSession {
                    session: LegSession { ramp_in, ramp_out },
                    trim: [k_in, k],
                })
            }
            Err(e @ SessionError::Unsafe { .. }) => {
                first_error.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    Err(first_error.expect("at least one join was tried"))
}

/// The ramps of a leg planned on the acceleration limits alone, not checked against the
/// room: for tests and tools that build plans of synthetic legs ([`leg_session`] is what a
/// run uses).
///
/// # Errors
///
/// [`SessionError::Ramp`].
pub fn leg_session_unchecked(
    accel: &[Joints; 2],
    leg: usize,
    first: &LegEnd,
    last: &LegEnd,
) -> Result<LegSession, SessionError> {
    let plan =
        |kind, end: &LegEnd| {
            ramp::plan(kind, &end.q, &end.qdot, accel, MIN_RAMP_S)
                .map_err(|error| SessionError::Ramp { leg, kind, error })
        };
    Ok(LegSession {
        ramp_in: plan(RampKind::In, first)?,
        ramp_out: plan(RampKind::Out, last)?,
    })
}

/// The timed states of a ramp (times from its start, ns).
pub fn ramp_states(ramp: &Ramp) -> Vec<TimedState> {
    ramp.points
        .iter()
        .map(|p| TimedState {
            ns: p.offset_ns,
            q: p.q,
            qdot: p.qdot,
        })
        .collect()
}

/// The first ramp of `kind` that passes [`check_motion`]: [`MIN_RAMP_S`] (or what the limits
/// need) first, then the shortest the limits allow (the rest point closest to the leg).
///
/// Longer ramps are not tried: a ramp's path is the joint-space segment from its rest point to
/// the join, along the leg's rate, `v₁ T / 2` long, at rates within `|v₁|`. A longer ramp
/// flies a segment that contains the shorter one's, so where the shorter crosses a limit the
/// longer does too.
fn safe_ramp(
    c: &Constraints,
    kind: RampKind,
    end: &LegEnd,
    accel: &[Joints; 2],
    leg: usize,
    rate_hz: f64,
) -> Result<Ramp, SessionError> {
    let mut first_failure: Option<(f64, MotionViolation)> = None;
    let mut tried = Vec::new();
    for min_s in [MIN_RAMP_S, RAMP_STEP_S] {
        let r = ramp::plan(kind, &end.q, &end.qdot, accel, min_s)
            .map_err(|error| SessionError::Ramp { leg, kind, error })?;
        if tried.contains(&r.duration_ns) {
            // The limits need more than MIN_RAMP_S: both tries give the same ramp.
            continue;
        }
        tried.push(r.duration_ns);
        let report = check_motion(c, &ramp_states(&r), rate_hz)
            .map_err(|error| SessionError::Constraint { leg, error })?;
        match report.violations.first() {
            None => return Ok(r),
            Some(v) => {
                first_failure.get_or_insert((r.duration_s(), *v));
            }
        }
    }
    let (duration_s, violation) = first_failure.expect("at least one ramp was tried");
    Err(SessionError::Unsafe {
        leg,
        kind,
        duration_s,
        violation,
    })
}

/// The gap between legs k and k + 1 the ramps need: the ramp-out of k and the ramp-in of
/// k + 1 both fit in it, s (0 for fewer than two legs).
pub fn required_gap_s(sessions: &[&LegSession]) -> f64 {
    sessions
        .windows(2)
        .map(|w| (w[0].ramp_out.duration_ns + w[1].ramp_in.duration_ns) as f64 * 1e-9)
        .fold(0.0, f64::max)
}

/// The plan time, ns, of a ramp's start given the plan time of the leg sample it joins.
pub fn ramp_start_ns(ramp: &Ramp, join_ns: u64) -> u64 {
    match ramp.kind {
        RampKind::In => join_ns.saturating_sub(ramp.duration_ns),
        RampKind::Out => join_ns,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leg_no_ramp_can_join_safely_is_an_error_not_a_ramp() {
        let f = Facility::raffaello();
        // S axis of GP12_1 at 3.2 rad, beyond its 170° limit, at every sample.
        let mut q = [
            [0.0, 0.3, 0.2, 0.0, 0.5, 0.0],
            [0.0, 0.3, 0.2, 0.0, 0.5, 0.0],
        ];
        q[0][0] = 3.2;
        let s = LegEnd {
            q,
            qdot: [[1e-3; 6]; 2],
        };
        let e = leg_session(&f, Hemisphere::North, 7, &[s; 4], 50.0).unwrap_err();
        assert!(matches!(e, SessionError::Unsafe { leg: 7, .. }), "{e}");
        assert!(e.to_string().contains("joint upper GP12_1"), "{e}");
        let e = leg_session(&f, Hemisphere::North, 7, &[s], 50.0).unwrap_err();
        assert_eq!(e, SessionError::TooShort { leg: 7, samples: 1 });
        assert!(leg_session(&f, Hemisphere::North, 7, &[], 50.0).is_err());
    }
}
