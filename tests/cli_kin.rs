//! `raffaello-map fk` / `ik`: JSON lines in, JSON lines out, checked against the library.

use crate::util::run;
use gp12_kin::{fk, Gp12};
use serde_json::Value;

fn lines(s: &str) -> Vec<Value> {
    s.lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn version_runs() {
    let r = run(&["--version"], "");
    assert_eq!(r.code, 0);
    assert!(r.stdout.contains("raffaello-map"));
}

#[test]
fn fk_matches_the_library_and_home_is_at_the_datasheet_point() {
    let q = [0.3, -0.2, 0.4, 1.0, -0.7, 2.0];
    let input = format!(
        "{{\"q\":[0,0,0,0,0,0]}}\n{{\"q\":{}}}\n",
        serde_json::to_string(&q).unwrap()
    );
    let r = run(&["fk"], &input);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let out = lines(&r.stdout);
    assert_eq!(out.len(), 2);
    let t = &out[0]["T"];
    assert!((t[0][3].as_f64().unwrap() - 0.895).abs() < 1e-12);
    assert!((t[2][3].as_f64().unwrap() - 1.264).abs() < 1e-12);
    assert_eq!(out[0]["points"].as_array().unwrap().len(), 7);
    let lib = fk(&Gp12::datasheet(), &q).unwrap().t_g_ee.to_homogeneous();
    for i in 0..4 {
        for j in 0..4 {
            assert_eq!(out[1]["T"][i][j].as_f64().unwrap(), lib[(i, j)]);
        }
    }
}

#[test]
fn ik_inverts_fk_and_reports_unreachable_as_null() {
    let q = [0.3, -0.2, 0.4, 1.0, -0.7, 2.0];
    let fk_out = run(
        &["fk"],
        &format!("{{\"q\":{}}}\n", serde_json::to_string(&q).unwrap()),
    );
    let t = lines(&fk_out.stdout)[0]["T"].clone();
    let far = "{\"T\":[[1,0,0,5],[0,1,0,0],[0,0,1,1],[0,0,0,1]]}";
    let r = run(&["ik", "--all"], &format!("{{\"T\":{t}}}\n{far}\n"));
    assert_eq!(r.code, 0, "{}", r.stderr);
    let out = lines(&r.stdout);
    // Every returned solution maps back to T.
    let sols = out[0]["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    let robot = Gp12::datasheet();
    for s in sols.iter().chain(std::iter::once(&out[0]["q"])) {
        let qs: Vec<f64> = s
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let back = fk(&robot, &[qs[0], qs[1], qs[2], qs[3], qs[4], qs[5]])
            .unwrap()
            .t_g_ee
            .to_homogeneous();
        for i in 0..3 {
            for j in 0..4 {
                assert!((back[(i, j)] - t[i][j].as_f64().unwrap()).abs() < 1e-9);
            }
        }
    }
    assert!(out[0]["reach_margin"].as_f64().unwrap() < 0.0);
    assert!(out[1]["q"].is_null());
    assert!(out[1]["reach_margin"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_lines_get_error_objects_and_exit_1() {
    let input = "{\"q\":[1,2]}\nnot json\n{\"q\":[0,0,0,0,0,0]}\n{\"q\":[0,0,0,0,0,\"a\"]}\n";
    let r = run(&["fk"], input);
    assert_eq!(r.code, 1);
    let out = lines(&r.stdout);
    assert_eq!(out.len(), 4);
    assert_eq!(out[0]["line"], 1);
    assert_eq!(out[1]["line"], 2);
    assert!(out[2]["T"].is_array());
    assert_eq!(out[3]["line"], 4);
    let bad_rot = "{\"T\":[[2,0,0,1],[0,1,0,0],[0,0,1,1],[0,0,0,1]]}\n{\"T\":[[1,0,0]]}\n";
    let r = run(&["ik"], bad_rot);
    assert_eq!(r.code, 1);
    let out = lines(&r.stdout);
    assert!(out[0]["error"].as_str().unwrap().contains("orthonormal"));
    assert_eq!(out[1]["line"], 2);
}

#[test]
fn broken_pipe_exits_quietly() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_raffaello-map"))
        .arg("fk")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away
    let mut stdin = child.stdin.take().unwrap();
    let line = "{\"q\":[0,0,0,0,0,0]}\n".repeat(2000);
    let _ = stdin.write_all(line.as_bytes());
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
