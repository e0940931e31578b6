"""``hydrolek-ik solvers`` and ``hydrolek-ik solve``."""

from __future__ import annotations

import math

import click
import numpy as np

from hydrolek_ik.cli import options
from hydrolek_ik.cli.common import (
    EXIT_FAILED,
    CLIContext,
    OneLineErrors,
    echo_json,
    handle_errors,
    parse_floats,
    pass_context,
)
from hydrolek_ik.cli.goal_solve import check_goal_options, solve_goals_command
from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain
from hydrolek_ik.results import Result, Status
from hydrolek_ik.solvers.base import SolveOptions, Solver
from hydrolek_ik.solvers.options import PREFERENCES
from hydrolek_ik.solvers.precompile import precompile as run_precompile
from hydrolek_ik.solvers.registry import create_solver, discover
from hydrolek_ik.targets import BOUND_NAMES, LENGTH_UNITS, Target, length_scale, target_twist

#: ``solve``'s restart budget without ``--attempts`` [s], as TRAC-IK's default timeout: an
#: unreachable goal answers in milliseconds, a reachable one gets hundreds of starts.
DEFAULT_BUDGET_S = 0.005


@click.command("solvers", cls=OneLineErrors)
@options.as_json("a list")
@handle_errors
def solvers(as_json: bool) -> None:
    """List the registered solvers (built-in and plugins) and where each comes from."""
    infos = discover(refresh=True)
    if as_json:
        echo_json([info.to_dict() for info in infos.values()])
        return
    width = max((len(n) for n in infos), default=4)
    for name, info in infos.items():
        flag = "" if info.cls is not None else "  [BROKEN]"
        click.echo(
            f"{name:<{width}}  {info.description}  ({info.distribution}: {info.value}){flag}"
        )


@click.command("precompile", cls=OneLineErrors)
@click.option(
    "--processes",
    type=click.IntRange(min=1),
    default=None,
    help="Processes that compile at once [default: one per core].",
)
@handle_errors
def precompile(processes: int | None) -> None:
    """Compile every Numba kernel now (``pip install`` does it too), so that no command
    compiles at its first run. Useful where the install ran on another CPU or without its
    build step (``HYDROLEK_IK_PRECOMPILE=0``); kernels already cached load in seconds."""
    took = run_precompile(processes)
    click.echo(f"every kernel compiled or cached in {took:.0f} s")


