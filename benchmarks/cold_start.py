"""A first run on a fresh machine: install, then the README's main job and single solves, cold and warm.

Workload: a fresh clone of this checkout (``git clone``, so only committed files), a new
venv, ``HOME`` and every cache (pip's, Numba's) empty, then in this order, each timed with
the wall clock around its command:

1. ``pip install .`` (the README's install; the build hook compiles the kernels unless
   ``--no-precompile`` sets ``HYDROLEK_IK_PRECOMPILE=0``);
2. the README's main job ``hydrolek-ik sweep --solver all --n 1000 --seed 0`` (first run);
3. the same job again (warm);
4. ``hydrolek-ik solve --solver lm`` and ``--solver state-space`` on one target, first
   runs, then both again (warm).

Printed: the seconds of each step, and the ratios the first-run targets are about: cold
job / warm job, install + cold job over install + warm job, cold solve / warm solve, and
whether the cold job's stderr has a compile note. Pip downloads from the index (its cache
is empty too), so the install time depends on the network. The load average is printed
before and after; nothing else should run meanwhile (the steps use both cores).

Usage::

    python benchmarks/cold_start.py [--no-precompile] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOB = ["sweep", "--solver", "all", "--n", "1000", "--seed", "0", "--out", "sweep-out"]
SOLVE = ["--target", "0.9", "0.1", "-0.3"]


def run(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, str]:
    """Seconds of ``command`` and its stderr; a failure stops the script."""
    started = time.monotonic()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    took = time.monotonic() - started
    if done.returncode not in (0, 1):
        sys.exit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return took, done.stderr


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-precompile", action="store_true", help="HYDROLEK_IK_PRECOMPILE=0")
    parser.add_argument("--keep", type=Path, default=None, help="work here and keep it")
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="hydrolek-cold-"))
    clone, home = work / "clone", work / "home"
    shutil.rmtree(work, ignore_errors=True)
    home.mkdir(parents=True)
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "PIP_", "VIRTUAL"))}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), MPLBACKEND="Agg",
               PIP_DISABLE_PIP_VERSION_CHECK="1",
               HYDROLEK_IK_PRECOMPILE="0" if args.no_precompile else "1")  # fmt: skip
    print(f"# load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    venv = clone / ".venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    cli = str(venv / "bin" / "hydrolek-ik")
    times: dict[str, float] = {}
    times["install"], _ = run([str(venv / "bin" / "pip"), "install", "-q", "."], clone, env)
    times["job cold"], job_err = run([cli, *JOB], clone, env)
    times["job warm"], _ = run([cli, *JOB, "--overwrite"], clone, env)
    for solver in ("lm", "state-space"):
        times[f"solve {solver} cold"], _ = run(
            [cli, "solve", "--solver", solver, *SOLVE], clone, env
        )
    for solver in ("lm", "state-space"):
        times[f"solve {solver} warm"], _ = run(
            [cli, "solve", "--solver", solver, *SOLVE], clone, env
        )
    for name, took in times.items():
        print(f"{name:<24} {took:7.1f} s")
    print(f"job cold / warm: {times['job cold'] / times['job warm']:.2f}")
    both = (times["install"] + times["job cold"]) / (times["install"] + times["job warm"])
    print(f"(install + job cold) / (install + job warm): {both:.2f}")
    for solver in ("lm", "state-space"):
        ratio = times[f"solve {solver} cold"] / times[f"solve {solver} warm"]
        print(f"solve {solver} cold / warm: {ratio:.2f}")
    print(f"compile note in the cold job's stderr: {'note: compiling' in job_err}")
    print(f"# load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.keep is None:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
