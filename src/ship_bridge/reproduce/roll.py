"""``scripts/reproduce.py roll``: paper 2's roll-control results, our numbers beside the paper's.

Every case runs the plant the node uses (:class:`ship_sim.cruise.vessel.CruiseShip`, its ``step``)
with commands from the stabilizer's controller (:func:`roll_stabilizer.controller.step`) in a plain
Python loop, no ROS. Each controlled run is compared with an uncontrolled run of the same sea
(same seed): regular waves by roll amplitude, irregular waves by roll RMS, both over the window
after switch-on given below. Designs use the plant's own constant-coefficient model
(:func:`ship_sim.cruise.model.linear_model`) for the same speed and pod dynamics.

Irregular cases run on several seas (seeds) and report the mean and spread, because one 200 s RMS
window of a 21.5 s roll swings by +-10-15 points with the random phases; orderings are counted seed
by seed on the same sea. Beside them, the expected reduction of the linear closed loop
(:mod:`roll_stabilizer.analysis`), which has no seed and no saturation.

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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from roll_stabilizer.config import DesignMethod, StabilizerConfig, load_stabilizer_config
from roll_stabilizer.controller import FwLqrController, step
from roll_stabilizer.statespace import ALPHA, DELTA, DELTA_RATE, PHI, PSI
from roll_stabilizer.stabilizer import StabilizerDesign, design_stabilizer, plant_family
from ship_base.units import DEG
from ship_base.figures import headless_pyplot

#: ``mapper(fn, items) -> [fn(item) for item in items]``: how the per-seed (per-speed) runs are carried out.
Mapper = Callable[[Callable, Sequence[Any]], list]


def _serial(fn: Callable, items: Sequence[Any]) -> list:
    """Run the items one after another in this process."""
    return [fn(item) for item in items]


T_END = 400.0  # s, paper
#: Regular waves run to steady state: the paper's window 300-400 s catches the uncontrolled roll still building
#: (roll decays over 1 / (zeta omega) of 80-140 s), so both runs last 1,200 s and are compared in the last 100 s.
REGULAR_T_END = 1200.0  # s
REGULAR_WINDOW = (1100.0, 1200.0)  # s: steady state, long after switch-on at 200 s (amplitude = half peak-to-peak)
IRREGULAR_WINDOW = (200.0, 400.0)  # s: everything after switch-on (RMS)
BEAM = 90.0 * DEG
REGULAR_FREQUENCY = 0.3  # rad/s: Table 3's 1 m beam waves (the roll-spectrum peak, paper)
TABLE3_ACTUATORS = (("fin",), ("pod",), ("fin", "pod"))

# The paper's numbers (digest: shared/papers/README.md, section 2).
PAPER_REGULAR = {(23.0, ("fin",)): 76.7, (23.0, ("pod",)): 47.7, (23.0, ("fin", "pod")): 90.1,
                 (7.0, ("fin",)): 25.6, (7.0, ("pod",)): 38.3, (7.0, ("fin", "pod")): 52.3}
PAPER_IRREGULAR = {"lqr": 67.5, "fwlqr": 79.3}
PAPER_WEIGHTING = {"nominal": 73.2, "roll_peak": 76.5, "wave_peak": 80.2, "wave_peak_low": 73.3}
#: Table 5 as printed: omega_d [rad/s] -> (max pod rate [printed rad/s, read deg/s], roll RMS reduction [%]).
PAPER_TABLE5 = {3.0: (1.37, -11.46), 2.0: (3.05, 8.35), 0.8: (7.69, 25.51), 0.4: (11.58, 31.13)}
#: Slower pods than the paper's, to find where the fixed design starts to amplify roll (no paper value).
EXTRA_OMEGA_D = (0.3, 0.2)


@dataclass(frozen=True)
class Trace:
    """Time histories of one run (SI)."""

    t: np.ndarray
    wave: np.ndarray
    roll: np.ndarray
    yaw: np.ndarray
    fin: np.ndarray
    pod: np.ndarray
    pod_rate: np.ndarray


def _vessel_data(pod_natural_frequency: Optional[float], overrides: Optional[Mapping[str, Any]] = None) -> tuple[dict[str, Any], str]:
    from ship_sim.vessel import read_vessel_file

    path, _, _, data = read_vessel_file("cruise_ship")
    for block, values in (overrides or {}).items():  # {"pods": {"kt_coefficients": [...]}, "speed_kn": 7.0, ...}
        data[block] = {**data[block], **values} if isinstance(values, Mapping) else values
    if pod_natural_frequency is not None:
        data["pods"] = {**data["pods"], "natural_frequency_rad_s": float(pod_natural_frequency)}
    return data, str(path)


def build_ship(speed_kn: float, waves: Any, seed: int, pod_natural_frequency: Optional[float] = None,
               overrides: Optional[Mapping[str, Any]] = None):
    """The node's cruise ship at ``speed_kn`` [kn] in ``waves`` (a ``WavesConfig``).

    Optionally with another pod omega_d [rad/s], or ``overrides`` of the vessel file's blocks
    (``{"roll_damping": {"bilge_keel_length_m": 90.0}}``: a sensitivity run).
    """
    from ship_base.config import load
    from ship_sim.cruise.params import CruiseShipParams
    from ship_sim.cruise.vessel import build_cruise_ship

    data, where = _vessel_data(pod_natural_frequency, overrides)
    return build_cruise_ship(load(CruiseShipParams, {**data, "speed_kn": speed_kn}, where), seed, waves)


def simulate(ship, controller: Optional[FwLqrController], switch_on: float, t_end: float = T_END, hold_heading: bool = True) -> Trace:
    """Run ``ship`` for ``t_end`` s with the stabilizer switched on at ``switch_on`` s.

    With ``hold_heading`` the stabilizer regulates psi relative to the heading at switch-on (the
    course the ship is on then, as an autopilot setpoint would be) rather than to the initial 0.
    """
    dt = ship.sample_period
    n = int(round(t_end / dt))
    t = np.arange(n) * dt
    out = np.empty((n, 6))
    x = ship.initial_state()
    xi = None if controller is None else controller.initial_state()
    psi_ref = 0.0
    on = False
    for k in range(n):
        if controller is None:
            u = np.zeros(2)
        else:
            if not on and t[k] >= switch_on:
                on = True
                psi_ref = x[PSI] if hold_heading else 0.0
            xs = np.array(x[:8], dtype=float)
            xs[PSI] -= psi_ref
            u, xi = step(controller, xi, xs, dt, active=on)
        out[k] = (ship.wave_elevation(t[k]), x[PHI], x[PSI], x[ALPHA], x[DELTA], x[DELTA_RATE])
        x = ship.step(t[k], x, u)
    return Trace(t=t, wave=out[:, 0], roll=out[:, 1], yaw=out[:, 2], fin=out[:, 3], pod=out[:, 4], pod_rate=out[:, 5])


def amplitude(trace: Trace, window: tuple[float, float]) -> float:
    """Half the peak-to-peak roll in ``window`` [rad]."""
    sel = (trace.t >= window[0]) & (trace.t < window[1])
    return 0.5 * float(np.ptp(trace.roll[sel]))


def rms(trace: Trace, window: tuple[float, float]) -> float:
    """Roll RMS in ``window`` [rad]."""
    sel = (trace.t >= window[0]) & (trace.t < window[1])
    return float(np.sqrt(np.mean(trace.roll[sel] ** 2)))


def reduction(controlled: float, reference: float) -> float:
    """Reduction in percent: ``100 (1 - controlled / reference)``; negative when control makes it worse."""
    return 100.0 * (1.0 - controlled / reference)


# --------------------------------------------------------------------------------------------
# Cases
# --------------------------------------------------------------------------------------------


def _config(base: StabilizerConfig, **changes: Any) -> StabilizerConfig:
    """``base`` with fields replaced (Enums and tuples re-validated by ``__post_init__``)."""
    return replace(base, **changes)


def _fw(base: StabilizerConfig, peak: Optional[float], gain: float) -> StabilizerConfig:
    rw = replace(base.fwlqr.roll_weight, peak_frequency=peak, peak_gain=gain, coefficients=None)
    return _config(base, method=DesignMethod.FWLQR.value, fwlqr=replace(base.fwlqr, roll_weight=rw))


def _design(cfg: StabilizerConfig, ship) -> StabilizerDesign:
    return design_stabilizer(cfg, plant_family(ship), ship.sample_period)


def roll_spectrum_peak(ship, hs: float, t0: float) -> float:
    """Frequency of the peak of the uncontrolled roll spectrum |RAO_phi|^2 S(w) in beam seas [rad/s]."""
    from ship_sim.cruise.model import rao
    from ship_sim.cruise.waves import ittc_spectrum

    db = ship.model.db
    w = np.linspace(db.omega_min, db.omega_max, 2000)
    s = ittc_spectrum(hs, t0)(w) * np.abs(rao(ship.model, w, BEAM)[:, 1]) ** 2
    return float(w[np.argmax(s)])


def rao_reduction(ship, controller, frequency: float) -> float:
    """Steady-state roll reduction of the linear closed loop in regular beam waves of ``frequency`` [rad/s] [%]
    (:func:`roll_stabilizer.analysis.closed_loop_rao`; no saturation)."""
    from roll_stabilizer.analysis import closed_loop_rao

    at = np.array([frequency])
    h_off = abs(closed_loop_rao(ship.model, None, at, BEAM)[0, 1])
    return reduction(abs(closed_loop_rao(ship.model, controller, at, BEAM)[0, 1]), h_off)


def regular_waves():
    """Table 3's sea: 1 m regular beam waves at :data:`REGULAR_FREQUENCY` (a ``WavesConfig``)."""
    from ship_sim.cruise.params import WavesConfig

    return WavesConfig(kind="regular", amplitude=1.0, frequency=REGULAR_FREQUENCY, direction=BEAM)