@click.command("solve", cls=OneLineErrors)
@click.option(
    "--solver",
    "solver_name",
    default="lm",
    show_default=True,
    help="Solver name (see `hydrolek-ik solvers`).",
)
@click.option(
    "--target",
    nargs=3,
    type=float,
    default=None,
    metavar="X Y Z",
    help="Target position in the chain's base frame (in --units). Either --target or --goal.",
)
@click.option(
    "--rpy",
    nargs=3,
    type=float,
    default=None,
    metavar="R P Y",
    help="Target orientation: roll, pitch, yaw [rad] (URDF convention).",
)
@options.tool_axis()
@click.option(
    "--bounds",
    nargs=6,
    type=float,
    default=None,
    metavar="BX BY BZ BRX BRY BRZ",
    help="Bounded pose (with --rpy): bounds on the error twist in the target frame, "
    "lengths in --units, angles in rad, `inf` frees a component (e.g. BRZ inf: free spin); "
    "they replace --tol and --orientation-tol.",
)
@click.option(
    "--goal",
    "goals",
    multiple=True,
    type=(str, float, float, float),
    metavar="FRAME X Y Z",
    help="A tip frame and its target position in --base (in --units), repeatable: the "
    "goals are solved together, one chain per goal from --base [default there: the URDF's "
    "root link], jointly collision-free with --scene/--collision. Instead of --target.",
)
@click.option(
    "--goal-rpy",
    "goal_rpys",
    multiple=True,
    type=(str, float, float, float),
    metavar="FRAME R P Y",
    help="Orientation of the --goal of FRAME: roll, pitch, yaw [rad] (repeatable).",
)
@click.option(
    "--goal-axis",
    "goal_axes",
    multiple=True,
    type=(str, float, float, float),
    metavar="FRAME AX AY AZ",
    help="Tool axis of the --goal of FRAME: the direction (in --base, normalised) its z "
    "axis must point, the spin about it free (repeatable; not with --goal-rpy for FRAME).",
)
@click.option(
    "--units",
    type=click.Choice(sorted(LENGTH_UNITS)),
    default="m",
    show_default=True,
    help="Length unit of --target, --goal and --tol.",
)
@options.position_tolerance(in_units=True)
@options.orientation_tolerance()
@options.start_configuration()
@options.attempts(until_solved=True)
@options.restart_budget(DEFAULT_BUDGET_S)
@options.restart_seed(seed_alias=True)
@options.max_iterations()
@options.timeout(1.0, "an interactive solve answers within a second or reports a timeout")
@click.option("--preset", default=None, help="Solver preset name or tuned-parameter file.")
@click.option(
    "--prefer",
    type=click.Choice(PREFERENCES),
    default=None,
    help="What the joints the goal leaves free favour once it is reached: start (least "
    "motion from the start), center (joint-limit margin), clearance (needs --scene or "
    "--collision). Default: none.",
)
@options.as_json("one object")
@pass_context
@handle_errors
def solve(
    obj: CLIContext,
    solver_name: str,
    target: tuple[float, float, float] | None,
    rpy: tuple[float, float, float] | None,
    axis: tuple[float, float, float] | None,
    bounds: tuple[float, ...] | None,
    goals: tuple[tuple[str, float, float, float], ...],
    goal_rpys: tuple[tuple[str, float, float, float], ...],
    goal_axes: tuple[tuple[str, float, float, float], ...],
    units: str,
    tol: float | None,
    orientation_tol: float,
    q0: str | None,
    attempts: int | None,
    restart_budget: float,
    restart_seed: int,
    max_iterations: int | None,
    timeout: float,
    preset: str | None,
    prefer: str | None,
    as_json: bool,
) -> None:
    """Solve one target, or several tips together (--goal); exit 0 when solved, 1 when not.

    With --goal, --json gives `q` (every solved joint: goals in the order given, each
    chain's joints base to tip), `q_by_joint`, and per goal its status and errors.
    """
    # --tol follows --units; its reach check needs the chain (every goal's, with --goal).
    reach = math.inf if tol is None else _reach(obj, goals)
    opts = SolveOptions(
        position_tolerance=options.tolerance_m(tol, units, reach),
        orientation_tolerance=orientation_tol,
        max_iterations=max_iterations,
        timeout=timeout,
        attempts=1 if attempts is None and q0 is not None else attempts,
        seed=restart_seed,
        restart_budget=restart_budget,
        prefer=_checked_prefer(obj, prefer, goals),
    )
    params = click.get_current_context().params
    if goals:
        check_goal_options(obj, params)
        solve_goals_command(obj, params, opts)
        return
    if target is None:
        raise UsageError("give --target X Y Z (one chain) or --goal FRAME X Y Z (several tips)")
    if goal_rpys:
        raise UsageError("--goal-rpy orients a --goal; with --target use --rpy")
    if goal_axes:
        raise UsageError("--goal-axis is the tool axis of a --goal; with --target use --axis")
    chain = obj.chain()
    position = np.asarray(target, dtype=float) * length_scale(units)
    goal = _goal(position, rpy, axis, bounds, units)
    start = None if q0 is None else parse_floats(q0, "--q0", chain.n)
    solver = create_solver(solver_name, chain, preset=preset, collision=obj.collision_checker())
    result = solver.solve(goal, q0=start, options=opts)
    if as_json:
        echo_json(_json_report(chain, solver, goal, rpy, opts, result))
    else:
        _echo_report(chain, solver, goal, opts, result, prefer)
    if not result.success:
        raise SystemExit(EXIT_FAILED)


def _json_report(
    chain: Chain,
    solver: Solver,
    goal: Target,
    rpy: tuple[float, float, float] | None,
    opts: SolveOptions,
    result: Result,
) -> dict[str, object]:
    """``solve --target --json``: the result's keys and the goal's."""
    position = goal.position
    out = result.to_dict(chain.joint_names)
    out.update(
        {
            "preset": solver.preset,
            "base": chain.base_frame,
            "tip": chain.tip_frame,
            "target_m": position.tolist(),
            "target_rpy_rad": None if rpy is None else list(rpy),
            "goal_kind": goal.kind,
            "target_axis": None if goal.direction is None else goal.direction.tolist(),
            "bounds": None if goal.bounds is None else [float(b) for b in goal.bounds],
            "attempt_limit": opts.attempts,
            "restart_budget_s": opts.restart_window if opts.attempts is None else None,
        }
    )
    return out


