//! ROS 2 and Foxglove conformance of the plan, checked with the properties third-party
//! readers rely on: the MCAP profile, channel and schema encodings, schema names and complete
//! `ros2msg` schema texts whose field lists are those of ROS 2 Humble/Jazzy (rosbags and
//! mcap-ros2-support build their decoders from these texts), the `/tf` tree against the
//! forward kinematics, `/robot_description`, the ROS-only bag and its `metadata.yaml`, and
//! the Foxglove payloads against the official `@foxglove/schemas` JSON Schemas.

#![allow(clippy::needless_range_loop)] // r indexes several per-robot arrays at once
use std::collections::{BTreeMap, BTreeSet};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use raffaello_mapper::facility::{Facility, Robot};
use raffaello_mapper::leg::Hemisphere;
use raffaello_mapper::plan::{self, EncodeOptions, StringMessage, TfMessage, ROS_TOPICS, TOPICS};
use raffaello_mapper::urdf;
use serde_json::Value;

use super::plan_roundtrip::{fk_input, input};

fn ros_only(inp: &plan::PlanInput) -> Vec<u8> {
    plan::encode_with(inp, &EncodeOptions { ros_only: true })
        .unwrap()
        .0
}

fn profile(bytes: &[u8]) -> String {
    for rec in mcap::read::LinearReader::new(bytes).unwrap() {
        if let mcap::records::Record::Header(h) = rec.unwrap() {
            return h.profile;
        }
    }
    panic!("no header record");
}

/// (topic, message encoding, schema name, schema encoding) of every channel, by topic.
fn channels(bytes: &[u8]) -> BTreeMap<String, (String, String, String)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                (
                    c.message_encoding.clone(),
                    s.name.clone(),
                    s.encoding.clone(),
                ),
            )
        })
        .collect()
}

#[test]
fn profile_is_ros2_and_ros_channels_are_cdr_with_ros2msg_schemas() {
    let (bytes, _) = plan::encode(&input()).unwrap();
    assert_eq!(profile(&bytes), "ros2");
    let ch = channels(&bytes);
    assert_eq!(ch.len(), TOPICS.len());
    let ros_name = |n: &str| {
        let parts: Vec<&str> = n.split('/').collect();
        parts.len() == 3
            && parts[1] == "msg"
            && parts[0]
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            && parts[2].starts_with(|c: char| c.is_ascii_uppercase())
    };
    for (topic, (enc, name, schema_enc)) in &ch {
        if ROS_TOPICS.contains(&topic.as_str()) {
            assert_eq!(
                (enc.as_str(), schema_enc.as_str()),
                ("cdr", "ros2msg"),
                "{topic}"
            );
            assert!(ros_name(name), "{topic}: {name}");
        } else {
            assert_eq!(
                (enc.as_str(), schema_enc.as_str()),
                ("json", "jsonschema"),
                "{topic}"
            );
        }
    }
    assert_eq!(ch["/tf"].1, "tf2_msgs/msg/TFMessage");
    assert_eq!(ch["/robot_description"].1, "std_msgs/msg/String");
    assert_eq!(ch["/foxglove/tf"].1, "foxglove.FrameTransforms");
}

#[test]
fn ros_only_plan_holds_only_cdr_channels_with_the_full_plans_messages() {
    let inp = input();
    let full = plan::encode(&inp).unwrap().0;
    let ros = ros_only(&inp);
    assert_eq!(profile(&ros), "ros2");
    let ch = channels(&ros);
    let topics: BTreeSet<&str> = ch.keys().map(String::as_str).collect();
    assert_eq!(topics, ROS_TOPICS.iter().copied().collect());
    for (topic, (enc, _, schema_enc)) in &ch {
        assert_eq!(
            (enc.as_str(), schema_enc.as_str()),
            ("cdr", "ros2msg"),
            "{topic}"
        );
    }
    // No schema record other than the channels' (rosbags maps every schema encoding).
    let summary = mcap::Summary::read(&ros).unwrap().unwrap();
    assert!(summary.schemas.values().all(|s| s.encoding == "ros2msg"));
    // The same messages as the full plan on those topics, byte for byte.
    let of = |b: &[u8]| {
        let mut m: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
        for x in mcap::MessageStream::new(b).unwrap() {
            let x = x.unwrap();
            m.entry(x.channel.topic.clone())
                .or_default()
                .push((x.log_time, x.data.to_vec()));
        }
        m
    };
    let (a, b) = (of(&full), of(&ros));
    // (A topic of another goal shape, e.g. the combined goals' in a per-robot plan, has a
    // channel and no messages in both.)
    for t in ROS_TOPICS {
        assert_eq!(a.get(t), b.get(t), "{t}");
    }
    assert!(b.len() >= 6 && b.keys().all(|t| ROS_TOPICS.contains(&t.as_str())));
    // The plan reader refuses it: it is an export, not a plan `verify` checks.
    assert!(plan::read(&ros).is_err());
}

