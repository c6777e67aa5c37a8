"""``scripts/reproduce.py autopilot``: paper 1's comparison table, its gains under several unit
readings, and Figs. 3 and 4, on our ore-carrier model.

The tuned gains come from ``config/gains/energy_30.yaml`` and ``heading_30.yaml`` (written by
``scripts/tune_autopilot.py``); this module only simulates and reports.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ship_autopilot.closed_loop import simulate
from ship_autopilot.metrics import step_metrics
from ship_autopilot.objective import TuningProblem, evaluate
from ship_autopilot.pd import load_gains
from ship_sim.vessel import load_vessel

#: paper 1, sec. 4.3 (text of Fig. 3) and eq. 10
PAPER = {
    "heading": {"overshoot_deg": 2.03, "rise_time_s": 87.9, "settling_time_s": 207.55, "ess_deg": 0.0, "energy_loss": 304343.9},
    "energy": {"overshoot_deg": 0.0, "rise_time_s": 93.79, "settling_time_s": 218.95, "ess_deg": 0.0, "energy_loss": 288676.7},
}
PAPER_GAINS = (468.071843, 10506.530578)
COURSE = np.radians(30.0)



def _finish_figure(fig, a1, a2, title: str, path) -> None:
    """Labels, grid and file of a heading-over-rudder figure (Figs. 3 and 4)."""
    import matplotlib.pyplot as plt

    a1.set_ylabel("heading [deg]")
    a1.set_title(title)
    a1.legend(fontsize=8)
    a2.set_ylabel("rudder angle [deg]")
    a2.set_xlabel("time [s]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)

def _interpretations(time_scale: float) -> dict[str, tuple[float, float]]:
    """The paper's (Kp, Kd) mapped to our (kp [rad/rad], kd [s]) under several unit readings."""
    kp, kd = PAPER_GAINS
    deg = np.degrees(1.0)
    return {
        "as printed (rad/rad, s)": (kp, kd),
        "rudder deg per heading rad (/57.3)": (kp / deg, kd / deg),
        "Kd non-dim. (x L/U)": (kp, kd * time_scale),
        "Kd non-dim. (/ L/U)": (kp, kd / time_scale),
        "/57.3 and Kd x L/U": (kp / deg, kd / deg * time_scale),
    }


#: Windows after the 30 deg change where the rudder's swing is reported [s]: the high-gain heading-only design keeps
#: working the steering gear's backlash long after the turn.
RUDDER_WINDOWS = ((100.0, 200.0), (200.0, 300.0), (300.0, 400.0))


def rudder_ranges(tr, windows: tuple[tuple[float, float], ...] = RUDDER_WINDOWS) -> list[dict]:
    """Range of the rudder angle and of its command in each window of one run [deg] (windows past the run are left out)."""
    out = []
    for lo, hi in windows:
        keep = (tr.t >= lo) & (tr.t < hi)
        if keep.any():
            rud, cmd = np.degrees(tr.rudder[..., keep].ravel()), np.degrees(tr.rudder_command[..., keep].ravel())
            out.append({"from_s": lo, "to_s": hi, "rudder_deg": (float(rud.min()), float(rud.max())),
                        "command_deg": (float(cmd.min()), float(cmd.max()))})
    return out


def _metrics_30(vessel, kp, kd, duration, **kw) -> dict[str, np.ndarray]:
    p = vessel.params
    tr = simulate(vessel, np.atleast_1d(kp), np.atleast_1d(kd), [(0.0, COURSE)], duration)
    m = step_metrics(tr.t, tr.heading, tr.yaw_rate, tr.rudder, 0.0, COURSE, 0.0, p.time_scale, p.energy_loss, **kw)
    err_deg = np.degrees(tr.heading - COURSE)
    r_nd_deg = np.degrees(tr.yaw_rate * p.time_scale)
    rud_deg = np.degrees(tr.rudder)
    c = p.energy_loss
    integrand_deg2 = 0.5 * err_deg**2 + (c.a_rr / c.a_vv) * r_nd_deg**2 + (c.a_dd / c.a_vv) * rud_deg**2
    dt = p.sample_period
    return {
        "overshoot_deg": np.degrees(m.overshoot),
        "rise_time_s": m.rise_time,
        "settling_time_s": m.settling_time,
        "ess_deg": np.degrees(m.steady_state_error),
        "J_mean_rad": m.energy_loss,
        "J_mean_deg2": integrand_deg2.mean(axis=-1),
        "J_integral_deg2_s": integrand_deg2.sum(axis=-1) * dt,
        "J_sum_samples_deg2": integrand_deg2.sum(axis=-1),
        "_rudder_ranges": rudder_ranges(tr),
        "_traj": tr,
    }


