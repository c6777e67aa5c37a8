#!/usr/bin/env python3
"""The autopilot through its instruments, with and without the wave filter: the table of docs/sensors.md.

ROS-free (:mod:`ship_bridge.sensor_loop`): the plant's vessel, the instruments of ``config/sensors``
(or the issue's white rate noise), the autopilot's core with its settings' ``wave_filter`` or without,
seeds 1-10 (scenario, instruments and wave yaw). Three blocks:

1. the ore carrier keeping 000 deg in paper 1's disturbance (r_d 0.01 deg/s, 20 s, as
   ``course_sequence``), 1000 s;
2. the ore carrier in sea state 5 (beam seas, Hs 3.25 m, T0 9.7 s): its hull model has no wave
   loads, so a wave-frequency yaw of the sea's spectrum shape and the cruise ship's measured
   standard deviation in that sea (0.013 deg) is added to what the compass and the rate sensor
   see, 600 s;
3. the cruise ship in sea state 5 (``cruise_ss5``: 23 kn, beam seas, 400 s).

Figures from t = 100 s: the true heading's error RMS, the steering angle's (rudder; pods) RMS and
rate RMS, the time the steering gear slews at its 3 deg/s rate limit (ore carrier), and reversals
per minute (moves of 0.1 deg or more). Prints a Markdown table (mean +- sd over the seeds).

    python scripts/sensors_table.py                  # seeds 1-10, about 5 minutes
    python scripts/sensors_table.py --seeds 3 --json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ship_base.units import DEG  # noqa: E402
from ship_bridge.sensor_loop import Case, run_case  # noqa: E402
from ship_sensors.suite import IDEAL, AngleErrors, HeadingSensor, RateOfTurnErrors, RateOfTurnSensor, SensorSuite, load_suite  # noqa: E402

#: The issue's case: 0.05 deg/s of white noise on the rate of turn, every other instrument exact.
RATE_NOISE = SensorSuite(rate_of_turn=RateOfTurnSensor(rate=RateOfTurnErrors(noise_std=0.05 * DEG)))
#: The same with a transmitting heading device's transmission noise and 0.1 deg steps (no settle-point error or wander).
THD_RATE_NOISE = SensorSuite(heading=HeadingSensor(heading=AngleErrors(noise_std=0.05 * DEG, resolution=0.1 * DEG)),
                             rate_of_turn=RATE_NOISE.rate_of_turn)

ORE_KEEPING = dict(vessel="ore_carrier", duration_s=1000.0, setpoints=[dict(time_s=0.0, course_deg=0.0)],
                   yaw_disturbance=dict(std_deg_s=0.01, correlation_time_s=20.0))
ORE_SS5 = dict(vessel="ore_carrier", duration_s=600.0, setpoints=[dict(time_s=0.0, course_deg=0.0)])
SS5 = (3.25, 9.7)
UNFILTERED, FILTERED = ", no filter", ", wave filter"
WAVE_YAW_STD = 0.013 * DEG  # the cruise ship's wave-frequency yaw in sea state 5 beam seas (docs/sensors.md)


def blocks() -> list[tuple[str, str, list[tuple[str, Case]]]]:
    """(vessel, sea, [(instruments and filter, case)]) of the table."""
    from ship_sim.scenario import scenario_data

    cruise = scenario_data("cruise_ss5")[0]
    ore_suite, cruise_suite = load_suite("ore_carrier"), load_suite("cruise_ship")

    def pair(label: str, suite: SensorSuite, **kw) -> list[tuple[str, Case]]:
        return [(label + UNFILTERED, Case(suite=suite, **kw)), (label + FILTERED, Case(suite=suite, filtered=True, **kw))]

    ore_wave = dict(scenario=ORE_SS5, wave_sea=SS5, wave_std=WAVE_YAW_STD)
    return [
        ("ore carrier", "paper 1's r_d", [("true state", Case(ORE_KEEPING))] + pair("rate noise 0.05 deg/s", RATE_NOISE, scenario=ORE_KEEPING)
         + pair("THD 0.05 deg, 0.1 deg steps; rate noise 0.05 deg/s", THD_RATE_NOISE, scenario=ORE_KEEPING)
         + pair("its instruments (config/sensors)", ore_suite, scenario=ORE_KEEPING)),
        ("ore carrier", "sea state 5", [("exact instruments", Case(suite=IDEAL, **ore_wave))]
         + pair("its instruments (config/sensors)", ore_suite, **ore_wave) + pair("rate noise 0.05 deg/s", RATE_NOISE, **ore_wave)),
        ("cruise ship", "sea state 5", [("true state", Case(cruise))] + pair("its instruments (config/sensors)", cruise_suite, scenario=cruise)
         + pair("rate noise 0.05 deg/s", RATE_NOISE, scenario=cruise)),
    ]


COLUMNS = (("heading_error_rms_deg", "heading error RMS [deg]", 3), ("steering_rms_deg", "rudder/pod RMS [deg]", 2),
           ("steering_rate_rms_deg_s", "rudder/pod rate RMS [deg/s]", 2), ("rate_limit_fraction", "on the rate limit [%]", 1),
           ("reversals_per_min", "reversals [1/min]", 1))


def cell(values: list[float], key: str, digits: int) -> str:
    if key == "rate_limit_fraction":
        values = [100.0 * v for v in values]
    sd = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return f"{np.mean(values):.{digits}f} +- {sd:.{digits}f}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 1..N (default 10)")
    parser.add_argument("--json", action="store_true", help="print every run's figures as JSON")
    args = parser.parse_args(argv)
    seeds = range(1, args.seeds + 1)
    out = []
    for vessel, sea, cases in blocks():
        for label, case in cases:
            runs = [run_case(case, s) for s in seeds]
            out.append(dict(vessel=vessel, sea=sea, instruments=label, runs=runs))
            if not args.json:
                if len(out) == 1:
                    print("| vessel, sea | instruments | " + " | ".join(c[1] for c in COLUMNS) + " |")
                    print("|---" * (2 + len(COLUMNS)) + "|")
                cells = [cell([r[k] for r in runs], k, d) if k in runs[0] else "-" for k, _, d in COLUMNS]
                print(f"| {vessel}, {sea} | {label} | " + " | ".join(cells) + " |", flush=True)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print("\nWhat the filter costs (paired: with the filter minus without, seed by seed):\n")
    print("| vessel, sea | instruments | " + " | ".join(c[1] for c in COLUMNS) + " |")
    print("|---" * (2 + len(COLUMNS)) + "|")
    rows = {(r["vessel"], r["sea"], r["instruments"]): r["runs"] for r in out}
    for (vessel, sea, label), runs in rows.items():
        if not label.endswith(FILTERED):
            continue
        base = rows[(vessel, sea, label[: -len(FILTERED)] + UNFILTERED)]
        cells = [cell([f[k] - b[k] for f, b in zip(runs, base)], k, d) if k in runs[0] else "-" for k, _, d in COLUMNS]
        print(f"| {vessel}, {sea} | {label[: -len(FILTERED)]} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
