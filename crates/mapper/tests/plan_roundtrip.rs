//! The plan file: written from synthetic legs, read back with the mcap crate's readers, every
//! CDR message decoded with our own decoder and compared with what went in; byte-identical
//! re-encoding; the official Python readers when installed.

#![allow(clippy::needless_range_loop)] // r indexes several per-robot arrays at once
use std::collections::BTreeMap;
use std::process::Command;

use mapper::facility::Facility;
use mapper::leg::{Hemisphere, Scaling};
use mapper::plan::{
    self, InputRecord, JointState, JointTrajectory, PlanInput, PlanLeg, PlanSample, Scene, TOPICS,
};
use nalgebra::{Isometry3, Point3};

fn sample(t: f64, phase: f64) -> PlanSample {
    let q = |r: usize| {
        let mut q = [0.0; 6];
        for (k, v) in q.iter_mut().enumerate() {
            *v = 0.1 * (k as f64 + 1.0) * (t + phase + r as f64).sin();
        }
        q
    };
    let qd = |r: usize| {
        let mut q = [0.0; 6];
        for (k, v) in q.iter_mut().enumerate() {
            *v = 0.1 * (k as f64 + 1.0) * (t + phase + r as f64).cos();
        }
        q
    };
    let pts = |r: usize| {
        let mut p = [Point3::origin(); 7];
        for (k, v) in p.iter_mut().enumerate() {
            *v = Point3::new(r as f64 * 3.0 + 0.1 * k as f64, t.sin(), 0.2 * k as f64);
        }
        p
    };
    PlanSample {
        t,
        q: [q(0), q(1)],
        qdot: [qd(0), qd(1)],
        t_g_ee: [
            Isometry3::translation(1.0, t, 1.2),
            Isometry3::translation(2.5, -t, 1.2),
        ],
        points: [pts(0), pts(1)],
    }
}

fn leg(id: usize, n: usize, dt: f64, hemisphere: Hemisphere) -> PlanLeg {
    let mut validation = BTreeMap::new();
    validation.insert("position_t_m".to_string(), 1e-12 * id as f64);
    PlanLeg {
        id,
        label: id.to_string(),
        parent: None,
        depth: 0,
        hemisphere,
        mission_range: (id * 100, id * 100 + n - 1),
        x: [0.1 * id as f64, 0.0, 0.5],
        cost: -1.5,
        max_constraint: -0.01,
        status: "converged".into(),
        iterations: 7,
        evaluations: 21,
        solve_time_s: None,
        validation,
        samples: (0..n).map(|k| sample(k as f64 * dt, id as f64)).collect(),
    }
}

fn input() -> PlanInput {
    let f = Facility::raffaello();
    PlanInput {
        tool: "raffaello-map 0.0.0-test".into(),
        inputs: vec![InputRecord::new("csv", "mission.csv", b"t,x\n0,1\n")],
        scaling: Scaling {
            delta_l: 1.0 / 2000.0,
            delta_t: 1.0 / 60.0,
        },
        leg_gap: 5.0,
        facility_toml: f.to_toml(),
        run: BTreeMap::new(),
        scene: [
            Scene::from_facility(&f, Hemisphere::North),
            Scene::from_facility(&f, Hemisphere::South),
        ],
        legs: vec![
            leg(0, 40, 0.25, Hemisphere::North),
            leg(1, 25, 0.4, Hemisphere::South),
        ],
    }
}

