//! Nothing a user owns is lost, and the work of a run is bounded: `--out` equal to an input,
//! symlinks and devices as `--out`, signals during the write, `--report DIR` problems, inputs
//! from a pipe and over the size limit, out-of-range and negative flag values, `--threads`
//! beyond the cores, runs whose verification would check too many states.

use crate::util::{run_in, Run};
use raffaello_mapper::plan;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The embedded mission cut to 300 samples (one leg): `dir/short.csv`.
fn short_mission(dir: &Path) -> PathBuf {
    crate::util::short_mission(dir, 300)
}

/// The names in `dir` (not recursive), sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn no_temp_files(dir: &Path) {
    let left: Vec<String> = names(dir)
        .into_iter()
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(
        left.is_empty(),
        "temp files left in {}: {left:?}",
        dir.display()
    );
}

fn refused(r: &Run, needles: &[&str]) {
    assert_eq!(r.code, 2, "exit {}:\n{}\n{}", r.code, r.stdout, r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "stderr lacks `{n}`: {}", r.stderr);
    }
}

#[test]
fn out_equal_to_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    let csv = std::fs::read(d.join("short.csv")).unwrap();
    let oem = std::fs::read(d.join("m/itokawa-sc.oem")).unwrap();
    let f = run_in(d, &["facility"], "");
    std::fs::write(d.join("f.toml"), &f.stdout).unwrap();
    std::os::unix::fs::symlink("short.csv", d.join("link.csv")).unwrap();
    std::fs::hard_link(d.join("short.csv"), d.join("hard.csv")).unwrap();
    let ccsds = [
        "--oem",
        "m/itokawa-sc.oem",
        "--aem",
        "m/itokawa-att.aem",
        "--sun-oem",
        "m/itokawa-sun.oem",
    ];
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["--csv", "short.csv", "--out", "short.csv"],
        vec!["--csv", "short.csv", "--out", "./m/../short.csv"],
        vec!["--csv", "short.csv", "--out", "link.csv"],
        vec!["--csv", "link.csv", "--out", "short.csv"],
        vec!["--csv", "short.csv", "--out", "hard.csv"],
        vec![
            "--csv",
            "short.csv",
            "--facility",
            "f.toml",
            "--out",
            "f.toml",
        ],
    ];
    let mut with_ccsds = ccsds.to_vec();
    with_ccsds.extend(["--out", "m/itokawa-sc.oem"]);
    cases.push(with_ccsds);
    for args in &cases {
        let r = run_in(d, args, "");
        refused(&r, &["--out", "refusing to overwrite an input"]);
    }
    // `--csv - < short.csv --out short.csv`: the file behind standard input is an input too.
    let out = Command::new(env!("CARGO_BIN_EXE_raffaello-map"))
        .args(["--csv", "-", "--out", "short.csv"])
        .current_dir(d)
        .stdin(std::fs::File::open(d.join("short.csv")).unwrap())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("refusing to overwrite an input"), "{err}");
    assert_eq!(std::fs::read(d.join("short.csv")).unwrap(), csv);
    assert_eq!(std::fs::read(d.join("m/itokawa-sc.oem")).unwrap(), oem);
    assert_eq!(std::fs::read_to_string(d.join("f.toml")).unwrap(), f.stdout);
    assert!(std::fs::symlink_metadata(d.join("link.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(!d.join("raffaello-plan.mcap").exists());
    no_temp_files(d);
}

#[test]
fn out_through_a_symlink_replaces_the_target_and_keeps_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    std::fs::create_dir(d.join("plans")).unwrap();
    std::fs::write(d.join("plans/old.mcap"), "old plan").unwrap();
    std::os::unix::fs::symlink("plans/old.mcap", d.join("current.mcap")).unwrap();
    // A dangling link: the plan is created where it points.
    std::os::unix::fs::symlink("plans/new.mcap", d.join("next.mcap")).unwrap();
    for (link, target) in [("current.mcap", "old.mcap"), ("next.mcap", "new.mcap")] {
        let r = run_in(d, &["--csv", "short.csv", "--quiet", "--out", link], "");
        assert_eq!(r.code, 0, "{}", r.stderr);
        let m = std::fs::symlink_metadata(d.join(link)).unwrap();
        assert!(m.file_type().is_symlink(), "{link} is no longer a symlink");
        let t = d.join("plans").join(target);
        assert!(std::fs::symlink_metadata(&t).unwrap().file_type().is_file());
        let p = plan::read(&std::fs::read(&t).unwrap()).unwrap();
        assert_eq!(p.legs.len(), 1);
        no_temp_files(d);
        no_temp_files(&d.join("plans"));
    }
}

#[test]
fn out_to_a_device_is_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    let r = run_in(
        d,
        &["--csv", "short.csv", "--quiet", "--out", "/dev/null"],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let m = std::fs::symlink_metadata("/dev/null").unwrap();
    assert!(m.file_type().is_char_device(), "/dev/null was replaced");
    assert_eq!(std::fs::read("/dev/null").unwrap().len(), 0);
}

/// Run a map of the short mission that holds its temp file for 20 s before the rename, send
/// `signal` once the temp file exists, and return the exit code.
fn signal_during_the_write(d: &Path, signal: libc::c_int) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_raffaello-map"))
        .args(["--csv", "short.csv", "--quiet", "--out", "p.mcap"])
        .env("RAFFAELLO_MAP_TEST_HOLD_TEMP_MS", "20000")
        .current_dir(d)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let tmp = d.join(format!(".p.mcap.tmp-{}", child.id()));
    let start = Instant::now();
    while !tmp.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temp file appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: sends a signal to our own child process.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
    let status = child.wait().unwrap();
    assert!(!tmp.exists(), "the temp file survived the signal");
    status.code()
}

