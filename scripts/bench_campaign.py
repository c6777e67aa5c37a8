#!/usr/bin/env python3
"""Campaign timings, measured in one run and printed as ratios (the machine is shared: compare within a run).

1. Speed-up of the fast engine with 1 and 2 Dask workers on the same cases (``--cases``, from the
   polar grid; the clusters' start-up is timed apart from the cases).
2. Fast engine vs graph engine, per case (``--graph-cases``, each run by both engines here, in turn).

``--compare A B`` instead checks that two campaign tables hold the same rows (inputs and metrics;
wall time and worker aside), e.g. a local run and a run on a separately started scheduler.

    python scripts/bench_campaign.py [--cases 40] [--graph-cases 2]
    python scripts/bench_campaign.py --compare logs/campaigns/a/table logs/campaigns/b/table
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

#: Columns that may differ between two runs of the same cases.
RUN_COLUMNS = ("wall_s", "worker", "campaign")


def compare(a: Path, b: Path) -> int:
    from ship_bridge.campaign.store import read_table

    rows = [{r["case_hash"]: {k: v for k, v in r.items() if k not in RUN_COLUMNS} for r in read_table(p).to_pylist()} for p in (a, b)]
    same = rows[0] == rows[1]
    print(f"{a}: {len(rows[0])} rows; {b}: {len(rows[1])} rows; same hashes: {set(rows[0]) == set(rows[1])}; "
          f"same inputs and metrics: {same}")
    for h in sorted(set(rows[0]) & set(rows[1])):
        if rows[0][h] != rows[1][h]:
            print(f"  {h} differs: " + ", ".join(f"{k} {rows[0][h][k]!r} != {rows[1][h][k]!r}" for k in rows[0][h] if rows[0][h][k] != rows[1][h].get(k)))
    return 0 if same else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=40, help="fast cases for the worker speed-up (default 40)")
    parser.add_argument("--graph-cases", type=int, default=2, help="cases run by both engines (default 2)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("TABLE_A", "TABLE_B"), help="compare two campaign tables instead")
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)

    from ship_msgs import rosenv

    rosenv.configure()
    from dataclasses import replace

    from ship_bridge.campaign.engines import Engine, run_fast, run_graph
    from ship_bridge.campaign.grid import load_grid
    from ship_bridge.campaign.runner import cluster_client, run_campaign

    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[:3]}")
    cases = load_grid("polar_ss5").cases()
    # spread over the grid (every heading, design and speed), not the first speed's cases only
    step = max(1, len(cases) // args.cases)
    chosen = cases[::step][: args.cases]
    walls = {}
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        for n in (1, 2):
            start = time.perf_counter()
            with cluster_client(n, scratch_root=f"{tmp}/scratch") as client:
                up = time.perf_counter() - start
                client.run(lambda: None)
                start = time.perf_counter()
                progress = run_campaign(chosen, Path(tmp) / f"w{n}", client, progress=False)
                walls[n] = time.perf_counter() - start
            print(f"fast engine, {n} worker(s): {progress.done} cases ({progress.failed} failed) in {walls[n]:.1f} s "
                  f"({walls[n] / len(chosen):.2f} s/case; cluster start-up {up:.1f} s)")
        print(f"speed-up 2 workers vs 1: {walls[1] / walls[2]:.2f}x")

        print(f"\nfast vs graph engine per case ({args.graph_cases} cases, {chosen[0].duration:g} s of sim time each):")
        domain = rosenv.private_domain(int(time.time()) % 97 + 3)
        for case in [c for c in chosen if c.stabilizer is not None and math.degrees(c.heading) > 1][: args.graph_cases]:
            start = time.perf_counter()
            fast = run_fast(replace(case, engine=Engine.FAST.value), Path(tmp))
            t_fast = time.perf_counter() - start
            start = time.perf_counter()
            graph = run_graph(replace(case, engine=Engine.GRAPH.value), Path(tmp), domain)
            t_graph = time.perf_counter() - start
            diff = max(float(abs(getattr(fast, k) - getattr(graph, k)).max()) for k in ("roll", "heading", "fin", "pod"))
            print(f"  {case.speed_kn:g} kn, heading {math.degrees(case.heading):g} deg, Hs {case.significant_height:g} m T0 "
                  f"{case.modal_period:g} s, {case.design}: fast {t_fast:.2f} s, graph {t_graph:.1f} s, ratio {t_graph / t_fast:.0f}x; "
                  f"largest state difference {diff:.1e} rad")
    with open("/proc/loadavg") as f:
        print(f"load average at end: {f.read().split()[:3]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
