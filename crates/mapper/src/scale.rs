//! The length scale from the hosting envelope: the hostable share of a mission against δ_L
//! ([`scan`]), and the largest δ_L whose share reaches a threshold ([`choose`]).
//!
//! A larger δ_L is a larger mock-up and a more faithful scene, but it also puts the camera
//! farther from the target: past some scale the robots cannot reach the placements the
//! mission needs. A smaller δ_L brings the camera so close that the robots, the mock-up and
//! the lamp's beam collide. The hostable share ([`Envelope::share`](crate::envelope::Envelope::share))
//! is therefore, for a mission of bounded range, high on a band of scales and low on both
//! sides; [`choose`] wants the upper edge of that band.
//!
//! # Candidates
//!
//! - [`Candidates::List`]: the scales of the mock-ups a lab owns. They are tried from the
//!   largest down; the first whose share reaches the threshold is chosen.
//! - [`Candidates::Search`]: δ_L = 1/N on the log-spaced grid [`search_grid`] (N from
//!   [`SEARCH_FROM`] to [`SEARCH_TO`], [`SEARCH_PER_DECADE`] values per decade), tried from
//!   the largest scale down until one passes; then, between that scale and the next larger
//!   one on the grid (which failed), [`SEARCH_BISECTIONS`] bisection steps on N (geometric
//!   mean, rounded to a whole N) move to the largest passing scale the steps reach. The
//!   result is a δ_L of the form 1/N with N whole, and the same for any thread count.
//!
//! Every scale tried is one [`run::envelope`] at the run's settings with that length scale.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::envelope::Binding;
use crate::facility::Facility;
use crate::mission::Mission;
use crate::run::{self, EnvelopeRun, MapSettings, RunError};

/// The share of the mission that [`choose`] wants hostable unless told otherwise.
pub const DEFAULT_MIN_COVERAGE: f64 = 0.95;

/// Reciprocals N of the scales δ_L = 1/N that [`lab_scales`] lists: mock-ups from 1/500 to
/// 1/5000, roughly log-spaced.
pub const LAB_RECIPROCALS: [f64; 7] = [500.0, 700.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0];

/// The largest scale of [`search_grid`]: δ_L = 1/`SEARCH_FROM`.
pub const SEARCH_FROM: f64 = 100.0;
/// The smallest scale of [`search_grid`]: δ_L = 1/`SEARCH_TO`.
pub const SEARCH_TO: f64 = 100_000.0;
/// Values of [`search_grid`] per decade of δ_L.
pub const SEARCH_PER_DECADE: usize = 6;
/// Bisection steps of [`Candidates::Search`] after the grid.
pub const SEARCH_BISECTIONS: usize = 5;

/// Which length scales [`choose`] may pick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Candidates {
    /// The grid [`search_grid`] refined by bisection (see the module docs).
    Search,
    /// These scales only (δ_L values, any order; each in (0, 1]).
    List(Vec<f64>),
}

/// One length scale tried.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScaleRow {
    /// δ_L.
    pub length_scale: f64,
    /// Samples of the mission.
    pub mission_samples: usize,
    /// Mission samples hostable at this scale.
    pub hostable: usize,
    /// `hostable / mission_samples` (0 for an empty mission).
    pub share: f64,
    /// The family that makes the most samples unhostable (`None` when every sample is
    /// hostable).
    pub binding: Option<Binding>,
}

impl ScaleRow {
    fn of(length_scale: f64, hosted: &EnvelopeRun) -> ScaleRow {
        let e = &hosted.envelope;
        ScaleRow {
            length_scale,
            mission_samples: e.mission_samples(),
            hostable: e.hostable(),
            share: e.share(),
            binding: e.bindings().first().map(|(b, _)| *b),
        }
    }
}

/// What [`choose`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleChoice {
    /// The chosen δ_L.
    pub length_scale: f64,
    /// The minimum hostable share asked for.
    pub min_coverage: f64,
    /// Every scale tried, in the order tried.
    pub scanned: Vec<ScaleRow>,
}

