//! The mock-up mount follows the length scale: at any δ_L the body is seated on the support's
//! end, the EE point (the target centre the plan assumes) is the seated body's centre, the
//! facility file prints that mount, and a stated mount that disagrees is refused by key.

use gp12_kin::fk;
use nalgebra::{Isometry3, Point3, Vector3};
use raffaello_mapper::facility::{Facility, FacilityErrorKind, Robot, MOUNT_TOLERANCE_M};
use raffaello_mapper::leg::Hemisphere;

/// Itokawa's semi-axes (m) and the support length (m) of the embedded facility, restated.
const ITOKAWA: [f64; 3] = [267.5, 147.0, 104.5];
const SUPPORT: f64 = 0.12;

const SCALES: [f64; 3] = [1.0 / 669.0, 1.0 / 2000.0, 1.0 / 3000.0];

fn at_scale(delta_l: f64) -> Facility {
    let mut f = Facility::raffaello();
    f.mockup.delta_l = delta_l;
    f.validate().unwrap();
    f
}

/// Where the J6 axis (x = y = 0) pierces the ellipsoid of semi-axes `a` posed by `tool` in J6:
/// the two roots z of `Σ ((R_J6/Tᵀ ((0, 0, z) − c))ᵢ / aᵢ)² = 1`, nearest the flange first.
fn axis_crossings(tool: &Isometry3<f64>, a: [f64; 3]) -> (f64, f64) {
    let rt = tool.rotation.inverse();
    let u = rt * Vector3::z();
    let v = rt * -tool.translation.vector;
    let (mut qa, mut qb, mut qc) = (0.0, 0.0, -1.0);
    for i in 0..3 {
        let w = 1.0 / (a[i] * a[i]);
        qa += u[i] * u[i] * w;
        qb += 2.0 * u[i] * v[i] * w;
        qc += v[i] * v[i] * w;
    }
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    ((-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa))
}

#[test]
fn the_body_touches_the_support_end_at_any_scale() {
    for delta_l in SCALES {
        let f = at_scale(delta_l);
        let a = ITOKAWA.map(|x| x * delta_l);
        for h in [Hemisphere::North, Hemisphere::South] {
            let tool = f.robot(Robot::Target, h).t_j6_ee;
            let (near, far) = axis_crossings(&tool, a);
            assert!(
                (near - SUPPORT).abs() < 1e-12,
                "δ_L = {delta_l}, {h:?}: the body meets the J6 axis at z = {near} m, the \
                 support ends at {SUPPORT} m"
            );
            assert!((far - (SUPPORT + 2.0 * a[2])).abs() < 1e-12, "{far}");
            // The spin axis is on the J6 axis, so the whole body lies beyond the support's
            // end: its lowest point along J6 z is the pole.
            let low = tool.translation.z - (tool.rotation * Vector3::z()).z.abs() * a[2];
            assert!((low - SUPPORT).abs() < 1e-12, "{low}");
            // The EE point of GP12₂ is the seated body's centre, wherever the arm is.
            let robot = f.robot(Robot::Target, h);
            let bare = robot.with_tool(Isometry3::identity());
            for q in [
                [0.0; 6],
                [0.3, -0.4, 0.5, 1.0, 0.7, -2.0],
                [-1.2, 0.6, -0.3, -2.5, -0.5, 4.0],
            ] {
                let flange = fk(&bare, &q).unwrap().t_g_ee;
                let seated = flange * Point3::new(0.0, 0.0, SUPPORT + a[2]);
                let ee = fk(&robot, &q).unwrap().t_g_ee.translation.vector;
                assert!((ee - seated.coords).norm() < 1e-12, "{delta_l} {h:?} {q:?}");
            }
        }
    }
    // At the embedded 1/2000 the pole seats on the support's end: 0.12 m + 104.5 m / 2000.
    let f = Facility::raffaello();
    let z = f
        .robot(Robot::Target, Hemisphere::North)
        .t_j6_ee
        .translation
        .z;
    assert!((z - 0.172_25).abs() < 1e-15, "{z}");
}

