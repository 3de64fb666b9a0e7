//! `raffaello-map verify PLAN.mcap`: re-check every sample of both robots, and the motion
//! between samples interpolated at the controller rate (cubic Hermite on q, q̇), against joint
//! limits, speed limits, reach, floor/ceiling/walls, robot–robot and lamp constraints
//! ([`mapper::constraints::check_state`], parry distances, no screening), plus the
//! consistency of each step: the joint change between two samples must match the trapezoid of
//! their rates within [`STEP_TOLERANCE_RAD`]. That catches a joint that jumps (a full turn of
//! the R or T axis, a branch flip) where the rates say it should not move, which the Hermite
//! interpolation alone would fly as a slow full turn within the speed limit.
//!
//! The controller-rate instants are not all evaluated: [`Constraints::unproved_instants`]
//! proves most of each interval in continuous time (bounds of every row over a piece of the
//! Hermite motion, pieces bisected where the whole interval is not proved), and only the
//! instants it leaves are checked one by one, with the same interpolation and closed-form
//! check as sampling every instant — so the violations reported are exactly those of
//! sampling every instant (on the embedded plan 29 of 1,077,494 instants are left).

use crate::cli::VerifyArgs;
use crate::config::load_facility;
use crate::Outcome;
use anyhow::Context;
use gp12_kin::Gp12;
use mapper::constraints::{hermite_state as hermite, CollisionModel, Constraints, Violation};
use mapper::facility::Facility;
use mapper::plan::{self, Plan, ReadSample};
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
    /// Of the interpolated states, those covered by [`Constraints::unproved_instants`] (inside
    /// a piece of their interval proved in continuous time) rather than evaluated one by one.
    pub(crate) proved_states: usize,
}

/// Largest accepted `|Δq − h (q̇ₖ + q̇ₖ₊₁)/2|` between consecutive samples, rad. A consistent
/// plan is far below it: the trapezoid error of a smooth joint path, plus the first-order rate
/// estimates at leg ends (about 1e-3 rad/s over 1.5 s), is below 1e-3 rad on the embedded
/// mission; a wrap is 2π.
pub(crate) const STEP_TOLERANCE_RAD: f64 = 0.02;

