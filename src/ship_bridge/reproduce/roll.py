"""``scripts/reproduce.py roll``: paper 2's roll-control results, our numbers beside the paper's.

Every case runs the plant the node uses with the stabilizer's controller in a plain Python loop, no ROS
(:mod:`ship_bridge.reproduce.roll_loop`); the cases, their designs and the linear closed loop's expected
value beside each are :mod:`ship_bridge.reproduce.roll_cases`, the figures :mod:`ship_bridge.reproduce.roll_figures`.
This module prints the tables and the orderings the paper claims.

The runs go to the campaign runner's Dask workers (:func:`ship_bridge.campaign.runner.map_tasks`:
``--workers N`` local processes, default 2, or ``--scheduler``'s): Table 3 one task per speed, the
irregular and Table 5 cases one task per seed; the designs are made once here and sent along.
``--workers 0`` runs the same tasks one after another in this process (the same numbers).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Optional, Sequence

from roll_stabilizer.config import load_stabilizer_config
from ship_base.units import DEG
from ship_bridge.reproduce.roll_cases import (IRREGULAR_WINDOW, REGULAR_WINDOW, Protocol, Sea, design_timing, pod_rate_orderings,
                                              regular_orderings, run_irregular, run_pod_rate, run_regular)
from ship_bridge.reproduce.roll_loop import T_END
from ship_bridge.reproduce.roll_figures import figure_irregular, figure_pod_rate, figure_regular
from ship_bridge.reproduce.roll_loop import Mapper, _serial


def _num(value: Optional[float], width: int, digits: int = 2) -> str:
    return f"{'-':>{width}}" if value is None or value != value else f"{value:{width}.{digits}f}"


def print_report(summary: dict) -> None:
    """Tables of our numbers beside the paper's, then the orderings the paper claims."""
    t, p = summary["design"], summary["protocol"]
    print(f"Design: nominal plant {t['nominal_frequency_rad_s']:.2f} rad/s (paper 0.18); search + FW-LQR "
          f"{1e3 * t['design_time_median_s']:.1f} ms median")
    print(f"Protocol: stabilizer on at {p['switch_on_s']:g} s, commands clipped at fin {p['fin_limit_deg']:g} deg and pod "
          f"{p['pod_limit_deg']:g} deg; irregular seas {p['t_end_s']:g} s long, roll RMS over {p['window_s'][0]:g}-{p['window_s'][1]:g} s")
    if "regular" in summary:
        print(f"\nTable 3, regular beam waves 1 m at 0.3 rad/s, LQR: roll amplitude reduction at steady state ({REGULAR_WINDOW[0]:.0f}-{REGULAR_WINDOW[1]:.0f} s) vs no control")
        print(f"{'speed':>6} {'actuators':>10} {'off deg':>8} {'on deg':>7} {'ours %':>7} {'expected %':>11} {'paper %':>8}")
        for r in summary["regular"]:
            print(f"{r['speed_kn']:6.0f} {r['actuators']:>10} {r['roll_amplitude_off_deg']:8.2f} {r['roll_amplitude_on_deg']:7.2f} "
                  f"{r['reduction_pct']:7.1f} {r['expected_pct']:11.1f} {r['paper_pct']:8.1f}")
    for res in summary.get("irregular", []):
        n = len(res["seeds"])
        print(f"\nIrregular beam sea {res['sea']} at 23 kn, fin + pod: roll RMS reduction, mean +- sd over {n} seeds "
              f"(no control {res['roll_rms_off_deg']:.2f} deg; wave peak {res['wave_peak_rad_s']:.2f}, roll-spectrum peak "
              f"{res['roll_spectrum_peak_rad_s']:.2f} rad/s); expected: linear closed loop over the spectrum, no saturation")
        print(f"{'case':>14} {'w11 peak':>9} {'gain':>6} {'ours %':>14} {'expected %':>11} {'paper %':>8}")
        for name, c in res["cases"].items():
            wp = "-" if c["weight_peak_rad_s"] is None else f"{c['weight_peak_rad_s']:.2f}"
            g = "-" if c["weight_peak_gain"] is None else f"{c['weight_peak_gain']:.1f}"
            ours = f"{c['reduction_pct']:.1f} +- {c['reduction_sd_pct']:.1f}"
            print(f"{name:>14} {wp:>9} {g:>6} {ours:>14} {_num(c['expected_pct'], 11, 1)} {c['paper_pct']:8.1f}")
    for res in summary.get("pod_rate", []):
        n = len(res["seeds"])
        print(f"\nTable 5, {res['sea']} at 7 kn, FW-LQR on pods: peak pod rate and roll RMS reduction, mean +- sd over {n} seeds")
        print("  fixed: gain designed for the catalogue pod (omega_d 3 rad/s), pod then slowed (pole: its slowest closed-loop pole, > 0 unstable);")
        print("  redesigned: gain designed knowing the pod's omega_d. Paper's rate column printed rad/s, read deg/s (digest).")
        print(f"{'w_d rad/s':>9} {'rate deg/s':>11} {'fixed %':>14} {'expected':>9} {'pole 1/s':>9} {'redesigned %':>14} "
              f"{'paper rate':>11} {'paper %':>8}")
        for r in res["rows"]:
            fixed = f"{r['fixed_reduction_pct']:.1f} +- {r['fixed_reduction_sd_pct']:.1f}"
            redesigned = f"{r['redesigned_reduction_pct']:.1f} +- {r['redesigned_reduction_sd_pct']:.1f}"
            print(f"{r['omega_d_rad_s']:9.1f} {r['fixed_max_pod_rate_deg_s']:11.2f} {fixed:>14} {_num(r['fixed_expected_pct'], 9, 1)} "
                  f"{r['fixed_max_real_pole_per_s']:+9.4f} {redesigned:>14} {_num(r['paper_max_rate'], 11)} {_num(r['paper_pct'], 8)}")
    print("\nOrderings claimed by the paper, in our numbers (decided on the paper's cases; None: inside two standard")
    print("errors of the seeds, decides nothing; extra_*: pods slower than the paper's, no paper value):")
    for name, value in summary.get("orderings", {}).items():
        print(f"  {name}: {value}")


