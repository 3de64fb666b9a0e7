//! `envelope`, `--scan-scale`, `--length-scale auto`, and a run that can host nothing: the
//! JSON fields against each other and against `map`, the chosen scale against a scan, the
//! plain exit-1 message, bad flags.

use crate::util::{run_in, short_mission};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan;
use serde_json::Value;
use std::path::Path;

/// Samples of the short mission (one northern leg of the embedded mission).
const SHORT: usize = 300;

fn json(stdout: &str) -> Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

fn uint(v: &Value, key: &str) -> usize {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("`{key}` is not an integer: {v}")) as usize
}

/// `envelope --json` on `args`, exit 0.
fn envelope_json(dir: &Path, args: &[&str]) -> Value {
    let mut a = vec!["envelope", "--threads", "2", "--json"];
    a.extend_from_slice(args);
    let r = run_in(dir, &a, "");
    assert_eq!(r.code, 0, "{a:?}: {}\n{}", r.stdout, r.stderr);
    json(&r.stdout)
}

/// Sum of the `samples` of a `bindings` array.
fn binding_samples(b: &Value) -> usize {
    b.as_array()
        .unwrap()
        .iter()
        .map(|e| uint(e, "samples"))
        .sum()
}

/// The invariants of one envelope object: shares, ranges covering the mission in order,
/// binding counts adding up.
fn check_envelope_object(v: &Value) {
    let n = uint(v, "mission_samples");
    let h = uint(v, "hostable");
    assert!(n > 0 && h <= n, "{v}");
    let share = v["share"].as_f64().unwrap();
    assert!((share - h as f64 / n as f64).abs() < 1e-12, "{v}");
    assert_eq!(binding_samples(&v["bindings"]), n - h, "{v}");
    let ranges = v["ranges"].as_array().unwrap();
    let mut next = 0;
    let mut hostable = 0;
    let mut prev: Option<bool> = None;
    for r in ranges {
        let s = &r["samples"];
        let (a, b) = (
            s[0].as_u64().unwrap() as usize,
            s[1].as_u64().unwrap() as usize,
        );
        assert_eq!(a, next, "ranges not contiguous: {r}");
        assert!(b >= a, "{r}");
        let t = &r["t_s"];
        assert!(t[0].as_f64().unwrap() <= t[1].as_f64().unwrap(), "{r}");
        let is_h = r["hostable"].as_bool().unwrap();
        assert_ne!(prev, Some(is_h), "two neighbouring ranges alike: {r}");
        prev = Some(is_h);
        let len = b - a + 1;
        if is_h {
            hostable += len;
            assert_eq!(binding_samples(&r["bindings"]), 0, "{r}");
        } else {
            assert_eq!(binding_samples(&r["bindings"]), len, "{r}");
        }
        next = b + 1;
    }
    assert_eq!(next, n, "ranges do not end at the last sample");
    assert_eq!(hostable, h);
}

#[test]
fn envelope_on_the_embedded_mission_summary_and_json_agree() {
    let dir = tempfile::tempdir().unwrap();
    let v = envelope_json(dir.path(), &[]);
    check_envelope_object(&v);
    let n = uint(&v, "mission_samples");
    // The embedded mission as exported has as many samples.
    let r = run_in(dir.path(), &["export-mission", "--out", "m"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let csv = std::fs::read_to_string(dir.path().join("m/itokawa.csv")).unwrap();
    let rows = csv
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit() || c == '-'))
        .count();
    assert_eq!(n, rows);
    assert_eq!(v["length_scale"], Facility::raffaello().mockup.delta_l);
    assert!(v["length_scale_search"].is_null());
    // The summary says the same in words; nothing is written.
    let r = run_in(dir.path(), &["envelope", "--threads", "2"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let h = uint(&v, "hostable");
    assert!(
        r.stdout
            .contains(&format!("hostable: {h} of {n} mission samples")),
        "{}",
        r.stdout
    );
    if h < n {
        assert!(
            r.stdout.contains("time ranges not hostable"),
            "{}",
            r.stdout
        );
    }
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "only the exported mission: {names:?}");
}

#[test]
fn envelope_and_map_count_the_same_hostable_samples() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    let v = envelope_json(dir.path(), &["--csv", csv]);
    check_envelope_object(&v);
    assert_eq!(uint(&v, "mission_samples"), SHORT);
    let r = run_in(
        dir.path(),
        &[
            "map",
            "--threads",
            "2",
            "--json",
            "--csv",
            csv,
            "--out",
            "p.mcap",
        ],
        "",
    );
    let m = json(&r.stdout);
    // Exit 1 only for hostable pieces left out (`skipped`); those not hostable are no failure.
    let skipped = m["skipped"].as_array().unwrap();
    assert_eq!(r.code, i32::from(!skipped.is_empty()), "{}", r.stderr);
    assert_eq!(m["ok"], skipped.is_empty());
    assert_eq!(m["coverage"]["mission_samples"], v["mission_samples"]);
    assert_eq!(m["coverage"]["hostable"], v["hostable"]);
    assert!(
        uint(&m["coverage"], "mapped") <= uint(&v, "hostable"),
        "{m}"
    );
    assert_eq!(m["length_scale"], v["length_scale"]);
}

