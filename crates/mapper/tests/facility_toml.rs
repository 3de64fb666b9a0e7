//! Facility: thesis values, TOML round trip, errors naming key and line, robot models.

use gp12_kin::{fk, ik, Branch, IkRequest};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use raffaello_mapper::facility::Robot;
use raffaello_mapper::facility::{Facility, FacilityErrorKind};
use raffaello_mapper::leg::Hemisphere;

const CAMERA: usize = Robot::Camera.index();
const TARGET: usize = Robot::Target.index();

#[test]
fn thesis_values() {
    let f = Facility::raffaello();
    assert_eq!(f.robots[TARGET].base_xyz_m, [2.1118, -0.1710, 0.0132]);
    assert_eq!(f.robots[CAMERA].base_xyz_m, [0.0; 3]);
    assert_eq!(f.robots[CAMERA].lower_deg[4], -140.0);
    assert_eq!(f.robots[TARGET].upper_deg[4], 90.0);
    assert_eq!(f.robots[TARGET].upper_deg[5], 455.0);
    assert_eq!(f.room.floor_z, 0.10);
    assert_eq!(f.room.ceiling_z, 2.25);
    assert_eq!(f.room.west_x, 3.50);
    assert_eq!(f.room.east_x, -1.40);
    assert_eq!(f.room.south_y, 1.45);
    assert_eq!(f.room.north_y, -1.75);
    assert_eq!(f.margins.theta_deg, 5.0);
    assert_eq!(f.margins.robot_m, 0.3);
    assert_eq!(f.margins.phase_deg, 20.0);
    assert_eq!(f.camera.width_px, 1296);
    assert_eq!(f.camera.height_px, 966);
    assert!((f.camera.fx_px - 2_133.333_333).abs() < 1e-3);
    let a = f.mockup.semi_axes();
    assert!((a - Vector3::new(267.5, 147.0, 104.5) / 2000.0).norm() < 1e-15);
    assert_eq!(f.bounds.x3, [0.2, 1.0]);
}

#[test]
fn toml_round_trips_exactly_and_is_commented() {
    let f = Facility::raffaello();
    let text = f.to_toml();
    assert!(text.contains("Table 2.4"));
    assert!(text.contains("Table 2.7"));
    assert!(text.contains("Assumption"));
    let back = Facility::from_toml_str(&text, "default.toml").unwrap();
    assert_eq!(back, f);
    assert_eq!(back.to_toml(), text);
    // Changed values survive too.
    let mut g = f.clone();
    g.lamp.position_m = [1.0 + (0.1 + 0.2), -1.0 - 1.0 / 3.0, 1.234_567_890_123_456_7];
    g.robots[TARGET].base_rpy_deg[2] = 179.999_999_999;
    g.camera.k1 = -1.0e-17;
    let back = Facility::from_toml_str(&g.to_toml(), "g").unwrap();
    assert_eq!(back, g);
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from} not in the default TOML");
    text.replacen(from, to, 1)
}

fn line_of(text: &str, key: &str) -> usize {
    let prefix = format!("{key} = ");
    text.lines().position(|l| l.starts_with(&prefix)).unwrap() + 1
}

#[test]
fn unknown_key_is_named_with_line() {
    let text = Facility::raffaello().to_toml();
    let bad = replace_once(&text, "body_radius_m = ", "bdy_radius_m = ");
    let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::UnknownKey);
    assert_eq!(e.key(), "lamp.bdy_radius_m");
    assert_eq!(e.line(), Some(line_of(&bad, "bdy_radius_m")));
    assert!(e.to_string().starts_with("f.toml:"), "{e}");
    // Unknown table.
    let bad = format!("{text}\n[extra]\nfoo = 1\n");
    let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::UnknownKey);
    assert_eq!(e.key(), "extra");
}

