"""The exact planner: brute-force optima, irreducible cuts, time limits, the chair tasks."""

import itertools
import time

import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.anytime import anytime
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.csp import (
    GraspCSP,
    GraspProblem,
    Label,
    Link,
    Stop,
    Variable,
)
from assembly_cell.planners.grasp.exact import ExactPlan, exact
from assembly_cell.planners.grasp.exact_master import Master
from assembly_cell.planners.grasp.planning import plan_task
from assembly_cell.planners.grasp.realise import Realiser
from assembly_cell.planners.grasp.synthetic import chain_sequence, random_problem
from assembly_cell.planners.grasp.verification import verify_plan
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scripts.report import planning_report

# Three parts joined in one three-robot operation, then a fourth part added.
TRIPLE = [
    (("p0",), "p0"),
    (("p1",), "p1"),
    (("p2",), "p2"),
    (("p0", "p1", "p2"), "a"),
    (("p3",), "p3"),
    (("a", "p3"), "b"),
]
TRIPLE_PARTS = {"a": ("p0", "p1", "p2"), "b": ("p0", "p1", "p2", "p3")}


def triple_parts(assembly: str) -> tuple[str, ...]:
    return TRIPLE_PARTS.get(assembly, (assembly,))


def brute_force(problem: GraspProblem) -> int | None:
    """The fewest regrasps over every collision-free assignment (None: there is none)."""
    csp = problem.csp
    per_op = []
    for g in csp.groups:
        free = [
            combo
            for combo in itertools.product(*(range(csp.domain_size(k)) for k in g))
            if not any(
                problem.collides(g[x], combo[x], g[y], combo[y])
                for x, y in itertools.combinations(range(len(g)), 2)
            )
        ]
        per_op.append(free)
    best = None
    for pick in itertools.product(*per_op):
        assignment = [0] * len(csp.variables)
        for g, combo in zip(csp.groups, pick, strict=True):
            for k, v in zip(g, combo, strict=True):
                assignment[k] = v
        r = csp.regrasps(assignment)
        best = r if best is None else min(best, r)
    return best


def check_plan(problem: GraspProblem, plan: ExactPlan) -> None:
    assert isinstance(plan, ExactPlan) and plan.found
    assert problem.violations(plan.assignment, fresh=True) == []
    assert plan.regrasps == problem.csp.regrasps(plan.assignment)
    regrasps = [r for _, r in plan.profile]
    assert all(b < a for a, b in itertools.pairwise(regrasps)) and regrasps[-1] == plan.regrasps
    bounds = [lb for _, lb, _ in plan.bounds]
    assert bounds == sorted(bounds) and bounds[-1] == plan.lower_bound <= plan.regrasps


SYNTHETIC = [
    ("chain", chain_sequence(3), dict(values=3, grasps=3, collision_rate=0.55)),
    ("triple", (TRIPLE, triple_parts), dict(values=3, grasps=2, collision_rate=0.5)),
]


@pytest.mark.parametrize(("name", "sequence", "options"), SYNTHETIC, ids=[s[0] for s in SYNTHETIC])
def test_exact_optimum_equals_brute_force(name, sequence, options):
    optima = []
    for seed in range(12):
        sp = random_problem(*sequence, seed=seed, **options)
        expected = brute_force(GraspProblem(sp.csp, sp.collides))
        problem = GraspProblem(sp.csp, sp.collides)
        plan = exact(problem)
        if expected is None:
            assert plan.stop is Stop.INFEASIBLE and not plan.found
            optima.append(None)
            continue
        check_plan(problem, plan)
        assert plan.stop is Stop.COMPLETE and plan.optimal
        assert plan.regrasps == plan.lower_bound == expected
        optima.append(expected)
    assert any(o not in (None, 0) for o in optima), optima  # the instances are not all trivial


def test_conflicts_are_unrealisable_subsets_and_pairs_are_minimal():
    """Every cut is a smaller set of the pins that the operation cannot realise; a pair
    unrealisable on its own two variables is minimal there (each pin alone is realisable)."""
    found = pairs = 0
    for seed in range(12):
        sp = random_problem(TRIPLE, triple_parts, values=3, grasps=2, collision_rate=0.5, seed=seed)
        problem = GraspProblem(sp.csp, sp.collides)
        realiser = Realiser(problem)
        g = next(g for g in sp.csp.groups if len(g) == 3)
        if realiser.realise(g, {}) is None:
            continue
        labels = [sorted(set(sp.csp.codes[k].tolist())) for k in g]
        for combo in itertools.product(*labels):
            pins = dict(zip(g, combo, strict=True))
            if realiser.realise(g, pins) is not None:
                continue
            for core in realiser.conflicts(g, pins):
                found += 1
                assert core.items() <= pins.items() and len(core) < len(pins)
                assert realiser.realise(g, core) is None
                if len(core) == 2 and realiser.realise(tuple(core), core) is None:
                    pairs += 1
                    for k, c in core.items():
                        assert realiser.realise(tuple(core), {k: c}) is not None
    assert (found, pairs) == (51, 25)


def test_pair_tables_are_every_label_pair_two_variables_cannot_realise():
    """Brute force over the values: a pair of labels is in the table exactly when every pair
    of its values collides; the tables are not trivial on these instances."""
    sizes = []
    for seed in range(6):
        sp = random_problem(TRIPLE, triple_parts, values=3, grasps=2, collision_rate=0.5, seed=seed)
        problem = GraspProblem(sp.csp, sp.collides)
        realiser = Realiser(problem)
        g = next(g for g in sp.csp.groups if len(g) == 3)
        for a, b in itertools.combinations(g, 2):
            expected = {
                frozenset({(a, ca), (b, cb)})
                for ca, xs in realiser.by_label[a].items()
                for cb, ys in realiser.by_label[b].items()
                if all(problem.collides(a, i, b, j) for i in xs for j in ys)
            }
            assert realiser.pair_table(a, b) == realiser.pair_table(b, a) == expected
            sizes.append(len(expected))
    assert 0 < sum(sizes) < 4 * len(sizes), sizes