/// Errors of [`scan`] and [`choose`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScaleError {
    /// The minimum share is not in (0, 1].
    #[error("minimum coverage must be in (0, 1], is {0}")]
    MinCoverage(f64),
    /// A candidate scale is not in (0, 1].
    #[error("length scale candidate {0} must be in (0, 1]")]
    Candidate(f64),
    /// No candidate was given.
    #[error("no length scale candidate given")]
    NoCandidates,
    /// A run at one of the scales could not start.
    #[error("at length scale {length_scale}: {error}")]
    Run {
        /// δ_L of the run.
        length_scale: f64,
        /// What went wrong.
        error: Box<RunError>,
    },
    /// No candidate's hostable share reaches the minimum.
    #[error(
        "no candidate length scale hosts {:.1} % of the mission: the best, {}, hosts {:.1} %",
        100.0 * min_coverage,
        best.length_scale,
        100.0 * best.share
    )]
    NotReached {
        /// The minimum share asked for.
        min_coverage: f64,
        /// The scale with the largest share (the largest such scale on ties).
        best: ScaleRow,
        /// Every scale tried, in the order tried.
        scanned: Vec<ScaleRow>,
    },
}

/// The scales the lab's mock-ups may have: [`LAB_RECIPROCALS`] and the facility's own
/// mock-up scale, largest first, without repeats.
pub fn lab_scales(facility: &Facility) -> Vec<f64> {
    let mut v: Vec<f64> = LAB_RECIPROCALS.iter().map(|n| 1.0 / n).collect();
    v.push(facility.mockup.delta_l);
    descending_unique(v)
}

/// The grid of [`Candidates::Search`] as reciprocals N (δ_L = 1/N), increasing N: whole
/// numbers, log-spaced from [`SEARCH_FROM`] to [`SEARCH_TO`].
pub fn search_grid() -> Vec<f64> {
    let decades = (SEARCH_TO / SEARCH_FROM).log10();
    let steps = (decades * SEARCH_PER_DECADE as f64).round() as usize;
    let mut v: Vec<f64> = (0..=steps)
        .map(|k| (SEARCH_FROM * 10f64.powf(k as f64 / SEARCH_PER_DECADE as f64)).round())
        .collect();
    v.dedup();
    v
}

/// `v` sorted largest first, values within 1e-9 (relative) of the previous one dropped.
fn descending_unique(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(|a, b| b.total_cmp(a));
    v.dedup_by(|b, a| (*a - *b).abs() <= 1e-9 * a.abs());
    v
}

fn check_scale(s: f64) -> Result<f64, ScaleError> {
    if s.is_finite() && s > 0.0 && s <= 1.0 {
        Ok(s)
    } else {
        Err(ScaleError::Candidate(s))
    }
}

/// The envelope at `settings` with the length scale `length_scale`.
fn envelope_at(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    length_scale: f64,
) -> Result<EnvelopeRun, ScaleError> {
    let mut s = settings.clone();
    s.preprocess.length_scale = length_scale;
    run::envelope(mission, facility, &s).map_err(|error| ScaleError::Run {
        length_scale,
        error: Box::new(error),
    })
}

/// The hostable share of `mission` in `facility` at each of `scales` (in that order), the
/// other settings as in `settings`.
///
/// # Errors
///
/// [`ScaleError::Candidate`] for a scale outside (0, 1]; [`ScaleError::Run`] when a run
/// cannot start at a scale (invalid settings, a facility invalid at that scale, a mission the
/// pre-processing refuses).
pub fn scan(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    scales: &[f64],
) -> Result<Vec<ScaleRow>, ScaleError> {
    scales
        .iter()
        .map(|&s| {
            let s = check_scale(s)?;
            Ok(ScaleRow::of(
                s,
                &envelope_at(mission, facility, settings, s)?,
            ))
        })
        .collect()
}

/// The scales tried so far and the best passing one.
struct Trial<'a> {
    mission: &'a Mission,
    facility: &'a Facility,
    settings: &'a MapSettings,
    min_coverage: f64,
    scanned: Vec<ScaleRow>,
    /// The largest passing scale tried, with its envelope.
    best: Option<(f64, EnvelopeRun)>,
}

