//! Home pose (q = 0), the model constructors and the `MAX_SOLUTIONS` bound.

mod common;

use common::*;
use gp12_kin::nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion};
use gp12_kin::*;

/// Joint points at q = 0 from Table 2.1 by hand (B = G, no tool).
const HOME_POINTS: [[f64; 3]; 7] = [
    [0.0, 0.0, 0.150],
    [0.155, 0.0, 0.450],
    [0.155, 0.0, 1.064],
    [0.295, 0.0, 1.264],
    [0.795, 0.0, 1.264],
    [0.895, 0.0, 1.264],
    [0.895, 0.0, 1.264],
];

#[test]
fn home_points_and_flange() {
    for robot in [Gp12::datasheet(), Gp12::raffaello_1(), Gp12::raffaello_2()] {
        let f = fk(&robot, &[0.0; 6]).unwrap();
        for (p, e) in f.points.iter().zip(HOME_POINTS) {
            assert!((p - Point3::from(e)).norm() < 1e-15, "{p} vs {e:?}");
        }
        // At home every J1..J5 frame is aligned with B, so R_B/J6 = R_J5/J6: z_flange = +x_B.
        let r = f.t_g_ee.rotation.to_rotation_matrix().into_inner();
        assert!(rot_err(&r, &Gp12::r_j5_j6()) < 1e-15);
        assert!((r.column(2) - gp12_kin::nalgebra::Vector3::x()).norm() < 1e-15);
    }
}

#[test]
fn home_is_wrist_singular_and_ik_returns_home() {
    let robot = Gp12::datasheet();
    let t = fk(&robot, &[0.0; 6]).unwrap().t_g_ee;
    let ik0 = ik(
        &robot,
        &t,
        &IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: None,
        },
    )
    .unwrap();
    assert_eq!(ik0.singular, Some(Singularity::Wrist));
    // Without a previous value θ4 = 0 and θ6 = θ4 + θ6 = 0 (T−: 0 is in (−2π, 0]).
    assert!(joint_dist(&ik0.q, &[0.0; 6]) < 1e-12, "{:?}", ik0.q);
    // Maximum reach is |l3| + |l4 + l5| = 0.614 + 0.670522; the home margin is therefore the
    // J2–WC distance minus that.
    let d = ((0.795f64 - 0.155).powi(2) + (1.264f64 - 0.45).powi(2)).sqrt();
    let dmax = 0.614 + (0.64f64.powi(2) + 0.2f64.powi(2)).sqrt();
    assert!((ik0.reach_margin - (d - dmax)).abs() < 1e-12);
    // With a previous θ4 the split θ4 + θ6 = 0 keeps θ4.
    let prev = [0.0, 0.0, 0.0, 0.7, 0.0, -0.2];
    let ik1 = ik(
        &robot,
        &t,
        &IkRequest::Continuous {
            branch: Branch::BPlusTMinus,
            previous: Some(prev),
        },
    )
    .unwrap();
    assert!((ik1.q[3] - 0.7).abs() < 1e-15);
    assert!((ik1.q[5] + 0.7).abs() < 1e-12, "{:?}", ik1.q);
}

#[test]
fn forearm_offset_and_stretched_elbow() {
    let l = Gp12::datasheet().links;
    let f = [l[3][0] + l[4][0], l[3][2] + l[4][2]];
    let len = f[0].hypot(f[1]);
    assert!((len - 0.670522).abs() < 1e-6);
    let ang = f[1].atan2(f[0]).to_degrees();
    assert!((ang - 17.354).abs() < 1e-3);
    // Stretched: the forearm continues the upper arm, θ3 = 90° − 17.354°.
    let q3 = (90.0 - ang).to_radians();
    let p = fk(&Gp12::datasheet(), &[0.0, 0.0, q3, 0.0, 0.3, 0.0])
        .unwrap()
        .points;
    let reach = (p[4] - p[1]).norm();
    assert!((reach - (0.614 + len)).abs() < 1e-12);
}

#[test]
fn constructors_follow_the_tables() {
    let d = f64::to_radians;
    let ds = Gp12::datasheet();
    assert_eq!(ds.links, LINKS);
    assert_eq!(
        ds.limits.upper,
        [d(170.0), d(155.0), d(150.0), d(200.0), d(150.0), d(455.0)]
    );
    assert_eq!(
        ds.limits.lower,
        [
            d(-170.0),
            d(-90.0),
            d(-85.0),
            d(-200.0),
            d(-150.0),
            d(-455.0)
        ]
    );
    assert!((ds.limits.speed[0] - 4.53).abs() < 0.01 && (ds.limits.speed[5] - 12.2).abs() < 0.02);
    assert_eq!(Gp12::raffaello_1().limits.upper[4], d(140.0));
    assert_eq!(Gp12::raffaello_1().limits.lower[4], d(-140.0));
    assert_eq!(Gp12::raffaello_2().limits.upper[4], d(90.0));
    assert_eq!(Gp12::raffaello_2().limits.lower[4], d(-90.0));
    assert_eq!(Gp12::joint_names(), ["S", "L", "U", "R", "B", "T"]);
    assert_eq!(ds.t_g_b, Isometry3::identity());
    let base = Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::identity());
    assert_eq!(ds.with_base(base).t_g_b, base);
    assert_eq!(ds.with_tool(base).t_j6_ee, base);
    assert_eq!(Gp12::r_j5_j6() * Gp12::r_j5_j6(), Matrix3::identity());
}

/// Largest number of 2π representatives an angle can have in `[lo, hi]`.
fn max_turns(lo: f64, hi: f64) -> usize {
    ((hi - lo) / std::f64::consts::TAU).floor() as usize + 1
}

#[test]
fn max_solutions_bound_holds_for_every_model() {
    // 2 shoulder (front/back) × 2 elbow × 2 wrist (B±) branches, each repeated by the 2π
    // turns every joint admits within its limits: R (400°) has ≤ 2, T (910°) ≤ 3, the others 1.
    for robot in [Gp12::datasheet(), Gp12::raffaello_1(), Gp12::raffaello_2()] {
        let turns: usize = (0..6)
            .map(|i| max_turns(robot.limits.lower[i], robot.limits.upper[i]))
            .product();
        assert_eq!(turns, 6);
        assert!(8 * turns <= MAX_SOLUTIONS, "{}", 8 * turns);
    }
    // And the bound is met in practice: the largest set over many random poses stays below it.
    let robot = Gp12::datasheet();
    let mut rng = rng(7);
    let mut most = 0;
    for _ in 0..20_000 {
        let q = random_joints(&robot, &mut rng);
        let t = fk(&robot, &q).unwrap().t_g_ee;
        most = most.max(ik_all(&robot, &t).unwrap().len());
    }
    assert!((30..=48).contains(&most), "{most}");
}
