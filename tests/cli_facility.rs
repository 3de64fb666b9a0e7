//! `map --facility`: a facility refused by its static checks exits 2 naming the TOML key and
//! writes no plan; `--length-scale` moves the mock-up's mount, and the plan records and uses
//! the seated one.

use crate::util::run_in;
use gp12_kin::nalgebra::{Point3, Vector3};
use gp12_kin::{fk, Gp12};
use raffaello_mapper::facility::Facility;
use raffaello_mapper::plan;

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from} not in the default TOML");
    text.replacen(from, to, 1)
}

#[test]
fn a_refused_facility_exits_2_naming_the_key_and_writes_no_plan() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = Facility::raffaello().to_toml();
    let second = text.match_indices("[[robots]]").nth(1).unwrap().0;
    let room = text.find("[room]").unwrap();
    let third = format!("{}{}{}", &text[..room], &text[second..room], &text[room..]);
    let base2 = "base_xyz_m = [2.1118, -0.171, 0.0132]";
    // The lamp's position and the mock-up's scale as printed (the first of each key).
    let line = |key: &str| -> String {
        text.lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("{key} in the default TOML"))
            .to_string()
    };
    let lamp = line("position_m = [");
    let lamp = lamp.as_str();
    let delta_l = line("delta_l = ");
    assert_eq!(
        delta_l, "delta_l = 0.0005",
        "the embedded mock-up at 1/2000"
    );
    let cases = [
        (third, "robots[2]", "exactly two [[robots]]"),
        (
            replace_once(&text, base2, "base_xyz_m = [0.0, 0.0, 0.0]"),
            "robots[1].base_xyz_m",
            "same place",
        ),
        (
            replace_once(&text, base2, "base_xyz_m = [5.0, -0.171, 0.0132]"),
            "robots[1].base_xyz_m",
            "outside the room",
        ),
        (
            replace_once(&text, lamp, "position_m = [2.1118, -0.171, 1.775]"),
            "lamp.position_m",
            "base column",
        ),
        (
            replace_once(&text, lamp, "position_m = [3.33, -1.0, 1.775]"),
            "lamp.position_m",
            "west wall",
        ),
        (
            replace_once(&text, &delta_l, "delta_l = 0.00075"),
            "mockup.face_a_xyz_m",
            "inside its support",
        ),
    ];
    for (i, (toml, key, needle)) in cases.iter().enumerate() {
        let name = format!("bad{i}.toml");
        std::fs::write(d.join(&name), toml).unwrap();
        let r = run_in(d, &["map", "--quiet", "--facility", &name], "");
        assert_eq!(r.code, 2, "{key}: {}\n{}", r.stdout, r.stderr);
        for want in [name.as_str(), key, needle] {
            assert!(
                r.stderr.contains(want),
                "{key}: stderr lacks {want}: {}",
                r.stderr
            );
        }
        assert!(!d.join("raffaello-plan.mcap").exists(), "{key}");
    }
}

#[test]
fn the_plan_uses_and_records_the_mount_at_the_requested_length_scale() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The first 120 samples of the embedded mission: one northern leg, feasible at 1/2000.
    crate::util::short_mission(d, 120);
    // The printed default file states the 1/3000 mount; the run at 1/2000 re-seats it.
    std::fs::write(d.join("lab.toml"), Facility::raffaello().to_toml()).unwrap();
    let r = run_in(
        d,
        &[
            "map",
            "--quiet",
            "--csv",
            "short.csv",
            "--facility",
            "lab.toml",
            "--length-scale",
            "1/2000",
            "-o",
            "p.mcap",
        ],
        "",
    );
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let p = plan::read(&std::fs::read(d.join("p.mcap")).unwrap()).unwrap();
    let f = Facility::from_toml_str(&p.facility_toml, "plan").unwrap();
    assert_eq!(f.mockup.delta_l, 0.0005);
    // Support 0.12 m plus Itokawa's 104.5 m polar semi-axis at 1/2000.
    let seat = 0.12 + 104.5 / 2000.0;
    let line = p
        .facility_toml
        .lines()
        .find(|l| l.starts_with("face_a_xyz_m"))
        .unwrap();
    let z: f64 = line
        .trim_end_matches(']')
        .rsplit(", ")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((z - seat).abs() < 1e-15, "{line}");
    // Every sample: the body seated on GP12₂'s flange (flange FK of the bare arm, then the
    // seat along the flange axis) is where the plan puts the target, on the lamp beam at x₃.
    let bare = Gp12::datasheet().with_base(f.robots[1].t_g_b());
    let lamp = Point3::from(f.lamp.position_m);
    let beam = Vector3::from(f.lamp.beam);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for leg in &p.legs {
        let centre = lamp + beam * (leg.record.summary.x[2] * f.target_range.max_distance_m);
        for s in &leg.samples {
            let flange = fk(&bare, &s.q[1]).unwrap().t_g_ee;
            let body = flange * Point3::new(0.0, 0.0, seat);
            worst = worst.max((body - centre).norm());
            n += 1;
        }
    }
    assert!(n >= 100, "{n} samples");
    assert!(worst < 1e-9, "seated body {worst} m from the target centre");
    let r = run_in(d, &["verify", "p.mcap"], "");
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
}
