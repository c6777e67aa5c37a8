#!/usr/bin/env python3
"""Identify a vessel's Nomoto model from a zigzag it sails, beside the model it really has.

Each seed sails an ``a/b`` zigzag in the scenario's disturbance (ROS-free, the plant's own
vessel), and :func:`ship_autopilot.identify.identify_nomoto` fits the record (heading, yaw rate,
rudder angle). For the ore carrier the true K and T = T1 + T2 - T3 of paper 1's Table 2 stand
beside the fit. See docs/identification.md.

Examples::

    python scripts/identify.py                                   # ore carrier, 10/10, calm water
    python scripts/identify.py --disturbance 0.01 --reversals 9 --seeds 1-10
    python scripts/identify.py --vessel cruise_ship --order 1
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ship_autopilot.identify import IdentificationRefused, ManoeuvreRecord, identify_nomoto  # noqa: E402
from ship_autopilot.zigzag import ZigzagSpec, degrees, sail_zigzag  # noqa: E402
from ship_base.units import DEG  # noqa: E402
from ship_sim.yaw_disturbance import YawDisturbance  # noqa: E402
from ship_sim.vessel import VesselContext, load_vessel, vessel_info  # noqa: E402


def seeds(text: str) -> list[int]:
    """``"1-10"`` or ``"1,4,7"`` -> the seeds."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-"))
            return list(range(lo, hi + 1))
        return [int(v) for v in text.split(",")]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--seeds: expected 1-10 or 1,4,7, found {text!r}") from exc


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vessel", default="ore_carrier", help="vessel file name (default ore_carrier)")
    parser.add_argument("--zigzag", default="10/10", help="rudder/heading of the zigzag in deg (default 10/10)")
    parser.add_argument("--reversals", type=int, default=5, help="rudder reversals (default 5)")
    parser.add_argument("--disturbance", type=float, default=0.0, help="yaw-rate disturbance r_d std [deg/s], 20 s correlation "
                        "(paper 1's eq. 3; default 0: calm)")
    parser.add_argument("--seeds", type=seeds, default=[1], help="seeds of the disturbance (default 1)")
    parser.add_argument("--order", type=int, choices=(1, 2), default=2, help="model order (default 2)")
    args = parser.parse_args(argv)
    try:
        rudder, heading = (float(v) * DEG for v in args.zigzag.split("/"))
        spec = ZigzagSpec(rudder, heading, reversals=args.reversals)
    except ValueError as exc:
        parser.error(f"--zigzag: {exc}")
    info = vessel_info(args.vessel)
    truth = None
    print(f"{info.name}: {degrees(spec)} zigzag, {args.reversals} reversals, r_d {args.disturbance:g} deg/s, order {args.order}")
    errors = []
    for seed in args.seeds:
        disturbance = YawDisturbance(std=args.disturbance * DEG, correlation_time=20.0) if args.disturbance > 0 else None
        vessel = load_vessel(info, VesselContext(seed=seed, yaw_disturbance=disturbance))
        params = getattr(vessel, "params", None)
        if hasattr(params, "T1"):
            truth = (params.K, params.T1 + params.T2 - params.T3)
        run = sail_zigzag(vessel, spec)
        overshoots = ", ".join(f"{o / DEG:.1f}" for o in run.figures(spec).overshoots[:2])
        try:
            fit = identify_nomoto(ManoeuvreRecord(vessel.sample_period, run.heading, run.yaw_rate, run.rudder), order=args.order)
        except IdentificationRefused as exc:
            print(f"  seed {seed}: {exc}")
            continue
        line = f"  seed {seed}: {fit.summary()}; overshoots {overshoots} deg"
        if truth is not None:
            errors.append((fit.model.K / truth[0] - 1, fit.model.T / truth[1] - 1))
            line += f"; error K {100 * errors[-1][0]:+.1f} %, T {100 * errors[-1][1]:+.1f} %"
        print(line)
    if truth is not None:
        print(f"truth: K = {truth[0]:.5f} 1/s, T = T1 + T2 - T3 = {truth[1]:.1f} s")
    if errors:
        e = 100 * np.abs(np.array(errors))
        print(f"|error| over {len(e)} seeds: K mean {e[:, 0].mean():.1f} max {e[:, 0].max():.1f} %, "
              f"T mean {e[:, 1].mean():.1f} max {e[:, 1].max():.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
