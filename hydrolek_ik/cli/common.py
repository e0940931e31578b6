"""What every CLI command shares: the global chain options, error mapping, output helpers.

Exit codes: 0 success, 1 "ran but did not solve" (a command's own failure result),
2 usage errors (bad arguments, unknown names), 3 model errors (bad URDF, missing file).
"""

from __future__ import annotations

import difflib
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import wraps
from typing import Any, TypeVar

import click
import numpy as np

from hydrolek_ik import files
from hydrolek_ik.exceptions import HydrolekError, ModelError, UsageError
from hydrolek_ik.model import DEFAULT_BASE, DEFAULT_TIP, Chain, RobotModel

EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_MODEL = 3

F = TypeVar("F", bound=Callable[..., Any])


@dataclass
class CLIContext:
    """Global options of ``hydrolek-ik``: the robot and chain, and collision checking.

    ``scene``/``srdf``/``collision``/``hold`` are ``--scene``, ``--srdf``, ``--collision``
    and ``--hold JOINT=VALUE``; collisions are checked when a scene or ``--collision``
    is given. ``explicit`` names the chain options given rather than defaulted (``solve
    --goal`` takes the URDF root as base unless ``--base`` was given).
    """

    urdf: str | None = None
    base: str = DEFAULT_BASE
    tip: str = DEFAULT_TIP
    scene: str | None = None
    srdf: str | None = None
    collision: bool = False
    hold: dict[str, float] = field(default_factory=dict)
    #: Global options given on the command line rather than defaulted (``"base"``, ``"tip"``).
    explicit: frozenset[str] = frozenset()
    _robot: RobotModel | None = field(default=None, repr=False)
    _chain: Chain | None = field(default=None, repr=False)
    _collision_model: Any = field(default=None, repr=False)

    def robot(self) -> RobotModel:
        """The robot model (loaded once)."""
        if self._robot is None:
            self._robot = RobotModel.load(self.urdf)
        return self._robot

    def chain(self) -> Chain:
        """The selected chain (built once)."""
        if self._chain is None:
            self._chain = self.robot().chain(self.base, self.tip)
        return self._chain

    def goal_base(self) -> str:
        """Common base of ``solve --goal`` chains: ``--base`` if given, else the URDF's root."""
        return self.base if "base" in self.explicit else self.robot().root_link

    @property
    def checks_collisions(self) -> bool:
        """True when ``--scene`` or ``--collision`` was given."""
        return self.scene is not None or self.collision

    def collision_model(self) -> Any:
        """The robot's :class:`~hydrolek_ik.collision.CollisionModel` (built once), or None.

        The SRDF is ``--srdf``, else the bundled robot's own, else none (only adjacent
        links are then exempt from self-collision).
        """
        if not self.checks_collisions:
            return None
        if self._collision_model is None:
            from hydrolek_ik.collision import CollisionModel, load_scene

            scene = load_scene(self.scene) if self.scene is not None else None
            self._collision_model = CollisionModel(self.robot(), scene, self.srdf_used())
        return self._collision_model

    def srdf_used(self) -> str | None:
        """The SRDF a collision model reads: ``--srdf``, else the bundled robot's own (no
        ``--urdf``), else None."""
        if self.srdf is not None or self.urdf is not None:
            return self.srdf
        from hydrolek_ik.collision import bundled_srdf

        return str(bundled_srdf())

    def collision_checker(self, chains: Chain | list[Chain] | None = None) -> Any:
        """A :class:`~hydrolek_ik.collision.CollisionChecker` for ``chains`` (default: the
        chain), holding the other joints at ``--hold`` values or home; None without
        collision checking."""
        model = self.collision_model()
        if model is None:
            return None
        from hydrolek_ik.collision import CollisionChecker

        return CollisionChecker(model, chains if chains is not None else self.chain(), self.hold)


pass_context = click.make_pass_decorator(CLIContext, ensure=True)


def fail(message: str, code: int) -> None:
    """Print ``error: message`` on one line to stderr and exit with ``code``."""
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def exit_code_for(exc: HydrolekError) -> int:
    """CLI exit code of a library exception."""
    if isinstance(exc, ModelError):
        return EXIT_MODEL
    if isinstance(exc, UsageError):
        return EXIT_USAGE
    return EXIT_FAILED


def handle_errors(func: F) -> F:
    """Turn library exceptions into one-line messages and the documented exit codes."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except HydrolekError as exc:
            fail(str(exc).replace("\n", " "), exit_code_for(exc))

    return wrapper  # type: ignore[return-value]


class _OneLineUsageError(click.ClickException):
    """A click usage error shown as one ``error:`` line (exit 2), as library errors are."""

    exit_code = EXIT_USAGE

    def show(self, file: Any = None) -> None:
        click.echo(f"error: {self.format_message()}".replace("\n", " "), err=True)


def one_line_usage_error(
    message: str, word: str | None = None, candidates: list[str] | None = None
) -> click.ClickException:
    """A click usage error as one ``error:`` line (exit 2), with the closest of
    ``candidates`` to ``word`` as a did-you-mean when there is one."""
    if word and candidates:
        close = difflib.get_close_matches(word, candidates, n=3, cutoff=0.6)
        message = message.split("\n")[0].split(" (Did you mean")[0].rstrip(".")
        if close:
            message += f"; did you mean {' or '.join(close)}?"
    return _OneLineUsageError(message)


def one_line_parse_error(command: click.Command, exc: click.UsageError) -> click.ClickException:
    """``exc`` (raised parsing ``command``'s arguments) as one line; an unknown option gets
    the closest of the command's option names."""
    if isinstance(exc, click.NoSuchOption):
        names = [n for p in command.params for n in (*p.opts, *p.secondary_opts)]
        return one_line_usage_error(exc.format_message(), exc.option_name, names)
    return one_line_usage_error(exc.format_message())


class OneLineErrors(click.Command):
    """A command whose usage errors (bad values, conflicting options) print as one line.

    click shows its usage errors with the usage text and a hint around them; commands of
    this class print ``error: <reason>`` alone and exit 2, like the library's errors.
    """

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            raise one_line_parse_error(self, exc) from exc

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            raise _OneLineUsageError(exc.format_message()) from exc


def progress_enabled(flag: bool | None) -> bool:
    """A ``--progress/--no-progress`` flag, or (unset) whether stderr is a terminal."""
    return sys.stderr.isatty() if flag is None else flag


def parse_floats(text: str, what: str, count: int | None = None) -> list[float]:
    """Parse ``"a,b,c"`` into floats (raises click.BadParameter with the reason)."""
    try:
        values = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError as exc:
        raise click.BadParameter(f"{what}: comma-separated numbers expected ({exc})") from exc
    if count is not None and len(values) != count:
        raise click.BadParameter(f"{what}: expected {count} values, got {len(values)}")
    if not all(np.isfinite(values)):
        raise click.BadParameter(f"{what}: values must be finite")
    return values


def echo_json(obj: Any) -> None:
    """Print one standard JSON document on stdout (non-finite numbers as null)."""
    click.echo(files.dumps(obj))
