//! The cell's URDF, loaded by independent crates (`urdf-rs` parses it, `k` builds the
//! kinematic tree and does its own forward kinematics): every link, the flange and the EE of
//! both robots where gp12-kin puts them for random joint vectors, the joint limits and speeds
//! of the facility, and collision geometry equal to the capsules the collision model checks.

#![allow(clippy::needless_range_loop)] // r and j index several per-robot arrays at once
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use raffaello_mapper::constraints::collision::Capsule;
use raffaello_mapper::constraints::{CollisionModel, Constraints};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::{plan, urdf};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// k's isometry (its own nalgebra version) as ours.
pub(crate) fn ours(t: &k::Isometry3<f64>) -> Isometry3<f64> {
    let p = t.translation.vector;
    let q = t.rotation.quaternion();
    Isometry3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.i, q.j, q.k)),
    )
}

fn chain(text: &str) -> k::Chain<f64> {
    let robot = urdf_rs::read_from_string(text).unwrap();
    k::Chain::from(&robot)
}

#[test]
fn urdf_forward_kinematics_matches_gp12_kin() {
    let f = Facility::raffaello();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut max_err = 0.0f64;
    let mut n = 0;
    for h in [Hemisphere::North, Hemisphere::South] {
        let text = urdf::cell_urdf(&f, h);
        let c = chain(&text);
        let robots = f.kinematics(h);
        for _ in 0..300 {
            let mut qs = [[0.0; 6]; 2];
            for robot in Robot::BOTH {
                let r = robot.index();
                let lim = &robots[r].limits;
                for (j, name) in plan::joint_names(robot).iter().enumerate() {
                    let q = rng.gen_range(lim.lower[j]..=lim.upper[j]);
                    qs[r][j] = q;
                    c.find(name)
                        .unwrap_or_else(|| panic!("joint {name}"))
                        .set_joint_position(q)
                        .unwrap();
                }
            }
            c.update_transforms();
            let at = |link: &str| ours(&c.find_link(link).unwrap().world_transform().unwrap());
            for robot in Robot::BOTH {
                let r = robot.index();
                let fk = gp12_kin::fk(&robots[r], &qs[r]).unwrap();
                let base = at(&urdf::base_link(robot));
                max_err = max_err
                    .max((base.translation.vector - robots[r].t_g_b.translation.vector).norm());
                max_err = max_err.max(base.rotation.angle_to(&robots[r].t_g_b.rotation));
                for (j, link) in urdf::link_names(robot).iter().enumerate() {
                    let p = at(link).translation.vector;
                    max_err = max_err.max((p - fk.points[j].coords).norm());
                }
                let flange = at(&urdf::flange_link(robot));
                max_err = max_err.max((flange.translation.vector - fk.points[5].coords).norm());
                let ee = at(&urdf::tool_link(robot));
                max_err =
                    max_err.max((ee.translation.vector - fk.t_g_ee.translation.vector).norm());
                max_err = max_err.max((ee * Point3::origin() - fk.points[6]).norm());
                // Orientation as a lever: 1 m along each EE axis.
                for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    max_err = max_err.max((ee.rotation * axis - fk.t_g_ee.rotation * axis).norm());
                }
                n += 1;
            }
        }
    }
    assert_eq!(n, 2 * 300 * 2);
    assert!(
        max_err < 1e-9,
        "largest URDF/gp12-kin difference {max_err:e}"
    );
}

#[test]
fn urdf_joints_have_the_facility_limits_speeds_and_plan_names() {
    let f = Facility::raffaello();
    let robot = urdf_rs::read_from_string(&urdf::cell_urdf(&f, Hemisphere::North)).unwrap();
    for r in Robot::BOTH {
        let lim = f.robots[r].limits();
        for (j, name) in plan::joint_names(r).iter().enumerate() {
            let joint = robot.joints.iter().find(|x| &x.name == name).unwrap();
            assert_eq!(joint.joint_type, urdf_rs::JointType::Revolute);
            assert_eq!(joint.limit.lower, lim.lower[j], "{name}");
            assert_eq!(joint.limit.upper, lim.upper[j], "{name}");
            assert_eq!(joint.limit.velocity, lim.speed[j], "{name}");
            assert_eq!(joint.child.link, urdf::link_names(r)[j]);
        }
    }
    // Two robots × (base + 6 links + flange + tool), world and the lamp.
    assert_eq!(robot.links.len(), 2 * 9 + 2);
    assert_eq!(robot.joints.len(), 2 * 9 + 1);
}