/// The short mission's scan at `scales`: rows in the order given.
fn scan(dir: &Path, csv: &str, scales: &str) -> Vec<Value> {
    let v = envelope_json(dir, &["--csv", csv, "--scan-scale", scales]);
    assert_eq!(uint(&v, "mission_samples"), SHORT);
    v["scales"].as_array().unwrap().clone()
}

#[test]
fn scan_scale_rows_are_plausible_and_match_single_envelopes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    let rows = scan(dir.path(), csv, "1/50,1/2000,1/3000,1/100000");
    let got: Vec<f64> = rows
        .iter()
        .map(|r| r["length_scale"].as_f64().unwrap())
        .collect();
    assert_eq!(
        got,
        vec![1.0 / 50.0, 1.0 / 2000.0, 1.0 / 3000.0, 1.0 / 100000.0]
    );
    for r in &rows {
        let (n, h) = (uint(r, "mission_samples"), uint(r, "hostable"));
        assert_eq!(n, SHORT);
        assert!((r["share"].as_f64().unwrap() - h as f64 / n as f64).abs() < 1e-12);
        assert_eq!(r["binding"].is_null(), h == n, "{r}");
    }
    // At 1/50 the 1-2 km mission is tens of metres across: out of reach everywhere. At
    // 1/100,000 the camera sits centimetres from the mock-up: nothing is hostable either.
    assert_eq!(uint(&rows[0], "hostable"), 0, "{:?}", rows[0]);
    assert_eq!(rows[0]["binding"], "reach");
    assert_eq!(uint(&rows[3], "hostable"), 0, "{:?}", rows[3]);
    // The facility's own scale hosts the leg the facility was built for.
    assert!(rows[2]["share"].as_f64().unwrap() > 0.5, "{:?}", rows[2]);
    // Each row is the envelope at that scale.
    for r in &rows[1..3] {
        let s = r["length_scale"].as_f64().unwrap().to_string();
        let v = envelope_json(dir.path(), &["--csv", csv, "--length-scale", &s]);
        assert_eq!(v["hostable"], r["hostable"], "{s}");
    }
    // The text table has a row per scale.
    let r = run_in(
        dir.path(),
        &[
            "envelope",
            "--threads",
            "2",
            "--csv",
            csv,
            "--scan-scale",
            "1/2000,1/3000",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("2000") && r.stdout.contains("3000"),
        "{}",
        r.stdout
    );
}

