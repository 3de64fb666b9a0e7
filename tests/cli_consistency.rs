//! One command line: `--version` on every subcommand, `-o/--out` on every writer, shell
//! completions and man pages, `RUST_LOG=debug` phase timings.

use crate::util::{run, run_in, run_in_env};
use raffaello_mapper::facility::Facility;

/// Every subcommand, in the order of `--help`.
const SUBCOMMANDS: [&str; 12] = [
    "map",
    "envelope",
    "verify",
    "inspect",
    "facility",
    "urdf",
    "report",
    "fk",
    "ik",
    "export-mission",
    "completions",
    "man",
];

#[test]
fn every_subcommand_accepts_version() {
    let version = env!("CARGO_PKG_VERSION");
    let top = run(&["--version"], "");
    assert_eq!(top.code, 0, "{}", top.stderr);
    assert_eq!(top.stdout.trim(), format!("raffaello-map {version}"));
    for sub in SUBCOMMANDS {
        for flag in ["--version", "-V"] {
            let r = run(&[sub, flag], "");
            assert_eq!(r.code, 0, "{sub} {flag}: {}", r.stderr);
            assert_eq!(
                r.stdout.trim(),
                format!("raffaello-map-{sub} {version}"),
                "{sub} {flag}"
            );
        }
    }
}

#[test]
fn completions_name_every_subcommand_and_write_with_out() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let r = run(&["completions", shell], "");
        assert_eq!(r.code, 0, "{shell}: {}", r.stderr);
        assert!(r.stdout.contains("raffaello-map"), "{shell}");
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bash = run_in(d, &["completions", "bash"], "");
    for sub in SUBCOMMANDS {
        assert!(bash.stdout.contains(sub), "bash completions lack {sub}");
    }
    // Options of a subcommand complete too.
    assert!(bash.stdout.contains("--landscape-leg"), "{}", bash.stdout);
    let r = run_in(d, &["completions", "bash", "-o", "rm.bash"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout.trim(), "rm.bash");
    assert_eq!(
        std::fs::read_to_string(d.join("rm.bash")).unwrap(),
        bash.stdout
    );
    let r = run_in(d, &["completions", "tcsh"], "");
    assert_eq!(r.code, 2, "{}", r.stdout);
}

#[test]
fn man_pages_are_roff_one_per_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let main = run_in(d, &["man"], "");
    assert_eq!(main.code, 0, "{}", main.stderr);
    assert!(
        main.stdout.contains(".TH raffaello-map 1"),
        "{}",
        main.stdout
    );
    assert!(main.stdout.contains(".SH SUBCOMMANDS"), "{}", main.stdout);
    let r = run_in(d, &["man", "--out", "man1"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut want: Vec<String> = vec!["raffaello-map.1".into()];
    want.extend(SUBCOMMANDS.iter().map(|s| format!("raffaello-map-{s}.1")));
    let mut names: Vec<String> = std::fs::read_dir(d.join("man1"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut sorted = want.clone();
    sorted.sort();
    assert_eq!(names, sorted);
    let listed: Vec<String> = r.stdout.lines().map(String::from).collect();
    let paths: Vec<String> = want.iter().map(|w| format!("man1/{w}")).collect();
    assert_eq!(listed, paths);
    assert_eq!(
        std::fs::read_to_string(d.join("man1/raffaello-map.1")).unwrap(),
        main.stdout
    );
    for sub in SUBCOMMANDS {
        let text = std::fs::read_to_string(d.join(format!("man1/raffaello-map-{sub}.1"))).unwrap();
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!(".TH raffaello-map-{sub} 1"))),
            "{sub}: {text}"
        );
        assert!(text.contains(".SH NAME"), "{sub}");
    }
    let map = std::fs::read_to_string(d.join("man1/raffaello-map-map.1")).unwrap();
    assert!(map.contains("\\-\\-controller\\-rate"), "{map}");
    // A file where the directory should be: exit 2, nothing written.
    std::fs::write(d.join("file"), "x").unwrap();
    let r = run_in(d, &["man", "-o", "file"], "");
    assert_eq!(r.code, 2, "{}", r.stdout);
    assert!(r.stderr.contains("--out"), "{}", r.stderr);
}

