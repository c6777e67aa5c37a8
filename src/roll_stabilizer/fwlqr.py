"""Frequency-weighted LQR of paper 2 (eqs. 28-43): the weights W1 and W2, the augmented plant, the gain.

Paper 2 is Lee, Lee, Rhee & Choi, *The effect of the turning rate of the pod propeller on the roll
control system of the cruise ship* (``shared/papers/roll_control_fin_pod_fwlqr.ko.md``).

Equation -> function map: eq. 32 :class:`SecondOrderWeight`; eqs. 33-36 :class:`LtiWeight`,
:func:`output_weight`, :func:`input_weight`; eqs. 38-39 :func:`augment`; eqs. 40-43 :func:`fwlqr`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from roll_stabilizer.errors import ShapeError, WeightMatrixError
from roll_stabilizer.lqr import LqrResult, as_matrix, lqr
from roll_stabilizer.nominal import frequency_response


@dataclass(frozen=True)
class LtiWeight:
    """A weight ``W(s) = C (sI - A)^-1 B + D`` as a state-space realisation (eqs. 33-36).

    Attributes
    ----------
    A : ndarray, shape (k, k)
    B : ndarray, shape (k, n_in)
    C : ndarray, shape (n_out, k)
    D : ndarray, shape (n_out, n_in)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def order(self) -> int:
        return self.A.shape[0]

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``W(j w)``, shape (k, n_out, n_in)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if self.order == 0:
            return np.broadcast_to(self.D.astype(complex), (omega.size,) + self.D.shape).copy()
        return frequency_response(self.A, self.B, self.C, omega, self.D)


@dataclass(frozen=True)
class SecondOrderWeight:
    """Roll weight ``w11(s) = (d1 s^2 + d2 s + d3) / (s^2 + n2 s + n3)`` (eq. 32).

    The paper gives no numbers; :meth:`peak` builds one with a chosen peak frequency and gain.
    Both n2 and n3 must be positive so that the weight (an internal filter of the controller) is
    stable.
    """

    d1: float
    d2: float
    d3: float
    n2: float
    n3: float

    def __post_init__(self) -> None:
        values = (self.d1, self.d2, self.d3, self.n2, self.n3)
        if not all(np.isfinite(values)):
            raise WeightMatrixError(f"w11 coefficients must be finite, found {values}")
        if self.n2 <= 0.0 or self.n3 <= 0.0:
            raise WeightMatrixError(f"w11 denominator s^2 + n2 s + n3 must be stable (n2 > 0, n3 > 0), found n2={self.n2}, n3={self.n3}")

    @classmethod
    def peak(cls, omega_peak: float, peak_gain: float, floor_gain: float = 1.0, damping: float = 0.3) -> "SecondOrderWeight":
        """A peaking weight: ``|w11| = floor_gain`` at DC and high frequency, ``peak_gain`` at ``omega_peak``.

        ``w11(s) = g (s^2 + 2 z1 w s + w^2) / (s^2 + 2 z2 w s + w^2)`` with ``g = floor_gain``,
        ``z2 = damping`` and ``z1 = damping * peak_gain / floor_gain``. Its magnitude is largest
        exactly at ``w = omega_peak``, where it equals ``peak_gain``; ``damping`` sets the width
        (half-power band roughly ``2 damping omega_peak`` for a large peak).

        Parameters
        ----------
        omega_peak : float
            Peak frequency [rad/s].
        peak_gain, floor_gain : float
            Magnitudes at and away from the peak [-]; both positive.
        damping : float
            Denominator damping ratio z2 [-], positive.
        """
        if not (omega_peak > 0.0 and peak_gain > 0.0 and floor_gain > 0.0 and damping > 0.0):
            raise WeightMatrixError(
                f"weight peak: expected positive omega_peak, peak_gain, floor_gain, damping, found "
                f"{omega_peak}, {peak_gain}, {floor_gain}, {damping}"
            )
        z1 = damping * peak_gain / floor_gain
        w = omega_peak
        return cls(d1=floor_gain, d2=2.0 * floor_gain * z1 * w, d3=floor_gain * w * w, n2=2.0 * damping * w, n3=w * w)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Realisation ``(A1, b1, c1, d1)`` of eq. 33 in the paper's form.

        ``A1 = [[0, 1], [-n3, -n2]]``, ``c1 = [1, 0]``, ``d1 = d1`` and ``b1`` the first two Markov
        parameters of the strictly proper part: ``b1 = [d2 - n2 d1, d3 - n3 d1 - n2 (d2 - n2 d1)]``.
        (The paper's printed B1 lost the ``n2`` of the first entry.)
        """
        h1 = self.d2 - self.n2 * self.d1
        h2 = self.d3 - self.n3 * self.d1 - self.n2 * h1
        A1 = np.array([[0.0, 1.0], [-self.n3, -self.n2]])
        return A1, np.array([h1, h2]), np.array([1.0, 0.0]), self.d1

    def magnitude(self, omega: np.ndarray) -> np.ndarray:
        """``|w11(j w)|`` [-] at ``omega`` [rad/s] (Fig. 18)."""
        s = 1j * np.asarray(omega, dtype=float)
        return np.abs((self.d1 * s * s + self.d2 * s + self.d3) / (s * s + self.n2 * s + self.n3))


def output_weight(w11: Optional[SecondOrderWeight], n_outputs: int = 2, heading_weight: float = 1.0) -> LtiWeight:
    """``W1 = diag(w11(s), heading_weight, ...)`` on ``y = [phi, psi]`` (eq. 30; the paper's heading weight is 1).

    ``w11=None`` gives a static weight of 1 on roll.
    """
    if not (np.isfinite(heading_weight) and heading_weight > 0.0):
        raise WeightMatrixError(f"heading weight must be positive (psi is an integrator the cost must see), found {heading_weight}")
    D = np.eye(n_outputs)
    D[1:, 1:] *= heading_weight
    if w11 is None:
        return LtiWeight(np.zeros((0, 0)), np.zeros((0, n_outputs)), np.zeros((n_outputs, 0)), D)
    A1, b1, c1, d1 = w11.state_space()
    B = np.zeros((2, n_outputs))
    B[:, 0] = b1
    C = np.zeros((n_outputs, 2))
    C[0] = c1
    D[0, 0] = d1
    return LtiWeight(A1, B, C, D)


def input_weight(rho: float, n_inputs: int) -> LtiWeight:
    """Static input weight ``W2 = rho I`` (eq. 31, rho = 0.1 in the paper); z2 = rho u."""
    if not (np.isfinite(rho) and rho > 0.0):
        raise WeightMatrixError(f"input weight rho must be positive (R_uu = rho^2 I must be positive definite), found {rho}")
    return LtiWeight(np.zeros((0, 0)), np.zeros((0, n_inputs)), np.zeros((n_inputs, 0)), rho * np.eye(n_inputs))


@dataclass(frozen=True)
class AugmentedPlant:
    """The weighted plant of eqs. 38-39: ``X = [x x1 x2]``, ``X' = Abar X + Bbar u``, ``Z = Cbar X + Dbar u``.

    ``Z = [z1 z2]`` with ``z1 = W1 y`` and ``z2 = W2 u``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    n_plant: int
    n_w1: int
    n_w2: int
    n_z1: int


def augment(A: np.ndarray, B: np.ndarray, C: np.ndarray, W1: LtiWeight, W2: LtiWeight) -> AugmentedPlant:
    """Build the augmented plant of eq. 39 from the plant ``(A, B, C)`` and weights W1 (on y), W2 (on u).

    ::

        Abar = [[A, 0, 0], [B1 C, A1, 0], [0, 0, A2]]     Bbar = [[B], [0], [B2]]
        Cbar = [[D1 C, C1, 0], [0, 0, C2]]                Dbar = [[0], [D2]]
    """
    A = as_matrix("A", A)
    n = A.shape[0]
    B = as_matrix("B", B, n)
    C = as_matrix("C", C, None, n)
    p, m = C.shape[0], B.shape[1]
    if W1.B.shape[1] != p or W1.D.shape[1] != p:
        raise ShapeError(f"W1 must take the {p} outputs of C, found input dimension {W1.D.shape[1]}")
    if W2.B.shape[1] != m or W2.D.shape[1] != m:
        raise ShapeError(f"W2 must take the {m} inputs of B, found input dimension {W2.D.shape[1]}")
    k1, k2 = W1.order, W2.order
    q1, q2 = W1.D.shape[0], W2.D.shape[0]
    N = n + k1 + k2
    Ab = np.zeros((N, N))
    Ab[:n, :n] = A
    Ab[n : n + k1, :n] = W1.B @ C
    Ab[n : n + k1, n : n + k1] = W1.A
    Ab[n + k1 :, n + k1 :] = W2.A
    Bb = np.zeros((N, m))
    Bb[:n] = B
    Bb[n + k1 :] = W2.B
    Cb = np.zeros((q1 + q2, N))
    Cb[:q1, :n] = W1.D @ C
    Cb[:q1, n : n + k1] = W1.C
    Cb[q1:, n + k1 :] = W2.C
    Db = np.zeros((q1 + q2, m))
    Db[q1:] = W2.D
    return AugmentedPlant(A=Ab, B=Bb, C=Cb, D=Db, n_plant=n, n_w1=k1, n_w2=k2, n_z1=q1)


def fwlqr(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    W1: LtiWeight,
    W2: LtiWeight,
    *,
    state_names: Optional[Sequence[str]] = None,
    input_names: Optional[Sequence[str]] = None,
) -> tuple[LqrResult, AugmentedPlant]:
    """Frequency-weighted LQR (eqs. 28-43).

    Minimises ``J = int |W1 y|^2 + |W2 u|^2 dt`` by the cross-weighted LQR of the augmented plant:
    ``R_xx = Cbar^T Cbar``, ``R_xu = Cbar^T Dbar``, ``R_uu = Dbar^T Dbar`` (eq. 40), ARE eq. 41,
    gain eq. 42 on the augmented state ``X = [x x1 x2]`` (eq. 43). With the paper's static
    ``W2 = rho`` the cross term is zero; a dynamic W2 makes it non-zero.

    Returns
    -------
    (LqrResult, AugmentedPlant)
        Gain of shape (m, n + k1 + k2) and the augmented plant it belongs to.
    """
    aug = augment(A, B, C, W1, W2)
    Rxx = aug.C.T @ aug.C
    Rxu = aug.C.T @ aug.D
    Ruu = aug.D.T @ aug.D
    names = None
    if state_names is not None:
        names = list(state_names) + [f"w1_{i}" for i in range(aug.n_w1)] + [f"w2_{i}" for i in range(aug.n_w2)]
    N = Rxu if np.any(Rxu) else None
    return lqr(aug.A, aug.B, Rxx, Ruu, N, state_names=names, input_names=input_names), aug