impl Trial<'_> {
    /// Try `s`; whether its share reaches the minimum.
    fn passes(&mut self, s: f64) -> Result<bool, ScaleError> {
        let hosted = envelope_at(self.mission, self.facility, self.settings, s)?;
        let row = ScaleRow::of(s, &hosted);
        tracing::info!(
            "length scale {s:.4e} (1/{:.0}): {} of {} mission samples hostable",
            1.0 / s,
            row.hostable,
            row.mission_samples
        );
        self.scanned.push(row);
        let pass = row.hostable > 0 && row.share >= self.min_coverage;
        if pass && self.best.as_ref().is_none_or(|(b, _)| s > *b) {
            self.best = Some((s, hosted));
        }
        Ok(pass)
    }

    fn finish(self) -> Result<(ScaleChoice, EnvelopeRun), ScaleError> {
        match self.best {
            Some((length_scale, hosted)) => Ok((
                ScaleChoice {
                    length_scale,
                    min_coverage: self.min_coverage,
                    scanned: self.scanned,
                },
                hosted,
            )),
            None => {
                let mut best = self.scanned[0];
                for r in &self.scanned[1..] {
                    let better = r.share > best.share
                        || (r.share == best.share && r.length_scale > best.length_scale);
                    if better {
                        best = *r;
                    }
                }
                Err(ScaleError::NotReached {
                    min_coverage: self.min_coverage,
                    best,
                    scanned: self.scanned,
                })
            }
        }
    }
}

/// The largest length scale among `candidates` at which at least `min_coverage` of the
/// mission's samples are hostable (see the module docs for the order scales are tried in);
/// the other settings as in `settings`; with the envelope at the chosen scale (what
/// [`run::envelope`] returns at `settings` with that length scale), so that a caller need not
/// compute it again.
///
/// # Errors
///
/// [`ScaleError::MinCoverage`] for a minimum outside (0, 1]; [`ScaleError::NoCandidates`],
/// [`ScaleError::Candidate`] for a bad list; [`ScaleError::Run`] as in [`scan`];
/// [`ScaleError::NotReached`] when no scale tried reaches the minimum, with the best share.
pub fn choose(
    mission: &Mission,
    facility: &Facility,
    settings: &MapSettings,
    candidates: &Candidates,
    min_coverage: f64,
) -> Result<(ScaleChoice, EnvelopeRun), ScaleError> {
    if !(min_coverage > 0.0 && min_coverage <= 1.0) {
        return Err(ScaleError::MinCoverage(min_coverage));
    }
    let mut trial = Trial {
        mission,
        facility,
        settings,
        min_coverage,
        scanned: Vec::new(),
        best: None,
    };
    match candidates {
        Candidates::List(list) => {
            if list.is_empty() {
                return Err(ScaleError::NoCandidates);
            }
            let list = list
                .iter()
                .map(|&s| check_scale(s))
                .collect::<Result<Vec<_>, _>>()?;
            for s in descending_unique(list) {
                if trial.passes(s)? {
                    break;
                }
            }
        }
        Candidates::Search => search(&mut trial)?,
    }
    trial.finish()
}

