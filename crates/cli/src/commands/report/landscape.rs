//! The cost/constraint landscape of one leg over (x₁, x₃), in the manner of the thesis' figures
//! 3.7–3.10 (sec. 3.1.1): at x₂ fixed to the optimum's x₂, the leg cost and the largest
//! constraint value on a grid x₁ ∈ [x₁⁻, x₁⁺) (periodic, the facility's `bounds.x1_rad`) ×
//! x₃ ∈ [x₃⁻, x₃⁺] (`bounds.x3`, both ends included), drawn as a heat map of the cost where
//! feasible, infeasible cells hatched, the feasibility boundary `max g = 0` (marching squares),
//! the SQP optimum and the initial guess(es). A second grid of the same size zooms on the
//! optimum: the coarse grid's feasible region next to it plus two cells (at least ±3 cells),
//! narrowed 5-fold up to three times while it holds no feasible node.
//!
//! # Where the leg comes from
//!
//! A plan holds joint-space samples, not the leg in {S}. After `map --report` (or `report`
//! without `--plan`) the pieces of the in-memory run are used as they are. From a plan file the
//! leg is rebuilt from its [`raffaello_mapper::plan::RunRecord`]: the mission inputs (the
//! embedded mission, or the CSV / CCSDS files, re-read and checked against their recorded
//! SHA-256) and the pre-processing settings give the mission legs, and
//! [`raffaello_mapper::optimise::legs::piece_of`] cuts the piece's mission range out of its
//! leg. The leg record says which samples the accepted SQP solve used (the downsampled
//! subset, or all samples after a full-resolution re-solve), so the grid is evaluated on
//! exactly those, with the same [`raffaello_mapper::constraints::Constraints`] (collision
//! model, margins of the facility) and the same cost settings; the optimum marked is the
//! plan's x.
//!
//! # Determinism
//!
//! Cells are evaluated in parallel (rayon), each independently into its own slot; no reduction
//! depends on scheduling, so the grid (and the files) are the same for any thread count.

use crate::cli::{parse_grid, Grid, DEFAULT_GRID};
use anyhow::{bail, Context};
use raffaello_mapper::constraints::{family_of, Constraints};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Leg;
use raffaello_mapper::mapping::eval::LegEval;
use raffaello_mapper::mapping::MapperCore;
use raffaello_mapper::mission::Mission;
use raffaello_mapper::optimise::cost::{leg_cost, CostAggregation, Measure};
use raffaello_mapper::optimise::legs::{downsample_indices, piece_of, starts, SolveSettings};
use raffaello_mapper::optimise::problem::worst_row;
use raffaello_mapper::placement::X;
use raffaello_mapper::plan::{self, LegRecord, Plan};
use raffaello_mapper::preprocess;
use raffaello_mapper::run::MapRun;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What the landscape figure is asked for.
#[derive(Clone, Debug)]
pub(crate) struct Request {
    /// Plan leg id (`None`: the first leg of the plan, i.e. the first converged piece).
    pub(crate) leg: Option<usize>,
    /// Grid.
    pub(crate) grid: Grid,
    /// Directory against which relative mission paths recorded in the plan are also tried.
    pub(crate) plan_dir: Option<PathBuf>,
    /// The pieces of the run by plan leg id, when the caller holds the run (`map --report`,
    /// also for `--csv -`); otherwise they are rebuilt from the inputs the plan records.
    pub(crate) pieces: Option<BTreeMap<usize, Leg>>,
}

impl Default for Request {
    fn default() -> Self {
        Request {
            leg: None,
            grid: parse_grid(DEFAULT_GRID).unwrap_or(Grid { n1: 72, n3: 41 }),
            plan_dir: None,
            pieces: None,
        }
    }
}

/// One evaluated grid node.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Cell {
    /// Leg cost (NaN when the evaluation failed).
    pub(crate) cost: f64,
    /// Largest constraint value over every row and sample (+∞ when the evaluation failed).
    pub(crate) max_g: f64,
    /// Family of the row attaining `max_g` (or the failure).
    pub(crate) binding: String,
}

