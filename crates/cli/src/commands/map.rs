//! `raffaello-map [map]`: mission → legs (pre-processing) → per-leg SQP (rayon) → validation →
//! plan (MCAP) → verification of the encoded bytes → atomic write.
//!
//! Pieces whose samples no placement hosts (the envelope's verdict, `LegStatus::NotHostable`)
//! are left out unsolved and reported as one summary line (count, mission samples, binding
//! families); they are not a failure of the run: a plan that maps every hostable piece exits 0,
//! and the coverage says what was mapped. Hostable pieces that stay infeasible after the slicer
//! (thesis sec. 2.3.3), fail certification or stop at a limit are skipped: reported one by one
//! (table, `--json` `skipped`, the run metadata `legs.skipped`) and left out of the plan, and the
//! command exits 1 naming them. A piece whose SQP stalled at a point feasible on every original
//! sample (trust region collapsed before the KKT test was met, typically at a kink of a
//! distance constraint) is kept: the robots can fly it, only its optimality is unproven; the
//! table and the log say so. The plan of these pieces is written only if every one
//! of its samples, and the motion between them at the controller rate, verifies; a plan that
//! fails verification is never written to `--out` (with `--keep-rejected` it is written next to
//! it as `OUT.rejected.mcap` for inspection).

use crate::cli::MapArgs;
use crate::commands::verify::{self, VerifyReport};
use crate::config::MapConfig;
use crate::hosting::{self, Hosted};
use crate::run::{solve_with_progress, status_str};
use crate::Outcome;
use raffaello_mapper::envelope::Binding;
use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::mission::Mission;
use raffaello_mapper::plan;
use raffaello_mapper::run::MapRun;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::io::IsTerminal;
use std::path::PathBuf;

/// One row of the per-leg table.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct LegRow {
    /// Plan leg id.
    pub(crate) id: usize,
    /// Piece label (`3`, `3.0`, …).
    pub(crate) label: String,
    /// Hemisphere.
    pub(crate) hemisphere: Hemisphere,
    /// Samples.
    pub(crate) samples: usize,
    /// Facility duration, s.
    pub(crate) duration_s: f64,
    /// Solution x.
    pub(crate) x: [f64; 3],
    /// Cost.
    pub(crate) cost: f64,
    /// Largest constraint value (≤ 0 feasible).
    pub(crate) max_constraint: f64,
    /// Status.
    pub(crate) status: String,
    /// SQP iterations.
    pub(crate) iterations: usize,
    /// Solve time, s.
    pub(crate) time_s: f64,
    /// Mission sample indices of the piece's first and last samples.
    pub(crate) mission_range: (usize, usize),
    /// Mission times of those samples, s from the mission epoch.
    pub(crate) mission_time_s: [f64; 2],
    /// Whether the piece is in the plan.
    pub(crate) in_plan: bool,
    /// Why it is not (`null` when it is).
    pub(crate) left_out: Option<String>,
}

fn rows(run: &MapRun, mission: &Mission) -> Vec<LegRow> {
    let m = &mission.samples;
    let time = |i: usize| m.get(i).map_or(f64::NAN, |s| s.t);
    run.pieces
        .iter()
        .enumerate()
        .map(|(id, p)| {
            let o = &p.outcome;
            LegRow {
                id,
                label: o.label.clone(),
                hemisphere: o.leg.hemisphere,
                samples: o.leg.samples.len(),
                duration_s: o.leg.samples.last().map(|s| s.t).unwrap_or(0.0),
                x: o.x,
                cost: o.cost,
                max_constraint: o.max_constraint,
                status: status_str(&o.status),
                iterations: o.iterations,
                time_s: o.solve_time.as_secs_f64(),
                mission_range: o.leg.mission_range,
                mission_time_s: [time(o.leg.mission_range.0), time(o.leg.mission_range.1)],
                in_plan: p.in_plan(),
                left_out: p.left_out.clone(),
            }
        })
        .collect()
}

fn print_table(rows: &[LegRow]) -> std::io::Result<()> {
    crate::outln!(
        "{:>4} {:>8} {:>5} {:>8} {:>9} {:>9} {:>10} {:>7} {:>10} {:>16} {:>5} {:>7}",
        "leg",
        "piece",
        "hemi",
        "samples",
        "dur [s]",
        "x1 [rad]",
        "x2 [rad/s]",
        "x3",
        "cost",
        "status",
        "iter",
        "time[s]"
    )?;
    for r in rows {
        crate::outln!(
            "{:>4} {:>8} {:>5} {:>8} {:>9.1} {:>9.4} {:>10.3e} {:>7.4} {:>10.4} {:>16} {:>5} {:>7.3}",
            r.id,
            r.label,
            match r.hemisphere {
                Hemisphere::North => "N",
                Hemisphere::South => "S",
            },
            r.samples,
            r.duration_s,
            r.x[0],
            r.x[1],
            r.x[2],
            r.cost,
            r.status,
            r.iterations,
            r.time_s
        )?;
    }
    Ok(())
}