def _plot_fig3(path: Path, vessel, designs: dict[str, tuple[float, float]], duration: float) -> None:
    from ship_base.figures import headless_pyplot

    plt = headless_pyplot()

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, (kp, kd) in designs.items():
        tr = simulate(vessel, kp, kd, [(0.0, COURSE)], duration)
        a1.plot(tr.t, np.degrees(tr.heading), label=f"{name}: kp={kp:.1f}, kd={kd:.0f} s")
        a2.plot(tr.t, np.degrees(tr.rudder), label=name)
    a1.axhline(30.0, color="k", lw=0.8, ls="--")
    _finish_figure(fig, a1, a2, "Fig. 3 (ours): course change 0 -> 30 deg, ore carrier", path)


SEQUENCE = [(0.0, 0.0), (50.0, np.radians(30.0)), (650.0, np.radians(-20.0)), (1250.0, np.radians(10.0))]
SEQUENCE_END = 1850.0


def _sequence_overshoots(tr) -> list[dict[str, float]]:
    """Overshoot of each change of :data:`SEQUENCE` [deg]."""
    out = []
    for (t0, start), (t1, target) in zip(SEQUENCE[:-1], SEQUENCE[1:]):
        t_end = SEQUENCE[SEQUENCE.index((t1, target)) + 1][0] if (t1, target) != SEQUENCE[-1] else SEQUENCE_END
        keep = (tr.t >= t1) & (tr.t < t_end)
        sign = np.sign(target - start)
        over = np.max(sign * (tr.heading[..., keep] - target), axis=-1)
        out.append({"from_deg": float(np.degrees(start)), "to_deg": float(np.degrees(target)), "overshoot_deg": float(np.degrees(np.maximum(over, 0.0)))})
    return out


def _plot_fig4(path: Path, vessel, designs: dict[str, tuple[float, float]]) -> dict[str, list]:
    from ship_base.figures import headless_pyplot

    plt = headless_pyplot()

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    result = {}
    for name, (kp, kd) in designs.items():
        tr = simulate(vessel, kp, kd, SEQUENCE, SEQUENCE_END)
        result[name] = _sequence_overshoots(tr)
        a1.plot(tr.t, np.degrees(tr.heading), label=f"{name}: kp={kp:.1f}, kd={kd:.0f} s")
        a2.plot(tr.t, np.degrees(tr.rudder), label=name)
    a1.step(tr.t, np.degrees(tr.setpoint), where="post", color="k", lw=0.8, ls="--", label="setpoint")
    _finish_figure(fig, a1, a2, "Fig. 4 (ours): course sequence 0 -> 30 -> -20 -> 10 deg", path)
    return result


#: A heading-only design "like the paper's": overshoot and rise time inside these bounds (paper: 2.03 deg, 87.9 s).
PAPER_LIKE_BOX = {"overshoot_deg": (1.6, 2.4), "rise_time_s": (82.0, 95.0)}


def paper_like_heading(vessel, duration: float, energy_j: float, n: int = 80) -> dict:
    """Heading-only PD designs with the paper's step response, and what the energy design saves against them.

    Our RCGA heading-only design (``heading_30``) is not the paper's: its large gains run a backlash
    limit cycle, so the energy design's saving against it (tens of per cent) is not the paper's 5 %.
    Here a grid of (kp, kd) is simulated on the same 30 deg change, and the designs whose overshoot
    and rise time fall in :data:`PAPER_LIKE_BOX` are kept: the one nearest the paper's (2.03 deg,
    87.9 s) and the spread of the saving over all of them. ``energy_j``: J of the energy design.
    """
    p = vessel.params
    kp, kd = (a.ravel() for a in np.meshgrid(np.geomspace(1.0, 8.0, n), np.geomspace(40.0, 400.0, n)))
    tr = simulate(vessel, kp, kd, [(0.0, COURSE)], duration)
    m = step_metrics(tr.t, tr.heading, tr.yaw_rate, tr.rudder, 0.0, COURSE, 0.0, p.time_scale, p.energy_loss)
    over, rise = np.degrees(m.overshoot), m.rise_time
    (o_lo, o_hi), (r_lo, r_hi) = PAPER_LIKE_BOX["overshoot_deg"], PAPER_LIKE_BOX["rise_time_s"]
    keep = np.flatnonzero((over >= o_lo) & (over <= o_hi) & (rise >= r_lo) & (rise <= r_hi))
    if keep.size == 0:
        return {"designs": 0}
    saving = 100.0 * (1.0 - energy_j / m.energy_loss[keep])
    target = PAPER["heading"]
    near = keep[np.argmin(((over[keep] - target["overshoot_deg"]) / 0.4) ** 2 + ((rise[keep] - target["rise_time_s"]) / 6.5) ** 2)]
    return {
        "designs": int(keep.size), "box": PAPER_LIKE_BOX,
        "nearest": {"kp": float(kp[near]), "kd_s": float(kd[near]), "overshoot_deg": float(over[near]), "rise_time_s": float(rise[near]),
                    "settling_time_s": float(m.settling_time[near]), "J_mean_rad": float(m.energy_loss[near]),
                    "saving_pct": float(100.0 * (1.0 - energy_j / m.energy_loss[near]))},
        "saving_pct_range": (float(saving.min()), float(saving.max())),
        "kp_range": (float(kp[keep].min()), float(kp[keep].max())), "kd_s_range": (float(kd[keep].min()), float(kd[keep].max())),
    }


