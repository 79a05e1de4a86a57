"""The exact planner's master problem: one grasp label per variable, fewest regrasps (CP-SAT).

A link is satisfied exactly when, for its target's label, the source whose assembly holds that
label's part has the same label; so the regrasps of a plan depend only on the labels, and
collisions only decide which label combinations an operation can realise. The master knows
nothing of collisions: it sees them as no-good cuts over (variable, label) pairs added by the
caller, so its optimum is a lower bound on the regrasps of every collision-free plan.

The model is built from `GraspCSP.pairs` and `GraspCSP.groups` alone, so a link with several
targets (several holders) or an operation with any number of variables needs nothing more:
a link counts as satisfied when every target's active constraint holds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ortools.sat.python import cp_model

from assembly_cell.planners.grasp.csp import GraspCSP
from assembly_cell.scenarios.errors import InfeasibleError

Pin = tuple[int, int]
"""(variable index, label code): the variable must realise that label."""


@dataclass(frozen=True)
class MasterSolution:
    """One master solve: labels per variable, the links it counts as satisfied, its objective
    (regrasps), the proven lower bound, and whether CP-SAT proved this objective optimal."""

    labels: tuple[int, ...]
    satisfied: frozenset[int]
    regrasps: int
    bound: int
    optimal: bool


def label_sets(csp: GraspCSP) -> tuple[tuple[int, ...], ...]:
    """Per variable: the distinct label codes of its domain, in ascending order."""
    return tuple(tuple(sorted(set(codes.tolist()))) for codes in csp.codes)


def covering_sources(csp: GraspCSP) -> dict[tuple[int, int, int], int]:
    """(link, target, label code) -> the source whose constraint that target label activates."""
    out: dict[tuple[int, int, int], int] = {}
    for lid, pairs in enumerate(csp.pairs):
        for p in pairs:
            for j in range(csp.domain_size(p.target)):
                if p.covers[j]:
                    out[(lid, p.target, int(csp.codes[p.target][j]))] = p.source
    return out


class Master:
    """The CP-SAT model; `forbid` adds cuts, `solve` re-solves from scratch with a hint."""

    def __init__(self, csp: GraspCSP, *, seed: int = 0, workers: int = 1):
        self.csp, self.seed, self.workers = csp, seed, workers
        self.labels = label_sets(csp)
        self.cover = covering_sources(csp)
        self.targets = tuple(tuple(sorted({p.target for p in pairs})) for pairs in csp.pairs)
        m = cp_model.CpModel()
        self.x = [
            {c: m.NewBoolVar(f"x{k}_{c}") for c in labs} for k, labs in enumerate(self.labels)
        ]
        for xs in self.x:
            m.AddExactlyOne(xs.values())
        self.y = [m.NewBoolVar(f"y{lid}") for lid in range(len(csp.links))]
        for lid, y in enumerate(self.y):
            for t in self.targets[lid]:
                for c, xt in self.x[t].items():
                    s = self.cover.get((lid, t, c))
                    xs = None if s is None else self.x[s].get(c)
                    if xs is None:
                        m.AddBoolOr([y.Not(), xt.Not()])
                    else:
                        m.AddBoolOr([y.Not(), xt.Not(), xs])
        m.Minimize(len(self.y) - sum(self.y))
        self.model = m
        self.cuts = 0
        self._made: set[tuple[Pin, ...]] = set()

    def forbid(self, pins: Iterable[Pin]) -> None:
        """No plan realises all these labels at once (a no-good cut); a cut already made is
        not added again."""
        key = tuple(sorted(set(pins)))
        if key in self._made:
            return
        self._made.add(key)
        self.model.AddBoolOr([self.x[k][c].Not() for k, c in key])
        self.cuts += 1

    def solve(
        self, time_limit: float | None, hint: Sequence[int] | None = None
    ) -> tuple[MasterSolution | None, int]:
        """(the best labelling found or None if the time ran out first, the proven lower
        bound on regrasps); InfeasibleError when the cuts leave no labelling at all."""
        m = self.model
        m.ClearHints()
        if hint is not None:
            for k, c in enumerate(hint):
                for c2, var in self.x[k].items():
                    m.AddHint(var, c2 == c)
        solver = cp_model.CpSolver()
        solver.parameters.num_workers = self.workers
        solver.parameters.random_seed = self.seed
        solver.parameters.cp_model_presolve = False
        if time_limit is not None:
            solver.parameters.max_time_in_seconds = max(time_limit, 0.01)
        status = solver.Solve(m)
        if status == cp_model.INFEASIBLE:
            raise InfeasibleError("the cuts leave no labelling: some operation has no plan")
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return None, max(0, math.ceil(solver.BestObjectiveBound() - 1e-9))
        labels = tuple(
            next(c for c, var in xs.items() if solver.BooleanValue(var)) for xs in self.x
        )
        satisfied = frozenset(lid for lid, y in enumerate(self.y) if solver.BooleanValue(y))
        regrasps = len(self.y) - len(satisfied)
        optimal = status == cp_model.OPTIMAL
        bound = regrasps if optimal else max(0, math.ceil(solver.BestObjectiveBound() - 1e-9))
        return MasterSolution(labels, satisfied, regrasps, bound, optimal), bound

    def pins(self, solution: MasterSolution) -> dict[int, dict[int, int]]:
        """Per operation group index: {variable: label} that the satisfied links rely on (the
        targets' labels and their active sources'); other variables are free."""
        group_of = {k: gi for gi, g in enumerate(self.csp.groups) for k in g}
        out: dict[int, dict[int, int]] = {}
        for lid in solution.satisfied:
            for t in self.targets[lid]:
                c = solution.labels[t]
                for k in (t, self.cover[(lid, t, c)]):
                    out.setdefault(group_of[k], {})[k] = c
        return out
