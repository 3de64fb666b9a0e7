//! `raffaello-map fk`: forward kinematics of the bare GP12 (datasheet limits, base = identity,
//! EE = J6 frame, no tool), JSON lines in and out.

use super::jsonl;
use crate::cli::FkArgs;
use crate::Outcome;
use gp12_kin::{fk, Gp12};
use serde_json::{json, Value};
use std::io::{BufRead, Write};

/// Answer one request `{"q":[6 rad]}`.
pub(crate) fn answer(robot: &Gp12, v: &Value) -> Result<Value, String> {
    let q = jsonl::numbers::<6>(v, "q")?;
    let out = fk(robot, &q).map_err(|e| format!("fk: {e}"))?;
    let points: Vec<[f64; 3]> = out.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    Ok(json!({ "q": q, "T": jsonl::rows(&out.t_g_ee), "points": points }))
}

/// Run the command on `input` → `output`.
pub(crate) fn run<R: BufRead, W: Write>(
    _args: &FkArgs,
    input: R,
    output: W,
) -> anyhow::Result<Outcome> {
    let robot = Gp12::datasheet();
    jsonl::run(input, output, |v| answer(&robot, v))
}