def lqr_design(base: StabilizerConfig, ship, actuators: tuple[str, ...]) -> StabilizerDesign:
    """Table 3's design: LQR (``base``'s ``lqr`` weights) on ``actuators``, on the nominal plant of ``ship``."""
    return _design(_config(base, method=DesignMethod.LQR.value, actuators=actuators), ship)


def expected_table3(base: StabilizerConfig, ship) -> dict[tuple[str, ...], float]:
    """Table 3 in the linear loop for ``ship`` (its speed): reduction [%] by actuators (:func:`rao_reduction`)."""
    return {acts: rao_reduction(ship, lqr_design(base, ship, acts).controller, REGULAR_FREQUENCY) for acts in TABLE3_ACTUATORS}


def _regular_speed(job: tuple[StabilizerConfig, float]) -> tuple[list[dict], dict]:
    """Table 3 at one speed: the rows and traces of its three actuator sets (one task of :func:`run_regular`)."""
    base, speed = job
    rows, traces = [], {}
    ship = build_ship(speed, regular_waves(), 0)  # regular waves: no random phases
    ref = simulate(ship, None, base.switch_on_time, REGULAR_T_END)
    a0 = amplitude(ref, REGULAR_WINDOW)
    for acts in TABLE3_ACTUATORS:
        d = lqr_design(base, ship, acts)
        tr = simulate(ship, d.controller, base.switch_on_time, REGULAR_T_END)
        a1 = amplitude(tr, REGULAR_WINDOW)
        rows.append(dict(speed_kn=speed, actuators="+".join(acts), design_frequency_rad_s=d.design_frequency,
                         roll_amplitude_off_deg=math.degrees(a0), roll_amplitude_on_deg=math.degrees(a1),
                         reduction_pct=reduction(a1, a0), expected_pct=rao_reduction(ship, d.controller, REGULAR_FREQUENCY),
                         paper_pct=PAPER_REGULAR[(speed, acts)]))
        traces[(speed, acts)] = tr
    return rows, traces