fn rejected_path(out: &std::path::Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".rejected.mcap");
    PathBuf::from(s)
}

/// Verify encoded plan bytes in the facility they were made for, at `rate` Hz.
pub(crate) fn verify_bytes(
    bytes: &[u8],
    facility: &Facility,
    rate: f64,
) -> anyhow::Result<VerifyReport> {
    let plan = plan::read(bytes)?;
    verify::verify_plan(&plan, facility, rate)
}

/// The piece left out, as the `left out:` lines, `--json` `skipped` and the exit message name
/// it: label, reason, mission sample and time range.
fn left_out_line(r: &LegRow) -> Option<String> {
    let why = r.left_out.as_ref()?;
    Some(format!(
        "{} ({why}; mission samples {}-{}, t = {:.0}-{:.0} s)",
        r.label, r.mission_range.0, r.mission_range.1, r.mission_time_s[0], r.mission_time_s[1]
    ))
}

/// The pieces left out as not hostable, summed up: what the one `left out as not hostable`
/// line and `--json` `not_hostable` say.
#[derive(Debug, Default)]
struct NotHostable {
    /// Pieces left out as not hostable.
    pieces: usize,
    /// Mission samples in them that no placement hosts in any leg (a sample of a hemisphere
    /// overlap hostable in the other leg is not counted).
    mission_samples: usize,
    /// How many of those samples each constraint family binds, most first.
    bindings: Vec<(Binding, usize)>,
}

impl NotHostable {
    fn of(run: &MapRun) -> NotHostable {
        let mut pieces = 0;
        let mut samples = BTreeSet::new();
        for p in run.pieces.iter().filter(|p| p.not_hostable()) {
            pieces += 1;
            samples.extend(p.outcome.leg.samples.iter().map(|s| s.mission_index));
        }
        let mut counts: BTreeMap<Binding, usize> = BTreeMap::new();
        let mut mission_samples = 0;
        for m in samples.iter().filter_map(|&i| run.envelope.mission.get(i)) {
            if !m.hostable {
                mission_samples += 1;
                *counts.entry(m.binding).or_default() += 1;
            }
        }
        let mut bindings: Vec<(Binding, usize)> = counts.into_iter().collect();
        // Most first; ties in the families' fixed order (as `envelope` lists them).
        bindings.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        NotHostable {
            pieces,
            mission_samples,
            bindings,
        }
    }

    /// The one line of the table (`None` when no piece is left out as not hostable).
    fn line(&self) -> Option<String> {
        (self.pieces > 0).then(|| {
            format!(
                "left out as not hostable: {} piece{}, {} mission samples ({}); `raffaello-map \
                 envelope` lists their time ranges",
                self.pieces,
                if self.pieces == 1 { "" } else { "s" },
                self.mission_samples,
                hosting::bindings_str(&self.bindings)
            )
        })
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "pieces": self.pieces,
            "mission_samples": self.mission_samples,
            "bindings": hosting::bindings_json(&self.bindings),
        })
    }
}

/// What a run made of its plan: what `--json`, the table and the exit message report.
struct Summary<'a> {
    args: &'a MapArgs,
    rows: Vec<LegRow>,
    /// Hostable pieces left out (failed), one line each.
    bad_legs: Vec<String>,
    /// Pieces left out as not hostable, summed up.
    not_hostable: NotHostable,
    report: VerifyReport,
    bytes: usize,
    /// Samples in the plan.
    samples: usize,
    /// Mission samples, and those mapped by a written plan (a rejected plan maps nothing).
    coverage: raffaello_mapper::run::Coverage,
    /// The file written, if any.
    written: Option<PathBuf>,
    /// The plan verified and holds every piece but those not hostable.
    ok: bool,
    /// Pieces solved.
    pieces: usize,
    /// The plan has no leg.
    empty: bool,
    /// δ_L of the run (chosen by `--length-scale auto`, or given).
    length_scale: f64,
    /// What `--length-scale auto` tried and chose.
    search: Option<raffaello_mapper::scale::ScaleChoice>,
    /// What `--lamp auto` chose (`null` without it), as `--json` prints it.
    lamp: serde_json::Value,
}

