#!/usr/bin/env python3
"""Play a raffaello-map plan to the robot controllers: send its goals in plan order as
control_msgs/action/FollowJointTrajectory goals, wait for each result, stop at the first
failure.

Two parts:

* ``read_goals(path)`` and ``plan_steps(goals)`` read the plan (an MCAP file) with the
  ``mcap`` and ``mcap-ros2-support`` packages only, no ROS: every goal of the plan's goal
  topics in log order, grouped into the steps a controller plays one after the other (a leg's
  goal, the transfer goal(s) of the gap after it, the next leg's goal, ...). Per-robot goals
  of one step start at the same plan time and are sent together.
* ``play(steps, actions)`` sends them with rclpy (imported there, not at module level).

    pip install mcap mcap-ros2-support
    python3 scripts/play_plan.py raffaello-plan.mcap --dry-run
    python3 scripts/play_plan.py raffaello-plan.mcap [--action gp12_1=/ns/follow_joint_trajectory ...]

The ROS part is not tested by the project (no ROS 2 on its CI); the plan-reading part is
(scripts/test_play_plan.py).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

# Goal topics of a plan: topic -> (kind, target). The target names the action that plays it.
GOAL_TOPICS: Dict[str, Tuple[str, str]] = {
    "/gp12_1/joint_trajectory": ("leg", "gp12_1"),
    "/gp12_2/joint_trajectory": ("leg", "gp12_2"),
    "/yrc1000/joint_trajectory": ("leg", "yrc1000"),
    "/gp12_1/transfer_trajectory": ("transfer", "gp12_1"),
    "/gp12_2/transfer_trajectory": ("transfer", "gp12_2"),
    "/yrc1000/transfer_trajectory": ("transfer", "yrc1000"),
}

# Default action per target: each arm's MotoROS2 (or JTC) in its own namespace, and the one
# YRC1000 that drives both arms as two groups (combined goals).
DEFAULT_ACTIONS: Dict[str, str] = {
    "gp12_1": "/gp12_1/follow_joint_trajectory",
    "gp12_2": "/gp12_2/follow_joint_trajectory",
    "yrc1000": "/follow_joint_trajectory",
}


@dataclass(frozen=True)
class Point:
    """One trajectory point: positions (rad), velocities (rad/s), time from the goal's start."""

    positions: Tuple[float, ...]
    velocities: Tuple[float, ...]
    time_from_start_ns: int


@dataclass(frozen=True)
class Goal:
    """One JointTrajectory goal of the plan, as written."""

    topic: str
    kind: str  # "leg" or "transfer"
    target: str  # "gp12_1", "gp12_2" or "yrc1000"
    start_ns: int  # plan time the goal starts at (its log time)
    joint_names: Tuple[str, ...]
    points: Tuple[Point, ...]

    @property
    def end_ns(self) -> int:
        """Plan time of the goal's last point."""
        return self.start_ns + (self.points[-1].time_from_start_ns if self.points else 0)


@dataclass(frozen=True)
class Step:
    """Goals played together: the per-robot goals of one leg or transfer part, or one
    combined goal."""

    kind: str
    start_ns: int
    goals: Tuple[Goal, ...]

    @property
    def end_ns(self) -> int:
        return max(g.end_ns for g in self.goals)


def _nanos(d) -> int:
    return int(d.sec) * 1_000_000_000 + int(d.nanosec)


