//! Foxglove's `foxglove.FrameTransforms` and `foxglove.SceneUpdate`, JSON encoded, with JSON
//! Schemas (written here from the field lists of the Foxglove message reference) that cover
//! the fields the plan uses.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use serde_json::{json, Value};

/// Schema name of the transforms.
pub(super) const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Schema name of the scene updates.
pub(super) const SCENE_UPDATE: &str = "foxglove.SceneUpdate";

fn time_schema() -> Value {
    json!({"type":"object","title":"time","properties":{
        "sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}})
}
fn vec3_schema() -> Value {
    json!({"type":"object","title":"foxglove.Vector3","properties":{
        "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}})
}
fn quat_schema() -> Value {
    json!({"type":"object","title":"foxglove.Quaternion","properties":{
        "x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}})
}
fn pose_schema() -> Value {
    json!({"type":"object","title":"foxglove.Pose","properties":{
        "position":vec3_schema(),"orientation":quat_schema()}})
}
fn color_schema() -> Value {
    json!({"type":"object","title":"foxglove.Color","properties":{
        "r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}})
}

/// JSON Schema of `foxglove.FrameTransforms`.
pub(super) fn frame_transforms_schema() -> String {
    let transform = json!({"type":"object","title":"foxglove.FrameTransform","properties":{
        "timestamp":time_schema(),
        "parent_frame_id":{"type":"string"},
        "child_frame_id":{"type":"string"},
        "translation":vec3_schema(),
        "rotation":quat_schema()}});
    json!({"$schema":"https://json-schema.org/draft/2020-12/schema","title":FRAME_TRANSFORMS,
        "description":"A set of rigid transforms between named frames",
        "type":"object","properties":{"transforms":{"type":"array","items":transform}}})
    .to_string()
}

/// JSON Schema of `foxglove.SceneUpdate` (cubes, spheres, cylinders, lines, texts).
pub(super) fn scene_update_schema() -> String {
    let sized = |title: &str| {
        json!({"type":"object","title":title,"properties":{
            "pose":pose_schema(),"size":vec3_schema(),"color":color_schema()}})
    };
    let cylinder = json!({"type":"object","title":"foxglove.CylinderPrimitive","properties":{
        "pose":pose_schema(),"size":vec3_schema(),"bottom_scale":{"type":"number"},
        "top_scale":{"type":"number"},"color":color_schema()}});
    let line = json!({"type":"object","title":"foxglove.LinePrimitive","properties":{
        "type":{"type":"integer","description":"0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
        "pose":pose_schema(),"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},
        "points":{"type":"array","items":vec3_schema()},"color":color_schema(),
        "colors":{"type":"array","items":color_schema()},
        "indices":{"type":"array","items":{"type":"integer"}}}});
    let text = json!({"type":"object","title":"foxglove.TextPrimitive","properties":{
        "pose":pose_schema(),"billboard":{"type":"boolean"},"font_size":{"type":"number"},
        "scale_invariant":{"type":"boolean"},"color":color_schema(),"text":{"type":"string"}}});
    let kv = json!({"type":"object","title":"foxglove.KeyValuePair","properties":{
        "key":{"type":"string"},"value":{"type":"string"}}});
    let entity = json!({"type":"object","title":"foxglove.SceneEntity","properties":{
        "timestamp":time_schema(),"frame_id":{"type":"string"},"id":{"type":"string"},
        "lifetime":time_schema(),"frame_locked":{"type":"boolean"},
        "metadata":{"type":"array","items":kv},
        "arrows":{"type":"array","items":{"type":"object"}},
        "cubes":{"type":"array","items":sized("foxglove.CubePrimitive")},
        "spheres":{"type":"array","items":sized("foxglove.SpherePrimitive")},
        "cylinders":{"type":"array","items":cylinder},
        "lines":{"type":"array","items":line},
        "triangles":{"type":"array","items":{"type":"object"}},
        "texts":{"type":"array","items":text},
        "models":{"type":"array","items":{"type":"object"}}}});
    let deletion = json!({"type":"object","title":"foxglove.SceneEntityDeletion","properties":{
        "timestamp":time_schema(),"type":{"type":"integer","description":"0 MATCHING_ID, 1 ALL"},
        "id":{"type":"string"}}});
    json!({"$schema":"https://json-schema.org/draft/2020-12/schema","title":SCENE_UPDATE,
        "description":"Scene entities to add or replace, and deletions",
        "type":"object","properties":{
            "deletions":{"type":"array","items":deletion},
            "entities":{"type":"array","items":entity}}})
    .to_string()
}

/// `{sec, nsec}` of integer nanoseconds.
pub(super) fn time(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn v3(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

/// A Foxglove pose.
pub(super) fn pose(t: &Isometry3<f64>) -> Value {
    json!({"position": v3(&t.translation.vector), "orientation": quat(&t.rotation)})
}

/// A Foxglove colour.
pub(super) fn color(c: [f32; 4]) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

/// One `foxglove.FrameTransform`.
pub(super) fn transform(ns: u64, parent: &str, child: &str, t: &Isometry3<f64>) -> Value {
    json!({"timestamp": time(ns), "parent_frame_id": parent, "child_frame_id": child,
        "translation": v3(&t.translation.vector), "rotation": quat(&t.rotation)})
}

/// A cylinder from `a` to `b` (Foxglove cylinders run along their local z).
pub(super) fn cylinder_between(
    a: &Point3<f64>,
    b: &Point3<f64>,
    diameter: f64,
    c: [f32; 4],
) -> Value {
    let d = b - a;
    let len = d.norm();
    let rot = if len > 1e-12 {
        UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            // d antiparallel to z.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        })
    } else {
        UnitQuaternion::identity()
    };
    let mid = a + d * 0.5;
    let t = Isometry3::from_parts(mid.coords.into(), rot);
    json!({"pose": pose(&t), "size": {"x": diameter, "y": diameter, "z": len},
        "bottom_scale": 1.0, "top_scale": 1.0, "color": color(c)})
}

/// A `SceneEntity` with no primitives yet.
pub(super) fn entity(ns: u64, frame_id: &str, id: &str, frame_locked: bool) -> Value {
    json!({"timestamp": time(ns), "frame_id": frame_id, "id": id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": frame_locked, "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [],
        "triangles": [], "texts": [], "models": []})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_valid_json_with_the_foxglove_title() {
        let a: Value = serde_json::from_str(&frame_transforms_schema()).unwrap();
        assert_eq!(a["title"], FRAME_TRANSFORMS);
        let b: Value = serde_json::from_str(&scene_update_schema()).unwrap();
        assert_eq!(b["title"], SCENE_UPDATE);
    }

    #[test]
    fn cylinder_axis_points_from_a_to_b() {
        let a = Point3::new(1.0, 0.0, 0.0);
        let b = Point3::new(1.0, 2.0, 0.0);
        let c = cylinder_between(&a, &b, 0.1, [1.0; 4]);
        assert_eq!(c["size"]["z"], 2.0);
        let o = &c["pose"]["orientation"];
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            o["w"].as_f64().unwrap(),
            o["x"].as_f64().unwrap(),
            o["y"].as_f64().unwrap(),
            o["z"].as_f64().unwrap(),
        ));
        let axis = q * Vector3::z();
        assert!((axis - Vector3::y()).norm() < 1e-12);
        assert_eq!(c["pose"]["position"]["y"], 1.0);
        let down = cylinder_between(&b, &Point3::new(1.0, 2.0, -1.0), 0.1, [1.0; 4]);
        assert!(down["pose"]["orientation"]["w"].as_f64().unwrap().abs() < 1e-12);
    }
}