#[test]
fn length_scale_auto_from_a_list_picks_the_largest_passing_entry_and_the_plan_records_it() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    let list = "1/669,1/2000,1/3000";
    let min = 0.9;
    let rows = scan(dir.path(), csv, list);
    let expected = rows
        .iter()
        .filter(|r| r["share"].as_f64().unwrap() >= min && uint(r, "hostable") > 0)
        .map(|r| r["length_scale"].as_f64().unwrap())
        .fold(None, |a: Option<f64>, s| Some(a.map_or(s, |a| a.max(s))))
        .expect("some entry of the list hosts 90 % of the short mission");
    let auto = format!("auto:{list}");
    let min_s = min.to_string();
    let v = envelope_json(
        dir.path(),
        &[
            "--csv",
            csv,
            "--length-scale",
            &auto,
            "--min-coverage",
            &min_s,
        ],
    );
    assert_eq!(v["length_scale"].as_f64().unwrap(), expected, "{v}");
    assert_eq!(
        v["length_scale_search"]["chosen"].as_f64().unwrap(),
        expected
    );
    assert!(v["share"].as_f64().unwrap() >= min);
    // map uses it, says so, and the plan records it.
    let r = run_in(
        dir.path(),
        &[
            "map",
            "--threads",
            "2",
            "--csv",
            csv,
            "--length-scale",
            &auto,
            "--min-coverage",
            &min_s,
            "--out",
            "p.mcap",
        ],
        "",
    );
    // Exit 1 exactly when a hostable piece was left out (each then has its own line).
    assert_eq!(
        r.code,
        i32::from(r.stdout.contains("\nleft out: piece ")),
        "{}\n{}",
        r.stdout,
        r.stderr
    );
    assert!(
        r.stdout.contains("chosen by --length-scale auto"),
        "{}",
        r.stdout
    );
    let p = plan::read(&std::fs::read(dir.path().join("p.mcap")).unwrap()).unwrap();
    assert_eq!(p.record.preprocess.length_scale, expected);
}

#[test]
fn length_scale_auto_search_reaches_min_coverage_and_is_the_largest_on_its_grid() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    let v = envelope_json(dir.path(), &["--csv", csv, "--length-scale", "auto"]);
    let chosen = v["length_scale"].as_f64().unwrap();
    assert!(v["share"].as_f64().unwrap() >= 0.95, "{v}");
    let n = 1.0 / chosen;
    assert!(
        (n - n.round()).abs() < 1e-6 * n,
        "1/N with N whole: {chosen}"
    );
    // Every scale tried above the chosen one fails; the chosen one's row is the envelope's.
    let scanned = v["length_scale_search"]["scanned"].as_array().unwrap();
    for r in scanned {
        let s = r["length_scale"].as_f64().unwrap();
        if s > chosen {
            assert!(r["share"].as_f64().unwrap() < 0.95, "{r}");
        }
        if s == chosen {
            assert_eq!(r["hostable"], v["hostable"]);
        }
    }
    // Independent check: the chosen scale on its own hosts as much; one 10 % larger does not
    // reach the threshold (the bisection ends within a few % of the edge).
    let s = chosen.to_string();
    let w = envelope_json(dir.path(), &["--csv", csv, "--length-scale", &s]);
    assert_eq!(w["hostable"], v["hostable"]);
    let larger = (chosen * 1.1).to_string();
    let w = envelope_json(dir.path(), &["--csv", csv, "--length-scale", &larger]);
    assert!(w["share"].as_f64().unwrap() < 0.95, "{w}");
}

#[test]
fn nothing_hostable_is_one_plain_message_exit_1_and_no_plan() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    for cmd in ["map", "envelope"] {
        let run = |extra: &[&str]| {
            let mut args = vec![
                cmd,
                "--threads",
                "2",
                "--csv",
                csv,
                "--length-scale",
                "1/100000",
                "--quiet",
            ];
            args.extend_from_slice(extra);
            run_in(dir.path(), &args, "")
        };
        let r = run(&[]);
        assert_eq!(r.code, 1, "{cmd}: {}\n{}", r.stdout, r.stderr);
        let lines: Vec<&str> = r.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{cmd}: one message: {}", r.stderr);
        let m = lines[0];
        for word in [
            "nothing hostable",
            "1/100000",
            "--lamp auto",
            "--length-scale",
        ] {
            assert!(m.contains(word), "{cmd}: `{word}` missing: {m}");
        }
        assert!(
            m.contains(&format!("0 of {} mission samples", SHORT)),
            "{m}"
        );
        assert!(!dir.path().join("raffaello-plan.mcap").exists(), "{cmd}");
        // With the lamp searched, the message does not send the user back to --lamp auto.
        let r = run(&["--lamp", "auto"]);
        assert_eq!(r.code, 1, "{cmd} --lamp auto: {}\n{}", r.stdout, r.stderr);
        let m = r.stderr.trim();
        assert!(m.contains("nothing hostable"), "{m}");
        assert!(m.contains("[lamp_region]"), "{m}");
        assert!(!m.contains("--lamp auto"), "{m}");
        assert!(!dir.path().join("raffaello-plan.mcap").exists(), "{cmd}");
    }
}

