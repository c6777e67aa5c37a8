"""The state space of paper 2's roll stabilizer (eqs. 17-19): names, indices, actuators and the plant model's type.

Paper 2 is Lee, Lee, Rhee & Choi, *The effect of the turning rate of the pod propeller on the roll
control system of the cruise ship* (``shared/papers/roll_control_fin_pod_fwlqr.ko.md``).

The plant is the constant-coefficient model of eqs. 17-19 evaluated at one wave frequency::

    x = [v p r phi psi alpha delta' delta]   (SI: m/s, rad/s, rad/s, rad, rad, rad, rad/s, rad)
    u = [alpha_c delta_c]                    (fin and pod angle commands [rad])
    d = [Y_W K_W N_W]                        (wave sway force [N], roll and yaw moments [N m])
    y = [phi psi]                            (roll and heading [rad])
    x' = A x + B u + E d,   y = C x

The design steps on it: :mod:`roll_stabilizer.lqr` (eqs. 20-23), :mod:`roll_stabilizer.nominal`
(eqs. 24-27), :mod:`roll_stabilizer.fwlqr` (eqs. 28-43); what they raise: :mod:`roll_stabilizer.errors`.
"""

from __future__ import annotations

import enum
from typing import Callable, Sequence

import numpy as np

from roll_stabilizer.errors import DesignError

STATE_NAMES = ("v", "p", "r", "phi", "psi", "alpha", "delta_rate", "delta")
OUTPUT_NAMES = ("phi", "psi")
DISTURBANCE_NAMES = ("Y_W", "K_W", "N_W")
V, P, R, PHI, PSI, ALPHA, DELTA_RATE, DELTA = range(8)


class Actuator(str, enum.Enum):
    """A roll-stabilising actuator; its value is the config name, :attr:`column` its column of ``u``."""

    FIN = "fin"
    POD = "pod"

    @property
    def column(self) -> int:
        """Index of this actuator's command in ``u = [alpha_c, delta_c]``."""
        return INPUT_ORDER.index(self)


#: Order of the commands in ``u`` (eq. 17): fin angle alpha_c, pod angle delta_c.
INPUT_ORDER = (Actuator.FIN, Actuator.POD)


#: ``omega -> (A, B, E, C)``: the plant's constant-coefficient model at wave frequency omega [rad/s].
PlantModel = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def select_inputs(B: np.ndarray, actuators: Sequence[Actuator]) -> np.ndarray:
    """Columns of ``B`` (or of any ``(..., m)`` matrix) for ``actuators``, in the given order."""
    if not actuators:
        raise DesignError("no actuator selected: choose fin, pod or both")
    if len(set(actuators)) != len(actuators):
        raise DesignError(f"actuator listed twice: {[a.value for a in actuators]}")
    return np.asarray(B)[..., [a.column for a in actuators]]