/// `key: value` of the line under `path` (keys indented two spaces per level).
fn yaml_lines(y: &str) -> Vec<(usize, String, String)> {
    y.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let indent = l.len() - l.trim_start().len();
            let t = l.trim_start().trim_start_matches("- ");
            let (k, v) = t.split_once(':').unwrap_or((t, ""));
            (indent, k.trim().to_string(), v.trim().to_string())
        })
        .collect()
}

#[test]
fn rosbag_metadata_describes_the_ros_only_file() {
    let inp = input();
    let ros = ros_only(&inp);
    let y = plan::rosbag_metadata_yaml(&ros).unwrap();
    let lines = yaml_lines(&y);
    let get = |key: &str| -> Vec<String> {
        lines
            .iter()
            .filter(|(_, k, _)| k == key)
            .map(|(_, _, v)| v.trim_matches('"').to_string())
            .collect()
    };
    assert_eq!(
        lines[0],
        (0, "rosbag2_bagfile_information".into(), "".into())
    );
    assert_eq!(get("version"), ["5"]);
    assert_eq!(get("storage_identifier"), ["mcap"]);
    assert_eq!(get("relative_file_paths"), [""]);
    assert_eq!(get("path"), [plan::ROSBAG_FILE]);
    assert!(y.contains(&format!(
        "relative_file_paths:\n    - {}\n",
        plan::ROSBAG_FILE
    )));
    // Counts and times from an independent pass over the messages.
    let mut count: BTreeMap<String, u64> = BTreeMap::new();
    let (mut first, mut last) = (u64::MAX, 0);
    for m in mcap::MessageStream::new(&ros).unwrap() {
        let m = m.unwrap();
        *count.entry(m.channel.topic.clone()).or_default() += 1;
        first = first.min(m.log_time);
        last = last.max(m.log_time);
    }
    let total: u64 = count.values().sum();
    assert_eq!(get("message_count").first().unwrap(), &total.to_string());
    assert_eq!(
        get("nanoseconds"),
        [(last - first).to_string(), (last - first).to_string()]
    );
    assert_eq!(
        get("nanoseconds_since_epoch"),
        [first.to_string(), first.to_string()]
    );
    let names = get("name");
    let types = get("type");
    let formats = get("serialization_format");
    assert_eq!(names.len(), ROS_TOPICS.len());
    let ch = channels(&ros);
    // Each topic's message_count line follows its topic_metadata block.
    let per_topic: Vec<String> = get("message_count")[1..=names.len()].to_vec();
    for (i, n) in names.iter().enumerate() {
        assert_eq!(types[i], ch[n].1, "{n}");
        assert_eq!(formats[i], "cdr");
        let messages = count.get(n).copied().unwrap_or(0);
        assert_eq!(per_topic[i], messages.to_string(), "{n}");
    }
    // QoS: /robot_description latched (transient local = 1), the others volatile (2).
    for (i, n) in names.iter().enumerate() {
        let q = lines
            .iter()
            .filter(|(_, k, _)| k == "offered_qos_profiles")
            .nth(i)
            .unwrap()
            .2
            .clone();
        let q: String = serde_json::from_str(&q).unwrap();
        let want = if n == "/robot_description" { 1 } else { 2 };
        assert!(q.contains(&format!("durability: {want}\n")), "{n}: {q}");
        assert!(q.contains("reliability: 1\n") && q.starts_with("- history: 1\n"));
    }
}

/// One message definition: its fields as (type, name, default).
type Fields = Vec<(String, String, String)>;

