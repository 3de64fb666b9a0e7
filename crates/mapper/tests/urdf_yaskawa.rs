//! The sign table of the README ("Playing it to a robot controller") against Yaskawa's own
//! GP12 description (ROS-Industrial's `motoman_gp12_support`, vendored as
//! `tests/data/yaskawa-gp12/gp12.urdf`, see its SOURCES.md): the table is parsed from the
//! README, its URDF columns must be the vendored file's numbers and its facility columns the
//! embedded facility's, and `urdf-rs` + `k` forward kinematics of the vendored URDF at
//! `q_yaskawa = sign ⊙ q_plan + offset` must put `tool0` where gp12-kin puts the flange J6
//! (base_link = the robot's base frame B) for many random joint vectors.

use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::plan;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::urdf_cell::ours;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn yaskawa_urdf() -> String {
    std::fs::read_to_string(root().join("tests/data/yaskawa-gp12/gp12.urdf")).unwrap()
}

/// One row of the README's sign table.
#[derive(Debug)]
struct Row {
    axis: String,
    plan_joint: String,
    yaskawa_joint: String,
    sign: f64,
    offset: f64,
    /// Facility ranges, degrees: GP12₁ and GP12₂ `[lower, upper]`.
    ours_deg: [[f64; 2]; 2],
    /// URDF range, rad.
    urdf_rad: [f64; 2],
    /// Facility speed and URDF velocity, rad/s.
    speed: [f64; 2],
}

/// A number as the README writes it (Unicode minus allowed).
fn num(s: &str) -> f64 {
    let t = s.trim().trim_matches('`').replace('−', "-");
    t.parse()
        .unwrap_or_else(|_| panic!("README sign table: not a number: {s:?}"))
}

/// `a … b` as two numbers.
fn range(s: &str) -> [f64; 2] {
    let (a, b) = s
        .split_once('…')
        .unwrap_or_else(|| panic!("README sign table: not a range: {s:?}"));
    [num(a), num(b)]
}

/// The rows of the README table whose header starts `| axis | plan joint |`.
fn readme_table() -> Vec<Row> {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut lines = text
        .lines()
        .skip_while(|l| !l.starts_with("| axis | plan joint |"));
    lines.next().expect("README: the sign table's header");
    lines.next().expect("README: the sign table's rule");
    lines
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(c.len(), 8, "README sign table row {l:?}");
            let ours: Vec<[f64; 2]> = c[5].split('/').map(range).collect();
            let speed: Vec<f64> = c[7].split('/').map(num).collect();
            Row {
                axis: c[0].to_string(),
                plan_joint: c[1].trim_matches('`').to_string(),
                yaskawa_joint: c[2].trim_matches('`').to_string(),
                sign: num(c[3]),
                offset: num(c[4]),
                ours_deg: [ours[0], ours[1]],
                urdf_rad: range(c[6]),
                speed: [speed[0], speed[1]],
            }
        })
        .collect()
}

#[test]
fn readme_sign_table_names_the_axes_and_quotes_both_limit_sets() {
    let rows = readme_table();
    assert_eq!(rows.len(), 6, "{rows:?}");
    let urdf = urdf_rs::read_from_string(&yaskawa_urdf()).unwrap();
    let f = Facility::raffaello();
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(row.axis, gp12_kin::JOINT_NAMES[j]);
        // `gp12_N/joint_s`: the plan's name of this axis for both robots.
        for r in Robot::BOTH {
            let name = row.plan_joint.replace('N', &r.number().to_string());
            assert_eq!(name, plan::joint_names(r)[j]);
        }
        assert!(row.sign == 1.0 || row.sign == -1.0, "{row:?}");
        let joint = urdf
            .joints
            .iter()
            .find(|x| x.name == row.yaskawa_joint)
            .unwrap_or_else(|| panic!("no joint {} in the Yaskawa URDF", row.yaskawa_joint));
        assert_eq!(joint.joint_type, urdf_rs::JointType::Revolute);
        assert_eq!(
            row.urdf_rad,
            [joint.limit.lower, joint.limit.upper],
            "{row:?}"
        );
        assert_eq!(row.speed[1], joint.limit.velocity, "{row:?}");
        for r in Robot::BOTH {
            let m = &f.robots[r];
            assert_eq!(
                row.ours_deg[r.index()],
                [m.lower_deg[j], m.upper_deg[j]],
                "{row:?}"
            );
            assert_eq!(row.speed[0], m.speed_rad_s[j], "{row:?}");
        }
        // The facility's ranges, mapped into Yaskawa's convention, lie within the URDF's up to
        // its rounding to 1e-4 rad (the datasheet degrees are the same numbers).
        for r in 0..2 {
            let mapped = row.ours_deg[r].map(|d| row.sign * d.to_radians() + row.offset);
            let (lo, hi) = (mapped[0].min(mapped[1]), mapped[0].max(mapped[1]));
            assert!(
                lo >= joint.limit.lower - 1e-4 && hi <= joint.limit.upper + 1e-4,
                "{row:?}"
            );
        }
    }
    // The speeds: every facility speed is within the URDF's velocity except B's 8.20 rad/s
    // against 8.1992 (the README says so).
    let over: Vec<&str> = rows
        .iter()
        .filter(|r| r.speed[0] > r.speed[1])
        .map(|r| r.axis.as_str())
        .collect();
    assert_eq!(over, ["B"]);
}

