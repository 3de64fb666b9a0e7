//! Every refusal of the mission readers, one case each, checking kind, line and field
//! (issue 3: empty file, truncated block, missing META_STOP/DATA, non-monotonic and duplicate
//! epochs, NaN/inf, unknown units, non-unit quaternions, missing CSV columns, absurd line
//! lengths, wrong keyword, unparsable number) — and that the message names file and line.

use std::path::Path;

use mapper::ccsds::{Aem, Oem};
use mapper::input_error::{InputError, InputErrorKind, MAX_LINE_BYTES};
use mapper::mission::Mission;

const OEM: &str = "CCSDS_OEM_VERS = 2.0
CREATION_DATE = 2026-01-01T00:00:00
ORIGINATOR = TEST
META_START
OBJECT_NAME = SC
OBJECT_ID = 2026-001A
CENTER_NAME = ITOKAWA
REF_FRAME = ECLIPJ2000
TIME_SYSTEM = TDB
START_TIME = 2026-01-01T00:00:00
STOP_TIME = 2026-01-01T00:03:00
META_STOP
2026-01-01T00:00:00 2.0 0.0 0.0 0.0 0.0001 0.0
2026-01-01T00:01:00 2.0 0.006 0.0 0.0 0.0001 0.0
2026-01-01T00:02:00 2.0 0.012 0.0 0.0 0.0001 0.0
2026-01-01T00:03:00 2.0 0.018 0.0 0.0 0.0001 0.0
";

const AEM: &str = "CCSDS_AEM_VERS = 1.0
CREATION_DATE = 2026-01-01T00:00:00
ORIGINATOR = TEST
META_START
OBJECT_NAME = ITOKAWA
OBJECT_ID = 25143
REF_FRAME_A = ECLIPJ2000
REF_FRAME_B = ITOKAWA_BODY
ATTITUDE_DIR = A2B
TIME_SYSTEM = TDB
START_TIME = 2026-01-01T00:00:00
STOP_TIME = 2026-01-01T00:03:00
ATTITUDE_TYPE = QUATERNION
QUATERNION_TYPE = LAST
META_STOP
DATA_START
2026-01-01T00:00:00 0 0 0 1
2026-01-01T00:03:00 0 0 0.0078 0.99997
DATA_STOP
";

const CSV: &str = "# name: test
t,rx,ry,rz,vx,vy,vz,qw_nt,qx_nt,qy_nt,qz_nt,sx,sy,sz
0,2000,0,0,0,0.1,0,1,0,0,0,1,0,0
60,2000,6,0,0,0.1,0,1,0,0,0,1,0,0
";

fn oem_err(text: &str) -> InputError {
    Oem::parse(text, Path::new("mission.oem")).expect_err("must be refused")
}
fn aem_err(text: &str) -> InputError {
    Aem::parse(text, Path::new("target.aem")).expect_err("must be refused")
}
fn csv_err(text: &str) -> InputError {
    Mission::from_csv_str(text, "mission.csv").expect_err("must be refused")
}
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}
fn check(e: &InputError, file: &str, line: usize, field: &str) {
    assert_eq!(e.line(), line, "{e}");
    assert_eq!(e.field(), field, "{e}");
    let msg = e.to_string();
    let prefix = if line > 0 {
        format!("{file}:{line}")
    } else {
        file.to_string()
    };
    assert!(msg.starts_with(&prefix), "{msg}");
}

#[test]
fn fixtures_are_valid() {
    let o = Oem::parse(OEM, Path::new("mission.oem")).unwrap();
    assert_eq!(o.segments[0].states.len(), 4);
    assert!((o.segments[0].states[1].r.y - 6.0).abs() < 1e-12);
    Aem::parse(AEM, Path::new("target.aem")).unwrap();
    assert_eq!(
        Mission::from_csv_str(CSV, "mission.csv")
            .unwrap()
            .samples
            .len(),
        2
    );
}