/// The computed landscape of one leg (the whole domain, or a zoom window of it).
#[derive(Clone, Debug)]
pub(crate) struct Landscape {
    /// Plan leg id.
    pub(crate) id: usize,
    /// Piece label.
    pub(crate) label: String,
    /// Hemisphere name.
    pub(crate) hemisphere: String,
    /// The plan's x (optimum), x₁ wrapped into the bounds.
    pub(crate) x: X,
    /// The plan's recorded cost (on every sample).
    pub(crate) recorded_cost: f64,
    /// Cost at x on the grid's samples.
    pub(crate) cost_at_x: f64,
    /// Largest constraint value at x on the grid's samples.
    pub(crate) max_g_at_x: f64,
    /// SQP starting points (the thesis' initial guess, multistart included).
    pub(crate) starts: Vec<X>,
    /// x₁ nodes, rad.
    pub(crate) x1: Vec<f64>,
    /// x₃ nodes.
    pub(crate) x3: Vec<f64>,
    /// x₁ range: `[lo, hi)` when `periodic` (hi is the same scene as lo), else `[lo, hi]`.
    /// A zoom window is given unwrapped (it may extend past the bounds of a periodic x₁).
    pub(crate) x1_range: [f64; 2],
    /// x₃ range (both ends are nodes).
    pub(crate) x3_range: [f64; 2],
    /// Whether the x₁ nodes cover a whole period (the last cell wraps onto the first).
    pub(crate) periodic: bool,
    /// Set on a zoom window.
    pub(crate) is_zoom: bool,
    /// The refined grid around the optimum (on the whole-domain landscape only).
    pub(crate) zoom: Option<Box<Landscape>>,
    /// Cells, x₃-major: `cells[j * n1 + i]` is (x1[i], x3[j]).
    pub(crate) cells: Vec<Cell>,
    /// Samples the grid was evaluated on.
    pub(crate) samples_used: usize,
    /// Samples of the leg.
    pub(crate) samples_total: usize,
    /// How the samples were chosen (for the caption).
    pub(crate) samples_note: String,
    /// Constraint rows per sample.
    pub(crate) rows_per_sample: usize,
    /// Collision model name.
    pub(crate) collision: String,
    /// Cost definition (for the caption).
    pub(crate) cost_name: String,
}

impl Landscape {
    /// Grid node count along x₁.
    fn n1(&self) -> usize {
        self.x1.len()
    }

    /// The feasible cell of lowest cost: (i, j, cost).
    pub(crate) fn best_feasible(&self) -> Option<(usize, usize, f64)> {
        let n1 = self.n1();
        self.cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.max_g <= 0.0 && c.cost.is_finite())
            .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
            .map(|(k, c)| (k % n1, k / n1, c.cost))
    }

    /// The figure caption (plain text).
    pub(crate) fn caption(&self) -> String {
        let feasible = self.cells.iter().filter(|c| c.max_g <= 0.0).count();
        let domain = if self.is_zoom {
            format!(
                "Zoom around the optimum of the landscape of leg {} (piece {}, {} hemisphere): \
                 x1 ∈ [{:.4}, {:.4}] rad (shown unwrapped) and x3 ∈ [{:.4}, {:.4}] on a refined \
                 {} × {} grid (window: the coarse grid's feasible region next to the optimum \
                 plus two cells, narrowed 5-fold up to three times while it holds no feasible \
                 node), at x2 fixed to the optimum's x2 = {:.4e} rad/s.",
                self.id,
                self.label,
                self.hemisphere,
                self.x1_range[0],
                self.x1_range[1],
                self.x3_range[0],
                self.x3_range[1],
                self.x1.len(),
                self.x3.len(),
                self.x[1],
            )
        } else {
            format!(
                "Leg {} (piece {}, {} hemisphere): cost f = {} over x1 ∈ [{:.4}, {:.4}{} rad{} \
                 and x3 ∈ [{}, {}] on a {} × {} grid, at x2 fixed to the optimum's x2 = {:.4e} \
                 rad/s.",
                self.id,
                self.label,
                self.hemisphere,
                self.cost_name,
                self.x1_range[0],
                self.x1_range[1],
                if self.periodic { ")" } else { "]" },
                if self.periodic { " (periodic)" } else { "" },
                self.x3_range[0],
                self.x3_range[1],
                self.x1.len(),
                self.x3.len(),
                self.x[1],
            )
        };
        let mut s = format!(
            "{domain} Cost and constraints are evaluated on {}, with the solver's constraint \
             set ({} collision model, {} rows per sample, margins of the facility file); \
             colours show the cost where the largest constraint value max g ≤ 0, hatched grey \
             cells are infeasible (max g > 0; {} of {} nodes are feasible), the black line is \
             the feasibility boundary max g = 0 (marching squares). The star is the SQP \
             optimum of the plan (x1 = {:.4} rad, x3 = {:.4}, f = {:.5} on these samples, {:.5} \
             on all samples), circles the initial guess(es) projected onto this x2 slice (the \
             guess has x2 = 0). The colour scale is truncated at the 95th percentile of the \
             feasible costs, as in the thesis' figures 3.7–3.10.",
            self.samples_note,
            self.collision,
            self.rows_per_sample,
            feasible,
            self.cells.len(),
            self.x[0],
            self.x[2],
            self.cost_at_x,
            self.recorded_cost,
        );
        if let Some((i, j, c)) = self.best_feasible() {
            let _ = write!(
                s,
                " Best feasible grid node: x1 = {:.4} rad, x3 = {:.4}, f = {:.5}.",
                self.x1[i], self.x3[j], c
            );
        }
        s
    }
}

