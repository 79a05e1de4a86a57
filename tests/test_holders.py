"""Several holders of one assembly: the load-share model, holder variables and links, swaps."""

import collections
import dataclasses
import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.world import World, home_configuration
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.csp import GraspCSP, Label, Variable
from assembly_cell.planners.grasp.domains import DomainParams, holder_counts
from assembly_cell.planners.grasp.holders import (
    LOAD_SHARE_LENGTH,
    WristShares,
    arm_loads,
    grasp_labels,
    holders_can_hold,
    load_shares,
    share_wrenches,
    stable_alone,
    tcp_points,
    wrist_shares,
)
from assembly_cell.planners.grasp.plan_file import Holding, load_plan, save_plan
from assembly_cell.planners.grasp.planning import plan_task
from assembly_cell.planners.grasp.regrasp import plan_holder_swap
from assembly_cell.planners.grasp.swaps import _latter_takers
from assembly_cell.planners.grasp.synthetic import chain_sequence
from assembly_cell.planners.grasp.task_problem import build_problem
from assembly_cell.planners.grasp.verification import verify_plan
from assembly_cell.planners.scheduling.allocation import allocate
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.grasps import grasp_torque, task_grasps
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Geom, Operation, Part, Task


def test_a_uniform_bar_held_at_both_ends_gives_each_end_half_its_weight():
    forces, moments = share_wrenches([[-0.2, 0.0, 0.5], [0.2, 0.0, 0.5]], [0.0, 0.0, 0.5], 10.0)
    np.testing.assert_allclose(forces, [[0, 0, 5.0], [0, 0, 5.0]], atol=1e-12)
    np.testing.assert_allclose(moments, 0.0, atol=1e-12)


def test_one_holder_carries_the_weight_and_its_moment():
    # 10 N at a horizontal lever of hypot(0.1, 0.05) = 0.1118 m: 1.118 N m about x and y.
    forces, moments = share_wrenches([[0.1, 0.05, 0.3]], [0.0, 0.0, 0.0], 10.0)
    np.testing.assert_allclose(forces, [[0, 0, 10.0]], atol=1e-12)
    # The moment balances the weight's about the TCP: -(r x f), r = (0.1, 0.05, 0.3).
    np.testing.assert_allclose(moments, [[-0.5, 1.0, 0.0]], atol=1e-12)
    assert np.linalg.norm(moments[0]) == pytest.approx(1.1180, abs=1e-4)


def test_an_off_centre_bar_shares_by_the_weighted_minimum_norm():
    """Holders at x = -0.1 and x = 0.3 of a 10 N load at x = 0: by hand, with vertical forces
    f1, f2 = 10 - f1 and equal moments m about y (2 m = -0.1 f1 + 0.3 f2), minimising
    f1^2 + f2^2 + 2 m^2 / L^2 gives f1 = (20 + 1.2 / L^2) / (4 + 0.16 / L^2)."""
    length = LOAD_SHARE_LENGTH
    assert length == pytest.approx(0.2039, abs=1e-4)  # 1 N m / (0.5 kg x 9.81 m/s^2)
    f1 = (20 + 1.2 / length**2) / (4 + 0.16 / length**2)
    m = (-0.1 * f1 + 0.3 * (10 - f1)) / 2
    assert f1 == pytest.approx(6.226, abs=1e-3)
    forces, moments = share_wrenches([[-0.1, 0, 0], [0.3, 0, 0]], [0, 0, 0], 10.0)
    np.testing.assert_allclose(forces[:, 2], [f1, 10 - f1], atol=1e-9)
    np.testing.assert_allclose(forces[:, :2], 0.0, atol=1e-12)
    np.testing.assert_allclose(moments[:, 1], [m, m], atol=1e-9)
    assert m == pytest.approx(0.2548, abs=1e-4)
    # Balance: the shares hold the weight and have no moment about the load.
    r = np.array([[-0.1, 0, 0], [0.3, 0, 0]])
    np.testing.assert_allclose((moments + np.cross(r, forces)).sum(axis=0), 0.0, atol=1e-9)


