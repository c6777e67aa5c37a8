"""Autopilot and stabilizer together, through the real node graph (paper 2's stabilizer working with paper 1's autopilot).

Five lockstep runs of one sea (same seed), each a full bringup with its own processes and log:

====  ===========================  =====================
case  controllers                  course
====  ===========================  =====================
A     autopilot                    held at 000
B     autopilot + stabilizer       held at 000
C     autopilot                    000 -> 030 at t0
D     autopilot + stabilizer       000 -> 030 at t0
E     autopilot + stabilizer       as D, the course reference without its acceleration limit
====  ===========================  =====================

Roll RMS reduction of the stabilizer alone (course held) is ``1 - rms_B / rms_A``; during the course
change it is ``1 - rms_D / rms_C``, both over the whole run and over the turn window
``[t0, t0 + 150 s]`` (the same window in all runs). The course change of D is checked against
paper 1's constraints. Absolute roll RMS is reported beside the reductions (course held and
turning, whole run and turn window): a reduction is relative to the same turn without the
stabilizer, and a smoother turn can lower both rolls yet the ratio less. Case E is the turn as it
was steered before the cruise ship's reference got its acceleration limit (the rate of turn stepped
to 20 deg/min, the feed-forward kicking the pods by ``Kd r_max``): the limit's effect on the roll.

A turn heels the ship (0.87 deg in a steady 20 deg/min turn at 23 kn, and its onset rings the roll
resonance): the roll splits into a quasi-static heel (roll low-passed below ``HEEL_CUTOFF``, well
under the 0.29 rad/s roll resonance) and the wave-frequency roll around it. Reductions are reported for the total roll and for the wave part.
One 400 s run holds about 18 roll periods, so reductions swing by several points with the sea's
random phases: ``--seeds N`` repeats the runs on N seas and reports mean and spread.

The 5 x N graphs run on the campaign runner's Dask workers (:mod:`ship_bridge.campaign.runner`: a local
cluster of ``--workers`` processes, or ``--scheduler``'s), each graph on its worker's own ROS domain and scratch
directory.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Sequence

import numpy as np
import yaml

from ship_base.config import resolve

CASES = {
    "A": ("autopilot only, course held", ["autopilot"], False),
    "B": ("autopilot + stabilizer, course held", ["autopilot", "stabilizer"], False),
    "C": ("autopilot only, 30 deg course change", ["autopilot"], True),
    "D": ("autopilot + stabilizer, 30 deg course change", ["autopilot", "stabilizer"], True),
    "E": ("as D, the course reference without its acceleration limit", ["autopilot", "stabilizer"], True),
}


TURN_WINDOW = 150.0  # s after the course change
HEEL_CUTOFF = 0.12  # rad/s: roll below it is the quasi-static heel (roll resonance 0.29 rad/s, wave peak 0.39 rad/s)


def split_heel(t: np.ndarray, roll: np.ndarray, cutoff: float = HEEL_CUTOFF) -> tuple[np.ndarray, np.ndarray]:
    """Quasi-static heel and wave-frequency roll, ``roll = heel + wave`` [rad].

    Zero-phase fourth-order Butterworth low-pass (``scipy.signal.filtfilt``) at ``cutoff`` [rad/s]
    on uniformly sampled ``t`` [s].
    """
    import math

    import numpy as np
    from scipy.signal import butter, filtfilt

    dt = float(np.median(np.diff(t)))
    b, a = butter(4, cutoff / (math.pi / dt))  # normalised to the Nyquist frequency pi/dt
    heel = filtfilt(b, a, roll)
    return heel, roll - heel


def read_roll(log: str) -> tuple[np.ndarray, np.ndarray]:
    """Sim time [s] and roll [rad] of a log's /ship/state."""
    import numpy as np

    from ship_bridge.bag import read_messages
    from ship_msgs import topics as T
    from ship_msgs.convert import read_joint_state

    rows = [(ns * 1e-9, j["roll"][0]) for ns, j in (read_joint_state(m) for _, _, m in read_messages(log, [T.STATE.name]))]
    t, roll = np.array(rows).T
    return t, roll


def roll_rms(t: np.ndarray, roll: np.ndarray, window: tuple[float, float] | None = None) -> float:
    """Roll RMS [deg] over ``window`` [s] of sim time if given."""
    import math

    import numpy as np

    if window is not None:
        roll = roll[(t >= window[0]) & (t < window[1])]
    return math.degrees(float(np.sqrt(np.mean(roll**2))))


def without_accel_limit(base: dict, workdir: Path) -> str:
    """A copy of the base scenario's autopilot settings without the reference's acceleration limit (a file in ``workdir``)."""
    settings = yaml.safe_load(resolve(base.get("autopilot", "default"), "autopilot").read_text())
    (settings.get("turn_rate") or {}).pop("max_accel_deg_s2", None)
    path = workdir / "autopilot_no_accel_limit.yaml"
    path.write_text(yaml.safe_dump(settings))
    return str(path)