impl Summary<'_> {
    /// The `total:` line.
    fn total(&self, elapsed_s: f64) -> String {
        let c = &self.coverage;
        format!(
            "{} legs in the plan of {} pieces, {} samples (of {} mission samples {} \
             hostable, {:.1} %; mapped {}, {:.1} % of the hostable), {} states \
             verified at {} Hz, {} violations, {} bytes{}, {:.2} s",
            self.rows.iter().filter(|r| r.in_plan).count(),
            self.rows.len(),
            self.samples,
            c.mission_samples,
            c.hostable,
            100.0 * c.hostable as f64 / c.mission_samples.max(1) as f64,
            c.mapped,
            100.0 * c.mapped as f64 / c.hostable.max(1) as f64,
            self.report.states,
            self.args.controller_rate,
            self.report.violations.len(),
            self.bytes,
            match &self.written {
                Some(p) => format!(" written to {}", p.display()),
                None => " (not written)".into(),
            },
            elapsed_s
        )
    }

    /// `--json`, or the table and the total line (not with `--quiet`).
    fn print(&self, elapsed_s: f64) -> anyhow::Result<()> {
        if self.args.json {
            let v = serde_json::json!({
                "legs": self.rows,
                "samples": self.samples,
                "verified_states": self.report.states,
                "violations": self.report.violations.len(),
                "skipped": self.bad_legs,
                "not_hostable": self.not_hostable.json(),
                "coverage": {
                    "mission_samples": self.coverage.mission_samples,
                    "hostable": self.coverage.hostable,
                    "mapped": self.coverage.mapped,
                },
                "length_scale": self.length_scale,
                "length_scale_search": hosting::search_json(self.search.as_ref()),
                "lamp": self.lamp,
                "plan": self.written.as_ref().map(|p| p.display().to_string()),
                "bytes": self.bytes,
                "ok": self.ok,
            });
            crate::outln!("{}", serde_json::to_string_pretty(&v)?)?;
        } else if !self.args.quiet {
            print_table(&self.rows)?;
            if let Some(line) = self.not_hostable.line() {
                crate::outln!("{line}")?;
            }
            for b in &self.bad_legs {
                crate::outln!("left out: piece {b}")?;
            }
            crate::outln!("total: {}", self.total(elapsed_s))?;
        }
        Ok(())
    }

    /// The exit message of a run that is not `ok`.
    fn failure(&self) -> String {
        let mut why = Vec::new();
        if !self.bad_legs.is_empty() {
            let hostable_pieces = self.pieces - self.not_hostable.pieces;
            why.push(format!(
                "{} of {} hostable leg pieces left out of the plan: {}",
                self.bad_legs.len(),
                hostable_pieces,
                self.bad_legs.join(", ")
            ));
        }
        if self.empty {
            why.push("no leg piece is feasible".into());
        }
        if let Some(v) = self.report.violations.first() {
            // Every accepted piece passed the same check in the solver: this is a bug.
            why.push(format!(
                "BUG: the plan of certified pieces fails its final verification: {} \
                 violations (first: leg {} t = {:.3} s {} = {:.4}); please report it",
                self.report.violations.len(),
                v.leg,
                v.t,
                v.constraint,
                v.value
            ));
        }
        let head = match &self.written {
            Some(p) => format!("plan written to {} without the skipped pieces", p.display()),
            None => format!("plan rejected, {} not written", self.args.out.display()),
        };
        format!("{head}: {}", why.join("; "))
    }
}

/// Check, before solving, everything that could fail at the end: the outputs are no input,
/// the report directory is writable, the work to verify is bounded.
fn preflight(args: &MapArgs, config: &MapConfig) -> anyhow::Result<()> {
    config.files.check_output(&args.out, "--out")?;
    if args.keep_rejected {
        config
            .files
            .check_output(&rejected_path(&args.out), "--out (with --keep-rejected)")?;
    }
    if let Some(dir) = &args.report {
        crate::files::prepare_dir(dir, "--report")?;
    }
    if let Some(dir) = &args.rosbag {
        crate::files::prepare_dir(dir, "--rosbag")?;
        for name in [plan::ROSBAG_FILE, "metadata.yaml"] {
            config.files.check_output(&dir.join(name), "--rosbag")?;
        }
    }
    config.check_plan_size(args)
}

/// The plan's ROS 2 topics as a rosbag2 bag in `dir`: the MCAP first, then `metadata.yaml`
/// (a bag is complete once its metadata is there).
fn write_rosbag(
    dir: &std::path::Path,
    input: &plan::PlanInput,
    files: &crate::files::Inputs,
) -> anyhow::Result<()> {
    let options = plan::EncodeOptions { ros_only: true };
    let (bytes, _) = plan::encode_with(input, &options)?;
    let yaml = plan::rosbag_metadata_yaml(&bytes)?;
    crate::files::write(&dir.join(plan::ROSBAG_FILE), &bytes, files)?;
    crate::files::write(&dir.join("metadata.yaml"), yaml.as_bytes(), files)?;
    Ok(())
}

