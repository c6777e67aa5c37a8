#!/usr/bin/env python3
"""Tune the PD autopilot gains by the RCGA of paper 1 (Ahn et al. 2009) and write a gains file.

By default the improved variant runs (the paper's operators and settings on log-coded genes
(log10(1+kd), log10(kd/kp)) with rank fitness on the paper's F); ``--variant paper`` runs the RCGA
as published (genes kp, kd in 0..20000, eq. 6 fitness). See docs/autopilot_tuning.md.

Examples::

    python scripts/tune_autopilot.py --course-changes 30 --objective energy --out config/gains/energy_30.yaml
    python scripts/tune_autopilot.py --course-changes 5,10,20,30,50,70,90 --out config/gains/energy_5_90.yaml
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ship_autopilot import tuning  # noqa: E402
from ship_autopilot.objective import AGGREGATES, OBJECTIVES, TuningProblem  # noqa: E402
from ship_autopilot.reference import DEG_PER_MIN, TurnRateReference  # noqa: E402
from ship_sim.vessel import load_vessel  # noqa: E402


def parse_changes(text: str) -> list[float]:
    """``"10,30,50"`` -> [10.0, 30.0, 50.0] (degrees); zero or non-numbers raise ValueError."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--course-changes: expected comma-separated degrees, found {text!r}") from exc
    if not values:
        raise argparse.ArgumentTypeError("--course-changes: expected at least one course change in degrees")
    if any(v == 0.0 for v in values):
        raise argparse.ArgumentTypeError("--course-changes: a course change of 0 deg has no step response")
    return values


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vessel", default="ore_carrier", help="vessel name in config/vessels or a YAML path (default: ore_carrier)")
    ap.add_argument("--course-changes", type=parse_changes, default=[30.0], help="course change(s) in deg from heading 0, comma-separated (default: 30)")
    ap.add_argument("--objective", choices=sorted(OBJECTIVES), default="energy", help="energy: eq. 8, J + constraint penalties; heading: heading error only (default: energy)")
    ap.add_argument("--aggregate", choices=sorted(AGGREGATES), default="sum", help="combine several course changes by the sum or the worst F (default: sum)")
    ap.add_argument("--variant", choices=list(tuning.VARIANTS), default="improved",
                    help="improved: log-coded genes + rank fitness (default); paper: the RCGA as published")
    ap.add_argument("--generations", type=int, default=100, help="RCGA generations (default: 100)")
    ap.add_argument("--population", type=int, default=50, help="RCGA population (default: 50, the paper's)")
    ap.add_argument("--duration", type=float, default=TuningProblem.duration, help="length of each step response in s (default: %(default)s)")
    ap.add_argument("--time-margin", type=float, default=0.0, help="design margin in s taken off the rise and settling limits (default: 0, the paper's limits)")
    ap.add_argument("--turn-rate", type=float, help="track a rate-limited course reference at this rate of turn in deg/min (beyond the paper; default: setpoint steps)")
    ap.add_argument("--turn-time-constant", type=float, default=20.0, help="time constant of the reference's final approach in s (default: 20, with --turn-rate)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the numpy Generator (default: 0)")
    ap.add_argument("--out", type=Path, help="write the gains YAML here (e.g. config/gains/energy_30.yaml)")
    ap.add_argument("--plot", type=Path, help="write the convergence plot (paper Fig. 2) to this PNG")
    ap.add_argument("--json", action="store_true", help="print the result as JSON instead of text")
    ap.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return ap


