"""``track``: a path through a solver into a trajectory, with its feasible timing.

The entry point behind :meth:`hydrolek_ik.solvers.base.Solver.track`. It validates the
inputs, runs bounded tracking (:mod:`~hydrolek_ik.tracking.bounded`) or the per-tick
controller mode (:mod:`~hydrolek_ik.tracking.ticks`), and computes the fastest feasible
timing of the path's joint path (:mod:`~hydrolek_ik.tracking.timing`).

The joint path retimed is not the tracked trajectory itself: tracked at speed, the joints
switch between free and speed-saturated motion, and those kinks (not the path) would set
the acceleration-limited timing; a lagging trajectory does not even reach every waypoint.
It is the bounded re-tracking of the same targets with the times stretched by 4, 8, ...
64 (the first in which nothing lags) and without anticipation: a continuous in-limit
joint path through every reachable waypoint, far from the speed bound, whose fastest
timing within velocity and acceleration limits toppra gives (waypoints out of reach are left
out: the spline joins the reached ones on either side). The requested duration is
reported beside it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from hydrolek_ik.exceptions import InvalidOption, JointLimitsError, PathError
from hydrolek_ik.plant import command_lag, resolve_plant
from hydrolek_ik.solvers.options import SolveOptions
from hydrolek_ik.tracking.anticipation import DEFAULT_ANTICIPATION_S, check_anticipation
from hydrolek_ik.tracking.axis_trajectory import AxisTrajectory
from hydrolek_ik.tracking.bounded import Waypoints, track_bounded
from hydrolek_ik.tracking.closed_loop import track_with_plant
from hydrolek_ik.tracking.limits import JointSpeedLimits, default_limits
from hydrolek_ik.tracking.start_search import search_start
from hydrolek_ik.tracking.target_path import TargetPath, path_kind
from hydrolek_ik.tracking.ticks import track_ticks
from hydrolek_ik.tracking.timing import SplineFit, Timing, fastest_timing
from hydrolek_ik.tracking.trajectory import Trajectory, WaypointStatus

#: Time stretches tried for the joint path that is retimed (see the module docstring).
STRETCHES = (4, 8, 16, 32, 64)


def track(
    solver: Any,
    path: TargetPath,
    q0: npt.ArrayLike | None = None,
    options: SolveOptions | None = None,
    *,
    limits: JointSpeedLimits | None = None,
    iterations_per_tick: int | None = None,
    retime: bool = True,
    anticipation_s: float = DEFAULT_ANTICIPATION_S,
    start_search: bool = False,
    plant: Any = "ideal",
    plant_seed: int = 0,
) -> Trajectory:
    """Track ``path`` with ``solver`` within the joints' speed limits.

    Args:
        solver: A :class:`~hydrolek_ik.solvers.base.Solver`.
        path: The timed targets.
        q0: Start of waypoint 0's unbounded solve ``(n,)``; None = mid-range.
        options: Tolerances, iteration limit, budget and restarts of each solve.
        limits: Speed limits of the chain's joints; None = :func:`default_limits`.
        iterations_per_tick: None = bounded tracking; an integer >= 1 = the per-tick
            controller mode (``ik-pid``, ``state-space``).
        retime: Compute :attr:`Trajectory.timing` (toppra; the bounded mode may re-track
            the path at slower speeds for it).
        anticipation_s: Bounded mode: horizon [s] of the anticipated warm start
            (:mod:`~hydrolek_ik.tracking.anticipation`); 0 = warm start from the previous
            answer alone.
        start_search: Bounded mode: when waypoints lag, search for another posture of
            waypoint 0 from which more of the path is tracked
            (:mod:`~hydrolek_ik.tracking.start_search`; the trajectory then starts at
            that configuration, and ``metadata["start_search"]`` says what it did).
        plant: ``"ideal"`` (measured = commanded), ``"hydraulic"`` (``urdf/hydraulics.yaml``)
            or :class:`~hydrolek_ik.plant.PlantParameters`: each step then starts from the
            measured joints (:mod:`~hydrolek_ik.tracking.closed_loop`).
        plant_seed: Seed of the hydraulic plant's sensor noise.

    Raises:
        PathError: ``path`` is not a :class:`TargetPath`, or holds bounded-pose goals.
        InvalidOption: Bad options, ``q0``, ``iterations_per_tick``, a solver without a
            per-tick mode, pose targets for a position-only solver, or a tool-axis path
            for a solver without axis goals.
        JointLimitsError: ``limits`` for other joints than the chain's.
    """
    if not isinstance(path, TargetPath):
        raise PathError(
            f"path must be a hydrolek_ik.tracking.TargetPath; got {type(path).__name__}"
        )
    opts = options if options is not None else SolveOptions()
    if not isinstance(opts, SolveOptions):
        raise InvalidOption(f"options must be SolveOptions; got {type(opts).__name__}")
    solver.require_target_kind(path.has_orientation)
    solver.require_goal_kind(path_kind(path))  # tool-axis paths: the solvers that take them
    chain = solver.chain
    limits = _checked_limits(limits, chain)
    start = (
        chain.mid_configuration.copy()
        if q0 is None
        else chain.clip(chain.check_configuration(q0, "q0"))
    )
    anticipation_s = check_anticipation(anticipation_s)
    if not isinstance(start_search, bool):
        raise InvalidOption(f"start_search must be True or False; got {start_search!r}")
    report, commanded, params = None, None, resolve_plant(plant, chain.joint_names)
    if params is not None:
        if start_search:
            raise InvalidOption("start_search applies to the ideal plant, not a hydraulic one")
        ticks = None if iterations_per_tick is None else _checked_ticks(iterations_per_tick)
        waypoints, commanded = track_with_plant(
            solver, path, start, opts, limits.velocity, params, ticks, plant_seed
        )
        mode, iterations_per_tick = ("bounded" if ticks is None else "per-tick"), ticks
    elif iterations_per_tick is None:
        waypoints = track_bounded(solver, path, start, opts, limits.velocity, anticipation_s)
        mode = "bounded"
        if start_search:
            waypoints, report = search_start(
                solver, path, start, waypoints, opts, limits.velocity, anticipation_s
            )
            start = waypoints.q[0].copy()
    else:
        if start_search:
            raise InvalidOption("start_search applies to bounded tracking, not the per-tick mode")
        ticks = _checked_ticks(iterations_per_tick)
        waypoints = track_ticks(solver, path, start, opts, limits.velocity, ticks)
        mode, iterations_per_tick = "per-tick", ticks
    trajectory = _trajectory(solver, path, waypoints, limits, opts, mode, iterations_per_tick)
    if mode == "bounded":
        trajectory.metadata["anticipation_s"] = anticipation_s if params is None else 0.0
    if params is not None and commanded is not None:
        _record_plant(trajectory, params, commanded, plant_seed)
    if report is not None:
        trajectory.metadata["start_search"] = report.to_dict()
    if retime:
        trajectory.timing = feasible_timing(solver, path, trajectory, start, opts)
    return trajectory


def _record_plant(trajectory: Trajectory, params: Any, commanded: Any, seed: int) -> None:
    """The commands and the plant (parameters, seed, commanded-vs-measured lag)."""
    lag = command_lag(trajectory.times, commanded, trajectory.q)
    trajectory.commanded_q = commanded
    trajectory.plant = {"kind": "hydraulic", "seed": seed, "lag": lag, **params.to_dict()}


def _checked_ticks(value: Any) -> int:
    """``iterations_per_tick`` as an int >= 1, else InvalidOption."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidOption(f"iterations_per_tick must be an integer >= 1; got {value!r}")
    return int(value)