/// The leg the landscape is drawn for: its plan record, or `None` when the plan has no leg
/// and none was asked for.
///
/// # Errors
/// An explicit id that is not a leg of the plan (the message lists the plan's legs).
pub(crate) fn select<'p>(p: &'p Plan, req: &Request) -> anyhow::Result<Option<&'p LegRecord>> {
    match req.leg {
        None => Ok(p.legs.first().map(|l| &l.record)),
        Some(id) => match p.legs.iter().find(|l| l.record.summary.id == id) {
            Some(l) => Ok(Some(&l.record)),
            None => {
                let have: Vec<String> = p
                    .legs
                    .iter()
                    .map(|l| {
                        let r = &l.record.summary;
                        format!("{} (piece {})", r.id, r.label)
                    })
                    .collect();
                let skipped: Vec<String> = p
                    .record
                    .skipped
                    .iter()
                    .map(|s| format!("{} ({})", s.label, s.reason))
                    .collect();
                bail!(
                    "--landscape-leg {id}: the plan has no leg {id}; its legs are {}{}",
                    if have.is_empty() {
                        "none".to_string()
                    } else {
                        have.join(", ")
                    },
                    if skipped.is_empty() {
                        String::new()
                    } else {
                        format!(" (pieces left out: {})", skipped.join(", "))
                    }
                )
            }
        },
    }
}

/// Read a recorded input and check its hash; tries the recorded name, then relative to
/// `plan_dir`.
fn read_recorded(
    p: &Plan,
    role: &str,
    plan_dir: Option<&Path>,
) -> anyhow::Result<(String, String)> {
    let input = recorded(p, role).with_context(|| format!("the plan records no `{role}` input"))?;
    let (name, want) = (&input.name, Some(&input.sha256));
    let mut tried = vec![PathBuf::from(name)];
    if let Some(d) = plan_dir {
        let rel = d.join(name);
        if Path::new(name).is_relative() && rel != tried[0] {
            tried.push(rel);
        }
    }
    for path in &tried {
        let Ok(bytes) = crate::files::read_input(path, role).map(|i| i.bytes) else {
            continue;
        };
        let got = plan::sha256_hex(&bytes);
        if let Some(w) = want {
            if *w != got {
                bail!(
                    "the {role} input {} changed since the plan was written (SHA-256 {got}, \
                     the plan records {w})",
                    path.display()
                );
            }
        }
        let text =
            String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8", path.display()))?;
        return Ok((path.display().to_string(), text));
    }
    bail!(
        "cannot re-read the {role} input recorded in the plan ({}); run the report from the \
         directory `map` was run in, or next to the inputs",
        tried
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" or ")
    )
}

/// The input the plan records under `role`.
fn recorded<'p>(p: &'p Plan, role: &str) -> Option<&'p plan::InputRecord> {
    p.record.inputs.iter().find(|i| i.role == role)
}

/// The mission the plan was made from.
pub(super) fn mission_of(p: &Plan, plan_dir: Option<&Path>) -> anyhow::Result<Mission> {
    if let Some(embedded) = recorded(p, "embedded") {
        let m = raffaello_mapper::mission::itokawa::mission();
        let got = plan::sha256_hex(raffaello_mapper::mission::export::csv(m).as_bytes());
        if embedded.sha256 != got {
            bail!("the embedded mission of this build differs from the one the plan was made from");
        }
        return Ok(m.clone());
    }
    // The recorded inputs were accepted by `map` (perhaps with --allow-implausible) and are
    // unchanged since (hashes checked): the plausibility checks are not repeated.
    let accepted = raffaello_mapper::mission::ReadOptions {
        allow_implausible: true,
    };
    if recorded(p, "csv").is_some() {
        let (name, text) = read_recorded(p, "csv", plan_dir)?;
        return Ok(raffaello_mapper::mission::csv::parse_with(
            &text,
            Path::new(&name),
            &accepted,
        )?);
    }
    if recorded(p, "oem").is_some() {
        let (on, ot) = read_recorded(p, "oem", plan_dir)?;
        let (an, at) = read_recorded(p, "aem", plan_dir)?;
        let (sn, st) = read_recorded(p, "sun_oem", plan_dir)?;
        let sc = raffaello_mapper::mission::ccsds::Oem::parse(&ot, Path::new(&on))?;
        let att = raffaello_mapper::mission::ccsds::Aem::parse(&at, Path::new(&an))?;
        let sun = raffaello_mapper::mission::ccsds::Oem::parse(&st, Path::new(&sn))?;
        return Ok(Mission::from_ccsds_parts_with(&sc, &att, &sun, &accepted)?);
    }
    bail!("the plan records no mission input (embedded, csv or oem)")
}