#[test]
fn a_face_with_another_principal_axis_on_the_support_seats_on_that_semi_axis() {
    // Pitch 90°: the body's x axis (the longest) along the J6 axis.
    let mut f = at_scale(1.0 / 2000.0);
    f.mockup.face_b_rpy_deg = [0.0, 90.0, 0.0];
    f.validate().unwrap();
    let a = ITOKAWA.map(|x| x / 2000.0);
    let tool = f.robot(Robot::Target, Hemisphere::South).t_j6_ee;
    let (near, _) = axis_crossings(&tool, a);
    assert!((near - SUPPORT).abs() < 1e-12, "{near}");
    assert!((tool.translation.z - (SUPPORT + a[0])).abs() < 1e-12);
    // A tilt that puts no principal axis on the support is refused.
    f.mockup.face_b_rpy_deg = [10.0, 0.0, 0.0];
    let e = f.validate().unwrap_err();
    assert_eq!(e.key(), "mockup.face_b_rpy_deg");
    assert!(e.message().contains("principal axis"), "{e}");
    assert!(e.message().contains("10.000000°"), "{e}");
}

fn line_of(text: &str, key: &str) -> usize {
    let prefix = format!("{key} = ");
    text.lines().position(|l| l.starts_with(&prefix)).unwrap() + 1
}

