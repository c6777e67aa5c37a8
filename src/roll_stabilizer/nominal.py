"""The nominal plant of paper 2 chosen by singular values (eqs. 24-27) and the frequency response it compares.

Paper 2 is Lee, Lee, Rhee & Choi, *The effect of the turning rate of the pod propeller on the roll
control system of the cruise ship* (``shared/papers/roll_control_fin_pod_fwlqr.ko.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from roll_stabilizer.statespace import PlantModel


def frequency_grid(lo: float = 0.1, hi: float = 1.98, step: float = 0.04) -> np.ndarray:
    """The paper's search grid 0.1, 0.14, ..., 1.98 rad/s (48 points) or another evenly spaced one."""
    if not (0.0 < lo <= hi and step > 0.0):
        raise ValueError(f"frequency grid: expected 0 < lo <= hi and step > 0, found lo={lo}, hi={hi}, step={step}")
    count = int(np.floor((hi - lo) / step + 1e-9)) + 1
    return np.round(lo + step * np.arange(count), 12)  # 0.3, not 0.30000000000000004


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, omega: np.ndarray, D: Optional[np.ndarray] = None) -> np.ndarray:
    """``G(j w) = C (j w I - A)^-1 B + D`` (eq. 25), vectorised.

    Parameters
    ----------
    A : ndarray, shape (..., n, n)
    B : ndarray, shape (..., n, m)
    C : ndarray, shape (..., p, n)
    omega : ndarray, shape (k,)
        Frequencies [rad/s].
    D : ndarray, shape (..., p, m), optional

    Returns
    -------
    ndarray, shape (..., k, p, m), complex
    """
    A = np.asarray(A, dtype=float)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    n = A.shape[-1]
    M = 1j * omega[:, None, None] * np.eye(n) - A[..., None, :, :]
    Bb = np.broadcast_to(np.asarray(B, dtype=float)[..., None, :, :], M.shape[:-1] + (np.shape(B)[-1],))
    G = np.asarray(C, dtype=float)[..., None, :, :] @ np.linalg.solve(M, Bb)
    if D is not None:
        G = G + np.asarray(D, dtype=float)[..., None, :, :]
    return G


@dataclass(frozen=True)
class NominalPlant:
    """Result of the nominal-plant search of eq. 27.

    Attributes
    ----------
    omega : float
        Chosen design frequency [rad/s].
    grid : ndarray
        Candidate (and evaluation) frequencies [rad/s].
    worst_sigma : ndarray
        For each candidate, ``max_w sigma_max(G(jw) - G0(jw))`` [rad/rad]; ``omega`` minimises it.
    A, B, E, C : ndarray
        The plant at ``omega`` (B with all input columns).
    """

    omega: float
    grid: np.ndarray
    worst_sigma: np.ndarray
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    C: np.ndarray


def nominal_plant(model: PlantModel, grid: Optional[np.ndarray] = None, columns: Optional[Sequence[int]] = None) -> NominalPlant:
    """Choose the nominal plant by singular values (eq. 27).

    The "true" plant at frequency w is ``G0(jw) = C(w) (jw I - A(w))^-1 B(w)``: its hydrodynamic
    coefficients are those of frequency w. A candidate nominal plant built at w_c gives
    ``G(jw) = C(w_c) (jw I - A(w_c))^-1 B(w_c)`` at every w. The design frequency is

        w_design = argmin_{w_c in grid} max_{w in grid} sigma_max(G(jw) - G0(jw)),

    the candidate whose worst-case input-output uncertainty over the grid is smallest.

    Parameters
    ----------
    model : callable
        ``omega -> (A, B, E, C)``, e.g. ``ship_sim.cruise.model.linear_model`` with the speed bound.
    grid : ndarray, optional
        Frequencies [rad/s]; the paper's 0.1..1.98 step 0.04 by default.
    columns : sequence of int, optional
        Input columns of B to compare (the selected actuators); all by default.
    """
    grid = frequency_grid() if grid is None else np.asarray(grid, dtype=float)
    mats = [model(float(w)) for w in grid]
    A = np.stack([m[0] for m in mats])
    B = np.stack([m[1] for m in mats])
    C = np.stack([m[3] for m in mats])
    Bs = B if columns is None else B[..., list(columns)]
    G = frequency_response(A, Bs, C, grid)  # (candidate, frequency, p, m)
    idx = np.arange(grid.size)
    G0 = G[idx, idx]  # plant of frequency w evaluated at jw
    sigma = np.linalg.svd(G - G0[None], compute_uv=False)[..., 0]
    worst = sigma.max(axis=1)
    best = int(np.argmin(worst))
    A0, B0, E0, C0 = (np.asarray(a, dtype=float) for a in mats[best])
    return NominalPlant(omega=float(grid[best]), grid=grid, worst_sigma=worst, A=A0, B=B0, E=E0, C=C0)

