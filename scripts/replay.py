#!/usr/bin/env python3
"""Replay a ship-bridge log like ``ros2 bag play``: ``python scripts/replay.py LOG [--topics ...] [--rate R] [--loop]``.

Publishes the log's messages as recorded (raw CDR bytes, the recorded QoS) at their log times
scaled by ``--rate``, together with the log's ``/clock``. Exit code 2 with a one-line reason for a
log that is missing, empty, truncated, not ROS 2, inconsistent with its metadata.yaml, or has a
topic whose type is not installed.
"""

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # runs from a clone without install too

from ship_msgs import rosenv  # noqa: E402


def _rate(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive rate (or 'inf'), found {text}")
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="replay.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("log", type=Path, help="log directory (with metadata.yaml) or .mcap file")
    parser.add_argument("--topics", nargs="+", help="topics to publish (default: all); /clock is always added unless --no-clock")
    parser.add_argument("--rate", type=_rate, default=1.0, help="sim seconds per wall second (default 1; 'inf' = as fast as possible)")
    parser.add_argument("--loop", action="store_true", help="start over at the end until Ctrl-C")
    parser.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    parser.add_argument("--delay", type=float, default=0.5, help="wall seconds to wait for subscribers to discover the replay (default 0.5)")
    parser.add_argument("--wait-subscribers", type=int, default=0, help="start only when every topic has this many subscribers")
    parser.add_argument("--allow-truncated", action="store_true", help="replay the readable part of a truncated log (recorder killed)")
    parser.add_argument("--list", action="store_true", help="print the log's topics, types and counts and exit")
    parser.add_argument("--json", action="store_true", help="print the result (or --list) as JSON")
    args, ros_args = parser.parse_known_args(argv)

    rosenv.configure()
    from ship_bridge.bag import LogError
    from ship_bridge.replay import ReplayOptions, Replayer, describe

    try:
        if args.list:
            rows = describe(args.log, args.topics)
            print(json.dumps(rows, indent=2) if args.json else "\n".join(f"{r['topic']:32s} {r['type']:32s} {r['count']:8d}" for r in rows))
            return 0
        options = ReplayOptions(topics=tuple(args.topics) if args.topics else None, rate=args.rate, loop=args.loop,
                                clock=not args.no_clock, allow_truncated=args.allow_truncated, delay=args.delay,
                                wait_subscribers=args.wait_subscribers)
        import rclpy
        from rclpy.executors import ExternalShutdownException
        from rclpy.experimental import EventsExecutor

        rclpy.init(args=["--ros-args", *ros_args] if ros_args else None)
        try:
            replayer = Replayer(args.log, options)
            executor = EventsExecutor()
            executor.add_node(replayer.node)
            rate = "max" if math.isinf(args.rate) else f"{args.rate:g}x"
            print(f"replay: {replayer.count} messages on {sorted(replayer.publishers)} at {rate}", file=sys.stderr)
            result = replayer.run(executor)
        except (ExternalShutdownException, KeyboardInterrupt):
            return 0
        finally:
            rclpy.try_shutdown()
    except (LogError, ValueError, TimeoutError) as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    summary = {"published": result.published, "loops": result.loops, "wall_time_s": round(result.wall_time_s, 3)}
    print(json.dumps(summary) if args.json else f"replay: published {result.published} messages in {result.wall_time_s:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
