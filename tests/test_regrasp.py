"""Algorithm 2: hand-off chains that hold the right grasps and never collide."""

import time

import pytest

from assembly_cell.planners.grasp.csp import GraspProblem, Label
from assembly_cell.planners.grasp.regrasp import (
    RegraspOutcome,
    consistent_layers,
    endpoint_values,
    plan_regrasp,
    regrasp_endpoints,
)
from assembly_cell.planners.grasp.search import backtrack
from assembly_cell.planners.grasp.synthetic import random_problem
from assembly_cell.scenarios.errors import InputError

# Hand-off domain: two configurations for each of grasps 0..3 of part "a".
LABELS = [Label("a", g) for g in range(4) for _ in range(2)]


def _grasp(q):
    return LABELS[q].grasp


def _check_chain(plan, q_initial, q_goal, collides):
    assert plan.solved
    chain = plan.handoffs
    assert chain[0].giver in q_initial
    assert chain[-1].taker in q_goal
    for h in chain:
        assert not collides(h.giver, h.taker)
        assert LABELS[h.giver] != LABELS[h.taker]
    for before, after in zip(chain, chain[1:], strict=False):
        assert LABELS[before.taker] == LABELS[after.giver]


def test_direct_handoff_when_one_exists():
    q_initial, q_goal = endpoint_values(LABELS, {Label("a", 0)}, Label("a", 3))
    assert (q_initial, q_goal) == ([0, 1], [6, 7])

    def collides(a, b):
        return {a, b} == {0, 6}

    plan = plan_regrasp(q_initial, q_goal, LABELS, collides)
    _check_chain(plan, q_initial, q_goal, collides)
    assert plan.intermediate_steps == 0
    assert len(plan.handoffs) == 1
    assert plan.collision_checks >= 1


def test_intermediate_handoff_when_the_direct_one_is_impossible():
    """Grasps 0 and 3 are too close for two grippers; grasp 2 is compatible with both."""

    def collides(a, b):
        ga, gb = _grasp(a), _grasp(b)
        return {ga, gb} == {0, 3} or 1 in (ga, gb)

    q_initial, q_goal = [0, 1], [6, 7]
    plan = plan_regrasp(q_initial, q_goal, LABELS, collides)
    _check_chain(plan, q_initial, q_goal, collides)
    assert plan.intermediate_steps == 1
    assert _grasp(plan.handoffs[0].taker) == 2
    assert _grasp(plan.handoffs[1].giver) == 2


def test_identical_grasps_are_never_asked_of_the_callback():
    asked = []

    def collides(a, b):
        asked.append((a, b))
        assert LABELS[a] != LABELS[b]
        return True

    plan = plan_regrasp([0, 1], [0, 1], LABELS, collides, max_steps=1)
    assert plan.outcome is RegraspOutcome.NO_SOLUTION
    assert plan.handoffs == ()
    assert len(asked) == plan.collision_checks == len(set(asked))


def test_no_solution_within_max_steps():
    plan = plan_regrasp([0], [7], LABELS, lambda a, b: True, max_steps=2)
    assert plan.outcome is RegraspOutcome.NO_SOLUTION and not plan.solved


def test_time_limit():
    labels = [Label("a", g) for g in range(40) for _ in range(3)]

    def slow(a, b):
        time.sleep(0.01)
        return True

    t0 = time.monotonic()
    plan = plan_regrasp([0, 1, 2], [117, 118, 119], labels, slow, max_steps=5, time_limit=0.2)
    assert plan.outcome is RegraspOutcome.TIMED_OUT
    assert time.monotonic() - t0 < 0.2 + 0.5


def test_out_of_range_value_rejected():
    with pytest.raises(InputError, match="out of range"):
        plan_regrasp([0], [99], LABELS, lambda a, b: False)


