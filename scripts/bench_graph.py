#!/usr/bin/env python3
"""Speed of the node graph in lockstep, against the bare ROS ping-pong ceiling, measured in one run.

For each benchmark scenario: the full graph through bringup (plant, controllers, recorder, each its
own process); the plant reports sim seconds, control steps and wall time of the lockstep loop, and
every node the CPU time it spent between its first and last message (``nodes/<role>.json`` in the
log), printed as CPU microseconds per step for each process. Then the ceiling: a JointState
ping-pong between two processes with EventsExecutor and the contract's QoS (one round trip is the
least a lockstep step can cost: state out, command back). Prints real-time factors, steps per
second and the ratio graph steps/s : ping-pong round trips/s, and the plant model's own cost per
step (``vessel.step`` + ``joint_state`` in this process, fast path against the reference RK4).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from ship_msgs import rosenv  # noqa: E402



@dataclass(frozen=True)
class Benchmark:
    """One measured graph: the vessel, its scenario and the issue's target real-time factor [sim s / wall s]."""

    vessel: str
    scenario: str
    target_rtf: float


#: The graphs measured (one registry, extended when a vessel or a graph is added).
BENCHMARKS = {
    "ore_carrier": Benchmark("ore_carrier", "course_change_30", 100.0),
    "cruise_ship": Benchmark("cruise_ship", "cruise_ss5", 50.0),
    "cruise_bridge": Benchmark("cruise_ship", "cruise_bridge_ss5", 50.0),  # autopilot + roll stabilizer
}

PONG = textwrap.dedent("""
    import sys, rclpy
    from rclpy.experimental import EventsExecutor
    sys.path.insert(0, sys.argv[1])
    from ship_msgs import rosenv
    rosenv.configure()
    from ship_msgs import topics as T
    from ship_runtime.process import spin
    rclpy.init()
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(T.STATE.msg_class, "/bench/pong", T.STATE.qos.to_rclpy())
    node.create_subscription(T.STATE.msg_class, "/bench/ping", pub.publish, T.STATE.qos.subscriber())
    ex = EventsExecutor()
    ex.add_node(node)
    try:
        spin(ex)
    finally:
        rclpy.try_shutdown()
""")


