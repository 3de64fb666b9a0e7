//! Lamp placement for a whole mission: [`search`] picks the lamp pose of the facility's
//! [`LampRegion`] that hosts the most of the mission (thesis sec. 2.3.3 leaves the lamp out
//! of the optimisation as an outer loop over all legs; the hosting envelope makes that loop
//! cheap).
//!
//! # Objective
//!
//! A pose is better when its hosting envelope ([`crate::envelope`]) calls more mission
//! samples hostable; among equally hostable poses, when [`run::map`] maps more mission
//! samples; then when the summed cost of the pieces in the plan is lower. The legs do not
//! depend on the lamp (it enters through the facility only), so the mission is pre-processed
//! once.
//!
//! # Method
//!
//! 1. **Cheap stage.** The envelope on a deterministic subsample of the leg samples (at most
//!    [`LampSearchSettings::subsample`], evenly spread over the legs in mission order) and on
//!    a coarse grid ([`LampSearchSettings::coarse`]). Its score is the number of hostable
//!    subsampled mission samples, ties broken by the summed violation (largest row) of the
//!    others, then by the order of evaluation.
//! 2. **Start design.** The region's centre, the facility's lamp when it is inside the
//!    region, and [`LampSearchSettings::starts`] points of a Halton sequence over the
//!    region's five coordinates (x, y, height, azimuth, elevation, each scaled to [0, 1]).
//! 3. **Pattern search.** From each of the best [`LampSearchSettings::seeds`] starts: poll ±
//!    the step along each coordinate, move to the best poll that improves the score, halve the
//!    step when none does, stop below [`LampSearchSettings::min_step`].
//! 4. **Shortlist.** The best [`LampSearchSettings::shortlist`] distinct poses get the full
//!    envelope (every leg sample, [`MapSettings::envelope`]); the best
//!    [`LampSearchSettings::finalists`] of them by full hostable share are mapped with
//!    [`run::map`] and ranked by hostable share, mapped share, summed cost.
//!
//! The facility's lamp is always evaluated in full (envelope and map) as the baseline the
//! choice is compared with; when it lies inside the region it takes part in the shortlist,
//! so the chosen pose hosts at least as much as it. A lamp outside the region is reported
//! but never chosen.
//!
//! Every choice depends on scores and candidate order only (no timing, no thread-dependent
//! order), and each score is the same for any thread count, so the result is identical for
//! any [`crate::optimise::legs::SolveSettings::threads`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::envelope::{self, Envelope, EnvelopeError, EnvelopeSettings};
use crate::facility::{Facility, FacilityError, Lamp, LampRegion};
use crate::leg::Leg;
use crate::mission::Mission;
use crate::preprocess;
use crate::run::{self, EnvelopeRun, MapRun, MapSettings, RunError};

/// Settings of [`search`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LampSearchSettings {
    /// Most leg samples in the cheap stage (default 1,500).
    pub subsample: usize,
    /// Envelope grid of the cheap stage (default 12 × 4 cells, no refinement).
    pub coarse: EnvelopeSettings,
    /// Halton points of the start design besides the centre and the facility's lamp
    /// (default 120: the hosted share is multimodal in the pose; with 40, a 12-hour orbit the
    /// facility's lamp cannot host at all was left with nothing hostable, with 120 the search
    /// hosts 34 of its 73 samples where the best of a 243-pose grid hosts 8).
    pub starts: usize,
    /// Starts the pattern search runs from (default 2).
    pub seeds: usize,
    /// First step of the pattern search, in unit coordinates (default 0.25).
    pub step: f64,
    /// Smallest step (default 1/64).
    pub min_step: f64,
    /// Poses that get the full envelope (default 4).
    pub shortlist: usize,
    /// Poses mapped with [`run::map`] (default 2).
    pub finalists: usize,
}

impl Default for LampSearchSettings {
    fn default() -> Self {
        LampSearchSettings {
            subsample: 1500,
            coarse: EnvelopeSettings {
                x1_cells: 12,
                x3_cells: 4,
                refine: false,
                block: 16,
                ..EnvelopeSettings::default()
            },
            starts: 120,
            seeds: 2,
            step: 0.25,
            min_step: 1.0 / 64.0,
            shortlist: 4,
            finalists: 2,
        }
    }
}

