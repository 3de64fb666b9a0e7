//! Leg solving on the embedded Itokawa mission: downsampling and splitting rules, every
//! returned feasible solution re-checked on every sample by `Constraints::check` (FK + parry,
//! no screening), nothing dropped, and bit-identical results for 1 and 2 threads.

use raffaello_mapper::constraints::{Constraints, DistanceBackend, JointState};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Leg;
use raffaello_mapper::mapping::MapperCore;
use raffaello_mapper::optimise::legs::{
    downsample_indices, initial_guess, solve, split_leg, starts, LegOutcome, LegStatus, Multistart,
    SolveSettings,
};

fn mission_legs() -> Vec<Leg> {
    raffaello_mapper::preprocess::legs(
        raffaello_mapper::mission::itokawa::mission(),
        &raffaello_mapper::preprocess::PreprocessSettings::default(),
    )
    .expect("embedded mission preprocesses")
}

/// The first `n` samples of a leg (times start at 0 already).
fn head(leg: &Leg, n: usize) -> Leg {
    let mut l = leg.clone();
    l.samples.truncate(n.min(leg.samples.len()));
    l.mission_range = (
        l.samples[0].mission_index,
        l.samples[l.samples.len() - 1].mission_index,
    );
    l
}

/// Independent feasibility check of an outcome: FK of the plan's joints, reach from IK,
/// distances from parry.
fn recheck(f: &Facility, o: &LegOutcome) -> usize {
    let c = Constraints::new(f, o.leg.hemisphere, SolveSettings::default().collision).unwrap();
    let mut v = Vec::new();
    let mut bad = 0;
    assert_eq!(
        o.eval.samples.len(),
        o.leg.samples.len(),
        "full-resolution eval"
    );
    for s in &o.eval.samples {
        let state = s.robots.map(|r| JointState {
            q: r.q,
            qdot: r.qdot,
        });
        c.check(&state, DistanceBackend::Parry, &mut v).unwrap();
        bad += v.len();
    }
    bad
}

#[test]
fn downsampling_matches_the_thesis_counts() {
    for (n, m) in [(211, 54), (213, 54), (106, 54), (328, 56)] {
        let idx = downsample_indices(n, 50).unwrap();
        assert_eq!(idx.len(), m, "{n}");
        assert_eq!(idx[0], 0);
        assert_eq!(*idx.last().unwrap(), n - 1);
        assert!(idx.windows(2).all(|w| w[0] < w[1]));
    }
    assert!(downsample_indices(50, 50).is_none());
    assert!(downsample_indices(10, 50).is_none());
    assert_eq!(downsample_indices(51, 50).unwrap().len(), 51);
}

#[test]
fn split_halves_overlap_and_rebase_time() {
    let legs = mission_legs();
    let leg = &legs[0];
    let n = leg.samples.len();
    let (a, b) = split_leg(leg, 2).unwrap();
    assert_eq!(a.samples.len() + b.samples.len(), n + 5);
    assert_eq!(a.samples[0], leg.samples[0]);
    assert_eq!(
        b.samples.last().unwrap().mission_index,
        leg.samples[n - 1].mission_index
    );
    assert_eq!(b.samples[0].t, 0.0);
    assert_eq!(b.mission_range.0, leg.samples[n / 2 - 2].mission_index);
    assert!(b.t0_mission > leg.t0_mission);
    let tiny = head(leg, 3);
    assert!(split_leg(&tiny, 2).is_none());
}

#[test]
fn solved_legs_are_feasible_on_every_sample_and_nothing_is_dropped() {
    let f = Facility::raffaello();
    let legs: Vec<Leg> = mission_legs().iter().take(3).map(|l| head(l, 70)).collect();
    let s = SolveSettings {
        max_split_depth: 1,
        ..SolveSettings::default()
    };
    let out = solve(&f, &legs, &s, None);
    for l in &legs {
        assert!(
            out.iter().any(|o| o.leg.id == l.id),
            "leg {} reported",
            l.id
        );
    }
    let mut labels: Vec<_> = out.iter().map(|o| o.label.clone()).collect();
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), out.len());
    for o in &out {
        match o.status {
            LegStatus::Converged | LegStatus::Stalled => {
                assert!(o.max_constraint <= 0.0, "{}: {}", o.label, o.max_constraint);
                assert_eq!(recheck(&f, o), 0, "{} re-check", o.label);
            }
            _ => assert!(
                o.depth == s.max_split_depth || o.leg.samples.len() < 4,
                "{}",
                o.label
            ),
        }
    }
}

