//! The hosting envelope as `map` and `envelope` use it: the length scale resolved
//! (`--length-scale auto` searches with [`raffaello_mapper::scale::choose`]), the envelope
//! computed once at it, and the words for a mission no sample of which is hostable.

use crate::config::{AutoScale, MapConfig};
use raffaello_mapper::envelope::{Binding, Envelope};
use raffaello_mapper::lamp::{self, LampChoice, LampSearchSettings};
use raffaello_mapper::plan::LampRecord;
use raffaello_mapper::run::{self, EnvelopeRun, MapRun};
use raffaello_mapper::scale::{self, ScaleChoice, ScaleError, ScaleRow};

/// The envelope of a run, and the searches that chose its lamp and its scale.
#[derive(Debug)]
pub(crate) struct Hosted {
    /// The envelope at the run's length scale.
    pub(crate) run: EnvelopeRun,
    /// `--length-scale auto`: what the search tried and chose.
    pub(crate) search: Option<ScaleChoice>,
    /// `--lamp auto`: the pose chosen and how it and the facility's lamp score.
    pub(crate) lamp: Option<LampChoice>,
    /// `--lamp auto` at a given scale: the search's map of the chosen pose, which is the run's
    /// own (the solver need not run again).
    pub(crate) mapped: Option<MapRun>,
}

/// The envelope of the configured run. With `--lamp auto` the lamp search runs first (at the
/// run's length scale, or the facility's with `--length-scale auto`) and its lamp replaces
/// the facility's in `config.facility` (and is written with `--write-facility`); with
/// `--length-scale auto` the scale search runs next, in that facility, and its scale is set
/// in `config.settings` (the plan then records both); the envelope is the scale search's own
/// at its scale. `Ok(Err(message))` when no candidate scale reaches `--min-coverage` (exit 1).
///
/// # Errors
///
/// A run that cannot start (the library's [`run::RunError`]), a lamp search that cannot
/// (no `[lamp_region]`, a facility invalid at a pose), a facility file that cannot be written.
pub(crate) fn resolve(config: &mut MapConfig) -> anyhow::Result<Result<Hosted, String>> {
    let (lamp, mut mapped) = if config.auto_lamp {
        let (choice, run) = choose_lamp(config)?;
        (Some(choice), Some(run))
    } else {
        (None, None)
    };
    let (run, search) = match config.auto_scale.clone() {
        // The lamp search mapped the chosen pose at this scale: its envelope is the run's.
        None => match &mapped {
            Some(m) => (
                EnvelopeRun {
                    facility: m.facility.clone(),
                    legs: m.legs.clone(),
                    envelope: m.envelope.clone(),
                },
                None,
            ),
            None => (
                run::envelope(&config.mission, &config.facility, &config.settings)?,
                None,
            ),
        },
        // The scale search may choose another scale than the lamp search ran at.
        Some(auto) => {
            mapped = None;
            match choose_scale(config, &auto)? {
                Ok((choice, run)) => (run, Some(choice)),
                Err(message) => return Ok(Err(message)),
            }
        }
    };
    Ok(Ok(Hosted {
        run,
        search,
        lamp,
        mapped,
    }))
}

/// `--lamp auto`: the search, its facility in `config`, the facility file written if asked;
/// with the search's map of the chosen pose at the configured settings.
pub(crate) fn choose_lamp(config: &mut MapConfig) -> anyhow::Result<(LampChoice, MapRun)> {
    let (choice, run) = lamp::search_mapped(
        &config.mission,
        &config.facility,
        &config.settings,
        &LampSearchSettings::default(),
    )?;
    tracing::debug!("--lamp auto: {:?}", choice.evaluations);
    config.facility = choice.facility.clone();
    if let Some(out) = &config.write_facility {
        crate::files::write(out, config.facility.to_toml().as_bytes(), &config.files)?;
    }
    Ok((choice, run))
}

/// `--length-scale auto`: the scale search in the configured facility; its scale set in
/// `config.settings`.
fn choose_scale(
    config: &mut MapConfig,
    auto: &AutoScale,
) -> anyhow::Result<Result<(ScaleChoice, EnvelopeRun), String>> {
    match scale::choose(
        &config.mission,
        &config.facility,
        &config.settings,
        &auto.candidates,
        auto.min_coverage,
    ) {
        Ok((choice, run)) => {
            config.settings.preprocess.length_scale = choice.length_scale;
            tracing::debug!(
                "--length-scale auto chose {} after {} scales",
                choice.length_scale,
                choice.scanned.len()
            );
            Ok(Ok((choice, run)))
        }
        Err(ScaleError::NotReached {
            min_coverage,
            best,
            scanned,
        }) => Ok(Err(not_reached(
            min_coverage,
            &best,
            &scanned,
            matches!(auto.candidates, scale::Candidates::List(_)),
        ))),
        Err(e) => Err(e.into()),
    }
}

/// The plan's record of the lamp `--lamp auto` chose.
pub(crate) fn lamp_record(c: &LampChoice) -> LampRecord {
    let p = &c.chosen.pose;
    LampRecord {
        chosen_by: "--lamp auto".into(),
        position_m: p.position_m,
        azimuth_deg: p.azimuth_deg,
        elevation_deg: p.elevation_deg,
        mission_samples: c.chosen.mission_samples,
        hostable: c.chosen.hostable,
        baseline_hostable: c.baseline.hostable,
    }
}

/// The line that names the lamp `--lamp auto` chose (and the facility file written).
pub(crate) fn lamp_line(c: &LampChoice, written: Option<&std::path::Path>) -> String {
    let p = &c.chosen.pose;
    let (s, b) = (&c.chosen, &c.baseline);
    format!(
        "lamp: position ({:.3}, {:.3}, {:.3}) m, azimuth {:.2} deg, elevation {:.2} deg, chosen \
         by --lamp auto: hostable {} of {} mission samples ({:.1} %; mapped {}), the facility's \
         lamp{} {} ({:.1} %; mapped {}){}",
        p.position_m[0],
        p.position_m[1],
        p.position_m[2],
        p.azimuth_deg,
        p.elevation_deg,
        s.hostable,
        s.mission_samples,
        100.0 * s.hostable_share(),
        s.mapped,
        if c.baseline_in_region {
            ""
        } else {
            " (outside the lamp region)"
        },
        b.hostable,
        100.0 * b.hostable_share(),
        b.mapped,
        written.map_or(String::new(), |f| format!(
            "; facility with this lamp written to {}",
            f.display()
        )),
    )
}

/// The `lamp` of the JSON outputs (`null` without `--lamp auto`).
pub(crate) fn lamp_json(
    c: Option<&LampChoice>,
    written: Option<&std::path::Path>,
) -> serde_json::Value {
    match c {
        None => serde_json::Value::Null,
        Some(c) => serde_json::json!({
            "chosen": c.chosen,
            "baseline": c.baseline,
            "baseline_in_region": c.baseline_in_region,
            "evaluations": c.evaluations,
            "facility_file": written.map(|p| p.display().to_string()),
        }),
    }
}

/// `1/2000` for a whole reciprocal, `1/2288.4` otherwise.
pub(crate) fn scale_str(s: f64) -> String {
    let n = 1.0 / s;
    if (n - n.round()).abs() <= 1e-6 * n {
        format!("1/{}", n.round())
    } else {
        format!("1/{n:.1}")
    }
}

