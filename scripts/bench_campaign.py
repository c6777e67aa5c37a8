#!/usr/bin/env python3
"""Campaign timings, measured in one run and printed as ratios (the machine is shared: compare within a run).

1. Speed-up of the fast engine with 1 and 2 Dask workers (``--cases`` sampled from the polar grid):
   both clusters stay up and ``--rounds`` alternate between them, half the cases a round, so that
   the shared host's changing load falls on both alike; the median ratio is reported.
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
    parser.add_argument("--rounds", type=int, default=4, help="alternating rounds of the 1- and 2-worker runs (default 4)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("TABLE_A", "TABLE_B"), help="compare two campaign tables instead")
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)

    from ship_msgs import rosenv

    rosenv.configure()
    from dataclasses import replace

    from ship_bridge.campaign.engines import run_fast, run_graph
    from ship_bridge.campaign.grid import Engine, load_grid
    from ship_bridge.campaign.runner import cluster_client, run_campaign

    with open("/proc/loadavg") as f:
        print(f"load average at start: {f.read().split()[:3]}")
    import numpy as np

    cases = load_grid("polar_ss5").cases()
    # a seeded sample over the whole grid (every heading, design and speed), not one corner of it
    chosen = [cases[i] for i in sorted(np.random.default_rng(0).choice(len(cases), size=min(args.cases, len(cases)), replace=False))]
    half = len(chosen) // 2
    walls: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp, \
            cluster_client(1, scratch_root=f"{tmp}/scratch") as one, cluster_client(2, scratch_root=f"{tmp}/scratch") as two:
        # both clusters stay up; rounds alternate between them so that a change of the host's load hits both alike
        for r in range(args.rounds):
            for n, client in ((1, one), (2, two)) if r % 2 == 0 else ((2, two), (1, one)):
                subset = chosen[:half] if r % 2 == 0 else chosen[half:]
                start = time.perf_counter()
                progress = run_campaign(subset, Path(tmp) / f"r{r}w{n}", client, progress=False)
                walls[n].append(time.perf_counter() - start)
                assert progress.done == len(subset), progress
            print(f"round {r + 1}: {len(subset)} cases, 1 worker {walls[1][-1]:.1f} s, 2 workers {walls[2][-1]:.1f} s, "
                  f"speed-up {walls[1][-1] / walls[2][-1]:.2f}x")
        ratios = [a / b for a, b in zip(walls[1], walls[2])]
        print(f"fast engine speed-up 2 workers vs 1: median {np.median(ratios):.2f}x over {args.rounds} rounds "
              f"(range {min(ratios):.2f}-{max(ratios):.2f}); 1 worker {np.median(walls[1]) / half:.2f} s/case")
        print(f"\nfast vs graph engine per case ({args.graph_cases} cases, {chosen[0].duration:g} s of sim time each):")
        domain = rosenv.private_domain(int(time.time()) % 97 + 3)
        for case in [c for c in chosen if c.stabilizer is not None and 1.0 < math.degrees(c.heading) < 179.0][: args.graph_cases]:
            start = time.perf_counter()
            fast = run_fast(replace(case, engine=Engine.FAST.value), Path(tmp))
            t_fast = time.perf_counter() - start
            start = time.perf_counter()
            try:
                graph = run_graph(replace(case, engine=Engine.GRAPH.value), Path(tmp), domain)
            except RuntimeError as exc:  # a graph run whose log lost states: say so, go on
                print(f"  {case.design} at {math.degrees(case.heading):g} deg: graph run failed after {time.perf_counter() - start:.1f} s: "
                      f"{str(exc)[:200]}")
                continue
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
