"""The scheduler carries a two-holder assembly from one operation's pose to the next's.

The bar of tests/carry_cell.py, held at its ends by robots 0 and 1, is lifted by operation
`lift` and needed by operation `away` 0.36 m across, 0.03 m up and turned 30 degrees. The
event sequence plans the carry (planners/scheduling/carrying.py): judged on the scheduled
paths, both grippers keep their grasp on the bar all along.
"""

import math

import numpy as np
import pytest
from carry_cell import AWAY, BAR, LIFTED, START, end_grasps, plan

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.cell.steps import Fasten, Parallel
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.csp import Label, Variable
from assembly_cell.planners.grasp.plan_file import Holding
from assembly_cell.planners.scheduling.allocation import Assemble, Member
from assembly_cell.planners.scheduling.errors import MotionPlanningError, exclude_key_variable
from assembly_cell.planners.scheduling.scheduler import Scheduler
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Operation, Task

GRASP_TOLERANCE_M = 1e-4
"""How far apart (m) the two grippers may put the bar between the carry's checked samples
(the timed paths interpolate the joints linearly between samples 1 cm apart; measured
0.034 mm)."""
GRASP_TOLERANCE_DEG = 0.01
"""... and in orientation (degrees; measured 2e-6)."""


def bar_task() -> Task:
    """The bar lifted at LIFTED (`lift`), then needed at AWAY (`away`)."""
    ops = (
        Operation("lift", ("bar",), "bar_up", LIFTED),
        Operation("away", ("bar_up",), "bar_away", AWAY),
    )
    return Task("bar-carry", 3, (BAR,), {"bar": Pose()}, ops, Pose((0.0, -1.0, 0.3)), (4.0, 4.0))


@pytest.fixture(scope="module")
def task():
    return bar_task()


@pytest.fixture(scope="module")
def scheduler(task):
    return Scheduler(task, CollisionChecker(World(task)))


def held_up(scheduler):
    """The cell with robots 0 and 1 holding the lifted bar at its ends; the grasps the `away`
    operation needs (the configurations where the bar's motion takes them)."""
    checker = scheduler.checker
    lift = plan(checker, list(end_grasps()), START, LIFTED)
    up = lift.sample_configs[:, -1]
    there = plan(checker, up, LIFTED, AWAY).sample_configs[:, -1]
    state = scheduler.initial_state()
    state.q[:2] = up
    for r in (0, 1):
        state.share(r, "bar", {"bar": LIFTED})
    return state, up, there


def away_event(task, goals) -> Assemble:
    k = [op.name for op in task.sequence].index("away")
    members = tuple(
        Member(Variable(k, "bar_up", h), h, Holding(Label("bar", h), goals[h])) for h in (0, 1)
    )
    return Assemble(k, members, keeper=0, also_keep=(1,))


def test_the_holders_carry_the_bar_to_the_next_operation_keeping_their_grasps(task, scheduler):
    state, up, there = held_up(scheduler)
    grip = [world_T_tcp(q).inverse() @ LIFTED for q in up]
    scheduler.events.run(state, away_event(task, there))
    carries = [s for s in state.steps if isinstance(s, Parallel)]
    assert len(carries) == 1 and isinstance(state.steps[-1], Fasten)
    carry = carries[0]
    assert carry.robots == (0, 1) and carry.name == "away: robots 0, 1 carry bar_up"
    paths = [m.path for m in carry.moves]
    assert paths[0].duration == pytest.approx(paths[1].duration, abs=1e-12)
    # along the scheduled paths, where each gripper puts the bar agrees with the other
    worst_m = worst_deg = 0.0
    for t in np.linspace(0.0, paths[0].duration, 200):
        b0, b1 = (world_T_tcp(p.sample(t)) @ g for p, g in zip(paths, grip, strict=True))
        dp, da = b0.distance(b1)
        worst_m, worst_deg = max(worst_m, dp), max(worst_deg, math.degrees(da))
    assert worst_m < GRASP_TOLERANCE_M and worst_deg < GRASP_TOLERANCE_DEG
    # it ends where the operation needs it, both grippers on the operation's grasps
    for r in (0, 1):
        dp, da = world_T_tcp(state.q[r]).distance(world_T_tcp(there[r]))
        assert dp < 1e-6 and da < 1e-6
    dp, da = state.part_poses()["bar"].distance(AWAY)
    assert dp < 1e-6 and da < 1e-6
    # the keeper and its partner hold the output
    assert state.grip == {0: "bar", 1: "bar"}
    stats = [s for s in state.stats if s.method == "carry"]
    assert [s.name for s in stats] == [m.name for m in carry.moves]


def test_no_carry_when_the_bar_already_is_at_the_operation_pose(task, scheduler):
    """The stairs and the grids: built in one place, their holders stay."""
    state, up, _ = held_up(scheduler)
    k = [op.name for op in task.sequence].index("lift")
    members = tuple(
        Member(Variable(k, "bar", h), h, Holding(Label("bar", h), up[h])) for h in (0, 1)
    )
    scheduler.events.run(state, Assemble(k, members, keeper=0, also_keep=(1,)))
    assert not any(isinstance(s, Parallel) for s in state.steps)
    np.testing.assert_array_equal(state.q[:2], up)


def test_a_carry_that_would_drop_the_bar_through_the_floor_is_refused(task, scheduler):
    """The holders hold the bar lifted; the `away` operation wants it 0.3 m below AWAY, its
    centre 0.15 m under the floor: no path (straight or raised), a message naming the carry."""
    state, up, there = held_up(scheduler)
    low = Pose(AWAY.pos - [0.0, 0.0, 0.3], AWAY.quat)
    ops = (
        Operation("lift", ("bar",), "bar_up", LIFTED),
        Operation("away", ("bar_up",), "bar_away", low),
    )
    sunk = Task("bar-sunk", 3, (BAR,), {"bar": Pose()}, ops, task.handoff, task.cell_size)
    sched = Scheduler(sunk, scheduler.checker)
    event = away_event(sunk, there)
    with pytest.raises(MotionPlanningError, match="no carry of 'bar_up' by robots") as info:
        sched.events.run(state, event)
    assert "sink into the floor" in str(info.value)
    # the grasp the carry was to end at is dropped before the grasps are planned again
    assert info.value.exclude == exclude_key_variable(event.members[0].variable, there[0])


def test_a_taker_keeps_the_structure_where_the_next_operation_needs_it(task, scheduler):
    """After a hand-off of `bar_up` at LIFTED the taker waits aside when `away` needs the bar
    at AWAY, and keeps holding it in place when the next operation is at LIFTED too."""
    state, _, _ = held_up(scheduler)
    assert not scheduler.events._needed_here(state, "bar_up")
    ops = (
        Operation("lift", ("bar",), "bar_up", LIFTED),
        Operation("again", ("bar_up",), "bar_again", LIFTED),
    )
    same = Task("bar-same", 3, (BAR,), {"bar": Pose()}, ops, task.handoff, task.cell_size)
    assert Scheduler(same, scheduler.checker).events._needed_here(state, "bar_up")
