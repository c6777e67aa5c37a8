"""``scripts/campaign.py GRID.yaml``: run a campaign grid on Dask, append its table, draw its polars.

The table (one Parquet part file per case) grows as cases finish; run the same command again after
an interruption and only the cases without a row run. ``--scheduler tcp://host:8786`` uses a
running Dask cluster instead of a local one (docs/campaigns.md).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence

from ship_bridge.campaign.grid import Engine, load_grid


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``scripts/campaign.py``."""
    from ship_base.config import ConfigError

    parser = argparse.ArgumentParser(prog="campaign.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("grid", help="campaign grid: a YAML path or a name in config/campaigns")
    parser.add_argument("--out", type=Path, help="output folder (default logs/campaigns/<name>): table/ (Parquet), polar PNGs, polar.csv")
    parser.add_argument("--engine", choices=[e.value for e in Engine], help="override the grid's engine")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the local cluster (default 2)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786): use its workers instead")
    parser.add_argument("--scratch", help="root of the workers' scratch directories (default: the system's temporary directory)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-figures", action="store_true", help="table only, no polar PNGs")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, found {args.workers}")
    try:
        grid = load_grid(args.grid)
    except ConfigError as exc:
        parser.error(str(exc))
    if args.engine is not None:
        grid = replace(grid, engine=args.engine)
    out = args.out or Path("logs/campaigns") / grid.name
    out.mkdir(parents=True, exist_ok=True)
    cases = grid.cases()

    from ship_bridge.campaign.polar import figure_polars, polar_table, write_polar_csv
    from ship_bridge.campaign.runner import cluster_client, run_campaign
    from ship_bridge.campaign.store import read_table

    from ship_bridge.campaign.store import done_hashes

    start = time.perf_counter()
    try:
        with cluster_client(args.workers, args.scheduler, args.scratch) as client:
            n_workers = len(client.scheduler_info()["workers"])
            progress = run_campaign(cases, out / "table", client, progress=not args.no_progress)
    except KeyboardInterrupt:
        have = len(done_hashes(out / "table") & {c.hash for c in cases})
        print(f"\n{grid.name}: interrupted after {time.perf_counter() - start:.1f} s; {have} of {len(cases)} cases in the table "
              f"{out / 'table'}; the same command resumes")
        return 130
    wall = time.perf_counter() - start
    print(f"{grid.name}: {progress.total} cases, {progress.skipped} already in the table, {progress.done} run, {progress.failed} failed, "
          f"{progress.left} left; {wall:.1f} s on {n_workers} worker(s); table {out / 'table'}")
    rows = polar_table(read_table(out / "table"))
    if rows:
        print(f"polar table {write_polar_csv(rows, out / 'polar.csv')}")
        if not args.no_figures:
            for p in figure_polars(rows, out, grid.name):
                print(f"polar figure {p}")
    return 1 if progress.failed else 0
