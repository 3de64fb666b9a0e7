//! `raffaello-map` / `map`, `verify`, `inspect`, `facility`, `export-mission`, `report`: the
//! default run, a run on exported OEM/AEM, verify on good and corrupted plans, bad inputs.

use crate::util::{run, run_in};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::optimise::legs::LegStatus;
use raffaello_mapper::plan;
use std::sync::OnceLock;

/// A map run succeeded: exit 0, every hostable leg piece in the plan (the embedded mission
/// crosses phase angles no placement hosts: those pieces are left out, not a failure).
fn assert_mapped(r: &crate::util::Run) {
    assert_eq!(
        r.code, 0,
        "map exited {}:\n{}\n{}",
        r.code, r.stdout, r.stderr
    );
}

/// The default run, done once and shared: (dir, plan bytes, stdout).
pub(crate) fn default_run() -> &'static (tempfile::TempDir, Vec<u8>, String) {
    static RUN: OnceLock<(tempfile::TempDir, Vec<u8>, String)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let r = run_in(dir.path(), &["--threads", "2"], "");
        assert_mapped(&r);
        // Without RUST_LOG: warnings at most, no info or debug lines.
        assert!(r.stderr.lines().all(|l| l.contains("WARN")), "{}", r.stderr);
        let bytes = std::fs::read(dir.path().join("raffaello-plan.mcap")).unwrap();
        (dir, bytes, r.stdout)
    })
}

#[test]
fn default_run_writes_a_plan_that_verifies() {
    let (dir, bytes, stdout) = default_run();
    assert!(stdout.contains("total:"), "{stdout}");
    let p = plan::read(bytes).unwrap();
    assert!(!p.legs.is_empty());
    assert!(p.legs.iter().all(|l| matches!(
        l.record.summary.status,
        LegStatus::Converged | LegStatus::Stalled
    )));
    assert!(p
        .record
        .inputs
        .iter()
        .any(|i| i.role == "embedded" && i.sha256.len() == 64));
    // No temp file left.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["raffaello-plan.mcap".to_string()], "{names:?}");
    let v = run_in(dir.path(), &["verify", "raffaello-plan.mcap"], "");
    assert_eq!(v.code, 0, "{}\n{}", v.stdout, v.stderr);
    assert!(v.stdout.contains("0 violations"));
    // --json on a clean plan: only the summary line.
    let v = run_in(dir.path(), &["verify", "--json", "raffaello-plan.mcap"], "");
    assert_eq!(v.code, 0, "{}\n{}", v.stdout, v.stderr);
    assert_eq!(v.stdout.lines().count(), 1, "{}", v.stdout);
    let s: serde_json::Value = serde_json::from_str(&v.stdout).unwrap();
    assert_eq!(s["plan"], "raffaello-plan.mcap");
    assert_eq!(s["ok"], true);
    assert_eq!(s["violations"], 0);
    assert!(s["first"].is_null(), "{s}");
    assert_eq!(s["legs"], p.legs.len());
    let samples: usize = p.legs.iter().map(|l| l.samples.len()).sum();
    assert_eq!(s["samples"], samples);
    assert_eq!(s["rate_hz"], 250.0);
    let states = s["states"].as_u64().unwrap();
    assert!(states > samples as u64, "{s}");
    assert!(s["proved_states"].as_u64().unwrap() <= states, "{s}");
    let i = run_in(dir.path(), &["inspect", "raffaello-plan.mcap"], "");
    assert_eq!(i.code, 0, "{}", i.stderr);
    assert!(i.stdout.contains("/gp12_1/joint_states"));
    assert!(i.stdout.contains("converged"));
    // The pieces no placement hosts: one line, as many as the plan's run record lists.
    let not_hostable: Vec<&str> = i
        .stdout
        .lines()
        .filter(|l| l.starts_with("  not hostable "))
        .collect();
    assert_eq!(not_hostable.len(), 1, "{}", i.stdout);
    let n = p.record.skipped.len();
    assert!(n > 0);
    assert!(
        not_hostable[0].starts_with(&format!("  not hostable {n} pieces left out unsolved")),
        "{}",
        not_hostable[0]
    );
    assert!(!i.stdout.contains("  left out "), "{}", i.stdout);
}

