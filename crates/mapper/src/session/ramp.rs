//! Ramps: the joint-space motions from rest into a leg's first state and from its last state
//! back to rest, both robots at once.
//!
//! # Profile
//!
//! Per joint, with `v₁` the leg's rate at the join and `τ = s / T` the fraction of the ramp's
//! duration `T`, a ramp-in flies the velocity `v(τ) = v₁ (3τ² − 2τ³)` (a ramp-out its mirror
//! `v₁ (1 − 3τ² + 2τ³)`): the rate rises monotonically from exactly 0 to `v₁`, with zero
//! acceleration at both ends. The position is the quartic that integrates it, which is the
//! quintic with `q̈ = 0` at both ends; the rest point lies `v₁ T / 2` behind the join (ahead of
//! it for a ramp-out), a fraction of a degree for the leg rates of a plan. So:
//!
//! - the speed never exceeds `|v₁|` (the leg's own rate, within the limits),
//! - the peak acceleration is `1.5 |v₁| / T` at `τ = ½`,
//! - the ramp joins the leg's state exactly (position and rate) and starts or ends at rest
//!   with rates exactly 0.
//!
//! # Duration and points
//!
//! `T` is a multiple of [`RAMP_STEP_S`], at least [`MIN_RAMP_S`], and long enough that the
//! acceleration a controller flies through the written points stays within the facility's
//! `accel_rad_s2`: both MotoROS2 and ros2_control's joint_trajectory_controller interpolate
//! positions and rates with cubic Hermite segments, whose acceleration is largest at a segment
//! end; [`Ramp::hermite_peak_accel`] measures it on the written points and the duration grows
//! until every joint is within its limit. The points are written every [`RAMP_STEP_S`].

use gp12_kin::Joints;

use crate::facility::Robot;

/// Time between the points of a ramp, s (also the granularity of its duration).
pub const RAMP_STEP_S: f64 = 0.2;

/// Shortest ramp, s: long enough for a few points, short beside the default 10 s leg gap.
pub const MIN_RAMP_S: f64 = 1.0;

/// Longest ramp the planner tries, s: beyond it the leg's rate is not one a ramp should
/// reach (a joint at its speed limit needs about 7 s at 1 rad/s²).
pub const MAX_RAMP_S: f64 = 60.0;

/// Which end of a leg a ramp serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RampKind {
    /// From rest to the leg's first state.
    In,
    /// From the leg's last state to rest.
    Out,
}

/// One written point of a ramp: both robots' positions and rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampPoint {
    /// Time since the ramp's start, ns.
    pub offset_ns: u64,
    /// Joint positions `[GP12₁, GP12₂]`, rad.
    pub q: [Joints; 2],
    /// Joint rates, rad/s.
    pub qdot: [Joints; 2],
}

/// A ramp of both robots (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Ramp {
    /// Which end of the leg.
    pub kind: RampKind,
    /// Duration, ns (a multiple of [`RAMP_STEP_S`]).
    pub duration_ns: u64,
    /// The points, from the ramp's start (offset 0) to its end (offset `duration_ns`)
    /// inclusive: a ramp-in ends at the leg's first state, a ramp-out starts at its last.
    pub points: Vec<RampPoint>,
}

/// Why a ramp cannot be planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RampError {
    /// A joint state or limit is not finite, or a limit is not positive.
    #[error("GP12_{robot} joint {joint}: {what} is not finite and positive")]
    Input {
        /// Robot number (1 or 2).
        robot: usize,
        /// Joint index (0 = S … 5 = T).
        joint: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// The leg's rate at the join needs a ramp longer than [`MAX_RAMP_S`].
    #[error(
        "GP12_{robot} joint {joint}: a rate of {rate:.3e} rad/s needs more than {MAX_RAMP_S} s at \
         {accel} rad/s²"
    )]
    TooFast {
        /// Robot number (1 or 2).
        robot: usize,
        /// Joint index.
        joint: usize,
        /// The rate at the join, rad/s.
        rate: f64,
        /// The acceleration limit, rad/s².
        accel: f64,
    },
}