/// [`Candidates::Search`]: the grid from the largest scale down, then bisection on N.
fn search(trial: &mut Trial<'_>) -> Result<(), ScaleError> {
    let grid = search_grid();
    let mut first_pass = None;
    for (k, &n) in grid.iter().enumerate() {
        if trial.passes(1.0 / n)? {
            first_pass = Some(k);
            break;
        }
    }
    let Some(k) = first_pass.filter(|&k| k > 0) else {
        return Ok(());
    };
    // grid[k - 1] (a larger scale) failed, grid[k] passed: bisect on N between them.
    let (mut fail, mut pass) = (grid[k - 1], grid[k]);
    for _ in 0..SEARCH_BISECTIONS {
        let mid = (fail * pass).sqrt().round();
        if mid <= fail || mid >= pass {
            break;
        }
        if trial.passes(1.0 / mid)? {
            pass = mid;
        } else {
            fail = mid;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_grid_is_whole_log_spaced_and_spans_the_stated_range() {
        let g = search_grid();
        assert_eq!(g.first(), Some(&SEARCH_FROM));
        assert_eq!(g.last(), Some(&SEARCH_TO));
        assert_eq!(g.len(), 3 * SEARCH_PER_DECADE + 1);
        for w in g.windows(2) {
            let r = w[1] / w[0];
            assert!((r - 10f64.powf(1.0 / 6.0)).abs() < 0.01, "{w:?}");
        }
        assert!(g.iter().all(|n| n.fract() == 0.0));
    }

    #[test]
    fn lab_scales_hold_the_facilitys_own_once_largest_first() {
        let f = Facility::raffaello();
        let v = lab_scales(&f);
        assert!(v.windows(2).all(|w| w[0] > w[1]), "{v:?}");
        assert_eq!(
            v.iter()
                .filter(|s| (**s - f.mockup.delta_l).abs() < 1e-12)
                .count(),
            1
        );
        assert_eq!(v[0], 1.0 / 500.0);
    }

    #[test]
    fn bad_thresholds_and_lists_are_typed_errors() {
        let m = crate::mission::itokawa::mission();
        let f = Facility::raffaello();
        let s = MapSettings::for_facility(&f);
        for t in [0.0, -0.5, 1.01, f64::NAN] {
            let e = choose(m, &f, &s, &Candidates::Search, t).unwrap_err();
            assert!(matches!(e, ScaleError::MinCoverage(_)), "{t}: {e}");
        }
        let e = choose(m, &f, &s, &Candidates::List(vec![]), 0.9).unwrap_err();
        assert!(matches!(e, ScaleError::NoCandidates), "{e}");
        let e = choose(m, &f, &s, &Candidates::List(vec![1.0 / 2000.0, 2.0]), 0.9).unwrap_err();
        assert!(matches!(e, ScaleError::Candidate(v) if v == 2.0), "{e}");
        let e = scan(m, &f, &s, &[0.0]).unwrap_err();
        assert!(matches!(e, ScaleError::Candidate(_)), "{e}");
    }

    /// The first 301 samples of the embedded mission: one northern leg.
    fn short() -> Mission {
        let mut m = crate::mission::itokawa::mission().clone();
        m.samples.truncate(301);
        m
    }

    #[test]
    fn a_list_picks_its_largest_entry_that_reaches_the_threshold_as_a_scan_says() {
        let m = short();
        let f = Facility::raffaello();
        let s = MapSettings::for_facility(&f);
        let list = [1.0 / 669.0, 1.0 / 3000.0, 1.0 / 2000.0, 1.0 / 100_000.0];
        let rows = scan(&m, &f, &s, &list).unwrap();
        assert_eq!(rows.len(), list.len());
        for (r, l) in rows.iter().zip(list) {
            assert_eq!(r.length_scale, l);
            assert_eq!(r.mission_samples, m.samples.len());
        }
        for min in [0.5, 0.9, 1.0] {
            let passing = rows
                .iter()
                .filter(|r| r.hostable > 0 && r.share >= min)
                .map(|r| r.length_scale)
                .fold(f64::NAN, f64::max);
            match choose(&m, &f, &s, &Candidates::List(list.to_vec()), min) {
                Ok((c, hosted)) => {
                    assert_eq!(c.length_scale, passing, "{min}");
                    assert_eq!(hosted.facility.mockup.delta_l, passing);
                    let row = rows.iter().find(|r| r.length_scale == passing).unwrap();
                    assert_eq!(hosted.envelope.hostable(), row.hostable);
                    // Tried largest first, stopping at the first pass.
                    let tried: Vec<f64> = c.scanned.iter().map(|r| r.length_scale).collect();
                    assert!(tried.windows(2).all(|w| w[0] > w[1]), "{tried:?}");
                    assert_eq!(tried.last(), Some(&passing));
                }
                Err(ScaleError::NotReached { best, .. }) => {
                    assert!(passing.is_nan(), "{min}: {passing} passes");
                    let top = rows.iter().map(|r| r.share).fold(0.0, f64::max);
                    assert_eq!(best.share, top);
                }
                Err(e) => panic!("{e}"),
            }
        }
    }

    #[test]
    fn the_search_is_the_same_for_any_thread_count_and_its_choice_passes() {
        let m = short();
        let f = Facility::raffaello();
        let mut s = MapSettings::for_facility(&f);
        s.solve.threads = Some(1);
        let (a, _) = choose(&m, &f, &s, &Candidates::Search, 0.95).unwrap();
        s.solve.threads = Some(2);
        let (b, hosted) = choose(&m, &f, &s, &Candidates::Search, 0.95).unwrap();
        assert_eq!(a, b);
        assert!(hosted.envelope.share() >= 0.95);
        // Every larger scale tried fails; the chosen one is 1/N, N whole.
        for r in &b.scanned {
            if r.length_scale > b.length_scale {
                assert!(r.share < 0.95, "{r:?}");
            }
        }
        let n = 1.0 / b.length_scale;
        assert!((n - n.round()).abs() < 1e-9 * n, "{n}");
    }
}
