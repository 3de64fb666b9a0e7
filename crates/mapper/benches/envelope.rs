//! The hosting envelope ([`raffaello_mapper::envelope`]) at the default settings: the
//! embedded mission (2,881 samples) on 1 and 2 threads, and the 70-day orbit of
//! `mission::generate::seventy_days` (20,161 samples, issue 12's ≤ 5 s on 2 threads) on 2.
//! Before the medians, one printed run of each lists the hostable share and checks that both
//! thread counts give the same envelope.
//!
//! Run: `cargo bench -p raffaello-mapper --bench envelope -- --warm-up-time 1 --measurement-time 10`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::Mission;
use raffaello_mapper::run::{self, MapSettings};

fn settings(threads: usize) -> MapSettings {
    let mut s = MapSettings::default();
    s.envelope.threads = Some(threads);
    s.solve.threads = Some(threads);
    s
}

fn once(name: &str, m: &Mission, f: &Facility) {
    let t = std::time::Instant::now();
    let a = run::envelope(m, f, &settings(1))
        .expect("envelope")
        .envelope;
    let t1 = t.elapsed();
    let t = std::time::Instant::now();
    let b = run::envelope(m, f, &settings(2))
        .expect("envelope")
        .envelope;
    let t2 = t.elapsed();
    let same = a.mission.len() == b.mission.len()
        && a.mission
            .iter()
            .zip(&b.mission)
            .all(|(x, y)| x.hostable == y.hostable && x.worst.to_bits() == y.worst.to_bits());
    println!(
        "{name}: {} samples, {} hostable ({:.1} %), bindings {:?}; 1 thread {:.2} s, 2 threads {:.2} s, identical: {same}",
        a.mission_samples(),
        a.hostable(),
        100.0 * a.share(),
        a.bindings(),
        t1.as_secs_f64(),
        t2.as_secs_f64()
    );
    assert!(same, "{name}: the envelope depends on the thread count");
}

fn benches(c: &mut Criterion) {
    let f = Facility::raffaello();
    let embedded = raffaello_mapper::mission::itokawa::mission();
    let long = raffaello_mapper::mission::generate::seventy_days().mission();
    once("embedded", embedded, &f);
    once("seventy_days", &long, &f);
    let mut g = c.benchmark_group("envelope");
    g.sample_size(10);
    for threads in [1, 2] {
        let s = settings(threads);
        g.bench_function(format!("embedded_{threads}_threads"), |b| {
            b.iter(|| black_box(run::envelope(embedded, &f, &s).expect("envelope")))
        });
    }
    let s = settings(2);
    g.bench_function("seventy_days_2_threads", |b| {
        b.iter(|| black_box(run::envelope(&long, &f, &s).expect("envelope")))
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