def run_regular(base: StabilizerConfig, mapper: Mapper = _serial) -> tuple[list[dict], dict]:
    """Table 3: LQR, 1 m beam waves at 0.3 rad/s, 23 and 7 kn, fin / pod / fin + pod.

    ``expected_pct`` is the steady-state reduction of the linear closed loop at 0.3 rad/s
    (:func:`rao_reduction`). ``mapper`` runs the two speeds (in order).
    """
    rows, traces = [], {}
    for r, tr in mapper(_regular_speed, [(base, speed) for speed in (23.0, 7.0)]):
        rows += r
        traces.update(tr)
    return rows, traces


@dataclass(frozen=True)
class Sea:
    """An ITTC beam sea: significant height [m], modal period [s], label."""

    hs: float
    t0: float
    label: str

    @property
    def peak(self) -> float:
        """Wave-spectrum peak 2 pi / T0 [rad/s]."""
        return 2.0 * math.pi / self.t0

    def waves(self):
        """The plant's ``WavesConfig`` of this sea, abeam (``BEAM``)."""
        from ship_sim.cruise.params import WavesConfig

        return WavesConfig(kind="irregular", significant_height=self.hs, modal_period=self.t0, direction=BEAM)


def expected_reduction(ship, controller: FwLqrController, sea: Sea, stability_frequency: float) -> float:
    """Expected roll RMS reduction [%] of the linear closed loop in a stationary ``sea`` (no saturation).

    :func:`roll_stabilizer.analysis.closed_loop_rao` integrated over the ITTC spectrum, against the
    open loop. NaN when the closed loop of the constant-coefficient model at ``stability_frequency``
    [rad/s] (the design frequency) is unstable: no stationary RMS exists.
    """
    from roll_stabilizer.analysis import closed_loop_poles, closed_loop_rao, spectral_rms
    from ship_sim.cruise.model import linear_model
    from ship_sim.cruise.waves import ittc_spectrum

    db = ship.model.db
    omega = np.linspace(db.omega_min, db.omega_max, 2000)
    lm = linear_model(ship.model, stability_frequency)
    if np.max(closed_loop_poles(lm.A, lm.B, controller).real) >= 0.0:
        return float("nan")
    s = ittc_spectrum(sea.hs, sea.t0)(omega)
    off = spectral_rms(closed_loop_rao(ship.model, None, omega, BEAM)[:, 1], s, omega)
    on = spectral_rms(closed_loop_rao(ship.model, controller, omega, BEAM)[:, 1], s, omega)
    return reduction(on, off)


