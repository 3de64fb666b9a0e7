//! `raffaello-map ik`: inverse kinematics of the bare GP12 (datasheet limits, base = identity,
//! EE = J6 frame, no tool), JSON lines in and out.

use super::jsonl;
use crate::cli::{BranchArg, IkArgs};
use crate::Outcome;
use gp12_kin::{ik, ik_all, Branch, Gp12, IkRequest, Joints, Singularity};
use serde_json::{json, Value};
use std::io::{BufRead, Write};

/// Answer one request `{"T":[[4×4]], "previous"?: [6]}`; `track` is the previous answer.
pub(crate) fn answer(
    robot: &Gp12,
    args: &IkArgs,
    track: &mut Option<Joints>,
    v: &Value,
) -> Result<Value, String> {
    let t = jsonl::transform(v, "T", args.tolerance)?;
    let previous = if v.get("previous").is_some() {
        Some(jsonl::numbers::<6>(v, "previous")?)
    } else if args.track {
        *track
    } else {
        None
    };
    let branch = match args.branch {
        BranchArg::BPlusTMinus => Branch::BPlusTMinus,
        BranchArg::BMinus => Branch::BMinus,
    };
    let req = match previous {
        Some(previous) if v.get("previous").is_some() => IkRequest::Nearest { previous },
        previous => IkRequest::Continuous { branch, previous },
    };
    let sol = ik(robot, &t, &req).map_err(|e| format!("ik: {e}"))?;
    let within_limits = (0..6).all(|k| {
        sol.q[k] >= robot.limits.lower[k] - 1e-12 && sol.q[k] <= robot.limits.upper[k] + 1e-12
    });
    let reachable = sol.reach_margin <= 0.0 && sol.q.iter().all(|x| x.is_finite());
    let q = (reachable && within_limits).then_some(sol.q);
    if args.track {
        if let Some(q) = q {
            *track = Some(q);
        }
    }
    let singular = sol.singular.map(|s| match s {
        Singularity::Wrist => "wrist",
        Singularity::Shoulder => "shoulder",
    });
    let mut out = json!({
        "T": jsonl::rows(&t),
        "q": q,
        "reach_margin": sol.reach_margin,
        "singular": singular,
        "within_limits": within_limits,
    });
    if args.all {
        let all = ik_all(robot, &t).map_err(|e| format!("ik: {e}"))?;
        out["solutions"] = json!(all.as_slice());
    }
    Ok(out)
}

/// Run the command on `input` → `output`.
pub(crate) fn run<R: BufRead, W: Write>(
    args: &IkArgs,
    input: R,
    output: W,
) -> anyhow::Result<Outcome> {
    let robot = Gp12::datasheet();
    let mut track = None;
    jsonl::run(input, output, |v| answer(&robot, args, &mut track, v))
}