#[test]
fn a_signal_during_the_write_removes_the_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    assert_eq!(signal_during_the_write(d, libc::SIGTERM), Some(143));
    assert_eq!(signal_during_the_write(d, libc::SIGINT), Some(130));
    assert!(!d.join("p.mcap").exists());
    no_temp_files(d);
}

#[test]
fn csv_from_standard_input_maps_and_hashes_the_bytes_it_parsed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    let text = std::fs::read_to_string(d.join("short.csv")).unwrap();
    let r = run_in(d, &["--csv", "-", "--quiet", "--out", "stdin.mcap"], &text);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = run_in(
        d,
        &["--csv", "short.csv", "--quiet", "--out", "file.mcap"],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let a = plan::read(&std::fs::read(d.join("stdin.mcap")).unwrap()).unwrap();
    let b = plan::read(&std::fs::read(d.join("file.mcap")).unwrap()).unwrap();
    let csv = |p: &plan::Plan| {
        p.record
            .inputs
            .iter()
            .find(|i| i.role == "csv")
            .cloned()
            .unwrap()
    };
    assert_eq!(csv(&a).name, "<stdin>");
    assert_eq!(csv(&a).sha256, plan::sha256_hex(text.as_bytes()));
    assert_eq!(csv(&a).sha256, csv(&b).sha256);
    assert_eq!(a.legs.len(), b.legs.len());
    for (x, y) in a.legs.iter().zip(&b.legs) {
        assert_eq!(x.record.summary.x, y.record.summary.x);
        assert_eq!(x.samples, y.samples);
    }
}

#[test]
fn inputs_over_the_size_limit_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A sparse 300 MiB file: refused from its size, nothing read.
    let big = std::fs::File::create(d.join("big.csv")).unwrap();
    big.set_len(300 << 20).unwrap();
    drop(big);
    let r = run_in(d, &["--csv", "big.csv"], "");
    refused(&r, &["big.csv", "input size limit of 256 MiB"]);
    // A device without end: read up to the limit, then refused.
    let r = run_in(d, &["--facility", "/dev/zero"], "");
    refused(&r, &["/dev/zero", "input size limit of 256 MiB"]);
    assert!(!d.join("raffaello-plan.mcap").exists());
}

#[test]
fn out_of_range_and_negative_flag_values_name_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: &[&[&str]] = &[
        &["--controller-rate", "1e9"],
        &["--controller-rate", "-250"],
        &["--leg-gap", "-1"],
        &["--leg-gap", "1e10"],
        &["--time-scale", "1e6"],
        &["--time-scale", "-1/60"],
        &["--length-scale", "-0.001"],
        &["--leg-duration", "1e7"],
        &["--leg-duration", "-60"],
        &["--threads", "-2"],
        &["verify", "p.mcap", "--controller-rate", "-1"],
        &["ik", "--tolerance", "-1e-6"],
        &["report", "--out", "r", "--landscape-leg", "-1"],
    ];
    for args in cases {
        let r = run_in(d, args, "");
        let flag = args.iter().rev().find(|a| a.starts_with("--")).unwrap();
        refused(&r, &[flag]);
        assert!(
            !r.stderr.contains("unexpected argument"),
            "{args:?}: {}",
            r.stderr
        );
    }
    let r = run_in(d, &["--controller-rate", "1e9"], "");
    assert!(
        r.stderr.contains("must be in [1, 1e4] Hz, got 1e9"),
        "{}",
        r.stderr
    );
    let r = run_in(d, &["--leg-gap", "-1"], "");
    assert!(
        r.stderr.contains("must be in [0, 1e6] s, got -1"),
        "{}",
        r.stderr
    );
    assert!(names(d).is_empty(), "{:?}", names(d));
}