impl Ramp {
    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_ns as f64 * 1e-9
    }

    /// The rest state of both robots: the first point of a ramp-in, the last of a ramp-out.
    pub fn rest(&self) -> [Joints; 2] {
        match self.kind {
            RampKind::In => self.points[0].q,
            RampKind::Out => self.points[self.points.len() - 1].q,
        }
    }

    /// The leg state it joins: the last point of a ramp-in, the first of a ramp-out.
    pub fn join(&self) -> ([Joints; 2], [Joints; 2]) {
        let p = match self.kind {
            RampKind::In => &self.points[self.points.len() - 1],
            RampKind::Out => &self.points[0],
        };
        (p.q, p.qdot)
    }

    /// Largest `|q̈|` per robot and joint of the cubic Hermite segments through the points
    /// (the motion a controller flies through them; a segment's acceleration is linear in
    /// time, so its largest value is at an end).
    pub fn hermite_peak_accel(&self) -> [Joints; 2] {
        self.points.windows(2).fold([[0.0; 6]; 2], |mut peak, w| {
            let h = (w[1].offset_ns - w[0].offset_ns) as f64 * 1e-9;
            let seg = hermite_segment_peak(h, (&w[0].q, &w[0].qdot), (&w[1].q, &w[1].qdot));
            for (p, s) in peak.iter_mut().flatten().zip(seg.iter().flatten()) {
                *p = f64::max(*p, *s);
            }
            peak
        })
    }
}

/// Largest `|q̈|` per robot and joint on the cubic Hermite segment of `h` seconds from the
/// state `(q, qdot)` of both robots at `from` to the one at `to`: the larger of
/// [`hermite_end_accels`] at its two ends (the acceleration is linear in between). NaN only
/// when both ends are.
pub fn hermite_segment_peak(
    h: f64,
    from: (&[Joints; 2], &[Joints; 2]),
    to: (&[Joints; 2], &[Joints; 2]),
) -> [Joints; 2] {
    std::array::from_fn(|r| {
        std::array::from_fn(|j| {
            let (a0, a1) =
                hermite_end_accels(from.0[r][j], from.1[r][j], to.0[r][j], to.1[r][j], h);
            a0.abs().max(a1.abs())
        })
    })
}

/// Accelerations at the start and the end of the cubic Hermite segment from `(p0, v0)` to
/// `(p1, v1)` over `h` seconds.
pub fn hermite_end_accels(p0: f64, v0: f64, p1: f64, v1: f64, h: f64) -> (f64, f64) {
    let d = p1 - p0;
    (
        6.0 * d / (h * h) - (4.0 * v0 + 2.0 * v1) / h,
        -6.0 * d / (h * h) + (2.0 * v0 + 4.0 * v1) / h,
    )
}

/// The ramp of `kind` joining the leg state `(q, qdot)` of both robots, within the
/// acceleration limits `accel` (rad/s², per robot and joint), at least `min_duration_s` long
/// (rounded up to a multiple of [`RAMP_STEP_S`], at least one step; [`MIN_RAMP_S`] is the
/// usual floor).
///
/// # Errors
///
/// [`RampError::Input`] for a non-finite state or a limit that is not positive,
/// [`RampError::TooFast`] when no duration up to [`MAX_RAMP_S`] keeps the written points
/// within the limits.
pub fn plan(
    kind: RampKind,
    q: &[Joints; 2],
    qdot: &[Joints; 2],
    accel: &[Joints; 2],
    min_duration_s: f64,
) -> Result<Ramp, RampError> {
    let mut t_acc: f64 = 0.0;
    for robot in Robot::BOTH {
        let r = robot.index();
        for j in 0..6 {
            let bad = |what| RampError::Input {
                robot: robot.number(),
                joint: j,
                what,
            };
            if !q[r][j].is_finite() {
                return Err(bad("position"));
            }
            if !qdot[r][j].is_finite() {
                return Err(bad("rate"));
            }
            if !(accel[r][j].is_finite() && accel[r][j] > 0.0) {
                return Err(bad("acceleration limit"));
            }
            t_acc = t_acc.max(1.5 * qdot[r][j].abs() / accel[r][j]);
        }
    }
    let steps = |t: f64| ((t / RAMP_STEP_S) - 1e-9).ceil().max(1.0) as u64;
    let mut n = steps(t_acc.max(min_duration_s));
    let max_n = steps(MAX_RAMP_S);
    loop {
        let ramp = profile(kind, q, qdot, n);
        let peak = ramp.hermite_peak_accel();
        let over = (0..2)
            .flat_map(|r| (0..6).map(move |j| (r, j)))
            .find(|&(r, j)| peak[r][j] > accel[r][j]);
        match over {
            None => return Ok(ramp),
            Some((r, j)) if n >= max_n => {
                return Err(RampError::TooFast {
                    robot: r + 1,
                    joint: j,
                    rate: qdot[r][j],
                    accel: accel[r][j],
                })
            }
            Some(_) => n = (n + n.div_ceil(4)).min(max_n),
        }
    }
}