/// The definitions of a `ros2msg` schema text (main type first, then each `MSG: pkg/Name`
/// block), with every field type resolved to `pkg/Name` (a bare name is in the package of the
/// definition using it) or a primitive.
fn definitions(name: &str, text: &str) -> Vec<(String, Fields)> {
    let sep = "=".repeat(80);
    let main_pkg = name.split('/').next().unwrap().to_string();
    let mut out = Vec::new();
    for (i, block) in text.split(&format!("{sep}\n")).enumerate() {
        let (ty, body) = if i == 0 {
            (
                format!("{main_pkg}/{}", name.rsplit('/').next().unwrap()),
                block,
            )
        } else {
            let (head, body) = block.split_once('\n').unwrap();
            (
                head.strip_prefix("MSG: ").expect("MSG: header").to_string(),
                body,
            )
        };
        let pkg = ty.split('/').next().unwrap().to_string();
        let mut fields = Vec::new();
        for line in body.lines() {
            let line = line.split('#').next().unwrap().trim();
            if line.is_empty() {
                continue;
            }
            let mut it = line.split_whitespace();
            let t = it.next().unwrap();
            let n = it.next().unwrap();
            let d: Vec<&str> = it.collect();
            let (base, arr) = match t.find('[') {
                Some(k) => (&t[..k], &t[k..]),
                None => (t, ""),
            };
            const PRIMITIVES: [&str; 14] = [
                "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                "int32", "uint32", "int64", "uint64", "string",
            ];
            let base = if PRIMITIVES.contains(&base) || base.contains('/') {
                base.to_string()
            } else {
                format!("{pkg}/{base}")
            };
            fields.push((format!("{base}{arr}"), n.to_string(), d.join(" ")));
        }
        out.push((ty, fields));
    }
    out
}

/// The field lists of the ROS 2 Humble and Jazzy definitions (identical in both), from
/// `ros2/common_interfaces`, `ros2/geometry2` and `ros2/rcl_interfaces`.
fn ros2_definition(ty: &str) -> Vec<(&'static str, &'static str, &'static str)> {
    match ty {
        "tf2_msgs/TFMessage" => vec![("geometry_msgs/TransformStamped[]", "transforms", "")],
        "geometry_msgs/TransformStamped" => vec![
            ("std_msgs/Header", "header", ""),
            ("string", "child_frame_id", ""),
            ("geometry_msgs/Transform", "transform", ""),
        ],
        "geometry_msgs/Transform" => vec![
            ("geometry_msgs/Vector3", "translation", ""),
            ("geometry_msgs/Quaternion", "rotation", ""),
        ],
        "geometry_msgs/Vector3" => vec![
            ("float64", "x", ""),
            ("float64", "y", ""),
            ("float64", "z", ""),
        ],
        "geometry_msgs/Quaternion" => vec![
            ("float64", "x", "0"),
            ("float64", "y", "0"),
            ("float64", "z", "0"),
            ("float64", "w", "1"),
        ],
        "std_msgs/Header" => vec![
            ("builtin_interfaces/Time", "stamp", ""),
            ("string", "frame_id", ""),
        ],
        "builtin_interfaces/Time" | "builtin_interfaces/Duration" => {
            vec![("int32", "sec", ""), ("uint32", "nanosec", "")]
        }
        "std_msgs/String" => vec![("string", "data", "")],
        "sensor_msgs/JointState" => vec![
            ("std_msgs/Header", "header", ""),
            ("string[]", "name", ""),
            ("float64[]", "position", ""),
            ("float64[]", "velocity", ""),
            ("float64[]", "effort", ""),
        ],
        "trajectory_msgs/JointTrajectory" => vec![
            ("std_msgs/Header", "header", ""),
            ("string[]", "joint_names", ""),
            ("trajectory_msgs/JointTrajectoryPoint[]", "points", ""),
        ],
        "trajectory_msgs/JointTrajectoryPoint" => vec![
            ("float64[]", "positions", ""),
            ("float64[]", "velocities", ""),
            ("float64[]", "accelerations", ""),
            ("float64[]", "effort", ""),
            ("builtin_interfaces/Duration", "time_from_start", ""),
        ],
        other => panic!("no reference definition for {other}"),
    }
}

