"""From a :class:`~roll_stabilizer.config.StabilizerConfig` and a plant model to a steppable controller.

This is what the node (and ``scripts/reproduce.py roll``) calls at start-up: choose the design
plant (nominal plant by eq. 27 or a fixed frequency), select the actuator columns, design the
gain by LQR or FW-LQR, and wrap it into a :class:`~roll_stabilizer.controller.FwLqrController`;
:func:`build_core` puts it in the node's :class:`~roll_stabilizer.core.StabilizerCore` (the campaign's fast
engine builds the same core without ROS).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from roll_stabilizer.config import DesignMethod, StabilizerConfig
from roll_stabilizer.controller import FwLqrController, controller_from_gain
from roll_stabilizer.core import StabilizerCore
from roll_stabilizer.errors import DesignError
from roll_stabilizer.fwlqr import AugmentedPlant, SecondOrderWeight, fwlqr, input_weight, output_weight
from roll_stabilizer.lqr import LqrResult, lqr
from roll_stabilizer.nominal import NominalPlant, frequency_grid, nominal_plant
from roll_stabilizer.statespace import STATE_NAMES, Actuator, PlantModel, select_inputs
from roll_stabilizer.sharing import PodShareModel


@dataclass(frozen=True)
class StabilizerDesign:
    """A finished design and how it was reached.

    Attributes
    ----------
    method : DesignMethod
    actuators : tuple of Actuator
    design_frequency : float
        Frequency of the plant matrices used [rad/s].
    nominal : NominalPlant or None
        The eq. 27 search, when one was made.
    w11 : SecondOrderWeight or None
        Roll weight of an FW-LQR design.
    gain : LqrResult
        Gain on the selected actuators (plant or augmented state) and its closed-loop poles.
    controller : FwLqrController
        The run-time controller on the full ``u = [alpha_c, delta_c]``.
    design_time : float
        Wall time of search + synthesis [s] (measured, not asserted).
    """

    method: DesignMethod
    actuators: tuple[Actuator, ...]
    design_frequency: float
    nominal: Optional[NominalPlant]
    w11: Optional[SecondOrderWeight]
    gain: LqrResult
    controller: FwLqrController
    design_time: float


def _design_lqr(cfg: StabilizerConfig, A, B, C, omega: float) -> tuple[LqrResult, None, None]:
    assert cfg.lqr is not None  # guaranteed by StabilizerConfig.__post_init__
    names = [a.value for a in cfg.actuators]
    return lqr(A, B, cfg.lqr.q.matrix(), cfg.lqr.r.matrix(cfg.actuators), state_names=STATE_NAMES, input_names=names), None, None


def _design_fwlqr(cfg: StabilizerConfig, A, B, C, omega: float) -> tuple[LqrResult, AugmentedPlant, SecondOrderWeight]:
    w11 = cfg.fwlqr.roll_weight.weight(omega)
    W1 = output_weight(w11, C.shape[0], cfg.fwlqr.heading_weight)
    W2 = input_weight(cfg.fwlqr.rho, B.shape[1])
    names = [a.value for a in cfg.actuators]
    result, aug = fwlqr(A, B, C, W1, W2, state_names=STATE_NAMES, input_names=names)
    return result, aug, w11


#: The one place a design method is chosen.
DESIGNERS: dict[DesignMethod, Callable[..., tuple]] = {DesignMethod.LQR: _design_lqr, DesignMethod.FWLQR: _design_fwlqr}


def design_stabilizer(cfg: StabilizerConfig, model: PlantModel, sample_period: float) -> StabilizerDesign:
    """Design the stabilizer described by ``cfg`` for the plant family ``model``.

    Parameters
    ----------
    cfg : StabilizerConfig
    model : callable
        ``omega -> (A, B, E, C)`` at wave frequency omega [rad/s] (eqs. 17-19), e.g.
        ``functools.partial(ship_sim.cruise.model.linear_model, ...)`` for one speed.
    sample_period : float
        Control period of the controller [s].

    Raises
    ------
    DesignError
        (a ValueError) naming the cause: unstabilisable actuators, indefinite weights, ARE failure.
    """
    start = time.perf_counter()
    nominal = None
    if cfg.design_frequency is None:
        ns = cfg.nominal_search
        grid = frequency_grid(ns.omega_min, ns.omega_max, ns.omega_step)
        nominal = nominal_plant(model, grid, columns=[a.column for a in cfg.actuators])
        omega, A, B_full, C = nominal.omega, nominal.A, nominal.B, nominal.C
    else:
        omega = cfg.design_frequency
        A, B_full, _, C = (np.asarray(a, dtype=float) for a in model(omega))
    B = select_inputs(B_full, cfg.actuators)
    result, aug, w11 = DESIGNERS[cfg.method](cfg, A, B, C, omega)
    controller = controller_from_gain(result, aug, cfg.actuators, cfg.limits, sample_period)
    return StabilizerDesign(
        method=cfg.method,
        actuators=cfg.actuators,
        design_frequency=float(omega),
        nominal=nominal,
        w11=w11,
        gain=result,
        controller=controller,
        design_time=time.perf_counter() - start,
    )


def plant_family(vessel) -> PlantModel:
    """``omega -> (A, B, E, C)`` of a cruise-ship vessel, from :func:`ship_sim.cruise.model.linear_model`."""
    from ship_sim.cruise.model import linear_model

    def model(omega: float):
        lm = linear_model(vessel.model, omega)
        return lm.A, lm.B, lm.E, lm.C

    return model


def design_for(cfg: StabilizerConfig, vessel) -> tuple[Optional[FwLqrController], str]:
    """The controller of ``cfg`` on ``vessel``'s linear model and a line for the log; (None, why) if the design fails."""
    try:
        design = design_stabilizer(cfg, plant_family(vessel), vessel.sample_period)
    except DesignError as exc:
        return None, f"design failed: {exc}"
    return design.controller, (f"{design.method.value} on {[a.value for a in design.actuators]} at {design.design_frequency:.2f} rad/s, "
                               f"designed in {design.design_time * 1e3:.0f} ms; on at t={cfg.switch_on_time:g} s")


def build_core(cfg: StabilizerConfig, vessel, hold_heading: bool) -> tuple[StabilizerCore, str]:
    """Design the gain for ``vessel`` and wrap it in a core; a failed design gives a core without gain.

    Returns the core and a line for the log (the design, or why it failed).
    """
    pods = vessel.model.params.pods
    pod_model = PodShareModel(pods.natural_frequency, pods.damping_ratio, vessel.sample_period)
    controller, message = design_for(cfg, vessel)
    if controller is None:  # run, hold zero and raise the alarm: the bridge must see it
        message += "; fins and pods held at zero"
    return StabilizerCore(controller, pod_model, cfg.switch_on_time, hold_heading), message
