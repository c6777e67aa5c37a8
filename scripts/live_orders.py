#!/usr/bin/env python3
"""One-shot course orders against fresh live bridges, the way a user gives them (issue 13's must-show).

For each of ``--graphs`` fresh live graphs (``bringup.py --live --vessel V``, the sea by ``--sea``),
after ``--after`` seconds of sim time, an outside process orders ``--course`` once, as
``ros2 topic pub --once /bridge/course_setpoint std_msgs/msg/Float64 "{data: C}"`` does with its
default wait: it creates a publisher, waits for one matching subscriber, publishes once, lingers
0.1 s and leaves (``--cli`` runs the real ``ros2`` command line instead, if it is on PATH). The
graph then sails ``--sail`` s; the summary's course change (from the log) says whether the order
was steered and how the turn went against paper 1's constraints.

    python scripts/live_orders.py --graphs 20                 # cruise ship, sea state 5, course 045
    python scripts/live_orders.py --graphs 3 --after 3600     # orders into graphs that have sailed an hour
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

#: What ``ros2 topic pub --once`` does, in plain rclpy (ros2cli's defaults: reliable, volatile, depth 10; wait for
#: one matching subscriber; keep-alive 0.1 s).
ONE_SHOT = """
import sys, time, rclpy
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64
rclpy.init()
try:
    node = rclpy.create_node("ros2cli_like_pub")
    pub = node.create_publisher(Float64, "/bridge/course_setpoint", QoSProfile(depth=10))
    while pub.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    pub.publish(Float64(data=float(sys.argv[1])))
    time.sleep(0.1)
finally:
    rclpy.try_shutdown()
"""


def order(course: float, cli: bool, env: dict) -> None:
    if cli:
        cmd = ["ros2", "topic", "pub", "--once", "/bridge/course_setpoint", "std_msgs/msg/Float64", f"{{data: {course}}}"]
    else:
        cmd = [sys.executable, "-c", ONE_SHOT, str(course)]
    subprocess.run(cmd, env=env, check=True, capture_output=True, timeout=120)


def sim_time_watcher(env: dict) -> subprocess.Popen:
    """A process printing the graph's sim time [s] once a wall second (the script itself stays ROS-free)."""
    code = """
import sys, time, rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("live_orders_clock")
t = [0.0]
node.create_subscription(JointState, "/ship/state", lambda m: t.__setitem__(0, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9), 10)
next_print = time.monotonic()
while rclpy.ok():
    rclpy.spin_once(node, timeout_sec=0.05)
    if time.monotonic() >= next_print:
        print(t[0], flush=True)
        next_print += 0.2
"""
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)


def wait_sim(watch: subprocess.Popen, until: float, timeout: float) -> float:
    """Read the watcher's sim time [s] until it reaches ``until`` (at least one reading); returns it."""
    end = time.monotonic() + timeout
    t = -1.0
    while (t < until or t < 0) and time.monotonic() < end:
        line = watch.stdout.readline()
        if not line:
            break
        t = float(line)
    if t < until:
        raise RuntimeError(f"the graph reached only t={t:.1f} s of sim time, expected {until:.1f} s")
    return t


def _s(seconds) -> str:
    """A time of the summary (null or inf: not reached before the graph stopped)."""
    return "not reached" if seconds is None or seconds == float("inf") else f"{seconds:.1f} s"


def main(argv=None) -> int:
    from ship_bridge.run import LiveGraph
    from ship_msgs.rosenv import configure, private_domain

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--graphs", type=int, default=20, help="fresh graphs, one order each (default 20)")
    parser.add_argument("--vessel", default="cruise_ship")
    parser.add_argument("--sea", default="ss5", help="bringup --sea (cruise ship; default ss5)")
    parser.add_argument("--course", type=float, default=45.0, help="the order [deg] (default 045)")
    parser.add_argument("--after", type=float, default=1.0, help="sim s the graph sails before the order (default 1)")
    parser.add_argument("--sail", type=float, default=250.0, help="sim s after the order before the graph is stopped (default 250)")
    parser.add_argument("--rtf", type=float, default=20.0, help="real-time factor (default 20)")
    parser.add_argument("--cli", action="store_true", help="order with the real `ros2 topic pub --once` (ros2 on PATH)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the first graph's sea; graph i sails seed + i (default 1)")
    parser.add_argument("--keep", type=Path, help="keep every graph's log under this directory (default: a temporary one)")
    args = parser.parse_args(argv)
    if args.cli and shutil.which("ros2") is None:
        parser.error("--cli: no ros2 on PATH")
    env = configure(dict(os.environ))
    env["ROS_DOMAIN_ID"] = str(private_domain(os.getpid()))
    extra = ["--sea", args.sea] if args.vessel == "cruise_ship" else []
    rows = []
    with tempfile.TemporaryDirectory(prefix="orders-") as tmp:
        logs = args.keep or Path(tmp)
        for i in range(args.graphs):
            wall0 = time.monotonic()
            graph = LiveGraph(log_dir=logs / f"g{i}", vessel=args.vessel, seed=args.seed + i, rtf=args.rtf, extra=extra, env=env).start()
            watch = sim_time_watcher(env)
            try:
                wait_sim(watch, args.after, 60 + args.after / args.rtf * 3)
                order(args.course, args.cli, env)
                t_order = wait_sim(watch, 0.0, 5)
                wait_sim(watch, t_order + args.sail, 30 + args.sail / args.rtf * 3)
            finally:
                watch.kill()
                result = graph.stop(timeout=60)
            changes = [c for c in (result.summary or {}).get("course_changes", []) if abs(c["change_deg"]) > 1e-6]
            taken = len(changes) == 1 and abs(changes[0]["to_deg"] - args.course % 360) < 1e-6
            c = changes[0] if taken else {}
            rows.append((taken, c))
            plant = (result.summary or {}).get("plant") or {}
            print(f"graph {i + 1:2d} (seed {args.seed + i}): order at t={t_order:6.1f} s {'steered' if taken else 'LOST'}"
                  + (f"; overshoot {c['overshoot_deg']:.2f} deg, rise {_s(c['rise_time_s'])}, settling {_s(c['settling_time_s'])}"
                     if taken else "")
                  + f"; real-time factor {plant.get('real_time_factor') or 0:.1f} of {args.rtf:g}, {time.monotonic() - wall0:.0f} s wall",
                  flush=True)
    steered = [c for ok, c in rows if ok]
    print(f"\n{len(steered)}/{len(rows)} orders steered ({'ros2 topic pub --once' if args.cli else 'an rclpy process doing what it does'}, "
          f"default wait, after {args.after:g} s)")
    if steered:
        inf = float("inf")
        worst = {k: max(inf if c[k] is None else c[k] for c in steered) for k in ("overshoot_deg", "rise_time_s", "settling_time_s")}
        change = abs(steered[0]["change_deg"])
        print(f"worst turn: overshoot {worst['overshoot_deg']:.2f} deg (0.5 allowed), rise {_s(worst['rise_time_s'])} "
              f"(paper 1: 100 s for its 30 deg step, {100 * change / 30:.0f} s at the same mean rate for {change:g} deg), "
              f"settling {_s(worst['settling_time_s'])} (paper 1: 240 s)")
    return 0 if len(steered) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
