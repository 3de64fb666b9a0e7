//! Pieces of a leg that one placement may hold: the envelope's cut of a leg (see the
//! [module docs](super)).

use super::{CellSet, Envelope, Grid, SampleHosting};
use crate::leg::Leg;
use crate::placement::X;

/// Drift candidates of [`Envelope::pieces`]: x₂ turning the scene by up to this many x₁ cells
/// over a leg, each way.
const DRIFT_CELLS: i32 = 3;

/// A piece of a leg that one placement may hold: hostable samples whose cell sets intersect
/// under one drift.
#[derive(Clone, Debug, PartialEq)]
pub struct HostedPiece {
    /// First and last leg sample (inclusive).
    pub samples: [usize; 2],
    /// Starting points for the piece's SQP, best first, in the piece's own time (its first
    /// sample at t = 0): cells of the intersection, with the drift that gave it.
    pub seeds: Vec<X>,
}

impl Envelope {
    /// The pieces of leg `leg` (its position in the legs given to [`envelope`](super::envelope)) that one
    /// placement may hold; see the module docs. Unhostable samples are in no piece; a piece
    /// has at least two samples.
    pub fn pieces(&self, leg: &Leg, index: usize) -> Vec<HostedPiece> {
        let Some(hosting) = self.legs.get(index) else {
            return Vec::new();
        };
        let grid = &self.grid;
        let duration = leg.samples.last().map_or(0.0, |s| s.t);
        let step = grid.x1_step();
        // Drift rates: ±k cells over the leg, k = 0..DRIFT_CELLS (0 first).
        let drifts: Vec<f64> = if duration > 0.0 {
            (0..=DRIFT_CELLS)
                .flat_map(|k| {
                    let r = f64::from(k) * step / duration;
                    if k == 0 {
                        vec![0.0]
                    } else {
                        vec![r, -r]
                    }
                })
                .collect()
        } else {
            vec![0.0]
        };
        let cells_of = |s: &SampleHosting| -> CellSet {
            let mut c = s.cells.clone();
            if c.is_empty() && s.hostable() {
                // Hosted only by the refined point: its nearest cell stands for it.
                c.insert(grid.nearest(s.best));
            }
            c
        };
        let mut pieces = Vec::new();
        let mut k = 0;
        while k < hosting.len() {
            if !hosting[k].hostable() {
                k += 1;
                continue;
            }
            let start = k;
            let t0 = leg.samples[start].t;
            let first = cells_of(&hosting[start]);
            let mut sets: Vec<CellSet> = drifts.iter().map(|_| first.clone()).collect();
            let mut end = start;
            while end + 1 < hosting.len() && hosting[end + 1].hostable() {
                let s = cells_of(&hosting[end + 1]);
                let dt = leg.samples[end + 1].t - t0;
                let next: Vec<CellSet> = drifts
                    .iter()
                    .zip(&sets)
                    .map(|(&x2, set)| {
                        let shift = -(x2 * dt / step).round() as isize;
                        let mut n = set.clone();
                        n.intersect(&s.shifted(grid, shift));
                        n
                    })
                    .collect();
                if next.iter().all(CellSet::is_empty) {
                    break;
                }
                sets = next;
                end += 1;
            }
            if end > start {
                pieces.push(HostedPiece {
                    samples: [start, end],
                    seeds: seeds(grid, &drifts, &sets),
                });
            }
            k = end + 1;
        }
        pieces
    }
}

/// Up to three seeds from the surviving intersections: per drift (largest set first, then
/// the smaller drift), its most central cell — the one with the most set neighbours in x₁ and
/// x₃, ties to the lowest index.
fn seeds(grid: &Grid, drifts: &[f64], sets: &[CellSet]) -> Vec<X> {
    let mut order: Vec<usize> = (0..drifts.len()).filter(|&d| !sets[d].is_empty()).collect();
    order.sort_by(|&a, &b| {
        sets[b]
            .count()
            .cmp(&sets[a].count())
            .then(drifts[a].abs().total_cmp(&drifts[b].abs()))
            .then(a.cmp(&b))
    });
    order
        .into_iter()
        .take(3)
        .map(|d| {
            let set = &sets[d];
            let score = |c: usize| -> usize {
                (-1..=1)
                    .flat_map(|di| (-1..=1).map(move |dk| (di, dk)))
                    .filter(|&(di, dk)| {
                        let k = (c % grid.x3_cells) as isize + dk;
                        if k < 0 || k >= grid.x3_cells as isize {
                            return false;
                        }
                        let i = (c / grid.x3_cells) as isize + di;
                        let n1 = grid.x1_cells as isize;
                        let i = if grid.x1_periodic {
                            i.rem_euclid(n1)
                        } else {
                            i
                        };
                        (0..n1).contains(&i)
                            && set.contains(i as usize * grid.x3_cells + k as usize)
                    })
                    .count()
            };
            let best = set
                .iter()
                .max_by(|&a, &b| score(a).cmp(&score(b)).then(b.cmp(&a)))
                .unwrap_or(0);
            let p = grid.point(best);
            [p[0], drifts[d], p[1]]
        })
        .collect()
}
