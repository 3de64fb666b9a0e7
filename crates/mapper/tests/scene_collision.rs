//! The `/facility` scene draws what the collision model checks: every fixed capsule of the
//! model (lamp body, lamp stand, both base columns) is a cylinder of the same axis and
//! diameter with a ball of the same diameter at each end, each payload ball is a sphere on
//! the EE frame, and nothing fixed is drawn through a wall or the ceiling.

use nalgebra::{Isometry3, Point3, Vector3};
use raffaello_mapper::constraints::collision::Capsule;
use raffaello_mapper::constraints::{CollisionModel, Constraints};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::plan::{Scene, Shape, ShapeKind};

const TOL: f64 = 1e-12;

/// Does `shapes` hold the capsule `c`: a cylinder between its ends and a ball at each?
fn drawn(shapes: &[Shape], c: &Capsule) -> bool {
    let d = 2.0 * c.radius;
    let cylinder = shapes.iter().any(|s| match s.kind {
        ShapeKind::Cylinder { diameter, length } => {
            let axis = s.pose.rotation * Vector3::z() * (length / 2.0);
            let m = s.pose * Point3::origin();
            let (a, b) = (m - axis, m + axis);
            let ends = ((a - c.a).norm() < 1e-9 && (b - c.b).norm() < 1e-9)
                || ((a - c.b).norm() < 1e-9 && (b - c.a).norm() < 1e-9);
            ends && (diameter - d).abs() < TOL
        }
        _ => false,
    });
    let ball = |p: &Point3<f64>| {
        shapes.iter().any(|s| match s.kind {
            ShapeKind::Sphere { size } => {
                size.iter().all(|x| (x - d).abs() < TOL)
                    && (s.pose * Point3::origin() - p).norm() < 1e-9
            }
            _ => false,
        })
    };
    cylinder && ball(&c.a) && ball(&c.b)
}

fn facilities() -> Vec<Facility> {
    let mut f = vec![Facility::raffaello()];
    // A lamp moved and turned (another beam azimuth), so the stand's place matters.
    let mut g = Facility::raffaello();
    let l = g.lamp;
    g.lamp = l.with_pose(
        [
            l.position_m[0] + 0.3,
            l.position_m[1] - 0.2,
            l.position_m[2],
        ],
        l.azimuth_deg() + 25.0,
        l.elevation_deg(),
    );
    f.push(g);
    f
}

#[test]
fn scene_draws_every_fixed_capsule_and_payload_ball_of_the_collision_model() {
    for f in facilities() {
        for h in [Hemisphere::North, Hemisphere::South] {
            let scene = Scene::from_facility(&f, h);
            let model = Constraints::new(&f, h, CollisionModel::Capsules).unwrap();
            for c in model.lamp_capsules() {
                assert!(drawn(&scene.fixed, &c), "lamp capsule {c:?} not drawn");
            }
            for robot in Robot::BOTH {
                // Any configuration: the base column and the payload ball's radius do not
                // depend on it.
                let fk = gp12_kin::fk(&model.robots()[robot.index()], &[0.0; 6]).unwrap();
                let caps = model.capsules(robot, &fk.points);
                assert!(drawn(&scene.fixed, &caps[0]), "{robot:?} base column");
                // The payload ball rides on the EE frame: a sphere of its diameter at the origin.
                let ball = Capsule::ball(Point3::origin(), caps[7].radius);
                let on_ee = &scene.on_ee[robot.index()];
                let found = on_ee.iter().any(|s| {
                    matches!(s.kind, ShapeKind::Sphere { size }
                        if size.iter().all(|x| (x - 2.0 * ball.radius).abs() < TOL))
                        && s.pose == Isometry3::identity()
                });
                assert!(found, "{robot:?} payload ball");
            }
        }
    }
}

/// How far `shape` reaches along the unit vector `n` beyond the plane through the origin,
/// i.e. max n·x over the shape, m.
fn support(shape: &Shape, n: &Vector3<f64>) -> f64 {
    let t = &shape.pose;
    let c = (t * Point3::origin()).coords.dot(n);
    let local = t.rotation.inverse() * n;
    match &shape.kind {
        ShapeKind::Cube { size } => {
            c + 0.5 * (size[0] * local.x.abs() + size[1] * local.y.abs() + size[2] * local.z.abs())
        }
        ShapeKind::Sphere { size } => {
            let s = Vector3::new(size[0] * local.x, size[1] * local.y, size[2] * local.z);
            c + 0.5 * s.norm()
        }
        ShapeKind::Cylinder { diameter, length } => {
            let radial = (1.0 - local.z * local.z).max(0.0).sqrt();
            c + 0.5 * length * local.z.abs() + 0.5 * diameter * radial
        }
        ShapeKind::Line { points, .. } => points
            .iter()
            .map(|p| (t * Point3::from(*p)).coords.dot(n))
            .fold(f64::NEG_INFINITY, f64::max),
    }
}

#[test]
fn nothing_fixed_is_drawn_through_a_wall_or_the_ceiling() {
    for f in facilities() {
        for h in [Hemisphere::North, Hemisphere::South] {
            let scene = Scene::from_facility(&f, h);
            let r = &f.room;
            // Outward normals and the wall's offset along them (west_x > east_x,
            // south_y > north_y in {G}).
            let walls = [
                (Vector3::x(), r.west_x, "west"),
                (-Vector3::x(), -r.east_x, "east"),
                (Vector3::y(), r.south_y, "south"),
                (-Vector3::y(), -r.north_y, "north"),
                (Vector3::z(), r.ceiling_z, "ceiling"),
            ];
            for (i, s) in scene.fixed.iter().enumerate() {
                for (n, at, name) in &walls {
                    let out = support(s, n) - at;
                    assert!(
                        out <= 1e-9,
                        "shape {i} ({:?}) {out} m through the {name} wall",
                        s.kind
                    );
                }
            }
        }
    }
}