#[test]
fn schema_texts_define_every_type_they_use_as_ros_2_does() {
    let (bytes, _) = plan::encode(&input()).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut checked = BTreeSet::new();
    for s in summary.schemas.values() {
        if s.encoding != "ros2msg" {
            continue;
        }
        let text = std::str::from_utf8(&s.data).unwrap();
        let defs = definitions(&s.name, text);
        let defined: BTreeSet<&str> = defs.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(
            defined.len(),
            defs.len(),
            "{}: a type defined twice",
            s.name
        );
        for (ty, fields) in &defs {
            let want: Vec<(String, String, String)> = ros2_definition(ty)
                .into_iter()
                .map(|(a, b, c)| (a.into(), b.into(), c.into()))
                .collect();
            assert_eq!(fields, &want, "{}: {ty}", s.name);
            for (t, _, _) in fields {
                let base = t.trim_end_matches("[]");
                if base.contains('/') {
                    assert!(
                        defined.contains(base),
                        "{}: {base} used, not defined",
                        s.name
                    );
                }
            }
            checked.insert(ty.clone());
        }
    }
    for t in [
        "tf2_msgs/TFMessage",
        "std_msgs/String",
        "geometry_msgs/Quaternion",
    ] {
        assert!(checked.contains(t), "{t}");
    }
}

fn iso(t: &plan::TransformStamped) -> Isometry3<f64> {
    let [x, y, z, w] = t.rotation;
    let q = Quaternion::new(w, x, y, z);
    assert!((q.norm() - 1.0).abs() < 1e-12);
    Isometry3::from_parts(
        Translation3::from(Vector3::from(t.translation)),
        UnitQuaternion::from_quaternion(q),
    )
}

/// Every frame of one `/tf` message in `world`, following the parents.
fn to_world(m: &TfMessage) -> BTreeMap<String, Isometry3<f64>> {
    let parent: BTreeMap<&str, (&str, Isometry3<f64>)> = m
        .transforms
        .iter()
        .map(|t| {
            (
                t.child_frame_id.as_str(),
                (t.header.frame_id.as_str(), iso(t)),
            )
        })
        .collect();
    assert_eq!(parent.len(), m.transforms.len(), "a frame with two parents");
    parent
        .keys()
        .map(|&child| {
            let mut t = Isometry3::identity();
            let mut f = child;
            let mut hops = 0;
            while f != plan::WORLD_FRAME {
                let (p, x) = parent
                    .get(f)
                    .unwrap_or_else(|| panic!("{f}: no path to world"));
                t = x * t;
                f = p;
                hops += 1;
                assert!(hops < 64, "cycle at {child}");
            }
            (child.to_string(), t)
        })
        .collect()
}

#[test]
fn tf_tree_puts_every_urdf_link_where_the_forward_kinematics_does() {
    let inp = fk_input();
    let f = Facility::raffaello();
    let (bytes, _) = plan::encode(&inp).unwrap();
    let samples: Vec<(Hemisphere, &plan::PlanSample)> = inp
        .legs
        .iter()
        .flat_map(|l| l.samples.iter().map(move |s| (l.summary.hemisphere, s)))
        .collect();
    let mut k = 0;
    let mut max_err = 0.0f64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/tf" {
            continue;
        }
        let tf = TfMessage::decode(&m.data).unwrap();
        assert!(tf
            .transforms
            .iter()
            .all(|t| t.header.stamp.nanos() == m.log_time));
        let w = to_world(&tf);
        let (h, s) = samples[k];
        let robots = f.kinematics(h);
        for robot in Robot::BOTH {
            let r = robot.index();
            let fk = gp12_kin::fk(&robots[r], &s.q[r]).unwrap();
            let links = urdf::link_names(robot);
            for j in 0..6 {
                let p = w[&links[j]].translation.vector;
                max_err = max_err.max((p - fk.points[j].coords).norm());
            }
            let flange = w[&urdf::flange_link(robot)].translation.vector;
            max_err = max_err.max((flange - fk.points[5].coords).norm());
            let tool = w[&urdf::tool_link(robot)];
            max_err = max_err.max((tool.translation.vector - fk.t_g_ee.translation.vector).norm());
            max_err = max_err.max(tool.rotation.angle_to(&fk.t_g_ee.rotation));
            let ee = w[&plan::ee_frame(robot)];
            max_err = max_err.max((ee.translation.vector - fk.t_g_ee.translation.vector).norm());
            let base = w[&plan::base_frame(robot)];
            max_err =
                max_err.max((base.translation.vector - robots[r].t_g_b.translation.vector).norm());
        }
        assert_eq!(w[urdf::LAMP_LINK], Isometry3::identity());
        k += 1;
    }
    assert_eq!(k, samples.len());
    assert!(max_err < 1e-9, "largest /tf error {max_err:e} m or rad");
}

