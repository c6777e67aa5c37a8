"""Paper 2's figures from the roll reproductions' traces (degrees at the human edge): Figs. 11-16, 18-22."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ship_base.figures import headless_pyplot


def _save(fig, axes, out: Path, name: str) -> str:
    """Grid every panel of ``fig``, lay it out, write ``out / name`` and close it; returns ``name``."""
    for a in np.atleast_1d(axes):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    headless_pyplot().close(fig)
    return name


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
        fig.suptitle(f"Fig. {number}: regular beam waves 1 m, 0.3 rad/s, {speed:g} kn, LQR on {' + '.join(acts)} (on at {switch_on:g} s)")
        names.append(_save(fig, ax, out, f"fig{number}_regular_{speed:g}kn_{'_'.join(acts)}.png"))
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
    ax.legend()
    names.append(_save(fig, ax, out, f"fig18_weights_{tag}.png"))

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
        ax[0].legend(loc="upper left", fontsize=8)
        fig.suptitle(title)
        names.append(_save(fig, ax, out, name))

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
    ax[1].legend(loc="upper left", fontsize=8)
    fig.suptitle(f"Fig. 22: pod turning rate, FW-LQR on pods (gain for omega_d 3 rad/s), 7 kn, {sea}, first seed", fontsize=10)
    return [_save(fig, ax, out, f"fig22_pod_rate_{tag}.png")]
