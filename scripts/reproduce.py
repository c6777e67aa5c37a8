#!/usr/bin/env python3
"""Reproduce the papers' results: ``python scripts/reproduce.py {autopilot,plant,roll,bridge} [options]``.

- ``autopilot``: paper 1's table and Figs. 3-4 (RCGA-tuned PD autopilot), :mod:`ship_bridge.reproduce.autopilot`.
- ``plant``: paper 2's cruise ship: hydrodynamics, free decay, RAO, actuator steps, :mod:`ship_bridge.reproduce.plant`.
- ``roll``: paper 2's Tables 3-5 and Figs. 11-22 (LQR / FW-LQR), :mod:`ship_bridge.reproduce.roll`.
- ``bridge``: autopilot and stabilizer together through the real node graph, :mod:`ship_bridge.reproduce.bridge`.
- ``fidelity``: paper 2's physics figures and what moves its tables (linear loop), :mod:`ship_bridge.reproduce.fidelity`.
- ``track``: track control (ILOS against plain LOS) on both vessels through the node graph, :mod:`ship_bridge.reproduce.track`.

Each command has ``--help``. ``roll`` and ``bridge`` run their cases on the campaign runner's Dask cluster
(:mod:`ship_bridge.campaign.runner`): ``--workers N`` local worker processes (default 2) or ``--scheduler tcp://host:8786``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


import importlib

#: Subcommand -> module whose ``main(argv)`` runs it.
COMMANDS = {
    "autopilot": "ship_bridge.reproduce.autopilot",
    "plant": "ship_bridge.reproduce.plant",
    "roll": "ship_bridge.reproduce.roll",
    "bridge": "ship_bridge.reproduce.bridge",
    "fidelity": "ship_bridge.reproduce.fidelity",
    "track": "ship_bridge.reproduce.track",
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        print(f"usage: reproduce.py {{{','.join(COMMANDS)}}} [options]  (each command has --help)", file=sys.stderr)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    from ship_msgs import rosenv

    rosenv.configure()
    return importlib.import_module(COMMANDS[argv[0]]).main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
