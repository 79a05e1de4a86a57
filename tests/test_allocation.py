"""Robot allocation on hand-made plans: team size, transfer chains, hand-offs."""

import numpy as np
import pytest

from assembly_cell.planners.grasp.csp import Label, Variable
from assembly_cell.planners.grasp.plan_file import HandoffStep, Holding, LinkState, Plan
from assembly_cell.planners.scheduling.allocation import (
    Assemble,
    Pass,
    Pick,
    allocate,
    busy_profile,
)
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InfeasibleError, PlanFileError


@pytest.fixture(scope="module")
def stairs():
    return builtin_task("stairs-2")


def config(x: float, y: float) -> np.ndarray:
    return np.array([x, y, 0.0, 2.9, 1.1, -2.5, 1.8, 2.9])


def plan_for(task, regrasp: str | None = None, steps: int = 1) -> Plan:
    """Every variable grasps grasp 0 of its assembly's first part; every link a transfer,
    except that of `regrasp`, which goes through `steps` hand-offs (grasp 1 in between)."""
    values = {}
    for k, op in enumerate(task.sequence):
        for a in op.inputs:
            values[Variable(k, a)] = Holding(
                Label(task.assembly_parts(a)[0], 0), config(0.1 * k, 0.0)
            )
    links = []
    for former, latter in task.links():
        assembly = task.sequence[former].output
        label = values[Variable(latter, assembly)].label
        if assembly == regrasp:
            other = Label(label.part, 1)
            chain = [label] + [other if s % 2 == 0 else label for s in range(steps)]
            handoffs = tuple(
                HandoffStep(Holding(chain[s], config(0, 1)), Holding(chain[s + 1], config(1, 1)))
                for s in range(steps)
            )
            if chain[-1] != label:
                values[Variable(latter, assembly)] = Holding(chain[-1], config(0, 2))
            links.append(LinkState(former, latter, assembly, False, False, handoffs))
        else:
            links.append(LinkState(former, latter, assembly, True, True))
    return Plan(task.name, "", "test", 0, values, tuple(links))


def test_transfer_chains_keep_one_robot(stairs):
    alloc = allocate(stairs, plan_for(stairs))
    assert alloc.max_busy <= stairs.robots
    assert max(busy_profile(alloc)) <= stairs.robots
    for former, latter in stairs.links():
        a = stairs.sequence[former].output
        if stairs.sequence[former].initial:
            assert alloc.robot_of[Variable(former, a)] == alloc.robot_of[Variable(latter, a)]
    for e in alloc.events:
        if isinstance(e, Assemble):
            robots = [m.robot for m in e.members]
            assert len(set(robots)) == len(robots)
            assert e.keeper in robots
    # stairs1 (output of step1) is carried into step2 by the robot that held the landing
    step1 = next(e for e in alloc.events if isinstance(e, Assemble))
    landing = next(m.robot for m in step1.members if m.variable.assembly == "landing")
    assert step1.keeper == landing
    assert alloc.robot_of[Variable(6, "stairs1")] == landing


def test_events_follow_the_sequence(stairs):
    alloc = allocate(stairs, plan_for(stairs))
    assert [e.op for e in alloc.events] == list(range(len(stairs.sequence)))
    assert [type(e) for e in alloc.events] == [
        Assemble if not op.initial else Pick for op in stairs.sequence
    ]


@pytest.mark.parametrize("steps", [1, 2])
def test_handoff_takers_are_free_robots_and_carry_on(stairs, steps):
    alloc = allocate(stairs, plan_for(stairs, regrasp="riser1", steps=steps))
    passes = [e for e in alloc.events if isinstance(e, Pass)]
    assert len(passes) == steps
    pick = next(e for e in alloc.events if isinstance(e, Pick) and e.variable.assembly == "riser1")
    assert passes[0].giver == pick.robot
    for a, b in zip(passes[:-1], passes[1:], strict=True):
        assert b.giver == a.taker
    assert all(p.taker != p.giver for p in passes)
    assert alloc.robot_of[Variable(3, "riser1")] == passes[-1].taker
    assert max(busy_profile(alloc)) <= stairs.robots


def test_too_small_a_team_is_infeasible(stairs):
    plan = plan_for(stairs, regrasp="riser1")
    parking = np.array([config(3, 3), config(-3, 3), config(3, -3)])  # 3 robots, op needs 3 + 1
    alloc = allocate(stairs, plan_for(stairs), parking)
    assert alloc.max_busy == 3
    with pytest.raises(InfeasibleError, match="no free robot"):
        allocate(stairs, plan, parking[:2])


def test_inconsistent_transfer_is_a_plan_error(stairs):
    plan = plan_for(stairs)
    values = dict(plan.values)
    values[Variable(3, "riser1")] = Holding(Label("riser1", 5), config(0, 0))
    broken = Plan(plan.task, "", "test", 0, values, plan.links)
    with pytest.raises(PlanFileError, match="riser1"):
        allocate(stairs, broken)


