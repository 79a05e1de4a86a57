"""The symbolic cell state: taking and letting go of parts; snapshots are independent copies."""

import numpy as np
import pytest

from assembly_cell.cell.steps import Move
from assembly_cell.cell.world import parking_configurations
from assembly_cell.planners.grasp.csp import Label, Variable
from assembly_cell.planners.grasp.plan_file import Holding
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.planners.scheduling.allocation import Member
from assembly_cell.planners.scheduling.errors import MotionPlanningError
from assembly_cell.planners.scheduling.events import EventSequence
from assembly_cell.planners.scheduling.results import MoveStat
from assembly_cell.planners.scheduling.scheduler import Scheduler
from assembly_cell.planners.scheduling.state import CellState, HoldingTeam
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.poses import Pose


@pytest.fixture(scope="module")
def task():
    return builtin_task("stairs-2")


@pytest.fixture
def state(task) -> CellState:
    return CellState.initial(task, parking_configurations(task.robots, task.cell_size))


def a_move(state: CellState, robot: int, dx: float) -> None:
    start = state.q[robot].copy()
    end = start + np.r_[dx, 0.0, 0.0, np.zeros(5)]
    path = time_parameterize(np.array([start, end]), base_speed=0.5)
    state.add_move(Move(robot, path, f"{robot} by {dx}"), MoveStat("m", "straight", 0, 1, 1), end)


def test_initial_state_has_every_robot_at_its_spot_and_every_part_resting(task, state):
    assert state.spot_of == {r: r for r in range(task.robots)}
    assert set(state.resting) == {p.name for p in task.parts}
    assert state.held == {} and state.grip == {} and state.steps == [] and state.moves == 0


def test_a_taken_part_follows_the_tcp_and_rests_again_nowhere(task, state):
    part = task.parts[0].name
    world_T_part = state.resting[part]
    state.take(0, part, {part: world_T_part})
    assert part not in state.resting and state.grip == {0: part}
    dp, da = state.part_poses()[part].distance(world_T_part)
    assert dp < 1e-9 and da < 1e-9
    a_move(state, 0, 0.25)
    moved = state.part_poses()[part]
    assert moved.pos[0] == pytest.approx(world_T_part.pos[0] + 0.25)
    assert part not in state.part_poses(exclude_robot=0)
    assert state.carried == {0: state.held[0]}  # what the move carried, in the TCP frame
    assert state.let_go(0) == part and state.held == {} and state.grip == {}


def test_snapshot_is_a_deep_independent_copy(task, state):
    part = task.parts[0].name
    state.take(0, part, {part: state.resting[part]})
    state.stranded[1] = ("1 parks", None)
    state.released_pose[2] = Pose((1.0, 2.0, 0.0))
    a_move(state, 0, 0.1)
    snap = state.snapshot()
    before = (snap.q.copy(), {r: dict(h) for r, h in snap.held.items()}, dict(snap.resting))
    a_move(state, 0, 0.2)
    a_move(state, 1, -0.3)
    state.take(1, task.parts[1].name, {task.parts[1].name: state.resting[task.parts[1].name]})
    state.held[0].clear()
    state.spot_of.pop(0)
    state.stranded.clear()
    state.waits.append("x")
    state.released_pose.clear()
    state.holding_team = HoldingTeam("op", (1,), {})
    np.testing.assert_array_equal(snap.q, before[0])
    assert snap.held == before[1] and snap.resting == before[2]
    assert len(snap.steps) == len(snap.stats) == 1 and snap.moves == 1 and list(snap.carried) == [0]
    assert snap.spot_of == {r: r for r in range(task.robots)}
    assert snap.stranded == {1: ("1 parks", None)} and snap.waits == []
    assert snap.released_pose == {2: Pose((1.0, 2.0, 0.0))} and snap.holding_team is None
    assert snap.grip == {0: part}


def test_restoring_leaves_the_snapshot_untouched_so_it_restores_again(task, state):
    snap = state.snapshot()
    for _ in range(2):
        a_move(state, 0, 0.3)
        state.spot_of.pop(0)
        state.stranded[0] = ("0 parks", None)
        state.restore(snap)
        np.testing.assert_array_equal(state.q, snap.q)
        assert state.steps == [] and state.stats == [] and state.carried == {}
        assert state.moves == 0 and state.stranded == {}
        assert state.spot_of == {r: r for r in range(task.robots)}


def test_undone_moves_leave_no_trace(planned):
    task, session, *_ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    state = scheduler.initial_state()
    snap = state.snapshot()
    out = scheduler.spots[0].copy()
    out[:2] *= 0.7
    scheduler.parking.plan_move(state, 0, out, "0 out")
    scheduler.parking.park(state, 0, "0 back")
    assert len(state.steps) == 2 and state.carried
    state.restore(snap)
    assert state.steps == [] and state.stats == [] and state.carried == {}
    np.testing.assert_array_equal(state.q, scheduler.spots)
    assert state.spot_of == {r: r for r in range(task.robots)} and state.moves == 0


def test_two_holders_share_one_assembly_and_one_can_let_go(task, state):
    """Robot 0 takes the landing, robot 1 shares it: both hold it at the same world pose (each
    in its own TCP frame); robot 0 letting go leaves robot 1 holding it."""
    landing = task.parts[0].name
    pose = state.resting[landing]
    state.take(0, landing, {landing: pose})
    state.share(1, landing, {landing: pose})
    assert set(state.held) == {0, 1} and state.grip == {0: landing, 1: landing}
    assert landing not in state.resting
    assert max(state.part_poses()[landing].distance(pose)) < 1e-9
    assert max(state.part_poses(exclude_robot=0)[landing].distance(pose)) < 1e-9
    assert state.let_go(0) == landing
    assert state.held[1] and max(state.part_poses()[landing].distance(pose)) < 1e-9


def test_a_holder_of_a_shared_input_stays_or_is_refused(task, state):
    """A holder whose gripper already sits where the operation needs it stays (no move); one
    whose gripper is elsewhere would have to carry the assembly with the others: refused."""
    here = state.q[0].copy()
    member = Member(Variable(6, "stairs1", 1), 0, Holding(Label("riser1", 0), here))
    EventSequence._holds_on(state, member, "step2: robot 0 brings stairs1")
    elsewhere = here + np.r_[0.1, 0.0, 0.0, np.zeros(5)]
    member = Member(Variable(6, "stairs1", 1), 0, Holding(Label("riser1", 0), elsewhere))
    with pytest.raises(MotionPlanningError, match="100.0 mm from where"):
        EventSequence._holds_on(state, member, "step2: robot 0 brings stairs1")