#[test]
fn missing_and_mistyped_keys() {
    let text = Facility::raffaello().to_toml();
    let line = text
        .lines()
        .find(|l| l.starts_with("max_distance_m"))
        .unwrap();
    let bad = text.replace(&format!("{line}\n"), "");
    let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::MissingKey);
    assert!(e.key().ends_with("max_distance_m"), "{}", e.key());
    let bad = replace_once(&text, "ceiling_z = 2.25", "ceiling_z = \"high\"");
    let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::Syntax);
    assert_eq!(e.key(), "room.ceiling_z");
    assert_eq!(e.line(), Some(line_of(&bad, "ceiling_z")));
}

#[test]
fn invalid_values_are_named() {
    let text = Facility::raffaello().to_toml();
    // The lamp's beam as printed, and one not of unit length.
    let beam = text
        .lines()
        .find(|l| l.starts_with("beam = ["))
        .expect("the lamp's beam in the default TOML")
        .to_string();
    let cases = [
        (
            beam.as_str(),
            "beam = [0.0, 1.0, -0.42261826174069944]",
            "lamp.beam",
            "beam",
        ),
        (
            "ceiling_z = 2.25",
            "ceiling_z = 0.05",
            "room.ceiling_z",
            "ceiling_z",
        ),
        ("west_x = 3.5", "west_x = -2.0", "room.west_x", "west_x"),
        (
            "max_distance_m = 2.2",
            "max_distance_m = 0.0",
            "target_range.max_distance_m",
            "max_distance_m",
        ),
        (
            "support_radius_m = 0.02",
            "support_radius_m = -0.02",
            "mockup.support_radius_m",
            "support_radius_m",
        ),
        ("fx_px = ", "fx_px = -1.0 #", "camera.fx_px", "fx_px"),
    ];
    for (from, to, key, needle) in cases {
        let bad = replace_once(&text, from, to);
        let e = Facility::from_toml_str(&bad, "f.toml").unwrap_err();
        assert_eq!(e.kind(), FacilityErrorKind::Invalid, "{e}");
        assert_eq!(e.key(), key, "{e}");
        assert_eq!(e.line(), Some(line_of(&bad, needle)), "{e}");
    }
    // Inverted joint limit on the second robot's B axis.
    let mut f = Facility::raffaello();
    f.robots[TARGET].lower_deg[4] = 95.0;
    let e = Facility::from_toml_str(&f.to_toml(), "f.toml").unwrap_err();
    assert_eq!(e.key(), "robots[1].lower_deg[4]");
    let t = f.to_toml();
    let second = t.match_indices("lower_deg").nth(1).unwrap().0;
    assert_eq!(e.line(), Some(t[..second].lines().count() + 1));
    // Zero radius, bad bounds, lamp outside the room.
    let mut f = Facility::raffaello();
    f.robots[CAMERA].link_radii_m[2] = 0.0;
    assert_eq!(f.validate().unwrap_err().key(), "robots[0].link_radii_m[2]");
    let mut f = Facility::raffaello();
    f.bounds.x3 = [0.5, 0.2];
    assert_eq!(f.validate().unwrap_err().key(), "bounds.x3");
    let mut f = Facility::raffaello();
    f.lamp.position_m[1] = -2.0;
    assert_eq!(f.validate().unwrap_err().key(), "lamp.position_m");
    let mut f = Facility::raffaello();
    f.camera.k2 = f64::NAN;
    assert_eq!(f.validate().unwrap_err().key(), "camera.k2");
}

#[test]
fn load_reads_files_and_reports_io() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("facility.toml");
    std::fs::write(&p, Facility::raffaello().to_toml()).unwrap();
    assert_eq!(Facility::load(&p).unwrap(), Facility::raffaello());
    let e = Facility::load(&dir.path().join("missing.toml")).unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::Io);
    assert!(e.origin().ends_with("missing.toml"));
}

