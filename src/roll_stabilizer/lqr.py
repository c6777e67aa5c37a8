"""Infinite-horizon LQR of paper 2 (eqs. 20-23, with the cross weight of eqs. 40-42) and the checks of its inputs.

Paper 2 is Lee, Lee, Rhee & Choi, *The effect of the turning rate of the pod propeller on the roll
control system of the cruise ship* (``shared/papers/roll_control_fin_pod_fwlqr.ko.md``).

Pure numpy/scipy on arrays. Invalid inputs raise a subclass of
:class:`~roll_stabilizer.errors.DesignError` naming the cause; a gain is never returned unless the
closed loop it gives is asymptotically stable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import scipy.linalg

from roll_stabilizer.errors import RiccatiError, ShapeError, StabilizabilityError, WeightMatrixError

# Relative tolerances: a matrix is "singular" when sigma_min < _RANK_TOL * its scale.
_RANK_TOL = 1e-9
_DEF_TOL = 1e-10


def as_matrix(name: str, value: np.ndarray, rows: Optional[int] = None, cols: Optional[int] = None) -> np.ndarray:
    """``value`` as a finite float matrix of ``rows`` x ``cols`` (None: any); a :class:`ShapeError` naming ``name`` if not."""
    a = np.asarray(value, dtype=float)
    if a.ndim != 2:
        raise ShapeError(f"{name}: expected a 2-D matrix, found shape {a.shape}")
    if (rows is not None and a.shape[0] != rows) or (cols is not None and a.shape[1] != cols):
        raise ShapeError(f"{name}: expected shape ({rows if rows is not None else '*'}, {cols if cols is not None else '*'}), found {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: contains non-finite entries")
    return a


def _dominant_names(vector: np.ndarray, names: Optional[Sequence[str]]) -> str:
    """The one or two states that dominate an eigenvector, for error messages."""
    mag = np.abs(vector)
    order = np.argsort(mag)[::-1]
    labels = [names[i] if names is not None and i < len(names) else f"x[{i}]" for i in order[:2] if mag[i] > 0.2 * mag[order[0]]]
    return "/".join(labels)


def check_weights(Q: np.ndarray, R: np.ndarray, N: Optional[np.ndarray] = None) -> None:
    """Check the LQR weights of eq. 20 (and the cross weight of eq. 40).

    Q must be symmetric positive semi-definite, R symmetric positive definite and, with a cross
    term, the joint weight ``[[Q, N], [N^T, R]]`` positive semi-definite (equivalently
    ``Q - N R^-1 N^T >= 0``), otherwise the cost is unbounded below.

    Raises
    ------
    WeightMatrixError
        Naming the matrix and its most negative eigenvalue.
    """
    for name, M in (("Q", Q), ("R", R)):
        scale = max(1.0, float(np.max(np.abs(M))))
        if not np.allclose(M, M.T, rtol=0.0, atol=1e-12 * scale):
            raise WeightMatrixError(f"{name} is not symmetric (max |{name} - {name}^T| = {np.max(np.abs(M - M.T)):.3g})")
    q_min = float(np.min(np.linalg.eigvalsh(Q))) if Q.size else 0.0
    if q_min < -_DEF_TOL * max(1.0, float(np.max(np.abs(Q)))):
        raise WeightMatrixError(f"Q is indefinite: smallest eigenvalue {q_min:.3g} < 0; Q must be positive semi-definite")
    r_eig = np.linalg.eigvalsh(R)
    if float(np.min(r_eig)) <= _DEF_TOL * max(1.0, float(np.max(np.abs(R)))):
        raise WeightMatrixError(f"R is not positive definite: smallest eigenvalue {float(np.min(r_eig)):.3g} <= 0")
    if N is not None:
        schur = Q - N @ np.linalg.solve(R, N.T)
        s_min = float(np.min(np.linalg.eigvalsh(0.5 * (schur + schur.T))))
        if s_min < -1e-8 * max(1.0, float(np.max(np.abs(Q)))):
            raise WeightMatrixError(f"cross weight N makes the cost indefinite: Q - N R^-1 N^T has eigenvalue {s_min:.3g} < 0")


def check_stabilizable(
    A: np.ndarray, B: np.ndarray, state_names: Optional[Sequence[str]] = None, input_names: Optional[Sequence[str]] = None
) -> None:
    """PBH test: every mode with Re(lambda) >= 0 must be reachable, ``rank [A - lambda I, B] = n``.

    Raises
    ------
    StabilizabilityError
        Naming the unreachable eigenvalue, the states it lives in, the inputs, and any input whose
        column of B is zero together with the states its actuator state cannot reach.
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.hstack([A, B]), 2)))
    eigvals, eigvecs = np.linalg.eig(A)
    for lam, vec in zip(eigvals, eigvecs.T):
        if lam.real < -_RANK_TOL * scale:
            continue
        sigma = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if sigma[-1] < _RANK_TOL * scale:
            inputs = ", ".join(input_names) if input_names is not None else f"{B.shape[1]} input(s)"
            zero_cols = [
                (input_names[j] if input_names is not None else f"u[{j}]") for j in range(B.shape[1]) if not np.any(B[:, j])
            ]
            extra = f"; B column of {', '.join(zero_cols)} is zero" if zero_cols else ""
            raise StabilizabilityError(
                f"unstabilisable pair (A, B): mode lambda={lam:.4g} (state {_dominant_names(vec, state_names)}) is not "
                f"reachable from {inputs}{extra} (an actuator without force, e.g. fins at zero speed); choose other actuators or speed"
            )


