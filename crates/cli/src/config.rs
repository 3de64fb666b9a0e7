//! From parsed arguments to loaded, checked objects (ripgrep's "high args"): the mission, the
//! facility, the pre-processing and solver settings, and the record of the inputs. Nothing
//! after this module looks at raw strings or paths of inputs.

use crate::cli::{InputArgs, LampMode, LengthScaleArg, MapArgs};
use crate::files::{self, Inputs};
use anyhow::bail;
use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::ccsds::{Aem, Oem};
use raffaello_mapper::mission::{Mission, ReadOptions};
use raffaello_mapper::plan::InputRecord;
use raffaello_mapper::preprocess::PreprocessSettings;
use raffaello_mapper::preprocess::TimeScale;
use raffaello_mapper::run::MapSettings;
use raffaello_mapper::scale::{Candidates, DEFAULT_MIN_COVERAGE};
use std::path::{Path, PathBuf};

/// Everything `map` needs, loaded and validated.
#[derive(Debug)]
pub(crate) struct MapConfig {
    /// The mission.
    pub(crate) mission: Mission,
    /// The facility as loaded ([`raffaello_mapper::run::map`] takes its mock-up at the run's
    /// length scale).
    pub(crate) facility: Facility,
    /// The run's settings (with `--length-scale auto`, at the facility's scale until
    /// [`crate::hosting::resolve`] sets the chosen one).
    pub(crate) settings: MapSettings,
    /// `--length-scale auto`, if given.
    pub(crate) auto_scale: Option<AutoScale>,
    /// `--lamp auto`.
    pub(crate) auto_lamp: bool,
    /// `--write-facility FILE` (with `--lamp auto`; checked not to be an input).
    pub(crate) write_facility: Option<PathBuf>,
    /// Input files and their hashes, for the plan's metadata.
    pub(crate) inputs: Vec<InputRecord>,
    /// The input files read, which no output may replace.
    pub(crate) files: Inputs,
}

/// Most states `map` verifies (samples plus controller-rate instants between them); a run
/// that would check more is refused before solving. The default run checks about 1.1e6.
pub(crate) const MAX_VERIFY_STATES: f64 = 2e8;

/// Latest plan time, s: message stamps are u64 nanoseconds.
const MAX_PLAN_TIME_S: f64 = u64::MAX as f64 * 1e-9;

/// Read the input `path` once (size-limited), record its hash under `role` and its identity;
/// the bytes returned are the ones hashed.
pub(crate) fn read_input(
    role: &str,
    flag: &str,
    path: &Path,
    inputs: &mut Vec<InputRecord>,
    files: &mut Inputs,
) -> anyhow::Result<files::Input> {
    let input = files::read_input(path, flag)?;
    inputs.push(InputRecord::new(role, &input.name, &input.bytes));
    files.0.push(input.id.clone());
    Ok(input)
}

/// Load the facility named by `path`, or the embedded RAFFAELLO facility.
pub(crate) fn load_facility(
    path: Option<&Path>,
    inputs: &mut Vec<InputRecord>,
) -> anyhow::Result<Facility> {
    load_facility_into(path, inputs, &mut Inputs::default())
}

/// [`load_facility`], also recording the file among the run's `files`.
pub(crate) fn load_facility_into(
    path: Option<&Path>,
    inputs: &mut Vec<InputRecord>,
    files: &mut Inputs,
) -> anyhow::Result<Facility> {
    match path {
        Some(p) => {
            let input = read_input("facility", "--facility", p, inputs, files)?;
            Ok(Facility::from_toml_str(input.text()?, &input.name)?)
        }
        None => {
            let f = Facility::raffaello();
            f.validate()?;
            Ok(f)
        }
    }
}

/// `--length-scale auto`: what the search may choose from and the share it must reach.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct AutoScale {
    /// The candidates.
    pub(crate) candidates: Candidates,
    /// `--min-coverage`.
    pub(crate) min_coverage: f64,
}

