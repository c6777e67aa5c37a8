"""``scripts/reproduce.py plant``: figures and a JSON summary of the cruise-ship plant (paper 2).

Writes into ``--out``: hydrodynamic coefficients (like Figs. 3-5), roll free decay with the
identified period and damping ratio, roll RAO in beam seas (frequency domain vs time domain),
fin (Fig. 6) and pod (Fig. 9) step responses vs their analytic lags, and uncontrolled roll in the
paper's two sea conditions (regular 1 m at 0.3 rad/s; ITTC sea state 5), at 23 and 7 kn.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from ship_sim.cruise import fins, pods
from ship_sim.cruise.hull import G
from ship_sim.cruise.model import ALPHA, DELTA, PHI, PSI, CruiseShipModel, PlantInput, rao, simulate
from ship_sim.vessel import load_cruise_ship
from ship_sim.cruise.params import WavesConfig

DEG = math.pi / 180.0
BEAM = 0.5 * math.pi


def identify_free_decay(t: np.ndarray, phi: np.ndarray) -> tuple[float, float]:
    """Natural period [s] (mean of zero-crossing intervals) and damping ratio (log decrement of peaks)."""
    s = np.sign(phi)
    i = np.where(s[:-1] * s[1:] < 0)[0]
    tc = t[i] - phi[i] * (t[i + 1] - t[i]) / (phi[i + 1] - phi[i])
    period = 2.0 * float(np.mean(np.diff(tc)))
    peaks = np.array([np.max(np.abs(phi[(t >= a) & (t < b)])) for a, b in zip(tc[:-1], tc[1:])])
    delta = float(np.mean(np.log(peaks[:-2] / peaks[2:])))  # peaks half a period apart: [k] / [k+2] spans one period
    return period, delta / math.sqrt(4.0 * math.pi**2 + delta**2)


def _amplitude(t: np.ndarray, y: np.ndarray, w: float) -> tuple[float, float]:
    basis = np.stack([np.cos(w * t), np.sin(w * t)], axis=1)
    c, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(*c)), float(math.atan2(-c[1], c[0]))


def figure_hydro(m: CruiseShipModel, out: Path, plt) -> dict:
    db, hull = m.db, m.hull
    mass, L = hull.mass, hull.length
    wp = db.omega * math.sqrt(L / G)
    sc = math.sqrt(G / L)
    norm = {(0, 0): (mass, mass * sc), (1, 1): (mass * L**2, mass * L**2 * sc), (2, 2): (mass * L**2, mass * L**2 * sc)}
    fig, axes = plt.subplots(3, 2, figsize=(10, 9))
    for row, (ij, label) in enumerate(zip(((0, 0), (1, 1), (2, 2)), ("sway (22)", "roll (44)", "yaw (66)"))):
        i, j = ij
        na, nb = norm[ij]
        axes[row, 0].plot(wp, db.added_mass[:, i, j] / na, "o-", ms=3, label="a'(w)")
        axes[row, 0].axhline(db.added_mass_inf[i, j] / na, ls="--", color="grey", label="a'(inf)")
        axes[row, 1].plot(wp, db.damping[:, i, j] / nb, "o-", ms=3, color="C1", label="b'(w)")
        axes[row, 0].set_ylabel(f"added mass {label} [-] (eq. 4)")
        axes[row, 1].set_ylabel(f"damping {label} [-] (eq. 4)")
        for ax in axes[row]:
            ax.grid(True)
            ax.legend()
    for ax in axes[-1]:
        ax.set_xlabel("omega' = omega sqrt(L/g) [-]")
    fig.suptitle(f"BEM (Capytaine) sway/roll/yaw coefficients, hull {db.hull_hash}")
    fig.tight_layout()
    fig.savefig(out / "hydro_coefficients.png", dpi=110)
    plt.close(fig)
    # couplings and excitation
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for (i, j), lab in zip(((0, 1), (0, 2), (1, 2)), ("a24", "a26", "a46")):
        axes[0].plot(db.omega, db.added_mass[:, i, j], label=lab)
    axes[0].set_xlabel("omega [rad/s]")
    axes[0].set_ylabel("coupling added mass [kg m, kg m^2]")
    axes[0].set_yscale("symlog", linthresh=1e6)
    axes[0].legend()
    axes[0].grid(True)
    x = db.excitation(db.omega, BEAM)
    axes[1].plot(db.omega, np.abs(x[:, 0]) / 1e6, label="|Y_W| [MN/m]")
    axes[1].plot(db.omega, np.abs(x[:, 1]) / 1e7, label="|K_W| [10 MN m/m]")
    axes[1].plot(db.omega, np.abs(x[:, 2]) / 1e8, label="|N_W| [100 MN m/m]")
    axes[1].set_xlabel("omega [rad/s]")
    axes[1].set_ylabel("beam-sea excitation per m amplitude")
    axes[1].legend()
    axes[1].grid(True)
    fig.tight_layout()
    fig.savefig(out / "hydro_couplings_excitation.png", dpi=110)
    plt.close(fig)
    k = int(np.argmin(np.abs(db.omega - m.roll_frequency)))
    return {"hull_hash": db.hull_hash, "mesh": db.provenance.get("mesh"), "capytaine_version": db.provenance.get("capytaine_version"),
            "a44_over_Ixx_at_wn": float(db.added_mass[k, 1, 1] / m.mass_rb[1, 1]),
            "b44_potential_at_wn_N_m_s": float(db.damping[k, 1, 1])}


def run_free_decay(models: dict, out: Path, plt) -> dict:
    res = {}
    fig, ax = plt.subplots(figsize=(9, 4))
    for kn, m in models.items():
        x0 = np.zeros(m.n_states)
        x0[PHI] = 5 * DEG
        t, x = simulate(m, x0, 400.0, 0.1, PlantInput(), substeps=1)
        period, zeta = identify_free_decay(t, x[:, PHI])
        res[f"{kn:g}kn"] = {"period_s": round(period, 2), "damping_ratio": round(zeta, 4),
                            "undamped_period_estimate_s": round(2 * math.pi / m.roll_frequency, 2),
                            "viscous_components_N_m_s": {k: float(v) for k, v in vars(m.viscous).items()}}
        ax.plot(t, x[:, PHI] / DEG, label=f"{kn:g} kn: T = {period:.2f} s, zeta = {zeta:.3f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("roll phi [deg]")
    ax.set_title("Roll free decay from 5 deg (Cummins model with fluid memory)")
    ax.grid(True)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "roll_free_decay.png", dpi=110)
    plt.close(fig)
    return res


def run_rao(models: dict, out: Path, plt, t_end: float = 1100.0) -> dict:
    res = {}
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ws = np.array([0.2, 0.25, 0.28, 0.3, 0.33, 0.4, 0.6, 0.8])
    wf = np.linspace(0.1, 1.0, 300)
    for c, (kn, m) in enumerate(models.items()):
        x_exc = m.db.excitation(ws, BEAM)
        force = lambda t, x_exc=x_exc: np.real(x_exc * np.exp(1j * ws * t)[:, None])  # noqa: E731
        t, x = simulate(m, np.zeros((ws.size, m.n_states)), t_end, 0.1, PlantInput(wave_force=force), substeps=1)
        sel = t > t_end - 300.0
        td = np.array([_amplitude(t[sel], x[sel, k, PHI], w)[0] for k, w in enumerate(ws)])
        fd = np.abs(rao(m, ws, BEAM)[:, 1])
        ax.plot(wf, np.abs(rao(m, wf, BEAM)[:, 1]) / DEG, color=f"C{c}", label=f"{kn:g} kn frequency domain (A(w), B(w))")
        ax.plot(ws, td / DEG, "o", color=f"C{c}", mfc="none", label=f"{kn:g} kn time domain (Cummins + memory)")
        res[f"{kn:g}kn"] = {"omega_rad_s": ws.tolist(), "fd_deg_per_m": (fd / DEG).round(4).tolist(), "td_deg_per_m": (td / DEG).round(4).tolist(),
                            "relative_error": (td / fd - 1).round(4).tolist(), "max_abs_relative_error": float(np.max(np.abs(td / fd - 1))),
                            "memory_states": m.memory.n_states,
                            "memory_fits": [{"entry": f"K{f.i + 1}{f.j + 1}", "order": len(f.den) - 1, "error": round(f.error, 4)} for f in m.memory.fits]}
    ax.set_xlabel("wave frequency omega [rad/s]")
    ax.set_ylabel("roll RAO |phi| / wave amplitude [deg/m]")
    ax.set_title("Roll RAO in beam seas")
    ax.grid(True)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "roll_rao.png", dpi=110)
    plt.close(fig)
    return res


def run_actuators(m: CruiseShipModel, out: Path, plt) -> dict:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    x0 = np.zeros(m.n_states)
    x0[ALPHA] = -20 * DEG
    t, x = simulate(m, x0, 4.0, 0.05, PlantInput(alpha_c=20 * DEG), substeps=1)
    fa = fins.step_response(t, -20 * DEG, 20 * DEG, m.params.fins)
    axes[0].plot(t, x[:, ALPHA] / DEG, label="simulated")
    axes[0].plot(t, fa / DEG, "--", label="analytic 1st-order lag, T = 0.5 s")
    axes[0].axhline(20, color="grey", lw=0.5)
    axes[0].set_title("Fin step -20 -> 20 deg (Fig. 6)")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("fin angle [deg]")
    x0 = np.zeros(m.n_states)
    x0[DELTA] = -5 * DEG
    tp, xp = simulate(m, x0, 6.0, 0.05, PlantInput(delta_c=5 * DEG), substeps=2)
    pa = pods.step_response(tp, -5 * DEG, 5 * DEG, m.params.pods)
    pp = m.params.pods
    axes[1].plot(tp, xp[:, DELTA] / DEG, label="simulated")
    axes[1].plot(tp, pa / DEG, "--", label=f"analytic 2nd order, omega = {pp.natural_frequency:g} rad/s, zeta = {pp.damping_ratio:g}")
    axes[1].set_title("Pod step -5 -> 5 deg (Fig. 9)")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("pod angle [deg]")
    for ax in axes:
        ax.grid(True)
        ax.legend()
    fig.tight_layout()
    fig.savefig(out / "actuator_steps.png", dpi=110)
    plt.close(fig)
    i63 = int(np.argmax(x[:, ALPHA] >= (-20 + 40 * (1 - math.exp(-1))) * DEG))
    return {"fin": {"max_abs_error_deg": float(np.max(np.abs(x[:, ALPHA] - fa)) / DEG), "time_to_63pct_s": float(t[i63])},
            "pod": {"max_abs_error_deg": float(np.max(np.abs(xp[:, DELTA] - pa)) / DEG),
                    "overshoot_pct": float((xp[:, DELTA].max() - 5 * DEG) / (10 * DEG) * 100),
                    "peak_rate_deg_s": float(np.max(np.abs(xp[:, DELTA - 1])) / DEG)}}


def run_seas(seed: int, out: Path, plt) -> dict:
    res = {}
    cases = {"regular_1m_0.3rad_s": WavesConfig(kind="regular", amplitude=1.0, frequency=0.3),
             "ittc_ss5": WavesConfig(kind="irregular", significant_height=3.25, modal_period=9.7)}
    fig, axes = plt.subplots(len(cases), 1, figsize=(10, 7), sharex=True)
    for ax, (name, cfg) in zip(axes, cases.items()):
        for kn in (23.0, 7.0):
            v = load_cruise_ship(seed=seed, waves_config=cfg, speed_kn=kn)
            x = v.initial_state(0.0)
            n = int(400.0 / v.sample_period)
            t = np.arange(n + 1) * v.sample_period
            phi = np.empty(n + 1)
            psi = np.empty(n + 1)
            phi[0], psi[0] = x[PHI], x[PSI]
            for k in range(n):
                x = v.step(t[k], x, np.zeros(2))
                phi[k + 1], psi[k + 1] = x[PHI], x[PSI]
            eta = v.waves.elevation(t)
            late = t >= 300.0
            res[f"{name}_{kn:g}kn"] = {"roll_amplitude_300_400s_deg": float(np.max(np.abs(phi[late])) / DEG),
                                        "roll_rms_200_400s_deg": float(np.sqrt(np.mean(phi[t >= 200] ** 2)) / DEG),
                                        "heading_drift_400s_deg": float((psi[-1] - psi[0]) / DEG),
                                        "wave_elevation_std_m": float(np.std(eta))}
            ax.plot(t, phi / DEG, label=f"roll, {kn:g} kn")
        ax.plot(t, eta, color="grey", lw=0.7, label="wave elevation [m]")
        ax.set_ylabel("roll [deg] / eta [m]")
        ax.set_title(f"Uncontrolled roll, beam sea: {name}")
        ax.grid(True)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(out / "uncontrolled_roll.png", dpi=110)
    plt.close(fig)
    return res


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``scripts/reproduce.py plant``."""
    ap = argparse.ArgumentParser(prog="reproduce.py plant", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/plant", help="output folder for PNG figures and summary.json")
    ap.add_argument("--seed", type=int, default=1, help="seed of the irregular-wave phases")
    ap.add_argument("--json", action="store_true", help="also print the JSON summary to stdout")
    args = ap.parse_args(argv)
    from ship_base.figures import headless_pyplot

    plt = headless_pyplot()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    models = {kn: load_cruise_ship(speed_kn=kn).model for kn in (23.0, 7.0)}
    summary = {
        "hull": {"mass_t": models[23.0].hull.mass / 1e3, "Cb": models[23.0].hull.block_coefficient, "KG_m": models[23.0].hull.kg,
                 "z_G_m": models[23.0].hull.z_g, "x_G_m": models[23.0].hull.x_g, "GM_m": models[23.0].hull.gm},
        "hydro": figure_hydro(models[23.0], out, plt),
        "free_decay": run_free_decay(models, out, plt),
        "rao_beam_sea": run_rao(models, out, plt),
        "actuators_23kn": run_actuators(models[23.0], out, plt),
        "uncontrolled": run_seas(args.seed, out, plt),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote figures and summary.json to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
