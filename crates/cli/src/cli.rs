//! The clap derive types: what the user typed, validated only as far as parsing goes
//! (ripgrep's "low args"). [`crate::config`] turns them into loaded, checked objects.

use clap::{Args as ClapArgs, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Default name of the plan file.
pub(crate) const DEFAULT_PLAN: &str = "raffaello-plan.mcap";

const AFTER_HELP: &str = "\
With no subcommand, `raffaello-map` runs `map`: with no input files it maps the embedded
Itokawa mission in the embedded RAFFAELLO facility and writes raffaello-plan.mcap.

Exit codes: 0 success; 1 infeasible legs, verify violations or failed fk/ik lines;
2 bad input, bad usage or I/O error (nothing is written, unless the message says what was
kept); 130/143 on SIGINT/SIGTERM (the temp file of a write in progress is removed).
Input files are read once, at most 256 MiB each; `--csv -` reads standard input.
Every command that writes a file or a directory takes it with -o/--out (atomically: a temp
file renamed into place; an input of the run is never replaced); `facility`, `completions`
and `man` print to standard output without it. Every command accepts --version.
Logging: set RUST_LOG (e.g. RUST_LOG=debug: inputs read with sizes and SHA-256, the resolved
settings, each piece's outcome, the time of each phase); log lines go to stderr, results to
stdout.";

/// Map spacecraft proximity trajectories onto the RAFFAELLO two-robot testbed.
#[derive(Debug, Parser)]
#[command(
    name = "raffaello-map",
    version,
    about = "Map spacecraft proximity trajectories onto the RAFFAELLO two-robot testbed",
    long_about = "Map a spacecraft trajectory around a small body onto the RAFFAELLO testbed: GP12_1 \
carries the camera (the spacecraft), GP12_2 the asteroid mock-up, a fixed lamp plays the Sun. \
The tool finds, leg by leg, the rigid placement of the scene (x1 rotation about the lamp axis, \
x2 drift rate about it, x3 target position along the beam) that keeps both robots inside joint, \
speed, reach and collision limits, writes the joint-space plan of both robots as an MCAP file \
(ROS 2 messages, opens in Foxglove) and checks that the plan reproduces the mission.",
    after_help = AFTER_HELP,
    args_conflicts_with_subcommands = true,
    propagate_version = true
)]
pub(crate) struct Args {
    /// The command to run (default: `map`).
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    /// Options of `map`, when no subcommand is given.
    #[command(flatten)]
    pub(crate) map: MapArgs,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Map a mission onto the facility and write the plan (the default command).
    Map(MapArgs),
    /// Which mission samples the facility can host at all, and which constraint families bind
    /// where it cannot (or, with --scan-scale, the hostable share against the length scale).
    Envelope(EnvelopeArgs),
    /// Re-check every sample of a plan, and the motion between samples, against the limits.
    Verify(VerifyArgs),
    /// Summarise a plan: legs, durations, samples, solution x, statuses, scales, inputs, and the
    /// transfers between legs.
    Inspect(InspectArgs),
    /// Print the default facility (RAFFAELLO) as TOML; edit it and pass it with --facility.
    Facility(FacilityArgs),
    /// Print the URDF of the cell (both GP12, camera, mock-up, lamp; collision geometry = the
    /// capsule model), as the plan carries it on /robot_description.
    Urdf(UrdfArgs),
    /// Write SVG figures and an index.html for a plan (joint angles, reach, manipulability,
    /// cost landscape, validation errors, room top view).
    Report(ReportArgs),
    /// Forward kinematics of the bare GP12 (JSON lines on stdin, results on stdout).
    Fk(FkArgs),
    /// Inverse kinematics of the bare GP12 (JSON lines on stdin, results on stdout).
    Ik(IkArgs),
    /// Write the embedded Itokawa mission as CCSDS OEM/AEM and CSV files (inputs for `map`).
    ExportMission(ExportMissionArgs),
    /// Print the shell completion script for SHELL (bash, zsh, fish, elvish, powershell).
    Completions(CompletionsArgs),
    /// Print the man page (roff), or write every page (one per subcommand) into a directory.
    Man(ManArgs),
}

/// Grid resolution: `n1` nodes over the periodic x₁ range, `n3` over the x₃ bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Grid {
    /// Nodes along x₁ (x₁ = lo + i (hi − lo)/n1, i = 0..n1; hi is the same scene as lo).
    pub(crate) n1: usize,
    /// Nodes along x₃ (x₃ = lo + j (hi − lo)/(n3 − 1), both bounds included).
    pub(crate) n3: usize,
}

