//! `raffaello-map inspect PLAN.mcap`: legs, durations, sample counts, solution x, statuses,
//! scales and the inputs recorded in a plan; the transfers between legs (legs joined,
//! hemispheres, routes, hold, duration, gap and whether it grew, goals); with `--json` also
//! every goal message in log order (topic, start, leg or gap, points, joint names).

use crate::cli::InspectArgs;
use crate::Outcome;
use anyhow::Context;
use raffaello_mapper::envelope::Binding;
use raffaello_mapper::optimise::legs::LegStatus;
use raffaello_mapper::plan;
use std::collections::{BTreeMap, BTreeSet};

/// Run the command.
pub(crate) fn run(args: &InspectArgs) -> anyhow::Result<Outcome> {
    let input = crate::files::read_input(&args.plan, "PLAN.mcap")?;
    let p = plan::read(&input.bytes)
        .with_context(|| format!("cannot inspect {}", args.plan.display()))?;
    if args.json {
        let legs: Vec<_> = p
            .legs
            .iter()
            .map(|l| serde_json::json!({"record": l.record, "validation": l.validation}))
            .collect();
        let transfers: Vec<_> = gaps(&p)
            .iter()
            .map(|g| {
                let r = g.record;
                serde_json::json!({
                    "gap": r.gap,
                    "legs": r.legs,
                    "hemispheres": r.hemispheres,
                    "routes": r.routes,
                    "hold_s": r.hold_s,
                    "duration_s": r.duration_s,
                    "gap_s": r.gap_s,
                    "gap_requested_s": r.gap_requested_s,
                    "grew": r.gap_requested_s.is_some(),
                    "goals": g.goals,
                })
            })
            .collect();
        let v = serde_json::json!({
            "run": p.record,
            "library": p.library,
            "chunks": p.chunks,
            "messages": p.messages,
            "legs": legs,
            "transfers": transfers,
            "goals": goal_list(&p),
            "facility_sha256": plan::sha256_hex(p.facility_toml.as_bytes()),
        });
        crate::outln!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(Outcome::Success);
    }
    crate::outln!("plan {}", args.plan.display())?;
    crate::outln!("  written by   {}", p.library)?;
    let r = &p.record;
    crate::outln!("  tool         {}", r.tool)?;
    crate::outln!(
        "  mission      {} ({} samples from {})",
        r.mission.name,
        r.mission.samples,
        r.mission.epoch0
    )?;
    for i in &r.inputs {
        crate::outln!("  input        {} {} sha256 {}", i.role, i.name, i.sha256)?;
    }
    crate::outln!("  length scale {}", r.preprocess.length_scale)?;
    crate::outln!("  time scale   {:?}", r.preprocess.time_scale)?;
    if let Some(l) = &r.lamp {
        crate::outln!(
            "  lamp         ({:.3}, {:.3}, {:.3}) m, azimuth {:.2} deg, elevation {:.2} deg, chosen \
             by {}: {} of {} mission samples hostable ({} with the facility file's lamp)",
            l.position_m[0],
            l.position_m[1],
            l.position_m[2],
            l.azimuth_deg,
            l.elevation_deg,
            l.chosen_by,
            l.hostable,
            l.mission_samples,
            l.baseline_hostable
        )?;
    }
    match r.leg_gap_requested_s {
        Some(asked) => crate::outln!(
            "  leg gap      {} s (asked {asked} s, grown for the ramps)",
            r.leg_gap_s
        )?,
        None => crate::outln!("  leg gap      {} s", r.leg_gap_s)?,
    }
    crate::outln!(
        "  goals        for {}, {}",
        r.goals.controller.name(),
        match r.goals.shape {
            raffaello_mapper::plan::GoalShape::PerRobot => "one per robot and leg",
            raffaello_mapper::plan::GoalShape::Combined => "one 12-joint goal per leg",
        }
    )?;
    crate::outln!(
        "  certified    at {} Hz between samples",
        r.solve.certify.rate_hz
    )?;
    // Pieces no placement hosts: one line, by binding family (the envelope lists the ranges).
    let not_hostable: Vec<_> = r
        .skipped
        .iter()
        .filter_map(|sk| match sk.status {
            LegStatus::NotHostable(b) => Some((b, sk)),
            _ => None,
        })
        .collect();
    if !not_hostable.is_empty() {
        let mut families: BTreeMap<Binding, usize> = BTreeMap::new();
        let mut samples = BTreeSet::new();
        for (b, sk) in &not_hostable {
            *families.entry(*b).or_default() += 1;
            samples.extend(sk.mission_range[0]..=sk.mission_range[1]);
        }
        let mut families: Vec<(Binding, usize)> = families.into_iter().collect();
        families.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        crate::outln!(
            "  not hostable {} pieces left out unsolved, spanning {} mission samples (pieces by \
             binding family: {}); `raffaello-map envelope` lists the time ranges",
            not_hostable.len(),
            samples.len(),
            crate::hosting::bindings_str(&families)
        )?;
    }
    for sk in r
        .skipped
        .iter()
        .filter(|sk| !matches!(sk.status, LegStatus::NotHostable(_)))
    {
        crate::outln!(
            "  left out     piece {} (mission samples {}-{}): {}",
            sk.label,
            sk.mission_range[0],
            sk.mission_range[1],
            sk.reason
        )?;
    }
    crate::outln!(
        "  facility     {} bytes of TOML, sha256 {}",
        p.facility_toml.len(),
        plan::sha256_hex(p.facility_toml.as_bytes())
    )?;
    crate::outln!("  chunks       {}", p.chunks)?;
    for (t, n) in &p.messages {
        crate::outln!("  topic {t:<28} {n} messages")?;
    }
    crate::outln!(
        "{:>4} {:>8} {:>5} {:>8} {:>11} {:>11} {:>9} {:>10} {:>7} {:>10} {:>10} {:>16} {:>5}",
        "leg",
        "piece",
        "hemi",
        "samples",
        "start [s]",
        "end [s]",
        "x1 [rad]",
        "x2 [rad/s]",
        "x3",
        "cost",
        "max g",
        "status",
        "iter"
    )?;
    for l in &p.legs {
        let r = &l.record.summary;
        crate::outln!(
            "{:>4} {:>8} {:>5} {:>8} {:>11.3} {:>11.3} {:>9.4} {:>10.3e} {:>7.4} {:>10.4} {:>10.3e} {:>16} {:>5}",
            r.id,
            r.label,
            format!("{:?}", r.hemisphere),
            l.record.samples,
            l.record.time_range[0],
            l.record.time_range[1],
            r.x[0],
            r.x[1],
            r.x[2],
            r.cost,
            r.max_constraint,
            crate::run::status_str(&r.status),
            r.iterations
        )?;
    }
    let gaps = gaps(&p);
    if !gaps.is_empty() {
        crate::outln!(
            "{:>4} {:>11} {:>13} {:>26} {:>9} {:>13} {:>9} {:>5} {:>6}",
            "gap",
            "legs",
            "hemispheres",
            "routes",
            "hold [s]",
            "duration [s]",
            "gap [s]",
            "grew",
            "goals"
        )?;
    }
    for g in &gaps {
        let r = g.record;
        let routes: Vec<String> = r.routes.iter().map(route_str).collect();
        crate::outln!(
            "{:>4} {:>11} {:>13} {:>26} {:>9.1} {:>13.3} {:>9.3} {:>5} {:>6}",
            r.gap,
            format!("{} -> {}", r.legs[0], r.legs[1]),
            format!("{} -> {}", hemi(r.hemispheres[0]), hemi(r.hemispheres[1])),
            routes.join("+"),
            r.hold_s,
            r.duration_s,
            r.gap_s,
            match r.gap_requested_s {
                Some(_) => "yes",
                None => "no",
            },
            g.goals
        )?;
    }
    Ok(Outcome::Success)
}

