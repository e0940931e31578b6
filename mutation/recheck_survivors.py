"""Re-test the survivors of a finished cosmic-ray session against the current code and tests.

A whole session takes more than an hour; after adding tests (or editing the module) only
its survivors, any mutants new to the module, and a sample of its killed mutants (to show
they still die) need running. The script

1. enumerates the current module's mutants in a scratch session (``cosmic-ray init``, then
   ``skip_annotations.py``, ``cr-filter-pragma`` and ``cr-filter-operators``, as ``run.sh``
   does);
2. matches each one with the finished session's mutant that makes the same change (same
   operator, same tokens replaced, same tokens around them, in order), so that edits to
   the module that shift occurrence numbers or lines do not confuse the two;
3. for each session survivor, each new mutant and ``--killed N`` sampled killed ones:
   applies it to the file on disk (``cosmic-ray apply``), runs the configuration's test
   command, records killed or survived, and restores the file with ``git checkout``;
4. prints the kill rate the full session would report now: killed / (killed + survived)
   over the mutants that are not skipped, counting unsampled killed mutants as killed;
5. with ``--record``, writes each verdict back into the session, so that a recheck after
   the next round of tests re-runs only the mutants that still survive (use it only while
   the module is the one the session mutated); with ``--sampled`` (a session that
   ``sample_session.py`` cut down), only the session's mutants are rechecked and counted.

Usage::

    python mutation/recheck_survivors.py mutation/validate.toml SESSION.sqlite \\
        --base COMMIT [--killed N] [--seed S] [--record] [--sampled]

``--base`` is the commit the session mutated (its diffs are checked against it). The module
must have no uncommitted changes (it is restored with ``git checkout``).
"""

from __future__ import annotations

import argparse
import io
import os
import random
import shlex
import sqlite3
import subprocess
import sys
import tempfile
import time
import tokenize
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import cosmic_ray.plugins
from cosmic_ray.config import load_config
from cosmic_ray.mutating import mutate_code

HERE = Path(__file__).resolve().parent
CONTEXT = 4  # tokens either side of a change that identify it
Signature = tuple[str, tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...]]
_SKIPPED_TOKENS = {
    tokenize.COMMENT,
    tokenize.NL,
    tokenize.NEWLINE,
    tokenize.INDENT,
    tokenize.DEDENT,
    tokenize.ENDMARKER,
}


@dataclass
class Mutant:
    module: str
    operator: str
    occurrence: int
    row: int
    col: int
    outcome: str  # KILLED, SURVIVED or SKIPPED (in its session)
    job_id: str = ""

    @property
    def label(self) -> str:
        return f"{self.row}:{self.col} {self.operator.removeprefix('core/')} #{self.occurrence}"


def code_tokens(code: str) -> list[str]:
    """The source's tokens, without comments, line breaks or indentation."""
    tokens = tokenize.generate_tokens(io.StringIO(code).readline)
    return [t.string for t in tokens if t.type not in _SKIPPED_TOKENS]


def signature(operator: str, original: list[str], mutated: str) -> Signature:
    """What a mutant changes: the replaced tokens, their replacement, and their neighbours."""
    new = code_tokens(mutated)
    start = 0
    while start < min(len(original), len(new)) and original[start] == new[start]:
        start += 1
    end = 0
    while end < min(len(original), len(new)) - start and original[-1 - end] == new[-1 - end]:
        end += 1
    old_stop, new_stop = len(original) - end, len(new) - end
    return (
        operator,
        tuple(original[max(0, start - CONTEXT) : start]),
        tuple(original[start:old_stop]),
        tuple(new[start:new_stop]),
        tuple(original[old_stop : old_stop + CONTEXT]),
    )


def read_session(session: Path) -> list[Mutant]:
    with sqlite3.connect(session) as db:
        rows = db.execute(
            "SELECT s.module_path, s.operator_name, s.occurrence, s.start_pos_row,"
            " s.start_pos_col, coalesce(r.test_outcome, r.worker_outcome), s.job_id"
            " FROM mutation_specs s"
            " LEFT JOIN work_results r ON r.job_id = s.job_id"
        ).fetchall()
    mutants = [Mutant(*row) for row in rows]
    mutants.sort(key=lambda m: (m.operator, m.occurrence))
    return mutants


def signatures(mutants: list[Mutant], source: str) -> dict[tuple[str, int], Signature]:
    tokens = code_tokens(source)
    result = {}
    for m in mutants:
        mutated = mutate_code(source, cosmic_ray.plugins.get_operator(m.operator)(), m.occurrence)
        if mutated is None:  # the session saw another version of the module here
            print(f"not in this version of the module: {m.label} ({m.outcome} in its session)")
            continue
        result[m.operator, m.occurrence] = signature(m.operator, tokens, mutated)
    return result


def current_mutants(config: Path, workdir: Path) -> list[Mutant]:
    """The module's mutants now, with the skips run.sh applies."""
    session = workdir / "current.sqlite"
    for command in (
        ["cosmic-ray", "init", str(config), str(session)],
        [sys.executable, str(HERE / "skip_annotations.py"), str(session)],
        ["cr-filter-pragma", str(session)],
        ["cr-filter-operators", str(session), str(config)],
    ):
        subprocess.run(command, check=True, capture_output=True)
    return read_session(session)