#[test]
fn facility_and_export_mission_write_with_out() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let printed = run_in(d, &["facility"], "");
    assert_eq!(printed.code, 0, "{}", printed.stderr);
    let r = run_in(d, &["facility", "-o", "lab.toml"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout.trim(), "lab.toml");
    let written = std::fs::read_to_string(d.join("lab.toml")).unwrap();
    assert_eq!(written, printed.stdout);
    assert_eq!(
        Facility::from_toml_str(&written, "lab.toml").unwrap(),
        Facility::raffaello()
    );
    // Normalised copy of a given file, to another file; never over the input itself.
    let r = run_in(
        d,
        &["facility", "--facility", "lab.toml", "--out", "copy.toml"],
        "",
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(
        std::fs::read_to_string(d.join("copy.toml")).unwrap(),
        written
    );
    std::fs::write(d.join("lab.toml"), written.replace("\n\n", "\n\n\n")).unwrap();
    let before = std::fs::read(d.join("lab.toml")).unwrap();
    let r = run_in(
        d,
        &["facility", "--facility", "lab.toml", "-o", "lab.toml"],
        "",
    );
    assert_eq!(r.code, 2, "{}", r.stdout);
    assert!(
        r.stderr.contains("refusing to overwrite an input"),
        "{}",
        r.stderr
    );
    assert_eq!(std::fs::read(d.join("lab.toml")).unwrap(), before);
    let r = run_in(d, &["facility", "-o", "no/such/dir/lab.toml"], "");
    assert_eq!(r.code, 2, "{}", r.stdout);
    let r = run_in(d, &["export-mission", "-o", "m"], "");
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 4, "{}", r.stdout);
    for line in r.stdout.lines() {
        assert!(d.join(line).is_file(), "{line}");
    }
}

#[test]
fn debug_logging_times_each_phase() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    crate::util::short_mission(d, 120);
    let args = [
        "map",
        "--quiet",
        "--csv",
        "short.csv",
        "--length-scale",
        "1/2000",
        "-o",
        "p.mcap",
    ];
    let quiet = run_in(d, &args, "");
    assert_eq!(quiet.code, 0, "{}\n{}", quiet.stdout, quiet.stderr);
    assert!(quiet.stderr.is_empty(), "{}", quiet.stderr);
    let plan = std::fs::read(d.join("p.mcap")).unwrap();
    let r = run_in_env(d, &args, "", &[("RUST_LOG", "debug")]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.is_empty(), "{}", r.stdout);
    assert_eq!(
        std::fs::read(d.join("p.mcap")).unwrap(),
        plan,
        "logging changed the plan"
    );
    let err = &r.stderr;
    for phase in ["read", "check", "solve", "encode", "verify", "write"] {
        let line = err
            .lines()
            .find(|l| l.contains(&format!("DEBUG phase {phase}: ")))
            .unwrap_or_else(|| panic!("no phase {phase} line:\n{err}"));
        assert!(line.contains(" s (total "), "{line}");
    }
    let csv_len = std::fs::metadata(d.join("short.csv")).unwrap().len();
    for needle in [
        format!("read --csv short.csv: {csv_len} bytes, sha256 "),
        "settings {\"preprocess\":".to_string(),
        "leg 0: mission samples 0-".to_string(),
        "manoeuvre threshold".to_string(),
        "piece 0 (leg 0, North".to_string(),
        "wrote p.mcap: ".to_string(),
    ] {
        assert!(err.contains(&needle), "stderr lacks {needle}:\n{err}");
    }
    // Nothing per SQP iteration or sample at debug level: a handful of lines per piece.
    assert!(err.lines().count() < 40, "{err}");
    let v = run_in_env(d, &["verify", "p.mcap"], "", &[("RUST_LOG", "debug")]);
    assert_eq!(v.code, 0, "{}", v.stderr);
    for phase in ["read", "verify"] {
        assert!(
            v.stderr.contains(&format!("DEBUG phase {phase}: ")),
            "{}",
            v.stderr
        );
    }
}
