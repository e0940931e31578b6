"""The wheel carries the bundled robot descriptions, presets and the compiled kernels
(non-editable installs)."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from hydrolek_ik.kernels.cache import sources_digest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
    subprocess.run([*cmd, "-w", str(out), str(ROOT)], check=True, cwd=out)
    (found,) = out.glob("hydrolek_ik-*.whl")
    return found


def test_wheel_contains_data_files(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for xacro in ("hydrolek_arm.xacro", "brokk_hydrolek.urdf.xacro", "planar_3dof.urdf.xacro"):
        assert f"hydrolek_ik/_data/urdf/{xacro}" in names
    assert "hydrolek_ik/_data/urdf/brokk_hydrolek.urdf" in names
    assert "hydrolek_ik/_data/urdf/planar_3dof.urdf" in names
    assert "hydrolek_ik/_data/urdf/brokk_hydrolek.srdf" in names  # collision.bundled_srdf()
    assert any(n.startswith("hydrolek_ik/presets/") and n.endswith(".json") for n in names)
    assert "hydrolek_ik/py.typed" in names


def test_wheel_declares_entry_points(wheel: Path) -> None:
    archive = zipfile.ZipFile(wheel)
    (ep_name,) = [n for n in archive.namelist() if n.endswith("entry_points.txt")]
    text = archive.read(ep_name).decode()
    for line in (
        "hydrolek-ik = hydrolek_ik.cli:main",
        "[hydrolek_ik.solvers]",
        "[hydrolek_ik.commands]",
    ):
        assert line in text
    for solver in ("pinv", "transpose", "dls", "lm", "mink", "ik-pid", "state-space"):
        assert f"\n{solver} = " in text


def test_wheel_ships_the_kernel_cache(wheel: Path) -> None:
    """The build hook compiled the kernels: their cache and the source stamp that keeps it
    (``kernels.cache.invalidate_stale``) are in the wheel, beside the sources they match."""
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "hydrolek_ik/__pycache__/kernel_sources.sha256" in names
    for kernel in (
        "solvers/lm/__pycache__/kernels.lm_attempt-",
        "solvers/lm/__pycache__/kernels.lm_chunk-",
        "solvers/lm/__pycache__/tracking_kernel.lm_track-",
        "solvers/state_space/__pycache__/kernels.state_space_chunk-",
        "solvers/ik_pid/__pycache__/kernels.ik_pid_chunk-",
        "solvers/jacobian/__pycache__/kernels.jacobian_chunk-",
        "collision/__pycache__/broadphase._candidates-",
    ):
        found = [n for n in names if n.startswith(f"hydrolek_ik/{kernel}")]
        assert any(n.endswith(".nbi") for n in found), kernel
        assert any(n.endswith(".nbc") for n in found), kernel
    stamp = zipfile.ZipFile(wheel).read("hydrolek_ik/__pycache__/kernel_sources.sha256")
    assert stamp.decode().strip() == sources_digest()