def feasible_timing(
    solver: Any, path: TargetPath, trajectory: Trajectory, start: Any, opts: SolveOptions
) -> Timing | None:
    """The fastest timing of ``path``'s joint path as ``solver`` solves it (see the module
    docstring): a bounded re-tracking with the times stretched until nothing lags. None
    when no waypoint is reached at any stretch (there is no joint path to time; the
    trajectory already says which waypoints were not reached)."""
    limits = trajectory.limits
    q, joint_path, note, missed = _geometric_joint_path(solver, path, start, opts, limits)
    if len(q) == 0:
        return None
    if missed:
        note = "; ".join(
            x
            for x in (
                note,
                f"{missed} waypoint(s) not reached are left out of the timed joint path",
            )
            if x
        )
    fit = SplineFit(
        solver.chain,
        trajectory.position_tolerance,
        trajectory.orientation_tolerance if path.has_orientation else None,
    )
    timing = fastest_timing(q, limits, path.duration, joint_path, fit)
    if note:
        timing = dataclasses.replace(timing, note="; ".join(x for x in (timing.note, note) if x))
    return timing


def _geometric_joint_path(
    solver: Any, path: TargetPath, start: Any, opts: SolveOptions, limits: JointSpeedLimits
) -> tuple[Any, str, str, int]:
    """``(q, description, note, not reached)`` of the first re-tracking with stretched
    times (and no anticipation) in which nothing lags."""
    t0 = path.times[0]
    q, lagging, missed = None, 0, 0
    for factor in STRETCHES:
        slow = TargetPath(t0 + (path.times - t0) * factor, path.targets, path.metadata)
        waypoints = track_bounded(solver, slow, start, opts, limits.velocity, 0.0)
        reached = np.array([s is not WaypointStatus.NOT_REACHED for s in waypoints.status])
        q = waypoints.q[reached]  # a stretch out of reach has no joint path to time
        lagging = sum(1 for s in waypoints.status if s is WaypointStatus.LAGGING)
        missed = int(np.count_nonzero(~reached))
        if lagging == 0:
            return q, f"re-tracked at 1/{factor} of the requested speed", "", missed
    return (
        q,
        f"re-tracked at 1/{STRETCHES[-1]} of the requested speed",
        f"{lagging} waypoint(s) still lagging at 1/{STRETCHES[-1]} of the speed",
        missed,
    )