/// `reach 120, joint limit 40` (or `none`).
pub(crate) fn bindings_str(b: &[(Binding, usize)]) -> String {
    if b.is_empty() {
        return "none".into();
    }
    b.iter()
        .map(|(f, n)| format!("{} {n}", f.label()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The `bindings` of the JSON outputs: `[{"family": "reach", "label": "reach", "samples": 12}]`.
pub(crate) fn bindings_json(b: &[(Binding, usize)]) -> serde_json::Value {
    b.iter()
        .map(|(f, n)| serde_json::json!({"family": f, "label": f.label(), "samples": n}))
        .collect()
}

/// The message of a run whose envelope hosts no sample (`map` and `envelope` exit 1 with it):
/// one line, the families that bind with their samples, and what to try (`--lamp auto` unless
/// `lamp_searched`: then the search found no lamp pose in the facility's `[lamp_region]` that
/// hosts a sample). Which way δ_L should move does not follow from the family: out of reach
/// is what a scene far too large and one far too small both give, so the message points at
/// the scan.
pub(crate) fn nothing_hostable(
    envelope: &Envelope,
    length_scale: f64,
    lamp_searched: bool,
) -> String {
    format!(
        "nothing hostable at length scale {}: 0 of {} mission samples can be hosted by any \
         placement{} (binding, with samples: {}); try {}--length-scale auto or another \
         --length-scale (`raffaello-map envelope --scan-scale` shows the hostable share at each)",
        scale_str(length_scale),
        envelope.mission_samples(),
        if lamp_searched {
            " with any lamp pose of the facility's [lamp_region]"
        } else {
            ""
        },
        bindings_str(&envelope.bindings()),
        if lamp_searched {
            "a wider [lamp_region], "
        } else {
            "--lamp auto (a lamp pose for this mission), "
        },
    )
}

/// The message of `--length-scale auto` when no candidate reaches the minimum share.
fn not_reached(min_coverage: f64, best: &ScaleRow, scanned: &[ScaleRow], list: bool) -> String {
    let tried = if scanned.len() <= 8 {
        scanned
            .iter()
            .map(|r| format!("{} {:.1} %", scale_str(r.length_scale), 100.0 * r.share))
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        let (hi, lo) = scanned.iter().fold((0.0f64, 1.0f64), |(hi, lo), r| {
            (hi.max(r.length_scale), lo.min(r.length_scale))
        });
        format!(
            "{} scales from {} to {}",
            scanned.len(),
            scale_str(hi),
            scale_str(lo)
        )
    };
    format!(
        "--length-scale auto: no length scale tried hosts {:.1} % of the mission samples \
         (--min-coverage {min_coverage}); the best, {}, hosts {:.1} % ({} of {}{}); tried: \
         {tried}; lower --min-coverage, or try --lamp auto (a lamp pose for this mission){}",
        100.0 * min_coverage,
        scale_str(best.length_scale),
        100.0 * best.share,
        best.hostable,
        best.mission_samples,
        best.binding
            .map(|b| format!(", most bound by {}", b.label()))
            .unwrap_or_default(),
        if list {
            " or other candidate scales"
        } else {
            ""
        },
    )
}

/// The `length_scale_search` of the JSON outputs (`null` without `--length-scale auto`).
pub(crate) fn search_json(search: Option<&ScaleChoice>) -> serde_json::Value {
    match search {
        None => serde_json::Value::Null,
        Some(c) => serde_json::json!({
            "chosen": c.length_scale,
            "min_coverage": c.min_coverage,
            "scanned": c.scanned,
        }),
    }
}

/// The line that names the scale `--length-scale auto` chose.
pub(crate) fn chosen_line(c: &ScaleChoice) -> String {
    let share = c
        .scanned
        .iter()
        .find(|r| r.length_scale == c.length_scale)
        .map_or(f64::NAN, |r| r.share);
    format!(
        "length scale: {} ({:.4e}), chosen by --length-scale auto: the largest of the {} scales \
         tried whose hostable share ({:.1} %) reaches {:.1} %",
        scale_str(c.length_scale),
        c.length_scale,
        c.scanned.len(),
        100.0 * share,
        100.0 * c.min_coverage
    )
}