/// The capsules of one link's collision elements in {G}: cylinders with a ball at each end,
/// lone balls; (a, b, radius).
fn collision_capsules(c: &k::Chain<f64>, link: &str) -> Vec<Capsule> {
    let node = c.find_link(link).unwrap();
    let t = ours(&node.world_transform().unwrap());
    let l = node.link();
    let l = l.as_ref().unwrap();
    let mut cylinders = Vec::new();
    let mut balls = Vec::new();
    for col in &l.collisions {
        let o = t * ours(col.origin());
        match &col.geometry {
            k::link::Geometry::Cylinder { radius, length } => {
                let axis = o.rotation * Vector3::z() * (length / 2.0);
                let m = o * Point3::origin();
                cylinders.push(Capsule::new(m - axis, m + axis, *radius));
            }
            k::link::Geometry::Sphere { radius } => balls.push((o * Point3::origin(), *radius)),
            other => panic!("{link}: unexpected collision geometry {other:?}"),
        }
    }
    let mut out = Vec::new();
    for cy in &cylinders {
        // Its end balls, of its radius, must be there.
        for end in [cy.a, cy.b] {
            let k = balls
                .iter()
                .position(|(p, r)| (p - end).norm() < 1e-9 && (r - cy.radius).abs() < 1e-12)
                .unwrap_or_else(|| panic!("{link}: capsule end ball missing"));
            balls.remove(k);
        }
        out.push(*cy);
    }
    out.extend(balls.into_iter().map(|(p, r)| Capsule::ball(p, r)));
    out
}

fn same(a: &Capsule, b: &Capsule) -> bool {
    let ends = ((a.a - b.a).norm() < 1e-9 && (a.b - b.b).norm() < 1e-9)
        || ((a.a - b.b).norm() < 1e-9 && (a.b - b.a).norm() < 1e-9);
    ends && (a.radius - b.radius).abs() < 1e-12
}

#[test]
fn urdf_collision_geometry_is_the_capsule_model() {
    let f = Facility::raffaello();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for h in [Hemisphere::North, Hemisphere::South] {
        let c = chain(&urdf::cell_urdf(&f, h));
        let model = Constraints::new(&f, h, CollisionModel::Capsules).unwrap();
        let robots = f.kinematics(h);
        for _ in 0..20 {
            for robot in Robot::BOTH {
                let r = robot.index();
                let lim = &robots[r].limits;
                let q: [f64; 6] =
                    std::array::from_fn(|j| rng.gen_range(lim.lower[j]..=lim.upper[j]));
                for (j, name) in plan::joint_names(robot).iter().enumerate() {
                    c.find(name).unwrap().set_joint_position(q[j]).unwrap();
                }
                c.update_transforms();
                let fk = gp12_kin::fk(&robots[r], &q).unwrap();
                let want = model.capsules(robot, &fk.points);
                let mut links = vec![urdf::base_link(robot)];
                links.extend(urdf::link_names(robot));
                links.push(urdf::tool_link(robot));
                // Base column, six links, payload ball: one capsule per link, in order.
                for (i, link) in links.iter().enumerate() {
                    let got = collision_capsules(&c, link);
                    assert_eq!(got.len(), 1, "{link}");
                    assert!(
                        same(&got[0], &want[i]),
                        "{link}: {:?} vs {:?}",
                        got[0],
                        want[i]
                    );
                }
                assert!(collision_capsules(&c, &urdf::flange_link(robot)).is_empty());
            }
        }
        let lamp = collision_capsules(&c, urdf::LAMP_LINK);
        let want = model.lamp_capsules();
        assert_eq!(lamp.len(), 2);
        for w in &want {
            assert!(lamp.iter().any(|g| same(g, w)), "lamp capsule {w:?}");
        }
    }
}
