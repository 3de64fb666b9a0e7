"""Third-party readers open what `raffaello-map map` writes.

The plan (MCAP, profile ros2) is read with the official Python `mcap` reader, CRCs checked,
and every ROS 2 channel decoded with `mcap-ros2-support`; the `--rosbag` export is opened
with `rosbags` (a pure-Python rosbag2 reader) and every message deserialised. The message
definitions the plan embeds must give the same RIHS01 type hashes as the definitions rosbags
ships for ROS 2 Humble and Jazzy, and every trajectory goal must pass the checks a controller
makes on receipt (stamp 0, from rest to rest, times increasing from 0). Counts come from
`raffaello-map inspect --json` (the project's own decoder), not from these readers.

Run after `cargo build --release --bin raffaello-map`, with the readers installed
(`pip install mcap mcap-ros2-support rosbags`):

    python3 -m unittest scripts/test_plan_readers.py

`RAFFAELLO_MAP` names the binary (default: target/release/raffaello-map of this checkout).
The plan is written to a temporary directory by the binary itself (embedded mission and
facility, default settings), once per run of the tests.
"""

import json
import os
import subprocess
import tempfile
import unittest
from collections import Counter
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parent.parent
BINARY = Path(os.environ.get("RAFFAELLO_MAP", ROOT / "target" / "release" / "raffaello-map"))

TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"


def write_plan(directory: Path) -> dict:
    """Runs the main job into `directory`; returns the paths and `inspect --json`."""
    plan = directory / "plan.mcap"
    bag = directory / "bag"
    subprocess.run(
        [str(BINARY), "--out", str(plan), "--rosbag", str(bag)],
        check=True,
        capture_output=True,
    )
    inspect = subprocess.run(
        [str(BINARY), "inspect", str(plan), "--json"],
        check=True,
        capture_output=True,
        text=True,
    )
    return {"plan": plan, "bag": bag, "inspect": json.loads(inspect.stdout)}


class JsonDecoderFactory:
    """Decodes the plan's JSON channels (Foxglove and raffaello types) with `json`."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding == "json" and schema is not None and schema.encoding == "jsonschema":
            return json.loads
        return None


DECODERS = [DecoderFactory(), JsonDecoderFactory()]


def schema_types(name: str, text: str) -> dict:
    """The types of a ros2msg schema text: the main type, then each `MSG: pkg/Type` part."""
    parts = text.split("\n" + "=" * 80 + "\n")
    types = dict(get_types_from_msg(parts[0], name))
    for part in parts[1:]:
        head, _, body = part.partition("\n")
        assert head.startswith("MSG: "), head
        sub = head[len("MSG: "):].strip()
        if "/msg/" not in sub:
            package, _, leaf = sub.partition("/")
            sub = f"{package}/msg/{leaf}"
        types.update(get_types_from_msg(body, sub))
    return types


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def duration_ns(d) -> int:
    return d.sec * 1_000_000_000 + d.nanosec


class PlanReaders(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls._dir = tempfile.TemporaryDirectory()
        cls.run_ = write_plan(Path(cls._dir.name))
        cls.expected = Counter(cls.run_["inspect"]["messages"])

    @classmethod
    def tearDownClass(cls):
        cls._dir.cleanup()

    def test_the_official_mcap_reader_decodes_every_message(self):
        counts = Counter()
        ros = 0
        with open(self.run_["plan"], "rb") as f:
            reader = make_reader(f, validate_crcs=True, decoder_factories=DECODERS)
            self.assertEqual(reader.get_header().profile, "ros2")
            for schema, channel, _message, decoded in reader.iter_decoded_messages(
                log_time_order=True
            ):
                counts[channel.topic] += 1
                self.assertIsNotNone(decoded, channel.topic)
                if channel.message_encoding == "cdr":
                    self.assertEqual(schema.encoding, "ros2msg", channel.topic)
                    ros += 1
                else:
                    self.assertEqual(
                        (channel.message_encoding, schema.encoding),
                        ("json", "jsonschema"),
                        channel.topic,
                    )
        self.assertEqual(counts, self.expected)
        self.assertGreater(ros, 4000)

    def test_rosbags_opens_the_rosbag_export_and_deserialises_every_message(self):
        counts = Counter()
        with AnyReader([self.run_["bag"]]) as reader:
            for connection, _timestamp, raw in reader.messages():
                msg = reader.deserialize(raw, connection.msgtype)
                self.assertIsNotNone(msg)
                counts[connection.topic] += 1
        ros_topics = {
            t: n
            for t, n in self.expected.items()
            if not t.startswith(("/foxglove", "/facility", "/raffaello"))
        }
        self.assertEqual(counts, Counter(ros_topics))

    def test_embedded_definitions_hash_like_humble_and_jazzy(self):
        with open(self.run_["plan"], "rb") as f:
            summary = make_reader(f).get_summary()
        ros_schemas = [s for s in summary.schemas.values() if s.encoding == "ros2msg"]
        self.assertEqual(
            {s.name for s in ros_schemas},
            {
                "sensor_msgs/msg/JointState",
                TRAJECTORY,
                "tf2_msgs/msg/TFMessage",
                "std_msgs/msg/String",
            },
        )
        for store in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
            reference = get_typestore(store)
            for s in ros_schemas:
                ours = get_typestore(Stores.EMPTY)
                ours.register(schema_types(s.name, s.data.decode()))
                with self.subTest(store=store.name, type=s.name):
                    self.assertEqual(ours.hash_rihs01(s.name), reference.hash_rihs01(s.name))

    def test_every_goal_passes_the_checks_a_controller_makes_on_receipt(self):
        goals = 0
        with open(self.run_["plan"], "rb") as f:
            reader = make_reader(f, decoder_factories=DECODERS)
            for schema, channel, _message, goal in reader.iter_decoded_messages():
                if schema.name != TRAJECTORY:
                    continue
                goals += 1
                where = f"{channel.topic} goal {goals}"
                self.assertEqual(stamp_ns(goal.header), 0, where)
                names = list(goal.joint_names)
                self.assertEqual(len(set(names)), len(names), where)
                points = goal.points
                self.assertGreaterEqual(len(points), 2, where)
                self.assertEqual(duration_ns(points[0].time_from_start), 0, where)
                times = [duration_ns(p.time_from_start) for p in points]
                self.assertTrue(all(a < b for a, b in zip(times, times[1:])), where)
                for p in points:
                    self.assertEqual(len(p.positions), len(names), where)
                    self.assertEqual(len(p.velocities), len(names), where)
                for end in (points[0], points[-1]):
                    self.assertEqual(list(end.velocities), [0.0] * len(names), where)
        self.assertEqual(
            goals,
            sum(n for t, n in self.expected.items() if t.endswith("_trajectory")),
        )


if __name__ == "__main__":
    unittest.main()
