//! `map` on mission files wrong in meaning, not syntax (issue 10, item 7): each is refused
//! with exit 2, a message naming file, line and field, and no plan written. The files are the
//! practice mission of `tests/data/missions/practice_approach`, altered in one way each.

use crate::util::{run_in, Run};
use std::path::Path;

const FILES: [&str; 4] = ["spacecraft.oem", "target.aem", "sun.oem", "mission.csv"];
/// First data line of spacecraft.oem and sun.oem.
const FIRST: usize = 17;

fn practice(name: &str) -> Vec<u8> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/missions/practice_approach")
        .join(name);
    std::fs::read(p).unwrap()
}

fn text(name: &str) -> String {
    String::from_utf8(practice(name)).unwrap()
}

/// Writes the practice files into a fresh directory, `changed` replacing some, and runs
/// `map` with `args` there (plus `--out plan.mcap --quiet`).
fn run_with(changed: &[(&str, Vec<u8>)], args: &[&str]) -> (tempfile::TempDir, Run) {
    let dir = tempfile::tempdir().unwrap();
    for f in FILES {
        let bytes = changed
            .iter()
            .find(|c| c.0 == f)
            .map_or_else(|| practice(f), |c| c.1.clone());
        std::fs::write(dir.path().join(f), bytes).unwrap();
    }
    let mut all = vec!["map"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", "plan.mcap", "--quiet"]);
    let r = run_in(dir.path(), &all, "");
    (dir, r)
}

const CCSDS: [&str; 6] = [
    "--oem",
    "spacecraft.oem",
    "--aem",
    "target.aem",
    "--sun-oem",
    "sun.oem",
];

/// Exit 2, the message contains every needle, no plan.
fn refused(changed: &[(&str, Vec<u8>)], args: &[&str], needles: &[&str]) {
    let (dir, r) = run_with(changed, args);
    assert_eq!(r.code, 2, "exit {}:\n{}\n{}", r.code, r.stdout, r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "`{n}` not in:\n{}", r.stderr);
    }
    assert!(!dir.path().join("plan.mcap").exists());
}

#[test]
fn map_refuses_a_last_line_cut_inside_its_last_number() {
    let sc = text("spacecraft.oem");
    let whole = sc.trim_end();
    let n = whole.lines().count();
    let cut = whole.strip_suffix('6').unwrap().as_bytes().to_vec();
    refused(
        &[("spacecraft.oem", cut)],
        &CCSDS,
        &[&format!("spacecraft.oem:{n}: field Z_DOT:"), "looks cut"],
    );
}

#[test]
fn map_refuses_a_velocity_that_disagrees_with_the_positions() {
    let sc = text("spacecraft.oem");
    let n = sc.trim_end().lines().count();
    let bad = sc.replace("7.41341164672259e-06", "7.41341164672259e-01");
    let needle = format!("spacecraft.oem:{n}: field Z_DOT: implausible input: velocity disagrees");
    refused(
        &[("spacecraft.oem", bad.clone().into_bytes())],
        &CCSDS,
        &[&needle, "--allow-implausible"],
    );
    // With --allow-implausible the reader accepts it: the run gets to the (missing) facility.
    let mut args = CCSDS.to_vec();
    args.extend_from_slice(&["--allow-implausible", "--facility", "missing.toml"]);
    let (_dir, r) = run_with(&[("spacecraft.oem", bad.into_bytes())], &args);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("missing.toml"), "{}", r.stderr);
    assert!(!r.stderr.contains("velocity disagrees"), "{}", r.stderr);
}

#[test]
fn map_names_file_line_and_field_of_a_value_that_overflows_in_si() {
    // The first X, 1.9 km, written as 1e306 km; the file also starts with a byte-order mark,
    // which is accepted (lines are counted as without it).
    let sc = text("spacecraft.oem");
    let bad = format!(
        "\u{feff}{}",
        sc.replacen("1.90792904128899e+00", "1e306", 1)
    );
    refused(
        &[("spacecraft.oem", bad.into_bytes())],
        &CCSDS,
        &[&format!("spacecraft.oem:{FIRST}: field X:"), "overflows"],
    );
}

#[test]
fn map_refuses_metres_written_as_km_a_near_sun_and_swapped_files() {
    // Every spacecraft number 1000x: 1,900-4,100 km from Itokawa.
    let sc = text("spacecraft.oem");
    let mut metres = String::new();
    for l in sc.lines() {
        if l.starts_with("2005-") {
            let mut t = l.split_whitespace();
            metres += t.next().unwrap();
            for x in t {
                metres += &format!(" {:e}", x.parse::<f64>().unwrap() * 1e3);
            }
        } else {
            metres += l;
        }
        metres.push('\n');
    }
    refused(
        &[("spacecraft.oem", metres.into_bytes())],
        &CCSDS,
        &[
            &format!("spacecraft.oem:{FIRST}: field Y:"),
            "positions in metres written as km",
        ],
    );
    // The spacecraft ephemeris given as the Sun's: a Sun 4 km away.
    refused(
        &[("sun.oem", practice("spacecraft.oem"))],
        &CCSDS,
        &[&format!("sun.oem:{FIRST}: field X:"), "outside 0.01-100 AU"],
    );
    // --oem and --sun-oem swapped.
    refused(
        &[],
        &[
            "--oem",
            "sun.oem",
            "--aem",
            "target.aem",
            "--sun-oem",
            "spacecraft.oem",
        ],
        &["sun.oem:", "look swapped (--oem and --sun-oem)"],
    );
}

#[test]
fn map_refuses_files_centred_on_another_body_than_the_aem_target() {
    let earth = |f: &str| {
        text(f)
            .replace("CENTER_NAME = ITOKAWA", "CENTER_NAME = EARTH")
            .replace(
                "CENTER_NAME          = ITOKAWA",
                "CENTER_NAME          = EARTH",
            )
            .into_bytes()
    };
    // All three on EARTH: the AEM (Itokawa's attitude) is the one that cannot be right.
    refused(
        &[
            ("spacecraft.oem", earth("spacecraft.oem")),
            ("sun.oem", earth("sun.oem")),
            ("target.aem", earth("target.aem")),
        ],
        &CCSDS,
        &["target.aem:5: field OBJECT_NAME:", "centred on EARTH"],
    );
    // Only the spacecraft OEM differs: it is named, not the Sun OEM.
    refused(
        &[("spacecraft.oem", earth("spacecraft.oem"))],
        &CCSDS,
        &["spacecraft.oem:5: field CENTER_NAME:"],
    );
}

#[test]
fn map_locates_invalid_utf8_and_lists_the_expected_csv_columns() {
    let mut bytes = practice("mission.csv");
    let at = 200;
    bytes[at] = 0xff;
    let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
    refused(
        &[("mission.csv", bytes)],
        &["--csv", "mission.csv"],
        &[
            &format!("mission.csv:{line}:"),
            &format!("invalid byte 0xff at byte offset {at}"),
        ],
    );
    let csv = text("mission.csv").replacen("sun_z", "sun_zz", 1);
    refused(
        &[("mission.csv", csv.into_bytes())],
        &["--csv", "mission.csv"],
        &[
            "mission.csv:1:",
            "`sun_zz`",
            "expected columns: t (or epoch), rx",
        ],
    );
}