#[test]
fn robot_models_place_bases_and_tools() {
    let f = Facility::raffaello();
    let home = [0.0; 6];
    // GP12₂ faces GP12₁: its J6 origin at home is 0.895 m towards −x from its base.
    let r2 = f
        .robot(Robot::Target, Hemisphere::North)
        .with_tool(Isometry3::identity());
    let p = fk(&r2, &home).unwrap().points[5];
    let expect = Vector3::new(2.1118 - 0.895, -0.1710, 0.0132 + 1.264);
    assert!((p.coords - expect).norm() < 1e-12, "{p}");
    assert_eq!(r2.limits.upper[4], 90f64.to_radians());
    assert_eq!(r2.limits.speed[5], 12.2);
    // Camera: boresight C x along the flange approach axis, optical centre 0.15 m out.
    let r1 = f.robot(Robot::Camera, Hemisphere::North);
    let flange = fk(&r1.with_tool(Isometry3::identity()), &home)
        .unwrap()
        .t_g_ee;
    let cam = fk(&r1, &home).unwrap().t_g_ee;
    let z_flange = flange.rotation * Vector3::z();
    assert!((cam.rotation * Vector3::x() - z_flange).norm() < 1e-12);
    let d = cam.translation.vector - flange.translation.vector;
    assert!((d - z_flange * 0.15).norm() < 1e-12);
    // Mock-up faces: T z along +flange z (A) or −flange z (B), same centre.
    let a = fk(&f.robot(Robot::Target, Hemisphere::North), &home)
        .unwrap()
        .t_g_ee;
    let b = fk(&f.robot(Robot::Target, Hemisphere::South), &home)
        .unwrap()
        .t_g_ee;
    let fl2 = fk(&r2, &home).unwrap().t_g_ee;
    let z2 = fl2.rotation * Vector3::z();
    assert!((a.rotation * Vector3::z() - z2).norm() < 1e-12);
    assert!((b.rotation * Vector3::z() + z2).norm() < 1e-12);
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
}

#[test]
fn targets_on_the_beam_are_reachable_by_gp12_2() {
    let f = Facility::raffaello();
    let r2 = f.robot(Robot::Target, Hemisphere::North);
    for k in 0..=8 {
        let x3 = 0.2 + 0.1 * k as f64;
        let p = f.target_centre(x3);
        assert!(f.room.contains(&p));
        // The mock-up held with the support pointing back at GP12₂ (spin axis along the
        // direction from GP12₂ to the target): the natural pose; it must be reachable.
        let base = Vector3::from(f.robots[TARGET].base_xyz_m);
        let dir = (p.coords - base - Vector3::new(0.0, 0.0, 0.45)).normalize();
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &dir).unwrap();
        let pose = Isometry3::from_parts(Translation3::from(p.coords), rot);
        let sol = ik(
            &r2,
            &pose,
            &IkRequest::Continuous {
                branch: Branch::BPlusTMinus,
                previous: None,
            },
        )
        .unwrap();
        assert!(
            sol.reach_margin < -0.05,
            "x3 = {x3}: margin {}",
            sol.reach_margin
        );
    }
}

#[test]
#[ignore = "prints the default TOML"]
fn print_default() {
    println!("{}", Facility::raffaello().to_toml());
}

#[test]
fn goal_joint_names_round_trip_and_are_refused_by_key_and_line() {
    let mut f = Facility::raffaello();
    let names: [String; 6] = std::array::from_fn(|j| format!("arm2/j{}", j + 1));
    f.robots[TARGET].goal_joint_names = Some(names.clone());
    let text = f.to_toml();
    assert!(text.contains("goal_joint_names = [\"arm2/j1\""), "{text}");
    let back = Facility::from_toml_str(&text, "lab.toml").unwrap();
    assert_eq!(back, f);
    assert_eq!(back.robots[CAMERA].goal_joint_names, None);
    // A name twice: refused at its key and line.
    let bad = text.replace("\"arm2/j5\"", "\"arm2/j2\"");
    let e = Facility::from_toml_str(&bad, "lab.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::Invalid);
    assert_eq!(e.key(), "robots[1].goal_joint_names[4]");
    let line = bad
        .lines()
        .position(|l| l.starts_with("goal_joint_names"))
        .unwrap()
        + 1;
    assert_eq!(e.line(), Some(line), "{e}");
    // Five names are a type error of the key.
    let five = text.replace(", \"arm2/j6\"", "");
    let e = Facility::from_toml_str(&five, "lab.toml").unwrap_err();
    assert!(e.to_string().contains("goal_joint_names"), "{e}");
}
