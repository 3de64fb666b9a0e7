//! Transfers in the plan: the joint-space motion of both robots between legs
//! ([`crate::session::plan_transfer`]) written as goals on `/gp12_N/transfer_trajectory`
//! (or one 12-joint goal on [`TRANSFER_TOPICS`]`[2]` with `--goals combined`), shaped for the
//! controller like the legs' goals: joint names, stamp zero, rest to rest.
//!
//! A transfer starts at the end of leg k's ramp-out and ends at the start of leg k + 1's
//! ramp-in; when the gap is longer than the transfer needs, the robots rest at the end (one
//! more goal point, at rest, at the ramp-in's start), so a transfer joins both ramps exactly
//! in position, rate and time.
//!
//! A controller with a point limit (MotoROS2) gets the transfer cut into consecutive goals at
//! its rest states ([`transfer_goal_states`]): always at the face-swap hold (the goal before it
//! ends at the park configuration when the hold starts, the next starts there when it ends;
//! the hold is the time between the two goals), and otherwise at the waypoints where the
//! motion stops, as few goals as the limit allows. The states are never resampled: what is
//! written is what [`crate::session::check_transfer`] checked. Without a point limit a
//! transfer is one goal (the hold two points at rest).

use serde::{Deserialize, Serialize};

use crate::constraints::TimedState;
use crate::leg::Hemisphere;
use crate::session::Route;

/// Topics of the transfer goals: GP12₁, GP12₂ (per-robot goals) and the combined 12-joint
/// goal (MotoROS2, `--goals combined`).
pub const TRANSFER_TOPICS: [&str; 3] = [
    "/gp12_1/transfer_trajectory",
    "/gp12_2/transfer_trajectory",
    "/yrc1000/transfer_trajectory",
];

/// What the run record says of one transfer ([`super::RunRecord::transfers`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferRecord {
    /// Gap index: the transfer after the `gap`-th leg of the plan (0-based).
    pub gap: usize,
    /// Plan ids of the legs before and after.
    pub legs: [usize; 2],
    /// Hemispheres of the legs before and after (the mock-up face before and after a hold).
    pub hemispheres: [Hemisphere; 2],
    /// The route of each side (two at a face swap: before and after the hold).
    pub routes: Vec<Route>,
    /// The face-swap hold, ns from the transfer's start: `[start, end]` (both robots at rest
    /// at the park configuration); absent without a hemisphere change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_ns: Option<[u64; 2]>,
    /// Duration of the hold, s (0 without one).
    pub hold_s: f64,
    /// Duration of the transfer's motion including the hold, s (the rest at its end not
    /// counted).
    pub duration_s: f64,
    /// The gap of the plan between the last sample of the leg before and the first of the leg
    /// after, s: the leg gap, or longer when ramp-out, transfer and ramp-in need more.
    pub gap_s: f64,
    /// The leg gap asked for, when this gap grew beyond it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_requested_s: Option<f64>,
}

/// Why a transfer cannot be cut into goals.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("transfer {gap}: a motion between two rest states has {points} points, more than the controller's {limit}")]
pub struct TransferGoalError {
    /// Gap index.
    pub gap: usize,
    /// Points of the motion that does not fit.
    pub points: usize,
    /// The limit.
    pub limit: usize,
}

/// Both robots at rest (every rate exactly 0).
pub fn at_rest(s: &TimedState) -> bool {
    s.qdot.iter().flatten().all(|v| *v == 0.0)
}

/// The goals of one transfer (`states` in plan time, rest to rest; `hold`: the index `i` of
/// the hold, `states[i]` and `states[i + 1]` at rest): one goal when `limit` is `None`;
/// otherwise cut at the hold and at rest states into goals of at most `limit` points each
/// (see the module docs). Consecutive goals share their rest state, except at the hold.
///
/// # Errors
/// [`TransferGoalError`] when a motion between two consecutive rest states has more points
/// than `limit`.
pub fn transfer_goal_states(
    gap: usize,
    states: &[TimedState],
    hold: Option<usize>,
    limit: Option<usize>,
) -> Result<Vec<Vec<TimedState>>, TransferGoalError> {
    let Some(limit) = limit else {
        return Ok(vec![states.to_vec()]);
    };
    let sides: Vec<&[TimedState]> = match hold {
        Some(i) if i + 1 < states.len() => vec![&states[..=i], &states[i + 1..]],
        _ => vec![states],
    };
    let mut out = Vec::new();
    for side in sides {
        if side.len() <= limit.max(2) {
            out.push(side.to_vec());
            continue;
        }
        let mut start = 0;
        while start + 1 < side.len() {
            let last = (start + limit - 1).min(side.len() - 1);
            let end = if last == side.len() - 1 {
                Some(last)
            } else {
                (start + 1..=last).rev().find(|&k| at_rest(&side[k]))
            };
            let Some(end) = end else {
                let next = (start + 1..side.len())
                    .find(|&k| at_rest(&side[k]))
                    .unwrap_or(side.len() - 1);
                return Err(TransferGoalError {
                    gap,
                    points: next - start + 1,
                    limit,
                });
            };
            out.push(side[start..=end].to_vec());
            start = end;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(ns: u64, moving: bool) -> TimedState {
        TimedState {
            ns,
            q: [[ns as f64; 6]; 2],
            qdot: [[if moving { 1.0 } else { 0.0 }; 6]; 2],
        }
    }

    #[test]
    fn cuts_at_rest_states_within_the_limit() {
        // rest, 3 moving, rest, 3 moving, rest: 9 points.
        let states: Vec<TimedState> = (0..9).map(|k| s(k, k % 4 != 0)).collect();
        assert_eq!(
            transfer_goal_states(0, &states, None, None).unwrap().len(),
            1
        );
        let goals = transfer_goal_states(0, &states, None, Some(6)).unwrap();
        assert_eq!(goals.len(), 2);
        assert_eq!(goals[0].len(), 5);
        assert_eq!(goals[0].last(), goals[1].first());
        assert!(goals
            .iter()
            .all(|g| g.len() <= 6 && at_rest(&g[0]) && at_rest(g.last().unwrap())));
        let err = transfer_goal_states(3, &states, None, Some(4)).unwrap_err();
        assert_eq!((err.gap, err.points, err.limit), (3, 5, 4));
    }

    #[test]
    fn the_hold_is_between_two_goals() {
        // rest, moving, rest (hold start) | rest (hold end), moving, rest.
        let states = vec![
            s(0, false),
            s(1, true),
            s(2, false),
            s(100, false),
            s(101, true),
            s(102, false),
        ];
        let goals = transfer_goal_states(0, &states, Some(2), Some(200)).unwrap();
        assert_eq!(goals.len(), 2);
        assert_eq!(goals[0].last().unwrap().ns, 2);
        assert_eq!(goals[1][0].ns, 100);
    }
}
