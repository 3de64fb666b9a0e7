//! Coverage of the generated families (`mission::generate::families()`, 32 missions) in the
//! embedded facility, and the run time's growth with the samples.
//!
//! Before the medians, one printed run lists for every family mission at δ_L = 1/2000 and
//! 1/669 its samples, the samples the hosting envelope calls hostable, the hostable samples
//! the plan maps and their share. Then the medians:
//! - `coverage/families_1_2000`, `coverage/families_1_669`: `run::map` over the whole family
//!   (one after the other);
//! - `coverage/embedded_1_*`, `coverage/seventy_days_1_*`: the embedded mission (2,881
//!   samples) and `seventy_days()` (20,161), whose ratio is issue 12's linearity figure
//!   (≤ 15× the default run's time at any scale).
//!
//! Run: `cargo bench -p raffaello-mapper --bench coverage -- --warm-up-time 1 --measurement-time 10`
//! (`-- families` or `-- embedded\|seventy` for one part).

use std::collections::BTreeSet;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::mission::generate::{families, seventy_days};
use raffaello_mapper::mission::{itokawa, Mission};
use raffaello_mapper::run::{self, MapSettings};

const SCALES: [(f64, &str); 2] = [(1.0 / 2000.0, "1_2000"), (1.0 / 669.0, "1_669")];

fn settings(scale: f64) -> MapSettings {
    let mut s = MapSettings::default();
    s.preprocess.length_scale = scale;
    s.solve.threads = Some(2);
    s
}

/// Samples, hostable samples, hostable samples mapped.
fn coverage(m: &Mission, f: &Facility, s: &MapSettings) -> (usize, usize, usize) {
    let r = run::map(m, f, s, None).expect("map");
    let hostable: BTreeSet<usize> = r
        .envelope
        .mission
        .iter()
        .enumerate()
        .filter(|(_, h)| h.hostable)
        .map(|(k, _)| k)
        .collect();
    let mut mapped = BTreeSet::new();
    for p in r.pieces.iter().filter(|p| p.in_plan()) {
        mapped.extend(p.outcome.leg.samples.iter().map(|x| x.mission_index));
    }
    (
        m.samples.len(),
        hostable.len(),
        mapped.intersection(&hostable).count(),
    )
}

fn print_once(missions: &[(String, Mission)], f: &Facility) {
    for (scale, _) in SCALES {
        println!(
            "{:<60} {:>7} {:>8} {:>7} {:>7}   at 1/{:.0}",
            "mission",
            "samples",
            "hostable",
            "mapped",
            "share",
            1.0 / scale
        );
        let s = settings(scale);
        for (name, m) in missions {
            let (n, h, k) = coverage(m, f, &s);
            let share = if h == 0 {
                "-".into()
            } else {
                format!("{:.1}%", 100.0 * k as f64 / h as f64)
            };
            println!("{name:<60} {n:>7} {h:>8} {k:>7} {share:>7}");
        }
    }
}

fn benches(c: &mut Criterion) {
    let f = Facility::raffaello();
    let fam: Vec<(String, Mission)> = families().iter().map(|s| (s.name(), s.mission())).collect();
    let embedded = itokawa::mission();
    let long = seventy_days().mission();
    let mut g = c.benchmark_group("coverage");
    g.sample_size(10);
    let mut printed = false;
    for (scale, tag) in SCALES {
        let s = settings(scale);
        g.bench_function(format!("families_{tag}"), |b| {
            if !printed {
                print_once(&fam, &f);
                printed = true;
            }
            b.iter(|| {
                for (_, m) in &fam {
                    black_box(run::map(m, &f, &s, None).expect("map"));
                }
            })
        });
    }
    for (scale, tag) in SCALES {
        let s = settings(scale);
        g.bench_function(format!("embedded_{tag}"), |b| {
            b.iter(|| black_box(run::map(embedded, &f, &s, None).expect("map")))
        });
        g.bench_function(format!("seventy_days_{tag}"), |b| {
            b.iter(|| black_box(run::map(&long, &f, &s, None).expect("map")))
        });
    }
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
