"""entrain: impulse-driven entrainment of coarse grains, from Python.

The same crates as the ``entrain`` command line, through a native module: scenarios (check, run,
results as numpy arrays or a pandas DataFrame), the rolling-pivot model vectorised over numpy
arrays, contact laws evaluated on arrays, and the DEM engine scripted step by step.

Physics after M. Valyrakis, P. Diplas, C. L. Dancey, "On the impulse criterion for entrainment
of coarse grains in air". Units are SI; forces in the rolling model are given as F/W.

Example::

    import entrain
    pivot = entrain.Pivot.tetrahedral(0.008, 0.008)        # the paper's pocket
    t = pivot.critical_duration([2.0, 4.0, 8.0], lam=1.0)  # s, exact model
    results = entrain.run("scenarios/paper.ron", out="out/paper", force=True)
    results["t_s"]                                         # a numpy array per column
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import errors
from ._entrain import Engine, Law, Pivot, __version__
from ._entrain import check as _check
from ._entrain import impulse_events, pockets
from ._entrain import read_columns as _read_columns
from ._entrain import run as _run
from .errors import (
    EntrainError,
    OutputExistsError,
    ParameterError,
    RecordError,
    ScenarioError,
    SimulationError,
)

__all__ = [
    "Engine",
    "EntrainError",
    "Law",
    "OutputExistsError",
    "ParameterError",
    "Pivot",
    "RecordError",
    "Results",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "check",
    "errors",
    "impulse_events",
    "pockets",
    "read_results",
    "run",
]

PathLike = Union[str, "os.PathLike[str]"]


class Results(dict):
    """The rows of a ``results.csv``: column name → numpy array, in the file's column order.

    Number columns are ``float64`` (NaN where a cell is empty: the row's study does not have
    that quantity), whole-number columns ``int64``, flags ``bool`` and text columns arrays of
    ``str``. ``out`` is the run's output folder, ``files`` what it wrote, ``wall_s`` its wall
    time (``None`` when read from a file).
    """

    out: Optional[str]
    files: List[str]
    wall_s: Optional[float]

    def __init__(self, columns: Dict[str, Any], out: Optional[str] = None,
                 files: Optional[List[str]] = None, wall_s: Optional[float] = None) -> None:
        super().__init__()
        for name, values in columns.items():
            if isinstance(values, list):
                values = np.asarray(values, dtype=str)
            self[name] = values
        self.out = out
        self.files = list(files or [])
        self.wall_s = wall_s

    @property
    def rows(self) -> int:
        """The number of rows (``len()`` counts the columns, as for any dict)."""
        return 0 if dict.__len__(self) == 0 else len(next(iter(self.values())))

    @property
    def columns(self) -> List[str]:
        """The column names."""
        return list(self.keys())

    def to_pandas(self) -> "Any":
        """The rows as a ``pandas.DataFrame`` (needs pandas: ``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # the message says what to do
            raise ImportError("Results.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame({k: v for k, v in self.items()})

    def where(self, **equal: Any) -> "Results":
        """The rows whose columns equal the given values, e.g. ``where(engine="dem")``."""
        mask = np.ones(self.rows, dtype=bool)
        for name, value in equal.items():
            if name not in self:
                raise KeyError(f"no column {name!r}; the columns are {self.columns}")
            mask &= self[name] == value
        return Results({k: v[mask] for k, v in self.items()}, self.out, self.files, self.wall_s)


def check(path: PathLike, set: Optional[Sequence[str]] = None,
          allow_large: bool = False) -> Dict[str, Any]:
    """Checks a scenario without running it (``entrain check``).

    Returns a dict with the scenario's ``name``, its pocket (``theta0`` rad, ``path_radius`` m,
    ``mass``/``modified_mass`` kg, ``static_threshold`` F/W), scales (``weight`` N, ``t_ff`` s),
    the DEM step ``dt`` (s), the ``law``'s name, its ``studies`` as (name, kind) and the
    ``description`` the command line prints. ``set`` takes ``PATH=VALUE`` overrides as
    ``--set`` does. Raises :class:`ScenarioError` (file, line, column, field) on a mistake.
    """
    return _check(os.fspath(path), list(set) if set is not None else None, allow_large)


def run(path: PathLike, out: Optional[PathLike] = None, threads: Optional[int] = None, *,
        force: bool = False, resume: bool = False, quiet: bool = True,
        set: Optional[Sequence[str]] = None, allow_large: bool = False) -> Results:
    """Runs a scenario as ``entrain run`` does and returns its ``results.csv`` as columns.

    ``out`` is the output folder (default: the scenario's ``outputs.dir``, else
    ``out/<name>`` in the working directory); an existing one needs ``force=True`` (overwrite)
    or ``resume=True`` (continue an interrupted run). ``threads`` defaults to all cores (at
    most the runner's cap). The run releases the GIL; Ctrl-C stops it between units of work
    (the units done are kept in ``results.csv``) and raises ``KeyboardInterrupt``.
    """
    summary = _run(os.fspath(path), os.fspath(out) if out is not None else None, threads,
                   force, resume, quiet, list(set) if set is not None else None, allow_large)
    columns = _read_columns(os.path.join(summary["out"], "results.csv"))
    return Results(columns, summary["out"], summary["files"], summary["wall_s"])


def read_results(path: PathLike) -> Results:
    """Reads a ``results.csv`` (a file, or the output folder holding one) as :class:`Results`."""
    p = os.fspath(path)
    if os.path.isdir(p):
        p = os.path.join(p, "results.csv")
    return Results(_read_columns(p), out=os.path.dirname(p) or ".")