#[test]
fn the_library_alone_writes_the_command_lines_plan() {
    // What crates/mapper/examples/service.rs does: run::map, record the input, encode.
    use raffaello_mapper::mission::itokawa;
    use raffaello_mapper::run::{self, MapSettings};
    let (_, bytes, _) = default_run();
    let facility = Facility::raffaello();
    let settings = MapSettings::for_facility(&facility);
    let mut run = run::map(itokawa::mission(), &facility, &settings, None).unwrap();
    run.plan.record.inputs.push(run::embedded_input());
    let (library, _) = plan::encode(&run.plan).unwrap();
    assert!(
        library == *bytes,
        "the library's plan differs from raffaello-map's"
    );
    let c = run.coverage();
    assert_eq!(c.mission_samples, 2881);
    assert_eq!(c.hostable, run.envelope.hostable());
    // The plan holds every hostable piece: what is left out, no placement hosts (the
    // embedded mission goes once round the target), and the plan maps >= 95 % of the
    // hostable samples (issue 12's target).
    assert!(run.left_out().count() > 0);
    for p in run.left_out() {
        assert!(p.not_hostable(), "{}: {:?}", p.outcome.label, p.left_out);
        assert!(
            p.outcome.eval.samples.is_empty(),
            "{} was solved",
            p.outcome.label
        );
    }
    assert!(
        c.mapped <= c.hostable && c.mapped as f64 >= 0.95 * c.hostable as f64,
        "{c:?}"
    );
    let r =
        raffaello_mapper::verify::verify_plan(&plan::read(&library).unwrap(), &run.facility, 250.0)
            .unwrap();
    assert!(r.violations.is_empty());
}

#[test]
fn pieces_not_hostable_are_one_line_not_one_per_piece() {
    let (_, _, stdout) = default_run();
    let lines: Vec<&str> = stdout.lines().collect();
    // The table keeps a row per piece; the pieces no placement hosts are said once.
    let rows = lines
        .iter()
        .filter(|l| l.contains(" not_hostable: "))
        .count();
    assert!(rows > 0, "{stdout}");
    let summary: Vec<&&str> = lines
        .iter()
        .filter(|l| l.starts_with("left out as not hostable: "))
        .collect();
    assert_eq!(summary.len(), 1, "{stdout}");
    let s = summary[0];
    assert!(
        s.starts_with(&format!("left out as not hostable: {rows} pieces, ")),
        "{s}"
    );
    assert!(s.contains(" mission samples ("), "{s}");
    assert!(s.contains("raffaello-map envelope"), "{s}");
    // No per-piece line: every hostable piece is in the plan.
    assert!(!stdout.contains("left out: piece"), "{stdout}");
    // The summary comes before the total, which counts what was mapped.
    let total = lines.iter().position(|l| l.starts_with("total: ")).unwrap();
    let at = lines.iter().position(|l| l == s).unwrap();
    assert!(at < total);
}

#[test]
fn plan_is_byte_identical_for_any_thread_count() {
    let (_, bytes, _) = default_run();
    let dir = tempfile::tempdir().unwrap();
    let r = run_in(
        dir.path(),
        &["map", "--threads", "1", "--quiet", "--out", "one.mcap"],
        "",
    );
    assert_mapped(&r);
    assert!(r.stdout.is_empty(), "--quiet printed: {}", r.stdout);
    // Not a terminal, every piece converges, no RUST_LOG: nothing on stderr but the two gaps
    // that grow for their face swap.
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert_eq!(lines.len(), 2, "{}", r.stderr);
    assert!(
        lines
            .iter()
            .all(|l| l.contains("with the face swap") && l.contains("the leg gap grows")),
        "{}",
        r.stderr
    );
    let one = std::fs::read(dir.path().join("one.mcap")).unwrap();
    assert!(one == *bytes, "plans differ between --threads 1 and 2");
}