#[test]
fn robot_description_is_the_cell_urdf_at_the_start_and_at_each_face_change() {
    let mut inp = input();
    // Legs north, south, south: a URDF at legs 0 and 1 only.
    let mut third = inp.legs[1].clone();
    third.summary.id = 2;
    inp.legs.push(third);
    let f = Facility::raffaello();
    let (bytes, _) = plan::encode(&inp).unwrap();
    let p = plan::read(&bytes).unwrap();
    let mut got = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/robot_description" {
            got.push((m.log_time, StringMessage::decode(&m.data).unwrap().data));
        }
    }
    assert_eq!(got.len(), 2);
    assert_eq!(got[0].0, p.legs[0].record.start_ns);
    assert_eq!(got[1].0, p.legs[1].record.start_ns);
    assert_eq!(got[0].1, urdf::cell_urdf(&f, Hemisphere::North));
    assert_eq!(got[1].1, urdf::cell_urdf(&f, Hemisphere::South));
    assert_ne!(got[0].1, got[1].1);
}

/// SHA-256 of the JSON Schemas of `@foxglove/schemas` 2.1.0 (npm), i.e. of
/// `schemas/jsonschema/{FrameTransforms,SceneUpdate}.json` at foxglove-sdk tag
/// `typescript/schemas/v2.1.0`.
const OFFICIAL_SHA256: [(&str, &str); 2] = [
    (
        "FrameTransforms",
        "95a598789fd7e5a588448cd527fce6a90830a64613ed0daa514a954f7c597099",
    ),
    (
        "SceneUpdate",
        "bc563208a8b4bb2eaecd17713405ef2d9ba87264ac73ae375ba5ab30368c8991",
    ),
];

fn vendored(name: &str) -> Vec<u8> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("src/plan/foxglove_schemas")
        .join(format!("{name}.json"));
    std::fs::read(p).unwrap()
}

#[test]
fn foxglove_schema_texts_are_the_official_ones() {
    let (bytes, _) = plan::encode(&input()).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for (name, sha) in OFFICIAL_SHA256 {
        let file = vendored(name);
        assert_eq!(plan::sha256_hex(&file), sha, "vendored {name}.json changed");
        let schema = summary
            .schemas
            .values()
            .find(|s| s.name == format!("foxglove.{name}"))
            .unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(
            &schema.data[..],
            &file[..],
            "embedded {name} differs from the file"
        );
    }
}

#[test]
fn every_foxglove_payload_validates_against_the_official_schema() {
    for inp in [input(), fk_input()] {
        let (bytes, _) = plan::encode(&inp).unwrap();
        let mut validators = BTreeMap::new();
        for name in ["FrameTransforms", "SceneUpdate"] {
            let schema: Value = serde_json::from_slice(&vendored(name)).unwrap();
            validators.insert(
                format!("foxglove.{name}"),
                jsonschema::validator_for(&schema).unwrap(),
            );
        }
        let mut n = BTreeMap::<String, usize>::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = &m.channel.schema.as_ref().unwrap().name;
            let Some(v) = validators.get(schema) else {
                continue;
            };
            let payload: Value = serde_json::from_slice(&m.data).unwrap();
            let errors: Vec<String> = v.iter_errors(&payload).map(|e| e.to_string()).collect();
            assert!(
                errors.is_empty(),
                "{} #{}: {errors:?}",
                m.channel.topic,
                m.sequence
            );
            *n.entry(m.channel.topic.clone()).or_default() += 1;
        }
        assert_eq!(n["/foxglove/tf"], 65);
        assert_eq!(n["/facility"], 2);
    }
}