#[test]
fn empty_files() {
    for t in ["", "\n\n  \n", "COMMENT only a comment\n"] {
        let e = oem_err(t);
        assert_eq!(e.kind(), &InputErrorKind::Empty);
        check(&e, "mission.oem", 0, "");
        assert_eq!(aem_err(t).kind(), &InputErrorKind::Empty);
    }
    assert_eq!(csv_err("").kind(), &InputErrorKind::Empty);
    assert_eq!(csv_err("# just a comment\n").kind(), &InputErrorKind::Empty);
    // Header but no rows.
    assert_eq!(
        csv_err(CSV.lines().take(2).collect::<Vec<_>>().join("\n").as_str()).kind(),
        &InputErrorKind::Empty
    );
}

#[test]
fn header_only_and_missing_meta_stop() {
    let header: String = OEM.lines().take(3).map(|l| format!("{l}\n")).collect();
    let e = oem_err(&header);
    assert!(matches!(e.kind(), InputErrorKind::MissingKeyword(_)), "{e}");
    // Truncated metadata block (no META_STOP).
    let t: String = OEM.lines().take(10).map(|l| format!("{l}\n")).collect();
    let e = oem_err(&t);
    assert_eq!(e.kind(), &InputErrorKind::Truncated("META_STOP"));
    assert_eq!(e.field(), "META_STOP");
    // META_STOP missing but data follows.
    let t = OEM.replace("META_STOP\n", "");
    let e = oem_err(&t);
    assert!(
        matches!(
            e.kind(),
            InputErrorKind::MissingKeyword("META_STOP") | InputErrorKind::UnexpectedLine(_)
        ),
        "{e}"
    );
    check(
        &e,
        "mission.oem",
        line_of(&t, "2026-01-01T00:00:00 2.0"),
        "META_STOP",
    );
}

#[test]
fn missing_data() {
    let t: String = OEM.lines().take(12).map(|l| format!("{l}\n")).collect();
    let e = oem_err(&t);
    check(&e, "mission.oem", 4, "DATA");
    // AEM without DATA_START, and with DATA_START but no DATA_STOP (truncated).
    let no_start = AEM.replace("DATA_START\n", "");
    let e = aem_err(&no_start);
    assert_eq!(e.kind(), &InputErrorKind::MissingKeyword("DATA_START"));
    let no_stop = AEM.replace("DATA_STOP\n", "");
    let e = aem_err(&no_stop);
    assert_eq!(e.kind(), &InputErrorKind::Truncated("DATA_STOP"));
    // Truncated covariance block.
    let cov = format!("{OEM}COVARIANCE_START\nEPOCH = 2026-01-01T00:00:00\n1.0\n2.0 3.0\n");
    assert_eq!(
        oem_err(&cov).kind(),
        &InputErrorKind::Truncated("COVARIANCE_STOP")
    );
    // A complete covariance block is skipped.
    let rows = "1\n1 2\n1 2 3\n1 2 3 4\n1 2 3 4 5\n1 2 3 4 5 6\n";
    let ok = format!("{OEM}COVARIANCE_START\nEPOCH = 2026-01-01T00:00:00\nCOV_REF_FRAME = RTN\n{rows}COVARIANCE_STOP\n");
    assert_eq!(
        Oem::parse(&ok, Path::new("x")).unwrap().segments[0].covariances_skipped,
        1
    );
}

#[test]
fn non_monotonic_and_duplicate_epochs() {
    let t = OEM.replace("2026-01-01T00:02:00 2.0", "2026-01-01T00:00:30 2.0");
    let e = oem_err(&t);
    assert!(
        matches!(
            e.kind(),
            InputErrorKind::NonMonotonic {
                previous_line: 14,
                ..
            }
        ),
        "{e}"
    );
    check(&e, "mission.oem", 15, "EPOCH");
    assert!(e.to_string().contains("non-monotonic epoch"), "{e}");
    let t = OEM.replace(
        "2026-01-01T00:02:00 2.0 0.012",
        "2026-01-01T00:01:00 2.0 0.013",
    );
    let e = oem_err(&t);
    assert!(
        matches!(e.kind(), InputErrorKind::DuplicateEpoch { .. }),
        "{e}"
    );
    check(&e, "mission.oem", 15, "EPOCH");
    // CSV.
    let t = CSV.replace("60,2000", "0,2000");
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::DuplicateEpoch { .. }
    ));
    let t = CSV.replace("60,2000", "-5,2000");
    let e = csv_err(&t);
    assert!(matches!(e.kind(), InputErrorKind::NonMonotonic { .. }));
    check(&e, "mission.csv", 4, "t");
    // AEM.
    let t = AEM.replace("2026-01-01T00:03:00 0 0", "2026-01-01T00:00:00 0 0");
    assert!(matches!(
        aem_err(&t).kind(),
        InputErrorKind::DuplicateEpoch { .. }
    ));
}