/// The pieces of an in-memory run by plan leg id.
pub(crate) fn pieces_of(run: &MapRun) -> BTreeMap<usize, Leg> {
    run.plan
        .legs
        .iter()
        .map(|l| {
            let id = l.summary.id;
            (id, run.pieces[id].outcome.leg.clone())
        })
        .collect()
}

/// The piece of `rec`: from the run when the caller holds it, else rebuilt from the inputs
/// and pre-processing settings the plan records.
fn piece(p: &Plan, rec: &LegRecord, req: &Request) -> anyhow::Result<Leg> {
    let id = rec.summary.id;
    if let Some(pieces) = &req.pieces {
        return pieces
            .get(&id)
            .cloned()
            .with_context(|| format!("the run has no piece for plan leg {id}"));
    }
    let mission = mission_of(p, req.plan_dir.as_deref())?;
    let pre = p.record.preprocess;
    pre.validate()?;
    let legs = preprocess::legs(&mission, &pre)?;
    rebuild_leg(&legs, rec)
}

/// Rebuild the (sub-)leg of `rec` from the mission legs: the mission leg of its label's first
/// component, cut to the piece's mission range.
fn rebuild_leg(legs: &[Leg], rec: &LegRecord) -> anyhow::Result<Leg> {
    let rec = &rec.summary;
    let top: usize = rec
        .label
        .split('.')
        .next()
        .and_then(|t| t.parse().ok())
        .with_context(|| {
            format!(
                "piece label `{}` does not start with a leg number",
                rec.label
            )
        })?;
    let whole = legs
        .iter()
        .find(|l| l.id == top)
        .with_context(|| format!("the mission gives no leg {top} any more"))?;
    let range = (rec.mission_range[0], rec.mission_range[1]);
    let leg = piece_of(whole, range).filter(|l| l.hemisphere == rec.hemisphere);
    leg.with_context(|| {
        format!(
            "leg {top} of the mission ({:?}, mission samples {:?}) does not hold piece {} \
             (mission samples {:?}, {:?}): the inputs or the pre-processing changed",
            whole.hemisphere, whole.mission_range, rec.label, rec.mission_range, rec.hemisphere
        )
    })
}

fn cost_name(s: &SolveSettings) -> String {
    let m = match s.cost.measure {
        Measure::Linear => "μ1(A_v)",
        Measure::Angular => "μ1(A_ω)",
        Measure::Sum => "μ1(A_v) + μ1(A_ω)",
    };
    match s.cost.aggregation {
        CostAggregation::Mean => format!("mean over samples of the sum over both robots of {m}"),
        CostAggregation::Max => format!("max over samples of the sum over both robots of {m}"),
        CostAggregation::LogSumExp { temperature } => format!(
            "log-sum-exp (τ = {temperature}) over samples of the sum over both robots of {m}"
        ),
    }
}

/// Evaluates cells on the solver's samples with the solver's constraints and cost.
struct Evaluator<'a> {
    core: MapperCore<'a>,
    cons: Constraints,
    indices: Option<&'a [usize]>,
    settings: &'a SolveSettings,
    facility: &'a Facility,
}

