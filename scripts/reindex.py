#!/usr/bin/env python3
"""Make a log whole again, as ``ros2 bag reindex`` does: ``python scripts/reindex.py logs/RUN``.

A recorder killed by SIGKILL leaves its last ``.mcap`` without summary and footer: rosbags and
``ros2 bag`` refuse it. This rewrites each such file as a complete one holding its readable
prefix (every finished chunk) and rewrites ``metadata.yaml`` from the files. Bringup does the
same by itself when it sees its recorder die.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # runs from a clone without install too


def main(argv=None) -> int:
    from ship_msgs import rosenv

    rosenv.configure()
    from ship_bridge.bag import LogError, reindex

    parser = argparse.ArgumentParser(prog="reindex.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("log", type=Path, help="log directory (logs/RUN)")
    args = parser.parse_args(argv)
    try:
        kept = reindex(args.log)
    except LogError as exc:
        print(f"reindex: {exc}", file=sys.stderr)
        return 2
    for name, n in kept.items():
        print(f"{name}: {n} messages")
    print(f"{args.log / 'metadata.yaml'}: rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
