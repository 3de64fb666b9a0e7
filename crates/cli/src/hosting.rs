//! The hosting envelope as `map` and `envelope` use it: the length scale resolved
//! (`--length-scale auto` searches with [`raffaello_mapper::scale::choose`]), the envelope
//! computed once at it, and the words for a mission no sample of which is hostable.

use crate::config::MapConfig;
use raffaello_mapper::envelope::{Binding, Envelope};
use raffaello_mapper::run::{self, EnvelopeRun};
use raffaello_mapper::scale::{self, ScaleChoice, ScaleError, ScaleRow};

/// The envelope of a run, and the search that chose its scale.
#[derive(Debug)]
pub(crate) struct Hosted {
    /// The envelope at the run's length scale.
    pub(crate) run: EnvelopeRun,
    /// `--length-scale auto`: what the search tried and chose.
    pub(crate) search: Option<ScaleChoice>,
}

/// The envelope of the configured run. With `--length-scale auto` the search runs first and
/// its scale is set in `config.settings` (the plan then records it); the envelope is the
/// search's own at that scale. `Ok(Err(message))` when no candidate reaches
/// `--min-coverage` (exit 1).
///
/// # Errors
///
/// A run that cannot start (the library's [`run::RunError`]).
pub(crate) fn resolve(config: &mut MapConfig) -> anyhow::Result<Result<Hosted, String>> {
    let Some(auto) = config.auto_scale.clone() else {
        let run = run::envelope(&config.mission, &config.facility, &config.settings)?;
        return Ok(Ok(Hosted { run, search: None }));
    };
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
            Ok(Ok(Hosted {
                run,
                search: Some(choice),
            }))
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
/// one line, the families that bind with their samples, and what to try. (Which way δ_L
/// should move does not follow from the family: out of reach is what a scene far too large
/// and one far too small both give, so the message points at the scan.)
pub(crate) fn nothing_hostable(envelope: &Envelope, length_scale: f64) -> String {
    format!(
        "nothing hostable at length scale {}: 0 of {} mission samples can be hosted by any \
         placement (binding, with samples: {}); try --lamp auto (a lamp pose for this \
         mission), --length-scale auto or another --length-scale (`raffaello-map envelope \
         --scan-scale` shows the hostable share at each)",
        scale_str(length_scale),
        envelope.mission_samples(),
        bindings_str(&envelope.bindings()),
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
