"""Algorithm 2 of the paper: a regrasp planned as a chain of multi-robot hand-offs.

All hand-offs happen with the assembly held at one hand-off pose, so every step draws from
one hand-off domain Q (value indices with labels). For steps = 0, 1, ..., max_steps: hand-off
i has variables giver_i and taker_i with a collision constraint c(giver_i, taker_i); for
i > 0 the transfer constraint t(taker_{i-1}, giver_i) (same part, same grasp) says the taker
of one hand-off is the giver of the next; D(giver_0) = Q_initial, D(taker_last) = Q_goal, the
rest Q. The CSP is solved by the complete backtracking search of `planners.search`; with
intermediate hand-offs, on the values that arc consistency along the chain keeps
(`consistent_layers`: the CSP is a path, so this is exact, and a number of steps without any
chain is proven in one pass over the pairs instead of an exponential enumeration). The values
an intermediate robot may take can be narrowed to a subset of the domain (`q_any`), e.g. when
Q_initial holds values no robot may hold alone.

Two grippers on the same grasp of the same part would occupy the same pose, so values with
equal labels are taken to collide without asking the callback (`same_grasp_collides`); every
other pair is the callback's to answer.
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass

from assembly_cell.planners.grasp.csp import (
    DeadlineExceeded,
    GraspCSP,
    GraspProblem,
    Label,
    Link,
    Variable,
)
from assembly_cell.planners.grasp.search import SearchOutcome, backtrack
from assembly_cell.scenarios.errors import InputError

HandoffCollisionFn = Callable[[int, int], bool]
"""collides(a, b): do a giver at hand-off value a and a taker at value b collide (symmetric)."""


class RegraspOutcome(enum.Enum):
    SOLVED = "solved"
    NO_SOLUTION = "no_solution"  # none with up to max_steps intermediate hand-offs
    TIMED_OUT = "timed_out"


@dataclass(frozen=True)
class Handoff:
    """One hand-off: the giver at hand-off value `giver` passes to the taker at `taker`."""

    giver: int
    taker: int


@dataclass(frozen=True)
class RegraspPlan:
    """Algorithm 2's answer: the chain of hand-offs (empty unless SOLVED) and its cost."""

    outcome: RegraspOutcome
    handoffs: tuple[Handoff, ...]
    elapsed_s: float
    collision_checks: int

    @property
    def solved(self) -> bool:
        return self.outcome is RegraspOutcome.SOLVED

    @property
    def intermediate_steps(self) -> int:
        return max(len(self.handoffs) - 1, 0)


def plan_regrasp(
    q_initial: Collection[int],
    q_goal: Collection[int],
    labels: Sequence[Label],
    collides: HandoffCollisionFn,
    *,
    max_steps: int = 3,
    time_limit: float | None = None,
    same_grasp_collides: bool = True,
    q_any: Collection[int] | None = None,
) -> RegraspPlan:
    """Algorithm 2 over the hand-off domain Q = range(len(labels)).

    `q_initial`: values whose grasp is one the former operation used; `q_goal`: values with
    the grasp the latter operation requires; `q_any`: the values of the intermediate givers
    and takers (default all of Q). Tries 0, 1, ..., `max_steps` intermediate hand-offs and
    returns the first chain found.
    """
    start = time.monotonic()
    deadline = None if time_limit is None else start + time_limit
    n_q = len(labels)
    q_initial, q_goal = sorted(set(q_initial)), sorted(set(q_goal))
    everything = list(range(n_q)) if q_any is None else sorted(set(q_any))
    for q in (*q_initial, *q_goal, *everything):
        if not 0 <= q < n_q:
            raise InputError(f"hand-off value {q} out of range 0..{n_q - 1}")
    memo: dict[tuple[int, int], bool] = {}
    checks = 0

    def pair_collides(a: int, b: int) -> bool:
        nonlocal checks
        key = (a, b) if a <= b else (b, a)
        hit = memo.get(key)
        if hit is None:
            if same_grasp_collides and labels[a] == labels[b]:
                hit = True
            else:
                hit = bool(collides(key[0], key[1]))
                checks += 1
            memo[key] = hit
        return hit

    def done(outcome, handoffs=()):
        return RegraspPlan(outcome, tuple(handoffs), time.monotonic() - start, checks)

    if not q_initial or not q_goal:
        return done(RegraspOutcome.NO_SOLUTION)
    all_parts = frozenset(lab.part for lab in labels)
    for steps in range(max_steps + 1):
        if steps == 0:
            layers = [(q_initial, q_goal)]
        else:
            try:
                layers = consistent_layers(
                    q_initial, q_goal, everything, labels, steps, pair_collides, deadline
                )
            except DeadlineExceeded:
                return done(RegraspOutcome.TIMED_OUT)
            if layers is None:
                continue
        variables, value_sets, links = [], [], []
        for i in range(steps + 1):
            giver, taker = Variable(i, "giver"), Variable(i, "taker")
            variables += [giver, taker]
            value_sets += layers[i]
            if i > 0:
                links.append(Link(giver, ((Variable(i - 1, "taker"), all_parts),)))
        csp = GraspCSP(
            tuple(variables), tuple(tuple(labels[q] for q in vs) for vs in value_sets), links
        )
        position = {v: vs for v, vs in zip(variables, value_sets, strict=True)}

        def callback(va, i, vb, j, position=position):
            return pair_collides(position[va][i], position[vb][j])

        res = backtrack(GraspProblem(csp, callback), imposed=range(len(links)), deadline=deadline)
        if res.outcome is SearchOutcome.TIMED_OUT:
            return done(RegraspOutcome.TIMED_OUT)
        if res.solved:
            a = res.assignment
            chain = [
                Handoff(value_sets[2 * i][a[2 * i]], value_sets[2 * i + 1][a[2 * i + 1]])
                for i in range(steps + 1)
            ]
            return done(RegraspOutcome.SOLVED, chain)
    return done(RegraspOutcome.NO_SOLUTION)


