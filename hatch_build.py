"""Build hook: compile the Numba kernels while ``pip install`` builds the package.

Numba compiles each kernel at its first call (minutes for all of them on two cores) and
caches the machine code in ``__pycache__`` next to the kernel's source, keyed by the
source's content, the Numba and Python versions and the CPU. This hook runs
``python -m hydrolek_ik.solvers.precompile`` on the checkout during the build, so that
the compiling happens during the install, where it is expected:

* an editable install (``pip install -e .``) then uses the checkout's cache directly;
* a wheel (``pip install .``) ships the cache files, which stay valid after installation
  because the sources' content is unchanged.

The cache only matches the machine that built it (and the same Numba and Python): a
wheel installed elsewhere compiles its kernels at first use, as it would without the
cache. ``HYDROLEK_IK_PRECOMPILE=0`` skips the step (a faster build; the first run then
compiles). A failed precompile warns and builds the package without the cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface
from packaging.requirements import Requirement

#: The runtime dependencies the precompile step imports (their version specifiers are
#: taken from the project's own dependency list, so the build uses what the install gets).
PRECOMPILE_NEEDS = ("pin", "numba", "numpy", "scipy", "pyyaml", "lxml", "daqp")


def precompile_enabled() -> bool:
    """False when ``HYDROLEK_IK_PRECOMPILE`` is ``0``, ``no`` or ``false``."""
    return os.environ.get("HYDROLEK_IK_PRECOMPILE", "1").strip().lower() not in ("0", "no", "false")


def cache_files(root: Path) -> list[Path]:
    """The package's Numba cache files and the kernel-source stamp of ``hydrolek_ik.kernels.cache``."""
    package = root / "hydrolek_ik"
    found = sorted(package.glob("**/__pycache__/*.nb[ic]"))
    stamp = package / "__pycache__" / "kernel_sources.sha256"
    return [*found, stamp] if found and stamp.is_file() else []


class KernelCacheHook(BuildHookInterface):  # type: ignore[type-arg]
    """Runs the precompile step for wheel builds and ships its cache (see the module)."""

    PLUGIN_NAME = "custom"

    def dependencies(self) -> list[str]:
        if not precompile_enabled():
            return []
        needed = []
        for spec in self.metadata.core.dependencies:
            if Requirement(spec).name.lower() in PRECOMPILE_NEEDS:
                needed.append(spec)
        return needed

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        if self.target_name != "wheel" or not precompile_enabled():
            return
        root = Path(self.root)
        if not self._precompile(root):
            return
        if version == "editable":  # the installed package is the checkout: nothing to ship
            return
        files = cache_files(root)
        if not files:
            self.app.display_warning("hydrolek-ik: no kernel cache found to ship")
        for path in files:
            build_data["force_include"][str(path)] = str(path.relative_to(root))

    def _precompile(self, root: Path) -> bool:
        env = dict(os.environ)
        env.pop("NUMBA_CACHE_DIR", None)  # the cache must land next to the sources
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), env.get("PYTHONPATH")]))
        self.app.display_info("hydrolek-ik: compiling the Numba kernels (once per install)")
        command = [sys.executable, "-m", "hydrolek_ik.solvers.precompile"]
        # The project's solvers: its entry points are not installed while it is built.
        solvers = self.metadata.core.entry_points.get("hydrolek_ik.solvers", {})
        command += [f"--solver={name}={value}" for name, value in solvers.items()]
        done = subprocess.run(command, cwd=root, env=env, check=False)
        if done.returncode != 0:
            self.app.display_warning(
                "hydrolek-ik: compiling the kernels failed; they compile at first use instead"
            )
        return done.returncode == 0