impl Evaluator<'_> {
    fn cell(&self, x: &X, buf: &mut (LegEval, Vec<f64>)) -> Cell {
        let (eval, c) = buf;
        let x = [self.facility.bounds.wrap_x1(x[0]), x[1], x[2]];
        if let Err(e) = self.core.evaluate(&x, self.indices, eval) {
            return Cell {
                cost: f64::NAN,
                max_g: f64::INFINITY,
                binding: format!("evaluation failed: {e}"),
            };
        }
        let rows = self.cons.rows_per_sample();
        c.resize(rows * eval.samples.len(), 0.0);
        if let Err(e) = self.cons.leg_values(eval, c) {
            return Cell {
                cost: f64::NAN,
                max_g: f64::INFINITY,
                binding: format!("constraints failed: {e}"),
            };
        }
        let worst = worst_row(c, rows);
        let binding = family_of(self.cons.model(), worst.row)
            .map(|(fam, i)| format!("{} #{i}", fam.label()))
            .unwrap_or_default();
        Cell {
            cost: leg_cost(eval, &self.settings.cost),
            max_g: worst.value,
            binding,
        }
    }

    /// Every node of `x1` × `x3` at `x2`, x₃-major, in parallel (order-preserving collect).
    fn grid(&self, x1: &[f64], x3: &[f64], x2: f64) -> Vec<Cell> {
        let n1 = x1.len();
        (0..n1 * x3.len())
            .into_par_iter()
            .map_init(
                || (LegEval::default(), Vec::new()),
                |buf, k| self.cell(&[x1[k % n1], x2, x3[k / n1]], buf),
            )
            .collect()
    }
}

/// `n` nodes from `lo` to `hi`, both included.
fn nodes(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| lo + (hi - lo) * j as f64 / (n - 1) as f64)
        .collect()
}

/// The zoom window around the optimum: the feasible component of the coarse grid next to the
/// optimum (4-neighbours, periodic in x₁) plus two cells, at least ±3 cells around the
/// optimum, at most a quarter period either side; clipped to the x₃ bounds (and to the x₁
/// bounds when not periodic). `None` when the grid is too coarse to say anything.
fn zoom_window(l: &Landscape) -> ([f64; 2], [f64; 2]) {
    let (n1, n3) = (l.x1.len(), l.x3.len());
    let d1 = if l.periodic {
        (l.x1_range[1] - l.x1_range[0]) / n1 as f64
    } else {
        (l.x1_range[1] - l.x1_range[0]) / (n1 - 1) as f64
    };
    let d3 = (l.x3_range[1] - l.x3_range[0]) / (n3 - 1) as f64;
    let fi = (l.x[0] - l.x1_range[0]) / d1;
    let fj = (l.x[2] - l.x3_range[0]) / d3;
    let wrap = |ii: i64| -> Option<usize> {
        if l.periodic {
            Some(ii.rem_euclid(n1 as i64) as usize)
        } else {
            (0..n1 as i64).contains(&ii).then_some(ii as usize)
        }
    };
    let feasible = |ii: i64, j: i64| -> bool {
        (0..n3 as i64).contains(&j)
            && wrap(ii).is_some_and(|i| l.cells[j as usize * n1 + i].max_g <= 0.0)
    };
    // The feasible node nearest the optimum within two cells.
    let mut start = None;
    let mut best = f64::INFINITY;
    for di in -2..=3 {
        for dj in -2..=3 {
            let (ii, j) = (fi.floor() as i64 + di, fj.floor() as i64 + dj);
            let dist = (ii as f64 - fi).hypot(j as f64 - fj);
            if feasible(ii, j) && dist < best {
                best = dist;
                start = Some((ii, j));
            }
        }
    }
    let (mut lo_i, mut hi_i, mut lo_j, mut hi_j) = (fi - 3.0, fi + 3.0, fj - 3.0, fj + 3.0);
    if let Some(s0) = start {
        let mut seen = std::collections::HashSet::new();
        let mut queue = std::collections::VecDeque::from([s0]);
        seen.insert((wrap(s0.0), s0.1));
        while let Some((ii, j)) = queue.pop_front() {
            lo_i = lo_i.min(ii as f64 - 2.0);
            hi_i = hi_i.max(ii as f64 + 2.0);
            lo_j = lo_j.min(j as f64 - 2.0);
            hi_j = hi_j.max(j as f64 + 2.0);
            for (a, b) in [(ii + 1, j), (ii - 1, j), (ii, j + 1), (ii, j - 1)] {
                if feasible(a, b) && seen.insert((wrap(a), b)) && seen.len() <= n1 * n3 {
                    queue.push_back((a, b));
                }
            }
        }
    }
    let quarter = n1 as f64 / 4.0;
    let lo_i = lo_i.max(fi - quarter);
    let hi_i = hi_i.min(fi + quarter);
    let mut w1 = [l.x1_range[0] + lo_i * d1, l.x1_range[0] + hi_i * d1];
    if !l.periodic {
        w1 = [w1[0].max(l.x1_range[0]), w1[1].min(l.x1_range[1])];
    }
    let w3 = [
        (l.x3_range[0] + lo_j * d3).max(l.x3_range[0]),
        (l.x3_range[0] + hi_j * d3).min(l.x3_range[1]),
    ];
    (w1, w3)
}