#[test]
fn threads_beyond_the_cores_are_clamped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    let r = run_in(
        d,
        &[
            "--csv",
            "short.csv",
            "--threads",
            "65535",
            "--quiet",
            "--out",
            "many.mcap",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("--threads 65535 is more than the"),
        "{}",
        r.stderr
    );
    let r = run_in(
        d,
        &[
            "--csv",
            "short.csv",
            "--threads",
            "1",
            "--quiet",
            "--out",
            "one.mcap",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!r.stderr.contains("more than the"), "{}", r.stderr);
    assert_eq!(
        std::fs::read(d.join("many.mcap")).unwrap(),
        std::fs::read(d.join("one.mcap")).unwrap()
    );
}

#[test]
fn runs_verifying_more_than_the_state_bound_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    // One leg of 300 samples lasting 1e6 s: 1e6 s x 250 Hz + 300 = 2.50e8 states > 2e8.
    let start = Instant::now();
    let r = run_in(d, &["--csv", "short.csv", "--leg-duration", "1e6"], "");
    refused(
        &r,
        &[
            "2.50e8 states",
            "limit of 2e8",
            "--leg-duration",
            "--controller-rate",
        ],
    );
    // 1e5 s x 1e4 Hz = 1.00e9 states.
    let r = run_in(
        d,
        &[
            "--csv",
            "short.csv",
            "--leg-duration",
            "1e5",
            "--controller-rate",
            "1e4",
        ],
        "",
    );
    refused(&r, &["1.00e9 states", "--controller-rate 10000 Hz"]);
    // Refused before solving or verifying: far quicker than the minutes the work would take.
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    // 1e5 s x 250 Hz = 2.5e7 states: within the bound, so mapped.
    let r = run_in(
        d,
        &[
            "--csv",
            "short.csv",
            "--leg-duration",
            "1e5",
            "--quiet",
            "--out",
            "p.mcap",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    // `verify` of that plan at 1e4 Hz: 1e5 s x 1e4 Hz = 1.00e9 states, refused; at 250 Hz fine.
    let r = run_in(d, &["verify", "p.mcap", "--controller-rate", "1e4"], "");
    refused(&r, &["p.mcap", "1.00e9 states", "--controller-rate"]);
    let r = run_in(d, &["verify", "p.mcap", "--quiet"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(!d.join("raffaello-plan.mcap").exists());
}

#[test]
fn report_dir_problems_are_found_before_the_plan_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    std::fs::write(d.join("afile"), "mine").unwrap();
    let r = run_in(d, &["--csv", "short.csv", "--report", "afile"], "");
    refused(&r, &["--report afile", "not a directory"]);
    assert!(!d.join("raffaello-plan.mcap").exists());
    assert_eq!(std::fs::read_to_string(d.join("afile")).unwrap(), "mine");
    let r = run_in(d, &["report", "--out", "afile/sub"], "");
    refused(&r, &["--out afile/sub", "not a directory"]);
    let r = run_in(d, &["export-mission", "--out", "afile"], "");
    refused(&r, &["--out afile", "not a directory"]);
    assert_eq!(std::fs::read_to_string(d.join("afile")).unwrap(), "mine");
    // A failure that only shows while the report is written (a directory where index.html
    // goes, the last file) comes after the plan: the message says the plan is kept. The
    // mission comes from standard input: the landscape, written before index.html, is drawn
    // from the mission in memory, as there is no file to re-read.
    std::fs::create_dir_all(d.join("rep/index.html")).unwrap();
    let text = std::fs::read_to_string(d.join("short.csv")).unwrap();
    let r = run_in(
        d,
        &[
            "--csv", "-", "--quiet", "--report", "rep", "--out", "p.mcap",
        ],
        &text,
    );
    refused(
        &r,
        &[
            "report into rep failed",
            "the plan p.mcap is written and kept",
        ],
    );
    assert_eq!(
        plan::read(&std::fs::read(d.join("p.mcap")).unwrap())
            .unwrap()
            .legs
            .len(),
        1
    );
    assert!(
        d.join("rep/landscape.svg").is_file(),
        "{:?}",
        names(&d.join("rep"))
    );
    no_temp_files(d);
    no_temp_files(&d.join("rep"));
}

#[test]
fn combined_goals_without_motoros2_are_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        &["map", "--goals", "combined"][..],
        &["--goals", "combined", "--controller", "ros2-control"][..],
        &["map", "--goals", "combined", "--controller", "none"][..],
    ] {
        let r = run_in(d, args, "");
        refused(&r, &["--goals combined", "--controller motoros2"]);
    }
    let r = run_in(d, &["map", "--controller", "yaskawa"], "");
    refused(&r, &["--controller"]);
    // Nothing was written.
    assert!(names(d).is_empty(), "{:?}", names(d));
}

#[test]
fn motoros2_combined_goals_are_written_and_verified() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    short_mission(d);
    let r = run_in(
        d,
        &[
            "map",
            "--csv",
            "short.csv",
            "--controller",
            "motoros2",
            "--goals",
            "combined",
            "-o",
            "p.mcap",
            "-q",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let p = plan::read_file(&d.join("p.mcap")).unwrap();
    assert_eq!(p.record.goals.controller, plan::Controller::Motoros2);
    assert_eq!(p.record.goals.shape, plan::GoalShape::Combined);
    assert!(!p.legs.is_empty());
    for leg in &p.legs {
        assert_eq!(leg.goals.len(), 1);
        let g = &leg.goals[0].trajectory;
        assert_eq!(g.joint_names.len(), 12);
        assert!(g.points.len() <= 200);
    }
    let v = run_in(d, &["verify", "p.mcap"], "");
    assert_eq!(v.code, 0, "{}\n{}", v.stdout, v.stderr);
}