def read_goals(path: str) -> List[Goal]:
    """Every goal of the plan at ``path``, in log order (at equal times, in the order of the
    file: GP12_1 before GP12_2)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: List[Tuple[int, int, Goal]] = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages(
            topics=list(GOAL_TOPICS), log_time_order=True
        ):
            kind, target = GOAL_TOPICS[channel.topic]
            points = tuple(
                Point(
                    positions=tuple(float(x) for x in p.positions),
                    velocities=tuple(float(x) for x in p.velocities),
                    time_from_start_ns=_nanos(p.time_from_start),
                )
                for p in msg.points
            )
            goal = Goal(
                topic=channel.topic,
                kind=kind,
                target=target,
                start_ns=int(message.log_time),
                joint_names=tuple(msg.joint_names),
                points=points,
            )
            out.append((goal.start_ns, len(out), goal))
    out.sort(key=lambda x: (x[0], x[1]))
    return [g for _, _, g in out]


def plan_steps(goals: Iterable[Goal]) -> List[Step]:
    """The goals grouped into steps: goals of one kind that start at the same plan time."""
    steps: List[Step] = []
    for g in goals:
        last = steps[-1] if steps else None
        if last is not None and last.kind == g.kind and last.start_ns == g.start_ns:
            steps[-1] = Step(last.kind, last.start_ns, last.goals + (g,))
        else:
            steps.append(Step(g.kind, g.start_ns, (g,)))
    return steps


def holds(steps: Sequence[Step]) -> Dict[int, float]:
    """Step index -> seconds between the end of the step before it and its start: the
    face-swap holds between two goals of a transfer (MotoROS2); the other steps join."""
    return {
        i: (steps[i].start_ns - steps[i - 1].end_ns) * 1e-9
        for i in range(1, len(steps))
        if steps[i].start_ns > steps[i - 1].end_ns
    }


def describe(i: int, n: int, step: Step) -> str:
    """One progress line for step ``i`` of ``n``."""
    g = step.goals[0]
    dur = (step.end_ns - step.start_ns) * 1e-9
    targets = "+".join(x.target for x in step.goals)
    return (
        f"step {i + 1}/{n}: {step.kind} at {step.start_ns * 1e-9:.3f} s, {dur:.1f} s, "
        f"{len(g.points)} points, to {targets}"
    )


def _to_msg(goal: Goal):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    t = JointTrajectory()
    t.joint_names = list(goal.joint_names)
    for p in goal.points:
        q = JointTrajectoryPoint()
        q.positions = list(p.positions)
        q.velocities = list(p.velocities)
        q.time_from_start = Duration(
            sec=p.time_from_start_ns // 1_000_000_000,
            nanosec=p.time_from_start_ns % 1_000_000_000,
        )
        t.points.append(q)
    # header.stamp stays 0: play on receipt.
    return t


def play(
    steps: Sequence[Step],
    actions: Dict[str, str],
    from_step: int = 0,
    server_timeout_s: float = 10.0,
    confirm=input,
) -> int:
    """Send ``steps[from_step:]`` in order; 0 when every goal succeeded, 1 at the first
    failure (said on stderr), 2 without ROS 2."""
    try:
        import rclpy
        from action_msgs.msg import GoalStatus
        from control_msgs.action import FollowJointTrajectory
        from rclpy.action import ActionClient
    except ImportError as e:
        print(
            f"error: {e}: source a ROS 2 setup with control_msgs (or use --dry-run)",
            file=sys.stderr,
        )
        return 2

    rclpy.init()
    node = rclpy.create_node("raffaello_play_plan")
    try:
        targets = sorted({g.target for s in steps for g in s.goals})
        clients = {}
        for t in targets:
            name = actions[t]
            c = ActionClient(node, FollowJointTrajectory, name)
            if not c.wait_for_server(timeout_sec=server_timeout_s):
                print(f"error: no action server {name} (for {t})", file=sys.stderr)
                return 1
            clients[t] = c
        n = len(steps)
        waits = holds(steps)
        for i in range(from_step, n):
            step = steps[i]
            if i in waits:
                confirm(
                    f"hold of {waits[i]:.1f} s before step {i + 1} (swap the mock-up face "
                    "now); press Enter to go on "
                )
            print(describe(i, n, step), flush=True)
            sent = []
            for g in step.goals:
                goal = FollowJointTrajectory.Goal()
                goal.trajectory = _to_msg(g)
                sent.append((g, clients[g.target].send_goal_async(goal)))
            handles = []
            for g, fut in sent:
                rclpy.spin_until_future_complete(node, fut)
                h = fut.result()
                if h is None or not h.accepted:
                    print(f"error: step {i + 1}: {g.target} refused the goal", file=sys.stderr)
                    return 1
                handles.append((g, h))
            for g, h in handles:
                fut = h.get_result_async()
                rclpy.spin_until_future_complete(node, fut)
                r = fut.result()
                code = r.result.error_code if r is not None else None
                if r is None or r.status != GoalStatus.STATUS_SUCCEEDED or code != 0:
                    msg = r.result.error_string if r is not None else "no result"
                    print(
                        f"error: step {i + 1}: {g.target} failed (error_code {code}: {msg})",
                        file=sys.stderr,
                    )
                    return 1
        print(f"done: {n - from_step} steps played")
        return 0
    finally:
        node.destroy_node()
        rclpy.shutdown()


def parse_actions(items: Optional[Sequence[str]]) -> Dict[str, str]:
    """``TARGET=ACTION`` overrides over the defaults."""
    actions = dict(DEFAULT_ACTIONS)
    for item in items or []:
        target, sep, name = item.partition("=")
        if not sep or target not in DEFAULT_ACTIONS or not name:
            raise SystemExit(
                f"error: --action {item!r}: give TARGET=ACTION, TARGET one of "
                f"{', '.join(DEFAULT_ACTIONS)}"
            )
        actions[target] = name
    return actions


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("plan", help="the plan, an MCAP file written by raffaello-map map")
    ap.add_argument(
        "--action",
        action="append",
        metavar="TARGET=ACTION",
        help="action name of gp12_1, gp12_2 or yrc1000 (defaults: "
        + ", ".join(f"{k}={v}" for k, v in DEFAULT_ACTIONS.items())
        + ")",
    )
    ap.add_argument("--from-step", type=int, default=1, help="first step to send (1-based)")
    ap.add_argument("--dry-run", action="store_true", help="list the steps; no ROS needed")
    args = ap.parse_args(argv)
    actions = parse_actions(args.action)
    steps = plan_steps(read_goals(args.plan))
    if not steps:
        print(f"error: {args.plan}: no goals", file=sys.stderr)
        return 1
    if not 1 <= args.from_step <= len(steps):
        print(f"error: --from-step {args.from_step}: the plan has {len(steps)} steps", file=sys.stderr)
        return 2
    if args.dry_run:
        waits = holds(steps)
        try:
            for i, s in enumerate(steps):
                if i in waits:
                    print(f"hold of {waits[i]:.1f} s (swap the mock-up face; the script waits)")
                print(describe(i, len(steps), s))
        except BrokenPipeError:
            pass
        return 0
    return play(steps, actions, from_step=args.from_step - 1)


if __name__ == "__main__":
    sys.exit(main())