/// One gap between legs: its run-record entry and the transfer goals the plan holds for it
/// (per robot, or combined).
struct Gap<'a> {
    record: &'a plan::TransferRecord,
    goals: usize,
}

/// The gaps of `p` in order, each with the number of its transfer goals: those logged from
/// the end of the leg's goal (its ramp-out's rest) to the start of the next leg's goal.
fn gaps(p: &plan::Plan) -> Vec<Gap<'_>> {
    let per = p.record.goals.goals_per_leg();
    let span = |l: &plan::ReadLeg| {
        l.goals.first().map(|g| {
            let last = g
                .trajectory
                .points
                .last()
                .map_or(0, |x| x.time_from_start.nanos());
            (g.start_ns, g.start_ns + last)
        })
    };
    p.record
        .transfers
        .iter()
        .map(|record| {
            let k = record.gap;
            let bounds = (
                p.legs.get(k).and_then(span),
                p.legs.get(k + 1).and_then(span),
            );
            let goals = match bounds {
                (Some((_, end)), Some((start, _))) => {
                    p.transfers
                        .iter()
                        .filter(|g| g.start_ns >= end && g.start_ns < start)
                        .count()
                        / per
                }
                _ => 0,
            };
            Gap { record, goals }
        })
        .collect()
}

/// Every goal message of `p` (legs' and transfers'), in log order: topic, start (plan time,
/// ns), leg id or gap index, points, joint names.
fn goal_list(p: &plan::Plan) -> Vec<serde_json::Value> {
    let mut out: Vec<(u64, usize, serde_json::Value)> = Vec::new();
    let one = |g: &plan::ReadGoal, what: (&str, usize)| {
        serde_json::json!({
            "topic": g.topic,
            "start_ns": g.start_ns,
            what.0: what.1,
            "points": g.trajectory.points.len(),
            "joint_names": g.trajectory.joint_names,
        })
    };
    for l in &p.legs {
        for g in &l.goals {
            out.push((g.start_ns, out.len(), one(g, ("leg", l.record.summary.id))));
        }
    }
    for g in &p.transfers {
        // The gap whose legs' goals frame it: the last leg whose goal starts before it.
        let gap = p
            .legs
            .iter()
            .rposition(|l| l.goals.first().is_some_and(|x| x.start_ns <= g.start_ns))
            .unwrap_or(0);
        out.push((g.start_ns, out.len(), one(g, ("gap", gap))));
    }
    // Stable by start time: at equal starts the order of the stream (GP12_1 before GP12_2).
    out.sort_by_key(|(t, i, _)| (*t, *i));
    out.into_iter().map(|(_, _, v)| v).collect()
}

/// `N` or `S`.
fn hemi(h: raffaello_mapper::leg::Hemisphere) -> &'static str {
    match h {
        raffaello_mapper::leg::Hemisphere::North => "N",
        raffaello_mapper::leg::Hemisphere::South => "S",
    }
}

/// A route as the run record names it.
fn route_str(r: &raffaello_mapper::session::Route) -> String {
    use raffaello_mapper::session::Route;
    match r {
        Route::Straight => "straight".into(),
        Route::OneAtATime => "one_at_a_time".into(),
        Route::ViaPark => "via_park".into(),
        Route::Retracted => "retracted".into(),
        Route::Searched { iterations } => format!("searched({iterations})"),
        Route::Stay => "stay".into(),
    }
}