#[test]
fn yaskawa_urdf_at_the_mapped_angles_puts_tool0_on_the_flange() {
    let rows = readme_table();
    assert_eq!(rows.len(), 6);
    let robot = urdf_rs::read_from_string(&yaskawa_urdf()).unwrap();
    let c = k::Chain::<f64>::from(&robot);
    let gp12 = gp12_kin::Gp12::datasheet();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    let n = 2000;
    for i in 0..n {
        // The first vector is the zero pose; the rest span the datasheet ranges.
        let q: [f64; 6] = std::array::from_fn(|j| {
            if i == 0 {
                0.0
            } else {
                rng.gen_range(gp12.limits.lower[j]..=gp12.limits.upper[j])
            }
        });
        for (j, row) in rows.iter().enumerate() {
            // Unchecked: the URDF rounds the limits to 1e-4 rad, a hair inside the datasheet's.
            c.find(&row.yaskawa_joint)
                .unwrap()
                .set_joint_position_unchecked(row.sign * q[j] + row.offset);
        }
        c.update_transforms();
        let at = |link: &str| ours(&c.find_link(link).unwrap().world_transform().unwrap());
        let base = at("base_link");
        assert_eq!(base, Isometry3::identity());
        let tool0 = base.inverse() * at("tool0");
        let flange = gp12_kin::fk(&gp12, &q).unwrap().t_g_ee;
        pos = pos.max((tool0.translation.vector - flange.translation.vector).norm());
        rot = rot.max(tool0.rotation.angle_to(&flange.rotation));
        if i == 0 {
            // The zero pose of both: flange at (0.895, 0, 1.264) m, its z along base x.
            let p = tool0.translation.vector;
            assert!((p - Vector3::new(0.895, 0.0, 1.264)).norm() < 1e-12, "{p}");
            assert!((tool0.rotation * Vector3::z() - Vector3::x()).norm() < 1e-6);
        }
    }
    // tool0's rpy is written (3.1415926, -1.570796): 5e-8 and 3e-7 rad off π and -π/2.
    assert!(pos < 1e-12, "tool0 vs flange position {pos:e} m");
    assert!(rot < 1e-6, "tool0 vs flange orientation {rot:e} rad");
    assert!(rot > 1e-8, "the URDF's rounded rpy shows ({rot:e} rad)");
    // Yaskawa's `base` (the controller's robot frame) is 0.450 m above base_link.
    let b = at_base(&c);
    assert_eq!(b, Vector3::new(0.0, 0.0, 0.45));
}

fn at_base(c: &k::Chain<f64>) -> Vector3<f64> {
    ours(&c.find_link("base").unwrap().world_transform().unwrap())
        .translation
        .vector
}

#[test]
fn a_flipped_sign_would_be_caught() {
    // The check above can fail: with R's sign flipped, tool0 leaves the flange pose.
    let robot = urdf_rs::read_from_string(&yaskawa_urdf()).unwrap();
    let c = k::Chain::<f64>::from(&robot);
    let gp12 = gp12_kin::Gp12::datasheet();
    let q = [0.3, 0.2, -0.1, 0.5, 0.7, -0.4];
    let rows = readme_table();
    for (j, row) in rows.iter().enumerate() {
        let sign = if j == 3 { -row.sign } else { row.sign };
        c.find(&row.yaskawa_joint)
            .unwrap()
            .set_joint_position_unchecked(sign * q[j] + row.offset);
    }
    c.update_transforms();
    let tool0 = ours(&c.find_link("tool0").unwrap().world_transform().unwrap());
    let flange = gp12_kin::fk(&gp12, &q).unwrap().t_g_ee;
    assert!(tool0.rotation.angle_to(&flange.rotation) > 0.1);
}