def consistent_layers(
    q_initial: Sequence[int],
    q_goal: Sequence[int],
    everything: Sequence[int],
    labels: Sequence[Label],
    steps: int,
    pair_collides: HandoffCollisionFn,
    deadline: float | None = None,
) -> list[tuple[list[int], list[int]]] | None:
    """Per hand-off i of a chain of `steps` + 1: the giver and taker values that lie on some
    chain, or None when no chain exists (DeadlineExceeded when `deadline` passes).

    The chain CSP is a path (giver_i - taker_i by collision, taker_i - giver_i+1 by label), so
    arc consistency forward then backward along it is exact: a value survives iff some chain
    goes through it, with at most one pass over the pairs of each hand-off. Backtracking on
    the full domains, with forward checking one variable ahead, instead enumerates the
    combinations of the early hand-offs before it learns that the last taker is out of
    reach: with a few hundred values and no chain of that length it does not finish."""

    def check() -> None:
        if deadline is not None and time.monotonic() > deadline:
            raise DeadlineExceeded

    givers: list[list[int]] = []
    takers: list[list[int]] = []
    giving = list(q_initial)
    for i in range(steps + 1):
        candidates = q_goal if i == steps else everything
        reached = []
        for b in candidates:
            check()
            if any(not pair_collides(a, b) for a in giving):
                reached.append(b)
        if not reached:
            return None
        givers.append(giving)
        takers.append(reached)
        held = {labels[b] for b in reached}
        giving = [q for q in everything if labels[q] in held]
    for i in range(steps, -1, -1):
        if i < steps:
            needed = {labels[a] for a in givers[i + 1]}
            takers[i] = [b for b in takers[i] if labels[b] in needed]
        check()
        givers[i] = [a for a in givers[i] if any(not pair_collides(a, b) for b in takers[i])]
        if not givers[i] or not takers[i]:
            return None
    return list(zip(givers, takers, strict=True))


def regrasp_endpoints(
    csp: GraspCSP, assignment: Sequence[int], link: int
) -> tuple[frozenset[Label], Label]:
    """For a link an assignment does not satisfy: (grasps the former operation used, the
    grasp the latter requires) — select Q_initial and Q_goal from the hand-off domain."""
    pairs = csp.pairs[link]
    initial = frozenset(csp.domains[p.source][assignment[p.source]] for p in pairs)
    t = pairs[0].target
    return initial, csp.domains[t][assignment[t]]


def endpoint_values(
    labels: Sequence[Label], initial: Collection[Label], goal: Label
) -> tuple[list[int], list[int]]:
    """Q_initial and Q_goal as value indices of a hand-off domain with these labels."""
    q_initial = [q for q, lab in enumerate(labels) if lab in initial]
    q_goal = [q for q, lab in enumerate(labels) if lab == goal]
    return q_initial, q_goal