impl LampSearchSettings {
    /// Checks every value.
    ///
    /// # Errors
    ///
    /// [`LampSearchError::Settings`] naming the value.
    pub fn validate(&self) -> Result<(), LampSearchError> {
        let bad = |what: &str| Err(LampSearchError::Settings(what.to_owned()));
        if self.subsample == 0 {
            return bad("subsample must be ≥ 1");
        }
        if self.seeds == 0 || self.shortlist == 0 || self.finalists == 0 {
            return bad("seeds, shortlist and finalists must be ≥ 1");
        }
        if !(self.step.is_finite() && self.min_step.is_finite())
            || self.min_step <= 0.0
            || self.step < self.min_step
        {
            return bad("steps must be finite with 0 < min_step ≤ step");
        }
        Ok(())
    }
}

/// Errors of [`search`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LampSearchError {
    /// The facility declares no `[lamp_region]`.
    #[error(
        "the facility has no [lamp_region] table: say where the lamp may go (see \
         `raffaello-map facility`) to search for its pose"
    )]
    NoRegion,
    /// Invalid search settings.
    #[error("invalid lamp search settings: {0}")]
    Settings(String),
    /// The run cannot start (settings, facility at the run's scale, mission).
    #[error(transparent)]
    Run(#[from] RunError),
    /// An envelope could not be computed.
    #[error("hosting envelope: {0}")]
    Envelope(#[from] EnvelopeError),
    /// A pose of the region makes the facility invalid.
    #[error("a lamp pose of the region: {0}")]
    Facility(#[from] FacilityError),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(String),
}

/// A lamp pose: where the aperture is and where the beam points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampPose {
    /// Aperture centre in {G}, m.
    pub position_m: [f64; 3],
    /// Beam azimuth, degrees ([`Lamp::azimuth_deg`]).
    pub azimuth_deg: f64,
    /// Beam elevation, degrees ([`Lamp::elevation_deg`]).
    pub elevation_deg: f64,
    /// Unit beam in {G}.
    pub beam: [f64; 3],
}

impl LampPose {
    /// The pose of `lamp`.
    pub fn of(lamp: &Lamp) -> LampPose {
        LampPose {
            position_m: lamp.position_m,
            azimuth_deg: lamp.azimuth_deg(),
            elevation_deg: lamp.elevation_deg(),
            beam: lamp.beam,
        }
    }

    /// The pose as `[x, y, z, azimuth_deg, elevation_deg]`.
    fn vector(&self) -> [f64; 5] {
        let p = self.position_m;
        [p[0], p[1], p[2], self.azimuth_deg, self.elevation_deg]
    }
}

/// How well a lamp pose hosts and maps the mission.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampScore {
    /// The pose.
    pub pose: LampPose,
    /// Samples of the mission.
    pub mission_samples: usize,
    /// Mission samples its full envelope calls hostable.
    pub hostable: usize,
    /// Mission samples its plan maps.
    pub mapped: usize,
    /// Summed cost of the pieces in its plan.
    pub cost: f64,
}

impl LampScore {
    /// Hostable share of the mission samples.
    pub fn hostable_share(&self) -> f64 {
        self.hostable as f64 / self.mission_samples.max(1) as f64
    }

    /// Mapped share of the mission samples.
    pub fn mapped_share(&self) -> f64 {
        self.mapped as f64 / self.mission_samples.max(1) as f64
    }
}

/// What the search spent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampEvaluations {
    /// Cheap (subsampled, coarse) envelopes.
    pub coarse: usize,
    /// Leg samples in each cheap envelope.
    pub coarse_samples: usize,
    /// Full envelopes.
    pub envelopes: usize,
    /// Full runs of [`run::map`].
    pub maps: usize,
}

