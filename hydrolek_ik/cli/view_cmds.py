"""``hydrolek-ik view``: the live 3-D viewer in the browser (needs the ``view`` extra).

``--reach MAP`` draws a reachability map's voxels; ``--placement DIR`` parks the robot at a
``place`` folder's best placement, with the global ``--scene`` a placement scene (``frame:
world``) whose obstacles are drawn in that world and checked against the parked robot.
``--observe ws://HOST:PORT/ --token-file FILE`` follows a running ``hydrolek-ik serve`` as
an observer: the robot moves with the service's states (the gizmos hidden).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click
from click.core import ParameterSource

from hydrolek_ik.cli import options
from hydrolek_ik.cli.common import CLIContext, OneLineErrors, echo_json, handle_errors, pass_context
from hydrolek_ik.cli.live import live_options
from hydrolek_ik.exceptions import UsageError
from hydrolek_ik.model import Chain, FloatArray


def _task_option() -> Callable[[Any], Any]:
    """``--task``: `place`'s own option object's type and help (one declaration), optional
    here (the goals of ``--placement``)."""
    from hydrolek_ik.cli.workspace.place_cmd import place

    task = next(p for p in place.params if p.name == "task")
    return click.option(*task.opts, "task", type=task.type, default=task.default, help=task.help)


def _chains(ctx: click.Context, obj: CLIContext) -> list[Chain] | None:
    """The global chain when --base or --tip was given; None = the viewer's default arms."""
    root = ctx.find_root()
    explicit = any(
        root.get_parameter_source(p) not in (None, ParameterSource.DEFAULT) for p in ("base", "tip")
    )
    return [obj.chain()] if explicit else None


def _colliding_bodies(model: Any) -> Callable[[FloatArray], set[str]]:
    """``q_full -> names`` of the bodies in collision (obstacle pairs below the margin,
    enabled robot pairs in contact), from the exhaustive distances of ``model``."""
    names, is_obstacle, margin = model.pair_names, model.pair_is_obstacle, model.margin

    def colliding(q_full: FloatArray) -> set[str]:
        out: set[str] = set()
        distances = model.all_distances(q_full)
        for (a, b), obstacle, d in zip(names, is_obstacle, distances, strict=True):
            if d < margin if obstacle else d <= 0.0:
                out.update((a, b))
        return out

    return colliding


def _scene_and_model(obj: CLIContext, placement: str | None) -> tuple[Any, str | None, Any]:
    """``(obstacles, their frame, collision model or None)`` of the global --scene and
    --collision: with --placement the scene is a world scene, checked against the robot
    parked at the placement (the obstacles moved into its root frame)."""
    if placement is None or obj.scene is None:
        model = obj.collision_model()
        scene = model.scene if model is not None else None
        if scene is None:
            return (), None, model
        return scene.obstacles, scene.frame, model
    from hydrolek_ik.collision import CollisionModel, load_scene
    from hydrolek_ik.reach.task import scene_from, world_scene
    from hydrolek_ik.viewer.placement import read_placement

    scene = world_scene(load_scene(obj.scene))
    robot = obj.robot()
    parked = scene_from(scene, read_placement(placement).world_T_root, robot.root_link)
    return scene.obstacles, "world", CollisionModel(robot, parked, obj.srdf_used())


def _observe_token(observe: str | None, token_file: str | None) -> str | None:
    """The service's token for --observe (read from --token-file), None without it."""
    from hydrolek_ik.service.security import read_token
    from hydrolek_ik.viewer.observer import check_url

    if observe is None:
        if token_file is not None:
            raise UsageError("--token-file goes with --observe URL (the service to follow)")
        return None
    check_url(observe)
    if token_file is None:
        raise UsageError("--observe needs --token-file FILE (the token file serve printed)")
    return read_token(token_file)


