"""The error hierarchy shared by ``vehicle`` and ``passenger_ocp``.

Every error either package raises on purpose derives from :class:`PassengerOCPError`,
and from ``ValueError`` (bad input) or ``RuntimeError`` (a computation that failed),
so callers can catch either the packages' errors or the builtin category.
``passenger_ocp.errors`` and ``vehicle`` re-export these classes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = [
    "PassengerOCPError",
    "ParameterError",
    "SignalError",
    "InputShapeError",
    "SolverError",
    "EquilibriumError",
    "ModelValidityWarning",
]


class PassengerOCPError(Exception):
    """Base class of every error raised on purpose by passenger_ocp and vehicle."""


class ParameterError(PassengerOCPError, ValueError):
    """A parameter name or value is invalid (names the parameter and the value)."""


class SignalError(PassengerOCPError, ValueError):
    """An unknown signal (state, input, output) name; the message lists valid names."""


class InputShapeError(PassengerOCPError, ValueError):
    """An array argument has the wrong shape, is not finite or is not sorted."""


class SolverError(PassengerOCPError, RuntimeError):
    """A numerical solver (IPOPT, CVODES, a Newton iteration) failed.

    Attributes
    ----------
    status : str
        The solver's own return status.
    stats : dict
        Solver statistics (iteration count, timings) where available.
    last_iterate : object
        The last iterate where available (e.g. the NLP solution vector).
    """

    def __init__(self, message: str, *, status: str | None = None,
                 stats: Mapping[str, Any] | None = None, last_iterate: Any = None) -> None:
        super().__init__(message)
        self.status = status
        self.stats = stats or {}
        self.last_iterate = last_iterate


class EquilibriumError(SolverError):
    """The static equilibrium could not be found to the requested residual."""


class ModelValidityWarning(UserWarning):
    """A simulation left the range in which the passive model is meaningful (e.g. the
    trunk folded forward: segment rotations of tens of degrees)."""