def expected_reductions(ship, designs: Mapping[str, StabilizerDesign], sea: Sea) -> dict[str, float]:
    """:func:`expected_reduction` of each design in ``sea``, stable at its own design frequency [%]."""
    return {name: expected_reduction(ship, d.controller, sea, d.design_frequency) for name, d in designs.items()}


def mean_sd(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value) of per-seed results."""
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def irregular_designs(base: StabilizerConfig, sea: Sea, low_gain: float,
                      design_ship: Any = None) -> tuple[Any, dict[str, StabilizerDesign], float]:
    """The irregular-sea cases at 23 kn on fins and pods: LQR and the four FW-LQR weightings.

    Returns the design ship (``design_ship``, or the cruise ship at 23 kn with no waves, built
    here), the designs by case name and the roll-spectrum peak [rad/s].
    """
    if design_ship is None:
        design_ship = build_ship(23.0, None, 0)
    cfg = _config(base, actuators=("fin", "pod"))
    gain = cfg.fwlqr.roll_weight.peak_gain
    roll_peak = roll_spectrum_peak(design_ship, sea.hs, sea.t0)
    cases = {
        "lqr": _config(cfg, method=DesignMethod.LQR.value),
        "nominal": _fw(cfg, None, gain),
        "roll_peak": _fw(cfg, roll_peak, gain),
        "wave_peak": _fw(cfg, sea.peak, gain),
        "wave_peak_low": _fw(cfg, sea.peak, low_gain),
    }
    return design_ship, {name: _design(c, design_ship) for name, c in cases.items()}, roll_peak


def _irregular_seed(job: tuple) -> tuple[float, dict[str, float], dict]:
    """One seed of :func:`run_irregular`: the uncontrolled roll RMS [rad], each design's reduction [%], and (when
    asked) the traces of this seed, ``{"none": trace, name: (trace, design)}``."""
    sea, seed, switch_on, designs, keep = job
    ship = build_ship(23.0, sea.waves(), seed)
    ref = simulate(ship, None, switch_on)
    r0 = rms(ref, IRREGULAR_WINDOW)
    reductions, traces = {}, ({"none": ref} if keep else {})
    for name, d in designs.items():
        tr = simulate(ship, d.controller, switch_on)
        reductions[name] = reduction(rms(tr, IRREGULAR_WINDOW), r0)
        if keep:
            traces[name] = (tr, d)
    return r0, reductions, traces


def run_irregular(base: StabilizerConfig, sea: Sea, seeds: Sequence[int], low_gain: float, mapper: Mapper = _serial) -> tuple[dict, dict]:
    """23 kn, fin + pod: LQR vs FW-LQR (wave-peak weight), and the four weighting cases.

    Each case runs the paper's protocol (400 s, on at 200 s, RMS over 200-400 s) on every seed's
    sea, against the uncontrolled run of the same sea, and is also evaluated in the frequency
    domain (:func:`expected_reduction`). The orderings are judged seed by seed (paired: same sea).
    ``mapper`` runs the seeds (:func:`_irregular_seed`, in order; traces kept of the first).
    """
    design_ship, designs, roll_peak = irregular_designs(base, sea, low_gain)
    cfg = _config(base, actuators=("fin", "pod"))
    per_seed: dict[str, list[float]] = {name: [] for name in designs}
    off_deg = []
    traces: dict[str, Any] = {}
    jobs = [(sea, seed, cfg.switch_on_time, designs, i == 0) for i, seed in enumerate(seeds)]
    for r0, reductions, seed_traces in mapper(_irregular_seed, jobs):
        off_deg.append(math.degrees(r0))
        for name, value in reductions.items():
            per_seed[name].append(value)
        traces.update(seed_traces)
    out: dict[str, Any] = dict(sea=sea.label, significant_height_m=sea.hs, modal_period_s=sea.t0, wave_peak_rad_s=sea.peak,
                               roll_spectrum_peak_rad_s=roll_peak, seeds=list(seeds), roll_rms_off_deg=float(np.mean(off_deg)), cases={})
    for name, d in designs.items():
        mean, sd = mean_sd(per_seed[name])
        paper = PAPER_IRREGULAR["lqr"] if name == "lqr" else PAPER_WEIGHTING[name]
        out["cases"][name] = dict(design_frequency_rad_s=d.design_frequency, weight_peak_rad_s=None if d.w11 is None else _peak_of(d),
                                  weight_peak_gain=None if d.w11 is None else float(np.max(d.w11.magnitude(np.linspace(0.01, 3, 3000)))),
                                  reduction_pct=mean, reduction_sd_pct=sd, reduction_per_seed_pct=per_seed[name],
                                  expected_pct=expected_reduction(design_ship, d.controller, sea, d.design_frequency), paper_pct=paper, design_time_s=d.design_time)
    c = out["cases"]
    others = ("nominal", "roll_peak", "wave_peak_low")
    best = [all(per_seed["wave_peak"][i] > per_seed[o][i] for o in others) for i in range(len(seeds))]
    out["orderings"] = {
        "fwlqr_beats_lqr": dict(seeds_won=sum(a > b for a, b in zip(per_seed["wave_peak"], per_seed["lqr"])), of=len(seeds),
                                expected=c["wave_peak"]["expected_pct"] > c["lqr"]["expected_pct"]),
        "wave_peak_best_of_four": dict(seeds_won=sum(best), of=len(seeds),
                                       expected=all(c["wave_peak"]["expected_pct"] > c[o]["expected_pct"] for o in others)),
    }
    return out, traces


def _peak_of(d: StabilizerDesign) -> float:
    w = np.linspace(0.01, 3.0, 3000)
    return float(w[np.argmax(d.w11.magnitude(w))])


def _pod_rate_seed(job: tuple) -> tuple[float, dict, dict]:
    """One seed of :func:`run_pod_rate`: the uncontrolled roll RMS [rad]; per ``(omega_d, "fixed" | "redesigned")`` the
    reduction [%] and the run's peak pod rate [deg/s]; and (when asked) the traces ``{"none": ref, omega_d: fixed}``."""
    sea, seed, switch_on, designs, keep = job
    ref = simulate(build_ship(7.0, sea.waves(), seed), None, switch_on)
    r0 = rms(ref, IRREGULAR_WINDOW)
    out, traces = {}, ({"none": ref} if keep else {})
    for wd, by_label in designs.items():
        ship = build_ship(7.0, sea.waves(), seed, pod_natural_frequency=wd)
        for label, d in by_label.items():
            tr = simulate(ship, d.controller, switch_on)
            out[(wd, label)] = (reduction(rms(tr, IRREGULAR_WINDOW), r0),
                                math.degrees(float(np.max(np.abs(tr.pod_rate[tr.t >= switch_on])))))
            if label == "fixed" and keep:
                traces[wd] = tr
    return r0, out, traces