/// The result of [`search`]: the pose chosen, the facility with it, how it and the facility's
/// own lamp (the baseline) score, and what the search spent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampChoice {
    /// The pose chosen, with its full scores (envelope and [`run::map`]).
    pub chosen: LampScore,
    /// The facility's lamp as given, scored the same way.
    pub baseline: LampScore,
    /// Whether the baseline lamp is inside the region (and so was a candidate: then
    /// `chosen` ranks at least as high as `baseline`).
    pub baseline_in_region: bool,
    /// The facility searched, its lamp moved to the chosen pose (body, stand and everything
    /// else as given; the mock-up at the facility's own scale). [`Facility::to_toml`] writes
    /// it as a facility file.
    pub facility: Facility,
    /// Evaluations spent.
    pub evaluations: LampEvaluations,
}

/// A candidate's score in the cheap stage: hostable subsampled samples (more is better), the
/// summed violation of the others (less is better).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cheap {
    hostable: usize,
    violation: f64,
}

impl Cheap {
    /// Whether `self` is strictly better than `other`.
    fn better(&self, other: &Cheap) -> bool {
        self.hostable > other.hostable
            || (self.hostable == other.hostable && self.violation < other.violation)
    }
}

/// The cheap stage: the subsampled legs, the facility at the run's scale, and every score
/// computed so far (by unit coordinates, in evaluation order).
struct Stage<'a> {
    mission: &'a Mission,
    facility: &'a Facility,
    region: LampRegion,
    legs: Vec<Leg>,
    selected: Vec<bool>,
    coarse: EnvelopeSettings,
    seen: BTreeMap<[i64; 5], usize>,
    scored: Vec<([f64; 5], Cheap)>,
}

/// Largest violation counted per sample in the cheap score, so an unreachable sample does not
/// swamp the sum.
const VIOLATION_CAP: f64 = 1e3;

impl Stage<'_> {
    /// The cheap score at unit coordinates `u` (clamped to the region), computed once.
    fn score(&mut self, u: [f64; 5]) -> Result<(usize, Cheap), LampSearchError> {
        let u = u.map(|v| v.clamp(0.0, 1.0));
        let key = u.map(|v| (v * f64::from(1 << 20)).round() as i64);
        if let Some(&i) = self.seen.get(&key) {
            return Ok((i, self.scored[i].1));
        }
        let f = with_pose(self.facility, self.region.at(u));
        let cheap = match f.validate() {
            Err(_) => Cheap {
                hostable: 0,
                violation: f64::INFINITY,
            },
            Ok(()) => {
                let e = envelope::envelope(self.mission, &self.legs, &f, &self.coarse)?;
                self.cheap(&e)
            }
        };
        let i = self.scored.len();
        self.scored.push((u, cheap));
        self.seen.insert(key, i);
        Ok((i, cheap))
    }

    /// The cheap score of a subsampled envelope.
    fn cheap(&self, e: &Envelope) -> Cheap {
        let mut out = Cheap {
            hostable: 0,
            violation: 0.0,
        };
        for (m, _) in e.mission.iter().zip(&self.selected).filter(|(_, &s)| s) {
            if m.hostable {
                out.hostable += 1;
            } else {
                out.violation += m.worst.clamp(0.0, VIOLATION_CAP);
            }
        }
        out
    }

    /// Pattern search from `u`; every point it polls is scored (and so ranked).
    fn pattern(
        &mut self,
        mut u: [f64; 5],
        settings: &LampSearchSettings,
    ) -> Result<(), LampSearchError> {
        let (_, mut best) = self.score(u)?;
        let widths = self.region.ranges().map(|r| r[1] - r[0]);
        let mut step = settings.step;
        while step >= settings.min_step {
            let mut moved: Option<([f64; 5], Cheap)> = None;
            for k in (0..5).filter(|&k| widths[k] > 0.0) {
                for sign in [-1.0, 1.0] {
                    let mut v = u;
                    v[k] = (v[k] + sign * step).clamp(0.0, 1.0);
                    if v[k] == u[k] {
                        continue;
                    }
                    let (_, s) = self.score(v)?;
                    let incumbent = moved.map_or(best, |(_, m)| m);
                    if s.better(&incumbent) {
                        moved = Some((v, s));
                    }
                }
            }
            match moved {
                Some((v, s)) => {
                    u = v;
                    best = s;
                }
                None => step *= 0.5,
            }
        }
        Ok(())
    }

    /// The cheap stage from start to end: the start design (the centre, `baseline` when
    /// given, the Halton points), the pattern searches from the best starts, and the best
    /// distinct poses of all scored, as `[x, y, z, azimuth_deg, elevation_deg]`.
    fn shortlist(
        &mut self,
        baseline: Option<[f64; 5]>,
        settings: &LampSearchSettings,
    ) -> Result<Vec<[f64; 5]>, LampSearchError> {
        self.score([0.5; 5])?;
        if let Some(pose) = baseline {
            self.score(self.region.unit(pose))?;
        }
        for n in 1..=settings.starts {
            self.score(halton(n))?;
        }
        let starts: Vec<[f64; 5]> = self
            .ranking()
            .into_iter()
            .take(settings.seeds)
            .map(|i| self.scored[i].0)
            .collect();
        for u in starts {
            self.pattern(u, settings)?;
        }
        Ok(self
            .ranking()
            .into_iter()
            .take(settings.shortlist)
            .map(|i| self.region.at(self.scored[i].0))
            .collect())
    }

    /// Indices of the scored points, best first (ties by evaluation order).
    fn ranking(&self) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.scored.len()).collect();
        idx.sort_by(|&a, &b| {
            let (sa, sb) = (self.scored[a].1, self.scored[b].1);
            sb.hostable
                .cmp(&sa.hostable)
                .then(sa.violation.total_cmp(&sb.violation))
                .then(a.cmp(&b))
        });
        idx
    }
}

