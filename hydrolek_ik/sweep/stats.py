"""Per-(solver, tolerance) statistics of sweep rows: :class:`SolverStats`, :class:`StatsTable`.

Derived from the rows alone (so from ``solutions.csv`` alone). ``StatsTable.to_dict()`` is
the ``results`` list of ``summary.json`` and ``sweep --json``. A statistic without a value
(no sample, or not finite, e.g. the median error of targets at 1e300 m) is ``None`` and
its entry's ``null_reasons`` says why, so the JSON stays strict.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik.sweep.rows import SweepRow


@dataclass(frozen=True)
class SolverStats:
    """Statistics of one solver label at one tolerance.

    Times are per solve [s]: median, 95th percentile (``numpy.percentile``, linear) and
    mean over all targets; ``*_common`` over the targets that every solver of
    ``common_over`` solved at that tolerance, as the paper's Table II does. ``None``
    where a statistic has no sample (no success, empty common set) or is not finite;
    ``null_reasons`` maps each such field to the reason.

    The field names are the keys of the ``results`` entries of ``summary.json``;
    ``stats["n"]`` reads a field as that document holds it.
    """

    solver: str
    preset: str
    tolerance_m: float
    n: int
    successes: int
    success_rate: float
    median_time_s: float
    p95_time_s: float
    mean_time_s: float
    median_iterations: float
    median_iterations_success: float | None
    median_position_error_m: float | None
    max_position_error_success_m: float | None
    statuses: Mapping[str, int]
    failed_indices: tuple[int, ...]
    common_n: int
    common_over: tuple[str, ...]
    mean_time_s_common: float | None
    median_time_s_common: float | None
    null_reasons: Mapping[str, str] = field(default_factory=dict)

    @property
    def failures(self) -> int:
        """Targets not solved."""
        return self.n - self.successes

    def to_dict(self) -> dict[str, Any]:
        """The JSON entry (field order; lists and a plain dict for the collections)."""
        return {name: _plain(getattr(self, name)) for name in _FIELDS}

    def __getitem__(self, key: str) -> Any:
        if key not in _FIELDS:
            raise KeyError(key)
        return _plain(getattr(self, key))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SolverStats:
        """From a JSON entry written by :meth:`to_dict`."""
        values = {name: d[name] for name in _FIELDS if name != "null_reasons"}
        values["null_reasons"] = dict(d.get("null_reasons", {}))
        values["statuses"] = dict(values["statuses"])
        values["failed_indices"] = tuple(values["failed_indices"])
        values["common_over"] = tuple(values["common_over"])
        return cls(**values)


_FIELDS = tuple(f.name for f in fields(SolverStats))


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, Mapping):
        return dict(value)
    return value


@dataclass(frozen=True)
class StatsTable:
    """The statistics of a sweep, one entry per (solver label, tolerance), in sweep order."""

    entries: tuple[SolverStats, ...] = ()
    _index: dict[tuple[str, float], SolverStats] = field(
        init=False, repr=False, compare=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "entries", tuple(self.entries))
        self._index.update({(s.solver, s.tolerance_m): s for s in self.entries})

    def get(self, label: str, tolerance: float) -> SolverStats | None:
        """The statistics of ``label`` at ``tolerance``; None if that pair was not run."""
        return self._index.get((label, tolerance))

    def __iter__(self) -> Iterator[SolverStats]:
        return iter(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def labels(self) -> list[str]:
        """Solver labels in order of first appearance."""
        return list(dict.fromkeys(s.solver for s in self.entries))

    def to_dict(self) -> list[dict[str, Any]]:
        """The ``results`` list of ``summary.json``."""
        return [s.to_dict() for s in self.entries]

    @classmethod
    def from_dicts(cls, entries: Iterable[Mapping[str, Any]]) -> StatsTable:
        """From the ``results`` list of a ``summary.json``."""
        return cls(tuple(SolverStats.from_dict(d) for d in entries))


def summarize(
    rows: Sequence[SweepRow],
    labels: Sequence[str] | None = None,
    tolerances: Sequence[float] | None = None,
    common_over: Sequence[str] | None = None,
) -> StatsTable:
    """Per-(solver, tolerance) statistics of sweep rows (see :class:`SolverStats`).

    Args:
        rows: The rows.
        labels: Solver labels, in table order (default: order of first appearance).
        tolerances: Tolerances, in table order (default: order of first appearance).
        common_over: Labels whose common successes define the ``*_common`` statistics
            (default: all ``labels``).

    Returns:
        One entry per (solver, tolerance) that has rows, in the order of ``labels`` then
        ``tolerances``.
    """
    labels = list(dict.fromkeys(r.solver for r in rows)) if labels is None else list(labels)
    if tolerances is None:
        tolerances = list(dict.fromkeys(r.tolerance_m for r in rows))
    groups: dict[tuple[str, float], list[SweepRow]] = {}
    for r in rows:
        groups.setdefault((r.solver, r.tolerance_m), []).append(r)
    common_labels = labels if common_over is None else [x for x in common_over if x in labels]
    common = _common_successes(groups, common_labels, tolerances)
    out = []
    for label in labels:
        for tol in tolerances:
            group = sorted(groups.get((label, tol), []), key=lambda r: r.index)
            if group:
                out.append(_group_stats(label, tol, group, common[tol], common_labels))
    return StatsTable(tuple(out))


def _common_successes(
    groups: Mapping[tuple[str, float], Sequence[SweepRow]],
    labels: Sequence[str],
    tolerances: Sequence[float],
) -> dict[float, set[int]]:
    """Per tolerance, the target indices that every solver of ``labels`` solved."""
    common: dict[float, set[int]] = {}
    for tol in tolerances:
        sets = [{r.index for r in groups.get((x, tol), []) if r.success} for x in labels]
        common[tol] = set.intersection(*sets) if sets else set()
    return common


def _group_stats(
    label: str,
    tol: float,
    group: Sequence[SweepRow],
    common: set[int],
    common_labels: Sequence[str],
) -> SolverStats:
    """The statistics of the rows of one (solver, tolerance), sorted by target index."""
    times = np.array([r.time_s for r in group])
    iters = np.array([r.iterations for r in group], dtype=float)
    ok = np.array([r.success for r in group])
    errs = np.array([r.position_error_m for r in group])
    in_common = np.array([r.index in common for r in group])
    reasons: dict[str, str] = {}
    none_solved, none_common = "no successes", "no target solved by every solver of common_over"
    with np.errstate(all="ignore"):  # huge errors overflow: the value becomes None, with why
        return SolverStats(
            solver=label,
            preset=group[0].preset,
            tolerance_m=tol,
            n=len(group),
            successes=int(ok.sum()),
            success_rate=float(ok.mean()),
            median_time_s=float(np.median(times)),
            p95_time_s=float(np.percentile(times, 95)),
            mean_time_s=float(times.mean()),
            median_iterations=float(np.median(iters)),
            median_iterations_success=_stat(
                np.median, iters[ok], "median_iterations_success", none_solved, reasons
            ),
            median_position_error_m=_stat(
                np.median, errs, "median_position_error_m", "no rows", reasons
            ),
            max_position_error_success_m=_stat(
                np.max, errs[ok], "max_position_error_success_m", none_solved, reasons
            ),
            statuses=dict(sorted(Counter(r.status for r in group).items())),
            failed_indices=tuple(r.index for r in group if not r.success),
            common_n=int(in_common.sum()),
            common_over=tuple(common_labels),
            mean_time_s_common=_stat(
                np.mean, times[in_common], "mean_time_s_common", none_common, reasons
            ),
            median_time_s_common=_stat(
                np.median, times[in_common], "median_time_s_common", none_common, reasons
            ),
            null_reasons=reasons,
        )


def _stat(
    func: Callable[[npt.NDArray[Any]], Any],
    values: npt.NDArray[Any],
    name: str,
    empty_reason: str,
    reasons: dict[str, str],
) -> float | None:
    """``func(values)`` as a float; None (``reasons[name]`` says why) if empty or not finite."""
    if not len(values):
        reasons[name] = empty_reason
        return None
    value = float(func(values))
    if not math.isfinite(value):
        reasons[name] = f"not finite ({value}): the values overflow"
        return None
    return value