def _check_detectable_on_axis(A: np.ndarray, Q: np.ndarray, state_names: Optional[Sequence[str]]) -> None:
    """Modes on the imaginary axis must be seen by Q, else the ARE has no stabilising solution."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(Q, 2)))
    eigvals, eigvecs = np.linalg.eig(A)
    for lam, vec in zip(eigvals, eigvecs.T):
        if abs(lam.real) > 1e-9 * scale:
            continue
        sigma = np.linalg.svd(np.vstack([A - lam * np.eye(n), Q]), compute_uv=False)
        if sigma[-1] < _RANK_TOL * scale:
            raise RiccatiError(
                f"ARE has no stabilising solution: mode lambda={lam:.4g} (state {_dominant_names(vec, state_names)}) is on "
                f"the imaginary axis and not weighted by Q; give it a positive weight"
            )


@dataclass(frozen=True)
class LqrResult:
    """A state-feedback gain and what certifies it.

    Attributes
    ----------
    K : ndarray, shape (m, n)
        Gain of ``u = -K x`` (eqs. 22-23, 42-43).
    P : ndarray, shape (n, n)
        Stabilising solution of the ARE (eq. 21 or 41).
    closed_loop_poles : ndarray, shape (n,)
        Eigenvalues of ``A - B K`` [1/s]; all have negative real part.
    """

    K: np.ndarray
    P: np.ndarray
    closed_loop_poles: np.ndarray


def lqr(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    N: Optional[np.ndarray] = None,
    *,
    state_names: Optional[Sequence[str]] = None,
    input_names: Optional[Sequence[str]] = None,
) -> LqrResult:
    """Infinite-horizon LQR, optionally with a cross weight (eqs. 20-23 and 40-42).

    Minimises ``J = int x^T Q x + 2 x^T N u + u^T R u dt``. The ARE (eq. 21, or eq. 41 with the
    cross term) is solved by :func:`scipy.linalg.solve_continuous_are` with ``s=N``, and the gain
    is eq. 42, ``K = R^-1 (N^T + B^T P)`` (eq. 22 with ``N = 0``).

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    Q : ndarray, shape (n, n)
        State weight, symmetric positive semi-definite.
    R : ndarray, shape (m, m)
        Input weight, symmetric positive definite.
    N : ndarray, shape (n, m), optional
        Cross weight (``R_xu`` of eq. 40).
    state_names, input_names : sequence of str, optional
        Used in error messages.

    Raises
    ------
    ShapeError, WeightMatrixError, StabilizabilityError, RiccatiError
        Each naming the cause; no gain is returned unless ``A - B K`` is Hurwitz.
    """
    A = as_matrix("A", A)
    n = A.shape[0]
    A = as_matrix("A", A, n, n)
    B = as_matrix("B", B, n)
    m = B.shape[1]
    if m == 0:
        raise ShapeError("B has no columns: no actuator selected")
    Q = as_matrix("Q", Q, n, n)
    R = as_matrix("R", R, m, m)
    N = None if N is None else as_matrix("N", N, n, m)
    check_weights(Q, R, N)
    check_stabilizable(A, B, state_names, input_names)
    N = np.zeros((n, m)) if N is None else N
    # Only to name the state in the error: the solver's own failure would not say which mode.
    RiN = np.linalg.solve(R, N.T)
    _check_detectable_on_axis(A - B @ RiN, Q - N @ RiN, state_names)
    try:
        P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"ARE solver failed: {exc}") from exc
    if not np.all(np.isfinite(P)):
        raise RiccatiError("ARE solver returned a non-finite solution")
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(R, N.T + B.T @ P)
    residual = P @ A + A.T @ P - K.T @ R @ K + Q  # eq. 41, whatever the solver's balancing did
    scale = max(1.0, float(np.linalg.norm(Q, 2)), float(np.linalg.norm(P, 2)) * max(1.0, float(np.linalg.norm(A, 2))))
    if float(np.linalg.norm(residual, 2)) > 1e-6 * scale:
        raise RiccatiError(f"ARE solution inaccurate: residual {np.linalg.norm(residual, 2):.3g} (scale {scale:.3g})")
    poles = np.linalg.eigvals(A - B @ K)
    if np.max(poles.real) >= 0.0:
        worst = poles[np.argmax(poles.real)]
        raise RiccatiError(f"ARE solution is not stabilising: closed-loop eigenvalue {worst:.4g} has Re >= 0")
    return LqrResult(K=K, P=P, closed_loop_poles=poles)