/// `facility` with the lamp at `pose` (`[x, y, z, azimuth_deg, elevation_deg]`).
fn with_pose(facility: &Facility, pose: [f64; 5]) -> Facility {
    let mut f = facility.clone();
    f.lamp = f
        .lamp
        .with_pose([pose[0], pose[1], pose[2]], pose[3], pose[4]);
    f
}

/// The legs with at most `max` of their samples in all, every k-th leg sample counted over
/// the legs in order, and which mission samples they hold.
fn subsample(mission: &Mission, legs: &[Leg], max: usize) -> (Vec<Leg>, Vec<bool>) {
    let total: usize = legs.iter().map(|l| l.samples.len()).sum();
    let stride = total.div_ceil(max).max(1);
    let mut selected = vec![false; mission.samples.len()];
    let mut out = Vec::new();
    let mut g = 0;
    for leg in legs {
        let mut sub = leg.clone();
        sub.samples.clear();
        for s in &leg.samples {
            if g % stride == 0 {
                sub.samples.push(*s);
                if let Some(m) = selected.get_mut(s.mission_index) {
                    *m = true;
                }
            }
            g += 1;
        }
        if !sub.samples.is_empty() {
            out.push(sub);
        }
    }
    (out, selected)
}

/// Point `n` (from 1) of the Halton sequence in bases 2, 3, 5, 7, 11.
fn halton(n: usize) -> [f64; 5] {
    const BASES: [usize; 5] = [2, 3, 5, 7, 11];
    BASES.map(|b| {
        let (mut f, mut r, mut i) = (1.0, 0.0, n);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    })
}

/// The lamp pose of `facility`'s [`LampRegion`] that hosts the most of `mission` at
/// `settings` (length scale, pre-processing, envelope, solver, threads), with the facility's
/// own lamp as the baseline. See the module docs for the objective and the method.
///
/// # Errors
///
/// [`LampSearchError::NoRegion`] without a region, [`LampSearchError::Settings`] for bad
/// search settings, and the errors of [`run::map`] and [`envelope::envelope`].
///
/// # Performance
///
/// About `coarse` cheap envelopes of `coarse_samples` leg samples, `envelopes` full
/// envelopes and `maps` runs of [`run::map`] ([`LampEvaluations`]); time it with
/// `cargo run --release -p raffaello-mapper --example lamp_search -- seventy-days`.
pub fn search(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    search: &LampSearchSettings,
) -> Result<LampChoice, LampSearchError> {
    search_mapped(mission, facility, settings, search).map(|(choice, _)| choice)
}