def test_a_cut_made_twice_is_added_once():
    csp = GraspCSP(
        (Variable(0, "p0"), Variable(1, "p0")),
        ((Label("p0", 0), Label("p0", 1)), (Label("p0", 1),)),
        (Link(Variable(1, "p0"), ((Variable(0, "p0"), frozenset({"p0"})),)),),
    )
    master = Master(csp)
    one = csp.label_codes[Label("p0", 1)]
    master.forbid([(0, one), (1, one)])
    master.forbid([(1, one), (0, one)])
    assert master.cuts == 1
    solution, _ = master.solve(None)
    assert solution.regrasps == 1


def test_master_without_cuts_satisfies_every_link_a_labelling_can():
    """Collisions aside, the one link can be kept (both hold grasp 1): the master's optimum is
    0 and pins both variables; with that label cut away from the source, it pays a regrasp."""
    csp = GraspCSP(
        (Variable(0, "p0"), Variable(1, "p0")),
        ((Label("p0", 0), Label("p0", 1)), (Label("p0", 1),)),
        (Link(Variable(1, "p0"), ((Variable(0, "p0"), frozenset({"p0"})),)),),
    )
    master = Master(csp)
    solution, bound = master.solve(None)
    assert (solution.regrasps, bound, solution.optimal) == (0, 0, True)
    assert master.pins(solution) == {0: {0: 1}, 1: {1: 1}}
    master.forbid([(0, csp.label_codes[Label("p0", 1)])])
    solution, bound = master.solve(None)
    assert (solution.regrasps, bound) == (1, 1)


def test_time_limit_keeps_the_best_plan_and_a_valid_bound(monkeypatch):
    """On a clock that advances 1 ms per collision check, the first plan takes 257 checks
    and the proof 1,196 (its pair tables): a limit of 0.35 s stops between them."""
    sp = random_problem(*chain_sequence(20), values=12, grasps=4, collision_rate=0.8, seed=3)
    full = exact(GraspProblem(sp.csp, sp.collides))
    assert (full.regrasps, full.optimal, full.collision_checks) == (3, True, 1196)
    clock = {"checks": 0}

    def counted(va, i, vb, j):
        clock["checks"] += 1
        return sp.collides(va, i, vb, j)

    monkeypatch.setattr(time, "monotonic", lambda: clock["checks"] * 1e-3)
    problem = GraspProblem(sp.csp, counted)
    quick = exact(problem, time_limit=0.35)
    check_plan(problem, quick)
    assert quick.stop is Stop.TIME_LIMIT and not quick.optimal
    assert (quick.lower_bound, quick.regrasps) == (3, 30)
    assert 257 <= quick.collision_checks <= 351
    clock["checks"] = 0
    none = exact(GraspProblem(sp.csp, counted), time_limit=0.0)
    assert (none.stop, none.found, none.lower_bound) == (Stop.TIME_LIMIT, False, None)
    assert none.message == "time limit reached before the first plan"


def test_the_bound_never_exceeds_what_the_anytime_planner_finds():
    for seed in range(4):
        sp = random_problem(*chain_sequence(8), values=12, grasps=5, collision_rate=0.6, seed=seed)
        proof = exact(GraspProblem(sp.csp, sp.collides))
        found = anytime(GraspProblem(sp.csp, sp.collides), patience=0.3, time_limit=5, seed=seed)
        assert proof.optimal and proof.lower_bound <= found.regrasps


def test_an_incumbent_is_used_and_an_infeasible_operation_is_reported():
    sp = random_problem(*chain_sequence(3), values=3, grasps=3, planted=True, seed=1)
    plan = exact(GraspProblem(sp.csp, sp.collides), incumbent=sp.planted)
    assert plan.regrasps == 0 and plan.optimal and plan.iterations == 0
    never = exact(GraspProblem(sp.csp, lambda va, i, vb, j: True))
    assert never.stop is Stop.INFEASIBLE and never.lower_bound is None
    assert "no collision-free assignment" in never.message


@pytest.fixture(scope="module")
def chairs(domain_cache):
    return {
        name: (task, CollisionChecker(World(task)), domain_cache)
        for name, task in ((n, builtin_task(n)) for n in ("simple-chair", "chair", "chair-regrasp"))
    }


@pytest.mark.parametrize(
    ("name", "minimum"), [("simple-chair", 0), ("chair", 0), ("chair-regrasp", 1)]
)
def test_chair_tasks_proven_and_verified(chairs, name, minimum):
    task, checker, cache = chairs[name]
    config = PlanningConfig(planner="exact")
    result = plan_task(task, checker, config, cache=cache)
    gp = result.grasp_plan
    assert gp.stop is Stop.COMPLETE and gp.optimal
    assert gp.regrasps == gp.lower_bound == result.plan.regrasps == minimum
    assert verify_plan(result.plan, task, checker) == []
    report = planning_report(task, result, robots=task.robots, total_s=1.0)
    assert (report["planner"], report["lower_bound"], report["optimal"]) == ("exact", minimum, True)
    assert report["bounds_profile"][-1][1:] == [minimum, minimum]
    assert report["regrasps"] == minimum
    assert report["stability_relaxed"] is False