/// Compute the landscape of `rec` (a leg of `p`) in facility `f`: the whole domain on
/// `req.grid` and a zoom window around the optimum on a grid of the same size.
///
/// # Errors
/// The leg cannot be rebuilt from the plan's inputs, or the mapper cannot be set up.
/// The samples the accepted SQP solve used (`None`: all) and a sentence saying which.
fn solved_samples(
    settings: &SolveSettings,
    n: usize,
    full_resolution_resolve: bool,
) -> (Option<Vec<usize>>, String) {
    let downsampled = settings.downsample.and_then(|m| downsample_indices(n, m));
    match (downsampled, full_resolution_resolve) {
        (Some(idx), false) => {
            let note = format!(
                "the {} of {n} samples the SQP solved on (downsampled, stride {}, both ends kept)",
                idx.len(),
                idx.get(1).copied().unwrap_or(1)
            );
            (Some(idx), note)
        }
        (Some(_), true) => (
            None,
            format!(
                "all {n} samples (the SQP re-solved at full resolution after the downsampled \
                 solution violated a constraint between its samples)"
            ),
        ),
        (None, _) => (None, format!("all {n} samples (solved at full resolution)")),
    }
}

pub(crate) fn compute(
    p: &Plan,
    rec: &LegRecord,
    f: &Facility,
    req: &Request,
) -> anyhow::Result<Landscape> {
    let ctx = || {
        let r = &rec.summary;
        format!("landscape of leg {} (piece {})", r.id, r.label)
    };
    let leg = piece(p, rec, req).with_context(ctx)?;
    let settings = p.record.solve.clone();
    settings.validate().with_context(ctx)?;
    let n = leg.samples.len();
    let (indices, samples_note) = solved_samples(&settings, n, rec.summary.full_resolution_resolve);
    let rec = &rec.summary;
    let bounds = &f.bounds;
    let x = [bounds.wrap_x1(rec.x[0]), rec.x[1], rec.x[2]];
    let period = bounds.x1_rad[1] - bounds.x1_rad[0];

    let core = MapperCore::new(f, &leg).with_context(ctx)?;
    let cons = Constraints::new(f, leg.hemisphere, settings.collision).with_context(ctx)?;
    let rows = cons.rows_per_sample();
    let model = cons.model();
    let ev = Evaluator {
        core,
        cons,
        indices: indices.as_deref(),
        settings: &settings,
        facility: f,
    };

    let Grid { n1, n3 } = req.grid;
    let [lo1, hi1] = bounds.x1_rad;
    let [lo3, hi3] = bounds.x3;
    let x1: Vec<f64> = if bounds.x1_periodic {
        (0..n1)
            .map(|i| lo1 + period * i as f64 / n1 as f64)
            .collect()
    } else {
        nodes(lo1, hi1, n1)
    };
    let x3 = nodes(lo3, hi3, n3);
    let started = std::time::Instant::now();
    let cells = ev.grid(&x1, &x3, x[1]);
    let at_x = ev.cell(&x, &mut (LegEval::default(), Vec::new()));
    let starts = starts(&ev.core, &settings.multistart);
    let mut full = Landscape {
        id: rec.id,
        label: rec.label.clone(),
        hemisphere: format!("{:?}", rec.hemisphere),
        x,
        recorded_cost: rec.cost,
        cost_at_x: at_x.cost,
        max_g_at_x: at_x.max_g,
        starts,
        x1,
        x3,
        x1_range: [lo1, hi1],
        x3_range: [lo3, hi3],
        periodic: bounds.x1_periodic,
        is_zoom: false,
        zoom: None,
        cells,
        samples_used: ev.indices.map_or(n, <[usize]>::len),
        samples_total: n,
        samples_note,
        rows_per_sample: rows,
        collision: format!("{model:?}"),
        cost_name: cost_name(&settings),
    };
    // The zoom: the window of the coarse grid's feasible region; while it holds no feasible
    // node (a feasible set thinner than the grid spacing), shrink it 5-fold about the optimum,
    // at most three times.
    let (mut w1, mut w3) = zoom_window(&full);
    let mut zx1 = nodes(w1[0], w1[1], n1);
    let mut zx3 = nodes(w3[0], w3[1], n3);
    let mut zcells = ev.grid(&zx1, &zx3, x[1]);
    for _ in 0..3 {
        if zcells.iter().any(|c| c.max_g <= 0.0) {
            break;
        }
        let c1 = x[0] + ((w1[0] + w1[1]) / 2.0 - x[0]) / 5.0;
        let h1 = (w1[1] - w1[0]) / 10.0;
        let h3 = (w3[1] - w3[0]) / 10.0;
        w1 = [c1 - h1, c1 + h1];
        if !bounds.x1_periodic {
            w1 = [w1[0].max(lo1), w1[1].min(hi1)];
        }
        let c3 = (x[2] - h3).max(lo3).min(hi3 - 2.0 * h3);
        w3 = [c3, (c3 + 2.0 * h3).min(hi3)];
        zx1 = nodes(w1[0], w1[1], n1);
        zx3 = nodes(w3[0], w3[1], n3);
        zcells = ev.grid(&zx1, &zx3, x[1]);
    }
    // In the zoom, x₁ is shown unwrapped: put the optimum (and guesses) inside the window.
    let unwrap_into = |v: f64| {
        if bounds.x1_periodic {
            let mut v = v;
            while v < w1[0] {
                v += period;
            }
            while v > w1[1] {
                v -= period;
            }
            v
        } else {
            v
        }
    };
    let zoom = Landscape {
        x: [unwrap_into(x[0]), x[1], x[2]],
        starts: full
            .starts
            .iter()
            .map(|s| [unwrap_into(s[0]), s[1], s[2]])
            .collect(),
        x1: zx1,
        x3: zx3,
        x1_range: w1,
        x3_range: w3,
        periodic: false,
        is_zoom: true,
        zoom: None,
        cells: zcells,
        ..full.clone()
    };
    full.zoom = Some(Box::new(zoom));
    tracing::info!(
        "landscape of leg {}: 2 × {} cells on {} samples in {:.2} s",
        rec.id,
        n1 * n3,
        full.samples_used,
        started.elapsed().as_secs_f64()
    );
    Ok(full)
}

