//! `raffaello-map inspect PLAN.mcap`: legs, durations, sample counts, solution x, statuses,
//! scales and the inputs recorded in a plan.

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
        let v = serde_json::json!({
            "run": p.record,
            "library": p.library,
            "chunks": p.chunks,
            "messages": p.messages,
            "legs": legs,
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
    Ok(Outcome::Success)
}
