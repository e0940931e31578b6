"""``hydrolek-ik urdf`` and ``hydrolek-ik validate``: robot description commands."""

from __future__ import annotations

from pathlib import Path

import click

from hydrolek_ik.cli.common import EXIT_MODEL, fail, handle_errors
from hydrolek_ik.description import bundled_xacro, compile_xacro, parse_mapping_args
from hydrolek_ik.exceptions import ModelFileNotFound, URDFError, UsageError
from hydrolek_ik.validate import validate_urdf_file


@click.command("urdf")
@click.argument("xacro_file", required=False, type=click.Path(dir_okay=False))
@click.argument("mappings", nargs=-1)
@click.option("-o", "--out", type=click.Path(dir_okay=False), help="Write the URDF here.")
@handle_errors
def urdf(xacro_file: str | None, mappings: tuple[str, ...], out: str | None) -> None:
    """Compile XACRO_FILE (default: the bundled Brokk-HydroLek) to URDF.

    MAPPINGS are xacro arguments as name:=value, e.g. right_mount_xyz:="0.5 -0.3 0.9";
    they may come without XACRO_FILE (a first argument containing := is a mapping).
    Without -o the URDF is printed on stdout; -o creates missing parent directories.
    """
    if xacro_file is not None and ":=" in xacro_file:
        # `urdf name:=value ...`: click put the first mapping into XACRO_FILE.
        mappings = (xacro_file, *mappings)
        xacro_file = None
    source = Path(xacro_file) if xacro_file else bundled_xacro()
    xml = compile_xacro(source, parse_mapping_args(mappings))
    if out:
        _write_text(Path(out), xml)
        click.echo(f"wrote {out}", err=True)
    else:
        click.echo(xml, nl=False)


def _write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path``, creating its parent directories.

    Raises:
        UsageError: The directory cannot be created or the file cannot be written.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except (FileExistsError, NotADirectoryError) as exc:  # a parent is a file
        raise UsageError(
            f"cannot write {path}: {exc.filename or path.parent} is not a directory"
        ) from exc
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        where = f" ({exc.filename})" if exc.filename and str(exc.filename) != str(path) else ""
        raise UsageError(f"cannot write {path}: {reason}{where}") from exc


@click.command("validate")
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
    from hydrolek_ik.model import RobotModel

    try:
        robot = RobotModel.load(path)
    except URDFError as exc:
        fail(str(exc), EXIT_MODEL)
    click.echo(
        f"{path}: OK ({robot.name}: {len(robot.joint_names)} joints, "
        f"{len(robot.frame_names)} frames)"
    )
