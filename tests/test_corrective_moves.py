"""The executor's corrective moves: an aimed insertion trades aim for clearance."""

import numpy as np
import pytest

from assembly_cell.cell.corrective_moves import KEEP_CLEAR_M, MAX_TRADE_M
from assembly_cell.cell.physics import ExecutionParams, _Runner
from assembly_cell.cell.world import World, robot_configuration
from assembly_cell.scenarios.builtin import builtin_task


@pytest.fixture(scope="module")
def setting():
    """stairs-2's two robots, robot 1 driven beside robot 0 (same yaw), the chassis 1.5 mm
    apart (0.57 m long, centres 0.5715 m apart), and a runner over that world."""
    world = World(builtin_task("stairs-2"))
    beside = robot_configuration(world, 0) + np.r_[0.5715, np.zeros(7)]
    return _Runner(world, ExecutionParams(), None), beside


def test_an_aim_next_to_a_neighbour_is_traded_for_the_clearance_missing(setting):
    """1.5 mm from the neighbour, 0.5 mm short of KEEP_CLEAR_M: the goal moves away from it
    (+x) until 2 mm are kept. The IK moves the base only part of the way with the gripper
    (its joints weigh less), so the goal moves a little more than the 0.5 mm missing, well
    inside MAX_TRADE_M; the gripper is at the moved goal, and the trade is recorded."""
    runner, beside = setting
    runner.corrections.clear()
    ik = runner.ik
    aim = ik.gripper_pose(1, beside)
    q = runner._keep_clear(1, beside, aim, np.zeros(8))
    assert ik.clearance(1, q, 0.01)[0] == pytest.approx(KEEP_CLEAR_M, abs=1e-6)
    moved = ik.gripper_pose(1, q).pos - aim.pos
    assert moved[0] > 0.0005 and np.abs(moved[1:]).max() < 1e-6
    assert [(r, k) for r, k, _ in runner.corrections] == [(1, "clearance")]
    assert runner.corrections[0][2] == pytest.approx(np.linalg.norm(moved), abs=1e-6)
    assert 0.0005 < runner.corrections[0][2] < 0.0006


def test_an_aim_already_clear_is_kept(setting):
    """10 mm further off, the configuration is returned as it is and nothing is recorded."""
    runner, beside = setting
    runner.corrections.clear()
    far = beside + np.r_[0.01, np.zeros(7)]
    q = runner._keep_clear(1, far, runner.ik.gripper_pose(1, far), np.zeros(8))
    assert np.array_equal(q, far) and not runner.corrections


def test_the_trade_never_moves_the_goal_more_than_its_cap(setting):
    """Believed 2 mm nearer (its sensed base), the robot would overlap the neighbour by 0.5 mm:
    2.5 mm are missing, the goal moves exactly MAX_TRADE_M away and the clearance kept is
    less than KEEP_CLEAR_M but 2 mm more than before: within the fasten's tolerance, no more."""
    runner, beside = setting
    runner.corrections.clear()
    believed = np.r_[-0.002, np.zeros(7)]
    ik = runner.ik
    aim = ik.gripper_pose(1, beside)
    q = runner._keep_clear(1, beside, aim, believed)
    assert runner.corrections[0][2] == pytest.approx(MAX_TRADE_M, abs=1e-9)
    assert np.linalg.norm(ik.gripper_pose(1, q).pos - aim.pos) == pytest.approx(
        MAX_TRADE_M, abs=1e-6
    )
    dist = ik.clearance(1, q + believed, 0.01)[0]
    assert 0.0015 < dist < KEEP_CLEAR_M


def test_the_base_compensation_is_kept_when_the_uncompensated_move_touches_too(setting):
    """Robot 1 standing still with its chassis 0.5 mm into robot 0's and its base sensed 2 mm
    off in y: the compensated move touches, but so would the uncompensated one (the chassis
    overlaps either way), so the arm's offset is kept: the arm-only IK's, which puts the
    gripper back at the commanded pose."""
    from assembly_cell.cell.correction import Line

    runner, beside = setting
    runner.current = 0
    into = beside - np.r_[0.002, np.zeros(7)]
    seen = np.r_[0.0, 0.002, np.zeros(6)]
    path = Line.between(into, into, 1.0)
    assert runner.ik.touches_robots(1, into + seen)
    arm = runner._compensation(1, path, seen, np.zeros(8))
    assert not arm[:3].any() and np.abs(arm[3:]).max() > 1e-3
    back = runner.ik.gripper_pose(1, into + seen + arm)
    assert back.distance(runner.ik.gripper_pose(1, into))[0] < 1e-5
