"""Exception hierarchy of hydrolek-ik.

Every error raised on purpose by the library derives from :class:`HydrolekError`.
Failure of a solver to converge is *not* an exception: it is a
:class:`hydrolek_ik.results.Result` with ``success=False``. Exceptions signal misuse
(bad arguments) or a broken robot description.

The CLI maps :class:`UsageError` subclasses to exit code 2 and :class:`ModelError`
subclasses to exit code 3.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def _listing(items: Iterable[str], limit: int = 40) -> str:
    names = sorted(set(items))
    if len(names) > limit:
        return ", ".join(names[:limit]) + f", ... ({len(names) - limit} more)"
    return ", ".join(names) if names else "(none)"


class HydrolekError(Exception):
    """Base class of every error raised by hydrolek-ik."""


class UsageError(HydrolekError, ValueError):
    """An argument given by the caller is invalid (CLI exit code 2)."""


class ModelError(HydrolekError):
    """A robot description cannot be loaded or is structurally wrong (CLI exit code 3)."""


class ModelFileNotFound(ModelError, FileNotFoundError):
    """The URDF or xacro file does not exist.

    Attributes:
        path: The missing file.
        hint: What would provide it (empty when there is nothing to add).
    """

    def __init__(self, path: str, hint: str = "") -> None:
        self.path = path
        self.hint = hint
        super().__init__(
            f"robot description file not found: {path}" + (f"; {hint}" if hint else "")
        )


class XacroError(ModelError):
    """xacro failed to expand a file."""


class URDFError(ModelError):
    """A URDF document is malformed or structurally inconsistent.

    Attributes:
        problems: One human-readable line per defect found.
    """

    def __init__(self, problems: list[str] | str, source: str = "URDF") -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        self.source = source
        super().__init__(f"{source}: " + "; ".join(self.problems))


class FrameNotFound(UsageError):
    """A frame name is not in the model; the message lists the available frames."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = sorted(set(available))
        close = difflib.get_close_matches(name, self.available, n=3)
        hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
        super().__init__(
            f"unknown frame {name!r}{hint}; available frames: {_listing(self.available, 80)}"
        )


class ChainError(UsageError):
    """Base and tip frames do not define a usable serial chain."""


class ChainsShareJoints(ChainError):
    """Chains solved together move a joint in common (each joint may belong to one goal).

    Attributes:
        shared: ``joint name -> tip frames`` of the chains that all move it.
    """

    def __init__(self, shared: dict[str, list[str]], base: str) -> None:
        self.shared = {joint: list(tips) for joint, tips in shared.items()}
        shown = "; ".join(f"{joint} (moves {', '.join(tips)})" for joint, tips in shared.items())
        super().__init__(
            f"the chains from {base!r} share joints: {shown}; goals solved together need "
            f"tips on separate branches (e.g. one per arm), each joint moved by one goal"
        )


class UnsupportedJoint(ModelError):
    """The chain contains a joint type the solvers cannot handle."""


class SolverNotFound(UsageError):
    """No solver is registered under the requested name."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = sorted(set(available))
        super().__init__(f"unknown solver {name!r}; available solvers: {_listing(self.available)}")


class PresetNotFound(UsageError):
    """A solver has no preset of the requested name."""

    def __init__(self, solver: str, name: str, available: Iterable[str]) -> None:
        self.solver = solver
        self.name = name
        self.available = sorted(set(available))
        super().__init__(
            f"solver {solver!r} has no preset {name!r}; available presets: "
            f"{_listing(self.available)} (or a path to a parameter file)"
        )


class InvalidTarget(UsageError):
    """A target is malformed (wrong shape, not finite, not a unit quaternion...)."""


class InvalidConfiguration(UsageError):
    """A joint configuration is malformed (wrong length, not finite)."""


class InvalidOption(UsageError):
    """A solver option or parameter is out of its valid range."""


class ParameterFileError(UsageError):
    """A tuned-parameter file cannot be read or does not match the solver or chain."""


class OutputError(UsageError):
    """An output location cannot be created or written (checked before work starts)."""


class JointNotFound(UsageError):
    """A joint name is not valid here; the message lists the valid joints."""

    def __init__(self, name: str, available: Iterable[str], what: str = "joint") -> None:
        self.name = name
        self.available = sorted(set(available))
        close = difflib.get_close_matches(str(name), self.available, n=3)
        hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
        super().__init__(f"unknown {what} {name!r}{hint}; valid: {_listing(self.available, 80)}")


class SceneError(UsageError):
    """A scene (obstacles for collision checking) is invalid.

    The message is one line naming the file, the obstacle and the field, and what would
    be valid. The parts are kept as attributes for programs.

    Attributes:
        reason: What is wrong and what would be valid.
        source: The scene file (or ``"<scene>"`` for a scene built in Python).
        obstacle: Name (or ``#index``) of the offending obstacle, if any.
        field: The offending field (``"margin"``, ``"size"``...), if any.
    """

    def __init__(
        self,
        reason: str,
        source: str = "<scene>",
        obstacle: str | None = None,
        field: str | None = None,
    ) -> None:
        self.reason = reason
        self.source = source
        self.obstacle = obstacle
        self.field = field
        where = [source]
        if obstacle is not None:
            where.append(f"obstacle {obstacle}")
        if field is not None:
            where.append(f"field {field!r}")
        super().__init__(": ".join([*where, reason]))

    def with_source(self, source: str) -> SceneError:
        """The same error, naming ``source`` as the file."""
        return SceneError(self.reason, source, self.obstacle, self.field)


class SRDFError(ModelError):
    """An SRDF (semantic robot description) is malformed or does not match the robot."""


class JointLimitsError(UsageError):
    """Joint speed limits are missing or a joint-limits file (MoveIt format) is invalid."""


class PathError(UsageError):
    """A tracking path (timed targets) is invalid: its file, times or targets."""