def _echo_report(
    chain: Chain,
    solver: Solver,
    goal: Target,
    opts: SolveOptions,
    result: Result,
    prefer: str | None,
) -> None:
    """``solve --target``'s text report: the outcome, hints, and the joints."""
    solver_name = solver.name
    position = goal.position
    status = "solved" if result.success else f"NOT solved ({result.status.value})"
    click.echo(
        f"{solver_name}: {status} in {result.iterations} iterations, "
        f"{result.attempts} attempt(s), {result.time_s * 1e3:.3f} ms; "
        f"position error {result.position_error * 1e3:.4f} mm"
        + (
            ""
            if result.orientation_error is None
            else f", orientation error {result.orientation_error:.2e} rad"
        )
    )
    if goal.kind == "bounded":
        click.echo(f"  {_twist_line(chain, goal, result.q)}")
    if result.closest_pair is not None:
        pair = " - ".join(result.closest_pair) or "(no pair checked)"
        margin = solver.collision.model.margin if solver.collision is not None else 0.0
        click.echo(
            f"  clearance {result.min_clearance_m:.4f} m ({pair}); required: obstacles "
            f"at least {margin:g} m away (the scene's margin), the robot's links apart"
        )
    if not result.success and opts.attempts is None and result.status is not Status.TIMEOUT:
        click.echo(
            f"  gave up after {result.attempts} start(s): the restart budget of "
            f"{opts.restart_window * 1e3:g} ms ran out (--restart-budget, --attempts)"
        )
    if not result.success:
        hint = reach_hint(chain, position)
        if hint:
            click.echo(f"  {hint}")
    _echo_prefer(prefer, result)
    for name, value in zip(chain.joint_names, result.q, strict=True):
        click.echo(f"  {name} = {value:+.6f} rad ({np.degrees(value):+.3f} deg)")


def _checked_prefer(obj: CLIContext, prefer: str | None, goals: tuple[object, ...]) -> str | None:
    """``--prefer``: it applies to one chain's goal; ``clearance`` needs a collision checker."""
    if prefer is not None and goals:
        raise UsageError("--prefer applies to a --target goal, not to --goal (several tips)")
    if prefer == "clearance" and not obj.checks_collisions:
        raise UsageError(
            "--prefer clearance needs a collision checker: add --scene FILE or --collision"
        )
    return prefer


def _echo_prefer(prefer: str | None, result: Result) -> None:
    """The preference's measures of ``result`` (``--prefer``; nothing without one)."""
    if prefer is not None and result.displacement_rad is not None:
        click.echo(
            f"  prefer {prefer}: displacement {result.displacement_rad:.4f} rad from the "
            f"start, limit margin {result.limit_margin_rad:.4f} rad"
        )


def _goal(
    position: np.ndarray,
    rpy: tuple[float, float, float] | None,
    axis: tuple[float, float, float] | None,
    bounds: tuple[float, ...] | None,
    units: str,
) -> Target:
    """The goal of ``--target`` with ``--rpy``, ``--axis`` or ``--rpy`` and ``--bounds``."""
    if axis is not None:
        if rpy is not None:
            raise UsageError("--axis frees the spin of a position goal; it does not go with --rpy")
        if bounds is not None:
            raise UsageError("--bounds bound a pose (--rpy); a tool axis (--axis) takes none")
        return Target.axis(position, axis)
    if bounds is not None:
        if rpy is None:
            raise UsageError("--bounds need the goal orientation --rpy R P Y")
        scaled = np.array(bounds, dtype=float)
        scaled[:3] *= length_scale(units)  # lengths in --units, angles in rad
        return Target.bounded(position, Target.from_rpy(position, rpy).rotation, scaled)  # type: ignore[arg-type]
    return Target(position) if rpy is None else Target.from_rpy(position, rpy)


def _twist_line(chain: Chain, goal: Target, q: np.ndarray) -> str:
    """The error twist of a bounded goal at ``q`` beside its bounds (mm and rad)."""
    tip = chain.fk(q)
    twist = target_twist(goal.position, goal.rotation, tip[:3, 3], tip[:3, :3])  # type: ignore[arg-type]
    parts = []
    for k, (value, bound) in enumerate(zip(twist, goal.bounds, strict=True)):  # type: ignore[arg-type]
        scale, unit = (1e3, "mm") if k < 3 else (1.0, "rad")
        limit = "free" if math.isinf(bound) else f"<= {bound * scale:.4g}"
        parts.append(f"{BOUND_NAMES[k][1:]} {value * scale:+.4g} {unit} ({limit})")
    return "error twist in the target frame: " + ", ".join(parts)


def _reach(obj: CLIContext, goals: tuple[tuple[str, float, float, float], ...]) -> float:
    """The reach [m] that ``--tol`` must stay below: the chain's, or with ``--goal`` the
    shortest of the goal chains' (from the goals' base frame)."""
    if not goals:
        return obj.chain().reach
    robot, base = obj.robot(), obj.goal_base()
    return min(robot.chain(base, frame).reach for frame, *_ in goals)


def reach_hint(chain: Chain, position: np.ndarray) -> str:
    """A note when ``position`` [m, base frame] is farther from the chain's base than its
    reach (then no solver can reach it), else ``""``."""
    distance = float(np.linalg.norm(position))
    if distance <= chain.reach * 1.1:  # the reach is sampled (from below): an allowance
        return ""
    return (
        f"the target is {distance:.3f} m from {chain.base_frame}, beyond the chain's reach "
        f"of about {chain.reach:.3f} m: out of reach"
    )
