//! The whole default run, as a user runs it: `raffaello-map --quiet --out DIR/plan.mcap`
//! (embedded mission and facility, all legs solved, validated, encoded, verified at 250 Hz
//! and written). Target (issue 12): ≤ 1 s wall on the 2-core reference machine.
//!
//! Run: `cargo bench --bench default_run -- --warm-up-time 1 --measurement-time 20`. With
//! `DEFAULT_RUN_BASELINE_BIN=/path/to/raffaello-map` a second binary (e.g. an earlier build)
//! is measured in the same run, for a ratio on the same machine state.

use criterion::{criterion_group, criterion_main, Criterion};
use std::process::{Command, Stdio};
use std::time::Duration;

fn default_run(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("plan.mcap");
    let mut g = c.benchmark_group("cli");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    // The default run leaves out the samples the embedded facility cannot host and exits 1
    // (pieces left out), with the plan of the others written: a run counts when it wrote it.
    let run = |bin: &std::path::Path| {
        let _ = std::fs::remove_file(&out);
        let status = Command::new(bin)
            .args(["--quiet", "--out"])
            .arg(&out)
            .stderr(Stdio::null())
            .status()
            .expect("run raffaello-map");
        assert!(matches!(status.code(), Some(0 | 1)), "{status}");
        assert!(out.exists(), "no plan written ({status})");
    };
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_raffaello-map"));
    g.bench_function("map/default/embedded-itokawa", |b| b.iter(|| run(bin)));
    if let Some(base) = std::env::var_os("DEFAULT_RUN_BASELINE_BIN") {
        let base = std::path::PathBuf::from(base);
        g.bench_function("map/default/embedded-itokawa/baseline", |b| {
            b.iter(|| run(&base))
        });
    }
    g.finish();
}

criterion_group!(benches, default_run);
criterion_main!(benches);