def _design(text: str) -> tuple[str, float, float]:
    """``NAME`` of a gains file, or ``KP,KD`` [rad/rad, s]: ``(label, kp, kd)``."""
    parts = text.split(",")
    if len(parts) == 2:
        try:
            return text, float(parts[0]), float(parts[1])
        except ValueError:
            pass
    g = load_gains(text)
    return text, g.kp, g.kd


def sweep(vessel, designs: list[tuple[str, float, float]], step_deg: float, duration: float,
          turn_rate_deg_min: float | None = None) -> dict[str, dict]:
    """Each design on every course change from 5 to 90 deg in ``step_deg`` steps, against the limits of eq. 9.

    With ``turn_rate_deg_min`` the setpoint goes through the rate-limited course reference (T_ref 20 s, as
    ``tune_autopilot.py --turn-rate``). Per design: the largest overshoot [deg], the smallest rise and settling
    margins to the limits of :func:`ship_autopilot.objective.time_limits` [s], each with its course change [deg], and
    the sum of J (eq. 5) over the changes.
    """
    from ship_autopilot.reference import DEG_PER_MIN, TurnRateReference

    changes = np.arange(5.0, 90.0 + 1e-9, step_deg)
    reference = None if turn_rate_deg_min is None else TurnRateReference(max_rate=turn_rate_deg_min * DEG_PER_MIN)
    problem = TuningProblem(vessel, tuple(np.radians(changes)), duration=duration, reference=reference)
    ev = evaluate(problem, np.array([d[1] for d in designs]), np.array([d[2] for d in designs]))
    out = {}
    for i, (label, kp, kd) in enumerate(designs):
        over, rise, settle = np.degrees(ev.overshoot[:, i]), ev.rise_limit - ev.rise_time[:, i], ev.settling_limit - ev.settling_time[:, i]
        out[label] = {"kp": kp, "kd_s": kd, "max_overshoot_deg": float(over.max()), "at_deg": float(changes[np.argmax(over)]),
                      "min_rise_margin_s": float(rise.min()), "rise_at_deg": float(changes[np.argmin(rise)]),
                      "min_settling_margin_s": float(settle.min()), "settling_at_deg": float(changes[np.argmin(settle)]),
                      "sum_J": float(ev.energy_loss[:, i].sum())}
    return out