/// [`search`], and the run of [`run::map`] that scored the chosen pose: the run a caller
/// mapping `mission` in [`LampChoice::facility`] at `settings` would get (equal to it, on any
/// thread count), so that caller need not map it again.
///
/// # Errors
///
/// Those of [`search`].
pub fn search_mapped(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    search: &LampSearchSettings,
) -> Result<(LampChoice, MapRun), LampSearchError> {
    search.validate()?;
    settings.validate()?;
    let region = facility.lamp_region.ok_or(LampSearchError::NoRegion)?;
    let work = || search_in_pool(mission, facility, region, settings, search);
    match settings.solve.threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| LampSearchError::Threads(e.to_string()))?
            .install(work),
    }
}

/// [`search`] on the current thread pool.
fn search_in_pool(
    mission: &Mission,
    facility: &Facility,
    region: LampRegion,
    settings: &MapSettings,
    search: &LampSearchSettings,
) -> Result<(LampChoice, MapRun), LampSearchError> {
    let scaled = run::facility_at_length_scale(facility, settings.preprocess.length_scale)?;
    let legs = preprocess::legs(mission, &settings.preprocess).map_err(RunError::from)?;
    if legs.is_empty() {
        return Err(RunError::NoLegs.into());
    }
    // Every envelope and map runs on the pool `search` installed.
    let mut in_pool = settings.clone();
    in_pool.solve.threads = None;
    let (sub, selected) = subsample(mission, &legs, search.subsample);
    let mut stage = Stage {
        mission,
        facility: &scaled,
        region,
        coarse: EnvelopeSettings {
            threads: None,
            collision: settings.solve.collision,
            ..search.coarse
        },
        legs: sub,
        selected,
        seen: BTreeMap::new(),
        scored: Vec::new(),
    };
    let baseline_in_region = region.contains(&facility.lamp);
    let baseline_pose = LampPose::of(&facility.lamp).vector();
    let mut shortlist = stage.shortlist(baseline_in_region.then_some(baseline_pose), search)?;
    if baseline_in_region && !shortlist.contains(&baseline_pose) {
        shortlist.push(baseline_pose);
    }
    let mut evaluations = LampEvaluations {
        coarse: stage.scored.len(),
        coarse_samples: stage.legs.iter().map(|l| l.samples.len()).sum(),
        ..LampEvaluations::default()
    };
    let full = Full {
        mission,
        settings: &in_pool,
    };
    // The facility with its lamp at `pose`: the facility itself at its own lamp's pose (so
    // the baseline is scored on exactly the lamp it has).
    let at = |pose: [f64; 5]| {
        if pose == baseline_pose {
            facility.clone()
        } else {
            with_pose(facility, pose)
        }
    };
    // Full envelopes of the shortlist, best hostable first (ties: shortlist order); each is
    // kept for the map of its pose.
    let mut hosted: Vec<(usize, [f64; 5], EnvelopeRun)> = Vec::new();
    for pose in &shortlist {
        let run = full.envelope(&at(*pose))?;
        hosted.push((run.envelope.hostable(), *pose, run));
        evaluations.envelopes += 1;
    }
    hosted.sort_by_key(|h| std::cmp::Reverse(h.0));
    // Maps of the finalists. A finalist hosting fewer samples than the first cannot rank
    // before it (a plan maps hostable samples only), so it is not mapped.
    let top = hosted.first().map_or(0, |h| h.0);
    // Each finalist's envelope is moved into its map; the maps are kept until the choice.
    let finalists = hosted
        .iter()
        .take(search.finalists)
        .filter(|h| h.0 >= top)
        .count();
    let mut scores: Vec<([f64; 5], LampScore, MapRun)> = Vec::new();
    for (_, pose, run) in hosted.drain(..finalists) {
        let (score, mapped) = full.score(&at(pose), run)?;
        scores.push((pose, score, mapped));
        evaluations.maps += 1;
    }
    let mut best: Option<usize> = None;
    for (k, (_, s, _)) in scores.iter().enumerate() {
        if best.is_none_or(|b| full_better(s, &scores[b].1)) {
            best = Some(k);
        }
    }
    // The facility's lamp: its finalist's map (`Err`: at that index of `scores`), else a map
    // on its shortlisted envelope, else a run of its own.
    let (baseline, baseline_run) = match scores.iter().position(|(p, _, _)| *p == baseline_pose) {
        Some(k) => (scores[k].1, Err(k)),
        None => {
            evaluations.maps += 1;
            let (s, r) = match hosted.iter().position(|h| h.1 == baseline_pose) {
                Some(k) => full.score(facility, hosted.swap_remove(k).2)?,
                None => full.score(facility, full.envelope(facility)?)?,
            };
            (s, Ok(r))
        }
    };
    // The best finalist, unless the facility's lamp, inside the region, ranks before it.
    let winner = best.filter(|&k| !(baseline_in_region && full_better(&baseline, &scores[k].1)));
    let (chosen, facility, run) = match (winner, baseline_run) {
        (Some(k), _) => {
            let (pose, score, run) = scores.swap_remove(k);
            (score, at(pose), run)
        }
        (None, Ok(run)) => (baseline, facility.clone(), run),
        (None, Err(k)) => (baseline, facility.clone(), scores.swap_remove(k).2),
    };
    let choice = LampChoice {
        chosen,
        baseline,
        baseline_in_region,
        facility,
        evaluations,
    };
    Ok((choice, run))
}

