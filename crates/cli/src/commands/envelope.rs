//! `raffaello-map envelope`: which samples of the mission the facility can host at all
//! ([`raffaello_mapper::run::envelope`]), which constraint families bind where it cannot, and
//! the time ranges it cannot host; with `--scan-scale`, the hostable share against δ_L
//! ([`raffaello_mapper::scale::scan`]). Nothing is solved and nothing is written.

use crate::cli::EnvelopeArgs;
use crate::config::MapConfig;
use crate::hosting::{self, bindings_json, bindings_str, scale_str};
use crate::Outcome;
use raffaello_mapper::envelope::{Envelope, HostRange};
use raffaello_mapper::mission::Mission;
use raffaello_mapper::scale::{self, ScaleChoice, ScaleRow};

/// Unhostable ranges the summary lists; the rest are counted (`--json` lists them all).
const RANGES_SHOWN: usize = 10;

/// Run the command.
pub(crate) fn run(args: &EnvelopeArgs) -> anyhow::Result<Outcome> {
    let mut phases = crate::Phases::start();
    let mut config = MapConfig::from_input(&args.input)?;
    phases.done("read");
    if let Some(list) = &args.scan_scale {
        let lamp = if config.auto_lamp {
            Some(hosting::choose_lamp(&mut config)?.0)
        } else {
            None
        };
        if let (Some(c), false) = (&lamp, args.json || args.quiet) {
            crate::outln!(
                "{}",
                hosting::lamp_line(c, config.write_facility.as_deref())
            )?;
        }
        let scales = match list {
            Some(l) => l.0.clone(),
            None => scale::lab_scales(&config.facility),
        };
        let rows = scale::scan(&config.mission, &config.facility, &config.settings, &scales)?;
        phases.done("scan");
        let lamp = hosting::lamp_json(lamp.as_ref(), config.write_facility.as_deref());
        return print_scan(args, &config, &rows, lamp);
    }
    let hosted = match hosting::resolve(&mut config)? {
        Ok(h) => h,
        Err(message) => return Ok(Outcome::Failure(message)),
    };
    phases.done("envelope");
    let envelope = &hosted.run.envelope;
    let length_scale = config.settings.preprocess.length_scale;
    let written = config.write_facility.as_deref();
    if args.json {
        let mut v = summary_json(
            &config.mission,
            envelope,
            length_scale,
            hosted.search.as_ref(),
        );
        v["lamp"] = hosting::lamp_json(hosted.lamp.as_ref(), written);
        crate::outln!("{}", serde_json::to_string_pretty(&v)?)?;
    } else if !args.quiet {
        if let Some(c) = &hosted.lamp {
            crate::outln!("{}", hosting::lamp_line(c, written))?;
        }
        print_summary(
            &config.mission,
            envelope,
            length_scale,
            hosted.search.as_ref(),
        )?;
    }
    Ok(if envelope.hostable() == 0 {
        Outcome::Failure(hosting::nothing_hostable(
            envelope,
            length_scale,
            hosted.lamp.is_some(),
        ))
    } else {
        Outcome::Success
    })
}

/// The `--json` object of one envelope.
fn summary_json(
    mission: &Mission,
    e: &Envelope,
    length_scale: f64,
    search: Option<&ScaleChoice>,
) -> serde_json::Value {
    let ranges: Vec<serde_json::Value> = e
        .ranges()
        .iter()
        .map(|r| {
            serde_json::json!({
                "samples": r.samples,
                "t_s": r.t_s,
                "hostable": r.hostable,
                "bindings": bindings_json(&r.binding),
            })
        })
        .collect();
    serde_json::json!({
        "mission": mission.name,
        "epoch0": mission.epoch0,
        "mission_samples": e.mission_samples(),
        "hostable": e.hostable(),
        "share": e.share(),
        "length_scale": length_scale,
        "bindings": bindings_json(&e.bindings()),
        "ranges": ranges,
        "length_scale_search": hosting::search_json(search),
    })
}

/// `t` s after the mission epoch, as an epoch in the mission's time system (whole seconds),
/// when the epoch parses.
fn epoch_at(mission: &Mission, t: f64) -> Option<String> {
    mission.start_epoch().map(|e| (e + t.round()).to_string())
}