def match(
    old: list[Mutant], old_sigs: dict, new: list[Mutant], new_sigs: dict
) -> dict[tuple[str, int], Mutant]:
    """Current (operator, occurrence) -> the session mutant making the same change."""
    pool: dict[Signature, list[Mutant]] = defaultdict(list)
    for m in old:  # in occurrence order, so identical changes pair up in order
        if (m.operator, m.occurrence) in old_sigs:
            pool[old_sigs[m.operator, m.occurrence]].append(m)
    pairs = {}
    for m in new:
        candidates = pool.get(new_sigs[m.operator, m.occurrence])
        if candidates:
            pairs[m.operator, m.occurrence] = candidates.pop(0)
    return pairs


def run(command: list[str], **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, capture_output=True, text=True, check=False, **kwargs)


def test_mutant(mutant: Mutant, expected: str, test_command: list[str], timeout: float) -> str:
    """Apply one mutant, run the tests, restore the module; returns KILLED or SURVIVED."""
    module = Path(mutant.module)
    try:
        applied = run(
            ["cosmic-ray", "apply", mutant.module, mutant.operator, str(mutant.occurrence)]
        )
        if applied.returncode != 0 or module.read_text(encoding="utf-8") != expected:
            raise SystemExit(f"{mutant.label}: cosmic-ray apply did not make the expected change")
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "OPENBLAS_NUM_THREADS": "1"}
        try:
            tests = run(test_command, timeout=timeout, env=env)
        except subprocess.TimeoutExpired:
            return "KILLED"
        return "SURVIVED" if tests.returncode == 0 else "KILLED"
    finally:
        run(["git", "checkout", "--", mutant.module])


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path, help="the cosmic-ray configuration (.toml)")
    parser.add_argument("session", type=Path, help="the finished session (.sqlite)")
    parser.add_argument("--base", required=True, help="the commit the session mutated")
    parser.add_argument("--killed", type=int, default=0, help="also re-run N killed mutants")
    parser.add_argument("--seed", type=int, default=0, help="seed of the killed sample")
    parser.add_argument("--plan", action="store_true", help="list what would run, run nothing")
    parser.add_argument(
        "--sampled",
        action="store_true",
        help="the session is a sample (sample_session.py): recheck and count only its mutants,"
        " not the module's others",
    )
    parser.add_argument(
        "--record",
        action="store_true",
        help="write each re-run verdict back into the session (the next recheck then re-runs"
        " only what still survives); only when the session mutated the current module",
    )
    args = parser.parse_args(argv)

    config = load_config(str(args.config))
    test_command = shlex.split(config.test_command)
    module = config["module-path"]
    if run(["git", "diff", "--quiet", "HEAD", "--", module]).returncode != 0:
        print(f"{module}: uncommitted changes (commit them first)", file=sys.stderr)
        return 2
    base_source = run(["git", "show", f"{args.base}:{module}"]).stdout
    source = Path(module).read_text(encoding="utf-8")

    old = read_session(args.session)
    with tempfile.TemporaryDirectory() as workdir:
        new = current_mutants(args.config, Path(workdir))
    old_sigs = signatures(old, base_source)
    new_sigs = signatures(new, source)
    pairs = match(old, old_sigs, new, new_sigs)

    to_run: list[tuple[Mutant, Mutant | None, str]] = []  # (current, session's, why)
    killed_pool = []
    tally: dict[str, int] = defaultdict(int)
    for m in new:
        was = pairs.get((m.operator, m.occurrence))
        if args.sampled and was is None:
            continue  # not in the sample
        if m.outcome == "SKIPPED":
            tally["skipped"] += 1
            if was is not None and was.outcome != "SKIPPED":
                print(f"now skipped: {m.label} (was {was.outcome} at {was.label})")
        elif was is None:
            to_run.append((m, None, "new"))
        elif was.outcome == "SURVIVED":
            to_run.append((m, was, f"survivor {was.label}"))
        elif was.outcome == "KILLED":
            killed_pool.append((m, was, f"killed {was.label}"))
        else:
            to_run.append((m, was, f"{was.outcome.lower()} {was.label}"))
    gone = len(old) - len(pairs)
    sample = random.Random(args.seed).sample(killed_pool, min(args.killed, len(killed_pool)))
    print(
        f"{len(new)} mutants now ({tally['skipped']} skipped), {len(old)} in the session;"
        f" {gone} of the session's no longer exist; running {len(to_run)} + {len(sample)} sampled killed"
    )
    if args.plan:
        for m, _, why in to_run + sample:
            print(f"would run {m.label:<48} ({why})")
        return 0
    if run(test_command, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"}).returncode != 0:
        print("the tests fail without mutations", file=sys.stderr)
        return 2

    jobs = to_run + sample
    for index, (m, was, why) in enumerate(jobs, 1):
        start = time.monotonic()
        expected = mutate_code(source, cosmic_ray.plugins.get_operator(m.operator)(), m.occurrence)
        verdict = test_mutant(m, expected, test_command, config.timeout)
        print(
            f"[{index}/{len(jobs)}] {m.label:<48} {verdict:<8} ({why}, {time.monotonic() - start:.0f} s)",
            flush=True,
        )
        tally[verdict.lower()] += 1
        if args.record and was is not None:
            with sqlite3.connect(args.session) as db:
                db.execute(
                    "UPDATE work_results SET test_outcome = ? WHERE job_id = ?",
                    (verdict, was.job_id),
                )
    unsampled = len(killed_pool) - len(sample)
    killed, survived = tally["killed"] + unsampled, tally["survived"]
    print(
        f"\nkilled {killed} (of which {unsampled} by the session, not re-run), survived {survived},"
        f" skipped {tally['skipped']}: kill rate {100 * killed / (killed + survived):.1f} %"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
