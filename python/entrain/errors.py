"""The exceptions entrain raises.

Every error of the library derives from :class:`EntrainError`. Errors in an input the user wrote
(a scenario, a record file, an argument out of its range) also derive from :class:`ValueError`,
so code that already catches ``ValueError`` keeps working; they carry where the input is wrong.
"""

from __future__ import annotations

from typing import Optional

__all__ = [
    "EntrainError",
    "ScenarioError",
    "RecordError",
    "ParameterError",
    "OutputExistsError",
    "SimulationError",
]


class EntrainError(Exception):
    """Base class of every error entrain raises."""


class ScenarioError(EntrainError, ValueError):
    """A scenario file is not valid.

    Attributes:
        file: the scenario file, as given.
        line, column: 1-based position of the mistake in the file (``None`` when not known).
        field: the field's path, as in ``studies[1].tolerance``.
        message: what is wrong, with the valid range.
    """

    file: str
    line: Optional[int]
    column: Optional[int]
    field: str
    message: str


class RecordError(EntrainError, ValueError):
    """A record file (CSV of force or flow velocity, or a tracked trajectory) cannot be used.

    Attributes:
        file: the record file.
        line: 1-based line (the header is line 1; 0 when the file cannot be read).
        column: the CSV column's name.
        message: what is wrong.
    """

    file: str
    line: int
    column: str
    message: str


class ParameterError(EntrainError, ValueError):
    """An argument of a call is out of its range (the message names it and the valid range).

    Attributes:
        parameter: the argument's name.
        index: for an array argument, the first element that is out of range (else ``None``).
    """

    parameter: str
    index: Optional[int]


class OutputExistsError(EntrainError, FileExistsError):
    """The output folder exists; pass ``force=True`` to overwrite or ``resume=True`` to continue.

    Attributes:
        path: the folder.
    """

    path: str


class SimulationError(EntrainError, RuntimeError):
    """A simulation failed: unstable, a step refused, or a model could not answer."""
