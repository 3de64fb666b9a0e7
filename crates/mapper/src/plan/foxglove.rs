//! Foxglove's `foxglove.FrameTransforms` and `foxglove.SceneUpdate`, JSON encoded, with the
//! official JSON Schemas of `@foxglove/schemas` (vendored in `foxglove_schemas/`, MIT).

use std::borrow::Cow;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
#[cfg(test)]
use serde_json::{json, Value};

/// Schema name of the transforms.
pub(super) const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Schema name of the scene updates.
pub(super) const SCENE_UPDATE: &str = "foxglove.SceneUpdate";

/// JSON Schema of `foxglove.FrameTransforms`: the official text of `@foxglove/schemas` 2.1.0,
/// vendored unmodified (MIT; `foxglove_schemas/README.md` says where from).
pub(super) const FRAME_TRANSFORMS_SCHEMA: &str =
    include_str!("foxglove_schemas/FrameTransforms.json");

/// JSON Schema of `foxglove.SceneUpdate`: the official text of `@foxglove/schemas` 2.1.0,
/// vendored unmodified.
pub(super) const SCENE_UPDATE_SCHEMA: &str = include_str!("foxglove_schemas/SceneUpdate.json");

// The messages themselves are typed structs mirroring the schemas above field for field, so
// serde writes them straight into the payload buffer (no `Value` tree per message).

/// `{sec, nsec}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Time {
    pub(super) sec: u64,
    pub(super) nsec: u64,
}