def run_pod_rate(base: StabilizerConfig, sea: Sea, seeds: Sequence[int], mapper: Mapper = _serial) -> tuple[list[dict], dict]:
    """Table 5: 7 kn, FW-LQR (wave-peak weight), pods only, omega_d = 3.0, 2.0, 0.8, 0.4 rad/s (and slower).

    The primary reading ("fixed") keeps the gain designed for the vessel file's pod (omega_d 3 rad/s)
    while the pod is slowed, as a ship's stabilizer would be tuned once for its catalogue pod; the
    paper's "a slow pod makes roll worse" is then a closed loop that the slow pod destabilises
    (``fixed_max_real_pole_per_s`` > 0: roll grows until the pod saturates). "Redesigned" designs the gain
    knowing each omega_d: an LQR that knows its actuator never amplifies the roll this way.
    ``mapper`` runs the seeds (:func:`_pod_rate_seed`, in order; traces kept of the first).
    """
    from roll_stabilizer.analysis import closed_loop_poles
    from ship_sim.cruise.model import linear_model

    cfg = _fw(_config(base, actuators=("pod",)), sea.peak, base.fwlqr.roll_weight.peak_gain)
    fixed = _design(cfg, build_ship(7.0, None, 0))  # designed for the catalogue pod (omega_d of the vessel file)
    cases = {**PAPER_TABLE5, **{wd: (None, None) for wd in EXTRA_OMEGA_D}}
    plants = {wd: build_ship(7.0, None, 0, pod_natural_frequency=wd) for wd in cases}
    designs = {wd: {"fixed": fixed, "redesigned": _design(cfg, plant)} for wd, plant in plants.items()}
    jobs = [(sea, seed, cfg.switch_on_time, designs, i == 0) for i, seed in enumerate(seeds)]
    per_seed = mapper(_pod_rate_seed, jobs)
    traces: dict[Any, Any] = {}
    for _, _, seed_traces in per_seed:
        traces.update(seed_traces)
    rows = []
    for wd, (paper_rate, paper_red) in cases.items():
        lm = linear_model(plants[wd].model, fixed.design_frequency)
        result: dict[str, Any] = dict(omega_d_rad_s=wd, paper_max_rate=paper_rate, paper_pct=paper_red,
                                      fixed_max_real_pole_per_s=float(np.max(closed_loop_poles(lm.A, lm.B, fixed.controller).real)))
        for label, d in designs[wd].items():
            red = [out[(wd, label)][0] for _, out, _ in per_seed]
            rate = [out[(wd, label)][1] for _, out, _ in per_seed]
            mean, sd = mean_sd(red)
            result.update({f"{label}_reduction_pct": mean, f"{label}_reduction_sd_pct": sd, f"{label}_reduction_per_seed_pct": red,
                           f"{label}_max_pod_rate_deg_s": float(np.mean(rate)),  # mean over seeds of each run's peak
                           f"{label}_expected_pct": expected_reduction(plants[wd], d.controller, sea, d.design_frequency)})
        rows.append(result)
    return rows, traces


