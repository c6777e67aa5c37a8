"""``scripts/reproduce.py fidelity``: the physics behind paper 2's numbers, and what moves them.

Two parts, both seed-free and in the linear loop (seconds per variant), so that the cause of
each difference from the paper is measured, not assumed:

1. **Physics figures** of the vessel as configured: the pods' thrust against the calm-water
   resistance (:mod:`ship_sim.cruise.resistance`) at 23 and 7 kn, the roll damping ratio and its
   components, the roll RAO's peak.
2. **Sensitivity**: paper 2's linear tables (Table 3's six reductions, the irregular-sea cases
   at SS5 T0 16 s, the SVD nominal plant) for the vessel as configured and for variants that
   change one parameter each, of the vessel or of the design (:data:`VARIANTS`).

The time-domain tables (saturation, 10 seas) are ``reproduce.py roll``; the README's fidelity
table puts both side by side.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from roll_stabilizer.config import StabilizerConfig, load_stabilizer_config
from ship_base.units import KNOT
from ship_bridge.reproduce import roll_cases as cases
from ship_bridge.reproduce.roll_loop import build_ship


@dataclass(frozen=True)
class Variant:
    """One parameter changed: ``vessel`` overrides the vessel file's blocks (see :func:`ship_bridge.reproduce.roll_loop.build_ship`),
    ``design`` changes the stabilizer configuration (None: as configured)."""

    vessel: Mapping[str, Any] = field(default_factory=dict)
    design: Optional[Callable[[StabilizerConfig], StabilizerConfig]] = None


def _lqr(q: Optional[dict] = None, r: Optional[dict] = None) -> Callable[[StabilizerConfig], StabilizerConfig]:
    def change(base: StabilizerConfig) -> StabilizerConfig:
        lqr = base.lqr
        return replace(base, lqr=replace(lqr, q=replace(lqr.q, **(q or {})), r=replace(lqr.r, **(r or {}))))
    return change


VARIANTS: dict[str, Variant] = {
    "as configured": Variant(),
    "pods: the earlier open-water curve (P/D 1.0, 2x the thrust)": Variant({"pods": {"kt_coefficients": [0.45, -0.27, -0.15]}}),
    "pods: half the thrust (K_T x 0.5)": Variant({"pods": {"kt_coefficients": [0.165, -0.12785, -0.075]}}),
    "pods: half the momentum-theory normal force": Variant({"pods": {"normal_force_factor": 0.5}}),
    "pods: no normal force (thrust vectoring only)": Variant({"pods": {"normal_force_factor": 0.0}}),
    "pods at the waterline (z 0: no direct roll moment)": Variant({"pods": {"z_m": 0.0}}),
    "roll damping: bilge keels 2x as long (120 m)": Variant({"roll_damping": {"bilge_keel_length_m": 120.0}}),
    "GM 1.0 m": Variant({"hull": {"gm_m": 1.0}}),
    "GM 0.6 m": Variant({"hull": {"gm_m": 0.6}}),
    "LQR: pod weight R 10x": Variant(design=_lqr(r={"pod": 10.0})),
    "LQR: pod weight R 100x": Variant(design=_lqr(r={"pod": 100.0})),
    "LQR: heading weight 10x": Variant(design=_lqr(q={"psi": 100.0})),
}

SPEEDS = (23.0, 7.0)  # kn: 23.0 first, the irregular cases' speed
SEA = cases.Sea(3.25, 16.0, "SS5 T0 16 s")  # the irregular cases' sea
LOW_GAINS = (1.5, 3.0, 5.0, 7.0, 10.0)  # peak gains of the "lower weight" case tried (ours: 3; the others' 10)


def roll_damping_ratio(model) -> float:
    """Damping ratio of the open-loop roll mode of the linear model at the roll natural frequency [-]."""
    from ship_sim.cruise.model import linear_model

    lm = linear_model(model, model.roll_frequency)
    lam = np.linalg.eigvals(lm.A)
    roll = lam[np.argmin(np.abs(np.abs(lam.imag) - model.roll_frequency))]
    return float(-roll.real / abs(roll))


def physics(overrides: Optional[Mapping[str, Any]] = None) -> dict[str, Any]:
    """Pod thrust vs resistance, roll damping and the roll RAO peak at 23 and 7 kn (SI, degrees where named)."""
    from ship_sim.cruise import pods
    from ship_sim.cruise.model import rao
    from ship_sim.cruise.resistance import resistance, thrust_deduction

    out: dict[str, Any] = {}
    for speed_kn in SPEEDS:
        m = build_ship(speed_kn, None, 0, overrides=overrides).model
        h, pp, u = m.hull, m.params.pods, speed_kn * KNOT
        r = resistance(h, u)
        t = thrust_deduction(h, pp.diameter)
        kt, _ = pods.kt_kn(0.0, pp.advance_ratio(u), pp)
        thrust = 2.0 * h.water_density * pp.rps(u) ** 2 * pp.diameter**4 * float(kt)
        critical = 2.0 * math.sqrt(m.restoring[1, 1] * (m.mass_rb + m.db.a(m.roll_frequency))[1, 1])
        parts = {k: getattr(m.viscous, k) / critical for k in ("friction", "eddy", "bilge_keel", "lift")}
        parts["wave (BEM)"] = float(m.db.b(m.roll_frequency)[1, 1]) / critical
        w = np.linspace(m.db.omega_min, m.db.omega_max, 4000)
        phi = np.abs(rao(m, w, cases.BEAM)[:, 1])
        out[f"{speed_kn:g} kn"] = {
            "froude": r.froude, "resistance_MN": r.total / 1e6,
            "resistance_parts_MN": {"friction (1+k)": r.friction / 1e6, "wave": r.wave / 1e6, "correlation": r.correlation / 1e6,
                                    "air": r.air / 1e6},
            "thrust_deduction": t, "thrust_needed_MN": r.total / (1.0 - t) / 1e6, "pod_thrust_MN": thrust / 1e6,
            "roll_period_s": 2.0 * math.pi / m.roll_frequency, "roll_damping_ratio": roll_damping_ratio(m),
            "roll_damping_parts": parts, "rao_peak_deg_per_m": math.degrees(float(phi.max())),
            "rao_peak_frequency_rad_s": float(w[np.argmax(phi)]),
        }
    return out


def linear_tables(base, ships: Mapping[float, Any], sea: cases.Sea = SEA, low_gain: float = 3.0) -> dict[str, Any]:
    """Paper 2's tables in the linear loop for one variant (``ships``: its ship by speed in :data:`SPEEDS`, no
    waves): Table 3, the irregular cases, the nominal plant."""
    table3 = {f"{speed_kn:g} kn {'+'.join(acts)}": value for speed_kn in SPEEDS
              for acts, value in cases.expected_table3(base, ships[speed_kn]).items()}
    ship, designs, _ = cases.irregular_designs(base, sea, low_gain, design_ship=ships[23.0])
    return {"table3": table3, "irregular": cases.expected_reductions(ship, designs, sea), "nominal_plant_rad_s": designs["nominal"].design_frequency}


def paper_values() -> dict[str, Any]:
    """The paper's numbers in the keys of :func:`linear_tables`."""
    return {"table3": {f"{s:g} kn {'+'.join(a)}": v for (s, a), v in cases.PAPER_REGULAR.items()},
            "irregular": {"lqr": cases.PAPER_IRREGULAR["lqr"], **cases.PAPER_WEIGHTING}, "nominal_plant_rad_s": 0.18}