#[test]
fn non_finite_numbers() {
    for bad in ["NaN", "inf", "-inf", "infinity"] {
        let t = OEM.replace("2.0 0.006 0.0", &format!("2.0 {bad} 0.0"));
        let e = oem_err(&t);
        assert!(matches!(e.kind(), InputErrorKind::NonFinite(_)), "{e}");
        check(&e, "mission.oem", 14, "Y");
        let t = CSV.replace("60,2000,6", &format!("60,2000,{bad}"));
        let e = csv_err(&t);
        assert!(matches!(e.kind(), InputErrorKind::NonFinite(_)), "{e}");
        check(&e, "mission.csv", 4, "ry");
    }
}

#[test]
fn unparsable_numbers_and_epochs() {
    let t = OEM.replace(
        "0.0 0.0001 0.0\n2026-01-01T00:02",
        "0.0 0.0001x 0.0\n2026-01-01T00:02",
    );
    let e = oem_err(&t);
    assert!(matches!(e.kind(), InputErrorKind::Number(_)), "{e}");
    check(&e, "mission.oem", 14, "Y_DOT");
    let t = OEM.replace("2026-01-01T00:01:00 2.0", "2026-01-01T00:01:0 2.0");
    let e = oem_err(&t);
    assert!(matches!(e.kind(), InputErrorKind::Epoch { .. }), "{e}");
    check(&e, "mission.oem", 14, "EPOCH");
    let t = OEM.replace(
        "START_TIME = 2026-01-01T00:00:00",
        "START_TIME = 2026-02-30T00:00:00",
    );
    let e = oem_err(&t);
    check(&e, "mission.oem", 10, "START_TIME");
    let t = CSV.replace("60,2000,6", "60,2000,6e");
    assert!(matches!(csv_err(&t).kind(), InputErrorKind::Number(_)));
    // Wrong number of values.
    let t = OEM.replace("2.0 0.006 0.0 0.0 0.0001 0.0", "2.0 0.006 0.0 0.0 0.0001");
    assert!(matches!(
        oem_err(&t).kind(),
        InputErrorKind::FieldCount { found: 5, .. }
    ));
    let t = CSV.replace("60,2000,6,0,", "60,2000,6,");
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::FieldCount { found: 13, .. }
    ));
}

#[test]
fn units() {
    // Data annotations are converted …
    let t = OEM.replace(
        "2.0 0.006 0.0 0.0 0.0001 0.0",
        "2000 [m] 0.006 0.0 0.0 0.1 [m/s] 0.0",
    );
    let o = Oem::parse(&t, Path::new("x")).unwrap();
    assert!((o.segments[0].states[1].r.x - 2000.0).abs() < 1e-12);
    assert!((o.segments[0].states[1].v.y - 0.1).abs() < 1e-15);
    // … unknown ones refused.
    let t = OEM.replace(
        "2.0 0.006 0.0 0.0 0.0001 0.0",
        "2.0 [furlong] 0.006 0.0 0.0 0.0001 0.0",
    );
    let e = oem_err(&t);
    assert_eq!(e.kind(), &InputErrorKind::UnknownUnit("furlong".into()));
    check(&e, "mission.oem", 14, "X");
    let t = OEM.replace(
        "2.0 0.006 0.0 0.0 0.0001 0.0",
        "2.0 0.006 0.0 0.0 0.0001 [km] 0.0",
    );
    assert_eq!(
        oem_err(&t).kind(),
        &InputErrorKind::UnknownUnit("km".into())
    );
    // Units on a keyword that has none.
    let t = OEM.replace("TIME_SYSTEM = TDB", "TIME_SYSTEM = TDB [s]");
    let e = oem_err(&t);
    assert!(matches!(e.kind(), InputErrorKind::UnknownUnit(_)));
    assert_eq!(e.field(), "TIME_SYSTEM");
    // CSV: km accepted, parsecs refused.
    let t = CSV.replace("t,rx,", "t [min],rx [km],");
    let m = Mission::from_csv_str(&t, "x").unwrap();
    assert_eq!(m.samples[1].t, 3600.0);
    assert_eq!(m.samples[0].r_n.x, 2.0e6);
    let t = CSV.replace("vx,", "vx [pc/s],");
    let e = csv_err(&t);
    assert_eq!(e.kind(), &InputErrorKind::UnknownUnit("pc/s".into()));
    check(&e, "mission.csv", 2, "vx");
}