/// The `joint step` rows of the interval from sample `a` to `b` (`h` seconds).
fn step_rows(leg: usize, t: f64, h: f64, a: &ReadSample, b: &ReadSample) -> Vec<ViolationRow> {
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
/// (work is split by sample interval over all legs, results collected in order).
///
/// Each interval's controller-rate instants are first offered to
/// [`Constraints::unproved_instants`] (the continuous-time proof on the interval, then on
/// halves of the pieces it cannot prove); only the instants it leaves are evaluated, with the
/// same interpolation and check as when every instant is sampled, so the violations are
/// exactly those of sampling every instant.
pub(crate) fn verify_plan(
    plan: &Plan,
    facility: &Facility,
    rate: f64,
) -> anyhow::Result<VerifyReport> {
    let dt = 1.0 / rate;
    let mut setups = Vec::with_capacity(plan.legs.len());
    for leg in &plan.legs {
        let h = leg.record.hemisphere;
        let robots = [facility.robot(0, h), facility.robot(1, h)];
        let c = Constraints::new(facility, &robots, CollisionModel::default())
            .with_context(|| format!("leg {}: constraint set-up", leg.record.id))?;
        setups.push((robots, c));
    }
    let work: Vec<(usize, usize)> = plan
        .legs
        .iter()
        .enumerate()
        .flat_map(|(i, leg)| (0..leg.samples.len()).map(move |k| (i, k)))
        .collect();
    let per: Vec<anyhow::Result<(Vec<ViolationRow>, usize, usize)>> = work
        .into_par_iter()
        .map(|(i, k)| {
            let (robots, c) = &setups[i];
            check_sample(
                robots,
                c,
                plan.legs[i].record.id,
                &plan.legs[i].samples,
                k,
                dt,
            )
        })
        .collect();
    let mut report = VerifyReport::default();
    for r in per {
        let (v, n, proved) = r?;
        report.proved_states += proved;
        report.violations.extend(v);
        report.states += n;
    }
    Ok(report)
}

/// Sample `k` of a leg and the interval after it: (violations, states, proved states).
fn check_sample(
    robots: &[Gp12; 2],
    c: &Constraints,
    id: usize,
    s: &[ReadSample],
    k: usize,
    dt: f64,
) -> anyhow::Result<(Vec<ViolationRow>, usize, usize)> {
    let mut out = Vec::new();
    let mut found = Vec::new();
    let a = &s[k];
    c.check(
        robots,
        [&a.q[0], &a.q[1]],
        [&a.qdot[0], &a.qdot[1]],
        &mut out,
    )?;
    found.extend(rows(id, a.t(), false, &out));
    let Some(b) = s.get(k + 1) else {
        return Ok((found, 1, 0));
    };
    let (t0, t1) = (a.t(), b.t());
    let span = t1 - t0;
    found.extend(step_rows(id, t0, span, a, b));
    // The controller-rate instants strictly inside the interval, as fractions of it.
    let mut fracs = Vec::new();
    let mut j = 1;
    while t0 + j as f64 * dt < t1 - 1e-9 {
        fracs.push(j as f64 * dt / span);
        j += 1;
    }
    let mut todo = Vec::new();
    c.unproved_instants(
        robots,
        [(&a.q[0], &a.qdot[0]), (&a.q[1], &a.qdot[1])],
        [(&b.q[0], &b.qdot[0]), (&b.q[1], &b.qdot[1])],
        span,
        &fracs,
        &mut todo,
    );
    let mut sampled = 0;
    for i in todo.into_iter().flatten() {
        // Instant j = i + 1: the proof covers every other instant of the interval.
        let frac = fracs[i];
        let (q1, qd1) = hermite(&a.q[0], &a.qdot[0], &b.q[0], &b.qdot[0], span, frac);
        let (q2, qd2) = hermite(&a.q[1], &a.qdot[1], &b.q[1], &b.qdot[1], span, frac);
        c.check_between(robots, [&q1, &q2], [&qd1, &qd2], &mut out)?;
        found.extend(rows(id, t0 + (i + 1) as f64 * dt, true, &out));
        sampled += 1;
    }
    Ok((found, 1 + fracs.len(), fracs.len() - sampled))
}

/// Run the command.
pub(crate) fn run(args: &VerifyArgs) -> anyhow::Result<Outcome> {
    let started = std::time::Instant::now();
    let bytes = crate::files::read_input(&args.plan, "PLAN.mcap")?.bytes;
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
    crate::config::check_verify_size(
        &plan,
        &args.plan.display().to_string(),
        args.controller_rate,
    )?;
    tracing::info!("read the plan in {:.3} s", started.elapsed().as_secs_f64());
    let checked = std::time::Instant::now();
    let report = verify_plan(&plan, &facility, args.controller_rate)?;
    tracing::info!(
        "checked {} states in {:.3} s ({} proved in continuous time)",
        report.states,
        checked.elapsed().as_secs_f64(),
        report.proved_states
    );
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
    use mapper::leg::Hemisphere;

    /// The check without the proof: every controller-rate instant sampled.
    fn check_sample_sampling_all(
        robots: &[Gp12; 2],
        c: &Constraints,
        s: &[ReadSample],
        k: usize,
        dt: f64,
    ) -> (Vec<ViolationRow>, usize) {
        let mut out = Vec::new();
        let a = &s[k];
        c.check(
            robots,
            [&a.q[0], &a.q[1]],
            [&a.qdot[0], &a.qdot[1]],
            &mut out,
        )
        .unwrap();
        let mut found: Vec<ViolationRow> = rows(7, a.t(), false, &out).collect();
        let mut n = 1;
        if let Some(b) = s.get(k + 1) {
            let (t0, t1) = (a.t(), b.t());
            let span = t1 - t0;
            found.extend(step_rows(7, t0, span, a, b));
            let mut j = 1;
            while t0 + j as f64 * dt < t1 - 1e-9 {
                let frac = j as f64 * dt / span;
                let (q1, qd1) = hermite(&a.q[0], &a.qdot[0], &b.q[0], &b.qdot[0], span, frac);
                let (q2, qd2) = hermite(&a.q[1], &a.qdot[1], &b.q[1], &b.qdot[1], span, frac);
                c.check_between(robots, [&q1, &q2], [&qd1, &qd2], &mut out)
                    .unwrap();
                found.extend(rows(7, t0 + j as f64 * dt, true, &out));
                j += 1;
                n += 1;
            }
        }
        (found, n)
    }

    #[test]
    fn the_proof_leaves_exactly_the_violations_of_sampling_every_instant() {
        // Synthetic legs: every joint of both robots swings sinusoidally about a configuration
        // that violates nothing, sampled every 1.5 s (as the plan), some legs swinging into
        // the joint limits, the speed limits, each other, the lamp or the room. The rows of
        // `check_sample` (proof, then the instants it leaves) equal those of sampling every
        // instant, row for row and value for value.
        let f = Facility::raffaello();
        let robots = [f.robot(0, Hemisphere::North), f.robot(1, Hemisphere::North)];
        let c = Constraints::new(&f, &robots, CollisionModel::default()).unwrap();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut violated, mut clean, mut proved) = (0, 0, 0);
        let dt = 1.0 / 250.0;
        for leg in 0..12 {
            let mut base = [[0.0; 6]; 2];
            let mut out = Vec::new();
            for _ in 0..10_000 {
                for (r, q) in base.iter_mut().enumerate() {
                    let l = &robots[r].limits;
                    *q = std::array::from_fn(|j| l.lower[j] + rnd() * (l.upper[j] - l.lower[j]));
                }
                c.check_between(&robots, [&base[0], &base[1]], [&[0.0; 6]; 2], &mut out)
                    .unwrap();
                if out.is_empty() {
                    break;
                }
            }
            let amp = [0.02, 0.1, 0.4][leg % 3];
            let w: [[f64; 6]; 2] = std::array::from_fn(|_| std::array::from_fn(|_| 0.1 + rnd()));
            let ph: [[f64; 6]; 2] = std::array::from_fn(|_| std::array::from_fn(|_| 6.0 * rnd()));
            let samples: Vec<ReadSample> = (0..12)
                .map(|k| {
                    let t = 1.5 * k as f64;
                    let q = std::array::from_fn(|r| {
                        std::array::from_fn(|j| base[r][j] + amp * (w[r][j] * t + ph[r][j]).sin())
                    });
                    let qdot = std::array::from_fn(|r| {
                        std::array::from_fn(|j| amp * w[r][j] * (w[r][j] * t + ph[r][j]).cos())
                    });
                    ReadSample {
                        ns: (t * 1e9) as u64,
                        q,
                        qdot,
                    }
                })
                .collect();
            for k in 0..samples.len() {
                let (got, n, p) = check_sample(&robots, &c, 7, &samples, k, dt).unwrap();
                let (want, n_all) = check_sample_sampling_all(&robots, &c, &samples, k, dt);
                assert_eq!(got, want, "leg {leg} sample {k}");
                assert_eq!(n, n_all);
                proved += p;
                if want.iter().any(|v| v.between_samples) {
                    violated += 1;
                } else {
                    clean += 1;
                }
            }
        }
        eprintln!("{violated} intervals violated, {clean} clean, {proved} instants proved");
        assert!(
            violated > 5 && clean > 5 && proved > 0,
            "{violated} {clean} {proved}"
        );
    }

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