def test_one_holder_is_the_wrist_check_of_the_grasps():
    task = builtin_task("grid-2x2")
    op = task.sequence[-1]
    assembly = op.inputs[0]
    labels = grasp_labels(task, assembly)[::16]  # 57 of its 912 grasps, 52 of them stable
    alone = stable_alone(task, assembly, labels, op.world_T_goal, 1.0)
    assert (len(labels), int(alone.sum())) == (57, 52)
    for lab, ok in zip(labels, alone, strict=True):
        grasp = task_grasps(task, lab.part)[lab.grasp]
        torque = grasp_torque(task, assembly, lab.part, grasp, op.world_T_goal)
        share = load_shares(task, assembly, [lab], op.world_T_goal)[0]
        assert share.torque == pytest.approx(torque, rel=1e-9)
        assert ok == (torque <= 1.0)
        assert holders_can_hold(task, assembly, [lab], op.world_T_goal) == ok
    assert not holders_can_hold(task, assembly, [labels[0], labels[0]], op.world_T_goal)
    assert not alone.all() and alone.any()


def test_two_holders_arms_carry_their_own_shares():
    """The arm check of two holders: each arm under its share (load_shares at its TCP), so
    the pair holds exactly when the larger of the two arms' joint loads is within the
    effort fraction; without a fraction only the wrists are checked."""
    task = builtin_task("grid-2x2")
    op = task.sequence[-1]
    assembly = op.inputs[0]
    labels = grasp_labels(task, assembly)
    pose = op.world_T_goal
    pair = next(
        (labels[0], b) for b in labels[1:] if holders_can_hold(task, assembly, (labels[0], b), pose)
    )
    qs = np.stack([home_configuration(), home_configuration()])
    shares = load_shares(task, assembly, pair, pose)
    loads = arm_loads(
        qs, [s.force for s in shares], [s.moment for s in shares], tcp_points(task, pair, pose)
    )
    worst = float(loads.max())
    assert loads.shape == (2, 5) and worst > 0.0
    assert holders_can_hold(task, assembly, pair, pose, qs, 1.0, worst + 1e-9)
    assert not holders_can_hold(task, assembly, pair, pose, qs, 1.0, worst - 1e-9)
    assert holders_can_hold(task, assembly, pair, pose, qs, 1.0, None)


def test_a_swap_may_take_the_latter_operations_own_holders():
    """Holder swaps at the former operation's site take the latter's own planned holders of
    the regrasped links when both operations hold the assembly at one world pose (grid-2x2's
    cells) and the robot stands on no part lying on the floor; at another pose none."""
    task = builtin_task("grid-2x2")
    checker = CollisionChecker(World(task))
    names = [op.name for op in task.sequence]
    former, latter = names.index("cell_1_0"), names.index("cell_1_1")
    target = Variable(latter, "grid_3")
    mine = Holding(Label("plate_0_0_00", 0), home_configuration())
    csp = SimpleNamespace(links=[SimpleNamespace(target=target)])
    plan = SimpleNamespace(transfers=frozenset())
    values = {target: mine}
    assert _latter_takers(task, checker, csp, plan, values, [0], former, latter) == [mine]
    kept = SimpleNamespace(transfers=frozenset({0}))
    assert _latter_takers(task, checker, csp, kept, values, [0], former, latter) == []
    pick = names.index("grasp_plate_1_1_00")
    assert _latter_takers(task, checker, csp, plan, values, [0], pick, latter) == []
    lying = task.part("plate_1_1_00").world_T_initial.pos  # still on the floor at cell_1_0
    on_it = Holding(mine.label, np.r_[lying[:2], home_configuration()[2:]])
    values = {target: on_it}
    assert _latter_takers(task, checker, csp, plan, values, [0], former, latter) == []


def test_an_input_with_two_holders_gets_two_variables_and_two_links():
    ops, parts_of = chain_sequence(3)  # p0, p1, a1 = (p0, p1), p2, a2 = (a1, p2)
    join = next(k for k, (inputs, _) in enumerate(ops) if "a1" in inputs)
    holders = {(join, "a1"): 2, (2, "p0"): 2}
    domains = {}
    for k, (inputs, _) in enumerate(ops):
        for a in inputs:
            for h in range(holders.get((k, a), 1)):
                domains[Variable(k, a, h)] = [Label(p, g) for p in parts_of(a) for g in range(2)]
    csp = GraspCSP.from_sequence(ops, parts_of, domains, holders)
    assert [v for v in csp.variables if v.assembly == "a1"] == [
        Variable(join, "a1", 0),
        Variable(join, "a1", 1),
    ]
    into = [link for link in csp.links if link.target.assembly == "a1"]
    assert [link.target.holder for link in into] == [0, 1]
    # Holder h takes over from holder min(h, n - 1) of each input of the former operation.
    assert [dict((v.assembly, v.holder) for v, _ in link.sources) for link in into] == [
        {"p0": 0, "p1": 0},
        {"p0": 1, "p1": 0},
    ]
    # p0 -> a1 x 2 holders of p0 at the join, p1 -> a1, a1 -> a2 x 2 holders, p2 -> a2.
    assert len(csp.links) == 6
    assert repr(Variable(0, "p0")) == "Variable(op=0, assembly='p0')"
    # The two holders of a1 are collision-constrained like every pair of one operation.
    assert csp.index[Variable(join, "a1", 1)] in csp.mates[csp.index[Variable(join, "a1", 0)]]