@click.command("view", cls=OneLineErrors)
@click.option(
    "--solver",
    "solver_name",
    default="lm",
    show_default=True,
    help="Solver of the live IK (see `hydrolek-ik solvers`); the page can switch it.",
)
@click.option("--preset", default=None, help="Solver preset name or tuned-parameter file.")
@click.option(
    "--port",
    type=click.IntRange(0, 65535),
    default=8080,
    show_default=True,
    help="Port to serve on (0 = any free port); a taken port moves to the next free one, "
    "the printed URL has the port actually bound.",
)
@click.option(
    "--host",
    default="127.0.0.1",
    show_default=True,
    help="Interface to serve on: localhost only by default (0.0.0.0 = every interface).",
)
@click.option(
    "--play",
    type=click.Path(exists=True),
    default=None,
    metavar="DIR",
    help="Play back a sweep folder (solutions.csv) or a track folder (trajectory.csv).",
)
@click.option(
    "--reach",
    type=click.Path(exists=True),
    default=None,
    metavar="MAP",
    help="Draw a reachability map (DIR/reach.h5 of `reach`) as voxels coloured by "
    "reachability, in the map's chain base frame.",
)
@click.option(
    "--placement",
    type=click.Path(exists=True, file_okay=False),
    default=None,
    metavar="DIR",
    help="Park the robot at the best placement of a `place` folder (the global --scene: "
    "its placement scene) and step through each goal's configuration.",
)
@_task_option()
@click.option(
    "--observe",
    default=None,
    metavar="URL",
    help="Follow a running `hydrolek-ik serve` at ws://HOST:PORT/ as an observer (it never "
    "sends goals): the robot moves with the service's states, the gizmos are hidden, a "
    "panel line states the connection, tick, rate and each tip's status. Needs --token-file.",
)
@live_options.token_file()
@options.as_json("the URL and port, once serving,")
@click.pass_context
@pass_context
@handle_errors
def view(
    obj: CLIContext,
    ctx: click.Context,
    solver_name: str,
    preset: str | None,
    port: int,
    host: str,
    play: str | None,
    reach: str | None,
    placement: str | None,
    task: str | None,
    observe: str | None,
    token_file: str | None,
    as_json: bool,
) -> None:
    """Show the robot in the browser and solve IK live while you drag a target gizmo.

    One gizmo per tip: both HydroLek arms on the bundled robot, else the global
    --base/--tip chain (which also wins when given). With the global --scene the
    obstacles are drawn, and with --scene or --collision the links in collision are
    highlighted. --reach draws a map's voxels; --placement parks the robot at a `place`
    folder's best placement in its --scene (frame: world), with --task marking the goals.
    --observe follows a running `serve` (the service drives the arms). Runs until Ctrl-C.
    """
    from hydrolek_ik.viewer import require_viser

    require_viser()
    from hydrolek_ik.viewer.app import Viewer

    token = _observe_token(observe, token_file)  # before anything loads
    obstacles, frame, model = _scene_and_model(obj, placement)  # global --scene / --collision
    viewer = Viewer(
        obj.robot(),
        _chains(ctx, obj),
        solver=solver_name,
        preset=preset,
        host=host,
        port=port,
        obstacles=obstacles,
        obstacle_frame=frame,
        in_collision=_colliding_bodies(model) if model is not None else None,
        play=play,
        reach=reach,
        placement=placement,
        task=task,
        observe=observe,
        token=token,
        notify=lambda line: click.echo(f"hydrolek-ik view: {line}", err=True),
    )
    url = viewer.start()  # observing: connected first (a refusal exits 2, nothing served)
    if as_json:
        shown: dict[str, Any] = {"url": url, "port": viewer.port, "host": host}
        echo_json(shown if observe is None else {**shown, "observe": observe})
    else:
        following = f", observing {observe}" if observe is not None else ""
        click.echo(f"hydrolek-ik viewer: {url}{following}  (Ctrl-C stops it)")
    try:
        viewer.serve_forever()
    except KeyboardInterrupt:
        click.echo("stopped", err=True)
