"""The run's report around the log's figures (:mod:`ship_bridge.summary`): the nodes' and the recorder's account
(refused inputs, recorder gaps, why a run is incomplete), the summary printed as bringup prints it, made safe for JSON.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

from ship_msgs import topics as T


def json_safe(obj):
    """JSON has no NaN or inf: a metric that does not exist (J of the cruise ship) or was never reached is null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [json_safe(v) for v in obj]
    return obj


def recorder_gaps(log_dir: Path) -> list[dict[str, float]]:
    """Sim time missing from the log between consecutive files (a recorder died and was restarted) [s]."""
    from ship_bridge.bag import LogError, mcap_files, scan_log

    spans = []
    for f in mcap_files(log_dir):
        try:
            info = scan_log(f)
        except LogError:
            continue
        if info.start is not None:
            spans.append((info.start, info.end))
    return [{"from_s": a_end * 1e-9, "to_s": b_start * 1e-9} for (_, a_end), (b_start, _) in zip(spans, spans[1:])]


def rejections(nodes: dict[str, Any]) -> dict[str, int]:
    """Inputs each node refused, exactly (the plant's commands, the controllers' states and setpoints)."""
    out = {}
    for role, stats in nodes.items():
        stats = stats or {}
        n = stats.get("rejected_commands", stats.get("rejected"))
        if n is not None:
            out[role] = int(n)
        if stats.get("oversized_not_recorded"):
            out[f"{role} (oversized, not recorded)"] = int(stats["oversized_not_recorded"])
    return out


def incompleteness(summary: dict, lockstep: bool) -> Optional[str]:
    """Why the run's figures do not cover what it was to run, or None."""
    plant = summary.get("plant")
    died = [f["role"] for f in summary.get("child_failures", []) if f["role"] == T.PLANT]
    logged = summary.get("sim_time_logged_s")
    duration = summary.get("duration_s")
    if died or plant is None:
        upto = f" at t={logged:.1f} s" if logged is not None else ""
        of = f" of {duration:g} s" if duration else ""
        return f"the plant died{upto}{of}: the figures cover only what was logged"
    if lockstep and not summary.get("interrupted") and not plant.get("complete"):
        return f"the run stopped at t={plant['sim_time_s']:.1f} s of {duration:g} s"
    if summary.get("recorder_gaps"):
        return "the recorder died and was restarted: " + ", ".join(f"{g['from_s']:.1f}-{g['to_s']:.1f} s" for g in summary["recorder_gaps"]) + " missing from the log"
    states = summary.get("states_logged")
    if lockstep and not summary.get("interrupted") and states is not None and states < plant["steps"] + 1:  # steps + 1 states published
        return f"the log holds {states} of the plant's {plant['steps'] + 1} states: the recorder fell behind and lost some"
    return None


def _turn_text(c: dict) -> str:
    """`` (181.0 deg to port, the long way round)`` where the turn made is not the shortest, or a half turn."""
    turn = c.get("turn_deg")
    if turn is None or not math.isfinite(turn) or (abs(turn - c["change_deg"]) < 1e-6 and abs(turn) < 180.0 - 1e-6):
        return ""
    way = "starboard" if turn > 0 else "port"
    return f" ({abs(turn):.1f} deg to {way}{', the long way round' if abs(turn) > 180.0 + 1e-6 else ''})"


def _route_lines(r: dict) -> list[str]:
    until = f"-{r['to_s']:.0f}" if r.get("to_s") is not None else ""
    end = f", end of track at t={r['end_of_track_s']:.0f} s" if r.get("end_of_track_s") is not None else ""
    lines = [f"route ({r['source']}, {r['waypoints']} waypoints) t={r['from_s']:.0f}{until} s: {r['legs_reached']} of {r['n_legs']} legs reached{end}"]
    if r.get("states_missing"):
        lines.append(f"  the log misses {r['states_missing']} states: the cross-track figures are approximate")
    for leg in r["legs"]:
        if "rms_m" not in leg:
            lines.append(f"  leg {leg['leg']} on {leg['course_deg']:05.1f} deg: fewer than two states on it")
            continue
        excursion = f"; turn excursion {leg['turn_excursion_m']:.0f} m" if leg.get("turn_excursion_m") is not None else ""
        whole = "from the wheel-over" if leg["leg"] > 1 else "whole leg"
        lines.append(f"  leg {leg['leg']} on {leg['course_deg']:05.1f} deg, t={leg['from_s']:.0f}-{leg['to_s']:.0f} s: cross-track RMS "
                     f"{leg['rms_m']:.1f} m, max {leg['max_abs_m']:.1f} m ({whole}); second half RMS {leg['steady_rms_m']:.1f} m, "
                     f"max {leg['steady_max_abs_m']:.1f} m{excursion}")
    return lines


def print_summary(summary: dict) -> None:
    """Human-readable summary (degrees, metres and seconds)."""
    p = summary.get("plant") or {}
    print("\n== ship-bridge run summary")
    print(f"scenario {summary['scenario']}  vessel {summary['vessel']}  seed {summary['seed']}")
    if p:
        rtf = p.get("real_time_factor")
        print(f"{p['mode']}: {p['steps']} steps, {p['sim_time_s']:.1f} s sim in {p['wall_time_s']:.1f} s wall"
              f"{f' ({rtf:.0f}x real time)' if rtf else ''}; controller timeouts {p['controller_timeouts']}, "
              f"rejected commands {p['rejected_commands']}")
    if summary.get("interrupted"):
        print(f"stopped by {summary['interrupted']}")
    if summary.get("incomplete"):
        print(f"INCOMPLETE: {summary['incomplete']}")
    if any(summary.get("rejected", {}).values()):
        print("rejected inputs: " + ", ".join(f"{role} {n}" for role, n in summary["rejected"].items()))
    for f in summary.get("child_failures", []):
        print(f"{f['role']} died (exit code {f['exit_code']}) {f['wall_s']} s into the run{', restarted' if f['restarted'] else ''}")
    alarms = (p or {}).get("alarms_raised")
    if alarms:
        print(f"plant alarms raised: {alarms}")
    for c in summary.get("course_changes", []):
        if "rise_time_s" in c:
            j = f", J {c['energy_loss_J']:.4f}" if math.isfinite(c["energy_loss_J"]) else ""
            print(f"course {c['from_deg']:.1f} -> {c['to_deg']:.1f} deg{_turn_text(c)} at t={c['t0_s']:.0f} s: overshoot {c['overshoot_deg']:.2f} deg, "
                  f"rise (10-90 %) {c['rise_time_s']:.1f} s, settling (2 %) {c['settling_time_s']:.1f} s, "
                  f"e_ss {c['steady_state_error_deg']:+.3f} deg{j}")
    for r in summary.get("routes", []):
        for line in _route_lines(r):
            print(line)
    roll = summary.get("roll")
    if roll:
        print(f"roll: RMS {roll['rms_deg']:.2f} deg (second half {roll['rms_second_half_deg']:.2f} deg), max {roll['max_abs_deg']:.2f} deg")
    print(f"log: {summary['log']}")
