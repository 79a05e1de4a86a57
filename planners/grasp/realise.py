"""The exact planner's subproblem: can one operation realise some variables' grasp labels?

Complete search (minimum remaining values, forward checking) over the MuJoCo-checked domain
values of the operation's variables, those with a pinned label restricted to the values that
realise it; answers are memoised per (variables searched, pins), collisions by the
`GraspProblem`'s memo, and a query that an earlier solution or no-good settles is not searched.
An unrealisable set of pins is shrunk to a small conflict (pairs first, then a deletion
filter), which the master turns into a cut; `repair` keeps as many pins as it can, which makes
a collision-free incumbent of any master labelling.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

from assembly_cell.planners.grasp.csp import GraspProblem
from assembly_cell.scenarios.errors import InfeasibleError

_UNKNOWN = object()
PAIR_TABLE_MAX = 20_000
"""Pair tables are made for two variables with at most this many pairs of labels. Past it a
table costs more than the cuts it saves: grid-3x3's two holders have 334 to 409 labels and
about 4,500 values each (110,000 to 170,000 pairs of labels, and an arm check per value and
partner label), where stairs-25's have at most 98 labels (9,604 pairs)."""
Pins = Mapping[int, int]
"""{variable index: label code} the variable's value must realise."""


class Realiser:
    """Label realisability per operation, memoised; `searches` counts the searches run."""

    def __init__(self, problem: GraspProblem):
        self.problem = problem
        csp = problem.csp
        self.by_label: list[dict[int, list[int]]] = []
        for codes in csp.codes:
            table: dict[int, list[int]] = {}
            for i, c in enumerate(codes.tolist()):
                table.setdefault(c, []).append(i)
            self.by_label.append(table)
        self._memo: dict[tuple, tuple[int, ...] | None] = {}
        self._witnesses: dict[tuple[int, ...], list[tuple[int, ...]]] = {}
        self._nogoods: dict[tuple[int, ...], list[frozenset]] = {}
        self._tables: dict[tuple[int, int], frozenset] = {}
        self.searches = 0

    def realise(
        self, scope: Sequence[int], pins: Pins, deadline: float | None = None
    ) -> dict[int, int] | None:
        """Collision-free values {variable: value} of the variables in `scope` with every
        pinned variable (all in `scope`) at a value of its label, or None if none exist."""
        order = tuple(sorted(scope))
        key = (order, frozenset(pins.items()))
        values = self._memo.get(key, _UNKNOWN)
        if values is _UNKNOWN:
            values = self._known(order, pins, key[1])
        if values is _UNKNOWN:
            self.searches += 1
            csp = self.problem.csp
            candidates = {
                k: list(self.by_label[k].get(pins[k], ()))
                if k in pins
                else csp.all_values[k].tolist()
                for k in order
            }
            found = _search(self.problem, candidates, deadline)
            if found is None:
                values = None
                self._nogoods.setdefault(order, []).append(key[1])
            else:
                values = tuple(found[k] for k in order)
                self._witnesses.setdefault(order, []).append(values)
        self._memo[key] = values
        return None if values is None else dict(zip(order, values, strict=True))

    def _known(self, order: tuple[int, ...], pins: Pins, items: frozenset):
        """An earlier answer that settles this query without a search: a solution found for
        the same variables that happens to realise the pins, None if a known unrealisable set
        of pins is among them, else _UNKNOWN (search)."""
        codes = self.problem.csp.codes
        for w in self._witnesses.get(order, ()):
            if all(codes[k][w[order.index(k)]] == c for k, c in pins.items()):
                return w
        if any(ng <= items for ng in self._nogoods.get(order, ())):
            return None
        return _UNKNOWN

    def conflicts(
        self, group: Sequence[int], pins: Pins, deadline: float | None = None
    ) -> list[dict[int, int]]:
        """Small subsets of `pins` that no assignment of `group` realises (`pins` itself must
        be unrealisable): every pinned pair unrealisable on its own two variables (or one of
        its pins, if that alone is), else one set shrunk by a deletion filter. The filter drops
        a pin together with its variable when the rest stays unrealisable on fewer variables
        (a relaxation: cheaper searches, and a cut valid for the whole operation), else the pin
        alone, else keeps it."""
        cores = set()
        for a, b in itertools.combinations(sorted(pins), 2):
            pair = {a: pins[a], b: pins[b]}
            if self.realise((a, b), pair, deadline) is None:
                alone = [k for k in pair if self.realise((a, b), {k: pins[k]}, deadline) is None]
                cores.add(frozenset({alone[0]: pins[alone[0]]}.items() if alone else pair.items()))
        if cores:
            return [dict(c) for c in sorted(cores, key=sorted)]
        core = dict(pins)
        scope = set(group)
        for k in sorted(pins):
            if len(core) == 1:
                break
            rest = {u: c for u, c in core.items() if u != k}
            if self.realise(tuple(scope - {k}), rest, deadline) is None:
                scope.discard(k)
                core = rest
            elif self.realise(tuple(scope), rest, deadline) is None:
                core = rest
        return [core]

    def tabled(self, a: int, b: int) -> bool:
        """Whether variables a and b are small enough for a pair table (`PAIR_TABLE_MAX`)."""
        return len(self.by_label[a]) * len(self.by_label[b]) <= PAIR_TABLE_MAX

    def pair_table(self, a: int, b: int, deadline: float | None = None) -> frozenset:
        """Every pair of labels of variables a and b (of one operation) that no two values
        realise together, as {(a, label), (b, label)}, computed once per pair of variables:
        where one labelled pair conflicts its neighbours in the label table usually do too
        (two holders' grasps that cannot bear the load together), and the master learns them
        all at once instead of one per solve. Values the problem excludes against the other
        label (`GraspProblem.excluded`) are left out of the value pairs searched."""
        key = (a, b) if a < b else (b, a)
        if key not in self._tables:
            a, b = key
            collides, excluded = self.problem.collides, self.problem.excluded
            out = set()
            for ca, xs in self.by_label[a].items():
                for cb, ys in self.by_label[b].items():
                    xs_left = [i for i in xs if not excluded(a, i, b, cb)]
                    ys_left = [j for j in ys if not excluded(b, j, a, ca)] if xs_left else []
                    if all(collides(a, i, b, j, deadline) for i in xs_left for j in ys_left):
                        out.add(frozenset({(a, ca), (b, cb)}))
            self._tables[key] = frozenset(out)
        return self._tables[key]

    def repair(
        self, group: Sequence[int], pins: Pins, deadline: float | None = None
    ) -> tuple[dict[int, int], dict[int, int]]:
        """(values of `group`, the pins they keep): pins added greedily in variable order,
        each kept if the group can still realise every pin kept so far."""
        kept: dict[int, int] = {}
        values = self.realise(group, kept, deadline)
        if values is None:
            raise InfeasibleError(
                f"operation of variables {tuple(group)} has no collision-free values"
            )
        for k in sorted(pins):
            trial = {**kept, k: pins[k]}
            found = self.realise(group, trial, deadline)
            if found is not None:
                kept, values = trial, found
        return values, kept


def _search(problem: GraspProblem, candidates: dict[int, list[int]], deadline) -> dict | None:
    """Backtracking with minimum remaining values and forward checking on one operation (its
    variables are pairwise collision-constrained); raises DeadlineExceeded past `deadline`."""
    if any(not c for c in candidates.values()):
        return None
    collides = problem.collides

    def solve(doms: dict[int, list[int]], chosen: dict[int, int]) -> dict[int, int] | None:
        if not doms:
            return chosen
        v = min(doms, key=lambda u: (len(doms[u]), u))
        others = {u: d for u, d in doms.items() if u != v}
        for i in doms[v]:
            pruned = {}
            for u, d in others.items():
                keep = [j for j in d if not collides(v, i, u, j, deadline)]
                if not keep:
                    break
                pruned[u] = keep
            else:
                found = solve(pruned, {**chosen, v: i})
                if found is not None:
                    return found
        return None

    return solve({k: list(v) for k, v in candidates.items()}, {})
