"""Paper 2's roll-control cases: the designs, the time-domain runs of each table, the linear expectation beside them.

Each controlled run is compared with an uncontrolled run of the same sea (same seed): regular waves by roll
amplitude, irregular waves by roll RMS, both over the window given below (:mod:`ship_bridge.reproduce.roll_loop`
runs them). Designs use the plant's own constant-coefficient model (:func:`ship_sim.cruise.model.linear_model`)
for the same speed and pod dynamics.

Irregular cases run on several seas (seeds) and report the mean and spread, because one 200 s RMS window of a
21.5 s roll swings by +-10-15 points with the random phases; orderings are counted seed by seed on the same sea.
Beside them, the expected reduction of the linear closed loop (:mod:`roll_stabilizer.analysis`), which has no
seed and no saturation. ``mapper`` runs the per-speed and per-seed tasks (:data:`roll_loop.Mapper`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from roll_stabilizer.config import DesignMethod, StabilizerConfig
from roll_stabilizer.controller import FwLqrController
from roll_stabilizer.stabilizer import StabilizerDesign, design_stabilizer, plant_family
from ship_base.units import DEG
from ship_bridge.reproduce.roll_loop import T_END, Mapper, _serial, amplitude, build_ship, mean_sd, reduction, rms, simulate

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


@dataclass(frozen=True)
class Protocol:
    """How long an irregular-sea run lasts and where its roll RMS is taken [s] (paper: 400 s, 200-400 s).

    The switch-on time is the stabilizer configuration's (``switch_on_time``).
    """

    t_end: float = T_END
    window: tuple[float, float] = IRREGULAR_WINDOW


def _irregular_seed(job: tuple) -> tuple[float, dict[str, float], dict]:
    """One seed of :func:`run_irregular`: the uncontrolled roll RMS [rad], each design's reduction [%], and (when
    asked) the traces of this seed, ``{"none": trace, name: (trace, design)}``."""
    sea, seed, switch_on, protocol, designs, keep = job
    ship = build_ship(23.0, sea.waves(), seed)
    ref = simulate(ship, None, switch_on, protocol.t_end)
    r0 = rms(ref, protocol.window)
    reductions, traces = {}, ({"none": ref} if keep else {})
    for name, d in designs.items():
        tr = simulate(ship, d.controller, switch_on, protocol.t_end)
        reductions[name] = reduction(rms(tr, protocol.window), r0)
        if keep:
            traces[name] = (tr, d)
    return r0, reductions, traces


def run_irregular(base: StabilizerConfig, sea: Sea, seeds: Sequence[int], low_gain: float, mapper: Mapper = _serial,
                  protocol: Protocol = Protocol()) -> tuple[dict, dict]:
    """23 kn, fin + pod: LQR vs FW-LQR (wave-peak weight), and the four weighting cases.

    Each case runs ``protocol`` (the paper's: 400 s, on at 200 s, RMS over 200-400 s) on every seed's
    sea, against the uncontrolled run of the same sea, and is also evaluated in the frequency
    domain (:func:`expected_reduction`). The orderings are judged seed by seed (paired: same sea).
    ``mapper`` runs the seeds (:func:`_irregular_seed`, in order; traces kept of the first).
    """
    design_ship, designs, roll_peak = irregular_designs(base, sea, low_gain)
    cfg = _config(base, actuators=("fin", "pod"))
    per_seed: dict[str, list[float]] = {name: [] for name in designs}
    off_deg = []
    traces: dict[str, Any] = {}
    jobs = [(sea, seed, cfg.switch_on_time, protocol, designs, i == 0) for i, seed in enumerate(seeds)]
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
                                margin_pct=mean_sd([a - b for a, b in zip(per_seed["wave_peak"], per_seed["lqr"])]),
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
    sea, seed, switch_on, protocol, designs, keep = job
    ref = simulate(build_ship(7.0, sea.waves(), seed), None, switch_on, protocol.t_end)
    r0 = rms(ref, protocol.window)
    out, traces = {}, ({"none": ref} if keep else {})
    for wd, by_label in designs.items():
        ship = build_ship(7.0, sea.waves(), seed, pod_natural_frequency=wd)
        for label, d in by_label.items():
            tr = simulate(ship, d.controller, switch_on, protocol.t_end)
            out[(wd, label)] = (reduction(rms(tr, protocol.window), r0),
                                math.degrees(float(np.max(np.abs(tr.pod_rate[tr.t >= switch_on])))))
            if label == "fixed" and keep:
                traces[wd] = tr
    return r0, out, traces


def run_pod_rate(base: StabilizerConfig, sea: Sea, seeds: Sequence[int], mapper: Mapper = _serial,
                 protocol: Protocol = Protocol()) -> tuple[list[dict], dict]:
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
    jobs = [(sea, seed, cfg.switch_on_time, protocol, designs, i == 0) for i, seed in enumerate(seeds)]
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


def regular_orderings(rows: list[dict]) -> dict:
    """Table 3's orderings: at 23 kn fin + pod > fin > pod; at 7 kn fin + pod > pod > fin."""
    red = {(r["speed_kn"], r["actuators"]): r["reduction_pct"] for r in rows}
    return {"23kn_finpod_fin_pod": bool(red[(23.0, "fin+pod")] > red[(23.0, "fin")] > red[(23.0, "pod")]),
            "7kn_finpod_pod_fin": bool(red[(7.0, "fin+pod")] > red[(7.0, "pod")] > red[(7.0, "fin")])}

