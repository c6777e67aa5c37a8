"""What a roll-stabilizer design raises: a :class:`DesignError` (a ``ValueError``) subclass naming the cause."""

from __future__ import annotations


class DesignError(ValueError):
    """A stabilizer design could not be made; the message names the cause."""


class ShapeError(DesignError):
    """Matrices of inconsistent shape or with non-finite entries."""


class WeightMatrixError(DesignError):
    """A cost weight is not symmetric positive (semi-)definite as the LQR needs."""


class StabilizabilityError(DesignError):
    """A mode with Re(lambda) >= 0 cannot be moved by the selected actuators (e.g. fins at zero speed)."""


class RiccatiError(DesignError):
    """The algebraic Riccati equation has no stabilising solution or the solver failed."""