def makes_roll_worse(per_seed_pct: Sequence[float]) -> Optional[bool]:
    """True if the mean reduction over the seeds is below zero by more than two standard errors, False if above
    zero by as much, None if the difference lies inside the spread (it decides nothing)."""
    red = np.asarray(per_seed_pct, dtype=float)
    mean, se = float(red.mean()), float(red.std(ddof=1) / math.sqrt(red.size)) if red.size > 1 else math.inf
    return True if mean + 2 * se < 0 else False if mean - 2 * se > 0 else None


def pod_rate_orderings(rows: list[dict]) -> dict:
    """Table 5's claims on the fixed design, decided on the paper's four pods only: the reduction rises with the
    pod's rate; the slowest pod makes roll worse (:func:`makes_roll_worse`). The slowest of the extra pods
    (no paper value) is reported beside, as an extra."""
    paper = sorted((r for r in rows if r["omega_d_rad_s"] in PAPER_TABLE5), key=lambda r: r["fixed_max_pod_rate_deg_s"])
    extra = sorted((r for r in rows if r["omega_d_rad_s"] not in PAPER_TABLE5), key=lambda r: r["fixed_max_pod_rate_deg_s"])
    out = dict(rises_with_rate=bool(np.all(np.diff([r["fixed_reduction_pct"] for r in paper]) > 0)),
               slowest_makes_roll_worse=makes_roll_worse(paper[0]["fixed_reduction_per_seed_pct"]),
               slowest_rate_deg_s=paper[0]["fixed_max_pod_rate_deg_s"])
    if extra:
        out.update(extra_slowest_makes_roll_worse=makes_roll_worse(extra[0]["fixed_reduction_per_seed_pct"]),
                   extra_slowest_rate_deg_s=extra[0]["fixed_max_pod_rate_deg_s"])
    return out


def design_timing(base: StabilizerConfig, repeats: int = 5) -> dict:
    """Wall time of nominal-plant search + FW-LQR at 23 kn (median of ``repeats``) [s]."""
    ship = build_ship(23.0, None, 0)
    cfg = _config(base, design_frequency=None)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        d = _design(cfg, ship)
        times.append(time.perf_counter() - start)
    return dict(nominal_frequency_rad_s=d.design_frequency, design_time_median_s=float(np.median(times)),
                design_time_min_s=float(np.min(times)), paper_nominal_frequency_rad_s=0.18)


# --------------------------------------------------------------------------------------------
# Figures (degrees at the human edge)
# --------------------------------------------------------------------------------------------