def _checked_limits(limits: JointSpeedLimits | None, chain: Any) -> JointSpeedLimits:
    if limits is None:
        return default_limits(chain)
    if not isinstance(limits, JointSpeedLimits):
        raise JointLimitsError(
            f"limits must be hydrolek_ik.tracking.JointSpeedLimits; got {type(limits).__name__}"
        )
    if list(limits.joint_names) != list(chain.joint_names):
        raise JointLimitsError(
            f"the limits are for joints {list(limits.joint_names)}, not this chain's "
            f"{list(chain.joint_names)}"
        )
    return limits


def _trajectory(
    solver: Any,
    path: TargetPath,
    w: Waypoints,
    limits: JointSpeedLimits,
    opts: SolveOptions,
    mode: str,
    iterations_per_tick: int | None,
) -> Trajectory:
    chain = solver.chain
    trajectory = Trajectory(
        times=np.array(path.times),
        q=w.q,
        status=w.status,
        position_error=w.position_error,
        orientation_error=w.orientation_error if path.has_orientation else None,
        solve_time_s=w.solve_time_s,
        iterations=w.iterations,
        joint_names=tuple(chain.joint_names),
        lower=np.array(chain.lower),
        upper=np.array(chain.upper),
        limits=limits,
        solver=solver.name,
        mode=mode,
        position_tolerance=float(opts.position_tolerance),
        orientation_tolerance=float(opts.orientation_tolerance),
        iterations_per_tick=iterations_per_tick,
        metadata=dict(path.metadata),
        target_positions=np.array(path.targets.positions, dtype=float),
        tip_positions=chain.fk_batch(w.q)[:, :3, 3].copy(),
    )
    if path.kind == "axis":  # the axis angle: a column of its own, not an orientation error
        return AxisTrajectory.of(trajectory, w.orientation_error)
    return trajectory


__all__ = ["STRETCHES", "feasible_timing", "track"]