/// Read the mission the input flags name (the embedded one without any), recording the files.
fn load_mission(
    args: &InputArgs,
    inputs: &mut Vec<InputRecord>,
    files: &mut Inputs,
) -> anyhow::Result<Mission> {
    let read_options = ReadOptions {
        allow_implausible: args.allow_implausible,
    };
    let mission = if let Some(csv) = &args.csv {
        let c = read_input("csv", "--csv", csv, inputs, files)?;
        raffaello_mapper::mission::csv::parse_with(c.text()?, Path::new(&c.name), &read_options)?
    } else if let (Some(oem), Some(aem), Some(sun)) = (&args.oem, &args.aem, &args.sun_oem) {
        let o = read_input("oem", "--oem", oem, inputs, files)?;
        let a = read_input("aem", "--aem", aem, inputs, files)?;
        let s = read_input("sun_oem", "--sun-oem", sun, inputs, files)?;
        let sc = Oem::parse(o.text()?, Path::new(&o.name))?;
        let att = Aem::parse(a.text()?, Path::new(&a.name))?;
        let sun = Oem::parse(s.text()?, Path::new(&s.name))?;
        Mission::from_ccsds_parts_with(&sc, &att, &sun, &read_options)?
    } else {
        let embedded = raffaello_mapper::run::embedded_input();
        tracing::debug!("input {}: sha256 {}", embedded.name, embedded.sha256);
        inputs.push(embedded);
        raffaello_mapper::mission::itokawa::mission().clone()
    };
    tracing::debug!(
        "mission {}: {} samples from {}",
        mission.name,
        mission.samples.len(),
        mission.epoch0
    );
    Ok(mission)
}

impl MapConfig {
    /// Load and check every input named by `args`.
    ///
    /// # Errors
    ///
    /// Unreadable files, reader errors (file:line:field), facility errors (the TOML key),
    /// invalid scales.
    pub(crate) fn from_args(args: &MapArgs) -> anyhow::Result<Self> {
        Self::load(&args.input, Some(args))
    }

    /// Load and check the inputs of a command that does not solve (`envelope`): the settings
    /// `map` alone has (leg gap, controller rate, timings) take their defaults.
    ///
    /// # Errors
    ///
    /// As [`MapConfig::from_args`].
    pub(crate) fn from_input(input: &InputArgs) -> anyhow::Result<Self> {
        Self::load(input, None)
    }

    fn load(args: &InputArgs, map: Option<&MapArgs>) -> anyhow::Result<Self> {
        let mut inputs = Vec::new();
        let mut files = Inputs::default();
        let mission = load_mission(args, &mut inputs, &mut files)?;
        let facility = load_facility_into(args.facility.as_deref(), &mut inputs, &mut files)?;
        // One home for δ_L: the pre-processing settings; `map` seats the mock-up at it. With
        // `auto` the facility's scale stands in until the search has chosen.
        let (length_scale, auto_scale) = match &args.length_scale {
            None => (facility.mockup.delta_l, None),
            Some(LengthScaleArg::Fixed(s)) => (*s, None),
            Some(LengthScaleArg::Auto(list)) => (
                facility.mockup.delta_l,
                Some(AutoScale {
                    candidates: list.clone().map_or(Candidates::Search, Candidates::List),
                    min_coverage: args.min_coverage.unwrap_or(DEFAULT_MIN_COVERAGE),
                }),
            ),
        };
        if auto_scale.is_none() && args.min_coverage.is_some() {
            bail!("--min-coverage applies to --length-scale auto only");
        }
        let auto_lamp = args.lamp == Some(LampMode::Auto);
        if let Some(out) = &args.write_facility {
            if !auto_lamp {
                bail!("--write-facility writes the lamp --lamp auto chooses: give --lamp auto");
            }
            files.check_output(out, "--write-facility")?;
        }
        let time_scale = match (args.time_scale, args.leg_duration) {
            (Some(s), _) => TimeScale::Factor(s.0),
            (None, Some(d)) => TimeScale::LegDuration(d),
            (None, None) => PreprocessSettings::default().time_scale,
        };
        let mut settings = MapSettings {
            preprocess: PreprocessSettings {
                length_scale,
                time_scale,
                ..PreprocessSettings::default()
            },
            ..MapSettings::default()
        };
        settings.solve.threads = args.threads.map(|n| clamp_threads(usize::from(n)));
        if let Some(m) = map {
            // Pieces are certified at the rate the plan is verified at.
            settings.solve.certify.rate_hz = m.controller_rate;
            settings.leg_gap_s = m.leg_gap;
            settings.record_timings = m.record_timings;
            // The facility's goal joint names, checked with the shape below (exit 2, naming
            // the key).
            settings.goals = raffaello_mapper::plan::GoalSettings {
                controller: m.controller.into(),
                shape: m.goals.into(),
                ..Default::default()
            }
            .with_facility_names(&facility);
        }
        settings.validate()?;
        raffaello_mapper::run::facility_at_length_scale(&facility, length_scale)?;
        log_settings(&settings, args);
        Ok(Self {
            mission,
            facility,
            settings,
            auto_scale,
            auto_lamp,
            write_facility: args.write_facility.clone(),
            inputs,
            files,
        })
    }