def run_case(base: dict, controllers: list[str], turn: bool, workdir: Path, name: str, domain_id: int) -> dict:
    """One bringup run of the base scenario with these controllers, turning or not, on ROS domain ``domain_id``; its summary."""
    from ship_bridge.run import run_scenario

    scenario = dict(base, controllers=controllers, name=name)
    if name.startswith("E"):
        scenario["autopilot"] = without_accel_limit(base, workdir)
    if not turn:
        scenario["setpoints"] = [s for s in base["setpoints"] if s["course_deg"] == base["setpoints"][0]["course_deg"]]
    return run_scenario(scenario, log_dir=workdir / "logs", domain_id=domain_id).check().summary


def case_task(job: tuple[dict, int, str]) -> dict:
    """One case of one seed on a campaign worker (its ROS domain and scratch directory): its summary and roll.

    The log is read on the worker and removed, so a worker on another host needs no shared disk.
    """
    import shutil

    from ship_bridge.campaign.runner import worker_context

    base, seed, key = job
    ctx = worker_context()
    _, controllers, turn = CASES[key]
    workdir = ctx.scratch / f"{key}{seed}"
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        summary = run_case(dict(base, seed=seed), controllers, turn, workdir, f"{key}{seed}", ctx.domain)
        t, roll = read_roll(summary["log"])
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return {"summary": summary, "t": t, "roll": roll}


def seed_result(base: dict, seed: int, runs: dict[str, dict]) -> dict:
    """The five cases of one sea (``runs``: case -> :func:`case_task`'s result): reductions (total and wave part, whole run
    and turn window) and the course change."""
    t0 = next(sp["time_s"] for sp in base["setpoints"] if sp["course_deg"] != base["setpoints"][0]["course_deg"])
    window = (t0, t0 + TURN_WINDOW)
    results = {k: r["summary"] for k, r in runs.items()}
    rolls = {k: (r["t"], r["roll"]) for k, r in runs.items()}
    waves = {k: (t, split_heel(t, roll)[1]) for k, (t, roll) in rolls.items()}

    def reductions(series: dict, w=None) -> tuple[float, float]:
        rms = {k: roll_rms(t, x, w) for k, (t, x) in series.items()}
        return 100 * (1 - rms["B"] / rms["A"]), 100 * (1 - rms["D"] / rms["C"])

    change = next(c for c in results["D"]["course_changes"] if abs(c["change_deg"]) > 1e-6)
    out = {"seed": seed, "turn_window_s": list(window), "course_change_with_stabilizer": change,
           "course_change_autopilot_only": next(c for c in results["C"]["course_changes"] if abs(c["change_deg"]) > 1e-6),
           "roll_rms_deg": {k: roll_rms(t, x) for k, (t, x) in rolls.items()},
           "roll_rms_turn_window_deg": {k: roll_rms(t, x, window) for k, (t, x) in rolls.items()},
           "wave_roll_rms_turn_window_deg": {k: roll_rms(t, x, window) for k, (t, x) in waves.items()},
           "real_time_factor": {k: r["plant"]["real_time_factor"] for k, r in results.items()},
           "constraints_met": {"overshoot": change["overshoot_deg"] <= 0.5, "rise": change["rise_time_s"] <= 100.0,
                               "settling": change["settling_time_s"] <= 240.0}}
    for name, series in (("total", rolls), ("wave", waves)):
        for wname, w in (("run", None), ("turn_window", window)):
            held, turning = reductions(series, w)
            out[f"{name}_{wname}"] = {"held_pct": held, "turning_pct": turning, "difference_points": turning - held}
    return out


def run_seeds(base: dict, seeds: Sequence[int], client, progress: bool = True) -> list[dict]:
    """Every case of every seed as its own graph on the cluster's workers (:func:`case_task`); per-seed results in order."""
    from ship_bridge.campaign.runner import map_tasks

    jobs = [(base, seed, key) for seed in seeds for key in CASES]
    done = map_tasks(client, case_task, jobs, label="graph", progress=progress)
    by_job = {(seed, key): r for (_, seed, key), r in zip(jobs, done)}
    return [seed_result(dict(base, seed=seed), seed, {k: by_job[(seed, k)] for k in CASES}) for seed in seeds]