def print_sweep(result: dict[str, dict], step_deg: float, turn_rate_deg_min: float | None) -> None:
    how = "setpoint steps" if turn_rate_deg_min is None else f"the course reference at {turn_rate_deg_min:g} deg/min, T_ref 20 s"
    print(f"Course changes 5..90 deg in {step_deg:g} deg steps, {how}; margins to eq. 9's limits (grown beyond 30 deg)")
    print(f"{'design':<22} {'kp':>8} {'kd[s]':>8} {'max Mp[deg]':>12} {'at':>4} {'min rise margin[s]':>19} {'at':>4} "
          f"{'min settling margin[s]':>23} {'at':>4} {'sum J':>8}")
    for label, r in result.items():
        print(f"{label:<22} {r['kp']:8.3f} {r['kd_s']:8.1f} {r['max_overshoot_deg']:12.3f} {r['at_deg']:4.0f} {r['min_rise_margin_s']:19.3f} "
              f"{r['rise_at_deg']:4.0f} {r['min_settling_margin_s']:23.1f} {r['settling_at_deg']:4.0f} {r['sum_J']:8.3f}")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="reproduce.py autopilot", description="Paper 1 (autopilot, RCGA, energy loss): table, unit readings, Figs. 3-4.")
    ap.add_argument("--out", type=Path, default=Path("out/autopilot"), help="directory for the PNGs (default: out/autopilot)")
    ap.add_argument("--energy-gains", default="energy_30", help="gains file of the energy design (default: energy_30)")
    ap.add_argument("--heading-gains", default="heading_30", help="gains file of the heading-only design (default: heading_30)")
    ap.add_argument("--duration", type=float, default=TuningProblem.duration, help="step-response length in s, as in tuning (default: %(default)s)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of tables")
    ap.add_argument("--sweep", nargs="+", metavar="GAINS", type=_design,
                    help="instead: each design (a gains file's name, or KP,KD) on every course change from 5 to 90 deg, against eq. 9's limits")
    ap.add_argument("--sweep-step", type=float, default=5.0, help="course-change step of --sweep [deg] (default 5)")
    ap.add_argument("--turn-rate", type=float, help="--sweep through the rate-limited course reference at this rate of turn [deg/min]")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    vessel = load_vessel("ore_carrier")
    if args.sweep:
        result = sweep(vessel, args.sweep, args.sweep_step, args.duration, args.turn_rate)
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            print_sweep(result, args.sweep_step, args.turn_rate)
        return 0
    e, h = load_gains(args.energy_gains), load_gains(args.heading_gains)
    designs = {"heading": (h.kp, h.kd), "energy": (e.kp, e.kd)}
    ours = {k: _metrics_30(vessel, kp, kd, args.duration) for k, (kp, kd) in designs.items()}
    interp = _interpretations(vessel.params.time_scale)
    paper_gains = {name: _metrics_30(vessel, kp, kd, args.duration) | {"kp": kp, "kd_s": kd} for name, (kp, kd) in interp.items()}
    # rise/settling definitions on the paper's gains read as printed and on our energy design
    definitions = {}
    for label, kw in {"10-90 %, 2 %": {}, "0-100 %, 2 %": {"rise_low": 0.0, "rise_high": 1.0}, "0-90 %, 2 %": {"rise_low": 0.0}, "10-90 %, 5 %": {"settling_band": 0.05}}.items():
        definitions[label] = {name: {k: float(v[0]) for k, v in _metrics_30(vessel, kp, kd, args.duration, **kw).items() if k in ("rise_time_s", "settling_time_s")} for name, (kp, kd) in {"energy (ours)": designs["energy"], "heading (ours)": designs["heading"], "paper gains /57.3": interp["rudder deg per heading rad (/57.3)"]}.items()}

    args.out.mkdir(parents=True, exist_ok=True)
    _plot_fig3(args.out / "fig3_course_change_30.png", vessel, designs | {"paper gains /57.3": interp["rudder deg per heading rad (/57.3)"]}, args.duration)
    fig4 = _plot_fig4(args.out / "fig4_course_sequence.png", vessel, {"energy": designs["energy"], "paper gains /57.3": interp["rudder deg per heading rad (/57.3)"]})

    def flat(d):
        return {k: float(np.asarray(v).reshape(-1)[0]) for k, v in d.items() if not k.startswith("_")}

    report = {
        "paper": PAPER,
        "ours": {k: flat(v) | {"kp": designs[k][0], "kd_s": designs[k][1], "rudder_ranges": v["_rudder_ranges"]} for k, v in ours.items()},
        "paper_gains": {k: flat(v) for k, v in paper_gains.items()},
        "definitions": definitions,
        "fig4_overshoots": fig4,
        "figures": [str(args.out / "fig3_course_change_30.png"), str(args.out / "fig4_course_sequence.png")],
    }
    for key in ("J_mean_rad", "J_mean_deg2", "J_integral_deg2_s", "J_sum_samples_deg2"):
        report.setdefault("energy_saving_pct", {})[key] = 100.0 * (1.0 - report["ours"]["energy"][key] / report["ours"]["heading"][key])
    report["energy_saving_pct"]["paper"] = 100.0 * (1.0 - PAPER["energy"]["energy_loss"] / PAPER["heading"]["energy_loss"])
    report["paper_like_heading"] = paper_like_heading(vessel, args.duration, report["ours"]["energy"]["J_mean_rad"])
    if args.json:
        print(json.dumps(report, indent=2))
        return 0

    print("Paper 1 (Ahn et al. 2009), course change 0 -> 30 deg: paper vs ours (same definitions as tuning: rise 10-90 %, settling 2 %)")
    print(f"{'design':<26} {'Mp[deg]':>8} {'t_r[s]':>8} {'t_s[s]':>8} {'ess[deg]':>9} {'energy loss':>14}")
    for k, label in (("heading", "heading error only"), ("energy", "energy + constraints")):
        pp, oo = PAPER[k], report["ours"][k]
        print(f"{label + ' (paper)':<26} {pp['overshoot_deg']:8.2f} {pp['rise_time_s']:8.2f} {pp['settling_time_s']:8.2f} {pp['ess_deg']:9.2f} {pp['energy_loss']:14.1f}")
        print(f"{label + ' (ours)':<26} {oo['overshoot_deg']:8.2f} {oo['rise_time_s']:8.2f} {oo['settling_time_s']:8.2f} {oo['ess_deg']:9.3f} {oo['J_mean_rad']:14.4f}   kp={oo['kp']:.2f} kd={oo['kd_s']:.1f} s")
    s = report["energy_saving_pct"]
    print(f"energy design saves {s['J_mean_rad']:.1f} % of J (paper {s['paper']:.1f} %); in other normalisations: "
          f"mean deg^2 {s['J_mean_deg2']:.1f} %, integral deg^2 s {s['J_integral_deg2_s']:.1f} %")
    pl = report["paper_like_heading"]
    if pl["designs"]:
        nn = pl["nearest"]
        print(f"against a heading-only design like the paper's (overshoot {nn['overshoot_deg']:.2f} deg, rise {nn['rise_time_s']:.1f} s, "
              f"kp={nn['kp']:.2f} kd={nn['kd_s']:.0f} s; J {nn['J_mean_rad']:.4f}) it saves {nn['saving_pct']:.1f} %; over the "
              f"{pl['designs']} grid designs with overshoot {PAPER_LIKE_BOX['overshoot_deg']} deg and rise {PAPER_LIKE_BOX['rise_time_s']} s: "
              f"{pl['saving_pct_range'][0]:.1f} to {pl['saving_pct_range'][1]:.1f} % (within the box, the faster the rise, the larger J)")
    print("rudder angle (and its command) after the turn [deg]:")
    for k in ("heading", "energy"):
        print(f"  {k:<8} " + "; ".join(f"{w['from_s']:.0f}-{w['to_s']:.0f} s {w['rudder_deg'][0]:+.1f}..{w['rudder_deg'][1]:+.1f} "
                                       f"({w['command_deg'][0]:+.1f}..{w['command_deg'][1]:+.1f})" for w in report["ours"][k]["rudder_ranges"]))
    print("J normalisations of ours (paper: 304343.9 heading, 288676.7 energy):")
    for k in ("heading", "energy"):
        oo = report["ours"][k]
        print(f"  {k:<8} mean rad {oo['J_mean_rad']:.4f}  mean deg^2 {oo['J_mean_deg2']:.1f}  integral deg^2 s {oo['J_integral_deg2_s']:.0f}  sum of samples deg^2 {oo['J_sum_samples_deg2']:.0f}")
    print("\nThe paper's gains (Kp=468.07, Kd=10506.53) through our model, by unit reading:")
    print(f"{'reading':<36} {'kp':>8} {'kd[s]':>9} {'Mp[deg]':>8} {'t_r[s]':>8} {'t_s[s]':>8} {'J':>8}")
    for k, v in report["paper_gains"].items():
        print(f"{k:<36} {v['kp']:8.2f} {v['kd_s']:9.1f} {v['overshoot_deg']:8.3f} {v['rise_time_s']:8.2f} {v['settling_time_s']:8.2f} {v['J_mean_rad']:8.4f}")
    print("\nRise / settling definitions (s):")
    for label, d in definitions.items():
        print(f"  {label:<14} " + "  ".join(f"{n}: t_r {v['rise_time_s']:.1f}, t_s {v['settling_time_s']:.1f}" for n, v in d.items()))
    print("\nFig. 4 sequence overshoots [deg]:")
    for name, rows in fig4.items():
        print(f"  {name:<18} " + ", ".join(f"{r['from_deg']:+.0f}->{r['to_deg']:+.0f}: {r['overshoot_deg']:.3f}" for r in rows))
    print(f"\nfigures: {', '.join(report['figures'])}")
    return 0
