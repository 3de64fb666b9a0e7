//! Pieces of a leg that one placement may hold: the envelope's cut of a leg (see the
//! [module docs](super)).
//!
//! A leg is cut into [`Stretch`]es, in order, each sample in exactly one:
//!
//! - a run of unhostable samples is one [`Stretch::NotHostable`], with the families that
//!   bind there;
//! - hostable samples are grown into pieces from the first one on: a piece takes the next
//!   sample while, for some drift candidate x₂, the cell sets of its samples, each turned back
//!   by x₂ (t − t₀), still intersect (greedy from the left: the fewest pieces for a run);
//! - a hostable sample that no neighbour can join is a [`Stretch::Lone`] sample.
//!
//! A hostable sample that no grid cell hosts (only the refined point does) stands for the
//! cell nearest that point and its eight neighbours: the point lies between cells, and the
//! piece's SQP decides.
//!
//! # Drift candidates
//!
//! x₂ = 0, and ±k x₁ cells over the leg's duration for k = 1..=3, 6, 12: a placement turning
//! by up to a third of a turn over the leg, each way.
//!
//! # Seeds
//!
//! For each drift whose intersection survives, each 8-connected component of it (x₁ wrapping
//! when periodic) gives its deepest cell: the one farthest (in cells, Chebyshev) from the
//! component's outside, ties to the larger sum of its neighbours' depths, then the lower
//! index. Candidates are ranked by depth, then drift magnitude, then component size; at most
//! three seeds are kept, no two at the same cell.

use super::{count_bindings, Binding, CellSet, Envelope, Grid, SampleHosting};
use crate::leg::Leg;
use crate::placement::X;

/// Drift candidates of the cut, in x₁ cells over the leg's duration (each way; 0 is always a
/// candidate).
const DRIFT_CELLS: [i32; 5] = [1, 2, 3, 6, 12];

/// Seeds per piece.
const MAX_SEEDS: usize = 3;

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

/// A stretch of a leg in the envelope's cut (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub enum Stretch {
    /// Hostable samples one placement may hold (at least two).
    Hosted(HostedPiece),
    /// Consecutive samples no placement hosts.
    NotHostable {
        /// First and last leg sample (inclusive).
        samples: [usize; 2],
        /// How many of them each family binds, most first (ties in [`Binding::ALL`] order).
        binding: Vec<(Binding, usize)>,
    },
    /// A hostable sample that no neighbour can share a placement with: nothing to fly.
    Lone {
        /// The leg sample.
        sample: usize,
    },
}

impl Stretch {
    /// First and last leg sample (inclusive).
    pub fn samples(&self) -> [usize; 2] {
        match self {
            Stretch::Hosted(p) => p.samples,
            Stretch::NotHostable { samples, .. } => *samples,
            Stretch::Lone { sample } => [*sample, *sample],
        }
    }
}

impl Envelope {
    /// The pieces of leg `leg` (its position in the legs given to
    /// [`envelope`](super::envelope) is `index`) that one placement may hold: the
    /// [`Stretch::Hosted`] stretches of [`Envelope::stretches`].
    pub fn pieces(&self, leg: &Leg, index: usize) -> Vec<HostedPiece> {
        self.stretches(leg, index)
            .into_iter()
            .filter_map(|s| match s {
                Stretch::Hosted(p) => Some(p),
                _ => None,
            })
            .collect()
    }

    /// The envelope's cut of leg `leg` (at `index` in the legs given to
    /// [`envelope`](super::envelope)) into stretches, in order, every sample in one; empty
    /// when the envelope has no such leg or it does not match `leg`.
    pub fn stretches(&self, leg: &Leg, index: usize) -> Vec<Stretch> {
        let Some(cut) = Cut::new(self, leg, index) else {
            return Vec::new();
        };
        let n = cut.hosting.len();
        let mut out = Vec::new();
        let mut k = 0;
        while k < n {
            if !cut.hosting[k].hostable() {
                let start = k;
                while k < n && !cut.hosting[k].hostable() {
                    k += 1;
                }
                out.push(Stretch::NotHostable {
                    samples: [start, k - 1],
                    binding: count_bindings(cut.hosting[start..k].iter().map(|h| h.binding)),
                });
                continue;
            }
            let (end, sets) = cut.grow(k, n - 1);
            out.push(if end > k {
                Stretch::Hosted(HostedPiece {
                    samples: [k, end],
                    seeds: cut.seeds(&sets),
                })
            } else {
                Stretch::Lone { sample: k }
            });
            k = end + 1;
        }
        out
    }

