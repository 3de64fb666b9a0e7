#!/usr/bin/env python3
"""Tests of play_plan.py's plan-reading part, without ROS (unittest; needs the `mcap` and
`mcap-ros2-support` packages and the raffaello-map binary).

The plans are written here by the binary (the first 1,000 samples of the embedded mission:
three legs, two transfers, for three controller shapes; and the whole mission for MotoROS2,
with its face swaps); what the goals must be comes from
the Rust decoder, through `raffaello-map inspect --json` (its `goals` and `transfers`), not
from the script. The binary is $RAFFAELLO_MAP, or target/release/raffaello-map of this
checkout; with $RAFFAELLO_MAP set and missing, the tests fail instead of skipping.

    python3 scripts/test_play_plan.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import play_plan  # noqa: E402  (after the path)

ROOT = HERE.parent
BIN = os.environ.get("RAFFAELLO_MAP") or str(ROOT / "target" / "release" / "raffaello-map")
REQUIRED = "RAFFAELLO_MAP" in os.environ
SAMPLES = 1000

# (name, extra map flags)
SHAPES = [
    ("ros2-control", []),
    ("motoros2", ["--controller", "motoros2"]),
    ("combined", ["--controller", "motoros2", "--goals", "combined"]),
]
# The whole embedded mission for MotoROS2 (a few seconds): face swaps, cut at their holds.
WHOLE = ("whole-motoros2", ["--controller", "motoros2"])


def run(args, cwd):
    r = subprocess.run([BIN, *args], cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"raffaello-map {' '.join(args)}: exit {r.returncode}\n{r.stderr}")
    return r.stdout


class Plans:
    """The plans and their inspect --json, written once."""

    dir = None
    plans = {}

    @classmethod
    def get(cls):
        if cls.dir is None:
            cls.dir = tempfile.TemporaryDirectory()
            d = cls.dir.name
            run(["export-mission", "--out", "m"], d)
            lines, data = [], 0
            for line in Path(d, "m", "itokawa.csv").read_text().splitlines():
                if line[:1].isdigit() or line[:1] == "-":
                    data += 1
                    if data > SAMPLES:
                        break
                lines.append(line)
            Path(d, "short.csv").write_text("\n".join(lines) + "\n")
            for name, flags in SHAPES + [WHOLE]:
                plan = str(Path(d, f"{name}.mcap"))
                mission = [] if (name, flags) == WHOLE else ["--csv", "short.csv"]
                run(["map", *mission, "--quiet", *flags, "--out", plan], d)
                cls.plans[name] = (plan, json.loads(run(["inspect", "--json", plan], d)))
        return cls.plans


@unittest.skipUnless(REQUIRED or Path(BIN).exists(), f"no raffaello-map binary at {BIN}")
class ReadGoals(unittest.TestCase):
    def test_the_goals_are_the_decoders_in_log_order(self):
        for name, (plan, info) in Plans.get().items():
            with self.subTest(shape=name):
                goals = play_plan.read_goals(plan)
                want = info["goals"]
                self.assertGreater(len(want), 0)
                self.assertEqual(len(goals), len(want))
                for g, w in zip(goals, want):
                    self.assertEqual(g.topic, w["topic"])
                    self.assertEqual(g.start_ns, w["start_ns"])
                    self.assertEqual(len(g.points), w["points"])
                    self.assertEqual(list(g.joint_names), w["joint_names"])
                    self.assertEqual(g.kind, "leg" if "leg" in w else "transfer")

    def test_steps_are_legs_and_the_transfers_between_them(self):
        for name, (plan, info) in Plans.get().items():
            with self.subTest(shape=name):
                steps = play_plan.plan_steps(play_plan.read_goals(plan))
                per = 1 if name == "combined" else 2
                legs = len(info["legs"])
                transfers = info["transfers"]
                self.assertGreaterEqual(legs, 2, "the short mission gives several legs")
                self.assertEqual(len(transfers), legs - 1)
                # Leg, the transfer goals of its gap, the next leg, ...
                kinds = []
                for k in range(legs):
                    kinds.append("leg")
                    if k < legs - 1:
                        kinds.extend(["transfer"] * transfers[k]["goals"])
                self.assertEqual([s.kind for s in steps], kinds)
                for s in steps:
                    self.assertEqual(len(s.goals), per)
                    targets = [g.target for g in s.goals]
                    self.assertEqual(
                        targets, ["yrc1000"] if per == 1 else ["gp12_1", "gp12_2"]
                    )
                    # Per-robot goals of a step have the same times.
                    times = {tuple(p.time_from_start_ns for p in g.points) for g in s.goals}
                    self.assertEqual(len(times), 1)

    def test_each_step_starts_where_the_last_ended_at_rest(self):
        for name, (plan, _) in Plans.get().items():
            with self.subTest(shape=name):
                steps = play_plan.plan_steps(play_plan.read_goals(plan))
                for a, b in zip(steps, steps[1:]):
                    self.assertLessEqual(a.end_ns, b.start_ns)
                    for ga, gb in zip(a.goals, b.goals):
                        self.assertEqual(ga.points[-1].positions, gb.points[0].positions)
                        self.assertTrue(all(v == 0.0 for v in ga.points[-1].velocities))
                        self.assertTrue(all(v == 0.0 for v in gb.points[0].velocities))

    def test_the_face_swap_holds_are_the_run_records(self):
        plan, info = Plans.get()[WHOLE[0]]
        steps = play_plan.plan_steps(play_plan.read_goals(plan))
        want = [t["hold_s"] for t in info["transfers"] if t["hold_s"] > 0]
        self.assertGreater(len(want), 0, "the embedded mission changes hemisphere")
        got = play_plan.holds(steps)
        self.assertEqual(len(got), len(want))
        for (i, wait), hold in zip(sorted(got.items()), want):
            self.assertEqual(steps[i].kind, "transfer")
            self.assertEqual(steps[i - 1].kind, "transfer")
            self.assertAlmostEqual(wait, hold, places=6)
        legs = len(info["legs"])
        self.assertEqual(
            len(steps), legs + sum(t["goals"] for t in info["transfers"])
        )

    def test_motoros2_goals_fit_its_point_limit_and_names(self):
        plan, info = Plans.get()["motoros2"]
        goals = play_plan.read_goals(plan)
        self.assertTrue(all(len(g.points) <= 200 for g in goals))
        names = tuple(f"joint_{j}" for j in range(1, 7))
        self.assertTrue(all(g.joint_names == names for g in goals))
        plan, _ = Plans.get()["combined"]
        combined = play_plan.read_goals(plan)
        self.assertTrue(all(len(g.joint_names) == 12 for g in combined))


class NoRos(unittest.TestCase):
    def test_reading_imports_no_ros_module(self):
        code = (
            "import sys; sys.path.insert(0, %r); import play_plan; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('rclpy', 'control_msgs', 'trajectory_msgs', 'builtin_interfaces', 'action_msgs')]; "
            "print(bad); sys.exit(1 if bad else 0)" % str(HERE)
        )
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def test_action_overrides(self):
        a = play_plan.parse_actions(["gp12_2=/arm2/follow_joint_trajectory"])
        self.assertEqual(a["gp12_2"], "/arm2/follow_joint_trajectory")
        self.assertEqual(a["gp12_1"], play_plan.DEFAULT_ACTIONS["gp12_1"])
        with self.assertRaises(SystemExit):
            play_plan.parse_actions(["arm=/x"])


if __name__ == "__main__":
    unittest.main()
