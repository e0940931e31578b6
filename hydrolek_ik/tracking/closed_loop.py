"""Tracking with a joint plant in the loop: each step starts from the measured joints.

With ``track(..., plant="hydraulic")`` the commanded joints go through a
:class:`~hydrolek_ik.plant.HydraulicPlant` (delay, deadband, lag, saturation, noise), and
what the next waypoint starts from is what the plant measured. Waypoint 0 is solved as in
bounded tracking; the arm is at rest there (plant started at it, measured = commanded).
Then per waypoint ``k`` (``dt_k = t_k - t_{k-1}``):

* the command box is ``[max(lower, c_{k-1} - v dt_k), min(upper, c_{k-1} + v dt_k)]``
  around the previous *command* ``c_{k-1}``: the command stream keeps the joints' speed
  limits, as in bounded tracking, however far the arm trails it;
* bounded mode: the solver solves target ``k`` within that box from the measured joints
  ``m_{k-1}`` clipped into it (no anticipation); per-tick mode: the controller runs its
  iterations from ``m_{k-1}`` (its error is the measured arm's), and its output is
  clipped to the box (a rate limiter on the reference);
* a command that would collide is replaced by the previous one (held);
* the plant steps: ``m_k = plant(c_k, dt_k)``; the waypoint's errors and status are the
  measured arm's (``lagging`` / ``not_reached`` by an unbounded solve from ``m_k``, re-run
  at most every :data:`~hydrolek_ik.tracking.ticks.CLASSIFY_EVERY_S` of path time in a
  stretch of untracked waypoints).

The trajectory's ``q`` is the measured path, ``commanded_q`` the commands.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.plant import HydraulicPlant, PlantParameters
from hydrolek_ik.solvers.options import SolveOptions
from hydrolek_ik.tracking.bounded import (
    Waypoints,
    aimed,
    position_errors,
    solve_first,
    step_bounds,
    within,
)
from hydrolek_ik.tracking.target_path import TargetPath
from hydrolek_ik.tracking.ticks import LastClass, tick_controller, untracked_status
from hydrolek_ik.tracking.trajectory import WaypointStatus


def track_with_plant(
    solver: Any,
    path: TargetPath,
    start: FloatArray,
    opts: SolveOptions,
    velocity: FloatArray,
    params: PlantParameters,
    iterations_per_tick: int | None = None,
    seed: int = 0,
) -> tuple[Waypoints, FloatArray]:
    """Track ``path`` through the plant (module docstring): ``(measured waypoints,
    commanded q (N, n))``."""
    chain = solver.chain
    out = Waypoints.empty(len(path), chain.n)
    solve_first(solver, path, start, opts, out)
    commanded = np.zeros_like(out.q)
    commanded[0] = out.q[0]
    plant = HydraulicPlant(params, out.q[0], seed=seed, lower=chain.lower, upper=chain.upper)
    controller = (
        None if iterations_per_tick is None else tick_controller(solver, path.has_orientation)
    )
    passes = 0 if iterations_per_tick is None else iterations_per_tick
    bounds = step_bounds(path, velocity)
    aim = aimed(opts)
    positions, rotations = path.targets.positions, path.targets.rotations
    directions = path.targets.directions  # tool-axis paths
    measured = out.q[0].copy()
    last_class: LastClass = None
    for k in range(1, len(path)):
        previous = commanded[k - 1]
        lower = np.maximum(chain.lower, previous - bounds[k])
        upper = np.minimum(chain.upper, previous + bounds[k])
        rotation = None if rotations is None else rotations[k]
        direction = None if directions is None else directions[k]
        t0 = time.perf_counter()
        if controller is None:
            result = solver.solve_checked(
                path.targets[k], np.clip(measured, lower, upper), aim, None, None, lower, upper
            )
            command, out.iterations[k] = np.clip(result.q, lower, upper), result.iterations
        else:
            command = measured.copy()
            controller.tick(command, positions[k], rotation, chain.lower, chain.upper, passes)
            np.clip(command, lower, upper, out=command)
            out.iterations[k] = passes
        collided = solver.collision is not None and solver.collision.check(command).in_collision
        if collided:
            command = previous.copy()
        out.solve_time_s[k] = time.perf_counter() - t0
        commanded[k] = command
        measured = plant.step(command, float(path.times[k] - path.times[k - 1]))
        errors = position_errors(chain, positions[k], rotation, measured, direction)
        if within(errors, rotation is not None or direction is not None, opts):
            status, last_class = WaypointStatus.TRACKED, None
        elif collided:
            status = WaypointStatus.IN_COLLISION
        else:
            status, last_class = untracked_status(solver, path, k, measured, opts, last_class)
        out.record(k, measured, status, errors)
    return out, commanded


__all__ = ["track_with_plant"]
