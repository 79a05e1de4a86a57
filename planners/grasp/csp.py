"""The grasp-planning CSP of the paper (section 3): variables, labelled domains, transfer links.

The data (`GraspCSP`) is frozen and knows nothing about robots: a domain value is an opaque
index whose `Label` says which part and which grasp of that part the configuration realises.
Collision constraints are answered by a caller-supplied predicate; `GraspProblem` pairs the
data with that predicate, memoises it symmetrically and counts the real calls, so every solver
and planner shares one cache.
"""

from __future__ import annotations

import enum
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from assembly_cell.scenarios.errors import InfeasibleError, InputError


@dataclass(frozen=True, order=True)
class Variable:
    """The grasp of input assembly `assembly` in operation number `op` of the task sequence,
    by its holder number `holder` (0 unless the assembly needs several holders, footnote 1
    of the paper; docs/holders.md)."""

    op: int
    assembly: str
    holder: int = 0

    def __repr__(self) -> str:
        extra = f", holder={self.holder}" if self.holder else ""
        return f"Variable(op={self.op}, assembly={self.assembly!r}{extra})"


@dataclass(frozen=True, order=True)
class Label:
    """What a domain value realises: grasp number `grasp` of part `part`."""

    part: str
    grasp: int


CollisionFn = Callable[[Variable, int, Variable, int], bool]
"""collides(var_a, i, var_b, j): do the robots at value i of var_a and value j of var_b collide.
Must be symmetric; it is only ever asked about two variables of the same operation."""


@dataclass(frozen=True)
class Link:
    """The transfer link o -> o' (docs/design.md, "The CSP"): one binary constraint per input of o.

    `target` is o' x^(a_out); `sources` pairs each o x^a with the parts of a. When the value of
    the target grasps a part of a, o x^a must hold the same label; the other constraints of the
    link are vacuous. The inputs partition a_out, so exactly one constraint is active.
    """

    target: Variable
    sources: tuple[tuple[Variable, frozenset[str]], ...]

    @property
    def variables(self) -> tuple[Variable, ...]:
        return (self.target, *(v for v, _ in self.sources))


@dataclass(frozen=True, eq=False)
class TransferPair:
    """One binary constraint t(source, target) of link `link`, on variable indices.

    `covers[j]` says whether value j of the target grasps a part of the source's assembly
    (the constraint is then active and demands equal label codes).
    """

    link: int
    source: int
    target: int
    covers: np.ndarray


