//! Coverage survey: maps missions in the embedded facility and prints, per mission, the
//! samples, what the hosting envelope hosts, what the plan maps (of all samples and of the
//! hostable ones), the pieces solved and left out, the SQP iterations, the run time per
//! mission sample and whether the plan verifies.
//!
//! ```text
//! cargo run --release -p raffaello-mapper --example coverage_survey -- [--threads N] [--pieces] SET...
//! ```
//! A SET is `families` (the 32 generated missions of `mission::generate::families()` at
//! δ_L = 1/2000), `practice` (the two practice missions of `tests/data/missions/` at 1/2000 and
//! 1/669), `embedded` (the embedded mission at 1/2000) or `default` (the embedded mission at
//! the default scale), `seventy` (the 20,161 samples of `mission::generate::seventy_days()` at
//! the default scale, for the run time's growth with the samples). Without a SET, all of them
//! but `seventy`.
//!
//! `--pieces` lists, under each mission, the pieces left out of the plan and why.
//!
//! The time column is the process's user CPU seconds spent mapping the mission (read from
//! `/proc/self/stat` where there is one, wall seconds elsewhere): on a shared machine, wall time
//! measures the neighbours.

use std::collections::BTreeSet;
use std::path::Path;
use std::time::Instant;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::Mission;
use raffaello_mapper::run::{self, MapSettings};
use raffaello_mapper::{plan, verify};

fn practice(name: &str) -> Result<Mission, Box<dyn std::error::Error>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/missions")
        .join(name)
        .join("mission.csv");
    Ok(Mission::from_csv(&p)?)
}

/// User CPU seconds of this process so far, from `/proc/self/stat` (field 14, in clock ticks
/// of 1/100 s, Linux's USER_HZ); `None` where there is no such file.
fn user_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let ticks: f64 = rest.split_whitespace().nth(11)?.parse().ok()?;
    Some(ticks / 100.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut threads = None;
    let mut list_pieces = false;
    let mut sets = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--pieces" {
            list_pieces = true;
        } else if a == "--threads" {
            threads = Some(args.next().ok_or("--threads N")?.parse::<usize>()?);
        } else {
            sets.push(a);
        }
    }
    if sets.is_empty() {
        sets = ["default", "embedded", "practice", "families"]
            .map(String::from)
            .to_vec();
    }
    let mut cases: Vec<(String, Mission, f64)> = Vec::new();
    let default_scale = MapSettings::default().preprocess.length_scale;
    for s in &sets {
        match s.as_str() {
            "default" => cases.push((
                "embedded (default scale)".into(),
                raffaello_mapper::mission::itokawa::mission().clone(),
                default_scale,
            )),
            "embedded" => cases.push((
                "embedded".into(),
                raffaello_mapper::mission::itokawa::mission().clone(),
                1.0 / 2000.0,
            )),
            "practice" => {
                for name in ["practice_inclined", "practice_approach"] {
                    let m = practice(name)?;
                    for scale in [1.0 / 2000.0, 1.0 / 669.0] {
                        cases.push((name.into(), m.clone(), scale));
                    }
                }
            }
            "families" => {
                for spec in raffaello_mapper::mission::generate::families() {
                    cases.push((spec.name(), spec.mission(), 1.0 / 2000.0));
                }
            }
            "seventy" => cases.push((
                "seventy_days (default scale)".into(),
                raffaello_mapper::mission::generate::seventy_days().mission(),
                default_scale,
            )),
            other => return Err(format!("unknown set `{other}`").into()),
        }
    }
    let facility = Facility::raffaello();
    println!(
        "{:<58} {:>6} {:>6} {:>6} {:>7} {:>7} {:>6} {:>6} {:>7} {:>9} verified",
        "mission @ scale",
        "samples",
        "host",
        "mapped",
        "m/host",
        "pieces",
        "left",
        "iters",
        "user s",
        "ms/sample"
    );
    for (name, mission, scale) in &cases {
        let mut settings = MapSettings::default();
        settings.preprocess.length_scale = *scale;
        settings.solve.threads = threads;
        let (t, u) = (Instant::now(), user_seconds());
        let r = run::map(mission, &facility, &settings, None)?;
        let secs = match (u, user_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => t.elapsed().as_secs_f64(),
        };
        let c = r.coverage();
        let hostable: BTreeSet<usize> = r
            .envelope
            .mission
            .iter()
            .enumerate()
            .filter(|(_, m)| m.hostable)
            .map(|(k, _)| k)
            .collect();
        let mut mapped = BTreeSet::new();
        for p in r.pieces.iter().filter(|p| p.in_plan()) {
            mapped.extend(p.outcome.leg.samples.iter().map(|s| s.mission_index));
        }
        let of_hostable = mapped.intersection(&hostable).count();
        let share = if hostable.is_empty() {
            1.0
        } else {
            of_hostable as f64 / hostable.len() as f64
        };
        let iterations: usize = r.pieces.iter().map(|p| p.outcome.iterations).sum();
        let verified = if r.plan.legs.is_empty() {
            "empty".to_string()
        } else {
            let (bytes, _) = plan::encode(&r.plan)?;
            let report = verify::verify_plan(&plan::read(&bytes)?, &r.facility, 250.0)?;
            if report.violations.is_empty() {
                "yes".into()
            } else {
                format!("NO ({})", report.violations.len())
            }
        };
        println!(
            "{:<58} {:>6} {:>6} {:>6} {:>6.1}% {:>7} {:>6} {:>6} {:>7.2} {:>9.3} {verified}",
            format!("{name} @ 1/{:.0}", 1.0 / scale),
            c.mission_samples,
            c.hostable,
            c.mapped,
            100.0 * share,
            r.pieces.len(),
            r.left_out().count(),
            iterations,
            secs,
            1e3 * secs / c.mission_samples as f64
        );
        if list_pieces {
            for p in r.left_out() {
                let o = &p.outcome;
                println!(
                    "    {:<12} mission samples {:>5}-{:<5} {:>5} samples  {}",
                    o.label,
                    o.leg.mission_range.0,
                    o.leg.mission_range.1,
                    o.leg.samples.len(),
                    p.left_out.as_deref().unwrap_or("")
                );
            }
        }
    }
    Ok(())
}