#[test]
fn json_summary_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let r = run_in(
        dir.path(),
        &[
            "map", "--json", "--out", "p.mcap", "--report", "rep", "--rosbag", "bag",
        ],
        "",
    );
    assert_mapped(&r);
    // The rosbag2 bag: the plan's ROS topics alone, described by its metadata.yaml.
    let bag = std::fs::read(dir.path().join("bag").join(plan::ROSBAG_FILE)).unwrap();
    let yaml = std::fs::read_to_string(dir.path().join("bag/metadata.yaml")).unwrap();
    assert_eq!(yaml, plan::rosbag_metadata_yaml(&bag).unwrap());
    let topics: std::collections::BTreeSet<String> = mcap::Summary::read(&bag)
        .unwrap()
        .unwrap()
        .channels
        .values()
        .map(|c| c.topic.clone())
        .collect();
    assert_eq!(
        topics,
        plan::ROS_TOPICS.iter().map(|t| t.to_string()).collect()
    );
    let full = std::fs::read(dir.path().join("p.mcap")).unwrap();
    let count = |b: &[u8], topic: &str| {
        mcap::MessageStream::new(b)
            .unwrap()
            .filter(|m| m.as_ref().unwrap().channel.topic == topic)
            .count()
    };
    assert_eq!(count(&bag, "/tf"), count(&full, "/tf"));
    assert!(count(&bag, "/tf") > 1000);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["violations"], 0);
    assert_eq!(v["plan"], "p.mcap");
    // Every hostable piece is in the plan: nothing skipped, ok, exit 0 (assert_mapped); the
    // pieces no placement hosts are counted in `not_hostable`, each still a row of `legs`.
    let skipped = v["skipped"].as_array().unwrap();
    assert!(skipped.is_empty(), "{skipped:?}");
    assert_eq!(v["ok"], true);
    let legs = v["legs"].as_array().unwrap();
    assert!(!legs.is_empty());
    let not_hostable: Vec<_> = legs
        .iter()
        .filter(|l| l["status"].as_str().unwrap().starts_with("not_hostable"))
        .collect();
    assert!(!not_hostable.is_empty());
    for l in &not_hostable {
        assert_eq!(l["in_plan"], false, "{l}");
        assert!(l["left_out"]
            .as_str()
            .unwrap()
            .contains("no placement hosts"));
    }
    let nh = &v["not_hostable"];
    assert_eq!(nh["pieces"], not_hostable.len());
    // Every other piece is in the plan.
    assert!(legs
        .iter()
        .filter(|l| !l["status"].as_str().unwrap().starts_with("not_hostable"))
        .all(|l| l["in_plan"] == true));
    // Their samples are the envelope's unhostable ones: the same count and families as
    // `envelope --json` (mission samples in no leg, family `no_leg`, are in no piece).
    let e = run_in(dir.path(), &["envelope", "--json"], "");
    assert_eq!(e.code, 0, "{}", e.stderr);
    let e: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    let families = |b: &serde_json::Value| -> Vec<(String, u64)> {
        b.as_array()
            .unwrap()
            .iter()
            .map(|f| {
                (
                    f["family"].as_str().unwrap().to_string(),
                    f["samples"].as_u64().unwrap(),
                )
            })
            .filter(|(f, _)| f != "no_leg")
            .collect()
    };
    let want = families(&e["bindings"]);
    assert_eq!(families(&nh["bindings"]), want);
    let unhostable: u64 = want.iter().map(|(_, n)| n).sum();
    assert_eq!(nh["mission_samples"], unhostable);
    assert!(unhostable > 0);
    let c = &v["coverage"];
    assert_eq!(c["hostable"], e["hostable"]);
    assert!(c["mission_samples"].as_u64().unwrap() - c["hostable"].as_u64().unwrap() >= unhostable);
    for f in [
        "index.html",
        "joints_gp12_1.svg",
        "reach.svg",
        "top_view.svg",
        "validation.svg",
    ] {
        let text = std::fs::read_to_string(dir.path().join("rep").join(f)).unwrap();
        assert!(text.len() > 200, "{f}");
    }
}