def _replay(swap, can_hold):
    for holders in swap.holders:
        assert holders and can_hold(holders)


def test_a_holder_swap_keeps_a_holder_at_every_step():
    """Team 0, 1, 2 holds; 0 stays; taker 3 collides with 1; two robots are needed to hold:
    1 leaves, 3 grasps, 2 lets go."""

    def can_hold(members):
        return len(members) >= 2

    def collides(a, b):
        return {a, b} == {1, 3}

    swap = plan_holder_swap([0, 1, 2], [0], [[3]], can_hold, collides)
    assert swap.solved
    _replay(swap, can_hold)
    assert swap.holders[0] == {0, 1, 2} and swap.holders[-1] == {0, 3}
    assert [(s.leaving, s.giver, s.taker) for s in swap.steps] == [((1,), 2, 3)]


def test_a_walled_in_taker_needs_a_spare_holder_in_between():
    """Taker 3 collides with 1 and 2, which cannot both leave first (0 cannot hold alone): a
    spare 5 holds while they go, as the paper's intermediate hand-off."""

    def can_hold(members):
        return len(members) >= 2

    def collides(a, b):
        return 3 in (a, b) and bool({a, b} & {1, 2})

    alone = plan_holder_swap([0, 1, 2], [0], [[3]], can_hold, collides)
    assert not alone.solved and alone.steps == ()
    swap = plan_holder_swap([0, 1, 2], [0], [[3]], can_hold, collides, spares=[5])
    assert swap.solved
    _replay(swap, can_hold)
    assert swap.holders[-1] == {0, 3}
    assert [s.taker for s in swap.steps] == [5, 3]
    for step in swap.steps:
        assert step.taker not in (step.giver, *step.leaving)


def beam_task() -> Task:
    """A 1.2 kg beam whose only grasps are on upright fins at its ends, 0.2 m from its centre
    of mass (2.4 N m on one wrist: two holders), and a peg set on its middle."""
    geoms = (
        Geom("box", [0.19, 0.04, 0.03]),
        Geom("box", [0.005, 0.04, 0.06], Pose((0.2, 0.0, 0.06))),
        Geom("box", [0.005, 0.04, 0.06], Pose((-0.2, 0.0, 0.06))),
    )
    beam = Part("beam", 1.2, geoms, Pose((0.0, 1.0, 0.03)))
    peg = Part("peg", 0.05, (Geom("cylinder", [0.008, 0.05]),), Pose((1.0, 0.0, 0.05)))
    goal = {"beam": Pose(), "peg": Pose((0.0, 0.0, 0.081))}
    join = Operation("join", ("beam", "peg"), "beam_peg", Pose((0.0, 0.0, 0.2)))
    return Task(
        name="beam",
        robots=3,
        parts=(beam, peg),
        goal=goal,
        operations=(join,),
        handoff=Pose((0.0, -1.0, 0.3)),
        cell_size=(3.0, 3.0),
    )


@pytest.fixture(scope="module")
def beam(domain_cache):
    task = beam_task()
    checker = CollisionChecker(World(task))
    # The static joint-torque check still charges each holder's arm with the whole 1.2 kg beam,
    # which no real arm holds: the CSP structure of two holders is tested with it relaxed.
    relaxed = DomainParams(base_samples=8, effort_fraction=100.0)
    config = PlanningConfig(patience_s=2.0, domains=relaxed)
    return task, checker, plan_task(task, checker, config, cache=domain_cache)


