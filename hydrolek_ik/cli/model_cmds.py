"""``hydrolek-ik urdf`` and ``hydrolek-ik validate``: robot description commands."""

from __future__ import annotations

from pathlib import Path

import click

from hydrolek_ik import files
from hydrolek_ik.cli import options
from hydrolek_ik.cli.common import EXIT_MODEL, OneLineErrors, echo_json, fail, handle_errors
from hydrolek_ik.description import (
    bundled_xacro,
    compile_xacro,
    mesh_search_rule,
    parse_mapping_args,
)
from hydrolek_ik.exceptions import ModelFileNotFound, URDFError
from hydrolek_ik.model import RobotModel
from hydrolek_ik.validate import validate_urdf_file


@click.command("urdf", cls=OneLineErrors)
@click.argument("xacro_file", required=False, type=click.Path(dir_okay=False))
@click.argument("mappings", nargs=-1)
@click.option("-o", "--out", type=click.Path(dir_okay=False), help="Write the URDF here.")
@handle_errors
def urdf(xacro_file: str | None, mappings: tuple[str, ...], out: str | None) -> None:
    """Compile XACRO_FILE (default: the bundled Brokk-HydroLek) to URDF.

    MAPPINGS are xacro arguments as name:=value, e.g. right_mount_xyz:="0.5 -0.3 0.9";
    they may come without XACRO_FILE (a first argument containing := is a mapping).
    Without -o the URDF is printed on stdout; -o creates missing parent directories and
    replaces the file atomically. Unknown argument names are refused (exit 2); a URDF
    that does not validate is not written (exit 3, the validator's findings).
    """
    if xacro_file is not None and ":=" in xacro_file:
        # `urdf name:=value ...`: click put the first mapping into XACRO_FILE.
        mappings = (xacro_file, *mappings)
        xacro_file = None
    source = Path(xacro_file) if xacro_file else bundled_xacro()
    if out:
        files.check_output_file(out)
    xml = compile_xacro(source, parse_mapping_args(mappings))
    # Never write (or print) a URDF that our own validator or Pinocchio would refuse.
    RobotModel(xml, f"URDF compiled from {source.name}")
    if out:
        files.atomic_write_text(out, xml)
        click.echo(f"wrote {out}", err=True)
    else:
        click.echo(xml, nl=False)


@click.command("validate", cls=OneLineErrors)
@click.argument("file", type=click.Path(dir_okay=False))
@handle_errors
def validate(file: str) -> None:
    """Check a URDF for structural defects; one line per defect, exit 3 if any.

    Checks: XML syntax, missing links, cycles, links with two parents, several roots,
    duplicate names, lower > upper, NaN or unparsable origins, zero axes, revolute or
    prismatic joints without limits. Xacro files are compiled first.
    """
    path = Path(file)
    if not path.is_file():
        raise ModelFileNotFound(str(path))
    if path.suffix == ".xacro":
        from hydrolek_ik.validate import validate_urdf_text

        problems = validate_urdf_text(compile_xacro(path), str(path))
    else:
        problems = validate_urdf_file(path)
    if problems:
        for line in problems:
            click.echo(f"{path}: {line}", err=True)
        fail(f"{path}: {len(problems)} defect(s) found", EXIT_MODEL)
    # Also make sure Pinocchio accepts what the structural check passed.
    try:
        robot = RobotModel.load(path)
    except URDFError as exc:
        fail(str(exc), EXIT_MODEL)
    click.echo(
        f"{path}: OK ({robot.name}: {len(robot.joint_names)} joints, "
        f"{len(robot.frame_names)} frames)"
    )
    _note_missing_meshes(path, robot)


def _note_missing_meshes(path: Path, robot: RobotModel) -> None:
    """A note on stderr naming the mesh files not found: not a defect (kinematics needs
    none), but collision checking needs the collision meshes and the viewer the visual ones."""
    for element, needed_by in (("collision", "collision checking"), ("visual", "the viewer")):
        missing = list(
            dict.fromkeys(ref.filename for ref, found in robot.meshes(element) if found is None)
        )
        if missing:
            click.echo(
                f"{path}: note: {len(missing)} {element} mesh file(s) not found: "
                f"{', '.join(missing)}; {mesh_search_rule(robot.mesh_dir)}; kinematics does not "
                f"need them, {needed_by} does",
                err=True,
            )


@click.command("robots", cls=OneLineErrors)
@options.as_json("the list")
@handle_errors
def robots(as_json: bool) -> None:
    """List the robots usable without a URDF path: bundled ones and example-robot-data arms.

    Select one with the global --robot NAME, which also selects its usual base and tip
    frames (--base/--tip override them); the default robot is brokk_hydrolek.
    """
    from hydrolek_ik.description import BUNDLED_CHAINS, bundled_urdf
    from hydrolek_ik.example_robots import EXAMPLE_ROBOTS, example_robot_urdf

    rows: list[dict[str, object]] = [
        {"name": name, "source": "bundled", "urdf": str(bundled_urdf(name)), "base": base,
         "tip": tip, "available": bundled_urdf(name).is_file()}
        for name, (base, tip) in sorted(BUNDLED_CHAINS.items())
    ]  # fmt: skip
    for name, arm in sorted(EXAMPLE_ROBOTS.items()):
        try:
            path, available = str(example_robot_urdf(name)), True
        except ModelFileNotFound:
            path, available = arm.urdf, False
        rows.append(
            {"name": name, "source": "example-robot-data", "urdf": path, "base": arm.base,
             "tip": arm.tip, "available": available}
        )  # fmt: skip
    if as_json:
        echo_json(rows)
        return
    for row in rows:
        frames = f"{row['base']} -> {row['tip']}"
        flag = "" if row["available"] else "  [not installed: pip install example-robot-data]"
        click.echo(f"{row['name']:<15} {row['source']:<19} {frames}{flag}")
