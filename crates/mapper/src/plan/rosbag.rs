//! The rosbag2 side of a ROS-only plan ([`EncodeOptions::ros_only`](super::EncodeOptions)):
//! a rosbag2 bag is a directory holding the MCAP file ([`ROSBAG_FILE`]) and a `metadata.yaml`
//! describing it ([`rosbag_metadata_yaml`]), the layout `ros2 bag record -s mcap` writes and
//! `ros2 bag play`, `ros2 bag info` and rosbags read.

use std::collections::BTreeMap;

use super::PlanError;

/// Name of the MCAP file inside the bag directory.
pub const ROSBAG_FILE: &str = "plan_0.mcap";

/// Version of the `metadata.yaml` format written: 5, the one of ROS 2 Humble (Jazzy and
/// rosbags read it too).
pub(super) const ROSBAG_METADATA_VERSION: u32 = 5;

/// The offered QoS profile of a topic, as rosbag2 records it (`offered_qos_profiles`, the
/// YAML list of ROS 2 Humble with the numeric `rmw` policy values): reliable, keep last,
/// depth 0 (as recorded), infinite deadline, lifespan and lease; transient local when
/// `latched` (so a late subscriber of `/robot_description` still gets it), else volatile.
pub(crate) fn qos_yaml(latched: bool) -> String {
    // rmw: history 1 = keep last; reliability 1 = reliable; durability 1 = transient local,
    // 2 = volatile; liveliness 1 = automatic.
    let durability = if latched { 1 } else { 2 };
    let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 1\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  \
         deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  \
         liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false"
    )
}

/// A YAML double-quoted scalar (a JSON string literal is one).
fn quoted(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

/// The `metadata.yaml` of a bag holding `mcap` (the bytes of a ROS-only plan) as
/// [`ROSBAG_FILE`]: storage `mcap`, the time span and message count of the file, and per
/// channel its topic, type (the schema name), serialization format (the message encoding),
/// offered QoS (the channel's `offered_qos_profiles` metadata) and message count, all read
/// from the file's summary.
///
/// # Errors
///
/// [`PlanError::Mcap`] for bytes that are not an MCAP, [`PlanError::Structure`] for one
/// without a summary and statistics.
pub fn rosbag_metadata_yaml(mcap: &[u8]) -> Result<String, PlanError> {
    let summary = mcap::read::Summary::read(mcap)?
        .ok_or_else(|| PlanError::Structure("MCAP without a summary section".into()))?;
    let stats = summary
        .stats
        .as_ref()
        .ok_or_else(|| PlanError::Structure("MCAP without statistics".into()))?;
    let (start, count) = (stats.message_start_time, stats.message_count);
    let duration = stats.message_end_time.saturating_sub(start);
    // Channels in id order, so the text depends on the file only.
    let channels: BTreeMap<u16, _> = summary.channels.iter().map(|(k, v)| (*k, v)).collect();
    let mut y = String::with_capacity(4096);
    y.push_str("rosbag2_bagfile_information:\n");
    y.push_str(&format!("  version: {ROSBAG_METADATA_VERSION}\n"));
    y.push_str("  storage_identifier: mcap\n");
    y.push_str(&format!("  duration:\n    nanoseconds: {duration}\n"));
    y.push_str(&format!(
        "  starting_time:\n    nanoseconds_since_epoch: {start}\n"
    ));
    y.push_str(&format!("  message_count: {count}\n"));
    y.push_str("  topics_with_message_count:\n");
    for (id, ch) in &channels {
        let ty = ch.schema.as_ref().map_or("", |s| s.name.as_str());
        let qos = ch
            .metadata
            .get("offered_qos_profiles")
            .map_or("", String::as_str);
        let n = stats.channel_message_counts.get(id).copied().unwrap_or(0);
        y.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        \
             serialization_format: {}\n        offered_qos_profiles: {}\n      \
             message_count: {n}\n",
            quoted(&ch.topic),
            quoted(ty),
            quoted(&ch.message_encoding),
            quoted(qos),
        ));
    }
    y.push_str("  compression_format: \"\"\n  compression_mode: \"\"\n");
    y.push_str(&format!(
        "  relative_file_paths:\n    - {ROSBAG_FILE}\n  files:\n    - path: {ROSBAG_FILE}\n      \
         starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        \
         nanoseconds: {duration}\n      message_count: {count}\n"
    ));
    Ok(y)
}