#[test]
fn bad_envelope_and_scale_flags_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &["map", "--length-scale", "auto:1/669,,1/2000"],
            "--length-scale",
        ),
        (&["map", "--length-scale", "automatic"], "--length-scale"),
        (
            &[
                "envelope",
                "--length-scale",
                "auto",
                "--min-coverage",
                "1.5",
            ],
            "--min-coverage",
        ),
        (&["envelope", "--min-coverage", "0.9"], "--min-coverage"),
        (&["envelope", "--scan-scale", "1/2000,abc"], "--scan-scale"),
        (
            &[
                "envelope",
                "--scan-scale",
                "1/2000",
                "--length-scale",
                "1/3000",
            ],
            "--scan-scale",
        ),
    ];
    for (args, flag) in cases {
        let r = run_in(dir.path(), args, "");
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(flag), "{args:?}: {}", r.stderr);
    }
    assert!(!dir.path().join("raffaello-plan.mcap").exists());
}

#[test]
fn lamp_auto_prints_uses_records_and_writes_the_chosen_lamp() {
    let dir = tempfile::tempdir().unwrap();
    let csv = short_mission(dir.path(), SHORT);
    let csv = csv.to_str().unwrap();
    let r = run_in(
        dir.path(),
        &[
            "map",
            "--threads",
            "2",
            "--json",
            "--csv",
            csv,
            "--lamp",
            "auto",
            "--write-facility",
            "lamp.toml",
            "--out",
            "p.mcap",
        ],
        "",
    );
    let v = json(&r.stdout);
    let skipped = v["skipped"].as_array().unwrap();
    assert_eq!(r.code, i32::from(!skipped.is_empty()), "{}", r.stderr);
    let lamp = &v["lamp"];
    let (chosen, baseline) = (&lamp["chosen"], &lamp["baseline"]);
    assert_eq!(lamp["facility_file"], "lamp.toml");
    // The facility's lamp is inside the embedded region, so a candidate: never beaten.
    assert_eq!(lamp["baseline_in_region"], true);
    assert!(
        uint(chosen, "hostable") >= uint(baseline, "hostable"),
        "{lamp}"
    );
    assert_eq!(v["coverage"]["hostable"], chosen["hostable"]);
    let pos: Vec<f64> = chosen["pose"]["position_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // The plan records the pose, and its facility has that lamp; so has the file written.
    let p = plan::read(&std::fs::read(dir.path().join("p.mcap")).unwrap()).unwrap();
    let rec = p.record.lamp.expect("the plan records the lamp");
    assert_eq!(rec.position_m.to_vec(), pos);
    assert_eq!(rec.hostable, uint(chosen, "hostable"));
    assert_eq!(rec.baseline_hostable, uint(baseline, "hostable"));
    let in_plan = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    assert_eq!(in_plan.lamp.position_m.to_vec(), pos);
    let text = std::fs::read_to_string(dir.path().join("lamp.toml")).unwrap();
    let written = Facility::from_toml_str(&text, "lamp.toml").unwrap();
    assert_eq!(written.lamp, in_plan.lamp);
    // The facility file written hosts what the search said, without searching again.
    let e = envelope_json(dir.path(), &["--csv", csv, "--facility", "lamp.toml"]);
    assert_eq!(e["hostable"], chosen["hostable"]);
    assert!(e["lamp"].is_null());
    // Never over an input; only with --lamp auto.
    for (args, flag) in [
        (
            vec![
                "envelope",
                "--csv",
                csv,
                "--facility",
                "lamp.toml",
                "--lamp",
                "auto",
                "--write-facility",
                "lamp.toml",
            ],
            "refusing to overwrite an input",
        ),
        (
            vec!["envelope", "--csv", csv, "--write-facility", "x.toml"],
            "--lamp auto",
        ),
    ] {
        let r = run_in(dir.path(), &args, "");
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(flag), "{}", r.stderr);
    }
    assert_eq!(
        std::fs::read_to_string(dir.path().join("lamp.toml")).unwrap(),
        text
    );
    assert!(!dir.path().join("x.toml").exists());
}