    /// Seeds for leg samples `samples` (inclusive) of leg `leg` at `index`, in the time of the
    /// piece they make (its first sample at t = 0), as [`HostedPiece::seeds`]; empty when a
    /// sample is not hostable or no drift candidate keeps their cell sets intersecting.
    pub fn seeds(&self, leg: &Leg, index: usize, samples: [usize; 2]) -> Vec<X> {
        let Some(cut) = Cut::new(self, leg, index) else {
            return Vec::new();
        };
        let [a, b] = samples;
        if a > b || b >= cut.hosting.len() || !cut.hosting[a].hostable() {
            return Vec::new();
        }
        let (end, sets) = cut.grow(a, b);
        if end == b {
            cut.seeds(&sets)
        } else {
            Vec::new()
        }
    }
}

/// One leg's envelope and its drift candidates.
struct Cut<'e> {
    grid: &'e Grid,
    hosting: &'e [SampleHosting],
    leg: &'e Leg,
    /// Drift rates x₂, rad/s, 0 first.
    drifts: Vec<f64>,
}

impl<'e> Cut<'e> {
    fn new(envelope: &'e Envelope, leg: &'e Leg, index: usize) -> Option<Cut<'e>> {
        let hosting = envelope.legs.get(index)?;
        if hosting.len() != leg.samples.len() || hosting.is_empty() {
            return None;
        }
        let grid = &envelope.grid;
        let duration = leg.samples.last().map_or(0.0, |s| s.t);
        let mut drifts = vec![0.0];
        if duration > 0.0 {
            for k in DRIFT_CELLS {
                let r = f64::from(k) * grid.x1_step() / duration;
                drifts.extend([r, -r]);
            }
        }
        Some(Cut {
            grid,
            hosting,
            leg,
            drifts,
        })
    }

    /// The cells standing for leg sample `i` (see the module docs).
    fn cells(&self, i: usize) -> CellSet {
        let s = &self.hosting[i];
        if !s.cells.is_empty() || !s.hostable() {
            return s.cells.clone();
        }
        let g = self.grid;
        let c = g.nearest(s.best);
        let mut set = CellSet::empty(s.cells.len());
        let (i1, k) = ((c / g.x3_cells) as isize, (c % g.x3_cells) as isize);
        for di in -1..=1 {
            for dk in -1..=1 {
                if let Some(n) = cell_at(g, i1 + di, k + dk) {
                    set.insert(n);
                }
            }
        }
        set
    }

    /// Grows a piece from hostable sample `start` up to sample `limit` at most: its last
    /// sample, and the intersection under each drift (empty where that drift failed).
    fn grow(&self, start: usize, limit: usize) -> (usize, Vec<CellSet>) {
        let t0 = self.leg.samples[start].t;
        let step = self.grid.x1_step();
        let first = self.cells(start);
        let mut sets: Vec<CellSet> = self.drifts.iter().map(|_| first.clone()).collect();
        let mut end = start;
        while end < limit && self.hosting[end + 1].hostable() {
            let s = self.cells(end + 1);
            let dt = self.leg.samples[end + 1].t - t0;
            let next: Vec<CellSet> = self
                .drifts
                .iter()
                .zip(&sets)
                .map(|(&x2, set)| {
                    if set.is_empty() {
                        return set.clone();
                    }
                    // x₁ + x₂ dt must be a cell of the sample: x₁ is its cell turned back.
                    let shift = -(x2 * dt / step).round() as isize;
                    let mut n = set.clone();
                    n.intersect(&s.shifted(self.grid, shift));
                    n
                })
                .collect();
            if next.iter().all(CellSet::is_empty) {
                break;
            }
            sets = next;
            end += 1;
        }
        (end, sets)
    }

    /// The seeds of the intersections `sets` (one per drift), see the module docs.
    fn seeds(&self, sets: &[CellSet]) -> Vec<X> {
        // (depth, |drift|, component size, drift, cell)
        let mut candidates: Vec<(u32, f64, usize, usize, usize)> = Vec::new();
        for (d, set) in sets.iter().enumerate() {
            for component in components(self.grid, set) {
                let (cell, depth) = deepest(self.grid, &component);
                candidates.push((depth, self.drifts[d].abs(), component.count(), d, cell));
            }
        }
        candidates.sort_by(|a, b| {
            b.0.cmp(&a.0)
                .then(a.1.total_cmp(&b.1))
                .then(b.2.cmp(&a.2))
                .then(a.3.cmp(&b.3))
                .then(a.4.cmp(&b.4))
        });
        let mut taken: Vec<usize> = Vec::new();
        let mut out = Vec::new();
        for &(_, _, _, d, cell) in &candidates {
            if out.len() == MAX_SEEDS {
                break;
            }
            if taken.contains(&cell) {
                continue;
            }
            taken.push(cell);
            let p = self.grid.point(cell);
            out.push([p[0], self.drifts[d], p[1]]);
        }
        out
    }
}

