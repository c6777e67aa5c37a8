#!/usr/bin/env python3
"""Run a campaign grid on Dask: ``python scripts/campaign.py GRID.yaml [--workers N | --scheduler tcp://host:8786]``.

See :mod:`ship_bridge.campaign.cli` and docs/campaigns.md; ``--help`` lists the options.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


def main() -> int:
    from ship_msgs import rosenv

    rosenv.configure()
    from ship_bridge.campaign.cli import main as campaign_main

    return campaign_main(sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