/// Whether `a` ranks strictly before `b`: more hostable, then more mapped, then less cost.
fn full_better(a: &LampScore, b: &LampScore) -> bool {
    (a.hostable, a.mapped) > (b.hostable, b.mapped)
        || ((a.hostable, a.mapped) == (b.hostable, b.mapped) && a.cost < b.cost)
}

/// The full evaluations: the run's settings on the whole mission.
struct Full<'a> {
    mission: &'a Mission,
    settings: &'a MapSettings,
}

impl Full<'_> {
    /// The full envelope of `facility` (its mock-up at any scale: [`run::envelope`] takes the
    /// run's).
    fn envelope(&self, facility: &Facility) -> Result<EnvelopeRun, LampSearchError> {
        facility.validate()?;
        Ok(run::envelope(self.mission, facility, self.settings)?)
    }

    /// The map of `facility` on its envelope `hosted`, and its score.
    fn score(
        &self,
        facility: &Facility,
        hosted: EnvelopeRun,
    ) -> Result<(LampScore, MapRun), LampSearchError> {
        let run: MapRun = run::map_hosted(self.mission, self.settings, hosted, None)?;
        let c = run.coverage();
        let cost = run
            .pieces
            .iter()
            .filter(|p| p.in_plan())
            .map(|p| p.outcome.cost)
            .sum();
        let score = LampScore {
            pose: LampPose::of(&facility.lamp),
            mission_samples: c.mission_samples,
            hostable: c.hostable,
            mapped: c.mapped,
            cost,
        };
        Ok((score, run))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points_are_in_the_unit_cube_and_distinct() {
        let pts: Vec<[f64; 5]> = (1..=40).map(halton).collect();
        assert_eq!(pts[0], [0.5, 1.0 / 3.0, 0.2, 1.0 / 7.0, 1.0 / 11.0]);
        for (i, p) in pts.iter().enumerate() {
            assert!(p.iter().all(|v| (0.0..1.0).contains(v)));
            assert!(pts[..i].iter().all(|q| q != p));
        }
    }

    #[test]
    fn settings_are_checked() {
        LampSearchSettings::default().validate().unwrap();
        for bad in [
            LampSearchSettings {
                subsample: 0,
                ..Default::default()
            },
            LampSearchSettings {
                finalists: 0,
                ..Default::default()
            },
            LampSearchSettings {
                min_step: 0.0,
                ..Default::default()
            },
            LampSearchSettings {
                step: 0.001,
                ..Default::default()
            },
        ] {
            assert!(matches!(bad.validate(), Err(LampSearchError::Settings(_))));
        }
    }
}