    /// Refuse, before any solving, a run whose verification would check more than
    /// [`MAX_VERIFY_STATES`] states at `rate` Hz, or whose plan would end later than u64
    /// nanoseconds can stamp with `leg_gap` s between legs. Both follow from the legs of the
    /// pre-processing (the slicer only splits them), so the bound holds for the plan.
    ///
    /// # Errors
    ///
    /// The size, naming the flags that set it; pre-processing errors.
    pub(crate) fn check_plan_size(&self, args: &MapArgs) -> anyhow::Result<()> {
        let leg_gap = self.settings.leg_gap_s;
        let rate = self.settings.solve.certify.rate_hz;
        let legs = raffaello_mapper::preprocess::legs(&self.mission, &self.settings.preprocess)?;
        let leg_time: f64 = legs
            .iter()
            .map(|l| l.samples.last().map_or(0.0, |s| s.t))
            .sum();
        let samples: usize = legs.iter().map(|l| l.samples.len()).sum();
        let states = leg_time * rate + samples as f64;
        let scale_flag = if args.input.leg_duration.is_some() {
            "--leg-duration"
        } else if args.input.time_scale.is_some() {
            "--time-scale"
        } else {
            "--time-scale (default 1/60)"
        };
        if states > MAX_VERIFY_STATES {
            bail!(
                "the plan's {} leg(s) would last {leg_time:.3e} s: verifying them at \
                 --controller-rate {rate} Hz would check {states:.2e} states, more than the \
                 limit of {MAX_VERIFY_STATES:.0e}; lower {scale_flag} or --controller-rate",
                legs.len()
            );
        }
        let end = leg_time + legs.len().saturating_sub(1) as f64 * leg_gap;
        if end >= MAX_PLAN_TIME_S {
            bail!(
                "the plan would end at {end:.3e} s ({} leg(s), --leg-gap {leg_gap} s), beyond the \
                 {MAX_PLAN_TIME_S:.3e} s that u64 nanosecond stamps reach; lower --leg-gap or \
                 {scale_flag}",
                legs.len()
            );
        }
        Ok(())
    }
}

/// Refuse to verify `plan` (read from `name`) at `rate` Hz if that would check more than
/// [`MAX_VERIFY_STATES`] states (`verify`; `map` checks before solving, in
/// [`MapConfig::check_plan_size`]).
///
/// # Errors
///
/// The count and the limit, naming `--controller-rate`.
pub(crate) fn check_verify_size(
    plan: &raffaello_mapper::plan::Plan,
    name: &str,
    rate: f64,
) -> anyhow::Result<()> {
    let leg_time: f64 = plan
        .legs
        .iter()
        .map(|l| match (l.samples.first(), l.samples.last()) {
            (Some(a), Some(b)) => b.t() - a.t(),
            _ => 0.0,
        })
        .sum();
    let samples: usize = plan.legs.iter().map(|l| l.samples.len()).sum();
    let states = leg_time * rate + samples as f64;
    if states > MAX_VERIFY_STATES {
        bail!(
            "{name}: its legs last {leg_time:.3e} s: verifying them at --controller-rate {rate} \
             Hz would check {states:.2e} states, more than the limit of \
             {MAX_VERIFY_STATES:.0e}; lower --controller-rate"
        );
    }
    Ok(())
}

/// The resolved settings of a run, at debug level: the facility and every value of
/// [`MapSettings`] (the defaults filled in) as one JSON object.
fn log_settings(settings: &MapSettings, args: &InputArgs) {
    if !tracing::enabled!(tracing::Level::DEBUG) {
        return;
    }
    let facility = args.facility.as_ref().map_or_else(
        || "the embedded RAFFAELLO".to_string(),
        |p| p.display().to_string(),
    );
    let json = serde_json::to_string(settings).unwrap_or_else(|e| format!("({e})"));
    tracing::debug!("facility {facility}; settings {json}");
}

/// `--threads N` beyond the cores gives no speed, only threads: clamp it, with a warning.
fn clamp_threads(n: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    if n > cores {
        tracing::warn!("--threads {n} is more than the {cores} cores: using {cores}");
        cores
    } else {
        n
    }
}