def tune(vessel_name: str, changes_deg: list[float], objective: str, aggregate: str, generations: int, population: int, duration: float, seed: int,
         progress: bool = True, variant: str = "improved", time_margin: float = 0.0, turn_rate_deg_min: float | None = None,
         turn_time_constant: float = 20.0) -> dict:
    """Run the RCGA; return a JSON-able summary (gains, metrics per change in deg/s, history)."""
    vessel = load_vessel(vessel_name)
    reference = None
    if turn_rate_deg_min is not None:
        reference = TurnRateReference(max_rate=turn_rate_deg_min * DEG_PER_MIN, time_constant=turn_time_constant)
    problem = TuningProblem(vessel, tuple(np.radians(changes_deg)), objective=objective, aggregate=aggregate, duration=duration,
                                  time_margin=time_margin, reference=reference)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=generations, desc=f"RCGA {objective}", unit="gen", file=sys.stderr)

    def callback(g: int, best: float) -> None:
        if bar is not None:
            bar.set_postfix_str(f"best F={best:.6g}")
            bar.update(1)

    t0 = time.perf_counter()
    result = tuning.tune(problem, np.random.default_rng(seed), variant, population, generations, callback)
    elapsed = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    ev = result.evaluation
    per_change = [
        {
            "change_deg": float(c),
            "overshoot_deg": float(np.degrees(ev.overshoot[i, 0])),
            "rise_time_s": float(ev.rise_time[i, 0]),
            "settling_time_s": float(ev.settling_time[i, 0]),
            "steady_state_error_deg": float(np.degrees(ev.steady_state_error[i, 0])),
            "energy_loss_J": float(ev.energy_loss[i, 0]),
        }
        for i, c in enumerate(changes_deg)
    ]
    return {
        "kp": result.kp,
        "kd_s": result.kd,
        "F": result.F,
        "variant": variant,
        "feasible": bool(ev.feasible()[0]),
        "vessel": vessel_name,
        "objective": objective,
        "aggregate": aggregate,
        "course_changes_deg": changes_deg,
        "generations": generations,
        "population": population,
        "duration_s": duration,
        "time_margin_s": time_margin,
        "turn_rate_deg_min": turn_rate_deg_min,
        "turn_time_constant_s": turn_time_constant if turn_rate_deg_min is not None else None,
        "seed": seed,
        "evaluations": result.run.evaluations,
        "elapsed_s": elapsed,
        "metrics": per_change,
        "history": result.run.history.tolist(),
    }


def write_gains(path: Path, summary: dict) -> None:
    """Gains file in the format of config/gains/default.yaml, with the run under ``tuning:``."""
    import yaml

    changes = ",".join(f"{c:g}" for c in summary["course_changes_deg"])
    doc = {
        "gains": {"kp": round(summary["kp"], 6), "kd_s": round(summary["kd_s"], 6)},
        "provenance": (
            f"RCGA (paper 1, {summary['variant']} variant) on {summary['vessel']}, objective {summary['objective']}, course changes {changes} deg "
            f"({summary['aggregate']}), {summary['population']}x{summary['generations']}, seed {summary['seed']}"
            + (f", time limits less {summary['time_margin_s']:g} s" if summary["time_margin_s"] else "")
            + (f", turn-rate reference {summary['turn_rate_deg_min']:g} deg/min" if summary["turn_rate_deg_min"] is not None else "")
            + ", scripts/tune_autopilot.py"
        ),
        "tuning": {k: summary[k] for k in ("variant", "objective", "aggregate", "course_changes_deg", "generations", "population", "duration_s", "time_margin_s", "turn_rate_deg_min", "turn_time_constant_s", "seed", "evaluations", "F", "feasible")
                   if summary[k] is not None}
        | {"metrics": summary["metrics"]},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    header = "# PD gains written by scripts/tune_autopilot.py. Units: kp in rad of rudder per rad of heading error; kd_s in s.\n"
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False, width=110))


def plot_history(path: Path, summary: dict) -> None:
    """Best F per generation (log scale), like the paper's Fig. 2."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.array(summary["history"])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(np.arange(h.size), h, lw=1.5)
    ax.set_xlabel("generation")
    ax.set_ylabel("best objective F (log scale)")
    ax.set_title(f"RCGA ({summary['variant']}) convergence, {summary['objective']} objective, seed {summary['seed']}\n"
                 f"kp={summary['kp']:.2f}, kd={summary['kd_s']:.1f} s, F={summary['F']:.6g}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        summary = tune(args.vessel, args.course_changes, args.objective, args.aggregate, args.generations, args.population, args.duration, args.seed,
                       progress=not (args.no_progress or args.json), variant=args.variant, time_margin=args.time_margin,
                       turn_rate_deg_min=args.turn_rate, turn_time_constant=args.turn_time_constant)
    except ValueError as exc:
        print(f"tune_autopilot: {exc}", file=sys.stderr)
        return 2
    if args.out:
        write_gains(args.out, summary)
    if args.plot:
        plot_history(args.plot, summary)
    if args.json:
        print(json.dumps({k: v for k, v in summary.items() if k != "history"} | {"history_last": summary["history"][-1]}, indent=2))
    else:
        print(f"kp = {summary['kp']:.4f} rad/rad, kd = {summary['kd_s']:.3f} s, F = {summary['F']:.6g}, feasible = {summary['feasible']}, "
              f"{summary['evaluations']} evaluations in {summary['elapsed_s']:.1f} s")
        print(f"{'change':>8} {'Mp[deg]':>9} {'t_r[s]':>8} {'t_s[s]':>8} {'ess[deg]':>9} {'J':>8}")
        for m in summary["metrics"]:
            print(f"{m['change_deg']:8.1f} {m['overshoot_deg']:9.4f} {m['rise_time_s']:8.2f} {m['settling_time_s']:8.2f} {m['steady_state_error_deg']:9.4f} {m['energy_loss_J']:8.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