#[test]
fn quaternion_norms() {
    // Within tolerance: renormalised (0.99997 above is already such a case).
    let a = Aem::parse(AEM, Path::new("x")).unwrap();
    assert!((a.segments[0].records[1].q_a_b.quaternion().norm() - 1.0).abs() < 1e-15);
    let t = AEM.replace("0 0 0.0078 0.99997", "0 0 0.0078 0.98");
    let e = aem_err(&t);
    assert!(
        matches!(e.kind(), InputErrorKind::NonUnitQuaternion { .. }),
        "{e}"
    );
    check(&e, "target.aem", 18, "Q1");
    let t = CSV.replace("60,2000,6,0,0,0.1,0,1,", "60,2000,6,0,0,0.1,0,1.01,");
    let e = csv_err(&t);
    assert!(
        matches!(e.kind(), InputErrorKind::NonUnitQuaternion { .. }),
        "{e}"
    );
    check(&e, "mission.csv", 4, "qw_nt");
    let t = CSV.replace("0,0,0,1,0,0\n60", "0,0,0,0.5,0,0\n60");
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::NonUnitVector { .. }
    ));
}

#[test]
fn missing_csv_columns() {
    for col in ["rx", "vz", "qw_nt", "sz"] {
        let header = "t,rx,ry,rz,vx,vy,vz,qw_nt,qx_nt,qy_nt,qz_nt,sx,sy,sz";
        let cols: Vec<&str> = header.split(',').filter(|c| *c != col).collect();
        let t = format!("{}\n", cols.join(","));
        let e = csv_err(&t);
        assert_eq!(e.kind(), &InputErrorKind::MissingColumn(col.into()), "{e}");
        check(&e, "mission.csv", 1, col);
    }
    let e = csv_err("rx,ry,rz,vx,vy,vz,qw_nt,qx_nt,qy_nt,qz_nt,sx,sy,sz\n");
    assert!(matches!(e.kind(), InputErrorKind::MissingColumn(_)));
    // Partial spacecraft quaternion.
    let t = CSV.replace("sx,sy,sz", "sx,sy,sz,qw_nc");
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::MissingColumn(_)
    ));
    // Unknown column (typo).
    let t = CSV.replace("vz,", "vzz,");
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::UnknownKeyword(_)
    ));
}

#[test]
fn absurd_line_lengths() {
    let long = format!("COMMENT {}\n", "x".repeat(MAX_LINE_BYTES + 1));
    let t = OEM.replacen(
        "ORIGINATOR = TEST\n",
        &format!("ORIGINATOR = TEST\n{long}"),
        1,
    );
    let e = oem_err(&t);
    assert!(
        matches!(e.kind(), InputErrorKind::LineTooLong { .. }),
        "{e}"
    );
    check(&e, "mission.oem", 4, "");
    let t = format!("{CSV}{}\n", "1,".repeat(MAX_LINE_BYTES));
    assert!(matches!(
        csv_err(&t).kind(),
        InputErrorKind::LineTooLong { .. }
    ));
}