/// The ramp of `kind` over `n` steps of [`RAMP_STEP_S`] (see the module docs).
fn profile(kind: RampKind, q: &[Joints; 2], qdot: &[Joints; 2], n: u64) -> Ramp {
    let step_ns = (RAMP_STEP_S * 1e9).round() as u64;
    let t = n as f64 * RAMP_STEP_S;
    let points = (0..=n)
        .map(|k| {
            let tau = k as f64 / n as f64;
            let mut pq = [[0.0; 6]; 2];
            let mut pv = [[0.0; 6]; 2];
            for r in 0..2 {
                for j in 0..6 {
                    let v1 = qdot[r][j];
                    let (dq, v) = match kind {
                        // Rest at q − v₁T/2; rises to (q, v₁).
                        RampKind::In => (
                            v1 * t * (tau.powi(3) - 0.5 * tau.powi(4) - 0.5),
                            v1 * (3.0 * tau * tau - 2.0 * tau.powi(3)),
                        ),
                        // From (q, v₁) to rest at q + v₁T/2.
                        RampKind::Out => (
                            v1 * t * (tau - tau.powi(3) + 0.5 * tau.powi(4)),
                            v1 * (1.0 - 3.0 * tau * tau + 2.0 * tau.powi(3)),
                        ),
                    };
                    pq[r][j] = q[r][j] + dq;
                    pv[r][j] = v;
                }
            }
            // The ends are exact: the join is the leg's state, the rest has rates 0.
            let join = match kind {
                RampKind::In => k == n,
                RampKind::Out => k == 0,
            };
            if join {
                pq = *q;
                pv = *qdot;
            } else if (kind == RampKind::In && k == 0) || (kind == RampKind::Out && k == n) {
                pv = [[0.0; 6]; 2];
            }
            RampPoint {
                offset_ns: k * step_ns,
                q: pq,
                qdot: pv,
            }
        })
        .collect();
    Ramp {
        kind,
        duration_ns: n * step_ns,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> ([Joints; 2], [Joints; 2]) {
        (
            [
                [0.1, -0.2, 0.3, 0.4, -0.5, 0.6],
                [1.0, 0.5, -0.5, 0.0, 0.2, -1.0],
            ],
            [
                [4e-3, -2e-3, 1e-3, 9e-3, 0.0, -5e-3],
                [-1e-3, 3e-3, 0.0, 2e-3, -7e-3, 1e-3],
            ],
        )
    }

    #[test]
    fn ramps_join_the_leg_exactly_and_rest_at_zero_rate() {
        let (q, v) = state();
        let acc = [[1.0; 6]; 2];
        let i = plan(RampKind::In, &q, &v, &acc, MIN_RAMP_S).unwrap();
        assert_eq!(i.join(), (q, v));
        assert_eq!(i.points[0].qdot, [[0.0; 6]; 2]);
        assert_eq!(i.duration_s(), 1.0);
        assert_eq!(i.points.len(), 6);
        let o = plan(RampKind::Out, &q, &v, &acc, 2.5).unwrap();
        assert_eq!(o.join(), (q, v));
        assert_eq!(o.points.last().unwrap().qdot, [[0.0; 6]; 2]);
        assert!((o.duration_s() - 2.6).abs() < 1e-12, "{}", o.duration_s());
        // The rest points lie v₁T/2 from the join, independently computed.
        for r in 0..2 {
            for j in 0..6 {
                let back = q[r][j] - v[r][j] * 0.5;
                assert!((i.rest()[r][j] - back).abs() < 1e-15);
                let ahead = q[r][j] + v[r][j] * 1.3;
                assert!((o.rest()[r][j] - ahead).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn fast_joins_get_longer_ramps_within_the_limit() {
        let (q, mut v) = state();
        v[0][3] = 2.0; // R axis at 2 rad/s
        let acc = [[1.0; 6]; 2];
        let r = plan(RampKind::In, &q, &v, &acc, 0.0).unwrap();
        assert!(r.duration_s() >= 3.0, "{}", r.duration_s());
        // One step when asked for the shortest.
        let (q0, v0) = state();
        assert_eq!(
            plan(RampKind::In, &q0, &v0, &acc, 0.0)
                .unwrap()
                .points
                .len(),
            2
        );
        let peak = r.hermite_peak_accel();
        assert!(peak[0][3] <= 1.0 && peak[0][3] > 0.5, "{peak:?}");
        v[0][3] = 100.0;
        assert!(matches!(
            plan(RampKind::Out, &q, &v, &acc, 0.0),
            Err(RampError::TooFast {
                robot: 1,
                joint: 3,
                ..
            })
        ));
        v[0][3] = f64::NAN;
        assert!(matches!(
            plan(RampKind::Out, &q, &v, &acc, 0.0),
            Err(RampError::Input { what: "rate", .. })
        ));
    }
}