#[test]
fn every_message_decodes_back_to_the_input() {
    let inp = input();
    let (bytes, summary) = plan::encode(&inp).unwrap();
    assert_eq!(summary.bytes, bytes.len());
    assert!(summary.chunks >= 1);
    let n: usize = inp.legs.iter().map(|l| l.samples.len()).sum();

    // Independent read path: the mcap crate's MessageStream + our CDR decoder.
    let mut states = [Vec::new(), Vec::new()];
    let mut trajs = [Vec::new(), Vec::new()];
    let mut per_topic: BTreeMap<String, (u64, u64)> = BTreeMap::new(); // count, last time
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        let e = per_topic.entry(topic.clone()).or_insert((0, 0));
        assert!(m.log_time >= e.1, "{topic} not monotonic");
        *e = (e.0 + 1, m.log_time);
        let schema = m.channel.schema.as_ref().unwrap();
        match topic.as_str() {
            "/gp12_1/joint_states" | "/gp12_2/joint_states" => {
                assert_eq!(schema.name, "sensor_msgs/msg/JointState");
                assert_eq!(schema.encoding, "ros2msg");
                assert_eq!(m.channel.message_encoding, "cdr");
                assert_eq!(&m.data[..4], &[0, 1, 0, 0]);
                let r = usize::from(topic.starts_with("/gp12_2"));
                states[r].push((m.log_time, JointState::decode(&m.data).unwrap()));
            }
            "/gp12_1/joint_trajectory" | "/gp12_2/joint_trajectory" => {
                assert_eq!(schema.name, "trajectory_msgs/msg/JointTrajectory");
                let r = usize::from(topic.starts_with("/gp12_2"));
                trajs[r].push(JointTrajectory::decode(&m.data).unwrap());
            }
            _ => {
                assert_eq!(m.channel.message_encoding, "json");
                assert_eq!(schema.encoding, "jsonschema");
                let _: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            }
        }
    }
    assert_eq!(per_topic["/gp12_1/joint_states"].0 as usize, n);
    assert_eq!(per_topic["/tf"].0 as usize, n);
    assert_eq!(per_topic["/facility"].0 as usize, n);
    assert_eq!(per_topic["/raffaello/leg"].0, 2);
    assert_eq!(per_topic.len(), TOPICS.len());

    // Values and times: leg 1 starts leg_gap after leg 0's last sample.
    let leg1_start = inp.legs[0].samples.last().unwrap().t + inp.leg_gap;
    let mut k = 0;
    for (li, l) in inp.legs.iter().enumerate() {
        let start = if li == 0 { 0.0 } else { leg1_start };
        for s in &l.samples {
            for r in 0..2 {
                let (ns, js) = &states[r][k];
                let want = ((start + s.t) * 1e9).round() as u64;
                assert!(ns.abs_diff(want) <= 1, "time {ns} vs {want}");
                assert_eq!(js.header.stamp.nanos(), *ns);
                assert_eq!(js.position, s.q[r].to_vec());
                assert_eq!(js.velocity, s.qdot[r].to_vec());
                assert_eq!(js.name[0], format!("gp12_{}/joint_s", r + 1));
                assert_eq!(js.name[5], format!("gp12_{}/joint_t", r + 1));
            }
            k += 1;
        }
        for r in 0..2 {
            let t = &trajs[r][li];
            assert_eq!(t.points.len(), l.samples.len());
            assert_eq!(t.points[3].positions, l.samples[3].q[r].to_vec());
            assert_eq!(t.points[0].time_from_start.nanos(), 0);
            let last = t.points.last().unwrap().time_from_start.nanos() as f64 * 1e-9;
            let dur = l.samples.last().unwrap().t - l.samples[0].t;
            assert!((last - dur).abs() < 1e-9);
        }
    }

    // Summary: indexed, chunked, metadata present.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    assert!(!summary.chunk_indexes.is_empty());
    assert_eq!(summary.metadata_indexes.len(), 2);
    assert_eq!(
        summary.stats.as_ref().unwrap().message_count as usize,
        4 * n + 2 * 2 + 4
    );
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[1]).unwrap();
    assert_eq!(meta.name, "facility");
    assert_eq!(meta.metadata["toml"], inp.facility_toml);

    // Our own reader agrees.
    let p = plan::read(&bytes).unwrap();
    assert_eq!(p.legs.len(), 2);
    assert_eq!(p.legs[1].samples.len(), 25);
    assert_eq!(p.legs[1].record.sample_range, [40, 64]);
    assert_eq!(p.legs[1].record.hemisphere, Hemisphere::South);
    assert_eq!(p.legs[0].samples[5].q, inp.legs[0].samples[5].q);
    assert_eq!(p.run["input.csv.sha256"], plan::sha256_hex(b"t,x\n0,1\n"));
    assert_eq!(p.run["length_scale"], "0.0005");
    assert_eq!(p.facility_toml, inp.facility_toml);
    assert!(p.legs[1].validation.is_some());
    assert!(p.library.starts_with("raffaello-map 0.0.0-test"));
}

