//! `raffaello-map verify PLAN.mcap` on the default plan (embedded mission and facility: 12
//! legs, 2,893 samples, 1,080,387 states at 250 Hz), the binary run as a user runs it: read and
//! decode the plan, check every sample and every controller-rate instant between samples.
//! The plan is made once by `raffaello-map --quiet --out`.
//!
//! Run: `cargo bench --bench verify -- --warm-up-time 1 --measurement-time 5`. With
//! `VERIFY_BASELINE_BIN=/path/to/raffaello-map` a second binary (e.g. an earlier build) is
//! measured on the same plan in the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

fn run_verify(bin: &Path, plan: &Path) {
    let out = Command::new(bin)
        .arg("verify")
        .arg(plan)
        .output()
        .expect("run raffaello-map verify");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn verify(c: &mut Criterion) {
    let bin = Path::new(env!("CARGO_BIN_EXE_raffaello-map"));
    let dir = tempfile::tempdir().expect("temp dir");
    let plan = dir.path().join("plan.mcap");
    let status = Command::new(bin)
        .args(["--quiet", "--out"])
        .arg(&plan)
        .status()
        .expect("run raffaello-map");
    assert!(status.success());
    let mut g = c.benchmark_group("cli");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("verify/default-plan", |b| b.iter(|| run_verify(bin, &plan)));
    if let Some(base) = std::env::var_os("VERIFY_BASELINE_BIN") {
        let base = Path::new(&base).to_path_buf();
        g.bench_function("verify/default-plan/baseline", |b| {
            b.iter(|| run_verify(&base, &plan))
        });
    }
    g.finish();
}

criterion_group!(benches, verify);
criterion_main!(benches);
