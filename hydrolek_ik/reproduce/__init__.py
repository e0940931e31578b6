"""Reproduce the paper's case study (section 6) on the bundled model and write ``report.md``.

What runs (``reproduce(out_dir)``; ``quick=True`` shrinks every part for tests):

1. **One sweep** (:func:`hydrolek_ik.sweep.run_sweep`) over ``n`` targets sampled
   uniformly in joint space within the limits (``numpy.random.default_rng(seed)``, FK'd),
   every solve from mid-range of the limits, at the paper's tolerances 5, 2, 1 and 0.1 mm,
   with the solvers of Table II (``pinv``, ``transpose``, ``dls``, ``ik-pid``,
   ``state-space``) plus ``mink``, and the configurations of sections 6.1-6.2
   (``ik-pid:paper-p`` = Kp 0.02 alone, ``ik-pid:paper`` = tuned gains,
   ``state-space:paper`` = hand-tuned matrices, ``state-space:tuned`` = optimised, when a
   ``tuned`` preset exists, and ``state-space:jacobian`` = the model-derived matrices).
2. **The single goal (-10, 50, -20)** of Figs. 4 and 5: a dense search (FK of many uniform
   configurations, then bounded least squares from the nearest ones) over every signed
   axis permutation of the goal read in mm and in cm. None is reachable within 1 mm, so
   the figures use a documented reachable substitute (:func:`substitute_goal`).
3. **Figs. 4 and 5** (error against iteration), **Fig. 6** (workspace with the state-space
   solver's failures), success and time charts.
4. **Section 6.4**: the planar arm (bundled ``planar_3dof``) from q = 0, tip (6, 0, 0),
   to (5, 0, 0): the Jacobian methods stall, ``state-space:paper-planar`` converges.

Every number in the report is computed in the run; the paper's numbers are constants
here, quoted beside ours.

**Modules.** :mod:`~hydrolek_ik.reproduce.paper` (the paper's numbers),
:mod:`~hydrolek_ik.reproduce.availability` (which configurations can run),
:mod:`~hydrolek_ik.reproduce.goal` (the single goal), :mod:`~hydrolek_ik.reproduce.figures`
(Figs. 4-6), :mod:`~hydrolek_ik.reproduce.planar` (section 6.4),
:mod:`~hydrolek_ik.reproduce.data` (every number, typed), :mod:`~hydrolek_ik.reproduce.report`
and :mod:`~hydrolek_ik.reproduce.markdown` (``report.md``), :mod:`~hydrolek_ik.reproduce.run`
(:func:`reproduce`).
"""

from hydrolek_ik.reproduce.availability import plan_specs
from hydrolek_ik.reproduce.data import GoalSearch, ReproduceData, SubstituteGoal
from hydrolek_ik.reproduce.goal import search_goal_readings, substitute_goal
from hydrolek_ik.reproduce.paper import (
    FIG4_GAINS,
    PAPER_COUNTS,
    PAPER_GOAL,
    PAPER_PLANAR_ANSWER_DEG,
    PAPER_TABLE2,
    PAPER_TOLERANCES,
    PLANAR_TARGET,
    SUBSTITUTE_FRACTION,
)
from hydrolek_ik.reproduce.planar import singularity_case
from hydrolek_ik.reproduce.run import FULL, QUICK, Budget, ReproduceResult, reproduce

__all__ = [
    "FIG4_GAINS",
    "FULL",
    "PAPER_COUNTS",
    "PAPER_GOAL",
    "PAPER_PLANAR_ANSWER_DEG",
    "PAPER_TABLE2",
    "PAPER_TOLERANCES",
    "PLANAR_TARGET",
    "QUICK",
    "SUBSTITUTE_FRACTION",
    "Budget",
    "GoalSearch",
    "ReproduceData",
    "ReproduceResult",
    "SubstituteGoal",
    "plan_specs",
    "reproduce",
    "search_goal_readings",
    "singularity_case",
    "substitute_goal",
]