@dataclass(frozen=True)
class SwapStep:
    """One holder swap: the robots `leaving` let go one at a time and leave, then robot
    `taker` grasps while the others hold, then `giver` lets go (all values)."""

    giver: int
    taker: int
    leaving: tuple[int, ...] = ()


@dataclass(frozen=True)
class HolderSwap:
    """Algorithm 2 for several holders: the swaps in order and the holders after every grasp
    and every release (each set able to hold the assembly, none empty)."""

    outcome: RegraspOutcome
    steps: tuple[SwapStep, ...]
    holders: tuple[frozenset[int], ...]
    elapsed_s: float
    collision_checks: int

    @property
    def solved(self) -> bool:
        return self.outcome is RegraspOutcome.SOLVED


def plan_holder_swap(
    initial: Collection[int],
    kept: Collection[int],
    takers: Sequence[Sequence[int]],
    can_hold: Callable[[frozenset[int]], bool],
    collides: HandoffCollisionFn,
    *,
    spares: Sequence[int] = (),
    max_spares: int = 2,
    tries: int = 8,
) -> HolderSwap:
    """Swap the holders of an assembly one at a time while the others keep holding.

    `initial`: the values holding it now; `kept`: those of them that hold on to the end;
    `takers[g]`: the values that may take goal grasp g, taken in order g = 0, 1, ...;
    `spares`: values that may hold for a while in between (the paper's intermediate
    hand-offs; at most `max_spares`). A step: some holders that are not to stay let go one
    at a time and leave (`leaving`), a robot clear of every robot still there (`collides`
    false) grasps (`taker`: the next goal taker or a spare), and a holder not to stay lets
    go (`giver`); when every goal grasp is held the other holders let go, one at a time.
    Every set of holders on the way must hold the assembly (`can_hold`), so it is never free.
    Depth-first over the first `tries` clear candidates per step, every giver and every
    leaving robot; the first swap found is returned."""
    start = time.monotonic()
    initial, kept = frozenset(initial), frozenset(kept)
    checks = 0
    memo: dict[tuple[int, int], bool] = {}
    dead: set[tuple[int, int, frozenset[int]]] = set()
    holds: dict[frozenset[int], bool] = {}

    def holding(members: frozenset[int]) -> bool:
        """can_hold, asked once per set (the search meets the same sets again)."""
        if members not in holds:
            holds[members] = bool(can_hold(members))
        return holds[members]

    def clash(a: int, b: int) -> bool:
        nonlocal checks
        key = (a, b) if a <= b else (b, a)
        if key not in memo:
            checks += 1
            memo[key] = bool(collides(*key))
        return memo[key]

    def release_rest(holders: frozenset[int], stay: frozenset[int], trail: list):
        rest = sorted(holders - stay)
        if not rest:
            return trail
        for r in rest:
            after = holders - {r}
            if holding(after):
                out = release_rest(after, stay, [*trail, after])
                if out is not None:
                    return out
        return None

    def clear(pool, holders):
        present = sorted(holders)
        return [t for t in pool if t not in holders and not any(clash(t, p) for p in present)][
            :tries
        ]

    def search(g, used, holders, stay, leaving, steps, trail):
        if (g, used, holders) in dead:
            return None
        if g == len(takers):
            out = release_rest(holders, stay, trail)
            return None if out is None else (steps, out)
        options = [(t, True) for t in clear(takers[g], holders)]
        if used < max_spares:
            options += [(t, False) for t in clear(spares, holders)]
        for t, goal in options:
            grasped = holders | {t}
            if not holding(grasped):
                continue
            for giver in sorted(holders - stay):
                after = grasped - {giver}
                if holding(after):
                    found = search(
                        g + goal,
                        used + (not goal),
                        after,
                        stay | {t} if goal else stay,
                        (),
                        [*steps, SwapStep(giver, t, leaving)],
                        [*trail, grasped, after],
                    )
                    if found is not None:
                        return found
        for r in sorted(holders - stay):
            after = holders - {r}
            if after and holding(after):
                found = search(g, used, after, stay, (*leaving, r), steps, [*trail, after])
                if found is not None:
                    return found
        dead.add((g, used, holders))
        return None

    found = None
    if initial and holding(initial):
        found = search(0, 0, initial, kept, (), [], [initial])
    elapsed = time.monotonic() - start
    if found is None:
        return HolderSwap(RegraspOutcome.NO_SOLUTION, (), (), elapsed, checks)
    steps, trail = found
    return HolderSwap(RegraspOutcome.SOLVED, tuple(steps), tuple(trail), elapsed, checks)
