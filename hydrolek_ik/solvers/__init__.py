"""IK solvers: the interface, the registry, and one module per built-in method."""

from hydrolek_ik.solvers.base import Problem, SolveOptions, Solver
from hydrolek_ik.solvers.registry import (
    ENTRY_POINT_GROUP,
    SolverInfo,
    create_solver,
    discover,
    get_solver_class,
    solver_names,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "Problem",
    "SolveOptions",
    "Solver",
    "SolverInfo",
    "create_solver",
    "discover",
    "get_solver_class",
    "solver_names",
]