def test_endpoints_of_an_unsatisfied_link():
    ops = [(("p0",), "p0"), (("p1",), "p1"), (("p0", "p1"), "a")]
    parts = {"p0": ("p0",), "p1": ("p1",), "a": ("p0", "p1")}
    sp = random_problem(ops, parts.__getitem__, values=4, grasps=3, seed=3)
    csp = sp.csp
    a = backtrack(GraspProblem(csp, sp.collides)).assignment
    initial, goal = regrasp_endpoints(csp, a, 0)
    assert initial == {csp.domains[0][a[0]]}
    assert goal == csp.domains[2][a[2]]


def test_intermediate_values_can_be_narrowed():
    """With grasp 2 the only way between grasps 0 and 3, leaving its values out of `q_any`
    leaves no chain; a first giver outside `q_any` may still start one."""

    def collides(a, b):
        ga, gb = _grasp(a), _grasp(b)
        return {ga, gb} == {0, 3} or 1 in (ga, gb)

    without_2 = [q for q in range(len(LABELS)) if _grasp(q) != 2]
    plan = plan_regrasp([0, 1], [6, 7], LABELS, collides, q_any=without_2)
    assert plan.outcome is RegraspOutcome.NO_SOLUTION
    only_2 = [4, 5]
    plan = plan_regrasp([0, 1], [6, 7], LABELS, collides, q_any=only_2)
    _check_chain(plan, [0, 1], [6, 7], collides)
    assert plan.handoffs[0].taker in only_2 and plan.handoffs[0].giver not in only_2
    with pytest.raises(InputError, match="out of range"):
        plan_regrasp([0], [7], LABELS, collides, q_any=[99])


def test_a_long_chain_is_found_where_shorter_ones_are_proven_impossible_quickly():
    """Grasps 0..11, eight values each, only consecutive grasps compatible: the shortest chain
    from grasp 0 to grasp 11 has 11 hand-offs (10 intermediate, through grasps 1..10 in
    order), and none of 1..10 hand-offs exists. Backtracking over these domains enumerates
    8 values per hand-off before each proof; the consistent layers prove each in one pass."""
    labels = [Label("a", g) for g in range(12) for _ in range(8)]
    asked = set()

    def collides(a, b):
        asked.add((a, b))
        return abs(labels[a].grasp - labels[b].grasp) != 1

    start, goal = list(range(8)), list(range(88, 96))
    plan = plan_regrasp(start, goal, labels, collides, max_steps=10, time_limit=30.0)
    assert plan.solved and plan.intermediate_steps == 10
    assert [labels[h.taker].grasp for h in plan.handoffs] == list(range(1, 12))
    assert len(asked) == plan.collision_checks <= 96 * 95 // 2
    short = plan_regrasp(start, goal, labels, collides, max_steps=9, time_limit=30.0)
    assert short.outcome is RegraspOutcome.NO_SOLUTION


def test_consistent_layers_keep_exactly_the_values_on_some_chain():
    """Grasps 0..3 (values 0-1, 2-3, 4-5, 6-7); compatible grasps 0-1, 1-2 and 1-3, and value 2
    (grasp 1) clashes with both values of grasp 2. From grasp 0 to grasp 2 with one
    intermediate hand-off (0 -> 1, 1 -> 2): the first taker is either grasp-1 value (only the
    label carries on), the second giver value 3 only. With two intermediate hand-offs there is
    none: the middle hand-off's taker would need grasp 1 for the last one (only grasp 1 meets
    grasp 2), and so would its giver."""
    labels = [Label("a", g) for g in range(4) for _ in range(2)]

    def collides(a, b):
        ga, gb = labels[a].grasp, labels[b].grasp
        return {a, b} in ({2, 4}, {2, 5}) or {ga, gb} not in ({0, 1}, {1, 2}, {1, 3})

    memo = {}

    def pair(a, b):
        key = (min(a, b), max(a, b))
        if key not in memo:
            memo[key] = labels[a] == labels[b] or collides(*key)
        return memo[key]

    layers = consistent_layers([0, 1], [4, 5], range(8), labels, 1, pair)
    assert layers == [([0, 1], [2, 3]), ([3], [4, 5])]
    assert consistent_layers([0, 1], [4, 5], range(8), labels, 2, pair) is None