/// The cell at x₁ index `i` (wrapped when periodic) and x₃ index `k`, if on the grid.
fn cell_at(grid: &Grid, i: isize, k: isize) -> Option<usize> {
    let n1 = grid.x1_cells as isize;
    if k < 0 || k >= grid.x3_cells as isize {
        return None;
    }
    let i = if grid.x1_periodic {
        i.rem_euclid(n1)
    } else {
        i
    };
    (0..n1)
        .contains(&i)
        .then(|| i as usize * grid.x3_cells + k as usize)
}

/// The eight neighbours of cell `c` on the grid.
fn neighbours(grid: &Grid, c: usize) -> impl Iterator<Item = usize> + '_ {
    let (i, k) = ((c / grid.x3_cells) as isize, (c % grid.x3_cells) as isize);
    (-1..=1)
        .flat_map(|di| (-1..=1).map(move |dk| (di, dk)))
        .filter(|&d| d != (0, 0))
        .filter_map(move |(di, dk)| cell_at(grid, i + di, k + dk))
}

/// The 8-connected components of `set`, in the order of their lowest cell.
fn components(grid: &Grid, set: &CellSet) -> Vec<CellSet> {
    let mut seen = CellSet::empty(set.len());
    let mut out = Vec::new();
    for c in set.iter() {
        if seen.contains(c) {
            continue;
        }
        let mut comp = CellSet::empty(set.len());
        let mut stack = vec![c];
        seen.insert(c);
        while let Some(x) = stack.pop() {
            comp.insert(x);
            for n in neighbours(grid, x) {
                if set.contains(n) && !seen.contains(n) {
                    seen.insert(n);
                    stack.push(n);
                }
            }
        }
        out.push(comp);
    }
    out
}