def figure_regular(traces: dict, out: Path, switch_on: float) -> list[str]:
    """Figs. 11-16: wave, roll, yaw, fin and pod angles of the six regular-wave cases."""
    plt = headless_pyplot()
    names = []
    for number, ((speed, acts), tr) in zip(range(11, 17), traces.items()):
        fig, ax = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
        ax[0].plot(tr.t, tr.wave)
        ax[0].set_ylabel("wave elevation [m]")
        ax[1].plot(tr.t, np.degrees(tr.roll))
        ax[1].set_ylabel("roll [deg]")
        ax[2].plot(tr.t, np.degrees(tr.yaw))
        ax[2].set_ylabel("yaw [deg]")
        ax[3].plot(tr.t, np.degrees(tr.fin), label="fin")
        ax[3].plot(tr.t, np.degrees(tr.pod), label="pod")
        ax[3].set_ylabel("actuator angle [deg]")
        ax[3].legend(loc="upper left")
        ax[3].set_xlabel("time [s]")
        for a in ax:
            a.axvline(switch_on, color="k", lw=0.6, ls="--")
            a.grid(True, alpha=0.3)
        fig.suptitle(f"Fig. {number}: regular beam waves 1 m, 0.3 rad/s, {speed:g} kn, LQR on {' + '.join(acts)} (on at {switch_on:g} s)")
        fig.tight_layout()
        name = f"fig{number}_regular_{speed:g}kn_{'_'.join(acts)}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)
    return names


def figure_irregular(result: dict, traces: dict, out: Path, tag: str) -> list[str]:
    """Figs. 18-21: weight magnitudes, weighting cases, LQR vs FW-LQR (full and fine view)."""
    plt = headless_pyplot()
    names = []
    w = np.linspace(0.05, 2.0, 800)
    fig, ax = plt.subplots(figsize=(7, 4))
    for name in ("nominal", "roll_peak", "wave_peak", "wave_peak_low"):
        d = traces[name][1]
        ax.plot(w, d.w11.magnitude(w), label=f"{name} (peak {result['cases'][name]['weight_peak_rad_s']:.2f} rad/s)")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("|w11(jw)| [-]")
    ax.set_title(f"Fig. 18: roll weight of the four cases ({result['sea']})")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    names.append(f"fig18_weights_{tag}.png")
    fig.savefig(out / names[-1], dpi=110)
    plt.close(fig)

    def panel(keys, title, name, window):
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for k in keys:
            tr = traces[k] if k == "none" else traces[k][0]
            sel = (tr.t >= window[0]) & (tr.t <= window[1])
            label = k if k == "none" else f"{k}: {result['cases'][k]['reduction_per_seed_pct'][0]:.1f} %"
            ax[0].plot(tr.t[sel], np.degrees(tr.roll[sel]), label=label, lw=0.9)
            ax[1].plot(tr.t[sel], np.degrees(tr.yaw[sel]), label=label, lw=0.9)
        ax[0].set_ylabel("roll [deg]")
        ax[1].set_ylabel("yaw [deg]")
        ax[1].set_xlabel("time [s]")
        for a in ax:
            a.grid(True, alpha=0.3)
        ax[0].legend(loc="upper left", fontsize=8)
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)

    sea = result["sea"]
    panel(["none", "nominal", "roll_peak", "wave_peak", "wave_peak_low"], f"Fig. 19: weighting cases, 23 kn, {sea} (200-300 s)",
          f"fig19_weighting_{tag}.png", (200.0, 300.0))
    panel(["none", "lqr", "wave_peak"], f"Fig. 20: LQR vs FW-LQR, 23 kn, {sea} (on at 200 s)", f"fig20_irregular_{tag}.png", (0.0, 400.0))
    panel(["none", "lqr", "wave_peak"], f"Fig. 21: LQR vs FW-LQR, fine view 200-300 s, {sea}", f"fig21_irregular_fine_{tag}.png", (200.0, 300.0))
    return names