#[test]
fn the_official_schema_catches_a_bad_payload() {
    // The validator is live: a line type outside the enum and a missing field are refused.
    let schema: Value = serde_json::from_slice(&vendored("SceneUpdate")).unwrap();
    let v = jsonschema::validator_for(&schema).unwrap();
    let (bytes, _) = plan::encode(&input()).unwrap();
    let m = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .find(|m| m.channel.topic == "/facility")
        .unwrap();
    let good: Value = serde_json::from_slice(&m.data).unwrap();
    assert!(v.is_valid(&good));
    let mut bad = good.clone();
    bad["entities"][0]["lines"][0]["type"] = Value::from(7);
    assert!(!v.is_valid(&bad));
    let mut bad = good;
    bad["entities"][0]
        .as_object_mut()
        .unwrap()
        .remove("lifetime");
    assert!(!v.is_valid(&bad));
}

#[test]
fn scene_link_capsules_are_the_collision_models() {
    use raffaello_mapper::constraints::{CollisionModel, Constraints};
    let inp = fk_input();
    let f = Facility::raffaello();
    let (bytes, _) = plan::encode(&inp).unwrap();
    let p = plan::read(&bytes).unwrap();
    // The first /foxglove/tf of each leg places the frame-locked entities of its /facility.
    let mut tf_at = BTreeMap::new();
    let mut scenes = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = match m.channel.topic.as_str() {
            "/foxglove/tf" | "/facility" => serde_json::from_slice(&m.data).unwrap(),
            _ => continue,
        };
        if m.channel.topic == "/facility" {
            scenes.push((m.log_time, v));
        } else {
            tf_at.insert(m.log_time, v);
        }
    }
    let mut checked = 0;
    for ((ns, scene), (leg, read)) in scenes.iter().zip(inp.legs.iter().zip(&p.legs)) {
        assert_eq!(*ns, read.record.start_ns);
        let c = Constraints::new(&f, leg.summary.hemisphere, CollisionModel::Capsules).unwrap();
        let frames: BTreeMap<String, Isometry3<f64>> = tf_at[ns]["transforms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| {
                let v = |x: &Value| {
                    Vector3::new(
                        x["x"].as_f64().unwrap(),
                        x["y"].as_f64().unwrap(),
                        x["z"].as_f64().unwrap(),
                    )
                };
                let q = &t["rotation"];
                let q = Quaternion::new(
                    q["w"].as_f64().unwrap(),
                    q["x"].as_f64().unwrap(),
                    q["y"].as_f64().unwrap(),
                    q["z"].as_f64().unwrap(),
                );
                (
                    t["child_frame_id"].as_str().unwrap().to_string(),
                    Isometry3::from_parts(
                        Translation3::from(v(&t["translation"])),
                        UnitQuaternion::from_quaternion(q),
                    ),
                )
            })
            .collect();
        for robot in Robot::BOTH {
            let caps = c.capsules(robot, &leg.samples[0].points[robot.index()]);
            for k in 1..=6 {
                let id = plan::link_frame(robot, k);
                let e = scene["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|e| e["id"] == id.as_str())
                    .unwrap();
                let t = frames[&id];
                let cap = caps[k];
                let at = |x: &Value| {
                    t * Point3::new(
                        x["x"].as_f64().unwrap(),
                        x["y"].as_f64().unwrap(),
                        x["z"].as_f64().unwrap(),
                    )
                };
                let cyl = &e["cylinders"][0];
                let centre = at(&cyl["pose"]["position"]);
                assert!(
                    (centre - (cap.a + (cap.b - cap.a) / 2.0)).norm() < 1e-9,
                    "{id}"
                );
                assert!((cyl["size"]["x"].as_f64().unwrap() - 2.0 * cap.radius).abs() < 1e-12);
                assert!((cyl["size"]["z"].as_f64().unwrap() - (cap.b - cap.a).norm()).abs() < 1e-9);
                let balls: Vec<Point3<f64>> = e["spheres"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|s| {
                        assert!(
                            (s["size"]["x"].as_f64().unwrap() - 2.0 * cap.radius).abs() < 1e-12
                        );
                        at(&s["pose"]["position"])
                    })
                    .collect();
                assert!(
                    (balls[0] - cap.a).norm() < 1e-9 && (balls[1] - cap.b).norm() < 1e-9,
                    "{id}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * 2 * 6);
}