impl Time {
    /// Split integer nanoseconds.
    pub(super) fn from_nanos(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

/// `foxglove.Vector3`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Vec3 {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) z: f64,
}

impl From<&Vector3<f64>> for Vec3 {
    fn from(v: &Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<&[f64; 3]> for Vec3 {
    fn from(v: &[f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// `foxglove.Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Quat {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) z: f64,
    pub(super) w: f64,
}

impl From<&UnitQuaternion<f64>> for Quat {
    fn from(q: &UnitQuaternion<f64>) -> Self {
        Self {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Pose {
    pub(super) position: Vec3,
    pub(super) orientation: Quat,
}

impl From<&Isometry3<f64>> for Pose {
    fn from(t: &Isometry3<f64>) -> Self {
        Self {
            position: (&t.translation.vector).into(),
            orientation: (&t.rotation).into(),
        }
    }
}

/// `foxglove.Color`, 0..1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Color {
    pub(super) r: f32,
    pub(super) g: f32,
    pub(super) b: f32,
    pub(super) a: f32,
}

impl From<[f32; 4]> for Color {
    fn from(c: [f32; 4]) -> Self {
        Self {
            r: c[0],
            g: c[1],
            b: c[2],
            a: c[3],
        }
    }
}

/// One `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct FrameTransform<'a> {
    pub(super) timestamp: Time,
    #[serde(borrow)]
    pub(super) parent_frame_id: Cow<'a, str>,
    #[serde(borrow)]
    pub(super) child_frame_id: Cow<'a, str>,
    pub(super) translation: Vec3,
    pub(super) rotation: Quat,
}

impl<'a> FrameTransform<'a> {
    /// `T_parent/child` at `ns`.
    pub(super) fn new(ns: u64, parent: &'a str, child: &'a str, t: &Isometry3<f64>) -> Self {
        Self {
            timestamp: Time::from_nanos(ns),
            parent_frame_id: Cow::Borrowed(parent),
            child_frame_id: Cow::Borrowed(child),
            translation: (&t.translation.vector).into(),
            rotation: (&t.rotation).into(),
        }
    }
}

/// `foxglove.FrameTransforms`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct FrameTransforms<'a> {
    #[serde(borrow)]
    pub(super) transforms: Vec<FrameTransform<'a>>,
}

/// `foxglove.CubePrimitive` and `foxglove.SpherePrimitive` (full sizes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Sized {
    pub(super) pose: Pose,
    pub(super) size: Vec3,
    pub(super) color: Color,
}

/// `foxglove.CylinderPrimitive` (along the local z, centred on the pose).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Cylinder {
    pub(super) pose: Pose,
    pub(super) size: Vec3,
    pub(super) bottom_scale: f64,
    pub(super) top_scale: f64,
    pub(super) color: Color,
}

/// An always-empty JSON array (the fields the plan never fills).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(super) struct Empty([(); 0]);

/// `foxglove.LinePrimitive` (one colour, no indices).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Line {
    /// 0 LINE_STRIP, 2 LINE_LIST.
    #[serde(rename = "type")]
    pub(super) kind: u8,
    pub(super) pose: Pose,
    pub(super) thickness: f64,
    pub(super) scale_invariant: bool,
    pub(super) points: Vec<Vec3>,
    pub(super) color: Color,
    pub(super) colors: Empty,
    pub(super) indices: Empty,
}

/// `foxglove.SceneEntity` with the primitive kinds the plan draws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct SceneEntity {
    pub(super) timestamp: Time,
    pub(super) frame_id: String,
    pub(super) id: String,
    pub(super) lifetime: Time,
    pub(super) frame_locked: bool,
    pub(super) metadata: Empty,
    pub(super) arrows: Empty,
    pub(super) cubes: Vec<Sized>,
    pub(super) spheres: Vec<Sized>,
    pub(super) cylinders: Vec<Cylinder>,
    pub(super) lines: Vec<Line>,
    pub(super) triangles: Empty,
    pub(super) texts: Empty,
    pub(super) models: Empty,
}

impl SceneEntity {
    /// An entity with no primitives yet, kept until replaced (lifetime 0).
    pub(super) fn new(ns: u64, frame_id: &str, id: &str, frame_locked: bool) -> Self {
        Self {
            timestamp: Time::from_nanos(ns),
            frame_id: frame_id.into(),
            id: id.into(),
            lifetime: Time { sec: 0, nsec: 0 },
            frame_locked,
            metadata: Empty::default(),
            arrows: Empty::default(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Empty::default(),
            texts: Empty::default(),
            models: Empty::default(),
        }
    }
}

/// `foxglove.SceneUpdate` (no deletions: entities are replaced by id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct SceneUpdate {
    pub(super) deletions: Empty,
    pub(super) entities: Vec<SceneEntity>,
}

/// The rotation taking the local z axis onto `d` (identity for a zero vector, a half turn
/// about x for `d` along −z).
pub(super) fn z_onto(d: &Vector3<f64>) -> UnitQuaternion<f64> {
    if d.norm() > 1e-12 {
        UnitQuaternion::rotation_between(&Vector3::z(), d).unwrap_or_else(|| {
            // d antiparallel to z.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        })
    } else {
        UnitQuaternion::identity()
    }
}

/// The frame of a link capsule from joint point `a` to `b`: origin at `a`, z towards `b`; and
/// the capsule length |b − a|.
pub(super) fn link_pose(a: &Point3<f64>, b: &Point3<f64>) -> (Isometry3<f64>, f64) {
    let d = b - a;
    (Isometry3::from_parts(a.coords.into(), z_onto(&d)), d.norm())
}

/// A cylinder from `a` to `b` (Foxglove cylinders run along their local z).
pub(super) fn cylinder_between(
    a: &Point3<f64>,
    b: &Point3<f64>,
    diameter: f64,
    c: [f32; 4],
) -> Cylinder {
    let d = b - a;
    let mid = a + d * 0.5;
    let t = Isometry3::from_parts(mid.coords.into(), z_onto(&d));
    Cylinder {
        pose: (&t).into(),
        size: Vec3 {
            x: diameter,
            y: diameter,
            z: d.norm(),
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: c.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_valid_json_with_the_foxglove_title() {
        let a: Value = serde_json::from_str(FRAME_TRANSFORMS_SCHEMA).unwrap();
        assert_eq!(a["title"], FRAME_TRANSFORMS);
        let b: Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
        assert_eq!(b["title"], SCENE_UPDATE);
    }

    #[test]
    fn cylinder_axis_points_from_a_to_b() {
        let a = Point3::new(1.0, 0.0, 0.0);
        let b = Point3::new(1.0, 2.0, 0.0);
        let c = cylinder_between(&a, &b, 0.1, [1.0; 4]);
        assert_eq!(c.size.z, 2.0);
        let o = c.pose.orientation;
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
        let axis = q * Vector3::z();
        assert!((axis - Vector3::y()).norm() < 1e-12);
        assert_eq!(c.pose.position.y, 1.0);
        let down = cylinder_between(&b, &Point3::new(1.0, 2.0, -1.0), 0.1, [1.0; 4]);
        assert!(down.pose.orientation.w.abs() < 1e-12);
        let down_axis = z_onto(&-Vector3::z()) * Vector3::z();
        assert!((down_axis + Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn link_frame_puts_b_on_its_z_axis() {
        let a = Point3::new(0.3, -0.2, 1.0);
        let b = Point3::new(-0.1, 0.4, 0.7);
        let (t, len) = link_pose(&a, &b);
        assert!((len - (b - a).norm()).abs() < 1e-15);
        assert!((t * Point3::origin() - a).norm() < 1e-15);
        assert!((t * Point3::new(0.0, 0.0, len) - b).norm() < 1e-12);
        let (t0, l0) = link_pose(&a, &a);
        assert_eq!((t0.rotation, l0), (UnitQuaternion::identity(), 0.0));
    }

    #[test]
    fn entities_serialise_like_the_schema() {
        let mut e = SceneEntity::new(1_500_000_001, "world", "x", true);
        e.cylinders.push(cylinder_between(
            &Point3::origin(),
            &Point3::new(0.0, 0.0, 2.0),
            0.5,
            [0.5, 0.25, 1.0, 1.0],
        ));
        let v: Value = serde_json::to_value(&e).unwrap();
        assert_eq!(v["timestamp"], json!({"sec": 1, "nsec": 500_000_001}));
        assert_eq!(v["lifetime"], json!({"sec": 0, "nsec": 0}));
        for empty in [
            "metadata",
            "arrows",
            "cubes",
            "lines",
            "texts",
            "triangles",
            "models",
        ] {
            assert_eq!(v[empty], json!([]), "{empty}");
        }
        assert_eq!(v["frame_locked"], true);
        let c = &v["cylinders"][0];
        assert_eq!(c["size"], json!({"x": 0.5, "y": 0.5, "z": 2.0}));
        assert_eq!(c["pose"]["position"], json!({"x": 0.0, "y": 0.0, "z": 1.0}));
        assert_eq!(c["color"], json!({"r": 0.5, "g": 0.25, "b": 1.0, "a": 1.0}));
        let back: SceneEntity = serde_json::from_value(v).unwrap();
        assert_eq!(back, e);
        // Every property the schema names for an entity is written, and nothing else.
        let schema: Value = serde_json::from_str(SCENE_UPDATE_SCHEMA).unwrap();
        let props = schema["properties"]["entities"]["items"]["properties"]
            .as_object()
            .unwrap();
        let written = serde_json::to_value(&e).unwrap();
        let mut a: Vec<_> = props.keys().collect();
        let mut b: Vec<_> = written.as_object().unwrap().keys().collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }
}
