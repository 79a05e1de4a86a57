"""Exact counts of an assembly operation's collision-free assignments, by regrasp pattern.

`python -m assembly_cell.scripts.operation_counts TASK [--op NAME]` (a built-in task; default
its last assembly operation) builds the task's domains (the cache's, 24 base placements per
grasp), checks every robot pair of the operation once and counts, by complete enumeration, its
collision-free assignments by which inputs keep a grasp they could have arrived with
("kept": one of their floor-pick grasps carried through the operations before, collisions
there ignored) and which need a regrasp. A tool for designing tasks by counting rather than
by planner runs (docs/results-table1.md): a zero-regrasp plan is rare when the all-kept pattern
is a small share of the collision-free assignments.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.domains import Domain
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.task import Task


def kept_labels(task: Task, domains: Mapping[Variable, Domain], k: int, assembly: str) -> set:
    """The labels `assembly` can be held by at operation k of the sequence without a regrasp
    before: a part's floor-pick grasps, carried through the operations that built it."""
    labels = set(domains[Variable(k, assembly)].labels)
    if task.sequence[k].initial:
        return labels
    j = max(i for i in range(k) if task.sequence[i].output == assembly)
    before = set().union(*(kept_labels(task, domains, j, b) for b in task.sequence[j].inputs))
    return labels & before


@dataclass(frozen=True)
class OperationCounts:
    """Counts of one operation: `patterns` maps a kept/regrasped string (one "c" or "r" per
    input, in the operation's order) to its collision-free assignments."""

    operation: str
    inputs: tuple[str, ...]
    sizes: tuple[int, ...]
    kept: tuple[int, ...]
    pairs: int
    patterns: Mapping[str, int]

    @property
    def collision_free(self) -> int:
        return sum(self.patterns.values())


def compatibility(checker, a: Domain, b: Domain) -> np.ndarray:
    """free[i, j]: the robots at value i of `a` and value j of `b` do not collide."""
    return np.array(
        [[not checker.robots_collide(qa, qb) for qb in b.configs] for qa in a.configs], dtype=bool
    ).reshape(len(a), len(b))


def count_operation(task: Task, checker, domains: Mapping[Variable, Domain], k: int):
    """OperationCounts of operation k (single-input operations have one pattern per value)."""
    op = task.sequence[k]
    doms = [domains[Variable(k, a)] for a in op.inputs]
    kept = [
        np.array([lab in kept_labels(task, domains, k, a) for lab in d.labels], dtype=bool)
        for a, d in zip(op.inputs, doms, strict=True)
    ]
    n = len(doms)
    free = {
        (a, b): compatibility(checker, doms[a], doms[b])
        for a, b in itertools.combinations(range(n), 2)
    }
    patterns: dict[str, int] = {}

    def extend(depth: int, allowed: list[np.ndarray], prefix: str) -> None:
        """Count the assignments of inputs depth.. within `allowed` (one mask per input); the
        last two inputs at once, as a product of the pair matrix with their kept masks."""
        if depth == n - 2:
            last = free[depth, depth + 1][np.ix_(allowed[0], allowed[1])].astype(np.int64)
            ka, kb = kept[depth][allowed[0]], kept[depth + 1][allowed[1]]
            for fa, ma in (("c", ka), ("r", ~ka)):
                for fb, mb in (("c", kb), ("r", ~kb)):
                    key = prefix + fa + fb
                    patterns[key] = patterns.get(key, 0) + int(ma @ last @ mb)
            return
        for i in np.nonzero(allowed[0])[0]:
            rest = [allowed[m + 1] & free[depth, depth + 1 + m][i] for m in range(len(allowed) - 1)]
            if all(r.any() for r in rest):
                extend(depth + 1, rest, prefix + ("c" if kept[depth][i] else "r"))

    if n == 1:
        patterns = {f: int((kept[0] == (f == "c")).sum()) for f in "cr"}
    else:
        extend(0, [np.ones(len(d), dtype=bool) for d in doms], "")
    return OperationCounts(
        operation=op.name,
        inputs=tuple(op.inputs),
        sizes=tuple(len(d) for d in doms),
        kept=tuple(int(m.sum()) for m in kept),
        pairs=sum(len(doms[a]) * len(doms[b]) for a, b in free),
        patterns={
            p: c for p, c in sorted(patterns.items(), key=lambda pc: (pc[0].count("r"), pc[0])) if c
        },
    )


def format_counts(counts: OperationCounts) -> str:
    """A few lines: sizes, kept values, pairs checked, and the patterns with their shares."""
    total = counts.collision_free
    lines = [
        f"{counts.operation}: inputs {', '.join(counts.inputs)}",
        f"  values {list(counts.sizes)}, kept {list(counts.kept)}, robot pairs {counts.pairs:,}",
        f"  collision-free assignments {total:,} (c = kept, r = regrasped, inputs in order)",
    ]
    for pattern, n in counts.patterns.items():
        share = f"{100 * n / total:.3f}%" if total else "-"
        lines.append(f"  {pattern}: {n:,} ({share}, {pattern.count('r')} regrasp(s))")
    return "\n".join(lines)


def main(argv=None) -> int:
    from assembly_cell.cell.collision import CollisionChecker
    from assembly_cell.cell.world import World
    from assembly_cell.planners.grasp.domains import DomainCache
    from assembly_cell.scenarios.builtin import builtin_task

    parser = argparse.ArgumentParser(prog="operation_counts", description=__doc__.splitlines()[0])
    parser.add_argument("task", help="a built-in task, e.g. chair")
    parser.add_argument("--op", default=None, help="operation name (default the last)")
    args = parser.parse_args(argv)
    try:
        task = builtin_task(args.task)
        names = [op.name for op in task.sequence if not op.initial]
        name = args.op or names[-1]
        if name not in names:
            raise InputError(f"{args.task} has no assembly operation {name!r}; it has {names}")
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    checker = CollisionChecker(World(task))
    domains = DomainCache().domains(task, checker)
    k = next(i for i, op in enumerate(task.sequence) if op.name == name)
    start = time.perf_counter()
    counts = count_operation(task, checker, domains, k)
    print(format_counts(counts))
    print(f"  counted in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
