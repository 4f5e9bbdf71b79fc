"""Exceptions raised by roadform.

Every rejection of input is an :class:`InputError` (a ``ValueError``) or a
:class:`ParameterTypeError` (a ``TypeError``); :class:`ParameterError` also
carries the parameter's name, its value and the allowed range.  Failures of
the integrator are :class:`IntegrationError` (a ``RuntimeError``) with the
time reached in ``.t``.
"""

from __future__ import annotations

__all__ = [
    "RoadformError",
    "InputError",
    "ParameterError",
    "ParameterTypeError",
    "IntegrationError",
    "StepSizeError",
    "StepLimitError",
    "NonFiniteError",
]


class RoadformError(Exception):
    """Base class of all roadform exceptions."""


class InputError(RoadformError, ValueError):
    """An input value is invalid."""


class ParameterError(InputError):
    """A named parameter is outside its allowed range.

    Parameters
    ----------
    name : str
        Parameter name as the caller wrote it (e.g. ``"HeadGeometry.cone_angle_deg"``).
    value : object
        The rejected value.
    allowed : str
        The allowed range or set, in the units of `name` (e.g. ``"(0, 90] deg"``).
    """

    def __init__(self, name: str, value: object, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {value!r} is not allowed; allowed: {allowed}")


class ParameterTypeError(RoadformError, TypeError):
    """A parameter has the wrong type."""


class IntegrationError(RoadformError, RuntimeError):
    """The ODE integration failed.

    Attributes
    ----------
    t : float
        Time reached (s): the end of the last accepted step.
    """

    def __init__(self, message: str, t: float = float("nan")):
        super().__init__(message)
        self.t = t


class StepSizeError(IntegrationError):
    """The step size fell below 10 ulp of t (the problem is too stiff or singular there)."""


class StepLimitError(IntegrationError):
    """The limit on the number of steps was reached."""


class NonFiniteError(IntegrationError):
    """The state or its derivative became inf or NaN."""
