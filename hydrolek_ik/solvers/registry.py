"""Solver discovery through the ``hydrolek_ik.solvers`` entry-point group.

Every solver, built-in or third-party, is an entry point whose name is the solver's
registered name and whose value is a :class:`~hydrolek_ik.solvers.base.Solver` subclass::

    [project.entry-points."hydrolek_ik.solvers"]
    my-solver = "my_package.my_module:MySolver"

A plugin that fails to import does not break the others: it is listed with its error.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import metadata
from typing import Any

from hydrolek_ik.exceptions import SolverNotFound, UsageError
from hydrolek_ik.model import Chain
from hydrolek_ik.solvers.base import Solver

ENTRY_POINT_GROUP = "hydrolek_ik.solvers"


@dataclass(frozen=True)
class SolverInfo:
    """A registered solver.

    Attributes:
        name: Registered name (the entry-point name).
        value: Entry-point value, ``module:Class``.
        distribution: Distribution that declares it (``name version``).
        description: One-line description (or the load error).
        cls: The solver class, or None when it failed to load.
        error: Why loading failed, or None.
    """

    name: str
    value: str
    distribution: str
    description: str
    cls: type[Solver] | None
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``hydrolek-ik solvers --json``)."""
        return {
            "name": self.name,
            "description": self.description,
            "entry_point": self.value,
            "distribution": self.distribution,
            "loaded": self.cls is not None,
            "error": self.error,
        }


_cache: dict[str, SolverInfo] | None = None


def _load(ep: metadata.EntryPoint) -> SolverInfo:
    dist = ep.dist
    origin = f"{dist.metadata['Name']} {dist.version}" if dist is not None else "(unknown)"
    try:
        obj = ep.load()
    except Exception as exc:  # a broken plugin must not break discovery of the others
        return SolverInfo(ep.name, ep.value, origin, f"failed to load: {exc}", None, repr(exc))
    if not (isinstance(obj, type) and issubclass(obj, Solver)):
        msg = f"{ep.value} is not a hydrolek_ik.solvers.base.Solver subclass"
        return SolverInfo(ep.name, ep.value, origin, msg, None, msg)
    # The entry-point name is authoritative: a subclass of a built-in gets its own name.
    if obj.__dict__.get("name") != ep.name:
        obj = type(obj.__name__, (obj,), {"name": ep.name, "__module__": obj.__module__})
    return SolverInfo(ep.name, ep.value, origin, obj.description or obj.__doc__ or "", obj)


def discover(refresh: bool = False) -> dict[str, SolverInfo]:
    """All registered solvers by name (cached; ``refresh`` re-reads the entry points)."""
    global _cache
    if _cache is None or refresh:
        found: dict[str, SolverInfo] = {}
        for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            if ep.name not in found:  # first distribution wins on a name clash
                found[ep.name] = _load(ep)
        if not found:
            raise UsageError(
                "no solvers are registered: the hydrolek-ik distribution is not installed "
                "(run `pip install -e .` in the source tree so its entry points exist)"
            )
        _cache = found
    return dict(_cache)


def solver_names() -> list[str]:
    """Names of the solvers that loaded."""
    return sorted(n for n, i in discover().items() if i.cls is not None)


def get_solver_class(name: str) -> type[Solver]:
    """The class registered under ``name``.

    Raises:
        SolverNotFound: No such solver (the message lists the available ones), or it
            failed to load (the message says why).
    """
    infos = discover()
    info = infos.get(name)
    if info is None:
        raise SolverNotFound(name, [n for n, i in infos.items() if i.cls is not None])
    if info.cls is None:
        raise UsageError(f"solver {name!r} ({info.value}) failed to load: {info.error}")
    return info.cls


def create_solver(
    name: str,
    chain: Chain,
    preset: str | None = None,
    **params: Any,
) -> Solver:
    """Instantiate the solver registered as ``name`` on ``chain``.

    Args:
        name: Registered solver name, e.g. ``"dls"``.
        chain: Chain to solve for.
        preset: Preset name or tuned-parameter file; None = the solver's default.
        **params: Parameter overrides, and ``collision=`` a collision checker for this chain
            (see :class:`~hydrolek_ik.solvers.base.Solver`).
    """
    return get_solver_class(name)(chain, preset=preset, **params)