def turn_budget(base: dict) -> dict:
    """Heel of the autopilot's steady turn and the fin angle that would hold it (``roll_stabilizer.analysis.steady_turn``).

    At the autopilot's rate-of-turn limit, on the vessel's constant-coefficient model at the
    database's lowest frequency (a turn is slow). Angles in deg, the rate in deg/min.
    """
    import math

    from roll_stabilizer.analysis import steady_turn
    from roll_stabilizer.config import load_stabilizer_config
    from ship_autopilot.reference import DEG_PER_MIN
    from ship_autopilot.supervision import AutopilotConfig
    from ship_base.config import load_file
    from ship_sim.cruise.model import linear_model
    from ship_sim.vessel import VesselContext, load_vessel

    vessel = load_vessel(base["vessel"], VesselContext(speed_kn=base.get("speed_kn")))
    rate = load_file(AutopilotConfig, resolve(base.get("autopilot", "default"), "autopilot")).turn_rate.max_rate
    turn = steady_turn(linear_model(vessel.model, vessel.model.db.omega_min).A, rate)
    return {"rate_deg_min": rate / DEG_PER_MIN, "heel_deg": math.degrees(turn["heel"]), "fin_to_hold_deg": math.degrees(turn["fin_to_hold"]),
            "fin_limit_deg": math.degrees(load_stabilizer_config(base.get("stabilizer", "default")).fin_limit)}


def main(argv: Sequence[str] | None = None) -> int:
    from ship_bridge.reproduce.roll_loop import mean_sd

    parser = argparse.ArgumentParser(prog="reproduce.py bridge", description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="cruise_bridge_ss5", help="base scenario (its second setpoint is the course change)")
    parser.add_argument("--seed", type=int, help="first seed (default: the scenario's)")
    parser.add_argument("--seeds", type=int, default=1, help="number of seas to run the five cases on (default 1; about 1 min each)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes, each running one graph at a time on its own "
                        "ROS domain (default 2)")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786): run on its workers")
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, found {args.seeds}")
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, found {args.workers}")
    base = yaml.safe_load(resolve(args.scenario, "scenarios").read_text())
    first = base["seed"] if args.seed is None else args.seed
    from ship_bridge.campaign.runner import cluster_client

    with cluster_client(args.workers, args.scheduler) as client:
        per_seed = run_seeds(base, range(first, first + args.seeds), client, progress=not args.json)
    keys = [f"{n}_{w}" for n in ("total", "wave") for w in ("run", "turn_window")]
    summary = {k: {f: mean_sd([r[k][f] for r in per_seed]) for f in ("held_pct", "turning_pct", "difference_points")} for k in keys}
    for k in ("roll_rms_deg", "roll_rms_turn_window_deg", "wave_roll_rms_turn_window_deg"):
        summary[k] = {case: mean_sd([r[k][case] for r in per_seed]) for case in CASES}
    report = {"scenario": args.scenario, "seeds": [r["seed"] for r in per_seed], "mean_sd": summary, "per_seed": per_seed,
              "constraints_met_all_seeds": all(all(r["constraints_met"].values()) for r in per_seed), "steady_turn": turn_budget(base)}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    for r in per_seed:
        c = r["course_change_with_stabilizer"]
        print(f"seed {r['seed']}: roll RMS " + ", ".join(f"{k} {v:.3f}" for k, v in r["roll_rms_deg"].items()) + " deg; "
              f"reduction held {r['total_run']['held_pct']:.1f} %, turning {r['total_run']['turning_pct']:.1f} % "
              f"({r['total_run']['difference_points']:+.1f}); wave part {r['wave_run']['difference_points']:+.1f}; "
              f"course change: overshoot {c['overshoot_deg']:.2f} deg, rise {c['rise_time_s']:.1f} s, settling {c['settling_time_s']:.1f} s")
    print(f"\nroll RMS reduction by the stabilizer (A/B: course held, C/D: 30 deg course change), mean +- sd over {len(per_seed)} seed(s):")
    labels = {"total_run": "total roll, whole run", "total_turn_window": "total roll, turn window",
              "wave_run": "wave-frequency roll, whole run", "wave_turn_window": "wave-frequency roll, turn window"}
    for k, label in labels.items():
        m = summary[k]
        print(f"  {label:34s} held {m['held_pct'][0]:5.1f} +- {m['held_pct'][1]:4.1f} %, turning {m['turning_pct'][0]:5.1f} +- "
              f"{m['turning_pct'][1]:4.1f} %, difference {m['difference_points'][0]:+5.1f} +- {m['difference_points'][1]:4.1f} points (aim: within 5)")
    print("absolute roll RMS [deg], mean +- sd (whole run; turn window, total and wave-frequency):")
    for case, (label, _, _) in CASES.items():
        run, win, wave = (summary[k][case] for k in ("roll_rms_deg", "roll_rms_turn_window_deg", "wave_roll_rms_turn_window_deg"))
        print(f"  {case} {label:58s} {run[0]:.3f} +- {run[1]:.3f}; {win[0]:.3f} +- {win[1]:.3f}, {wave[0]:.3f} +- {wave[1]:.3f}")
    print(f"autopilot constraints (overshoot 0.5 deg, rise 100 s, settling 240 s) met on every seed: {report['constraints_met_all_seeds']}")
    b = report["steady_turn"]
    print(f"steady turn at {b['rate_deg_min']:g} deg/min: heel {b['heel_deg']:+.2f} deg; holding it upright takes {b['fin_to_hold_deg']:.1f} deg "
          f"of fin (limit {b['fin_limit_deg']:g} deg)")
    return 0