def two_holder_plan(task, swap: bool = False) -> Plan:
    """stairs-2 with stairs1 held by two robots at step2: the robots that brought the landing
    and riser1 to step1 keep their grasps (two transfer links), or riser1's grasp is passed
    to a free robot by a holder swap at step1's site (grasp 1 of riser1)."""
    plan = plan_for(task)
    values = dict(plan.values)
    values[Variable(6, "stairs1", 1)] = values[Variable(3, "riser1")]
    links = [link for link in plan.links if link.assembly != "stairs1"]
    links.append(LinkState(3, 6, "stairs1", True, True, holder=0))
    if swap:
        taker = Holding(Label("riser1", 1), config(0.5, 0.5))
        values[Variable(6, "stairs1", 1)] = taker
        step = HandoffStep(values[Variable(3, "riser1")], taker)
        links.append(LinkState(3, 6, "stairs1", False, False, (step,), holder=1, swap=True))
    else:
        links.append(LinkState(3, 6, "stairs1", True, True, holder=1))
    return Plan(task.name, "", "test", 0, values, tuple(links))


def test_an_input_held_by_two_robots_is_brought_by_both_and_kept_by_both(stairs):
    """After step1 the landing's and riser1's robots both keep stairs1 (tread1's leaves); both
    bring it to step2 and both keep the finished stairs: four robots busy at most."""
    alloc = allocate(stairs, two_holder_plan(stairs))
    ops = {e.op: e for e in alloc.events if isinstance(e, Assemble)}
    landing, riser1, tread1 = (
        alloc.robot_of[Variable(3, a)] for a in ("landing", "riser1", "tread1")
    )
    assert (ops[3].keeper, ops[3].also_keep) == (landing, (riser1,))
    assert alloc.robot_of[Variable(6, "stairs1", 0)] == landing
    assert alloc.robot_of[Variable(6, "stairs1", 1)] == riser1
    assert tread1 not in (landing, riser1)
    assert (ops[6].keeper, ops[6].also_keep) == (landing, (riser1,))
    assert len(ops[6].members) == 4 and alloc.max_busy == 4
    assert busy_profile(alloc)[-1] == 2


def test_a_holder_swap_passes_one_grasp_while_the_other_holds(stairs):
    alloc = allocate(stairs, two_holder_plan(stairs, swap=True))
    riser1 = alloc.robot_of[Variable(3, "riser1")]
    [swap] = [e for e in alloc.events if isinstance(e, Pass)]
    assert swap.swap and swap.giver == riser1 and swap.taker != riser1
    assert alloc.robot_of[Variable(6, "stairs1", 1)] == swap.taker
    ops = {e.op: e for e in alloc.events if isinstance(e, Assemble)}
    assert ops[3].also_keep == (riser1,)
    assert ops[6].also_keep == (swap.taker,)


def test_a_holder_whose_grasp_nobody_holds_is_refused_with_a_message(stairs):
    plan = two_holder_plan(stairs)
    values = dict(plan.values)
    values[Variable(6, "stairs1", 1)] = Holding(Label("riser1", 7), config(0.5, 0.5))
    with pytest.raises(PlanFileError, match="no input of 'step1' holds"):
        allocate(stairs, Plan(plan.task, "", "test", 0, values, plan.links))


def test_a_spare_that_held_in_between_leaves_after_the_swap(stairs):
    """A swap in two steps: riser1's robot gives to a spare (riser1 grasp 2), then tread1's
    robot (kept after step1 for it) gives to the goal taker (riser1 grasp 1). The spare is
    not a holder of step2: it lets go after the last step; the landing's robot and the goal
    taker bring stairs1 to step2."""
    plan = two_holder_plan(stairs, swap=True)
    values = dict(plan.values)
    riser1, tread1 = values[Variable(3, "riser1")], values[Variable(3, "tread1")]
    spare = Holding(Label("riser1", 2), config(0.7, 0.7))
    goal = values[Variable(6, "stairs1", 1)]
    steps = (HandoffStep(riser1, spare), HandoffStep(tread1, goal))
    links = [link for link in plan.links if not link.swap]
    links.append(LinkState(3, 6, "stairs1", False, False, steps, holder=1, swap=True))
    alloc = allocate(stairs, Plan(plan.task, "", "test", 0, values, tuple(links)))
    first, last = [e for e in alloc.events if isinstance(e, Pass)]
    assert first.giver == alloc.robot_of[Variable(3, "riser1")]
    assert last.giver == alloc.robot_of[Variable(3, "tread1")]
    assert last.then_leaving == (first.taker,)
    holders = {alloc.robot_of[Variable(6, "stairs1", h)] for h in (0, 1)}
    assert holders == {alloc.robot_of[Variable(3, "landing")], last.taker}
