"""Operability polars of a campaign table: roll reduction and roll RMS over speed x wave heading.

The roll reduction of a case is ``100 (1 - rms / rms_ref)`` against the autopilot-only case
(design :data:`REFERENCE`) of the same speed, sea, heading, seed and gains: the same sea, seed by
seed. Each cell of a polar is the mean +- sample standard deviation of that over the seeds. In
following and head seas (0 and 180 deg) a symmetric hull does not roll at all (no excitation),
so the reduction there is undefined (NaN, an empty cell) while the roll RMS is 0.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow as pa

#: Design name of the autopilot-only reference every reduction is taken against.
REFERENCE = "none"
#: Roll RMS below which there is nothing to reduce [deg] (following and head seas).
NO_ROLL_DEG = 1e-6

_KEYS = ("speed_kn", "significant_height_m", "modal_period_s", "heading_deg", "seed", "gains")


def polar_table(table: pa.Table) -> list[dict]:
    """One row per (sea, design, gains, speed, heading): roll RMS and reduction, mean and sd over seeds, and seeds counted.

    Failed cases are left out, and a reduction needs the reference of the same seed.
    """
    rows = [r for r in table.to_pylist() if r["status"] == "ok"]
    ref = {tuple(r[k] for k in _KEYS): r["roll_rms_deg"] for r in rows if r["design"] == REFERENCE}
    groups: dict[tuple, dict[str, list[float]]] = {}
    for r in rows:
        g = groups.setdefault((r["significant_height_m"], r["modal_period_s"], r["design"], r["gains"], r["speed_kn"], r["heading_deg"]),
                              {"rms": [], "red": [], "hdg": []})
        g["rms"].append(r["roll_rms_deg"])
        g["hdg"].append(r["heading_error_rms_deg"])
        r0 = ref.get(tuple(r[k] for k in _KEYS))
        if r["design"] != REFERENCE and r0 is not None:
            g["red"].append(100.0 * (1.0 - r["roll_rms_deg"] / r0) if r0 > NO_ROLL_DEG else math.nan)

    def ms(values: list[float]) -> tuple[float, float]:
        a = np.asarray(values, dtype=float)
        if a.size == 0 or np.all(np.isnan(a)):
            return math.nan, math.nan
        return float(np.mean(a)), float(np.std(a, ddof=1)) if a.size > 1 else 0.0

    out = []
    for (hs, t0, design, gains, speed, heading), g in sorted(groups.items()):
        (rm, rs), (dm, ds), (hm, _) = ms(g["rms"]), ms(g["red"]), ms(g["hdg"])
        out.append(dict(significant_height_m=hs, modal_period_s=t0, design=design, gains=gains, speed_kn=speed, heading_deg=heading,
                        seeds=len(g["rms"]), roll_rms_mean_deg=rm, roll_rms_sd_deg=rs, reduction_mean_pct=dm, reduction_sd_pct=ds,
                        heading_error_rms_mean_deg=hm))
    return out


def write_polar_csv(rows: list[dict], path: Path) -> Path:
    """The polar table as CSV (one line per cell)."""
    import csv

    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["design"])
        w.writeheader()
        w.writerows(rows)
    return path


def _edges(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Cell edges around sorted centres, clipped to [lo, hi]."""
    mid = (values[1:] + values[:-1]) / 2 if values.size > 1 else np.array([])
    first = values[0] - (mid[0] - values[0] if mid.size else 1.0)
    last = values[-1] + (values[-1] - mid[-1] if mid.size else 1.0)
    return np.clip(np.concatenate([[first], mid, [last]]), lo, hi)


def figure_polars(rows: list[dict], out: Path, tag: str) -> list[Path]:
    """One PNG per (sea, gains): for each stabilizer design, roll reduction and roll RMS polars.

    Angle: relative wave heading (0 following, 90 beam, 180 head seas); radius: speed [kn]; each
    cell's mean over the seeds as colour, ``mean+-sd`` written in it.
    """
    from ship_base.figures import headless_pyplot

    plt = headless_pyplot()
    paths = []
    for hs, t0, gains in sorted({(r["significant_height_m"], r["modal_period_s"], r["gains"]) for r in rows}):
        sel = [r for r in rows if (r["significant_height_m"], r["modal_period_s"], r["gains"]) == (hs, t0, gains)]
        designs = [d for d in dict.fromkeys(r["design"] for r in sel) if d != REFERENCE]
        speeds = np.array(sorted({r["speed_kn"] for r in sel}))
        headings = np.array(sorted({r["heading_deg"] for r in sel}))
        cell = {(r["design"], r["speed_kn"], r["heading_deg"]): r for r in sel}
        # top row: each design's reduction (above its RMS); bottom row: the reference's RMS, then each design's
        cols = 1 + len(designs)
        fig, axes = plt.subplots(2, cols, subplot_kw={"projection": "polar"}, figsize=(4.6 * cols, 9.0), squeeze=False)
        axes[0, 0].set_axis_off()
        placed = [(axes[0, 1 + i], (d, "reduction")) for i, d in enumerate(designs)] + \
                 [(axes[1, i], (d, "rms")) for i, d in enumerate([REFERENCE, *designs])]
        th_edges = np.radians(_edges(headings, 0.0, 180.0))
        r_edges = _edges(speeds, 0.0, float(speeds.max()) + 5.0)
        rms_max = max([r["roll_rms_mean_deg"] for r in sel if not math.isnan(r["roll_rms_mean_deg"])] + [1e-3])  # one scale for every RMS panel
        for ax, (design, what) in placed:
            key_m, key_s = ("reduction_mean_pct", "reduction_sd_pct") if what == "reduction" else ("roll_rms_mean_deg", "roll_rms_sd_deg")
            grid_m = np.full((speeds.size, headings.size), np.nan)
            for i, v in enumerate(speeds):
                for j, h in enumerate(headings):
                    c = cell.get((design, v, h))
                    if c is not None:
                        grid_m[i, j] = c[key_m]
                        if not math.isnan(c[key_m]):
                            ax.text(math.radians(h), v, f"{c[key_m]:.0f}\n±{c[key_s]:.0f}" if what == "reduction" else
                                    f"{c[key_m]:.2f}\n±{c[key_s]:.2f}", ha="center", va="center", fontsize=5.5)
            cmap, (vmin, vmax) = ("RdYlGn", (-50.0, 100.0)) if what == "reduction" else ("viridis", (0.0, rms_max))
            mesh = ax.pcolormesh(th_edges, r_edges, np.ma.masked_invalid(grid_m), cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
            ax.set_thetamin(0)
            ax.set_thetamax(180)
            ax.set_theta_zero_location("N")  # 0 deg (following seas, waves from astern travelling forward) at the top
            ax.set_theta_direction(-1)
            ax.set_rlabel_position(200)
            ax.set_title(f"{design}: {'roll reduction [%]' if what == 'reduction' else 'roll RMS [deg]'}", fontsize=9)
            fig.colorbar(mesh, ax=ax, shrink=0.6, pad=0.08)
        fig.suptitle(f"{tag}: Hs {hs:g} m, T0 {t0:g} s, gains {gains}; radius speed [kn], angle wave heading [deg] "
                     f"(0 following, 90 beam, 180 head); mean ± sd over seeds", fontsize=9)
        fig.tight_layout()
        path = out / f"polar_{tag}_hs{hs:g}_t0{t0:g}_{gains}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths
