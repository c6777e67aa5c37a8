"""How the stabilizer shares the pods with the autopilot (superposition), ROS-free.

The pods steer the cruise ship. The autopilot commands its pod angle and the stabilizer adds a
share limited to +/-5 deg (paper 2's pod saturation); the plant sums both and clips the total to
the pods' 35 deg. Two choices keep the two controllers from fighting:

- **the autopilot owns the heading**: with an autopilot in the graph the stabilizer's heading state
  is zero (its gain on psi is not used), so it never steers against a course change. Alone, it
  holds the heading it had at switch-on, as in paper 2's runs. (Regulating the error to the
  autopilot's set course instead was measured to double the roll during a turn: the stabilizer
  then spends its pod share and fins on the 30 deg error.)
- **its own share of the pod**: its feedback on the pod states uses its own share of the pod
  angle, reconstructed by running the pod servo model (eq. 16) on its own commands, not the
  measured total, so the autopilot's steering is not mistaken for a roll command to be undone.
  The servo is linear below its saturation, so the two shares superpose exactly.

The autopilot helps from its side: on the cruise ship it turns at a limited rate of turn
(``config/autopilot/cruise.yaml``), so a course change does not throw the pods hard over and
ring the roll resonance.

What sharing cannot fix is the heel of the turn itself: a steady 20 deg/min turn at 23 kn heels
the ship 0.87 deg, and only the fins can hold it (in a steady turn the pod angle is fixed by the
rate of turn), which would take 33 deg of fin against their 20 deg limit
(:func:`roll_stabilizer.analysis.steady_turn`). During a turn the fins therefore sit on their
limit and the stabilizer removes the wave-frequency roll about as well as on a straight course,
but only part of the heel (measured: ``scripts/reproduce.py bridge``, README).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import scipy.linalg

from ship_base.units import wrap_to_pi


@dataclass(frozen=True)
class PodShareModel:
    """Second-order pod servo ``delta'' + 2 zeta w delta' + w^2 delta = w^2 delta_c`` discretised exactly.

    Attributes
    ----------
    natural_frequency : float
        omega_d [rad/s].
    damping_ratio : float
        zeta_d [-].
    sample_period : float
        Control period [s], over which the command is held.
    """

    natural_frequency: float
    damping_ratio: float
    sample_period: float
    _phi: np.ndarray = field(init=False, repr=False, compare=False)
    _gamma: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (self.natural_frequency > 0 and self.damping_ratio > 0 and self.sample_period > 0):
            raise ValueError(f"expected positive omega, zeta and period, found {self.natural_frequency}, {self.damping_ratio}, {self.sample_period}")
        w, z = self.natural_frequency, self.damping_ratio
        m = np.array([[0.0, 1.0, 0.0], [-(w**2), -2 * z * w, w**2], [0.0, 0.0, 0.0]])  # [delta, delta', delta_c]
        e = scipy.linalg.expm(m * self.sample_period)
        object.__setattr__(self, "_phi", e[:2, :2])
        object.__setattr__(self, "_gamma", e[:2, 2])

    def step(self, share: np.ndarray, command: float) -> np.ndarray:
        """``[delta_s, delta_s']`` one period later with ``command`` [rad] held."""
        return self._phi @ share + self._gamma * command


def stabilizer_state(joints: dict[str, tuple[float, float]], heading_ref: Optional[float], pod_share: np.ndarray) -> np.ndarray:
    """The design state ``x = [v p r phi psi_e alpha delta_s' delta_s]`` (eq. 17) from the plant's joints.

    Parameters
    ----------
    joints : dict
        ``{name: (position, velocity)}`` of ``/ship/state`` (sway, roll, yaw, fin, pod).
    heading_ref : float or None
        Heading to hold [rad]: psi enters as the error to it, wrapped to [-pi, pi). None (an
        autopilot owns the heading): psi_e = 0.
    pod_share : ndarray
        The stabilizer's own pod share ``[delta_s, delta_s']`` [rad, rad/s].
    """
    v = joints["sway"][1]
    phi, p = joints["roll"]
    psi, r = joints["yaw"]
    alpha = joints["fin"][0]
    psi_e = 0.0 if heading_ref is None else float(wrap_to_pi(psi - heading_ref))
    return np.array([v, p, r, phi, psi_e, alpha, pod_share[1], pod_share[0]])
