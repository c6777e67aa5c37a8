#!/usr/bin/env python3
"""Benchmark the RCGA (paper-faithful and improved) against scipy's differential evolution and CMA-ES.

Same objective (paper 1 eq. 9, energy, 0 -> 30 deg), same budget of objective evaluations
(population 50 x (generations + 1)) for each optimiser, several seeds. DE and CMA-ES search the
paper's box 0..20000 in (kp, kd); ``RCGA-paper`` is the RCGA as published (same box, eq. 6
fitness), ``RCGA`` the improved variant (same operators and settings, genes (log10(1+kd),
log10(kd/kp)) within the same box, rank fitness on the same F), see ``ship_autopilot.tuning.VARIANTS``.
Prints best F per method and seed, each RCGA's ratio to the better of DE and CMA-ES, and the
speed-up of vectorised population evaluation over one-candidate-at-a-time evaluation.

Then the compiled closed loop (``ship_autopilot.compiled``) against its numpy reference
(``compiled=False``), measured in the same run: a full improved-RCGA run (population x
generations, seed 0) timed ``--compiled-runs`` times on the compiled path after a warm-up call
(which loads the kernels from the disk cache, or compiles them once), beside
``--reference-runs`` runs of the reference; the ratio of the medians, and whether the best gains
and F agree to 1e-6 relative (and bit for bit).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ship_autopilot import compiled, rcga, tuning  # noqa: E402
from ship_autopilot.closed_loop import simulate_stepwise  # noqa: E402
from ship_autopilot.objective import TuningProblem, evaluate  # noqa: E402
from ship_sim.vessel import load_vessel  # noqa: E402


class Counted:
    """Objective wrapper counting evaluated members."""

    def __init__(self, f):
        self.f = f
        self.n = 0

    def __call__(self, pop: np.ndarray) -> np.ndarray:
        pop = np.atleast_2d(pop)
        self.n += pop.shape[0]
        return self.f(pop)


def _rcga(variant: str):
    def run(obj: Counted, seed: int, population: int, generations: int) -> tuple[float, np.ndarray]:
        v = tuning.VARIANTS[variant]
        coding = tuning.CODINGS[v.coding]
        config = dataclasses.replace(v.config, population=population, generations=generations)
        r = rcga.minimize(lambda pop: obj(np.column_stack(coding.decode(pop))), coding.lower, coding.upper, np.random.default_rng(seed), config)
        return r.F, np.concatenate(coding.decode(r.x[None, :]))

    return run


def run_de(obj: Counted, seed: int, population: int, generations: int) -> tuple[float, np.ndarray]:
    from scipy.optimize import differential_evolution

    lo, hi = tuning.BOUNDS
    # popsize is a multiplier of the dimension: 2 genes x 25 = 50 members; maxiter generations
    res = differential_evolution(
        lambda X: obj(np.asarray(X).T), list(zip(lo, hi)), popsize=population // 2, maxiter=generations,
        seed=seed, polish=False, vectorized=True, updating="deferred", tol=0.0,
    )
    return float(res.fun), res.x


def run_cma(obj: Counted, seed: int, population: int, generations: int) -> tuple[float, np.ndarray]:
    import cma

    lo, hi = tuning.BOUNDS
    rng = np.random.default_rng(seed)
    x0 = lo + rng.random(lo.size) * (hi - lo)
    budget = population * (generations + 1)
    es = cma.CMAEvolutionStrategy(x0, 0.3 * float(np.max(hi - lo)), {"bounds": [lo.tolist(), hi.tolist()], "popsize": population, "seed": seed + 1, "verbose": -9, "maxfevals": budget, "tolfun": 0, "tolx": 0, "tolfunhist": 0, "tolstagnation": 10**9})
    best_F, best_x = np.inf, x0
    while obj.n + population <= budget and not es.stop():
        X = np.array(es.ask())
        F = obj(X)
        es.tell(list(X), F.tolist())
        i = int(np.argmin(F))
        if F[i] < best_F:
            best_F, best_x = float(F[i]), X[i]
    return best_F, best_x


def bench_compiled(problem: TuningProblem, population: int, generations: int, runs: int, reference_runs: int, seed: int = 0) -> dict:
    """Full RCGA runs (improved variant) on the compiled path and on the numpy reference, in this process."""
    load_start = os.getloadavg()
    t0 = time.perf_counter()
    evaluate(problem, np.array([10.0, 20.0]), np.array([400.0, 800.0]))  # first call: kernels from the disk cache, or compiled
    first_call = time.perf_counter() - t0
    cache = cache_info()

    def timed(flag: bool) -> tuple[float, float, tuning.TuningResult]:
        t0, c0 = time.perf_counter(), time.process_time()
        r = tuning.tune(problem, np.random.default_rng(seed), "improved", population, generations, compiled=flag)
        return time.perf_counter() - t0, time.process_time() - c0, r

    fast = [timed(True) for _ in range(runs)]
    slow = [timed(False) for _ in range(reference_runs)]
    a, b = fast[0][2], slow[0][2]
    rel = {k: abs(getattr(a, k) - getattr(b, k)) / abs(getattr(b, k)) for k in ("kp", "kd", "F")}
    same_runs = all((r.kp, r.kd, r.F) == (a.kp, a.kd, a.F) and np.array_equal(r.run.history, a.run.history) for _, _, r in fast + slow)
    t_fast, t_slow = float(np.median([t for t, _, _ in fast])), float(np.median([t for t, _, _ in slow]))
    return {
        "population": population, "generations": generations, "evaluations": a.run.evaluations, "seed": seed,
        "first_call_s": first_call, "cache": cache,
        "compiled_s": [t for t, _, _ in fast], "compiled_median_s": t_fast, "compiled_cpu_median_s": float(np.median([c for _, c, _ in fast])),
        "reference_s": [t for t, _, _ in slow], "reference_median_s": t_slow, "reference_cpu_median_s": float(np.median([c for _, c, _ in slow])),
        "ratio": t_slow / t_fast,
        "compiled": {"kp": a.kp, "kd_s": a.kd, "F": a.F}, "reference": {"kp": b.kp, "kd_s": b.kd, "F": b.F},
        "max_relative_difference": max(rel.values()), "agree_1e-6": max(rel.values()) <= 1e-6, "bit_for_bit": same_runs,
        "load_average_start": load_start, "load_average_end": os.getloadavg(),
    }


def print_compiled(c: dict) -> None:
    cache = c["cache"]
    path = Path(cache["path"]) if cache["path"] else None
    root = Path(__file__).resolve().parents[1]
    if path is not None and path.is_relative_to(root):
        path = path.relative_to(root)
    where = f"disk cache {path}" if cache["cached"] else "no writable cache location: compiled in each process"
    print(f"compiled closed loop vs numpy reference: full improved-RCGA run, {c['population']} x {c['generations']}, seed {c['seed']}, "
          f"{c['evaluations']} evaluations (load average {c['load_average_start'][0]:.2f} at start, {c['load_average_end'][0]:.2f} at end)")
    print(f"  first compiled call in this process: {c['first_call_s']:.2f} s (kernels loaded from the cache: {cache['hits']}, "
          f"compiled: {cache['misses']}; {where})")
    runs = ", ".join(f"{t:.3f}" for t in c["compiled_s"])
    print(f"  compiled:        median {c['compiled_median_s']:.3f} s wall, {c['compiled_cpu_median_s']:.3f} s CPU, of {len(c['compiled_s'])} runs ({runs} s)")
    runs = ", ".join(f"{t:.2f}" for t in c["reference_s"])
    print(f"  numpy reference: median {c['reference_median_s']:.2f} s wall, {c['reference_cpu_median_s']:.2f} s CPU, of {len(c['reference_s'])} run(s) ({runs} s)")
    print(f"  reference / compiled: x{c['ratio']:.1f}; target <= 1 s median: {'met' if c['compiled_median_s'] <= 1.0 else 'NOT met'}")
    a, b = c["compiled"], c["reference"]
    print(f"  best: compiled kp {a['kp']!r}, kd {a['kd_s']!r} s, F {a['F']!r}")
    print(f"        reference kp {b['kp']!r}, kd {b['kd_s']!r} s, F {b['F']!r}")
    print(f"  gains and F agree to 1e-6 relative: {'yes' if c['agree_1e-6'] else 'NO'} (largest relative difference "
          f"{c['max_relative_difference']:.1e}; every run the same bits: {'yes' if c['bit_for_bit'] else 'no'})")


METHODS = {"RCGA-paper": _rcga("paper"), "RCGA": _rcga("improved"), "DE": run_de, "CMA-ES": run_cma}
RCGAS = ("RCGA-paper", "RCGA")


def cache_info() -> dict[str, object]:
    """Where the compiled kernels' machine code is cached and how this process got it.

    ``{"cached": ..., "path": directory or None, "hits": n, "misses": n}``: hits count kernels loaded from the
    disk cache, misses kernels compiled in this process (:mod:`ship_autopilot.compiled`).
    """
    kernels = (compiled.trajectory, compiled.course_change_metrics)
    hits = sum(sum(k.stats.cache_hits.values()) for k in kernels)
    misses = sum(sum(k.stats.cache_misses.values()) for k in kernels)
    return {"cached": compiled.CACHED, "path": kernels[0].stats.cache_path if compiled.CACHED else None, "hits": hits, "misses": misses}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3, help="number of seeds 0..N-1 (default: 3)")
    ap.add_argument("--generations", type=int, default=100, help="generations; budget = population x (generations + 1) (default: 100)")
    ap.add_argument("--population", type=int, default=50, help="population of every method (default: 50)")
    ap.add_argument("--course-change", type=float, default=30.0, help="course change in deg (default: 30)")
    ap.add_argument("--speed-samples", type=int, default=10, help="single-candidate runs timed for the speed-up (default: 10)")
    ap.add_argument("--compiled-runs", type=int, default=5, help="full RCGA runs timed on the compiled path (default: 5)")
    ap.add_argument("--reference-runs", type=int, default=1, help="full RCGA runs timed on the numpy reference (default: 1)")
    ap.add_argument("--compiled-only", action="store_true", help="only the compiled-vs-reference comparison (no DE/CMA-ES, no speed-up lines)")
    ap.add_argument("--json", action="store_true", help="print JSON")
    args = ap.parse_args(argv)
    if args.compiled_runs < 1 or args.reference_runs < 1:
        ap.error("--compiled-runs and --reference-runs must be at least 1")

    vessel = load_vessel("ore_carrier")
    problem = TuningProblem(vessel, (np.radians(args.course_change),))
    comp = bench_compiled(problem, args.population, args.generations, args.compiled_runs, args.reference_runs)
    if args.compiled_only:
        if args.json:
            print(json.dumps({"compiled": comp}, indent=2))
        else:
            print_compiled(comp)
        return 0
    f = tuning.make_objective(problem)
    rows = []
    for seed in range(args.seeds):
        row = {"seed": seed}
        for name, run in METHODS.items():
            obj = Counted(f)
            t0 = time.perf_counter()
            F, x = run(obj, seed, args.population, args.generations)
            row[name] = {"F": F, "kp": float(x[0]), "kd_s": float(x[1]), "evaluations": obj.n, "time_s": time.perf_counter() - t0}
        best_other = min(row["DE"]["F"], row["CMA-ES"]["F"])
        row["over_best_other"] = {m: row[m]["F"] / best_other for m in RCGAS}
        rows.append(row)

    # vectorised population vs one candidate at a time (fast loop, and the plant's own step)
    rng = np.random.default_rng(0)
    pop = np.column_stack([rng.uniform(5, 300, args.population), rng.uniform(200, 13000, args.population)])
    t0 = time.perf_counter()
    f(pop)
    t_vec = time.perf_counter() - t0
    k = max(1, min(args.speed_samples, args.population))
    t0 = time.perf_counter()
    for i in range(k):
        f(pop[i : i + 1])
    t_one = (time.perf_counter() - t0) / k * args.population
    t0 = time.perf_counter()
    simulate_stepwise(vessel, pop[:, 0], pop[:, 1], [(0.0, np.radians(args.course_change))], problem.duration)
    t_stepwise = time.perf_counter() - t0
    speed = {"population_s": t_vec, "one_at_a_time_s": t_one, "speedup": t_one / t_vec, "stepwise_population_s": t_stepwise, "fast_loop_speedup": t_stepwise / t_vec}

    if args.json:
        print(json.dumps({"runs": rows, "speed": speed, "compiled": comp}, indent=2))
        return 0
    print(f"budget: {args.population} x {args.generations + 1} = {args.population * (args.generations + 1)} evaluations per run, 0 -> {args.course_change:g} deg, energy objective")
    print("RCGA-paper: genes (kp, kd), eq. 6 fitness; RCGA: improved (genes log10(1+kd), log10(kd/kp); rank fitness); DE, CMA-ES: genes (kp, kd)")
    print(f"{'seed':>4} " + " ".join(f"{m + ' F':>14} {'evals':>6} {'time':>6}" for m in METHODS) + "".join(f" {m + '/best':>16}" for m in RCGAS))
    for r in rows:
        print(f"{r['seed']:4d} " + " ".join(f"{r[m]['F']:14.6f} {r[m]['evaluations']:6d} {r[m]['time_s']:5.1f}s" for m in METHODS)
              + "".join(f" {r['over_best_other'][m]:16.5f}" for m in RCGAS))
    for m in METHODS:
        Fs = np.array([r[m]["F"] for r in rows])
        i = int(np.argmin(Fs))
        print(f"{m:>10}: best F median {np.median(Fs):.6f}, min {Fs.min():.6f}, max {Fs.max():.6f}; best at kp {rows[i][m]['kp']:.3f}, kd {rows[i][m]['kd_s']:.2f} s")
    for m in RCGAS:
        worst = max(r["over_best_other"][m] for r in rows)
        print(f"{m}: worst ratio to the best of DE/CMA-ES over seeds {worst:.5f} -> {'within' if worst <= 1.01 else 'NOT within'} 1 %")
    print(f"evaluation of {args.population} candidates: vectorised {t_vec:.3f} s, one at a time {t_one:.3f} s -> speed-up x{speed['speedup']:.1f}")
    print(f"closed loop: plant oc.step per period {t_stepwise:.3f} s vs fast loop + metrics {t_vec:.3f} s -> x{speed['fast_loop_speedup']:.1f}")
    print_compiled(comp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