/// Run the command.
pub(crate) fn run(args: &MapArgs) -> anyhow::Result<Outcome> {
    let mut phases = crate::Phases::start();
    let mut config = MapConfig::from_args(args)?;
    phases.done("read");
    preflight(args, &config)?;
    phases.done("check");
    // The envelope once: `--length-scale auto` chooses the scale with it, an empty one stops
    // the run here (one message, no plan), and the solver takes it as it is.
    let hosted = match hosting::resolve(&mut config)? {
        Ok(h) => h,
        Err(message) => return Ok(Outcome::Failure(message)),
    };
    phases.done("envelope");
    let length_scale = config.settings.preprocess.length_scale;
    if hosted.run.envelope.hostable() == 0 {
        return Ok(Outcome::Failure(hosting::nothing_hostable(
            &hosted.run.envelope,
            length_scale,
            hosted.lamp.is_some(),
        )));
    }
    let facility_file = config.write_facility.clone();
    if !(args.json || args.quiet) {
        if let Some(c) = &hosted.lamp {
            crate::outln!("{}", hosting::lamp_line(c, facility_file.as_deref()))?;
        }
        if let Some(c) = &hosted.search {
            crate::outln!("{}", hosting::chosen_line(c))?;
        }
    }
    let Hosted {
        run,
        search,
        lamp,
        mapped,
    } = hosted;
    let show = !args.quiet && std::io::stderr().is_terminal();
    let mut run = match mapped {
        Some(run) => run,
        None => solve_with_progress(&config, run, show)?,
    };
    run.plan.record.lamp = lamp.as_ref().map(hosting::lamp_record);
    tracing::info!("solved in {:.2} s", phases.elapsed_s());
    phases.done("solve");
    let (bytes, encoded) = plan::encode(&run.plan)?;
    tracing::info!(
        "encoded {} bytes at {:.2} s",
        bytes.len(),
        phases.elapsed_s()
    );
    phases.done("encode");
    let report = verify_bytes(&bytes, &run.facility, args.controller_rate)?;
    tracing::info!(
        "verified {} states at {:.2} s",
        report.states,
        phases.elapsed_s()
    );
    phases.done("verify");
    let rows = rows(&run, &config.mission);
    let bad_legs: Vec<String> = rows
        .iter()
        .zip(&run.pieces)
        .filter(|(_, p)| !p.not_hostable())
        .filter_map(|(r, _)| left_out_line(r))
        .collect();
    let not_hostable = NotHostable::of(&run);
    // The plan holds the converged and feasible-stalled pieces; it is written when they all
    // verify. Skipped hostable pieces make the exit code 1 but do not stop the rest of the
    // plan; pieces not hostable change neither.
    let verified = report.violations.is_empty() && !run.plan.legs.is_empty();
    let files = &config.files;
    let written = if verified {
        crate::files::write(&args.out, &bytes, files)?;
        Some(args.out.clone())
    } else if args.keep_rejected {
        let p = rejected_path(&args.out);
        crate::files::write(&p, &bytes, files)?;
        Some(p)
    } else {
        None
    };
    if let (Some(dir), true) = (&args.rosbag, verified) {
        write_rosbag(dir, &run.plan, files)?;
    }
    phases.done("write");
    if let Some(dir) = &args.report {
        crate::commands::report::write_report(dir, &bytes, &run, files).map_err(|e| {
            let kept = match &written {
                Some(p) => format!("the plan {} is written and kept", p.display()),
                None => "no plan was written".into(),
            };
            e.context(format!("report into {} failed ({kept})", dir.display()))
        })?;
        phases.done("report");
    }
    let mut coverage = run.coverage();
    if !verified {
        // A rejected plan (--keep-rejected) maps nothing.
        coverage.mapped = 0;
    }
    let summary = Summary {
        args,
        ok: verified && bad_legs.is_empty(),
        samples: run.plan.legs.iter().map(|l| l.samples.len()).sum(),
        bytes: encoded.bytes,
        pieces: run.pieces.len(),
        empty: run.plan.legs.is_empty(),
        rows,
        bad_legs,
        not_hostable,
        report,
        coverage,
        written,
        length_scale,
        search,
        lamp: hosting::lamp_json(lamp.as_ref(), facility_file.as_deref()),
    };
    summary.print(phases.elapsed_s())?;
    Ok(if summary.ok {
        Outcome::Success
    } else {
        Outcome::Failure(summary.failure())
    })
}
