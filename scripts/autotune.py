#!/usr/bin/env python3
"""Autotune the ore carrier at sea, ROS-free, and compare the gains on the next course change.

The autopilot's core with its autotune (:mod:`ship_autopilot.autotune`) steers the plant's own
vessel in a loop: a zigzag about the course, Nomoto's model identified, paper 1's RCGA on it, the
blended switch; then the course change is ordered once the ship is steady again. Beside it, the
same change from rest with the shipped gains (and any ``--compare`` gains): overshoot, rise and
settling time against paper 1's limits (eqs. 7-9) and J (eq. 5). See docs/autotune.md.

Examples::

    python scripts/autotune.py                                   # the loaded ore carrier, 10/10, 4 reversals
    python scripts/autotune.py --vessel ore_carrier --reversals 3
    python scripts/autotune.py --disturbance 0.01 --reversals 9 --seed 2
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ship_autopilot.retune import AutotuneSettings  # noqa: E402
from ship_autopilot.sea_trial import constraints_met, sea_trial  # noqa: E402
from ship_autopilot.pd import load_gains  # noqa: E402
from ship_base.units import DEG  # noqa: E402
from ship_sim.yaw_disturbance import YawDisturbance  # noqa: E402
from ship_sim.vessel import VesselContext, load_vessel  # noqa: E402


def row(name: str, vessel, trial, change: float) -> str:
    m = trial.change
    ok = constraints_met(vessel, m, change)
    verdict = "all met" if all(ok.values()) else "missed: " + ", ".join(k for k, v in ok.items() if not v)
    return (f"  {name:<22} kp {trial.gains.kp:7.3f}  kd {trial.gains.kd:7.1f} s   overshoot {m.overshoot / DEG:7.4f} deg  "
            f"rise {m.rise_time:6.2f} s  settling {m.settling_time:6.1f} s  J {m.energy_loss:.4f}   {verdict}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vessel", default="ore_carrier_loaded", help="vessel file name (default ore_carrier_loaded)")
    parser.add_argument("--gains", default="default", help="the gains in force before the autotune (default: default, the shipped ones)")
    parser.add_argument("--compare", nargs="*", default=["energy_30"], help="more gains files to sail the change with (default energy_30)")
    parser.add_argument("--reversals", type=int, default=AutotuneSettings.reversals, help="zigzag reversals (default %(default)s)")
    parser.add_argument("--change", type=float, default=30.0, help="the course change after the autotune [deg] (default 30)")
    parser.add_argument("--disturbance", type=float, default=0.0, help="the plant's yaw-rate disturbance r_d std [deg/s], 20 s "
                        "correlation (paper 1's eq. 3; default 0: calm)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the disturbance (default 1)")
    args = parser.parse_args(argv)
    disturbance = YawDisturbance(std=args.disturbance * DEG, correlation_time=20.0) if args.disturbance > 0 else None
    vessel = load_vessel(args.vessel, VesselContext(seed=args.seed, yaw_disturbance=disturbance))
    p = vessel.params
    settings = AutotuneSettings(reversals=args.reversals)
    change = args.change * DEG
    print(f"{args.vessel}: true K {p.K:.5f} 1/s, T = T1 + T2 - T3 {p.T1 + p.T2 - p.T3:.1f} s (T1 {p.T1:.1f}, T2 {p.T2:.1f}, "
          f"T3 {p.T3:.1f} s); r_d {args.disturbance:g} deg/s")
    t0 = time.perf_counter()
    tuned = sea_trial(vessel, load_gains(args.gains), settings, change)
    wall = time.perf_counter() - t0
    result = tuned.result
    print(f"autotune ({settings.zigzag_rudder / DEG:.0f}/{settings.zigzag_heading / DEG:.0f} zigzag, {args.reversals} reversals, "
          f"RCGA {settings.population}x{settings.generations} on {', '.join(f'{c / DEG:g}' for c in settings.course_changes)} deg, "
          f"time margin {settings.time_margin:g} s): {result.summary()}")
    if result.tuned is not None:
        m = result.tuned.fit.model
        print(f"  identified: {result.tuned.fit.summary()}; error K {100 * (m.K / p.K - 1):+.2f} %, T {100 * (m.T / (p.T1 + p.T2 - p.T3) - 1):+.2f} %")
    print(f"  sailed {tuned.t_change:.0f} s of sim time to the course change (ordered at {result.t_start:.1f} s, ended at {result.t_done:.0f} s), {wall:.1f} s wall in all")
    print(f"the next {args.change:g} deg course change (paper 1's limits: no overshoot, rise <= 100 s, settling <= 240 s; "
          f"overshoot read at 0.01 deg):")
    print(row(f"{args.gains} (in force)", vessel, sea_trial(vessel, load_gains(args.gains), change=change), change))
    for name in args.compare:
        print(row(name, vessel, sea_trial(vessel, load_gains(name), change=change), change))
    print(row("autotuned", vessel, tuned, change))
    if result.tuned is not None:
        print(f"  on the identified model (the tuner's prediction): {result.tuned.predicted}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
