"""Re-test the surviving mutants of a finished cosmic-ray session, one by one.

A whole session takes more than an hour; after adding tests, only its survivors (and a
sample of its killed mutants, to show they still die) need running again. For each chosen
mutant this script applies it to the file on disk (``cosmic-ray apply``), runs the
configuration's test command, records killed or survived, and restores the file with
``git checkout``. A mutant whose line now carries ``# pragma: no mutate`` is reported as
skipped, as ``cr-filter-pragma`` would after a fresh ``cosmic-ray init``; a mutant whose
diff no longer matches the session's (the module changed) is reported as moved and not run.

Usage::

    python mutation/recheck_survivors.py mutation/validate.toml SESSION.sqlite [--killed N]

The module must have no uncommitted changes (it is restored with ``git checkout``).
"""

from __future__ import annotations

import argparse
import os
import random
import re
import shlex
import sqlite3
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from cosmic_ray.config import load_config

PRAGMA = re.compile(r"#.*pragma:.*no mutate")


@dataclass(frozen=True)
class Mutant:
    module: str
    operator: str
    occurrence: int
    row: int
    col: int
    diff: str
    outcome: str  # the session's verdict: KILLED or SURVIVED

    @property
    def label(self) -> str:
        return f"{self.row}:{self.col} {self.operator.removeprefix('core/')} #{self.occurrence}"


def changed_lines(diff: str) -> list[str]:
    """The removed and added lines of a unified diff, without whitespace or pragma comments."""
    lines = []
    for line in diff.splitlines():
        if line.startswith(("---", "+++")) or not line.startswith(("-", "+")):
            continue
        code = PRAGMA.split(line[1:])[0]
        lines.append(line[0] + "".join(code.split()))
    return lines


def session_mutants(session: Path) -> list[Mutant]:
    with sqlite3.connect(session) as db:
        rows = db.execute(
            "SELECT s.module_path, s.operator_name, s.occurrence, s.start_pos_row,"
            " s.start_pos_col, r.diff, r.test_outcome FROM work_results r"
            " JOIN mutation_specs s ON r.job_id = s.job_id"
            " WHERE r.worker_outcome = 'NORMAL' ORDER BY s.start_pos_row, s.start_pos_col"
        ).fetchall()
    return [Mutant(*row) for row in rows]


def run(command: list[str], **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, capture_output=True, text=True, check=False, **kwargs)


def recheck(mutant: Mutant, test_command: list[str], timeout: float) -> str:
    """Apply one mutant, run the tests, restore the module; returns the verdict."""
    module = Path(mutant.module)
    try:
        applied = run(
            ["cosmic-ray", "apply", mutant.module, mutant.operator, str(mutant.occurrence)]
        )
        if applied.returncode != 0:
            return "ERROR (apply: " + applied.stderr.strip().splitlines()[-1] + ")"
        diff = run(["git", "diff", "-U0", "--", mutant.module]).stdout
        if changed_lines(diff) != changed_lines(mutant.diff):
            return "MOVED (the module changed: this occurrence is now another mutant)"
        hunk = re.search(r"^@@ -(\d+)", diff, re.MULTILINE)
        line = module.read_text().splitlines()[int(hunk.group(1)) - 1] if hunk else ""
        if PRAGMA.search(line):
            return "SKIPPED (pragma: no mutate)"
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "OPENBLAS_NUM_THREADS": "1"}
        try:
            tests = run(test_command, timeout=timeout, env=env)
        except subprocess.TimeoutExpired:
            return "KILLED (timeout)"
        return "SURVIVED" if tests.returncode == 0 else "KILLED"
    finally:
        run(["git", "checkout", "--", mutant.module])


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path, help="the cosmic-ray configuration (.toml)")
    parser.add_argument("session", type=Path, help="the finished session (.sqlite)")
    parser.add_argument("--killed", type=int, default=0, help="also re-run N killed mutants")
    parser.add_argument("--seed", type=int, default=0, help="seed of the killed sample")
    parser.add_argument("--rows", help="only mutants starting on these lines (e.g. 96,122)")
    args = parser.parse_args(argv)

    config = load_config(str(args.config))
    test_command = shlex.split(config.test_command)
    mutants = session_mutants(args.session)
    chosen = [m for m in mutants if m.outcome == "SURVIVED"]
    killed = [m for m in mutants if m.outcome == "KILLED"]
    chosen += random.Random(args.seed).sample(killed, min(args.killed, len(killed)))
    if args.rows:
        rows = {int(r) for r in args.rows.split(",")}
        chosen = [m for m in chosen if m.row in rows]
    modules = sorted({m.module for m in chosen})
    if run(["git", "diff", "--quiet", "HEAD", "--", *modules]).returncode != 0:
        print(f"{', '.join(modules)}: uncommitted changes (commit them first)", file=sys.stderr)
        return 2
    baseline = run(test_command, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    if baseline.returncode != 0:
        print("the tests fail without mutations:\n" + baseline.stdout[-3000:], file=sys.stderr)
        return 2

    tally: dict[tuple[str, str], int] = {}
    for index, mutant in enumerate(chosen, 1):
        start = time.monotonic()
        verdict = recheck(mutant, test_command, config.timeout)
        seconds = time.monotonic() - start
        print(
            f"[{index}/{len(chosen)}] {mutant.label:<48} was {mutant.outcome:<8} now {verdict}"
            f"  ({seconds:.0f} s)",
            flush=True,
        )
        key = (mutant.outcome, verdict.split()[0])
        tally[key] = tally.get(key, 0) + 1
    print("\nwas      -> now       count")
    for (was, now), count in sorted(tally.items()):
        print(f"{was:<8} -> {now:<9} {count}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
