"""``compliant.run`` and its results: the native runner's summary and per-tick series wrapped
in two small classes."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _compliant

StrPath = Union[str, "os.PathLike[str]"]


class TrialResult:
    """One trial of a run: its summary (a dict, the trial's entry of ``summary.json``) and its
    per-tick series (``series[column]`` a 1-D float64 array; ``None`` when the config wrote no
    CSV, ``outputs.csv = false``). The series are the CSV's rows: every ``outputs.csv_every``-th
    tick."""

    def __init__(self, summary: Dict[str, Any], columns: Optional[List[str]], values):
        self.summary = summary
        self.columns: List[str] = list(columns or [])
        #: ``(columns, T)`` array, row ``i`` is column ``i`` (each column contiguous).
        self.values: Optional[np.ndarray] = values
        self.series: Optional[Dict[str, np.ndarray]] = (
            None if values is None else {c: values[i] for i, c in enumerate(self.columns)}
        )

    @property
    def condition(self) -> str:
        """The condition's name (``[[conditions]] name``)."""
        return self.summary["condition"]

    @property
    def seed(self) -> int:
        """The trial's seed (one of the config's ``seeds``)."""
        return self.summary["seed"]

    @property
    def index(self) -> int:
        """The trial's index in the sweep (its ``index`` in ``summary.json``)."""
        return self.summary["index"]

    @property
    def ticks(self) -> int:
        """Number of rows of the series (0 without one)."""
        return 0 if self.values is None else self.values.shape[1]

    def __getitem__(self, column: str) -> np.ndarray:
        """The per-tick series of ``column`` (e.g. ``"t"``, ``"k_s_z"``, ``"f_ext_z"``), a 1-D
        float64 array; ``KeyError`` naming the columns there are."""
        if self.series is None:
            raise KeyError(f"trial {self.index} ({self.condition}) has no series (outputs.csv = false)")
        try:
            return self.series[column]
        except KeyError:
            raise KeyError(
                f"no column {column!r} in trial {self.index} ({self.condition}); "
                f"columns: {', '.join(self.columns)}"
            ) from None

    def __repr__(self) -> str:
        return (
            f"TrialResult(index={self.index}, condition={self.condition!r}, seed={self.seed}, "
            f"ticks={self.ticks}, columns={len(self.columns)})"
        )


class Results:
    """What :func:`run` returns: ``summary`` (the run's ``summary.json`` as a dict, exactly as
    ``compliant run`` writes it), ``trials`` (one :class:`TrialResult` per trial, in summary
    order), ``dir`` (the run directory, ``None`` when it was temporary) and ``wall_s``."""

    def __init__(self, dir: Optional[str], summary: Dict[str, Any], wall_s: float, series):
        self.dir: Optional[Path] = None if dir is None else Path(dir)
        self.summary = summary
        self.wall_s = wall_s
        self.trials: List[TrialResult] = [
            TrialResult(t, None, None) if s is None else TrialResult(t, s[0], s[1])
            for t, s in zip(summary["trials"], series)
        ]

    def trial(self, condition: str, seed: Optional[int] = None) -> TrialResult:
        """The trial of ``condition`` (and ``seed``, needed when it ran several seeds)."""
        found = [
            t for t in self.trials if t.condition == condition and (seed is None or t.seed == seed)
        ]
        if len(found) == 1:
            return found[0]
        if not found:
            names = sorted({t.condition for t in self.trials})
            raise KeyError(f"no trial of condition {condition!r} (conditions: {', '.join(names)})")
        raise KeyError(f"condition {condition!r} ran seeds {[t.seed for t in found]}: give seed=")

    @property
    def failed(self) -> List[TrialResult]:
        """Trials that stopped early (an ``error`` or a ``safe_stop`` in their summary); the CLI
        exits with code 4 for these, ``run`` returns them here."""
        return [t for t in self.trials if t.summary.get("error") or t.summary.get("safe_stop")]

    def __len__(self) -> int:
        return len(self.trials)

    def __iter__(self) -> Iterator[TrialResult]:
        return iter(self.trials)

    def __getitem__(self, i: int) -> TrialResult:
        """The ``i``-th trial in summary order."""
        return self.trials[i]

    def __repr__(self) -> str:
        return (
            f"Results(experiment={self.summary.get('experiment')!r}, trials={len(self.trials)}, "
            f"dir={None if self.dir is None else str(self.dir)!r})"
        )


def run(
    config: StrPath,
    out: Optional[StrPath] = None,
    *,
    only: Optional[Sequence[str]] = None,
    jobs: Optional[int] = None,
    db: Optional[StrPath] = None,
    figures: bool = False,
    force: bool = False,
    set: Optional[Union[Mapping[str, Any], Sequence[str]]] = None,
) -> Results:
    """Run an experiment config (TOML) exactly as ``compliant run CONFIG`` does (the same code:
    demonstrate, fit, reproduce every condition and seed with online adaptation, measure) and
    return its summary and every trial's per-tick series as NumPy arrays.

    - ``out``: keep the run directory there (``compliant run --out``; ``force=True`` replaces
      an existing one). Default: a temporary directory, removed once the results are read, so
      nothing is left on disk.
    - ``db``: store the skill and trials in this skill database (``--db``). Default: none
      (``--no-db``), unlike the CLI's ``./compliant.db``.
    - ``only``: run only these conditions; ``jobs``: worker threads (default one per core);
      ``figures``: draw the figures into ``out`` (default off, ``--no-figures``).
    - ``set``: overrides applied over the config file in order, as ``compliant run --set``:
      a dict ``{"law.q_s": 55.0, "duration": 0.2}`` (each value written as its TOML literal:
      bool, int, float, str, list, dict) or a sequence of ``"KEY=VALUE"`` strings (the value
      TOML, e.g. ``"law.q_r=[0.0, 0.0, 1.0]"``). The run directory records them in
      ``config-set.toml``. A bad key or value is a ``compliant.ConfigError`` naming the
      ``--set`` argument.

    Runs without the GIL. Raises ``compliant.ConfigError`` (with ``file``, ``line`` and ``key``
    attributes) for a bad config, ``compliant.CompliantError`` for setup and I/O errors. A trial
    that diverges or safe-stops is not an exception: see :attr:`Results.failed`.
    """
    d, summary, wall_s, series = _compliant._run(
        os.fspath(config),
        None if out is None else os.fspath(out),
        None if only is None else list(only),
        jobs,
        None if db is None else os.fspath(db),
        figures,
        force,
        set,
    )
    return Results(d, summary, wall_s, series)