def print_report(summary: dict[str, Any]) -> None:
    for speed, p in summary["physics"].items():
        parts = ", ".join(f"{k} {v:.4f}" for k, v in p["roll_damping_parts"].items())
        print(f"{speed}: Fn {p['froude']:.3f}; resistance {p['resistance_MN']:.2f} MN, thrust needed {p['thrust_needed_MN']:.2f} MN "
              f"(t {p['thrust_deduction']:.3f}), two pods give {p['pod_thrust_MN']:.2f} MN; roll period {p['roll_period_s']:.2f} s, "
              f"zeta {p['roll_damping_ratio']:.4f} (components: {parts}); RAO peak {p['rao_peak_deg_per_m']:.2f} deg/m "
              f"at {p['rao_peak_frequency_rad_s']:.3f} rad/s")
    paper = summary["paper"]
    keys = [("table3", k) for k in paper["table3"]] + [("irregular", k) for k in paper["irregular"]]
    names = list(summary["variants"])
    print("\n| case | paper | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for group, k in keys:
        cells = " | ".join(f"{summary['variants'][n]['tables'][group][k]:.1f}" for n in names)
        print(f"| {k} | {paper[group][k]:.1f} | {cells} |")
    cells = " | ".join(f"{summary['variants'][n]['tables']['nominal_plant_rad_s']:.2f}" for n in names)
    print(f"| nominal plant [rad/s] | 0.18 | {cells} |")
    cells = " | ".join(f"{summary['variants'][n]['zeta_23kn']:.3f}" for n in names)
    print(f"| roll zeta at 23 kn | - | {cells} |")
    cells = " | ".join(f"{summary['variants'][n]['roll_period_23kn_s']:.1f}" for n in names)
    print(f"| roll period at 23 kn [s] | - | {cells} |")
    print("\nwave-peak weight with a lower peak gain (paper 73.3 %): "
          + ", ".join(f"gain {g:g}: {v:.1f} %" for g, v in summary["low_gain_sweep"].items()))


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``scripts/reproduce.py fidelity``."""
    parser = argparse.ArgumentParser(prog="reproduce.py fidelity", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default="default", help="stabilizer config name in config/stabilizer or a path (default: default)")
    parser.add_argument("--out", type=Path, default=Path("logs/reproduce/fidelity"), help="folder for summary.json")
    parser.add_argument("--variants", nargs="*", default=None, help="run only these variants (names as in the table; default all)")
    args = parser.parse_args(argv)
    base = load_stabilizer_config(args.config)
    chosen = VARIANTS if not args.variants else {n: VARIANTS[n] for n in args.variants}
    start = time.perf_counter()
    summary: dict[str, Any] = {"physics": physics(), "paper": paper_values(), "variants": {}}
    for name, v in chosen.items():
        ships = {s: build_ship(s, None, 0, overrides=v.vessel) for s in SPEEDS}  # built once per variant
        design = base if v.design is None else v.design(base)
        summary["variants"][name] = {"vessel": dict(v.vessel), "design_changed": v.design is not None,
                                     "zeta_23kn": roll_damping_ratio(ships[23.0].model),
                                     "roll_period_23kn_s": 2.0 * math.pi / ships[23.0].model.roll_frequency,
                                     "tables": linear_tables(design, ships)}
    # the "lower weight" case's peak gain is ours (the paper gives none): what it does to that case
    ship = build_ship(23.0, None, 0)
    summary["low_gain_sweep"] = {}
    for gain in LOW_GAINS:
        _, designs, _ = cases.irregular_designs(base, SEA, gain, design_ship=ship)
        d = designs["wave_peak_low"]
        summary["low_gain_sweep"][gain] = cases.expected_reduction(ship, d.controller, SEA, d.design_frequency)
    summary["wall_time_s"] = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print_report(summary)
    print(f"\nsummary.json in {args.out} ({summary['wall_time_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