def _readonly(values, dtype) -> np.ndarray:
    arr = np.array(values, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class GraspCSP:
    """Variables, their labelled domains and the transfer links of a task sequence.

    `domains[k]` lists the labels of the values of `variables[k]` (value i has label
    domains[k][i]). Collision constraints join every two variables with the same `op`.
    Derived arrays (label and part codes per value, the transfer pairs, the operation groups)
    are computed once here so the solvers' inner loops are integer comparisons.
    """

    variables: tuple[Variable, ...]
    domains: tuple[tuple[Label, ...], ...]
    links: tuple[Link, ...] = ()
    index: Mapping[Variable, int] = field(init=False, repr=False)
    codes: tuple[np.ndarray, ...] = field(init=False, repr=False)
    part_codes: tuple[np.ndarray, ...] = field(init=False, repr=False)
    groups: tuple[tuple[int, ...], ...] = field(init=False, repr=False)
    mates: tuple[tuple[int, ...], ...] = field(init=False, repr=False)
    pairs: tuple[tuple[TransferPair, ...], ...] = field(init=False, repr=False)
    label_codes: Mapping[Label, int] = field(init=False, repr=False)
    all_values: tuple[np.ndarray, ...] = field(init=False, repr=False)

    def __post_init__(self):
        variables = tuple(self.variables)
        domains = tuple(tuple(d) for d in self.domains)
        if len(domains) != len(variables):
            raise InputError(f"{len(variables)} variables but {len(domains)} domains")
        index = {v: k for k, v in enumerate(variables)}
        if len(index) != len(variables):
            raise InputError("variables are not unique")
        label_codes: dict[Label, int] = {}
        part_ids: dict[str, int] = {}
        codes, part_codes = [], []
        for dom in domains:
            for lab in dom:
                if not isinstance(lab, Label):
                    raise InputError(f"domain values must be Label, got {lab!r}")
                label_codes.setdefault(lab, len(label_codes))
                part_ids.setdefault(lab.part, len(part_ids))
            codes.append(_readonly([label_codes[lab] for lab in dom], np.int64))
            part_codes.append(_readonly([part_ids[lab.part] for lab in dom], np.int64))
        by_op: dict[int, list[int]] = {}
        for k, v in enumerate(variables):
            by_op.setdefault(v.op, []).append(k)
        groups = tuple(tuple(g) for _, g in sorted(by_op.items()))
        mates = [()] * len(variables)
        for g in groups:
            for k in g:
                mates[k] = tuple(u for u in g if u != k)
        pairs = []
        for lid, link in enumerate(self.links):
            pairs.append(self._link_pairs(lid, link, index, domains))
        object.__setattr__(self, "variables", variables)
        object.__setattr__(self, "domains", domains)
        object.__setattr__(self, "links", tuple(self.links))
        object.__setattr__(self, "index", index)
        object.__setattr__(self, "codes", tuple(codes))
        object.__setattr__(self, "part_codes", tuple(part_codes))
        object.__setattr__(self, "groups", groups)
        object.__setattr__(self, "mates", tuple(mates))
        object.__setattr__(self, "pairs", tuple(pairs))
        object.__setattr__(self, "label_codes", label_codes)
        object.__setattr__(
            self, "all_values", tuple(_readonly(np.arange(len(d)), np.intp) for d in domains)
        )

    @staticmethod
    def _link_pairs(lid, link, index, domains) -> tuple[TransferPair, ...]:
        for v in link.variables:
            if v not in index:
                raise InputError(f"link {lid} names unknown variable {v}")
        t = index[link.target]
        target_parts = np.array([lab.part for lab in domains[t]], dtype=object)
        covered = np.zeros(len(target_parts), dtype=int)
        out = []
        for var, parts in link.sources:
            s = index[var]
            if var.op == link.target.op:
                raise InputError(f"link {lid} joins two variables of operation {var.op}")
            covers = np.array([p in parts for p in target_parts], dtype=bool)
            covered += covers
            out.append(TransferPair(lid, s, t, _readonly(covers, bool)))
        if np.any(covered != 1):
            j = int(np.flatnonzero(covered != 1)[0])
            raise InputError(
                f"link {lid}: value {j} of {link.target} grasps part {target_parts[j]!r}, "
                f"which {int(covered[j])} of the link's inputs contain (must be exactly one)"
            )
        return tuple(out)

    @classmethod
    def from_sequence(
        cls,
        operations: Sequence[tuple[Sequence[str], str]],
        parts_of: Callable[[str], Iterable[str]],
        domains: Mapping[Variable, Sequence[Label]],
        holders: Mapping[tuple[int, str], int] | None = None,
    ) -> GraspCSP:
        """Build the CSP of a task sequence: operations[k] = (input assemblies, output).

        One variable per (k, input, holder), `holders[(k, input)]` holders (default 1); a link
        k -> k' per holder of the output at k' whenever the output of k is an input of k'.
        Holder h at k' takes over from holder min(h, n - 1) of each input of k (n its
        holders), so the inputs still partition the parts. `parts_of(assembly)` names the
        parts of an assembly (a part is its own assembly); `domains` gives every variable's
        labels, in the order of its values.
        """
        holders = holders or {}

        def count(k: int, a: str) -> int:
            return int(holders.get((k, a), 1))

        variables = [
            Variable(k, a, h)
            for k, (inputs, _) in enumerate(operations)
            for a in inputs
            for h in range(count(k, a))
        ]
        missing = [v for v in variables if v not in domains]
        if missing:
            raise InputError(f"no domain for {len(missing)} variables, e.g. {missing[0]}")
        made_by: dict[str, int] = {}
        links = []
        for k, (inputs, output) in enumerate(operations):
            for a in inputs:
                if a in made_by:
                    o = made_by.pop(a)
                    src_inputs = operations[o][0]
                    for h in range(count(k, a)):
                        sources = tuple(
                            (Variable(o, b, min(h, count(o, b) - 1)), frozenset(parts_of(b)))
                            for b in src_inputs
                        )
                        links.append(Link(Variable(k, a, h), sources))
            made_by[output] = k
        for v in variables:
            parts = set(parts_of(v.assembly))
            bad = [lab for lab in domains[v] if lab.part not in parts]
            if bad:
                raise InputError(f"{v}: label {bad[0]} grasps a part not in {v.assembly!r}")
        return cls(tuple(variables), tuple(tuple(domains[v]) for v in variables), tuple(links))

    def domain_size(self, k: int) -> int:
        return len(self.domains[k])

    def link_variables(self, links: Iterable[int]) -> frozenset[int]:
        """Variable indices touched by the given links."""
        return frozenset(k for lid in links for p in self.pairs[lid] for k in (p.source, p.target))

    def link_satisfied(self, lid: int, assignment: Sequence[int]) -> bool:
        """Does the assignment satisfy the active constraint of link `lid` (a direct transfer)."""
        for p in self.pairs[lid]:
            j = assignment[p.target]
            if p.covers[j]:
                return self.codes[p.source][assignment[p.source]] == self.codes[p.target][j]
        return False

    def satisfied_links(self, assignment: Sequence[int]) -> frozenset[int]:
        return frozenset(
            lid for lid in range(len(self.links)) if self.link_satisfied(lid, assignment)
        )

    def regrasps(self, assignment: Sequence[int]) -> int:
        """Links whose active constraint the assignment violates: each needs a regrasp."""
        return len(self.links) - len(self.satisfied_links(assignment))

    def neighbourhood(self, seeds: Iterable[int], radius: int, links: Iterable[int]) -> frozenset:
        """Variables within `radius` edges of `seeds` (collision edges, edges of `links`)."""
        return self.neighbourhood_layers(seeds, links, radius)[-1]

    def neighbourhood_layers(
        self, seeds: Iterable[int], links: Iterable[int], max_radius: int | None = None
    ) -> list[frozenset[int]]:
        """BFS balls of radius 0, 1, ... around `seeds`, until saturated (or `max_radius`)."""
        adj: dict[int, set[int]] = {}
        for lid in links:
            for p in self.pairs[lid]:
                adj.setdefault(p.source, set()).add(p.target)
                adj.setdefault(p.target, set()).add(p.source)
        seen = set(seeds)
        layers = [frozenset(seen)]
        frontier = deque(seen)
        radius = 0
        while frontier and (max_radius is None or radius < max_radius):
            nxt = []
            for k in frontier:
                for u in (*self.mates[k], *adj.get(k, ())):
                    if u not in seen:
                        seen.add(u)
                        nxt.append(u)
            if not nxt:
                break
            radius += 1
            layers.append(frozenset(seen))
            frontier = deque(nxt)
        return layers


ExclusionFn = Callable[[Variable, int, Variable, Label], bool]
"""excludes(var_a, i, var_b, label_b): True only if value i of var_a collides with every value
of var_b that has label_b (decided without those values, e.g. a holder's arm that cannot bear
its share of the load beside a partner with that grasp); asked of two variables of one
operation."""


class DeadlineExceeded(Exception):
    """Raised inside a search when its deadline passes; solvers turn it into an outcome."""


class GraspProblem:
    """A `GraspCSP` with its collision predicate, memoised (symmetric) and counted.

    `collides(a, i, b, j)` takes variable indices; a real callback call happens only on a memo
    miss, and then only if `deadline` (time.monotonic seconds) has not passed.
    """

    def __init__(self, csp: GraspCSP, collides: CollisionFn, excludes: ExclusionFn | None = None):
        self.csp = csp
        self._callback = collides
        self._excludes = excludes
        self._labels = sorted(csp.label_codes, key=csp.label_codes.__getitem__)
        self._memo: dict[tuple[int, int, int, int], bool] = {}
        self.collision_checks = 0

    def excluded(self, a: int, i: int, b: int, cb: int) -> bool:
        """Whether value i of variable a collides with every value of variable b whose label
        code is cb, decided by i and that label alone (the problem's `excludes`; False when it
        has none): a shortcut for searches over labels, never a constraint of its own."""
        if self._excludes is None:
            return False
        va, vb = self.csp.variables[a], self.csp.variables[b]
        return bool(self._excludes(va, i, vb, self._labels[cb]))

    def collides(self, a: int, i: int, b: int, j: int, deadline: float | None = None) -> bool:
        key = (a, i, b, j) if a < b else (b, j, a, i)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        if deadline is not None and time.monotonic() > deadline:
            raise DeadlineExceeded
        va, vb = self.csp.variables[key[0]], self.csp.variables[key[2]]
        result = bool(self._callback(va, key[1], vb, key[3]))
        self.collision_checks += 1
        self._memo[key] = result
        return result

    def violations(
        self, assignment: Sequence[int], imposed: Iterable[int] = (), fresh: bool = False
    ) -> list[str]:
        """Every violated collision constraint and imposed link, described; [] when valid.

        With `fresh`, collisions are asked of the callback again instead of the memo.
        """
        csp = self.csp
        out = []
        for g in csp.groups:
            for x, a in enumerate(g):
                for b in g[x + 1 :]:
                    i, j = int(assignment[a]), int(assignment[b])
                    if fresh:
                        hit = bool(self._callback(csp.variables[a], i, csp.variables[b], j))
                    else:
                        hit = self.collides(a, i, b, j)
                    if hit:
                        out.append(f"collision {csp.variables[a]}={i} {csp.variables[b]}={j}")
        for lid in imposed:
            if not csp.link_satisfied(lid, assignment):
                out.append(f"link {lid} ({csp.links[lid].target}) not satisfied")
        return out


class Stop(enum.Enum):
    """Why a grasp planner stopped."""

    COMPLETE = "complete"  # naive: solved; anytime: every link imposed (zero regrasps)
    EXHAUSTED = "exhausted"  # anytime: every combination and neighbourhood tried
    PATIENCE = "patience"  # anytime: no improvement for `patience` seconds
    TIME_LIMIT = "time_limit"
    INTERRUPTED = "interrupted"  # KeyboardInterrupt, best plan kept
    INFEASIBLE = "infeasible"  # some operation has no collision-free assignment


@dataclass(frozen=True)
class GraspPlan:
    """A grasp planner's answer: the best assignment found (None if none) and how it went.

    `assignment[k]` is the value index of `csp.variables[k]`. `imposed` are the links the last
    successful search imposed; `transfers` the links the assignment satisfies (imposed or not,
    each a direct transfer); regrasps = number of links - len(transfers). Times are seconds
    from the planner's start; `profile` lists (seconds, regrasps) at every new best plan.
    """

    planner: str
    stop: Stop
    assignment: tuple[int, ...] | None
    imposed: frozenset[int]
    transfers: frozenset[int]
    regrasps: int | None
    first_solution_s: float | None
    best_solution_s: float | None
    elapsed_s: float
    profile: tuple[tuple[float, int], ...]
    collision_checks: int
    message: str = ""

    @property
    def found(self) -> bool:
        return self.assignment is not None

    @property
    def timed_out(self) -> bool:
        return self.stop is Stop.TIME_LIMIT

    def require(self) -> tuple[int, ...]:
        """The assignment, or InfeasibleError saying why there is none."""
        if self.assignment is None:
            raise InfeasibleError(
                self.message or f"{self.planner} planner found no grasp plan ({self.stop.value})"
            )
        return self.assignment
