#!/usr/bin/env python3
"""The full fuzz of a hostile host against a live graph, and the real-time factor it leaves, measured in one run.

Runs ``tests/test_hostile.py`` with ``SHIP_BRIDGE_HOSTILE=full``: 10,000 setpoints at 1 kHz and
20,000 malformed commands at 2 kHz from outside processes against the live ore carrier at 10x real
time, every message counted and in the log, and the real-time factor per wall second of the fuzz
(at least 80 % of 10x). ``make test`` runs the same attack at a fifth of the rates; this is the
timing, which belongs here and not in a unit test (run it on an idle machine).

Prints the real-time factor line and pytest's verdict; exit status is pytest's.
"""

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    env = {**os.environ, "SHIP_BRIDGE_HOSTILE": "full"}
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", str(REPO / "tests" / "test_hostile.py")],
                          cwd=REPO, env=env, capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    for line in lines:
        if "real-time factor during the fuzz" in line or line.startswith(("FAILED", "ERROR")):
            print(line.strip(". "))
    print(lines[-1] if lines else proc.stderr[-2000:])
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