/// The deepest cell of `set` and its depth: rounds of erosion (a cell stays while all eight
/// neighbours are in the set; off-grid neighbours count as outside) it survives. Ties go to
/// the larger sum of the neighbours' depths, then the lower index.
fn deepest(grid: &Grid, set: &CellSet) -> (usize, u32) {
    let mut depth = vec![0u32; set.len()];
    let mut current = set.clone();
    let mut level = 0;
    while !current.is_empty() {
        for c in current.iter() {
            depth[c] = level;
        }
        let mut next = CellSet::empty(set.len());
        for c in current.iter() {
            let inner = neighbours(grid, c).filter(|&n| current.contains(n)).count() == 8;
            if inner {
                next.insert(c);
            }
        }
        current = next;
        level += 1;
    }
    let score = |c: usize| -> (u32, u32) {
        let around: u32 = neighbours(grid, c)
            .filter(|&n| set.contains(n))
            .map(|n| depth[n])
            .sum();
        (depth[c], around)
    };
    set.iter()
        .map(|c| (c, score(c)))
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map_or((0, 0), |(c, (d, _))| (c, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid {
            x1_cells: 12,
            x3_cells: 5,
            x1_rad: [0.0, std::f64::consts::TAU],
            x1_periodic: true,
            x3: [0.0, 1.0],
        }
    }

    fn set_of(g: &Grid, cells: &[(usize, usize)]) -> CellSet {
        let mut s = CellSet::empty(g.cells());
        for &(i, k) in cells {
            s.insert(i * g.x3_cells + k);
        }
        s
    }

    #[test]
    fn components_wrap_in_x1_and_the_deepest_cell_is_central() {
        let g = grid();
        // Cells x1 10, 11, 0, 1, 2 (wrapping) × x3 0..5, and one cell apart at x1 6.
        let mut cells: Vec<(usize, usize)> = [10, 11, 0, 1, 2]
            .iter()
            .flat_map(|&i| (0..5).map(move |k| (i, k)))
            .collect();
        cells.push((6, 2));
        let set = set_of(&g, &cells);
        let comps = components(&g, &set);
        assert_eq!(comps.len(), 2);
        assert_eq!(comps[0].count(), 25);
        assert_eq!(comps[1].count(), 1);
        let (c, depth) = deepest(&g, &comps[0]);
        // The middle: x1 cell 0, x3 index 2, two erosions deep (x3 ends are off-grid).
        assert_eq!((c / 5, c % 5, depth), (0, 2, 2));
        assert_eq!(deepest(&g, &comps[1]), (6 * 5 + 2, 0));
    }

    #[test]
    fn a_refined_only_sample_stands_for_its_nearest_cell_and_neighbours() {
        let g = grid();
        let at = g.point(3 * 5 + 4);
        let h = SampleHosting {
            worst: -1e-3,
            binding: Binding::Reach,
            best: at,
            cells: CellSet::empty(g.cells()),
        };
        let leg = crate::testing::CircularLeg {
            samples: 2,
            ..Default::default()
        }
        .build();
        let env = Envelope {
            grid: g,
            legs: vec![vec![h.clone(), h]],
            mission: Vec::new(),
        };
        let cut = Cut::new(&env, &leg, 0).unwrap();
        let cells: Vec<(usize, usize)> = cut.cells(0).iter().map(|c| (c / 5, c % 5)).collect();
        assert_eq!(cells, [(2, 3), (2, 4), (3, 3), (3, 4), (4, 3), (4, 4)]);
    }

    /// A 40-sample leg on a 12 × 5 grid: hostable bands of x₁ cells drifting by one cell every
    /// 8 samples, a jump of the band at sample 22 (no placement holds both sides), unhostable
    /// samples 10–12 and 31, and sample 5 hosted by its refined point only.
    fn synthetic() -> (Envelope, Leg) {
        let g = grid();
        let leg = crate::testing::CircularLeg {
            samples: 40,
            ..Default::default()
        }
        .build();
        let hosting = (0..40)
            .map(|i| {
                let unhostable = (10..=12).contains(&i) || i == 31;
                let start = i / 8 + if i >= 22 { 6 } else { 0 };
                let cells: Vec<(usize, usize)> = (start..start + 3)
                    .flat_map(|c| (1..4).map(move |k| (c % 12, k)))
                    .collect();
                SampleHosting {
                    worst: if unhostable { 0.2 } else { -0.1 },
                    binding: if i == 31 {
                        Binding::Floor
                    } else {
                        Binding::Reach
                    },
                    best: g.point(start * 5 + 2),
                    cells: if unhostable || i == 5 {
                        CellSet::empty(g.cells())
                    } else {
                        set_of(&g, &cells)
                    },
                }
            })
            .collect();
        let env = Envelope {
            grid: g,
            legs: vec![hosting],
            mission: Vec::new(),
        };
        (env, leg)
    }

    #[test]
    fn stretches_cover_the_leg_and_no_piece_spans_an_unhostable_sample() {
        let (env, leg) = synthetic();
        let h = &env.legs[0];
        let stretches = env.stretches(&leg, 0);
        let mut next = 0;
        for s in &stretches {
            let [a, b] = s.samples();
            assert_eq!(a, next, "{stretches:?}");
            next = b + 1;
            match s {
                Stretch::Hosted(p) => {
                    assert!(b > a);
                    assert!(h[a..=b].iter().all(SampleHosting::hostable), "{s:?}");
                    assert!(!p.seeds.is_empty(), "{s:?}");
                    // Greedy: the next hostable sample cannot join the piece.
                    if b + 1 < h.len() && h[b + 1].hostable() {
                        assert!(env.seeds(&leg, 0, [a, b + 1]).is_empty(), "{s:?}");
                    }
                }
                Stretch::NotHostable { binding, .. } => {
                    assert!(h[a..=b].iter().all(|x| !x.hostable()), "{s:?}");
                    let n: usize = binding.iter().map(|b| b.1).sum();
                    assert_eq!(n, b - a + 1);
                }
                Stretch::Lone { .. } => assert!(h[a].hostable()),
            }
        }
        assert_eq!(next, h.len());
        let spans: Vec<[usize; 2]> = stretches.iter().map(Stretch::samples).collect();
        assert_eq!(
            spans,
            [[0, 9], [10, 12], [13, 21], [22, 30], [31, 31], [32, 39]]
        );
        assert_eq!(
            stretches[4],
            Stretch::NotHostable {
                samples: [31, 31],
                binding: vec![(Binding::Floor, 1)]
            }
        );
        assert_eq!(env.pieces(&leg, 0).len(), 4);
        // An envelope of other legs gives no cut.
        assert!(env.stretches(&leg, 1).is_empty());
    }

    #[test]
    fn seeds_lie_in_every_samples_cells_along_their_drift() {
        let (env, leg) = synthetic();
        let cut = Cut::new(&env, &leg, 0).unwrap();
        let g = env.grid;
        for p in env.pieces(&leg, 0) {
            let [a, b] = p.samples;
            assert_eq!(env.seeds(&leg, 0, p.samples), p.seeds);
            for x in &p.seeds {
                for i in a..=b {
                    let dt = leg.samples[i].t - leg.samples[a].t;
                    let c = g.nearest([x[0] + x[1] * dt, x[2]]);
                    assert!(
                        cut.cells(i).contains(c),
                        "piece {:?} seed {x:?} sample {i}",
                        p.samples
                    );
                }
            }
        }
        // Seeds of part of a piece exist; of a range across an unhostable sample, none.
        assert!(!env.seeds(&leg, 0, [14, 18]).is_empty());
        assert!(env.seeds(&leg, 0, [8, 14]).is_empty());
    }
}
