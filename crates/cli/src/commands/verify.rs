//! `raffaello-map verify PLAN.mcap`: re-check every sample of both robots, and the motion
//! between samples interpolated at the controller rate (cubic Hermite on q, q̇), against joint
//! limits, speed limits, reach, floor/ceiling/walls, robot–robot and lamp constraints
//! ([`mapper::constraints::check_state`], parry distances, no screening), plus the
//! consistency of each step: the joint change between two samples must match the trapezoid of
//! their rates within [`STEP_TOLERANCE_RAD`]. That catches a joint that jumps (a full turn of
//! the R or T axis, a branch flip) where the rates say it should not move, which the Hermite
//! interpolation alone would fly as a slow full turn within the speed limit.

use crate::cli::VerifyArgs;
use crate::config::load_facility;
use crate::Outcome;
use anyhow::Context;
use mapper::constraints::{hermite_state as hermite, CollisionModel, Constraints, Violation};
use mapper::facility::Facility;
use mapper::plan::{self, Plan};
use rayon::prelude::*;
use serde::Serialize;

/// One violated constraint at one time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct ViolationRow {
    /// Leg id in the plan.
    pub(crate) leg: usize,
    /// Plan time, s.
    pub(crate) t: f64,
    /// True when the state is interpolated between two plan samples.
    pub(crate) between_samples: bool,
    /// Constraint label (eq. 2.24 numbering) and index within its family.
    pub(crate) constraint: String,
    /// Constraint value (> 0 violated), rad, rad/s or m.
    pub(crate) value: f64,
}

/// Result of checking a plan.
#[derive(Clone, Debug, Default)]
pub(crate) struct VerifyReport {
    /// Every violation in time order.
    pub(crate) violations: Vec<ViolationRow>,
    /// States checked (samples + interpolated).
    pub(crate) states: usize,
    /// Of the interpolated states, those covered by [`Constraints::certify_interval`] (their
    /// whole interval proved in continuous time) rather than evaluated one by one.
    pub(crate) proved_states: usize,
}

/// Largest accepted `|Δq − h (q̇ₖ + q̇ₖ₊₁)/2|` between consecutive samples, rad. A consistent
/// plan is far below it: the trapezoid error of a smooth joint path, plus the first-order rate
/// estimates at leg ends (about 1e-3 rad/s over 1.5 s), is below 1e-3 rad on the embedded
/// mission; a wrap is 2π.
pub(crate) const STEP_TOLERANCE_RAD: f64 = 0.02;

/// The `joint step` rows of the interval from sample `a` to `b` (`h` seconds).
fn step_rows(
    leg: usize,
    t: f64,
    h: f64,
    a: &mapper::plan::ReadSample,
    b: &mapper::plan::ReadSample,
) -> Vec<ViolationRow> {
    let mut out = Vec::new();
    for r in 0..2 {
        for j in 0..6 {
            let residual = (b.q[r][j] - a.q[r][j]) - 0.5 * h * (a.qdot[r][j] + b.qdot[r][j]);
            if residual.is_nan() || residual.abs() > STEP_TOLERANCE_RAD {
                out.push(ViolationRow {
                    leg,
                    t,
                    between_samples: true,
                    constraint: format!("joint step GP12_{} #{j}", r + 1),
                    value: residual.abs() - STEP_TOLERANCE_RAD,
                });
            }
        }
    }
    out
}

fn rows(
    leg: usize,
    t: f64,
    between: bool,
    v: &[Violation],
) -> impl Iterator<Item = ViolationRow> + '_ {
    v.iter().map(move |v| ViolationRow {
        leg,
        t,
        between_samples: between,
        constraint: format!("{} #{}", v.family.label(), v.index),
        value: v.value,
    })
}