#[test]
fn encoding_is_byte_identical() {
    let a = plan::encode(&input()).unwrap().0;
    let b = plan::encode(&input()).unwrap().0;
    assert_eq!(a, b);
}

#[test]
fn damaged_files_are_rejected() {
    let (bytes, _) = plan::encode(&input()).unwrap();
    // Truncated.
    assert!(plan::read(&bytes[..bytes.len() / 2]).is_err());
    // A flipped byte in the middle of the (compressed, CRC-checked) data.
    let step = (bytes.len() / 60).max(1);
    for at in (8..bytes.len() - 8).step_by(step) {
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x5a;
        assert!(
            plan::read(&flipped).is_err(),
            "flip at {at} of {} not detected",
            bytes.len()
        );
    }
    // Not an MCAP at all.
    assert!(plan::read(b"hello").is_err());
}

#[test]
fn inconsistent_input_is_refused() {
    let mut inp = input();
    inp.legs[0].samples[3].t = inp.legs[0].samples[2].t;
    assert!(matches!(
        plan::encode(&inp),
        Err(plan::PlanError::Input { leg: 0, .. })
    ));
    let mut inp = input();
    inp.legs[1].samples[0].q[1][2] = f64::NAN;
    assert!(plan::encode(&inp).is_err());
    let mut inp = input();
    inp.legs[1].samples.clear();
    assert!(plan::encode(&inp).is_err());
}

#[test]
fn atomic_write_leaves_no_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.mcap");
    let (bytes, _) = plan::encode(&input()).unwrap();
    plan::write_atomically(&path, &bytes).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1);
    // Into a missing directory: error, nothing created.
    assert!(plan::write_atomically(&dir.path().join("no/such/p.mcap"), &bytes).is_err());
}

const PY_CHECK: &str = r#"
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
counts = {}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, ros in reader.iter_decoded_messages(
            topics=["/gp12_1/joint_states", "/gp12_2/joint_states",
                    "/gp12_1/joint_trajectory", "/gp12_2/joint_trajectory"]):
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic.endswith("joint_states"):
            assert len(ros.name) == 6 and len(ros.position) == 6, ros
            assert ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec == message.log_time
        else:
            assert len(ros.points) > 0 and len(ros.points[0].positions) == 6
    summary = reader.get_summary()
    assert len(summary.chunk_indexes) >= 1
    meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert "toml" in meta["facility"], meta.keys()
print(" ".join(f"{k}={v}" for k, v in sorted(counts.items())))
"#;

/// The official Python readers (`pip install mcap mcap-ros2-support`) decode the plan; skipped
/// when they are not installed.
#[test]
fn official_python_readers_decode_the_plan() {
    let have = Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2.decoder"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !have {
        eprintln!("skipped: python3 with mcap + mcap-ros2-support not available");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.mcap");
    let (bytes, _) = plan::encode(&input()).unwrap();
    std::fs::write(&path, &bytes).unwrap();
    let out = Command::new("python3")
        .arg("-c")
        .arg(PY_CHECK)
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "python readers failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("/gp12_1/joint_states=65"), "{stdout}");
    assert!(stdout.contains("/gp12_2/joint_trajectory=2"), "{stdout}");
}