#[test]
fn exported_oem_aem_map_like_the_embedded_mission() {
    let dir = tempfile::tempdir().unwrap();
    let r = run_in(dir.path(), &["export-mission", "--out", "m"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = run_in(
        dir.path(),
        &[
            "map",
            "--oem",
            "m/itokawa-sc.oem",
            "--aem",
            "m/itokawa-att.aem",
            "--sun-oem",
            "m/itokawa-sun.oem",
            "--out",
            "oem.mcap",
            "--quiet",
        ],
        "",
    );
    assert_mapped(&r);
    let p = plan::read_file(&dir.path().join("oem.mcap")).unwrap();
    assert!(p
        .record
        .inputs
        .iter()
        .any(|i| i.role == "oem" && i.sha256.len() == 64));
    let (_, bytes, _) = default_run();
    let d = plan::read(bytes).unwrap();
    assert_eq!(p.legs.len(), d.legs.len());
}

/// The default plan re-encoded with `mutate(leg, sample, joints)` applied to every sample
/// (poses and joint points recomputed by FK).
fn reencoded(
    bytes: &[u8],
    mutate: impl Fn(usize, usize, usize, &mut [gp12_kin::Joints; 2], &[gp12_kin::Gp12; 2]),
) -> Vec<u8> {
    let p = plan::read(bytes).unwrap();
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    let mut legs = Vec::new();
    for (i, l) in p.legs.iter().enumerate() {
        let h = l.record.summary.hemisphere;
        let robots = f.kinematics(h);
        let t0 = l.samples[0].t();
        let n = l.samples.len();
        let samples = l
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let mut q = s.q;
                mutate(i, k, n, &mut q, &robots);
                let fk = |r: usize| gp12_kin::fk(&robots[r], &q[r]).unwrap();
                plan::PlanSample {
                    t: s.t() - t0,
                    q,
                    qdot: s.qdot,
                    t_g_ee: [fk(0).t_g_ee, fk(1).t_g_ee],
                    points: [fk(0).points, fk(1).points],
                }
            })
            .collect::<Vec<plan::PlanSample>>();
        // Ramps of the mutated ends, on the acceleration limits alone (verify checks them).
        let end = |s: &plan::PlanSample| raffaello_mapper::session::LegEnd {
            q: s.q,
            qdot: s.qdot,
        };
        let accel = f.robots.clone().map(|r| r.accel_rad_s2);
        let session = raffaello_mapper::session::leg_session_unchecked(
            &accel,
            l.record.summary.id,
            &end(&samples[0]),
            &end(&samples[n - 1]),
        )
        .unwrap();
        legs.push(plan::PlanLeg {
            summary: l.record.summary.clone(),
            validation: l
                .validation
                .as_ref()
                .map(|v| v.report.clone())
                .unwrap_or_default(),
            samples,
            session,
        });
    }
    // The mutated legs' ramps end elsewhere: the plan is written without transfers.
    let input = plan::PlanInput {
        record: plan::RunRecord {
            transfers: Vec::new(),
            ..p.record.clone()
        },
        facility_toml: p.facility_toml.clone(),
        scene: [
            plan::Scene::from_facility(&f, raffaello_mapper::leg::Hemisphere::North),
            plan::Scene::from_facility(&f, raffaello_mapper::leg::Hemisphere::South),
        ],
        legs,
        transfers: Vec::new(),
    };
    plan::encode(&input).unwrap().0
}

/// `verify --json` on a plan with `text_lines` violation lines in the text output: one JSON
/// line per violation, then the summary, whose `first` is the first of them; `--quiet` keeps
/// only the summary.
fn assert_verify_json_names_the_violations(dir: &std::path::Path, plan: &str, text_lines: usize) {
    let v = run_in(dir, &["verify", "--json", plan], "");
    assert_eq!(v.code, 1, "{}\n{}", v.stdout, v.stderr);
    let lines: Vec<serde_json::Value> = v
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (summary, violations) = lines.split_last().unwrap();
    assert_eq!(violations.len(), text_lines, "{}", v.stdout);
    assert!(violations
        .iter()
        .all(|x| x["constraint"].is_string() && x["value"].as_f64().unwrap() > 0.0));
    assert_eq!(summary["ok"], false);
    assert_eq!(summary["plan"], plan);
    assert_eq!(summary["violations"], violations.len());
    assert_eq!(summary["first"], violations[0]);
    assert!(summary["first"]["constraint"]
        .as_str()
        .unwrap()
        .contains("GP12_2"));
    let q = run_in(dir, &["verify", "--json", "--quiet", plan], "");
    assert_eq!(q.code, 1);
    assert_eq!(q.stdout.trim_end(), v.stdout.lines().last().unwrap());
}