/// Check every leg of `plan` in `facility` at `rate` Hz. Deterministic for any thread count
/// (work is split by sample interval, results collected in order).
pub(crate) fn verify_plan(
    plan: &Plan,
    facility: &Facility,
    rate: f64,
) -> anyhow::Result<VerifyReport> {
    let dt = 1.0 / rate;
    let mut report = VerifyReport::default();
    for leg in &plan.legs {
        let h = leg.record.hemisphere;
        let robots = [facility.robot(0, h), facility.robot(1, h)];
        let c = Constraints::new(facility, &robots, CollisionModel::default())
            .with_context(|| format!("leg {}: constraint set-up", leg.record.id))?;
        let id = leg.record.id;
        let s = &leg.samples;
        let per: Vec<anyhow::Result<(Vec<ViolationRow>, usize, usize)>> = (0..s.len())
            .into_par_iter()
            .map(|k| {
                let mut out = Vec::new();
                let mut found = Vec::new();
                let a = &s[k];
                c.check(
                    &robots,
                    [&a.q[0], &a.q[1]],
                    [&a.qdot[0], &a.qdot[1]],
                    &mut out,
                )?;
                found.extend(rows(id, a.t(), false, &out));
                let mut n = 1;
                let mut proved = 0;
                if let Some(b) = s.get(k + 1) {
                    let (t0, t1) = (a.t(), b.t());
                    let span = t1 - t0;
                    found.extend(step_rows(id, t0, span, a, b));
                    let certified = c.certify_interval(
                        &robots,
                        [(&a.q[0], &a.qdot[0]), (&a.q[1], &a.qdot[1])],
                        [(&b.q[0], &b.qdot[0]), (&b.q[1], &b.qdot[1])],
                        span,
                    )?;
                    let mut j = 1;
                    while t0 + j as f64 * dt < t1 - 1e-9 {
                        if certified {
                            // Proved for every instant of the interval: the controller-rate
                            // states are covered without evaluating them.
                            j += 1;
                            n += 1;
                            proved += 1;
                            continue;
                        }
                        let frac = j as f64 * dt / span;
                        let (q1, qd1) =
                            hermite(&a.q[0], &a.qdot[0], &b.q[0], &b.qdot[0], span, frac);
                        let (q2, qd2) =
                            hermite(&a.q[1], &a.qdot[1], &b.q[1], &b.qdot[1], span, frac);
                        c.check_between(&robots, [&q1, &q2], [&qd1, &qd2], &mut out)?;
                        found.extend(rows(id, t0 + j as f64 * dt, true, &out));
                        j += 1;
                        n += 1;
                    }
                }
                Ok((found, n, proved))
            })
            .collect();
        for r in per {
            let (v, n, proved) = r?;
            report.proved_states += proved;
            report.violations.extend(v);
            report.states += n;
        }
    }
    Ok(report)
}

/// Run the command.
pub(crate) fn run(args: &VerifyArgs) -> anyhow::Result<Outcome> {
    let bytes = std::fs::read(&args.plan)
        .with_context(|| format!("cannot read {}", args.plan.display()))?;
    let plan = match plan::read(&bytes) {
        Ok(p) => p,
        Err(e) => {
            return Ok(Outcome::Failure(format!(
                "{}: FAILED: damaged or not a plan: {e}",
                args.plan.display()
            )))
        }
    };
    let facility = match &args.facility {
        Some(p) => load_facility(Some(p), &mut Vec::new())?,
        None => Facility::from_toml_str(
            &plan.facility_toml,
            &format!("{} (facility metadata)", args.plan.display()),
        )?,
    };
    let report = verify_plan(&plan, &facility, args.controller_rate)?;
    if !args.quiet {
        for v in &report.violations {
            if args.json {
                crate::outln!("{}", serde_json::to_string(v)?)?;
            } else {
                crate::outln!(
                    "leg {:>3}  t = {:>10.3} s{}  {:<32} value = {:.6}",
                    v.leg,
                    v.t,
                    if v.between_samples {
                        " (between samples)"
                    } else {
                        ""
                    },
                    v.constraint,
                    v.value
                )?;
            }
        }
    }
    let summary = format!(
        "{}: {} legs, {} samples, {} states checked at {} Hz ({} of them inside intervals \
         proved in continuous time): {} violations",
        args.plan.display(),
        plan.legs.len(),
        plan.legs.iter().map(|l| l.samples.len()).sum::<usize>(),
        report.states,
        args.controller_rate,
        report.proved_states,
        report.violations.len()
    );
    if report.violations.is_empty() {
        if !args.json {
            crate::outln!("{summary}: OK")?;
        }
        Ok(Outcome::Success)
    } else {
        Ok(Outcome::Failure(format!("{summary}: FAILED")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_matches_a_cubic_exactly() {
        // q(t) = 1 + 2t − t² + 0.5 t³ on [0.5, 2.0]
        let f = |t: f64| 1.0 + 2.0 * t - t * t + 0.5 * t * t * t;
        let df = |t: f64| 2.0 - 2.0 * t + 1.5 * t * t;
        let (t0, t1) = (0.5, 2.0);
        let j = |v: f64| [v; 6];
        for s in [0.0, 0.1, 0.37, 0.5, 0.9, 1.0] {
            let (q, qd) = hermite(&j(f(t0)), &j(df(t0)), &j(f(t1)), &j(df(t1)), t1 - t0, s);
            let t = t0 + s * (t1 - t0);
            assert!((q[3] - f(t)).abs() < 1e-12);
            assert!((qd[3] - df(t)).abs() < 1e-12);
        }
    }
}