#[test]
fn results_are_bit_identical_for_one_and_two_threads() {
    let f = Facility::raffaello();
    let legs: Vec<Leg> = mission_legs()
        .iter()
        .skip(1)
        .take(3)
        .map(|l| head(l, 30))
        .collect();
    let run = |threads| {
        let s = SolveSettings {
            threads: Some(threads),
            max_split_depth: 1,
            multistart: raffaello_mapper::optimise::legs::Multistart {
                x1_starts: 2,
                x3_starts: vec![0.5],
                ..raffaello_mapper::optimise::legs::Multistart::default()
            },
            ..SolveSettings::default()
        };
        solve(&f, &legs, &s, None)
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert_eq!(p.label, q.label);
        assert_eq!(p.x.map(f64::to_bits), q.x.map(f64::to_bits));
        assert_eq!(p.cost.to_bits(), q.cost.to_bits());
        assert_eq!(p.max_constraint.to_bits(), q.max_constraint.to_bits());
        assert_eq!(p.status, q.status);
        assert_eq!((p.iterations, p.evaluations), (q.iterations, q.evaluations));
        assert_eq!(p.eval, q.eval);
    }
}

#[test]
fn rescue_seeds_never_worsen_a_leg_and_rescue_some() {
    // The grid-seeded rescue only replaces the thesis start's result by a better one. On the
    // morning-side fixture, whole legs 3, 9 and 10 end infeasible (or at the iteration limit)
    // from the thesis start alone and converge from a grid seed.
    let (f, legs) = crate::fixtures::setup();
    let no_rescue = SolveSettings {
        multistart: raffaello_mapper::optimise::legs::Multistart {
            rescue_seeds: 0,
            ..Default::default()
        },
        ..SolveSettings::default()
    };
    let with = SolveSettings::default();
    let rank = |o: &LegOutcome| match o.status {
        LegStatus::Converged => 0,
        LegStatus::Stalled => 1,
        _ => 2,
    };
    let mut rescued = Vec::new();
    for leg in &legs {
        let a =
            raffaello_mapper::optimise::legs::solve_one(&f, leg, &no_rescue, "a".into(), None, 0);
        let b = raffaello_mapper::optimise::legs::solve_one(&f, leg, &with, "b".into(), None, 0);
        assert!(
            rank(&b) <= rank(&a),
            "leg {}: {:?} → {:?}",
            leg.id,
            a.status,
            b.status
        );
        if rank(&b) < 2 {
            assert_eq!(recheck(&f, &b), 0, "leg {}: infeasible x returned", leg.id);
        }
        if rank(&b) < rank(&a) {
            rescued.push(leg.id);
        }
    }
    assert!(rescued.len() >= 2, "rescued legs: {rescued:?}");
}

#[test]
fn the_start_list_is_the_initial_guess_turned_about_x1_for_each_x3() {
    let f = Facility::raffaello();
    let legs = mission_legs();
    let core = MapperCore::new(&f, &legs[1]).expect("core");
    let ms = Multistart {
        x1_starts: 4,
        x3_starts: vec![0.3, 0.9, 5.0],
        ..Multistart::default()
    };
    let list = starts(&core, &ms);
    assert_eq!(list.len(), 12, "x1_starts × x3_starts starts");
    let [lo, hi] = f.bounds.x1_rad;
    for (j, &x3) in ms.x3_starts.iter().enumerate() {
        let x0 = initial_guess(&core, x3);
        assert!(
            (list[4 * j][0] - x0[0]).abs() < 1e-12,
            "the guess comes first"
        );
        for k in 0..4 {
            let p = list[4 * j + k];
            assert!((lo..hi).contains(&p[0]), "x1 wrapped: {p:?}");
            assert_eq!((p[1], p[2]), (x0[1], x0[2]));
            let turn = (p[0] - x0[0]).rem_euclid(hi - lo);
            let want = (hi - lo) * k as f64 / 4.0;
            let off = (turn - want).abs();
            assert!(
                off.min((hi - lo) - off) < 1e-9,
                "start {k}: turned by {turn}"
            );
        }
    }
    assert_eq!(list[8][2], f.bounds.x3[1], "x3 clamped into its bounds");
    // The default is the thesis' single start.
    assert_eq!(
        starts(&core, &Multistart::default()),
        vec![initial_guess(&core, 0.5)]
    );
}
