"""Command arbitration, ROS-free: which controller's command is taken, and what the actuators get.

Several controllers command one vessel (the autopilot the steering actuator, the stabilizer the
fins and the pods): each holds a *contribution*, ``{actuator: value}``, and the actuators get the
sum of the contributions per actuator (:func:`command_vector`; the vessel clips the sum). A
command is taken as its controller's new contribution unless it is refused:

- its role is not in the run (``role``);
- it names an actuator its role does not own, :data:`ship_msgs.topics.CONTROLLERS` (``not_owned``);
- it is stamped more than ``max_lead`` ahead of sim time (``future``): no controller answers the future;
- live, it is stamped more than ``max_age`` behind sim time (``old``);
- it is stamped before the last command taken from its role (``replay``): a past command of the
  graph's sent again, its tag valid, its time over.

A contribution not renewed for ``command_hold`` sim seconds returns to neutral (:meth:`Arbiter.expire`).
Which step a lockstep answer belongs to, and the counting and alarms of refusals, are the
stepper's (:mod:`ship_sim.lockstep`). Stamps are integer sim nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Optional, Sequence

from ship_base.units import NS


def command_vector(contributions: Iterable[Mapping[str, float]], command_names: Sequence[str]) -> tuple[float, ...]:
    """The contributions summed per actuator, in the vessel's command order [rad].

    Parameters
    ----------
    contributions : iterable of mapping
        One ``{actuator: value}`` per controller [rad]; an actuator a contribution does not name
        gets nothing from it.
    command_names : sequence of str
        The vessel's actuators, in the order of its ``u``.
    """
    contributions = tuple(contributions)
    return tuple(sum(c.get(name, 0.0) for c in contributions) for name in command_names)


@dataclass(frozen=True)
class Refusal:
    """Why a command is not taken: ``reason`` (counted by it) and the text for the log and the alarm."""

    reason: str
    text: str


class Arbiter:
    """The controllers' contributions and the rules that take or refuse a command (module docstring).

    Parameters
    ----------
    roles : tuple of str
        The controllers of the run, in the run's order.
    owned : mapping
        ``{role: actuators it may command}`` for every declared controller.
    command_names : tuple of str
        The vessel's actuators, in the order of ``u``.
    max_lead : float
        Sim seconds a command's stamp may be ahead of sim time.
    max_age : float or None
        Sim seconds a command may be old; None: no limit (lockstep, where the stepper takes an
        answer for its own step only).
    command_hold : float
        Sim seconds a contribution is held without a new command before it returns to neutral.
    """

    def __init__(self, roles: Sequence[str], owned: Mapping[str, Sequence[str]], command_names: Sequence[str], max_lead: float,
                 max_age: Optional[float], command_hold: float):
        self.command_names = tuple(command_names)
        self.owned = {role: frozenset(a) for role, a in owned.items()}
        self.max_lead = max_lead
        self.max_age = max_age
        self.command_hold = command_hold
        self._hold_ns = int(round(command_hold * NS))
        self.contrib: dict[str, dict[str, float]] = {role: {} for role in roles}
        self.last_command_ns = {role: 0 for role in roles}  # sim time the contribution was last renewed
        self._last_stamp = {role: -1 for role in roles}  # stamp of the last command taken

    def refusal(self, role: str, stamp_ns: int, contribution: Mapping[str, float], t_ns: int) -> Optional[Refusal]:
        """Why a command from ``role`` stamped ``stamp_ns`` is refused at sim time ``t_ns``; None: it may be taken."""
        if role not in self.contrib:
            return Refusal("role", f"no {role} in this run: its commands are not taken")
        foreign = sorted(set(contribution) - self.owned.get(role, frozenset()))
        if foreign:
            return Refusal("not_owned", f"{role} may not command {foreign} (it commands {sorted(self.owned.get(role, ()))})")
        offset = (stamp_ns - t_ns) / NS
        t = t_ns / NS
        if offset > self.max_lead:
            return Refusal("future", f"stamp {stamp_ns / NS:.3f} s is {offset:.3f} s ahead of sim time {t:.3f} s (limit {self.max_lead:g} s)")
        if self.max_age is not None and -offset > self.max_age:
            return Refusal("old", f"stamp {stamp_ns / NS:.3f} s is {-offset:.3f} s behind sim time {t:.3f} s (limit {self.max_age:g} s)")
        if stamp_ns < self._last_stamp[role]:
            return Refusal("replay", f"stamp {stamp_ns / NS:.3f} s is before that of the last command taken from {role}, "
                                     f"{self._last_stamp[role] / NS:.3f} s (a past command sent again)")
        return None

    def take(self, role: str, stamp_ns: int, contribution: dict[str, float], t_ns: int) -> None:
        """``role``'s command stamped ``stamp_ns`` is its contribution from sim time ``t_ns`` on."""
        self.contrib[role] = contribution
        self.last_command_ns[role] = t_ns
        self._last_stamp[role] = stamp_ns

    def vector(self) -> tuple[float, ...]:
        """The actuators' commands now: :func:`command_vector` of the contributions [rad]."""
        return command_vector(self.contrib.values(), self.command_names)

    def expire(self, t_ns: int) -> list[str]:
        """The roles whose contribution returns to neutral at ``t_ns``: silent for longer than ``command_hold``."""
        silent = [role for role, last in self.last_command_ns.items() if self.contrib[role] and t_ns - last > self._hold_ns]
        for role in silent:
            self.contrib[role] = {}
        return silent
