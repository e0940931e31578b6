"""The ``hydrolek-ik`` command line: a click group whose commands come from entry points.

Built-in and third-party commands register alike under the ``hydrolek_ik.commands``
entry-point group (value: a ``click.Command``). A command that fails to import is
listed with its error instead of breaking the others.
"""

from __future__ import annotations

from importlib import metadata

import click

from hydrolek_ik.cli.common import CLIContext
from hydrolek_ik.model import DEFAULT_BASE, DEFAULT_TIP

COMMAND_GROUP = "hydrolek_ik.commands"


class PluginGroup(click.Group):
    """A click group that discovers its commands through entry points."""

    def _entry_points(self) -> dict[str, metadata.EntryPoint]:
        eps = sorted(metadata.entry_points(group=COMMAND_GROUP), key=lambda e: e.name)
        out: dict[str, metadata.EntryPoint] = {}
        for ep in eps:
            out.setdefault(ep.name, ep)
        return out

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(self._entry_points()))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        cmd = super().get_command(ctx, cmd_name)
        if cmd is not None:
            return cmd
        ep = self._entry_points().get(cmd_name)
        if ep is None:
            return None
        try:
            loaded = ep.load()
        except Exception as exc:  # show the broken plugin, keep the CLI usable
            return _broken_command(cmd_name, ep.value, exc)
        if not isinstance(loaded, click.Command):
            return _broken_command(cmd_name, ep.value, TypeError("not a click.Command"))
        return loaded


def _broken_command(name: str, value: str, exc: Exception) -> click.Command:
    @click.command(name=name, help=f"(failed to load {value}: {exc})")
    def broken() -> None:
        raise click.ClickException(f"command {name!r} failed to load from {value}: {exc}")

    return broken


@click.group(cls=PluginGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option(
    "--urdf",
    "urdf",
    type=click.Path(dir_okay=False),
    default=None,
    help="URDF or xacro file (default: the bundled Brokk-HydroLek robot).",
)
@click.option("--base", default=DEFAULT_BASE, show_default=True, help="Base frame of the chain.")
@click.option("--tip", default=DEFAULT_TIP, show_default=True, help="Tip frame of the chain.")
@click.version_option(package_name="hydrolek-ik")
@click.pass_context
def main(ctx: click.Context, urdf: str | None, base: str, tip: str) -> None:
    """Inverse kinematics for URDF arms (SI units: metres, radians).

    Targets are expressed in the chain's base frame; the default chain is the bundled
    Brokk-HydroLek's right arm, right_base (DH frame 0) to right_tool0.
    """
    ctx.obj = CLIContext(urdf=urdf, base=base, tip=tip)
