//! The solve step of the default run: the embedded mission and facility at the run's defaults
//! (`MapSettings::default()`: δ_L = 1/2000, the hosting envelope computed once outside the
//! timing), every leg cut and seeded by the envelope and its hosted pieces solved
//! (`legs::solve_hosted`: downsampled, rescue starts and slicer on, each piece certified in
//! continuous time, its ramps included) on 1 and 2 threads: criterion medians of the whole
//! mission, after one printed run of each that lists every piece and checks that both thread
//! counts give bit-identical solutions; and
//! the continuous-time check of the accepted pieces alone (`legs/certify_check_1_thread`:
//! `check_motion` at 250 Hz on every piece, the part of the solve `Certify` adds), whose
//! median over `whole_mission_1_thread`'s is the check's share of the solve.
//!
//! Run: `cargo bench -p raffaello-mapper --bench legs -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use raffaello_mapper::constraints::{check_motion, CollisionModel, Constraints};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::optimise::legs::{solve_hosted, timed_states, LegStatus, SolveSettings};
use raffaello_mapper::run::{self, MapSettings};

fn benches(c: &mut Criterion) {
    let settings = MapSettings::default();
    let hosted = run::envelope(
        raffaello_mapper::mission::itokawa::mission(),
        &Facility::raffaello(),
        &settings,
    )
    .expect("embedded mission");
    let (f, legs, envelope) = (&hosted.facility, &hosted.legs, &hosted.envelope);
    let samples: usize = legs.iter().map(|l| l.samples.len()).sum();
    let s1 = SolveSettings {
        threads: Some(1),
        ..settings.solve.clone()
    };
    let s2 = SolveSettings {
        threads: Some(2),
        ..settings.solve.clone()
    };
    let solve = |s: &SolveSettings| solve_hosted(f, legs, envelope, s, None);
    let t = std::time::Instant::now();
    let out = solve(&s1);
    let t1 = t.elapsed();
    let t = std::time::Instant::now();
    let out2 = solve(&s2);
    let t2 = t.elapsed();
    let same = out.len() == out2.len()
        && out
            .iter()
            .zip(&out2)
            .all(|(a, b)| a.x.map(f64::to_bits) == b.x.map(f64::to_bits));
    eprintln!("whole mission: 1 thread {t1:?}, 2 threads {t2:?}, identical x: {same}");
    let conv = out
        .iter()
        .filter(|o| o.status == LegStatus::Converged)
        .count();
    eprintln!(
        "mission: {} legs, {samples} samples -> {} pieces, {conv} converged",
        legs.len(),
        out.len()
    );
    for o in &out {
        eprintln!(
            "  {} depth {} n {} {:?} cost {:.4} max c {:.2e} it {} ev {}",
            o.label,
            o.depth,
            o.leg.samples.len(),
            o.status,
            o.cost,
            o.max_constraint,
            o.iterations,
            o.evaluations
        );
    }
    let mut g = c.benchmark_group("legs");
    g.sample_size(10);
    for (threads, s) in [(1usize, &s1), (2, &s2)] {
        g.bench_function(format!("whole_mission_{threads}_thread"), |b| {
            b.iter(|| black_box(solve(s)))
        });
    }
    let checks: Vec<_> = out
        .iter()
        .filter(|o| o.motion.is_some())
        .map(|o| {
            let c = Constraints::new(f, o.leg.hemisphere, CollisionModel::default()).unwrap();
            (c, timed_states(&o.eval))
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    g.bench_function("certify_check_1_thread", |b| {
        b.iter(|| {
            pool.install(|| {
                for (c, states) in &checks {
                    black_box(check_motion(c, states, 250.0).unwrap());
                }
            })
        })
    });
    g.finish();
}

criterion_group!(legs_benches, benches);
criterion_main!(legs_benches);
