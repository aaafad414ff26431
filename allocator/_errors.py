"""Typed errors. Every error names the offending field and, where there is a closed set, the choices.

The exception tree (every class is raised on bad input; none is raised for an unattainable torque,
which is a result with status ``unattainable`` and its residual)::

    ValueError
    └── AllocatorError            field, reason, choices (message = "field: reason (valid choices: …)")
        ├── ModelError            an eye-model file or dictionary is invalid
        ├── GazeError             a gaze is malformed or out of range
        ├── TorqueError           a torque array has the wrong shape or non-finite entries
        ├── OptionError           an option is unknown for the strategy, or its value is invalid
        │   ├── UnknownStrategyError   the strategy name is not registered
        │   ├── UnknownBackendError    the backend is not known, or its package failed to import
        │   └── UnknownMuscleError     a muscle name is not one of the model's muscles
        └── RecordingError        a tracker recording file is malformed (names the file and line)

A backend that fails on a row is not an exception either: the row is re-solved by the reference
solver, and a row no solver certifies gets status ``solver_error`` (see ``nonnegative_qp``).
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "AllocatorError",
    "ModelError",
    "GazeError",
    "TorqueError",
    "OptionError",
    "UnknownStrategyError",
    "UnknownBackendError",
    "UnknownMuscleError",
    "RecordingError",
]


class AllocatorError(ValueError):
    """Base of every error this package raises on bad input.

    Attributes
    ----------
    field : str
        Dotted path of the offending input (``"options.group"``, ``"muscles.SO.pulley_mm"``...).
    reason : str
        What is wrong, as a sentence fragment without the field (``"must be ≥ 0, got -1"``).
    choices : tuple[str, ...] | None
        The valid choices, when the field takes one of a closed set.
    message : str
        ``"<field>: <reason>"`` followed by ``" (valid choices: a, b)"`` when there are choices; also
        ``str(error)``.
    """

    def __init__(self, field: str, reason: str, choices: Iterable[str] | None = None):
        self.field = field
        self.reason = reason
        self.choices = tuple(choices) if choices is not None else None
        text = f"{field}: {reason}"
        if self.choices is not None:
            text += f" (valid choices: {', '.join(self.choices)})"
        self.message = text
        super().__init__(text)

    def renamed(self, field: str) -> AllocatorError:
        """The same error (same class, reason and choices) about another field name, e.g. the name a
        caller's own input format gives it."""
        return type(self)(field, self.reason, self.choices)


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


class RecordingError(AllocatorError):
    """A tracker recording file is malformed or unusable. ``field`` names the file and, for a text file,
    the line (``"rec.asc, line 12"``); :attr:`line` is that 1-based line number (``None`` when the
    problem is not on one line)."""

    def __init__(self, field: str, reason: str, choices: Iterable[str] | None = None, line: int | None = None):
        super().__init__(field, reason, choices)
        self.line = line

    def renamed(self, field: str) -> AllocatorError:
        return type(self)(field, self.reason, self.choices, self.line)