#[test]
fn the_file_prints_the_seated_mount_and_reads_it_back() {
    for delta_l in SCALES {
        let f = at_scale(delta_l);
        let text = f.to_toml();
        let z = SUPPORT + ITOKAWA[2] * delta_l;
        for key in ["face_a_xyz_m", "face_b_xyz_m"] {
            let want = format!("{key} = [0.0, 0.0, {z:?}]");
            assert!(text.contains(&want), "{want} not in\n{text}");
        }
        let back = Facility::from_toml_str(&text, "f.toml").unwrap();
        assert_eq!(back, f);
        // The mounts may be left out: they are derived.
        let omitted: String = text
            .lines()
            .filter(|l| !l.starts_with("face_a_xyz_m") && !l.starts_with("face_b_xyz_m"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(Facility::from_toml_str(&omitted, "f.toml").unwrap(), f);
    }
}

#[test]
fn a_stated_mount_off_the_seat_is_refused_naming_the_key() {
    let text = at_scale(1.0 / 3000.0).to_toml();
    let stale = "face_a_xyz_m = [0.0, 0.0, 0.15483333333333332]";
    assert!(text.contains(stale));
    // The case: a file at 1/2000 keeping the 1/3000 mount: the pole 17.4 mm inside
    // the 120 mm support.
    let bad = text.replacen("delta_l = 0.0003333333333333333", "delta_l = 0.0005", 1);
    let e = Facility::from_toml_str(&bad, "lab.toml").unwrap_err();
    assert_eq!(e.kind(), FacilityErrorKind::Invalid);
    assert_eq!(e.key(), "mockup.face_a_xyz_m");
    assert_eq!(e.line(), Some(line_of(&bad, "face_a_xyz_m")));
    let inside = (SUPPORT + ITOKAWA[2] / 2000.0 - 0.154_833_333_333_333_32) * 1e3;
    assert!((inside - 17.417).abs() < 1e-3, "{inside}");
    let msg = e.to_string();
    assert!(msg.starts_with("lab.toml:"), "{msg}");
    assert!(msg.contains("17.417 mm inside its support"), "{msg}");
    assert!(msg.contains("support_length_m"), "{msg}");
    // Face B alone stale.
    let bad = text.replacen(
        "face_b_xyz_m = [0.0, 0.0, 0.15483333333333332]",
        "face_b_xyz_m = [0.0, 0.0, 0.15]",
        1,
    );
    let e = Facility::from_toml_str(&bad, "lab.toml").unwrap_err();
    assert_eq!(e.key(), "mockup.face_b_xyz_m");
    assert_eq!(e.line(), Some(line_of(&bad, "face_b_xyz_m")));
    assert!(e.message().contains("4.833 mm inside its support"), "{e}");
    // Through the flange, short of the support's end, off the axis.
    for (to, needle) in [
        ("[0.0, 0.0, 0.02]", "through the flange"),
        (
            "[0.0, 0.0, 0.2]",
            "gap between the support's end and the mock-up",
        ),
        (
            "[0.01, 0.0, 0.15483333333333332]",
            "10.000 mm off the support axis",
        ),
        ("[0.0, 0.0, nan]", "not finite"),
    ] {
        let bad = text.replacen(stale, &format!("face_a_xyz_m = {to}"), 1);
        let e = Facility::from_toml_str(&bad, "lab.toml").unwrap_err();
        assert_eq!(
            e.key().split('[').next(),
            Some("mockup.face_a_xyz_m"),
            "{e}"
        );
        assert!(e.message().contains(needle), "{to}: {e}");
    }
    // A hand-typed value within the tolerance is accepted and the exact seat used.
    let typed = text.replacen(stale, "face_a_xyz_m = [0.0, 0.0, 0.15483]", 1);
    let typed_off: f64 = 0.154_833_333_333_333_32 - 0.15483;
    assert!(typed_off < MOUNT_TOLERANCE_M, "{typed_off}");
    assert_eq!(
        Facility::from_toml_str(&typed, "lab.toml").unwrap(),
        at_scale(1.0 / 3000.0)
    );
}

#[test]
fn the_scene_draws_the_support_from_the_body_to_the_flange() {
    use raffaello_mapper::plan::{Scene, ShapeKind};
    for delta_l in SCALES {
        let f = at_scale(delta_l);
        let a = ITOKAWA.map(|x| x * delta_l);
        for h in [Hemisphere::North, Hemisphere::South] {
            let scene = Scene::from_facility(&f, h);
            let tool = f.robot(Robot::Target, h).t_j6_ee;
            // The flange centre in {T}: where the support starts.
            let flange_t = tool.inverse() * Point3::origin();
            let (mut found, mut spheres) = (0, 0);
            for s in &scene.on_ee[Robot::Target] {
                match s.kind {
                    ShapeKind::Cylinder { length, .. } => {
                        assert_eq!(length, SUPPORT);
                        let axis = s.pose.rotation * Vector3::z();
                        let ends = [
                            s.pose * Point3::new(0.0, 0.0, -length / 2.0),
                            s.pose * Point3::new(0.0, 0.0, length / 2.0),
                        ];
                        let (flange_end, body_end) =
                            if (ends[0] - flange_t).norm() < (ends[1] - flange_t).norm() {
                                (ends[0], ends[1])
                            } else {
                                (ends[1], ends[0])
                            };
                        assert!((flange_end - flange_t).norm() < 1e-12, "{delta_l} {h:?}");
                        // The body end is the body's pole: on the T z axis at ∓a_z.
                        assert!((body_end.coords.norm() - a[2]).abs() < 1e-12);
                        assert!(axis.cross(&Vector3::z()).norm() < 1e-12);
                        found += 1;
                    }
                    ShapeKind::Sphere { size } => {
                        assert_eq!(s.pose, Isometry3::identity());
                        // The ellipsoid, or the collision model's payload ball around it
                        // (radius = the largest semi-axis).
                        let ellipsoid = (0..3).all(|i| (size[i] - 2.0 * a[i]).abs() < 1e-15);
                        let ball = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                        let payload = size.iter().all(|x| (x - 2.0 * ball).abs() < 1e-15);
                        assert!(ellipsoid || payload, "{size:?}");
                        spheres += 1;
                    }
                    _ => {}
                }
            }
            assert_eq!(found, 1);
            assert_eq!(spheres, 2);
        }
    }
}
