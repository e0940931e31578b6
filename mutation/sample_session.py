"""Keep a uniform random sample of a fresh cosmic-ray session's pending mutants.

A module with thousands of mutants (the kinematics kernel has about 2,000) takes longer
than a session should; a uniform sample of its mutants estimates the kill rate, and
every survivor in the sample is a real finding. The sample is drawn over the pending
mutants (skipped ones keep their rows); the others are deleted from the session, so
``cosmic-ray exec`` runs only the sample and ``cr-report`` lists only it.

``--definitions f,g`` first narrows the pending mutants to those inside the named
functions (cosmic-ray's ``definition_name``), e.g. the lines a change added.

Usage::

    python mutation/sample_session.py SESSION.sqlite COUNT [--seed S] [--definitions f,g]
"""

from __future__ import annotations

import argparse
import random
import sqlite3
import sys


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("session", help="a session after cosmic-ray init (and the skips)")
    parser.add_argument("count", type=int, help="how many pending mutants to keep")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--definitions", default="", help="comma-separated function names to sample from"
    )
    args = parser.parse_args(argv)
    names = {n for n in args.definitions.split(",") if n}
    with sqlite3.connect(args.session) as db:
        pending = [
            row[0]
            for row in db.execute(
                "SELECT w.job_id, s.definition_name FROM work_items w"
                " JOIN mutation_specs s ON s.job_id = w.job_id"
                " WHERE w.job_id NOT IN (SELECT job_id FROM work_results) ORDER BY w.job_id"
            )
            if not names or row[1] in names
        ]
        if names:
            others = db.execute(
                "SELECT s.job_id FROM mutation_specs s WHERE s.job_id NOT IN"
                " (SELECT job_id FROM work_results)"
            ).fetchall()
            outside = [(job,) for (job,) in others if job not in set(pending)]
            db.executemany("DELETE FROM mutation_specs WHERE job_id = ?", outside)
            db.executemany("DELETE FROM work_items WHERE job_id = ?", outside)
        keep = set(random.Random(args.seed).sample(pending, min(args.count, len(pending))))
        dropped = [(job,) for job in pending if job not in keep]
        db.executemany("DELETE FROM mutation_specs WHERE job_id = ?", dropped)
        db.executemany("DELETE FROM work_items WHERE job_id = ?", dropped)
    scope = f" in {sorted(names)}" if names else ""
    print(f"kept {len(keep)} of {len(pending)} pending mutants{scope} (seed {args.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
