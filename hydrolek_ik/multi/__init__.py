"""Several tips of one robot solved together, jointly collision-free (both HydroLek arms).

Quick start::

    import hydrolek_ik as hik
    from hydrolek_ik.collision import CollisionModel, bundled_srdf
    from hydrolek_ik.multi import MultiGoalSolver

    robot = hik.RobotModel.load()
    model = CollisionModel(robot, None, bundled_srdf())        # arm-arm and chassis pairs
    both = MultiGoalSolver(robot, ["left_tool0", "right_tool0"], collision=model)
    result = both.solve([hik.Target.from_xyz(1.3, 0.5, 0.6), hik.Target.from_xyz(1.3, -0.3, 0.6)])
    print(result.success, result.status, result.q_by_joint)    # targets in base_link [m]

Modules, one job each:

* :mod:`~hydrolek_ik.multi.goals`: :class:`Goal` (tip frame, target), the chains of the
  goals (no shared joint), splitting a joint vector per chain;
* :mod:`~hydrolek_ik.multi.solver`: :class:`MultiGoalSolver` (the strategy, the budget)
  and :func:`solve_goals`;
* :mod:`~hydrolek_ik.multi.result`: :class:`MultiGoalResult`;
* :mod:`~hydrolek_ik.multi.goal_sets`: many goal sets (:class:`GoalSet`): the
  ``<frame>.x,<frame>.y,<frame>.z[,<frame>.qx..qw]`` CSV files, and sampling them from
  collision-free configurations.
"""

from hydrolek_ik.exceptions import ChainsShareJoints
from hydrolek_ik.multi.goal_sets import (
    GoalSet,
    goal_sets_csv_text,
    is_goal_header,
    parse_goal_sets_csv,
    read_goal_sets,
    sample_goal_sets,
    write_goal_sets,
)
from hydrolek_ik.multi.goals import Goal, as_goals, goal_chains, split_configuration
from hydrolek_ik.multi.result import MultiGoalResult
from hydrolek_ik.multi.solver import DEFAULT_ROUNDS, MultiGoalSolver, solve_goals

__all__ = [
    "DEFAULT_ROUNDS",
    "ChainsShareJoints",
    "Goal",
    "GoalSet",
    "MultiGoalResult",
    "MultiGoalSolver",
    "as_goals",
    "goal_chains",
    "goal_sets_csv_text",
    "is_goal_header",
    "parse_goal_sets_csv",
    "read_goal_sets",
    "sample_goal_sets",
    "solve_goals",
    "split_configuration",
    "write_goal_sets",
]
