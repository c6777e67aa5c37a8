"""Waves for the cruise ship: regular and ITTC irregular, long-crested, with encounter frequency.

The elevation at the ship (the origin) and the excitation forces are seeded random-phase sums
(:mod:`ship_sim.signals`), deterministic functions of time::

    eta(t) = sum_i a_i cos(w_e,i t + eps_i)
    F_k(t) = sum_i a_i |X_k(w_i, chi)| cos(w_e,i t + eps_i + arg X_k(w_i, chi))

``X`` is the database's excitation transfer function (Froude-Krylov + diffraction) at the wave
frequency ``w_i`` and the relative direction ``chi`` (propagation direction from the bow,
clockwise; 90 deg = beam sea from port), and ``w_e = w - w^2 U cos(chi) / g`` the encounter
frequency (deep water). The relative direction is held constant (the ship's yaw is small).

ITTC two-parameter spectrum (15th ITTC 1978; Bretschneider form with modal frequency
``w_0 = 2 pi / T_0``)::

    S(w) = 5/16 H_s^2 w_0^4 w^-5 exp(-5/4 (w_0 / w)^4)       [m^2 s/rad],

whose variance is ``H_s^2 / 16``. The components are cut to the database range; the variance
outside it is reported by :func:`ittc_tail_fraction`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


from ship_sim.cruise.hull import G
from ship_sim.cruise.hydro import HydroDatabase
from ship_sim.cruise.params import WavesConfig
from ship_sim.signals import HarmonicSum, random_phase_process

def ittc_spectrum(hs: float, t0: float):
    """ITTC two-parameter spectrum S(w) [m^2 s/rad] for H_s [m] and modal period T_0 [s]."""
    w0 = 2.0 * math.pi / t0

    def spectrum(w: np.ndarray) -> np.ndarray:
        w = np.asarray(w, dtype=float)
        out = np.zeros_like(w)
        pos = w > 0
        out[pos] = 5.0 / 16.0 * hs**2 * w0**4 * w[pos] ** -5 * np.exp(-1.25 * (w0 / w[pos]) ** 4)
        return out

    return spectrum


def ittc_tail_fraction(t0: float, omega_min: float, omega_max: float) -> float:
    """Fraction of the ITTC variance outside ``[omega_min, omega_max]`` (closed form)."""
    w0 = 2.0 * math.pi / t0
    cdf = lambda w: math.exp(-1.25 * (w0 / w) ** 4) if w > 0 else 0.0  # noqa: E731  integral of S / (Hs^2/16) from 0 to w
    return 1.0 - (cdf(omega_max) - cdf(omega_min))


def encounter_frequency(omega: np.ndarray, speed: float, direction: float) -> np.ndarray:
    """``w_e = w - w^2 U cos(chi) / g`` (deep water) [rad/s]."""
    omega = np.asarray(omega, dtype=float)
    return omega - omega**2 * speed * math.cos(direction) / G


@dataclass(frozen=True, eq=False)
class WaveField:
    """A realised sea: elevation at the ship and the three excitation forces as harmonic sums.

    Attributes
    ----------
    elevation : HarmonicSum
        Wave elevation at the origin [m] (encounter frequencies).
    forces : tuple of HarmonicSum
        (Y_W [N], K_W [N m], N_W [N m]).
    wave_omega : ndarray
        Absolute wave frequencies of the components [rad/s].
    """

    elevation: HarmonicSum
    forces: tuple[HarmonicSum, HarmonicSum, HarmonicSum]
    wave_omega: np.ndarray

    def force(self, t: float | np.ndarray) -> np.ndarray:
        """``(Y_W, K_W, N_W)`` at ``t``, shape ``t.shape + (3,)``."""
        return np.stack([f(t) for f in self.forces], axis=-1)


def _field(a: np.ndarray, w: np.ndarray, eps: np.ndarray, db: HydroDatabase, speed: float, direction: float) -> WaveField:
    x = db.excitation(w, direction)  # (n, 3)
    we = encounter_frequency(w, speed, direction)
    # a component with negative encounter frequency is the same cosine with the phase mirrored
    sign = np.where(we < 0.0, -1.0, 1.0)
    we_abs = np.abs(we)
    elevation = HarmonicSum(amplitude=a, omega=we_abs, phase=sign * eps)
    forces = tuple(HarmonicSum(amplitude=a * np.abs(x[:, k]), omega=we_abs, phase=sign * (eps + np.angle(x[:, k]))) for k in range(3))
    return WaveField(elevation=elevation, forces=forces, wave_omega=w)


def realise(cfg: WavesConfig, db: HydroDatabase, speed: float, seed: int) -> WaveField | None:
    """The wave field of ``cfg`` for ``seed`` at ship speed ``speed`` [m/s] (None for ``kind: none``).

    Raises
    ------
    FrequencyRangeError
        A regular wave frequency, or a direction, outside the database.
    """
    if cfg.kind == "none":
        return None
    if cfg.kind == "regular":
        w = db.check_frequency(np.array([cfg.frequency]), "regular wave frequency")
        return _field(np.array([cfg.amplitude]), w, np.zeros(1), db, speed, cfg.direction)
    rng = np.random.default_rng(seed)
    sea = random_phase_process(ittc_spectrum(cfg.significant_height, cfg.modal_period), db.omega_min, db.omega_max, cfg.components, rng)
    return _field(sea.amplitude, sea.omega, sea.phase, db, speed, cfg.direction)