/// The grid as CSV: one row per node, `x1_rad,x3,cost,max_constraint,feasible,binding`
/// (x₃-major; x₁ as drawn, i.e. unwrapped in a zoom window).
pub(crate) fn csv(l: &Landscape) -> String {
    let mut s = String::from("x1_rad,x3,cost,max_constraint,feasible,binding\n");
    let n1 = l.n1();
    for (k, c) in l.cells.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            l.x1[k % n1],
            l.x3[k / n1],
            c.cost,
            c.max_g,
            u8::from(c.max_g <= 0.0),
            c.binding.replace(',', ";")
        );
    }
    s
}

#[derive(Serialize)]
struct Summary<'a> {
    leg: usize,
    label: &'a str,
    hemisphere: &'a str,
    x: X,
    recorded_cost: f64,
    cost_at_x: f64,
    max_constraint_at_x: f64,
    starts: &'a [X],
    grid: [usize; 2],
    x1_range: [f64; 2],
    x3_range: [f64; 2],
    samples_used: usize,
    samples_total: usize,
    rows_per_sample: usize,
    collision: &'a str,
    cost: &'a str,
    feasible_cells: usize,
    best_feasible: Option<serde_json::Value>,
    caption: String,
    zoom: Option<serde_json::Value>,
}

/// The landscape's summary as JSON (the optimum, the grid, the best feasible node, the
/// caption).
pub(crate) fn summary_json(l: &Landscape) -> anyhow::Result<String> {
    let s = Summary {
        leg: l.id,
        label: &l.label,
        hemisphere: &l.hemisphere,
        x: l.x,
        recorded_cost: l.recorded_cost,
        cost_at_x: l.cost_at_x,
        max_constraint_at_x: l.max_g_at_x,
        starts: &l.starts,
        grid: [l.x1.len(), l.x3.len()],
        x1_range: l.x1_range,
        x3_range: l.x3_range,
        samples_used: l.samples_used,
        samples_total: l.samples_total,
        rows_per_sample: l.rows_per_sample,
        collision: &l.collision,
        cost: &l.cost_name,
        feasible_cells: l.cells.iter().filter(|c| c.max_g <= 0.0).count(),
        best_feasible: l
            .best_feasible()
            .map(|(i, j, c)| serde_json::json!({"x1": l.x1[i], "x3": l.x3[j], "cost": c})),
        caption: l.caption(),
        zoom: l.zoom.as_ref().map(|z| {
            serde_json::json!({
                "grid": [z.x1.len(), z.x3.len()],
                "x1_range": z.x1_range,
                "x3_range": z.x3_range,
                "x": z.x,
                "feasible_cells": z.cells.iter().filter(|c| c.max_g <= 0.0).count(),
                "best_feasible": z.best_feasible().map(|(i, j, c)| {
                    serde_json::json!({"x1": z.x1[i], "x3": z.x3[j], "cost": c})
                }),
                "caption": z.caption(),
            })
        }),
    };
    Ok(serde_json::to_string_pretty(&s)? + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_parses_pairs_and_single_numbers_within_range() {
        assert_eq!(parse_grid("72x41"), Ok(Grid { n1: 72, n3: 41 }));
        assert_eq!(parse_grid(" 36 × 21 "), Ok(Grid { n1: 36, n3: 21 }));
        assert_eq!(parse_grid("50"), Ok(Grid { n1: 50, n3: 50 }));
        assert_eq!(parse_grid(DEFAULT_GRID), Ok(Request::default().grid));
        for bad in [
            "3x10", "241x10", "10x2", "10x161", "x", "10x", "a", "-5x5", "",
        ] {
            assert!(parse_grid(bad).is_err(), "{bad}");
        }
    }

    /// A synthetic landscape on [0, 2π) × [0.2, 1]: feasible inside the ellipse of half-axes
    /// (a1, a3) about `centre` (periodic in x₁), the optimum at `x`.
    fn synthetic(centre: [f64; 2], a: [f64; 2], x: X) -> Landscape {
        let (n1, n3) = (72, 41);
        let tau = std::f64::consts::TAU;
        let x1: Vec<f64> = (0..n1).map(|i| tau * i as f64 / n1 as f64).collect();
        let x3 = nodes(0.2, 1.0, n3);
        let mut cells = Vec::new();
        for &b in &x3 {
            for &v in &x1 {
                let d1 = (v - centre[0] + tau / 2.0).rem_euclid(tau) - tau / 2.0;
                let g = (d1 / a[0]).powi(2) + ((b - centre[1]) / a[1]).powi(2) - 1.0;
                cells.push(Cell {
                    cost: 1.0 + v,
                    max_g: g,
                    binding: String::new(),
                });
            }
        }
        Landscape {
            id: 0,
            label: "0".into(),
            hemisphere: "North".into(),
            x,
            recorded_cost: 1.0,
            cost_at_x: 1.0,
            max_g_at_x: 0.0,
            starts: vec![],
            x1,
            x3,
            x1_range: [0.0, tau],
            x3_range: [0.2, 1.0],
            periodic: true,
            is_zoom: false,
            zoom: None,
            cells,
            samples_used: 1,
            samples_total: 1,
            samples_note: String::new(),
            rows_per_sample: 1,
            collision: String::new(),
            cost_name: String::new(),
        }
    }

    #[test]
    fn zoom_window_covers_the_feasible_region_next_to_the_optimum() {
        let step1 = std::f64::consts::TAU / 72.0;
        // Region centred at (2, 0.6), half-axes 0.5 rad × 0.1; optimum on its left edge.
        let l = synthetic([2.0, 0.6], [0.5, 0.1], [1.52, 0.0, 0.6]);
        let (w1, w3) = zoom_window(&l);
        assert!(w1[0] <= 1.5 - step1 && w1[1] >= 2.5 + step1, "{w1:?}");
        assert!(w1[1] - w1[0] <= 1.0 + 6.0 * step1, "{w1:?}");
        assert!(
            w3[0] <= 0.5 && w3[1] >= 0.7 && w3[1] - w3[0] <= 0.2 + 0.1,
            "{w3:?}"
        );
        // Across the periodic seam: region centred at x1 = 0.05, optimum at 6.25 (= −0.033).
        let l = synthetic([0.05, 0.6], [0.3, 0.05], [6.25, 0.0, 0.6]);
        let (w1, _) = zoom_window(&l);
        assert!(w1[0] <= 6.25 - 0.2 && w1[1] >= 6.25 + 0.3, "{w1:?}");
        // Nothing feasible nearby: ±3 cells around the optimum, x3 clipped to its bounds.
        let l = synthetic([4.0, 0.6], [0.01, 0.01], [1.0, 0.0, 0.99]);
        let (w1, w3) = zoom_window(&l);
        assert!((w1[0] - (1.0 - 3.0 * step1)).abs() < 1e-12, "{w1:?}");
        assert!((w1[1] - (1.0 + 3.0 * step1)).abs() < 1e-12, "{w1:?}");
        assert_eq!(w3[1], 1.0);
        assert!((w3[0] - (0.99 - 3.0 * 0.02)).abs() < 1e-12, "{w3:?}");
    }

    #[test]
    fn nodes_include_both_ends() {
        let v = nodes(0.2, 1.0, 41);
        assert_eq!(v.len(), 41);
        assert_eq!(v[0], 0.2);
        assert_eq!(v[40], 1.0);
        assert!((v[1] - 0.22).abs() < 1e-15);
    }
}