#[test]
fn verify_fails_on_a_plan_beyond_the_limits_and_on_a_damaged_file() {
    let (_, bytes, _) = default_run();
    let dir = tempfile::tempdir().unwrap();
    // Semantic corruption: re-encode the plan with one joint angle pushed past its limit.
    let bad = reencoded(bytes, |i, k, n, q, robots| {
        if i == 0 && k == n / 2 {
            q[1][0] = robots[1].limits.upper[0] + 0.2;
        }
    });
    std::fs::write(dir.path().join("bad.mcap"), &bad).unwrap();
    let v = run_in(dir.path(), &["verify", "bad.mcap"], "");
    assert_eq!(v.code, 1, "{}\n{}", v.stdout, v.stderr);
    assert!(v.stdout.contains("joint upper GP12_2"), "{}", v.stdout);
    assert!(v.stdout.contains("between samples"), "{}", v.stdout);
    assert_verify_json_names_the_violations(dir.path(), "bad.mcap", v.stdout.lines().count());
    // A full turn of GP12_2's T axis from the middle of leg 0 on: every sample is in its limits
    // and reaches the same pose, the interpolated speed stays below the limit; only the
    // consistency of the step with the rates catches it.
    let leg0 = &plan::read(bytes).unwrap().legs[0];
    let mid = leg0.samples[leg0.samples.len() / 2].q[1][5];
    let turn = if mid > 0.0 {
        -std::f64::consts::TAU
    } else {
        std::f64::consts::TAU
    };
    let wrapped = reencoded(bytes, |i, k, n, q, _| {
        if i == 0 && k >= n / 2 {
            q[1][5] += turn;
        }
    });
    std::fs::write(dir.path().join("wrapped.mcap"), &wrapped).unwrap();
    let v = run_in(dir.path(), &["verify", "wrapped.mcap"], "");
    assert_eq!(v.code, 1, "{}\n{}", v.stdout, v.stderr);
    assert!(v.stdout.contains("joint step GP12_2 #5"), "{}", v.stdout);
    assert_eq!(
        v.stdout
            .lines()
            .filter(|l| l.contains("joint step"))
            .count(),
        1,
        "{}",
        v.stdout
    );
    // Byte corruption.
    let mut damaged = bytes.clone();
    let mid = damaged.len() / 2;
    damaged[mid] ^= 0xff;
    std::fs::write(dir.path().join("damaged.mcap"), &damaged).unwrap();
    let v = run_in(dir.path(), &["verify", "damaged.mcap"], "");
    assert_eq!(v.code, 1, "{}\n{}", v.stdout, v.stderr);
    assert!(v.stderr.contains("damaged"), "{}", v.stderr);
}

#[test]
fn facility_prints_loadable_toml() {
    let r = run(&["facility"], "");
    assert_eq!(r.code, 0);
    let f = Facility::from_toml_str(&r.stdout, "stdout").unwrap();
    assert_eq!(f, Facility::raffaello());
}

#[test]
fn urdf_prints_the_cell_of_the_facility() {
    use raffaello_mapper::leg::Hemisphere;
    let f = Facility::raffaello();
    let r = run(&["urdf"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(
        r.stdout,
        raffaello_mapper::urdf::cell_urdf(&f, Hemisphere::North)
    );
    let doc = roxmltree::Document::parse(&r.stdout).unwrap();
    let links = doc.descendants().filter(|n| n.has_tag_name("link")).count();
    assert_eq!(links, 20);
    let south = run(&["urdf", "--hemisphere", "south"], "");
    assert_eq!(
        south.stdout,
        raffaello_mapper::urdf::cell_urdf(&f, Hemisphere::South)
    );
    assert_ne!(south.stdout, r.stdout);
    let dir = tempfile::tempdir().unwrap();
    let w = run_in(dir.path(), &["urdf", "-o", "cell.urdf"], "");
    assert_eq!((w.code, w.stdout.trim()), (0, "cell.urdf"));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("cell.urdf")).unwrap(),
        r.stdout
    );
}

#[test]
fn bad_inputs_exit_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bad.toml"), "this is = not [valid toml\n").unwrap();
    std::fs::write(d.join("empty.csv"), "").unwrap();
    std::fs::write(d.join("x.oem"), "CCSDS_OEM_VERS = 2.0\nGARBAGE\n").unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["map", "--csv", "missing.csv"], "missing.csv"),
        (&["map", "--csv", "empty.csv"], "empty.csv"),
        (&["map", "--facility", "bad.toml"], "bad.toml"),
        (
            &[
                "map",
                "--oem",
                "x.oem",
                "--aem",
                "x.oem",
                "--sun-oem",
                "x.oem",
            ],
            "x.oem",
        ),
        (&["map", "--length-scale", "abc"], "length-scale"),
        (&["map", "--oem", "x.oem"], "--aem"),
        (&["verify", "nothing.mcap"], "nothing.mcap"),
    ];
    for (args, needle) in cases {
        let r = run_in(d, args, "");
        assert_eq!(r.code, 2, "{args:?}: {}\n{}", r.stdout, r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{args:?}: stderr lacks {needle}: {}",
            r.stderr
        );
    }
    assert!(!d.join("raffaello-plan.mcap").exists());
}

#[test]
fn inspect_into_a_closed_pipe_ends_quietly() {
    // `raffaello-map inspect plan.mcap | head`: no panic when the reader goes away.
    let (dir, _, _) = default_run();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_raffaello-map"))
        .args(["inspect", "raffaello-plan.mcap"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}