#[test]
fn wrong_keywords_and_versions() {
    let t = OEM.replace(
        "OBJECT_ID = 2026-001A",
        "OBJECT_ID = 2026-001A\nOBJEKT_NAME = X",
    );
    let e = oem_err(&t);
    assert_eq!(
        e.kind(),
        &InputErrorKind::UnknownKeyword("OBJEKT_NAME".into())
    );
    assert_eq!(e.line(), 7);
    let t = OEM.replace("CENTER_NAME = ITOKAWA\n", "");
    assert_eq!(
        oem_err(&t).kind(),
        &InputErrorKind::MissingKeyword("CENTER_NAME")
    );
    let t = OEM.replace("CCSDS_OEM_VERS = 2.0", "CCSDS_OEM_VERS = 3.0");
    let e = oem_err(&t);
    assert!(matches!(e.kind(), InputErrorKind::UnsupportedVersion(_)));
    check(&e, "mission.oem", 1, "CCSDS_OEM_VERS");
    let t = OEM.replace(
        "REF_FRAME = ECLIPJ2000",
        "REF_FRAME = ECLIPJ2000\nREF_FRAME = ICRF",
    );
    assert!(matches!(
        oem_err(&t).kind(),
        InputErrorKind::DuplicateKeyword(_)
    ));
    let t = AEM.replace("ATTITUDE_TYPE = QUATERNION", "ATTITUDE_TYPE = SPIN");
    let e = aem_err(&t);
    assert!(matches!(
        e.kind(),
        InputErrorKind::UnsupportedAttitudeType(_)
    ));
    assert!(
        e.to_string().contains("unsupported attitude type SPIN"),
        "{e}"
    );
    let t = AEM.replace("ATTITUDE_DIR = A2B", "ATTITUDE_DIR = UP");
    assert!(matches!(
        aem_err(&t).kind(),
        InputErrorKind::InvalidValue(_)
    ));
    let t = AEM.replace("QUATERNION_TYPE = LAST", "QUATERNION_TYPE = MIDDLE");
    assert!(matches!(
        aem_err(&t).kind(),
        InputErrorKind::InvalidValue(_)
    ));
    let t = AEM.replace("QUATERNION_TYPE = LAST\n", "");
    assert_eq!(
        aem_err(&t).kind(),
        &InputErrorKind::MissingKeyword("QUATERNION_TYPE")
    );
    // Data outside START/STOP.
    let t = OEM.replace(
        "STOP_TIME = 2026-01-01T00:03:00",
        "STOP_TIME = 2026-01-01T00:02:00",
    );
    let e = oem_err(&t);
    check(&e, "mission.oem", 16, "EPOCH");
}

#[test]
fn display_format() {
    let t = OEM.replace("2026-01-01T00:02:00 2.0", "2026-01-01T00:00:30 2.0");
    let e = oem_err(&t);
    assert_eq!(
        e.to_string(),
        "mission.oem:15: field EPOCH: non-monotonic epoch 2026-01-01T00:00:30 (previous record at line 14 is later)"
    );
}

#[test]
fn inconsistent_files() {
    let sun = OEM.replace("OBJECT_NAME = SC", "OBJECT_NAME = SUN");
    // Good combination.
    let m = Mission::from_ccsds_str(OEM, "sc.oem", AEM, "t.aem", &sun, "sun.oem").unwrap();
    assert_eq!(m.samples.len(), 4);
    // Frames that do not match.
    let bad = AEM.replace("REF_FRAME_A = ECLIPJ2000", "REF_FRAME_A = EME2000");
    let e = Mission::from_ccsds_str(OEM, "sc.oem", &bad, "t.aem", &sun, "sun.oem").unwrap_err();
    assert!(matches!(e.kind(), InputErrorKind::Inconsistent(_)));
    assert_eq!(e.file(), Path::new("t.aem"));
    let bad = sun.replace("CENTER_NAME = ITOKAWA", "CENTER_NAME = EARTH");
    let e = Mission::from_ccsds_str(OEM, "sc.oem", AEM, "t.aem", &bad, "sun.oem").unwrap_err();
    assert_eq!(e.file(), Path::new("sun.oem"));
    // Attitude that does not cover the spacecraft epochs.
    let short = AEM.replace("2026-01-01T00:03:00 0 0", "2026-01-01T00:02:00 0 0");
    let e = Mission::from_ccsds_str(OEM, "sc.oem", &short, "t.aem", &sun, "sun.oem").unwrap_err();
    assert!(matches!(e.kind(), InputErrorKind::Inconsistent(_)));
    check(&e, "sc.oem", 16, "EPOCH");
}