/// Default grid: 5° steps in x₁, 0.02 steps over the default x₃ bounds [0.2, 1].
pub(crate) const DEFAULT_GRID: &str = "72x41";
const N1_RANGE: (usize, usize) = (4, 240);
const N3_RANGE: (usize, usize) = (3, 160);

/// Parse `72x41` (N1 × N3; `×` and `X` accepted too) or `50` (both axes).
pub(crate) fn parse_grid(s: &str) -> Result<Grid, String> {
    let s = s.trim();
    let parse = |t: &str| -> Result<usize, String> {
        t.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{t}` is not a whole number (expected N1xN3, e.g. 72x41)"))
    };
    let (n1, n3) = match s.split_once(['x', 'X', '×']) {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let n = parse(s)?;
            (n, n)
        }
    };
    if !(N1_RANGE.0..=N1_RANGE.1).contains(&n1) {
        return Err(format!(
            "N1 (x1 nodes) must be in {}..={}, got {n1}",
            N1_RANGE.0, N1_RANGE.1
        ));
    }
    if !(N3_RANGE.0..=N3_RANGE.1).contains(&n3) {
        return Err(format!(
            "N3 (x3 nodes) must be in {}..={}, got {n3}",
            N3_RANGE.0, N3_RANGE.1
        ));
    }
    Ok(Grid { n1, n3 })
}

/// A length or time scale: accepts `1/2000` or `0.0005`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Scale(pub(crate) f64);

/// The number `1/2000`, `0.0005` or `5e-4` stands for.
fn scale_value(s: &str) -> Result<f64, String> {
    let s = s.trim();
    Ok(if let Some((num, den)) = s.split_once('/') {
        let n: f64 = num
            .trim()
            .parse()
            .map_err(|_| format!("`{num}` is not a number"))?;
        let d: f64 = den
            .trim()
            .parse()
            .map_err(|_| format!("`{den}` is not a number"))?;
        if d == 0.0 {
            return Err("division by zero".into());
        }
        n / d
    } else {
        s.parse()
            .map_err(|_| format!("`{s}` is not a number or a fraction like 1/2000"))?
    })
}

/// Stated ranges of the numeric flags, checked at parse time (clap names the flag in the
/// message). They keep every run's work, memory and plan times finite; `config` adds the checks
/// that need the mission (states to verify, plan time in ns). The numeric flags accept values
/// that start with `-`, so that a negative number meets the range check instead of being taken
/// for an unknown option.
pub(crate) mod range {
    /// `--length-scale`: mock-up size / real size.
    pub(crate) const LENGTH_SCALE: (f64, f64) = (1e-9, 1.0);
    /// `--time-scale`: facility seconds per mission second.
    pub(crate) const TIME_SCALE: (f64, f64) = (1e-6, 1e3);
    /// `--leg-duration`, s.
    pub(crate) const LEG_DURATION: (f64, f64) = (1e-3, 1e6);
    /// `--leg-gap`, s.
    pub(crate) const LEG_GAP: (f64, f64) = (0.0, 1e6);
    /// `--controller-rate`, Hz.
    pub(crate) const CONTROLLER_RATE: (f64, f64) = (1.0, 1e4);
    /// `ik --tolerance`.
    pub(crate) const TOLERANCE: (f64, f64) = (1e-15, 1.0);
}

/// `1e6`, `0.001`, `250`: plain between 1e-3 and 1e4, else in exponent form.
fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `v` inside `[lo, hi]`, or the message clap prints after naming the flag.
fn in_range(v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<f64, String> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "must be in [{}, {}]{unit}, got {}",
            short(lo),
            short(hi),
            short(v)
        ))
    }
}

fn parse_number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))
}

/// `--lamp`: where the lamp stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub(crate) enum LampMode {
    /// The facility file's lamp.
    #[default]
    Facility,
    /// Searched in the facility's `[lamp_region]` (`raffaello_mapper::lamp::search`).
    Auto,
}

/// `--controller`: who plays the plan's goals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub(crate) enum ControllerArg {
    /// Yaskawa's MotoROS2 (YRC1000): at most 200 points per goal, joint names `joint_1..6`
    /// (`group_N/joint_1..6` with --goals combined).
    Motoros2,
    /// ros2_control's joint_trajectory_controller: joint names `gp12_N/joint_s..t`.
    #[default]
    #[value(name = "ros2-control")]
    Ros2Control,
    /// No controller in particular: every sample, the plan's joint names.
    None,
}

impl From<ControllerArg> for raffaello_mapper::plan::Controller {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::Motoros2 => Self::Motoros2,
            ControllerArg::Ros2Control => Self::Ros2Control,
            ControllerArg::None => Self::None,
        }
    }
}

/// `--goals`: one goal per robot and leg, or one 12-joint goal per leg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub(crate) enum GoalsArg {
    /// One 6-joint goal per robot and leg on /gp12_N/joint_trajectory.
    #[default]
    PerRobot,
    /// One 12-joint goal per leg on /yrc1000/joint_trajectory (MotoROS2 only: both arms as
    /// groups of one YRC1000).
    Combined,
}

impl From<GoalsArg> for raffaello_mapper::plan::GoalShape {
    fn from(g: GoalsArg) -> Self {
        match g {
            GoalsArg::PerRobot => Self::PerRobot,
            GoalsArg::Combined => Self::Combined,
        }
    }
}

impl Args {
    /// Usage errors clap cannot see alone: `--goals combined` needs `--controller motoros2`.
    ///
    /// # Errors
    ///
    /// A clap usage error (exit 2).
    pub(crate) fn check(&self) -> Result<(), clap::Error> {
        let map = match &self.command {
            None => &self.map,
            Some(Command::Map(m)) => m,
            Some(_) => return Ok(()),
        };
        if map.goals == GoalsArg::Combined && map.controller != ControllerArg::Motoros2 {
            use clap::CommandFactory;
            return Err(Args::command().error(
                clap::error::ErrorKind::ArgumentConflict,
                "--goals combined needs --controller motoros2 (one 12-joint goal for both arms \
                 as groups of one YRC1000)",
            ));
        }
        Ok(())
    }
}

/// `--length-scale`: a scale, or the search for one.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum LengthScaleArg {
    /// This delta_L.
    Fixed(f64),
    /// `auto` (`None`: the default search) or `auto:LIST`.
    Auto(Option<Vec<f64>>),
}

/// A comma-separated list of length scales (`1/669,1/2000,0.0005`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ScaleList(pub(crate) Vec<f64>);

/// One length scale in [`range::LENGTH_SCALE`].
fn length_scale_value(s: &str) -> Result<f64, String> {
    in_range(scale_value(s)?, range::LENGTH_SCALE, "")
}

/// `1/669,1/2000,0.0005`: at least one scale, each checked; the message names the bad entry.
fn parse_scale_list(s: &str) -> Result<ScaleList, String> {
    let v = s
        .split(',')
        .map(|e| {
            let e = e.trim();
            if e.is_empty() {
                return Err(format!(
                    "`{s}` has an empty entry (expected scales separated by commas, e.g. \
                     1/669,1/2000)"
                ));
            }
            length_scale_value(e).map_err(|m| format!("entry `{e}`: {m}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ScaleList(v))
}

fn parse_length_scale(s: &str) -> Result<LengthScaleArg, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("auto") {
        return Ok(LengthScaleArg::Auto(None));
    }
    if let Some(list) = t.strip_prefix("auto:") {
        return parse_scale_list(list).map(|l| LengthScaleArg::Auto(Some(l.0)));
    }
    length_scale_value(t)
        .map(LengthScaleArg::Fixed)
        .map_err(|m| format!("{m} (expected a scale such as 1/2000, auto or auto:1/669,1/2000)"))
}

/// `--min-coverage`: a share in (0, 1].
fn parse_min_coverage(s: &str) -> Result<f64, String> {
    let v = parse_number(s)?;
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("must be in (0, 1], got {}", short(v)))
    }
}

fn parse_time_scale(s: &str) -> Result<Scale, String> {
    in_range(scale_value(s)?, range::TIME_SCALE, "").map(Scale)
}

fn parse_leg_duration(s: &str) -> Result<f64, String> {
    in_range(parse_number(s)?, range::LEG_DURATION, " s")
}

fn parse_leg_gap(s: &str) -> Result<f64, String> {
    in_range(parse_number(s)?, range::LEG_GAP, " s")
}

fn parse_controller_rate(s: &str) -> Result<f64, String> {
    in_range(parse_number(s)?, range::CONTROLLER_RATE, " Hz")
}

fn parse_leg_id(s: &str) -> Result<usize, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("must be a leg id (0, 1, 2, ...), got `{s}`"))
}

fn parse_tolerance(s: &str) -> Result<f64, String> {
    in_range(parse_number(s)?, range::TOLERANCE, "")
}

/// The inputs of a run and the settings that change what can be hosted: the mission, the
/// facility, the scales, the threads. `map` and `envelope` flatten it into their options.
#[derive(Debug, Clone, Default, ClapArgs)]
pub(crate) struct InputArgs {
    /// Spacecraft state relative to the target: CCSDS OEM 2.0 (KVN). Needs --aem and --sun-oem.
    #[arg(long, value_name = "FILE", conflicts_with = "csv", requires_all = ["aem", "sun_oem"])]
    pub(crate) oem: Option<PathBuf>,
    /// Target attitude: CCSDS AEM (KVN, quaternions). Used with --oem.
    #[arg(long, value_name = "FILE", conflicts_with = "csv", requires = "oem")]
    pub(crate) aem: Option<PathBuf>,
    /// Sun position relative to the target: CCSDS OEM 2.0 (KVN). Used with --oem.
    #[arg(long, value_name = "FILE", conflicts_with = "csv", requires = "oem")]
    pub(crate) sun_oem: Option<PathBuf>,
    /// The whole mission in one CSV file (columns documented in the README); `-` reads it
    /// from standard input.
    #[arg(long, value_name = "FILE")]
    pub(crate) csv: Option<PathBuf>,
    /// Accept mission input that fails the plausibility checks (ranges beyond 1,000 km, speeds
    /// far above escape speed, the Sun outside 0.01-100 AU, velocities that disagree with the
    /// positions, swapped --oem/--sun-oem, an AEM of another body than the OEMs' centre).
    #[arg(long)]
    pub(crate) allow_implausible: bool,
    /// Facility description (TOML, as printed by `raffaello-map facility`). Default: RAFFAELLO.
    #[arg(long, value_name = "FILE")]
    pub(crate) facility: Option<PathBuf>,
    /// Length scale delta_L (mock-up size / real size), e.g. 1/2000 or 0.0005; in [1e-9, 1].
    /// `auto`: the largest delta_L whose hostable share reaches --min-coverage, searched on
    /// delta_L = 1/N, N from 100 to 100,000 (6 per decade, then 5 bisection steps on whole N);
    /// `auto:1/669,1/2000,1/3000`: the largest of these that reaches it. The scale chosen is
    /// printed, used for the run and recorded in the plan.
    #[arg(long, value_name = "SCALE", value_parser = parse_length_scale,
          allow_hyphen_values = true)]
    pub(crate) length_scale: Option<LengthScaleArg>,
    /// With --length-scale auto: the hostable share of the mission samples the chosen scale
    /// must reach; in (0, 1]. Default 0.95.
    #[arg(long, value_name = "F", value_parser = parse_min_coverage,
          allow_hyphen_values = true)]
    pub(crate) min_coverage: Option<f64>,
    /// Time scale delta_T (facility seconds per mission second), e.g. 1/60; in [1e-6, 1e3].
    #[arg(long, value_name = "SCALE", value_parser = parse_time_scale,
          conflicts_with = "leg_duration", allow_hyphen_values = true)]
    pub(crate) time_scale: Option<Scale>,
    /// Instead of --time-scale: the facility duration of the longest leg, seconds; in
    /// [1e-3, 1e6].
    #[arg(long, value_name = "SECONDS", value_parser = parse_leg_duration,
          allow_hyphen_values = true)]
    pub(crate) leg_duration: Option<f64>,
    /// The lamp pose: `facility` (the facility file's, the default) or `auto`: the pose of the
    /// facility's [lamp_region] that hosts the most of the mission (then maps the most, then
    /// costs least), searched at the run's length scale (with --length-scale auto, at the
    /// facility's scale, before the scale is chosen with the lamp found). The pose is printed,
    /// used for the run and recorded in the plan.
    #[arg(long, value_name = "MODE", value_enum)]
    pub(crate) lamp: Option<LampMode>,
    /// With --lamp auto: write the facility file (TOML) with the chosen lamp to FILE
    /// (atomically; never over an input file).
    #[arg(long, value_name = "FILE")]
    pub(crate) write_facility: Option<PathBuf>,
    /// Worker threads for the envelope and the leg optimisation (default: all cores; more
    /// than the cores are clamped to the cores, with a warning). The result is the same for
    /// any value.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..),
          allow_hyphen_values = true)]
    pub(crate) threads: Option<u16>,
}

/// Options of `map`.
#[derive(Debug, Clone, Default, ClapArgs)]
pub(crate) struct MapArgs {
    /// Mission, facility, scales, threads.
    #[command(flatten)]
    pub(crate) input: InputArgs,
    /// Output plan file (MCAP). Written atomically: a temp file next to it, renamed over it (a
    /// symlink is followed and its target replaced; a device such as /dev/null is written in
    /// place). Must not be one of the input files.
    #[arg(long, short, value_name = "FILE", default_value = DEFAULT_PLAN)]
    pub(crate) out: PathBuf,
    /// Also write the report figures (SVG + index.html) into DIR.
    #[arg(long, value_name = "DIR")]
    pub(crate) report: Option<PathBuf>,
    /// Also write the plan's ROS 2 topics alone (joint states, trajectories, /tf as
    /// tf2_msgs/msg/TFMessage, /robot_description) as a rosbag2 bag: DIR/metadata.yaml and
    /// DIR/plan_0.mcap, for `ros2 bag play` and rosbag2 readers that refuse JSON channels.
    /// Written only with a verified plan.
    #[arg(long, value_name = "DIR")]
    pub(crate) rosbag: Option<PathBuf>,
    /// Pause between consecutive legs in facility time, seconds (for repositioning); in
    /// [0, 1e6].
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = parse_leg_gap,
          allow_hyphen_values = true)]
    pub(crate) leg_gap: f64,
    /// Controller rate of the pre-write verification, Hz; in [1, 1e4]. A run whose
    /// verification would check more than 2e8 states is refused.
    #[arg(long, value_name = "HZ", default_value_t = 250.0, value_parser = parse_controller_rate,
          allow_hyphen_values = true)]
    pub(crate) controller_rate: f64,
    /// The controller that plays the goals (/gp12_N/joint_trajectory): each goal is a leg with
    /// its ramps from and to rest, stamp zero, shaped to what the controller accepts.
    #[arg(long, value_name = "NAME", value_enum, default_value_t = ControllerArg::Ros2Control)]
    pub(crate) controller: ControllerArg,
    /// How the goals are cut: `per-robot`, or `combined` (one 12-joint goal per leg on
    /// /yrc1000/joint_trajectory; only with --controller motoros2).
    #[arg(long, value_name = "SHAPE", value_enum, default_value_t = GoalsArg::PerRobot)]
    pub(crate) goals: GoalsArg,
    /// Record wall-clock solve times in the plan (makes the file differ between runs).
    #[arg(long)]
    pub(crate) record_timings: bool,
    /// If the plan fails verification, still write it, to OUT with `.rejected.mcap` appended,
    /// for inspection (the exit code stays 1; OUT itself is never written).
    #[arg(long)]
    pub(crate) keep_rejected: bool,
    /// Print the per-leg summary as JSON instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
    /// No progress bar, no table: only errors (and the JSON summary with --json).
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

/// Options of `envelope`.
#[derive(Debug, Clone, ClapArgs)]
#[command(after_help = "\
A mission sample is hostable when some placement holds it on its own (x1 anywhere, x3 within its
bounds, x2 = 0) inside every limit; an unhostable sample cannot be mapped by any placement.
Exit 0 when some sample is hostable (with --scan-scale: at some scale), 1 when none is.")]
pub(crate) struct EnvelopeArgs {
    /// Mission, facility, scales, threads (as for `map`).
    #[command(flatten)]
    pub(crate) input: InputArgs,
    /// Instead of one envelope: the hostable share at each length scale of LIST (e.g.
    /// 1/669,1/2000,0.0005); without LIST at 1/500, 1/700, 1/1000, 1/1500, 1/2000, 1/3000,
    /// 1/5000 and the facility's own scale.
    #[arg(long, value_name = "LIST", num_args = 0..=1, require_equals = false,
          value_parser = parse_scale_list, conflicts_with_all = ["length_scale", "min_coverage"])]
    pub(crate) scan_scale: Option<Option<ScaleList>>,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// No summary: only errors (and the JSON object with --json).
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

/// Options of `verify`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct VerifyArgs {
    /// The plan file to check.
    #[arg(value_name = "PLAN.mcap")]
    pub(crate) plan: PathBuf,
    /// Check against this facility instead of the one recorded in the plan.
    #[arg(long, value_name = "FILE")]
    pub(crate) facility: Option<PathBuf>,
    /// Controller rate at which the motion between samples is interpolated (cubic Hermite on
    /// q, qdot), Hz; in [1, 1e4].
    #[arg(long, value_name = "HZ", default_value_t = 250.0, value_parser = parse_controller_rate,
          allow_hyphen_values = true)]
    pub(crate) controller_rate: f64,
    /// JSON lines: one object per violation (leg, t, between_samples, constraint, value),
    /// then, always as the last line, the summary {"plan", "legs", "samples", "states",
    /// "proved_states", "violations", "transfers", "rate_hz", "ok", "first"} ("transfers":
    /// {"count", "states", "violations"}, the transfers' share; "first": the first violation
    /// or null). With --quiet only the summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// Print only the verdict line (with --json: only the summary object).
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

/// Options of `inspect`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct InspectArgs {
    /// The plan file.
    #[arg(value_name = "PLAN.mcap")]
    pub(crate) plan: PathBuf,
    /// Print JSON instead of text (with "transfers", one object per gap, and "goals", every
    /// goal message in log order).
    #[arg(long)]
    pub(crate) json: bool,
}

/// Options of `facility`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct FacilityArgs {
    /// Print this facility file (normalised) instead of the default, after checking it.
    #[arg(long, value_name = "FILE")]
    pub(crate) facility: Option<PathBuf>,
    /// Write the TOML to FILE instead of standard output (atomically: a temp file next to it,
    /// renamed over it). Must not be the --facility file.
    #[arg(long, short, value_name = "FILE")]
    pub(crate) out: Option<PathBuf>,
}

/// Mock-up face of `urdf`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum HemisphereArg {
    /// Northern legs: the mock-up on face A.
    North,
    /// Southern legs: the mock-up on face B.
    South,
}

/// Options of `urdf`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct UrdfArgs {
    /// The cell of this facility file instead of the default (RAFFAELLO).
    #[arg(long, value_name = "FILE")]
    pub(crate) facility: Option<PathBuf>,
    /// The mock-up's face: the one of northern or of southern legs.
    #[arg(long, value_enum, default_value_t = HemisphereArg::North)]
    pub(crate) hemisphere: HemisphereArg,
    /// Write the URDF to FILE instead of standard output (atomically). Must not be the
    /// --facility file.
    #[arg(long, short, value_name = "FILE")]
    pub(crate) out: Option<PathBuf>,
}

/// Options of `report`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct ReportArgs {
    /// The plan to report on (default: map the embedded mission first, in memory).
    #[arg(long, value_name = "PLAN.mcap")]
    pub(crate) plan: Option<PathBuf>,
    /// Output directory (created if missing); each file is written atomically and named on
    /// stdout.
    #[arg(long, short, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Plan leg id (the `leg` column of `map` and `inspect`) whose cost/constraint landscape
    /// over (x1, x3) is drawn, at x2 fixed to its optimum, on the samples the solver used.
    /// Default: the first leg of the plan, i.e. the first converged leg piece. A leg that is
    /// not in the plan is an error (exit 2, nothing written).
    #[arg(long, value_name = "ID", value_parser = parse_leg_id, allow_hyphen_values = true)]
    pub(crate) landscape_leg: Option<usize>,
    /// Landscape grid: N1xN3 nodes over the facility's x1 bounds (periodic, [0, 2pi) by
    /// default) and x3 bounds (ends included), or one N for both; N1 in 4..=240, N3 in
    /// 3..=160. A zoom around the optimum uses a grid of the same size. Nodes are evaluated in
    /// parallel; the result does not depend on the thread count.
    #[arg(long, value_name = "N1xN3", default_value = DEFAULT_GRID,
          value_parser = parse_grid, allow_hyphen_values = true)]
    pub(crate) grid: Grid,
    /// Facility to use instead of the one recorded in the plan.
    #[arg(long, value_name = "FILE")]
    pub(crate) facility: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

/// Wrist branch for `ik`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub(crate) enum BranchArg {
    /// The thesis convention: B positive, T negative.
    #[default]
    BPlusTMinus,
    /// B negative (flipped wrist).
    BMinus,
}

/// Options of `fk`.
#[derive(Debug, Clone, ClapArgs)]
#[command(after_help = "\
Input, one JSON object per line:   {\"q\":[s,l,u,r,b,t]}        (radians)
Output, one JSON object per line:  {\"q\":[...],\"T\":[[4x4 row-major, metres]],\"points\":[[x,y,z] x7]}
points are the J1..J6 origins and the EE (= J6 frame, no tool) in the base frame.
A bad line gives {\"line\":N,\"error\":\"...\"} and the run continues; exit code 1 if any line failed.")]
pub(crate) struct FkArgs {}

/// Options of `ik`.
#[derive(Debug, Clone, ClapArgs)]
#[command(after_help = "\
Input, one JSON object per line:   {\"T\":[[4x4 row-major, metres]]}  optionally \"previous\":[6]
Output: {\"T\":[[...]],\"q\":[6] or null when unreachable,\"reach_margin\":m,\"singular\":null|\"wrist\"|\"shoulder\"}
With --all, also \"solutions\":[[6],...] (every in-limit solution). With \"previous\" the in-limit
solution nearest to it is returned; with --track the previous line's answer is used as previous.
reach_margin < 0 means reachable. A bad line (not JSON, wrong shape, non-finite, rotation not
orthonormal within --tolerance) gives {\"line\":N,\"error\":\"...\"}; exit code 1 if any line failed.")]
pub(crate) struct IkArgs {
    /// Also list every in-limit solution.
    #[arg(long)]
    pub(crate) all: bool,
    /// Wrist branch of the continuous solution.
    #[arg(long, value_enum, default_value_t = BranchArg::BPlusTMinus)]
    pub(crate) branch: BranchArg,
    /// Use each answer as the `previous` of the next line (trajectory mode).
    #[arg(long)]
    pub(crate) track: bool,
    /// Tolerance on ‖RᵀR − I‖ (Frobenius) and on the bottom row of T; in [1e-15, 1].
    #[arg(long, default_value_t = 1e-6, value_parser = parse_tolerance,
          allow_hyphen_values = true)]
    pub(crate) tolerance: f64,
}

/// Options of `export-mission`.
#[derive(Debug, Clone, ClapArgs)]
pub(crate) struct ExportMissionArgs {
    /// Output directory (created if missing): itokawa-sc.oem, itokawa-att.aem,
    /// itokawa-sun.oem, itokawa.csv, each written atomically and named on stdout.
    #[arg(long, short, value_name = "DIR")]
    pub(crate) out: PathBuf,
}

/// Options of `completions`.
#[derive(Debug, Clone, ClapArgs)]
#[command(after_help = "\
Install, e.g.: raffaello-map completions bash -o ~/.local/share/bash-completion/completions/raffaello-map
               raffaello-map completions zsh -o ~/.zfunc/_raffaello-map
               raffaello-map completions fish -o ~/.config/fish/completions/raffaello-map.fish")]
pub(crate) struct CompletionsArgs {
    /// The shell to complete in.
    #[arg(value_name = "SHELL", value_enum)]
    pub(crate) shell: clap_complete::Shell,
    /// Write the script to FILE instead of standard output (atomically).
    #[arg(long, short, value_name = "FILE")]
    pub(crate) out: Option<PathBuf>,
}

/// Options of `man`.
#[derive(Debug, Clone, ClapArgs)]
#[command(after_help = "\
Read it with: raffaello-map man | man -l -
Install, e.g.: raffaello-map man -o ~/.local/share/man/man1")]
pub(crate) struct ManArgs {
    /// Write every page into DIR (created if missing): raffaello-map.1 and one
    /// raffaello-map-SUBCOMMAND.1 per subcommand, each atomically, named on stdout. Without
    /// it, the main page goes to standard output.
    #[arg(long, short, value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_subcommand_is_map_with_defaults() {
        let a = Args::try_parse_from(["raffaello-map"]).unwrap();
        assert!(a.command.is_none());
        assert_eq!(a.map.out, PathBuf::from(DEFAULT_PLAN));
        assert_eq!(a.map.leg_gap, 10.0);
    }

    #[test]
    fn controller_and_goals_default_and_combined_needs_motoros2() {
        let a = Args::try_parse_from(["raffaello-map"]).unwrap();
        assert_eq!(a.map.controller, ControllerArg::Ros2Control);
        assert_eq!(a.map.goals, GoalsArg::PerRobot);
        a.check().unwrap();
        let a = Args::try_parse_from([
            "raffaello-map",
            "map",
            "--controller",
            "motoros2",
            "--goals",
            "combined",
        ])
        .unwrap();
        a.check().unwrap();
        let a = Args::try_parse_from(["raffaello-map", "--goals", "combined"]).unwrap();
        let e = a.check().unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--controller motoros2"), "{e}");
    }

    #[test]
    fn the_command_is_consistent() {
        use clap::CommandFactory;
        Args::command().debug_assert();
    }

    #[test]
    fn every_writer_takes_dash_o_out_and_every_command_a_version() {
        use clap::CommandFactory;
        let cmd = Args::command();
        let out = |c: &clap::Command| {
            c.get_arguments()
                .find(|a| a.get_id() == "out")
                .map(|a| (a.get_short(), a.get_long().map(String::from)))
        };
        let want = Some((Some('o'), Some("out".to_string())));
        assert_eq!(out(&cmd), want, "map options at the top level");
        let mut writers = Vec::new();
        for sub in cmd.get_subcommands() {
            if let Some(o) = out(sub) {
                assert_eq!(Some(o), want, "{}", sub.get_name());
                writers.push(sub.get_name().to_string());
            }
            let e =
                Args::try_parse_from(["raffaello-map", sub.get_name(), "--version"]).unwrap_err();
            assert_eq!(
                e.kind(),
                clap::error::ErrorKind::DisplayVersion,
                "{}",
                sub.get_name()
            );
        }
        assert_eq!(
            writers,
            [
                "map",
                "facility",
                "urdf",
                "report",
                "export-mission",
                "completions",
                "man"
            ]
        );
    }

    #[test]
    fn scales_parse_as_fraction_or_decimal() {
        assert_eq!(parse_time_scale("1/2000").unwrap().0, 0.0005);
        assert_eq!(parse_time_scale("0.0005").unwrap().0, 0.0005);
        assert!(parse_time_scale("0").is_err());
        assert!(parse_time_scale("1/0").is_err());
        assert!(parse_time_scale("-1").is_err());
        assert!(parse_time_scale("abc").is_err());
        let a = Args::try_parse_from(["raffaello-map", "map", "--length-scale", "1/1000"]).unwrap();
        match a.command {
            Some(Command::Map(m)) => {
                assert_eq!(m.input.length_scale, Some(LengthScaleArg::Fixed(0.001)))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn oem_needs_aem_and_sun_and_conflicts_with_csv() {
        assert!(Args::try_parse_from(["raffaello-map", "--oem", "a.oem"]).is_err());
        assert!(Args::try_parse_from([
            "raffaello-map",
            "--oem",
            "a",
            "--aem",
            "b",
            "--sun-oem",
            "c"
        ])
        .is_ok());
        assert!(Args::try_parse_from(["raffaello-map", "--csv", "m.csv", "--oem", "a"]).is_err());
        assert!(Args::try_parse_from([
            "raffaello-map",
            "--time-scale",
            "1/60",
            "--leg-duration",
            "60"
        ])
        .is_err());
    }

    #[test]
    fn subcommands_parse() {
        let a = Args::try_parse_from([
            "raffaello-map",
            "verify",
            "p.mcap",
            "--controller-rate",
            "500",
        ])
        .unwrap();
        match a.command {
            Some(Command::Verify(v)) => {
                assert_eq!(v.controller_rate, 500.0);
                assert_eq!(v.plan, PathBuf::from("p.mcap"));
            }
            other => panic!("{other:?}"),
        }
        let a =
            Args::try_parse_from(["raffaello-map", "ik", "--all", "--branch", "b-minus"]).unwrap();
        match a.command {
            Some(Command::Ik(i)) => {
                assert!(i.all);
                assert_eq!(i.branch, BranchArg::BMinus);
            }
            other => panic!("{other:?}"),
        }
        assert!(Args::try_parse_from(["raffaello-map", "--threads", "0"]).is_err());
    }

    #[test]
    fn numeric_flags_are_range_checked_and_may_be_negative() {
        let err = |args: &[&str]| {
            let mut v = vec!["raffaello-map"];
            v.extend_from_slice(args);
            Args::try_parse_from(v).unwrap_err().to_string()
        };
        for (args, needle) in [
            (
                &["--controller-rate", "1e9"][..],
                "must be in [1, 1e4] Hz, got 1e9",
            ),
            (&["--controller-rate", "0.5"][..], "got 0.5"),
            (&["--leg-gap", "-1"][..], "must be in [0, 1e6] s, got -1"),
            (&["--leg-gap", "1e10"][..], "got 1e10"),
            (&["--leg-duration", "1e7"][..], "must be in [0.001, 1e6] s"),
            (&["--time-scale", "1e6"][..], "must be in [1e-6, 1000]"),
            (&["--time-scale", "-1/60"][..], "must be in [1e-6, 1000]"),
            (&["--length-scale", "2"][..], "must be in [1e-9, 1]"),
            (&["--threads", "-3"][..], "1..=65535"),
            (&["--controller-rate", "-2.5e2"][..], "got -250"),
        ] {
            let e = err(args);
            assert!(e.contains(args[0]), "{args:?}: {e}");
            assert!(e.contains(needle), "{args:?}: {e}");
        }
        let a = Args::try_parse_from([
            "raffaello-map",
            "--leg-gap",
            "0",
            "--controller-rate",
            "1e4",
        ])
        .unwrap();
        assert_eq!((a.map.leg_gap, a.map.controller_rate), (0.0, 1e4));
        let e = err(&["verify", "p.mcap", "--controller-rate", "-5"]);
        assert!(
            e.contains("--controller-rate") && e.contains("got -5"),
            "{e}"
        );
        let e = err(&["ik", "--tolerance", "-1e-6"]);
        assert!(e.contains("--tolerance") && e.contains("got -1e-6"), "{e}");
    }
}