/// One range of the summary: samples, count, mission time, epochs, bindings.
fn range_line(mission: &Mission, r: &HostRange) -> String {
    let n = r.samples[1] - r.samples[0] + 1;
    let epochs = match (epoch_at(mission, r.t_s[0]), epoch_at(mission, r.t_s[1])) {
        (Some(a), Some(b)) => format!(" ({a} .. {b})"),
        _ => String::new(),
    };
    format!(
        "samples {}-{} ({n}), t = {:.0}-{:.0} s{epochs}: {}",
        r.samples[0],
        r.samples[1],
        r.t_s[0],
        r.t_s[1],
        bindings_str(&r.binding)
    )
}

/// The text summary of one envelope.
fn print_summary(
    mission: &Mission,
    e: &Envelope,
    length_scale: f64,
    search: Option<&ScaleChoice>,
) -> anyhow::Result<()> {
    if let Some(c) = search {
        print_rows(&c.scanned, None)?;
        crate::outln!("{}", hosting::chosen_line(c))?;
    }
    crate::outln!(
        "mission {}: {} samples; length scale {} ({length_scale:.4e})",
        mission.name,
        e.mission_samples(),
        scale_str(length_scale)
    )?;
    crate::outln!(
        "hostable: {} of {} mission samples ({:.1} %)",
        e.hostable(),
        e.mission_samples(),
        100.0 * e.share()
    )?;
    if e.hostable() == e.mission_samples() {
        return Ok(());
    }
    let unhostable = e.mission_samples() - e.hostable();
    crate::outln!(
        "not hostable: {unhostable} samples; binding families (samples): {}",
        bindings_str(&e.bindings())
    )?;
    let mut ranges: Vec<HostRange> = e.ranges().into_iter().filter(|r| !r.hostable).collect();
    // Longest first; ties in mission order.
    ranges.sort_by_key(|r| (std::cmp::Reverse(r.samples[1] - r.samples[0]), r.samples[0]));
    crate::outln!(
        "time ranges not hostable: {}{}",
        ranges.len(),
        if ranges.len() > 1 {
            " (longest first)"
        } else {
            ""
        }
    )?;
    for r in ranges.iter().take(RANGES_SHOWN) {
        crate::outln!("  {}", range_line(mission, r))?;
    }
    if ranges.len() > RANGES_SHOWN {
        let rest = &ranges[RANGES_SHOWN..];
        let samples: usize = rest.iter().map(|r| r.samples[1] - r.samples[0] + 1).sum();
        crate::outln!(
            "  ... {} more ranges ({samples} samples); --json lists every range",
            rest.len()
        )?;
    }
    Ok(())
}

/// The table of scales: δ_L, 1/δ_L, hostable, share, the family binding most samples;
/// `own` marks the facility's scale.
fn print_rows(rows: &[ScaleRow], own: Option<f64>) -> std::io::Result<()> {
    crate::outln!(
        "{:>11} {:>10} {:>9} {:>8}  binding most",
        "delta_L",
        "1/delta_L",
        "hostable",
        "share"
    )?;
    for r in rows {
        let mark = match own {
            Some(s) if (s - r.length_scale).abs() <= 1e-9 * s => "  (facility)",
            _ => "",
        };
        crate::outln!(
            "{:>11.4e} {:>10} {:>9} {:>6.1} %  {}{mark}",
            r.length_scale,
            scale_str(r.length_scale).trim_start_matches("1/"),
            r.hostable,
            100.0 * r.share,
            r.binding.map_or("-", |b| b.label())
        )?;
    }
    Ok(())
}

/// `--scan-scale`: the table (or JSON) of the hostable share against δ_L; exit 1 when no scale
/// hosts any sample.
fn print_scan(
    args: &EnvelopeArgs,
    config: &MapConfig,
    rows: &[ScaleRow],
    lamp: serde_json::Value,
) -> anyhow::Result<Outcome> {
    let own = config.facility.mockup.delta_l;
    let samples = config.mission.samples.len();
    if args.json {
        let v = serde_json::json!({
            "mission": config.mission.name,
            "mission_samples": samples,
            "facility_length_scale": own,
            "scales": rows,
            "lamp": lamp,
        });
        crate::outln!("{}", serde_json::to_string_pretty(&v)?)?;
    } else if !args.quiet {
        crate::outln!(
            "hostable share of mission {} ({samples} samples) against the length scale:",
            config.mission.name
        )?;
        print_rows(rows, Some(own))?;
    }
    Ok(if rows.iter().all(|r| r.hostable == 0) {
        Outcome::Failure(format!(
            "no sample of the mission can be hosted at any of the {} length scales scanned; try \
             --lamp auto (a lamp pose for this mission) or other scales (--scan-scale LIST)",
            rows.len()
        ))
    } else {
        Outcome::Success
    })
}
