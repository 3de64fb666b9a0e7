//! The library's run as the commands use it: `raffaello_mapper::run::map` with a progress
//! bar on a terminal and the inputs recorded, and the status words of the tables. `map` and
//! `report` both call it, so no command calls another.

use crate::config::MapConfig;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use raffaello_mapper::optimise::legs::{LegProgress, LegStatus};
use raffaello_mapper::run::{self, EnvelopeRun, MapRun};

/// The status as the table and `--json` print it (`converged`, `not_certified`, …).
pub(crate) fn status_str(s: &LegStatus) -> String {
    s.to_string()
}

/// Map the configured mission with the library (envelope, then solve), showing a progress bar
/// on a terminal.
pub(crate) fn map_with_progress(config: &MapConfig, show_progress: bool) -> anyhow::Result<MapRun> {
    let hosted = run::envelope(&config.mission, &config.facility, &config.settings)?;
    solve_with_progress(config, hosted, show_progress)
}

/// The solve of [`map_with_progress`] on the envelope `hosted` of the configured run.
pub(crate) fn solve_with_progress(
    config: &MapConfig,
    hosted: EnvelopeRun,
    show_progress: bool,
) -> anyhow::Result<MapRun> {
    let bar = if show_progress {
        let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{spinner} legs {pos} [{bar:30}] {elapsed} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let progress = |p: LegProgress| {
        if p.final_piece && p.depth == 0 {
            bar.inc(1);
        }
        bar.set_message(format!("leg {}: {}", p.label, status_str(&p.status)));
    };
    let mut run = run::map_hosted(&config.mission, &config.settings, hosted, Some(&progress))?;
    bar.finish_and_clear();
    run.plan.record.inputs = config.inputs.clone();
    Ok(run)
}