def figure_pod_rate(rows: list[dict], traces: dict, out: Path, tag: str, sea: str) -> list[str]:
    """Fig. 22: wave, roll and pod rate, 300-400 s, for the four omega_d."""
    plt = headless_pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ref = traces["none"]
    sel = ref.t >= 300.0
    ax[0].plot(ref.t[sel], ref.wave[sel], color="k", lw=0.8)
    ax[1].plot(ref.t[sel], np.degrees(ref.roll[sel]), color="k", lw=0.8, label="no control")
    for row in rows:
        tr = traces[row["omega_d_rad_s"]]
        lab = f"w_d {row['omega_d_rad_s']:g} rad/s: {row['fixed_reduction_per_seed_pct'][0]:.1f} %"
        ax[1].plot(tr.t[sel], np.degrees(tr.roll[sel]), lw=0.8, label=lab)
        ax[2].plot(tr.t[sel], np.degrees(tr.pod_rate[sel]), lw=0.8, label=lab)
    ax[0].set_ylabel("wave elevation [m]")
    ax[1].set_ylabel("roll [deg]")
    ax[2].set_ylabel("pod rate [deg/s]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[1].legend(loc="upper left", fontsize=8)
    fig.suptitle(f"Fig. 22: pod turning rate, FW-LQR on pods (gain for omega_d 3 rad/s), 7 kn, {sea}, first seed", fontsize=10)
    fig.tight_layout()
    name = f"fig22_pod_rate_{tag}.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return [name]


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def _num(value: Optional[float], width: int, digits: int = 2) -> str:
    return f"{'-':>{width}}" if value is None or value != value else f"{value:{width}.{digits}f}"


def regular_orderings(rows: list[dict]) -> dict:
    """Table 3's orderings: at 23 kn fin + pod > fin > pod; at 7 kn fin + pod > pod > fin."""
    red = {(r["speed_kn"], r["actuators"]): r["reduction_pct"] for r in rows}
    return {"23kn_finpod_fin_pod": bool(red[(23.0, "fin+pod")] > red[(23.0, "fin")] > red[(23.0, "pod")]),
            "7kn_finpod_pod_fin": bool(red[(7.0, "fin+pod")] > red[(7.0, "pod")] > red[(7.0, "fin")])}


def print_report(summary: dict) -> None:
    """Tables of our numbers beside the paper's, then the orderings the paper claims."""
    t = summary["design"]
    print(f"Design: nominal plant {t['nominal_frequency_rad_s']:.2f} rad/s (paper 0.18); search + FW-LQR "
          f"{1e3 * t['design_time_median_s']:.1f} ms median")
    if "regular" in summary:
        print(f"\nTable 3, regular beam waves 1 m at 0.3 rad/s, LQR: roll amplitude reduction at steady state ({REGULAR_WINDOW[0]:.0f}-{REGULAR_WINDOW[1]:.0f} s) vs no control")
        print(f"{'speed':>6} {'actuators':>10} {'off deg':>8} {'on deg':>7} {'ours %':>7} {'expected %':>11} {'paper %':>8}")
        for r in summary["regular"]:
            print(f"{r['speed_kn']:6.0f} {r['actuators']:>10} {r['roll_amplitude_off_deg']:8.2f} {r['roll_amplitude_on_deg']:7.2f} "
                  f"{r['reduction_pct']:7.1f} {r['expected_pct']:11.1f} {r['paper_pct']:8.1f}")
    for res in summary.get("irregular", []):
        n = len(res["seeds"])
        print(f"\nIrregular beam sea {res['sea']} at 23 kn, fin + pod: roll RMS reduction 200-400 s, mean +- sd over {n} seeds "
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
        print(f"\nTable 5, {res['sea']} at 7 kn, FW-LQR on pods: peak pod rate and roll RMS reduction 200-400 s, mean +- sd over {n} seeds")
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
    with contextlib.ExitStack() as stack:
        mapper: Mapper = _serial
        if args.workers or args.scheduler:
            from ship_bridge.campaign.runner import cluster_client, map_tasks

            client = stack.enter_context(cluster_client(args.workers, args.scheduler))
            mapper = lambda fn, items: map_tasks(client, fn, items, label="run", progress=not args.json)  # noqa: E731
        return _run(args, mapper)


def _run(args: argparse.Namespace, mapper: Mapper) -> int:

    base = load_stabilizer_config(args.config)
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed, args.seed + args.seeds))
    start = time.perf_counter()
    summary: dict[str, Any] = {"design": design_timing(base), "figures": [], "orderings": {}}
    figs = not args.no_figures
    if args.only in ("all", "regular"):
        summary["regular"], traces = run_regular(base, mapper)
        summary["orderings"].update(regular_orderings(summary["regular"]))
        if figs:
            summary["figures"] += figure_regular(traces, args.out, base.switch_on_time)
    for sea in _seas(args):
        tag = f"t0_{sea.t0:g}s"
        if args.only in ("all", "irregular"):
            res, traces = run_irregular(base, sea, seeds, args.low_gain, mapper)
            summary.setdefault("irregular", []).append(res)
            summary["orderings"].update({f"{k} ({tag})": v for k, v in res["orderings"].items()})
            if figs:
                summary["figures"] += figure_irregular(res, traces, args.out, tag)
        if args.only in ("all", "pod-rate"):
            rows, traces = run_pod_rate(base, sea, seeds, mapper)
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