def test_a_beam_no_gripper_holds_alone_gets_two_holders_and_two_transfer_links(beam):
    task, checker, result = beam
    assert holder_counts(task) == {(0, "beam"): 2, (1, "peg"): 1, (2, "beam"): 2, (2, "peg"): 1}
    plan = result.plan
    assert sorted(plan.values) == [
        Variable(0, "beam", 0),
        Variable(0, "beam", 1),
        Variable(1, "peg", 0),
        Variable(2, "beam", 0),
        Variable(2, "beam", 1),
        Variable(2, "peg", 0),
    ]
    beam_links = [link for link in plan.links if link.assembly == "beam"]
    assert [link.holder for link in beam_links] == [0, 1]
    assert plan.regrasps == sum(plan.regrasps_by_holder().values())
    pose = task.sequence[2].world_T_goal
    held = [plan.values[Variable(2, "beam", h)] for h in (0, 1)]
    labels = [h.label for h in held]
    assert labels[0] != labels[1]
    assert not stable_alone(task, "beam", labels, pose, 1.0).any()
    assert holders_can_hold(task, "beam", labels, pose, [h.config for h in held])
    assert verify_plan(plan, task, checker) == []
    with pytest.raises(InfeasibleError, match="a pick by several holders is not scheduled"):
        allocate(task, plan)


def test_verification_rejects_two_holders_that_cannot_hold_the_beam(beam):
    task, checker, result = beam
    plan = result.plan
    values = dict(plan.values)
    values[Variable(2, "beam", 1)] = values[Variable(2, "beam", 0)]
    problems = verify_plan(dataclasses.replace(plan, values=values), task, checker)
    assert any("cannot hold it together" in p for p in problems)


def test_a_two_holder_plan_file_round_trips(beam, tmp_path):
    task, _, result = beam
    save_plan(result.plan, tmp_path / "plan.json")
    loaded = load_plan(tmp_path / "plan.json", task)
    assert loaded.to_json() == result.plan.to_json()
    assert loaded.holder_counts()[(2, "beam")] == 2


def test_the_label_shortcut_of_two_holders_agrees_with_the_stability_decision(beam, domain_cache):
    """`GraspProblem.excluded` (a holder's value against every value of its partner's grasp)
    rules out a pair of the beam's holders exactly when `holders_can_hold` does, from either
    holder's side. At 1.25 times the efforts the three outcomes occur: grasps whose shares the
    wrists cannot bear, an arm over its effort under its half of the 1.2 kg beam, and held."""
    task, checker, _ = beam
    relaxed = DomainParams(base_samples=8, effort_fraction=100.0)
    domains = domain_cache.domains(task, checker, relaxed)
    problem = build_problem(task, domains, checker, 1.0, 1.25)
    csp = problem.csp
    a, b = (csp.index[Variable(2, "beam", h)] for h in (0, 1))
    da, db = domains[csp.variables[a]], domains[csp.variables[b]]
    pose = task.sequence[2].world_T_goal
    rng = np.random.default_rng(0)
    outcomes = collections.Counter()
    for i, j in zip(rng.integers(len(da), size=600), rng.integers(len(db), size=600), strict=True):
        labels = (da.labels[i], db.labels[j])
        configs = (da.configs[i], db.configs[j])
        can = holders_can_hold(task, "beam", labels, pose, configs, 1.0, 1.25)
        shortcut = problem.excluded(a, i, b, int(csp.codes[b][j])) or problem.excluded(
            b, j, a, int(csp.codes[a][i])
        )
        assert can != shortcut, (i, j, labels)
        wrists = holders_can_hold(task, "beam", labels, pose, None, 1.0)
        outcomes["held" if can else "arm" if wrists else "wrists"] += 1
    assert min(outcomes[k] for k in ("held", "arm", "wrists")) > 0, outcomes


def test_memoised_wrist_shares_are_the_wrist_shares():
    task = beam_task()
    labels = grasp_labels(task, "beam")
    pose = task.sequence[2].world_T_goal
    memo = WristShares(task, 1.0)
    kept = 0
    for pair in itertools.permutations(labels, 2):
        expected = wrist_shares(task, "beam", pair, pose, 1.0)
        got = memo(2, "beam", pair)
        assert (got is None) == (expected is None)
        if got is not None:
            kept += 1
            for x, y in zip(got, expected, strict=True):
                np.testing.assert_array_equal(x, y)
    assert memo(2, "beam", (labels[0], labels[0])) is None
    assert 0 < kept < len(labels) * (len(labels) - 1)
