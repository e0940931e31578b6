"""The paper's solvers as real-time controllers: a fixed number of iterations per tick.

A real-time controller does not solve each target to convergence: at every control tick
it runs a fixed budget of its iteration on the target of that moment and outputs the
joint references it has. Here each waypoint of the path is one tick:

* ``ik-pid``: one iteration = one pass over the joints (from the last joint to the
  first), each joint move the PID step of eq. (13) and the three-way trial of Algorithm
  I; the PID sum ``Sigma`` and the previous error ``|e(k-1)|`` carry over from tick to
  tick (the first error against a new target meets the last one against the old: the
  derivative term sees the target move, as it would on the robot);
* ``state-space``: one iteration = one step of ``x+ = A x + B e``, ``dtheta = C x`` in the
  solver's configured order, the state ``x`` carried from tick to tick.

Every move is saturated at the tick's joint box (the previous tick's output plus or minus
each joint's velocity limit times the tick, within the joint limits), as the hydraulic
joints' rate limit would; so the trajectory never jumps, and what the controller cannot
follow remains as tracking error. Waypoint 0 is solved to convergence first (the
controller starts on the path with zero state). Both run the Python reference step (the
solvers' compiled attempts solve to convergence and keep no state between calls).

Statuses: ``tracked`` within tolerance; otherwise ``lagging`` or ``not_reached`` by an
unbounded solve from the tick's output, re-run at most every :data:`CLASSIFY_EVERY_S` of
path time within a stretch of untracked ticks (a solve per 1 ms tick would cost far more
than the controller); ``in_collision`` when the tick's output would collide (it is then
held).
"""

from __future__ import annotations

import time
from typing import Any, Protocol

import numpy as np

from hydrolek_ik.exceptions import InvalidOption
from hydrolek_ik.model import FloatArray
from hydrolek_ik.solvers.options import SolveOptions
from hydrolek_ik.tracking.bounded import (
    Waypoints,
    classify_unreached,
    position_errors,
    solve_first,
    step_bounds,
    within,
)
from hydrolek_ik.tracking.paper_steps import PAPER_SOLVERS, IKPIDStep, StateSpaceStep
from hydrolek_ik.tracking.target_path import TargetPath
from hydrolek_ik.tracking.trajectory import WaypointStatus

#: Solvers with a per-tick mode.
TICK_SOLVERS = PAPER_SOLVERS
#: Within a stretch of untracked ticks, the lagging/not_reached classification is re-run
#: after this much path time [s] and reused in between.
CLASSIFY_EVERY_S = 0.05

#: The last classification of an untracked stretch: ``(path time [s], status)``, or None.
LastClass = tuple[float, WaypointStatus] | None


class TickController(Protocol):
    """One solver's iteration as a controller with state (see the module docstring)."""

    def tick(
        self,
        q: FloatArray,
        position: FloatArray,
        rotation: FloatArray | None,
        lower: FloatArray,
        upper: FloatArray,
        iterations: int,
    ) -> None:
        """Run ``iterations`` iterations on the target, updating ``q`` within the box."""


class IKPIDTick:
    """``ik-pid`` per tick: ``iterations`` passes over the joints, the PID state kept."""

    def __init__(self, solver: Any) -> None:
        self.step = IKPIDStep(solver)

    def tick(
        self,
        q: FloatArray,
        position: FloatArray,
        rotation: FloatArray | None,
        lower: FloatArray,
        upper: FloatArray,
        iterations: int,
    ) -> None:
        for _ in range(iterations):
            self.step.run_pass(q, position, rotation, lower, upper)


class StateSpaceTick:
    """``state-space`` per tick: ``iterations`` steps of the linear controller, ``x`` kept."""

    def __init__(self, solver: Any, dim: int) -> None:
        self.step = StateSpaceStep(solver, dim)

    def tick(
        self,
        q: FloatArray,
        position: FloatArray,
        rotation: FloatArray | None,
        lower: FloatArray,
        upper: FloatArray,
        iterations: int,
    ) -> None:
        for _ in range(iterations):
            self.step.step(q, self.step.error(q, position, rotation), lower, upper)


def tick_controller(solver: Any, pose: bool) -> TickController:
    """The per-tick controller of ``solver`` (``ik-pid`` or ``state-space``).

    Raises:
        InvalidOption: Any other solver (its iteration has no state to carry).
    """
    if solver.name == "ik-pid":
        return IKPIDTick(solver)
    if solver.name == "state-space":
        return StateSpaceTick(solver, 6 if pose else 3)
    raise InvalidOption(
        f"iterations per tick: solver {solver.name!r} has no per-tick mode; use one of "
        f"{', '.join(TICK_SOLVERS)} (other solvers track by solving each waypoint)"
    )


def track_ticks(
    solver: Any,
    path: TargetPath,
    start: FloatArray,
    opts: SolveOptions,
    velocity: FloatArray,
    iterations_per_tick: int,
) -> Waypoints:
    """Per-tick tracking of ``path`` (see the module docstring); one tick per waypoint."""
    chain = solver.chain
    controller = tick_controller(solver, path.has_orientation)
    out = Waypoints.empty(len(path), chain.n)
    solve_first(solver, path, start, opts, out)
    bounds = step_bounds(path, velocity)
    positions, rotations = path.targets.positions, path.targets.rotations
    q = out.q[0].copy()
    last_class: LastClass = None
    for k in range(1, len(path)):
        previous = q.copy()
        lower = np.maximum(chain.lower, previous - bounds[k])
        upper = np.minimum(chain.upper, previous + bounds[k])
        rotation = None if rotations is None else rotations[k]
        t0 = time.perf_counter()
        controller.tick(q, positions[k], rotation, lower, upper, iterations_per_tick)
        out.solve_time_s[k] = time.perf_counter() - t0
        out.iterations[k] = iterations_per_tick
        if solver.collision is not None and solver.collision.check(q).in_collision:
            q[:] = previous
            out.record(
                k, q, WaypointStatus.IN_COLLISION, position_errors(chain, positions[k], rotation, q)
            )
            continue
        errors = position_errors(chain, positions[k], rotation, q)
        if within(errors, rotation is not None, opts):
            status, last_class = WaypointStatus.TRACKED, None
        else:
            status, last_class = untracked_status(solver, path, k, q, opts, last_class)
        out.record(k, q, status, errors)
    return out


def untracked_status(
    solver: Any, path: TargetPath, k: int, q: FloatArray, opts: SolveOptions, last: LastClass
) -> tuple[WaypointStatus, LastClass]:
    """The status of untracked waypoint ``k`` at ``q`` (``lagging``, ``in_collision`` or
    ``not_reached``: :func:`~hydrolek_ik.tracking.bounded.classify_unreached`), reusing
    ``last`` within :data:`CLASSIFY_EVERY_S` of path time; with the classification to
    carry to the next waypoint."""
    if last is not None and path.times[k] - last[0] < CLASSIFY_EVERY_S:
        return last[1], last
    status = classify_unreached(solver, path.targets[k], q, opts)
    return status, (float(path.times[k]), status)


__all__ = [
    "CLASSIFY_EVERY_S",
    "TICK_SOLVERS",
    "IKPIDTick",
    "LastClass",
    "StateSpaceTick",
    "TickController",
    "tick_controller",
    "track_ticks",
    "untracked_status",
]
