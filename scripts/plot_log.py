#!/usr/bin/env python3
"""Figures from a ship-bridge log: ``python scripts/plot_log.py LOG --out DIR``.

Draws heading, setpoint and rudder (paper 1, Figs. 3-4) and, for logs that have them, wave
elevation, roll, heading, fin and pod angles (paper 2, Figs. 11-16, 19-22). Degrees on the axes.
"""

import argparse
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # runs from a clone without install too

from ship_msgs import rosenv  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="plot_log.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("log", type=Path, help="log directory or .mcap file")
    parser.add_argument("--out", type=Path, required=True, help="directory for the PNG files (created)")
    parser.add_argument("--dpi", type=int, default=130, help="resolution of the PNGs (default 130)")
    args = parser.parse_args(argv)
    rosenv.configure()
    from ship_bridge.bag import LogError, TruncatedLogWarning
    from ship_bridge.plotting import plot_log

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", TruncatedLogWarning)
            paths = plot_log(args.log, args.out, dpi=args.dpi)
        for w in caught:
            print(f"plot_log: warning: {w.message}", file=sys.stderr)
    except (LogError, ValueError) as exc:
        print(f"plot_log: {exc}", file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