def _seas(args: argparse.Namespace) -> list[Sea]:
    seas = [Sea(args.hs, args.t0, f"SS5 Hs {args.hs:g} m T0 {args.t0:g} s")]
    if args.alt_t0 > 0:
        seas.append(Sea(args.hs, args.alt_t0, f"SS5 Hs {args.hs:g} m T0 {args.alt_t0:g} s"))
    return seas


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``scripts/reproduce.py roll``."""
    parser = argparse.ArgumentParser(prog="reproduce.py roll", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default="default", help="stabilizer config name in config/stabilizer or a path (default: default)")
    parser.add_argument("--out", type=Path, default=Path("logs/reproduce/roll"), help="folder for the PNG figures and summary.json")
    parser.add_argument("--seed", type=int, default=1, help="first seed of the irregular seas' random phases (default 1)")
    parser.add_argument("--seeds", type=int, default=10, help="number of seas (seeds) each irregular case runs on (default 10)")
    parser.add_argument("--hs", type=float, default=3.25, help="significant wave height of sea state 5 [m] (default 3.25)")
    parser.add_argument("--t0", type=float, default=16.0,
                        help="modal period of sea state 5 [s] (default 16: the sea whose roll spectrum peaks at 0.3 rad/s, as the paper's does)")
    parser.add_argument("--alt-t0", type=float, default=9.7,
                        help="also run sea state 5 with this modal period [s] (default 9.7, the most probable one; 0 to skip)")
    parser.add_argument("--low-gain", type=float, default=3.0, help="peak gain of the 'lower weight' case (default 3; the others use the config's)")
    parser.add_argument("--switch-on-s", type=float, default=None, help="switch the stabilizer on at this time [s] (default: the config's, 200)")
    parser.add_argument("--pod-limit-deg", type=float, default=None,
                        help="clip the stabilizer's pod command at this angle [deg] (default: the config's, 5; the pods' own limit is 35)")
    parser.add_argument("--duration-s", type=float, default=T_END, help=f"length of the irregular-sea runs [s] (default {T_END:g}, the paper's)")
    parser.add_argument("--window-s", type=float, nargs=2, default=IRREGULAR_WINDOW, metavar=("START", "END"),
                        help=f"where the irregular-sea roll RMS is taken [s] (default {IRREGULAR_WINDOW[0]:g} {IRREGULAR_WINDOW[1]:g}, the paper's)")
    parser.add_argument("--only", choices=("all", "regular", "irregular", "pod-rate"), default="all", help="run only one group of cases")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON instead of tables")
    parser.add_argument("--workers", type=int, default=2,
                        help="Dask worker processes of the local cluster the runs go to (default 2; 0: one after another in this process)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786): run on its workers")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, found {args.seeds}")
    if args.workers < 0:
        parser.error(f"--workers must be 0 or more, found {args.workers}")
    if not 0.0 <= args.window_s[0] < args.window_s[1] <= args.duration_s:
        parser.error(f"--window-s must lie inside 0..--duration-s ({args.duration_s:g} s) with START < END, found {args.window_s}")
    with contextlib.ExitStack() as stack:
        mapper: Mapper = _serial
        if args.workers or args.scheduler:
            from ship_bridge.campaign.runner import cluster_client, map_tasks

            client = stack.enter_context(cluster_client(args.workers, args.scheduler))
            mapper = lambda fn, items: map_tasks(client, fn, items, label="run", progress=not args.json)  # noqa: E731
        return _run(args, mapper)


def _run(args: argparse.Namespace, mapper: Mapper) -> int:

    base = load_stabilizer_config(args.config)
    if args.switch_on_s is not None:
        base = replace(base, switch_on_time=args.switch_on_s)
    if args.pod_limit_deg is not None:
        base = replace(base, pod_limit=args.pod_limit_deg * DEG)
    protocol = Protocol(args.duration_s, tuple(args.window_s))
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.seeds))
    start = time.perf_counter()
    summary: dict[str, Any] = {"design": design_timing(base), "figures": [], "orderings": {},
                               "protocol": dict(switch_on_s=base.switch_on_time, fin_limit_deg=math.degrees(base.fin_limit),
                                                pod_limit_deg=math.degrees(base.pod_limit), t_end_s=protocol.t_end, window_s=protocol.window)}
    figs = not args.no_figures
    if args.only in ("all", "regular"):
        summary["regular"], traces = run_regular(base, mapper)
        summary["orderings"].update(regular_orderings(summary["regular"]))
        if figs:
            summary["figures"] += figure_regular(traces, args.out, base.switch_on_time)
    for sea in _seas(args):
        tag = f"t0_{sea.t0:g}s"
        if args.only in ("all", "irregular"):
            res, traces = run_irregular(base, sea, seeds, args.low_gain, mapper, protocol)
            summary.setdefault("irregular", []).append(res)
            summary["orderings"].update({f"{k} ({tag})": v for k, v in res["orderings"].items()})
            if figs:
                summary["figures"] += figure_irregular(res, traces, args.out, tag)
        if args.only in ("all", "pod-rate"):
            rows, traces = run_pod_rate(base, sea, seeds, mapper, protocol)
            summary.setdefault("pod_rate", []).append(dict(sea=sea.label, seeds=seeds, rows=rows))
            summary["orderings"][f"table5 ({tag})"] = pod_rate_orderings(rows)
            if figs:
                summary["figures"] += figure_pod_rate(rows, traces, args.out, tag, sea.label)
    summary["wall_time_s"] = time.perf_counter() - start
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print_report(summary)
        print(f"\nfigures and summary.json in {args.out} ({summary['wall_time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
