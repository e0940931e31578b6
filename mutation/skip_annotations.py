"""Mark mutants inside type annotations as skipped in a cosmic-ray session.

Every module here starts with ``from __future__ import annotations``, so annotations are
never evaluated: a mutant that turns ``str | None`` into ``str - None`` in a signature
cannot change behaviour (an equivalent mutant). This filter finds each mutation's
position, and when it lies inside a parameter or return annotation, or the annotation of
an annotated assignment, records the job as SKIPPED so the kill rate counts real mutants.

Usage: ``python mutation/skip_annotations.py SESSION.sqlite`` (after ``cosmic-ray init``).
"""

from __future__ import annotations

import ast
import sys
from functools import lru_cache
from pathlib import Path

from cosmic_ray.work_db import WorkDB, use_db
from cosmic_ray.work_item import WorkerOutcome, WorkResult

Span = tuple[tuple[int, int], tuple[int, int]]


@lru_cache
def annotation_spans(path: Path) -> list[Span]:
    """(start, end) positions (1-based line, 0-based column) of every annotation in a file."""
    tree = ast.parse(path.read_text())
    nodes: list[ast.expr] = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            args = node.args
            every = [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]
            nodes += [a.annotation for a in every if a is not None and a.annotation is not None]
            if node.returns is not None:
                nodes.append(node.returns)
        elif isinstance(node, ast.AnnAssign):
            nodes.append(node.annotation)
    return [
        ((n.lineno, n.col_offset), (n.end_lineno or n.lineno, n.end_col_offset or 0)) for n in nodes
    ]


def inside(position: tuple[int, int], spans: list[Span]) -> bool:
    """True when ``position`` lies within one of ``spans``."""
    return any(start <= position <= end for start, end in spans)


def skip_annotation_mutants(db: WorkDB) -> int:
    """Record every mutant located in an annotation as SKIPPED; returns how many."""
    skipped = 0
    for item in db.work_items:
        if all(
            inside(tuple(m.start_pos), annotation_spans(Path(m.module_path)))
            for m in item.mutations
        ):
            db.set_result(item.job_id, WorkResult(worker_outcome=WorkerOutcome.SKIPPED))
            skipped += 1
    return skipped


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    with use_db(argv[0]) as db:
        print(f"skipped {skip_annotation_mutants(db)} mutants inside type annotations")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
