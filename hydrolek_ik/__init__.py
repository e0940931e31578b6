"""hydrolek-ik: inverse kinematics for URDF arms on Pinocchio.

Quick start::

    import hydrolek_ik as hik

    chain = hik.load_chain()                      # bundled Brokk-HydroLek, right arm
    solver = hik.create_solver("dls", chain)
    result = solver.solve(hik.Target.from_xyz(0.9, 0.1, -0.3))
    print(result.success, result.q)

All units are SI: metres and radians; targets are expressed in the chain's base frame.
"""

from hydrolek_ik.exceptions import HydrolekError, ModelError, UsageError
from hydrolek_ik.model import Chain, RobotModel, load_chain
from hydrolek_ik.results import BatchResult, Result, Status
from hydrolek_ik.solvers import SolveOptions, Solver, create_solver, solver_names
from hydrolek_ik.targets import Target, TargetSet, sample_targets

__version__ = "0.1.0"

__all__ = [
    "BatchResult",
    "Chain",
    "HydrolekError",
    "ModelError",
    "Result",
    "RobotModel",
    "SolveOptions",
    "Solver",
    "Status",
    "Target",
    "TargetSet",
    "UsageError",
    "__version__",
    "create_solver",
    "load_chain",
    "sample_targets",
    "solver_names",
]
