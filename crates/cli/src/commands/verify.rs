//! `raffaello-map verify PLAN.mcap`: re-check every sample of both robots, and the motion
//! between samples interpolated at the controller rate (cubic Hermite on q, q̇), with
//! [`raffaello_mapper::verify::verify_plan`]: joint limits, speed limits, reach, floor/ceiling/walls,
//! robot–robot and lamp constraints (parry distances behind a broad phase that only skips
//! pairs that cannot be violated), plus the consistency of each step (the joint change
//! between two samples must match the trapezoid of their rates within
//! [`raffaello_mapper::constraints::STEP_TOLERANCE_RAD`]). Most of each interval is proved in
//! continuous time; only the instants the proof leaves are evaluated, so the violations
//! reported are exactly those of sampling every instant.

use crate::cli::VerifyArgs;
use crate::config::load_facility;
use crate::Outcome;
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan::{self, Plan};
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
    /// Constraint value (> 0 violated), rad, rad/s or m; 1 for a goal its controller refuses.
    pub(crate) value: f64,
}

/// Result of checking a plan.
#[derive(Clone, Debug, Default)]
pub(crate) struct VerifyReport {
    /// Every violation in time order.
    pub(crate) violations: Vec<ViolationRow>,
    /// States checked (samples + interpolated).
    pub(crate) states: usize,
    /// Of the interpolated states, those inside pieces proved in continuous time.
    pub(crate) proved_states: usize,
    /// The transfers' part of the check.
    pub(crate) transfers: TransferSummary,
}

/// The transfers' part of `verify`: gaps checked, their states (also counted in the totals)
/// and their violations (motion and goal issues, also in the totals).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub(crate) struct TransferSummary {
    /// Transfers checked (one per gap between legs).
    pub(crate) count: usize,
    /// States of the transfers checked.
    pub(crate) states: usize,
    /// Violations in the transfers.
    pub(crate) violations: usize,
}

/// Check every leg of `plan` in `facility` at `rate` Hz (deterministic for any thread count).
pub(crate) fn verify_plan(
    plan: &Plan,
    facility: &Facility,
    rate: f64,
) -> anyhow::Result<VerifyReport> {
    let r = raffaello_mapper::verify::verify_plan(plan, facility, rate)?;
    // A goal the controller would refuse is a violation too: constraint "goal TOPIC: what",
    // at the plan time the goal is sent, value 1. A transfer's violation is "transfer: ROW",
    // its leg the leg the transfer leads to.
    let goal_rows = r.goal_issues.iter().map(|g| {
        let t = plan
            .legs
            .iter()
            .find(|l| l.record.summary.id == g.leg)
            .and_then(|l| l.goals.first())
            .map_or(0.0, |x| x.start_ns as f64 * 1e-9);
        ViolationRow {
            leg: g.leg,
            t,
            between_samples: false,
            constraint: format!("goal {}: {}", g.topic, g.what),
            value: 1.0,
        }
    });
    Ok(VerifyReport {
        violations: r
            .violations
            .iter()
            .map(|v| ViolationRow {
                leg: v.leg,
                t: v.violation.t,
                between_samples: v.violation.between_samples,
                constraint: v.violation.check.label(),
                value: v.violation.value,
            })
            .chain(r.transfer_violations.iter().map(|v| ViolationRow {
                leg: v.leg,
                t: v.violation.t,
                between_samples: v.violation.between_samples,
                constraint: format!("transfer: {}", v.violation.check.label()),
                value: v.violation.value,
            }))
            .chain(goal_rows)
            .collect(),
        states: r.states,
        proved_states: r.proved_states,
        transfers: TransferSummary {
            count: r.transfers,
            states: r.transfer_states,
            violations: r.transfer_violations.len() + r.transfer_goal_issues,
        },
    })
}

/// The last line of `verify --json`: the verdict and its counts, also for a clean plan.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct VerifySummary {
    /// The plan file as given.
    pub(crate) plan: String,
    /// Legs in the plan.
    pub(crate) legs: usize,
    /// Plan samples of both robots' legs.
    pub(crate) samples: usize,
    /// States checked (samples + interpolated).
    pub(crate) states: usize,
    /// Of the interpolated states, those inside intervals proved in continuous time.
    pub(crate) proved_states: usize,
    /// Violations found.
    pub(crate) violations: usize,
    /// The transfers' share: `{"count", "states", "violations"}`.
    pub(crate) transfers: TransferSummary,
    /// Controller rate of the interpolation, Hz.
    pub(crate) rate_hz: f64,
    /// No violation.
    pub(crate) ok: bool,
    /// The first violation in time order, or `null`.
    pub(crate) first: Option<ViolationRow>,
}

impl VerifySummary {
    fn new(args: &VerifyArgs, plan: &Plan, report: &VerifyReport) -> Self {
        Self {
            plan: args.plan.display().to_string(),
            legs: plan.legs.len(),
            samples: plan.legs.iter().map(|l| l.samples.len()).sum(),
            states: report.states,
            proved_states: report.proved_states,
            violations: report.violations.len(),
            transfers: report.transfers,
            rate_hz: args.controller_rate,
            ok: report.violations.is_empty(),
            first: report.violations.first().cloned(),
        }
    }

    /// The verdict line of the text output (without `: OK` / `: FAILED`).
    fn line(&self) -> String {
        format!(
            "{}: {} legs, {} samples, {} states checked at {} Hz ({} of them inside intervals \
             proved in continuous time): {} violations; {} transfers, {} states, {} violations",
            self.plan,
            self.legs,
            self.samples,
            self.states,
            self.rate_hz,
            self.proved_states,
            self.violations,
            self.transfers.count,
            self.transfers.states,
            self.transfers.violations
        )
    }
}

fn print_violation(v: &ViolationRow, json: bool) -> anyhow::Result<()> {
    if json {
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
    Ok(())
}

/// Run the command.
pub(crate) fn run(args: &VerifyArgs) -> anyhow::Result<Outcome> {
    let mut phases = crate::Phases::start();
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
    tracing::info!("read the plan in {:.3} s", phases.elapsed_s());
    phases.done("read");
    let report = verify_plan(&plan, &facility, args.controller_rate)?;
    tracing::info!(
        "checked {} states in {:.3} s ({} proved in continuous time)",
        report.states,
        phases.current_s(),
        report.proved_states
    );
    phases.done("verify");
    if !args.quiet {
        for v in &report.violations {
            print_violation(v, args.json)?;
        }
    }
    let summary = VerifySummary::new(args, &plan, &report);
    if args.json {
        crate::outln!("{}", serde_json::to_string(&summary)?)?;
    }
    if summary.ok {
        if !args.json {
            crate::outln!("{}: OK", summary.line())?;
        }
        Ok(Outcome::Success)
    } else {
        Ok(Outcome::Failure(format!("{}: FAILED", summary.line())))
    }
}
