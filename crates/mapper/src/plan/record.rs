//! The run record: what a plan was made from and how, stored as one JSON document in the
//! plan's `run` metadata (key `record`) and read back with serde.

use serde::{Deserialize, Serialize};

use super::{GoalSettings, InputRecord};
use crate::envelope::EnvelopeSettings;
use crate::optimise::legs::{LegStatus, SolveSettings};
use crate::preprocess::PreprocessSettings;

/// Version of the [`RunRecord`] layout. A plan with another version (or none: plans written
/// before the record was typed) is refused by [`read`](super::read) with a message that says
/// so. Version 2: goals with ramps, shaped per controller ([`RunRecord::goals`]).
pub const RUN_RECORD_FORMAT: u32 = 2;

/// Everything about a run that is not a leg: the tool, its inputs, the settings, the gap
/// between legs and the pieces left out.
///
/// Thread counts and timings are not part of it: the plan bytes are the same for any
/// `threads` (`solve.threads` is always `None` here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Layout version, [`RUN_RECORD_FORMAT`].
    pub format: u32,
    /// Tool name and version, e.g. `raffaello-map 0.1.0`.
    pub tool: String,
    /// Input files of the run (role, name, SHA-256).
    pub inputs: Vec<InputRecord>,
    /// The mission mapped.
    pub mission: MissionRecord,
    /// Pre-processing settings (δ_L, δ_T mode, manoeuvre threshold, overlap).
    pub preprocess: PreprocessSettings,
    /// Solver settings.
    pub solve: SolveSettings,
    /// Hosting-envelope settings.
    #[serde(default)]
    pub envelope: EnvelopeSettings,
    /// Pause between legs in facility time, s (≥ 0): from the last sample of a leg to the first
    /// of the next. The ramp-out of the one and the ramp-in of the other lie in it.
    pub leg_gap_s: f64,
    /// The leg gap asked for, when the ramps needed a longer one ([`RunRecord::leg_gap_s`]
    /// then is the grown gap). Absent when the gap is as asked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_gap_requested_s: Option<f64>,
    /// The controller the goals are shaped for and how they are cut.
    #[serde(default)]
    pub goals: GoalSettings,
    /// Pieces of the mission left out of the plan, in mission order.
    pub skipped: Vec<SkippedPiece>,
    /// The lamp pose, when a search chose it ([`crate::lamp::search`]; the facility record
    /// of the plan holds the lamp as used either way). Absent in plans of a run that kept the
    /// facility's lamp, and in plans written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lamp: Option<LampRecord>,
}

/// The lamp pose a search chose, and how much of the mission it hosts against the facility's
/// own lamp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampRecord {
    /// How it was chosen (`"--lamp auto"`: [`crate::lamp::search`]).
    pub chosen_by: String,
    /// Aperture centre in {G}, m.
    pub position_m: [f64; 3],
    /// Beam azimuth, degrees.
    pub azimuth_deg: f64,
    /// Beam elevation, degrees.
    pub elevation_deg: f64,
    /// Samples of the mission.
    pub mission_samples: usize,
    /// Mission samples hostable with this lamp.
    pub hostable: usize,
    /// Mission samples hostable with the facility file's lamp.
    pub baseline_hostable: usize,
}

/// The mission of a run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionRecord {
    /// Mission name.
    pub name: String,
    /// Epoch of its first sample (as the mission states it).
    pub epoch0: String,
    /// Number of mission samples.
    pub samples: usize,
}

/// A piece of the mission left out of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkippedPiece {
    /// Piece label (`"3.1"`).
    pub label: String,
    /// Mission sample range `[first, last]`.
    pub mission_range: [usize; 2],
    /// Its final status.
    pub status: LegStatus,
    /// Why it is left out, in words.
    pub reason: String,
}