def ping_pong(round_trips: int, warmup: int = 200) -> dict:
    """Round trips per second of a JointState between this process and a child (EventsExecutor)."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    from ship_msgs import convert as C
    from ship_msgs import topics as T

    child = subprocess.Popen([sys.executable, "-c", PONG, str(REPO / "src")], env=dict(os.environ))
    rclpy.init()
    try:
        node = rclpy.create_node("bench_ping")
        pub = node.create_publisher(T.STATE.msg_class, "/bench/ping", T.STATE.qos.to_rclpy())
        rtts: list[float] = []
        state = {"k": 0, "sent": 0.0}
        msg = C.joint_state(0, ["yaw", "rudder"], [0.1, 0.0], [0.0, 0.0])

        def send():
            state["sent"] = time.perf_counter()
            pub.publish(msg)

        def on_pong(_):
            rtts.append(time.perf_counter() - state["sent"])
            state["k"] += 1
            if state["k"] < warmup + round_trips:
                send()

        sub = node.create_subscription(T.STATE.msg_class, "/bench/pong", on_pong, T.STATE.qos.subscriber())
        ex = EventsExecutor()
        ex.add_node(node)
        end = time.monotonic() + 30
        while (pub.get_subscription_count() == 0 or sub.get_publisher_count() == 0) and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        t_settle = time.monotonic() + 0.5
        while time.monotonic() < t_settle:
            ex.spin_once(timeout_sec=0.05)
        send()
        end = time.monotonic() + 60
        while state["k"] < warmup + round_trips and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.5)
        measured = rtts[warmup:]
        total = sum(measured)
        return {"round_trips": len(measured), "round_trips_per_s": len(measured) / total if total else None,
                "median_rtt_us": statistics.median(measured) * 1e6 if measured else None}
    finally:
        rclpy.try_shutdown()
        child.terminate()
        child.wait(timeout=10)


def graph_run(scenario: str) -> dict:
    """One lockstep bringup run: the plant's timing of the lockstep loop and each node's CPU per step [us]."""
    from ship_bridge.run import run_scenario

    with tempfile.TemporaryDirectory(prefix="bench-graph-") as tmp:
        summary = run_scenario(scenario, log_dir=tmp).check().summary
    plant = summary["plant"]
    steps = plant["steps"]
    cpu = {}
    for role, stats in summary["nodes"].items():
        c = (stats or {}).get("cpu") or {}
        if c.get("cpu_us_per_message"):
            cpu[role] = c["cpu_us_per_message"] * c["messages"] / max(steps, 1)
    return {"scenario": scenario, "steps": steps, "sim_time_s": plant["sim_time_s"], "wall_time_s": plant["wall_time_s"],
            "real_time_factor": plant["real_time_factor"], "steps_per_s": steps / plant["wall_time_s"],
            "controller_timeouts": plant["controller_timeouts"], "cpu_us_per_step": cpu,
            "messages_per_step": {r: (s or {}).get("cpu", {}).get("messages", 0) / max(steps, 1) for r, s in summary["nodes"].items()}}


def model_cost(scenario: str, steps: int) -> dict:
    """Wall time per control step of the plant's model alone: ``vessel.step`` + ``joint_state`` [us].

    Also the reference RK4 step (``step_reference``) on the same loop, for the speed-up.
    """
    import numpy as np

    from ship_sim.scenario import load_scenario
    from ship_sim.vessel import load_vessel

    sc = load_scenario(scenario)
    vessel = load_vessel(sc.vessel, sc.vessel_context())
    u = np.full(len(vessel.command_names), 0.05)
    dt = vessel.sample_period
    reference = getattr(vessel, "step_reference", None)
    if reference is None:  # the ore carrier's reference is the module function
        from ship_sim import ore_carrier as oc

        def reference(t, x, u):
            return oc.step_reference(t, x, u[0], vessel.r_d(t), vessel.params)

    out = {}
    for name, step in (("fast", vessel.step), ("reference", reference)):
        x = vessel.initial_state(0.0)
        step(0.0, x, u)  # build caches outside the timing
        t0 = time.perf_counter()
        for k in range(steps):
            vessel.joint_state(k * dt, x)
            x = step(k * dt, x, u)
        out[f"{name}_us"] = (time.perf_counter() - t0) / steps * 1e6
    out["speedup"] = out["reference_us"] / out["fast_us"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bench_graph.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--graphs", nargs="+", default=list(BENCHMARKS),
                        help=f"graphs to run (default all: {' '.join(BENCHMARKS)})")
    parser.add_argument("--repeat", type=int, default=3, help="bringup runs per graph, each between two ping-pongs; medians are "
                        "reported (default 3)")
    parser.add_argument("--round-trips", type=int, default=1500, help="round trips of each ping-pong (default 1500)")
    parser.add_argument("--model-steps", type=int, default=1000,
                        help="steps of the in-process model timing per graph, 0 to skip (default 1000)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)
    rosenv.configure()
    unknown = [g for g in args.graphs if g not in BENCHMARKS]
    if unknown:
        parser.error(f"no benchmark named {unknown}; known: {list(BENCHMARKS)}")
    if args.repeat < 1:
        parser.error(f"--repeat: expected at least 1 run, found {args.repeat}")

    # The machine's speed drifts (shared cores): each graph run is bracketed by a ping-pong before and
    # after it, and its ratio taken against their mean.
    pings = []
    graphs = {}
    for name in args.graphs:
        bench = BENCHMARKS[name]
        runs, ratios = [], []
        for _ in range(args.repeat):
            before = ping_pong(args.round_trips)["round_trips_per_s"]
            run = graph_run(bench.scenario)
            after = ping_pong(args.round_trips)["round_trips_per_s"]
            pings += [before, after]
            runs.append(run)
            ratios.append(run["steps_per_s"] / ((before + after) / 2))
        rtf = [r["real_time_factor"] for r in runs]
        sps = [r["steps_per_s"] for r in runs]
        roles = sorted({r for run in runs for r in run["cpu_us_per_step"]})
        g = {"vessel": bench.vessel, "scenario": bench.scenario, "steps": runs[0]["steps"], "target_rtf": bench.target_rtf,
             "real_time_factor": statistics.median(rtf), "steps_per_s": statistics.median(sps),
             "real_time_factor_runs": rtf, "controller_timeouts": [r["controller_timeouts"] for r in runs],
             "ratio_to_ping_pong": statistics.median(ratios), "ratio_runs": ratios,
             "cpu_us_per_step": {r: statistics.median(run["cpu_us_per_step"].get(r, 0.0) for run in runs) for r in roles},
             "recorder_messages_per_step": runs[0]["messages_per_step"].get("recorder")}
        if args.model_steps > 0:
            g["model"] = model_cost(bench.scenario, args.model_steps)
            g["model_share_of_step"] = g["model"]["fast_us"] * 1e-6 * g["steps_per_s"]
        graphs[name] = g
    pp = {"round_trips_per_s": statistics.median(pings), "runs": pings}
    result = {"ping_pong": pp, "graphs": graphs, "cpus": os.cpu_count(), "load_average": os.getloadavg()}
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"ping-pong (2 processes, JointState, EventsExecutor, the contract's QoS): median {pp['round_trips_per_s']:.0f} "
          f"round trips/s over {len(pings)} runs ({min(pings):.0f}-{max(pings):.0f})  "
          f"[load average {result['load_average'][0]:.2f} on {result['cpus']} CPUs]")
    print(f"{'graph':14s} {'scenario':18s} {'steps':>6s} {'RTF':>7s} {'target':>7s} {'steps/s':>8s} {'graph/ping-pong':>16s}"
          f" {'model us/step':>14s} {'vs RK4 ref':>10s}")
    for name, g in graphs.items():
        runs = "" if len(g["ratio_runs"]) == 1 else "  ratios " + " ".join(f"{r:.2f}" for r in g["ratio_runs"])
        model = f"{g['model']['fast_us']:14.1f} {g['model']['speedup']:9.1f}x" if "model" in g else ""
        print(f"{name:14s} {g['scenario']:18s} {g['steps']:6d} {g['real_time_factor']:6.0f}x {g['target_rtf']:6.0f}x "
              f"{g['steps_per_s']:8.0f} {g['ratio_to_ping_pong']:15.2f}x {model}{runs}")
    print("\nCPU per lockstep step, per process [us] (between each node's first and last message; the recorder's "
          "messages per step in brackets):")
    for name, g in graphs.items():
        parts = [f"{r} {us:5.0f}" + (f" ({g['recorder_messages_per_step']:.1f} msg)" if r == "recorder" else "")
                 for r, us in g["cpu_us_per_step"].items()]
        total = sum(g["cpu_us_per_step"].values())
        print(f"  {name:14s} " + "  ".join(parts) + f"  | total {total:5.0f} us on {os.cpu_count()} CPUs; wall {1e6 / g['steps_per_s']:5.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
