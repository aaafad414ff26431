"""Typed errors. Every error names the offending field and, where there is a closed set, the choices."""

from __future__ import annotations

from collections.abc import Iterable


class AllocatorError(ValueError):
    """Base of every error this package raises on bad input.

    Attributes
    ----------
    field : str
        Dotted path of the offending input (``"options.group"``, ``"muscles.SO.pulley_mm"``...).
    choices : tuple[str, ...] | None
        The valid choices, when the field takes one of a closed set.
    """

    def __init__(self, field: str, message: str, choices: Iterable[str] | None = None):
        self.field = field
        self.choices = tuple(choices) if choices is not None else None
        text = f"{field}: {message}"
        if self.choices is not None:
            text += f" (valid choices: {', '.join(self.choices)})"
        self.message = text
        super().__init__(text)


class ModelError(AllocatorError):
    """An eye-model file or dictionary is invalid (missing muscles, non-finite numbers, bad geometry)."""


class GazeError(AllocatorError):
    """A gaze specification is malformed or out of range."""


class TorqueError(AllocatorError):
    """A torque array has the wrong shape or non-finite entries."""


class OptionError(AllocatorError):
    """An option is unknown for the chosen strategy, or its value is invalid."""


class UnknownStrategyError(OptionError):
    """The strategy name is not registered."""


class UnknownBackendError(OptionError):
    """The backend name is not available (not known, or its package failed to import)."""


class UnknownMuscleError(OptionError):
    """A muscle name is not one of the model's muscles."""


class SolverError(RuntimeError):
    """A backend failed in a way that cannot be reported as a result status (never raised for
    unattainable torques, which are results)."""

    def __init__(self, backend: str, message: str):
        self.backend = backend
        super().__init__(f"backend {backend!r}: {message}")
