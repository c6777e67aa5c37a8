"""The autopilot's settings and its core built from them, ROS-free: what the node and the campaign engine share.

:func:`settings_mapping` reads a run's gains and settings files into the run-time mapping whose keys are the
node's parameters; :func:`settings_from` checks a mapping back into gains and settings; :func:`load_autopilot`
builds the :class:`~ship_autopilot.core.AutopilotCore` of a run (the node, the campaign's fast engine).
"""

from __future__ import annotations

from typing import Optional

from ship_autopilot.core import ENGAGE_WAIT, AutopilotCore
from ship_autopilot.pd import PDGains, load_gains
from ship_autopilot.supervision import AutopilotConfig
from ship_base.config import ConfigError, load_file, resolve


def settings_mapping(gains_name: str, config_name: str) -> dict:
    """The run-time mapping of an autopilot: its settings file's keys, and ``gains`` as in its gains file.

    A rate of turn or an acceleration limit of 0 stands for none (the file's ``null``), so that every
    setting is a number a ``ros2 param set`` can change.
    """
    from ship_base.config import read_yaml

    settings = read_yaml(resolve(config_name, "autopilot"))
    gains = read_yaml(resolve(gains_name, "gains"))
    mapping = dict(settings) if isinstance(settings, dict) else {}
    turn = mapping.get("turn_rate") or {}
    mapping["turn_rate"] = {"max_rate_deg_min": turn.get("max_rate_deg_min", 0.0), "time_constant_s": turn.get("time_constant_s", 20.0),
                            "max_accel_deg_s2": turn.get("max_accel_deg_s2") or 0.0}
    mapping["gains"] = dict(gains.get("gains", {})) if isinstance(gains, dict) else {}
    return mapping


def settings_from(mapping: dict) -> tuple[PDGains, AutopilotConfig]:
    """Gains and settings of a run-time mapping (see :func:`settings_mapping`).

    Raises
    ------
    ConfigError
        Naming the key, the value and what was expected.
    """
    from ship_base.config import load

    rest = {k: v for k, v in mapping.items() if k != "gains"}
    turn = dict(rest.get("turn_rate") or {})
    if not turn.get("max_rate_deg_min"):
        rest["turn_rate"] = None  # 0: the setpoint is stepped, as in paper 1
    else:
        if not turn.get("max_accel_deg_s2"):
            turn.pop("max_accel_deg_s2", None)
        rest["turn_rate"] = turn
    return load(PDGains, mapping.get("gains", {}), "gains"), load(AutopilotConfig, rest, "autopilot")


def load_autopilot(gains_name: str, config_name: str, steering_limit: float, sample_period: float,
                   engage_wait: float = ENGAGE_WAIT, speed: Optional[float] = None) -> tuple[AutopilotCore, Optional[str]]:
    """The core from the run's gains and settings; invalid gains give a core without gains and the reason.

    Raises
    ------
    ConfigError
        The settings file is invalid (the node cannot run without them).
    """
    config = load_file(AutopilotConfig, resolve(config_name, "autopilot"))
    problem = None
    try:
        gains: Optional[PDGains] = load_gains(gains_name)
    except ConfigError as exc:  # run, but hold midships and raise the alarm: the bridge must see it
        gains, problem = None, str(exc)
    return AutopilotCore(gains, steering_limit, config, sample_period, engage_wait, speed), problem
