"""The move cascade: segments at a resolution, dog-legs, yaw unwrapping, and moves recorded
with their method, validity checks and timing."""

import math

import numpy as np
import pytest

from assembly_cell.cell.kinematics import HOME, ik_for_base, world_T_tcp
from assembly_cell.cell.steps import Move
from assembly_cell.planners.motion.planning import Resolution
from assembly_cell.planners.scheduling.cascade import (
    cartesian_waypoints,
    dog_legs,
    polyline_valid,
    segment,
    still_tcp_waypoints,
    toward,
)
from assembly_cell.planners.scheduling.errors import MotionPlanningError
from assembly_cell.planners.scheduling.scheduler import Scheduler
from assembly_cell.scenarios.poses import Pose, rpy_to_quat

RES = Resolution(base_m=0.02, angle_rad=math.radians(3.0))


def test_segment_steps_no_further_than_the_resolution_and_turns_the_short_way():
    a = np.r_[0.0, 0.0, 3.0, np.zeros(5)]
    b = np.r_[0.1, 0.0, -3.0, np.zeros(5)]
    seg = segment(a, b, RES)
    np.testing.assert_array_equal(seg[0], a)
    steps = np.diff(seg, axis=0)
    assert len(seg) == 7  # the yaw's 2 pi - 6 = 0.283 rad at 3 deg: 6 steps (the base's 5)
    assert np.all(np.linalg.norm(steps[:, :2], axis=1) <= RES.base_m + 1e-12)
    assert np.all(np.abs(steps[:, 2]) <= RES.angle_rad + 1e-12)
    assert np.all(steps[:, 2] > 0)  # 3 -> 2 pi - 3 rather than back through 0
    assert seg[-1][2] == pytest.approx(2 * math.pi - 3.0)


def test_polyline_is_none_when_one_state_is_invalid():
    a, b = np.zeros(8), np.r_[0.1, np.zeros(7)]
    assert len(polyline_valid([a, b], lambda q: True, RES)) == 6
    assert polyline_valid([a, b], lambda q: q[0] < 0.05, RES) is None


def test_dog_legs_tuck_the_arm_only_when_empty():
    a, b = np.r_[0.0, 0.0, 0.0, np.ones(5)], np.r_[1.0, 1.0, 0.5, 2 * np.ones(5)]
    empty, carrying = dog_legs(a, b, False), dog_legs(a, b, True)
    assert len(empty) == 4 and len(carrying) == 3
    np.testing.assert_array_equal(empty[1][1], np.r_[b[:3], a[3:]])  # base first
    np.testing.assert_array_equal(empty[2][1], np.r_[a[:3], b[3:]])  # arm first
    np.testing.assert_array_equal(empty[3][1], np.r_[a[:3], HOME])


def test_toward_takes_the_goal_yaw_within_pi_of_the_start():
    start = np.r_[0.0, 0.0, 3.0, np.zeros(5)]
    goal = toward(start, np.r_[0.0, 0.0, -3.0, np.zeros(5)])
    assert goal[2] == pytest.approx(2 * math.pi - 3.0)


def test_cartesian_waypoints_keep_the_tcp_on_the_line(planned):
    task, _, plan, *_ = planned
    q = next(iter(plan.values.values())).config
    tcp = world_T_tcp(q)
    scheduler = Scheduler(task, planned[1].checker)
    up = scheduler.nearby.backed_off(scheduler.initial_state(), 0, q)
    points = cartesian_waypoints(q, up)
    assert points is not None and len(points) >= 3
    line = world_T_tcp(up).pos - tcp.pos
    for p in points:
        off = world_T_tcp(p).pos - tcp.pos
        assert np.linalg.norm(np.cross(off, line)) / np.linalg.norm(line) < 1e-6


def test_a_planned_move_records_its_method_and_checks(planned):
    task, session, *_ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    cascade, state = scheduler.cascade, scheduler.initial_state()
    goal = scheduler.spots[0].copy()
    goal[:2] *= 0.8
    cascade.plan(state, 0, goal, "in")
    # the base alone moves, far from everything: answered in the plane, no MuJoCo check
    assert [(s.name, s.method, s.checks) for s in state.stats] == [("in", "straight", 0)]
    (move,) = state.steps
    assert isinstance(move, Move) and move.robot == 0
    assert state.stats[0].duration_s == pytest.approx(move.path.duration)
    np.testing.assert_allclose(state.q[0], goal)
    bent = goal.copy()
    bent[4] += 0.2  # 0.2 rad at 3 deg: 4 steps, the 3 between the ends checked in MuJoCo,
    # then the room at the 5 waypoints for the sweep (planners.motion.sweep; far from
    # everything, no segment is split)
    before = session.checker.counts["motion"]
    cascade.plan(state, 0, bent, "bend")
    stat = state.stats[-1]
    assert (stat.method, stat.checks) == ("straight", 3 + 5)
    assert session.checker.counts["motion"] - before >= stat.checks
    assert cascade.attempts == 2 and state.moves == 2 and stat.planning_s > 0


def test_an_invalid_goal_raises_naming_the_move_and_its_exclude_key(planned):
    task, session, *_ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    state = scheduler.initial_state()
    with pytest.raises(MotionPlanningError) as info:
        scheduler.cascade.plan(state, 0, scheduler.spots[1], "onto robot 1", exclude=("k",))
    assert info.value.move == "onto robot 1" and info.value.exclude == ("k",)
    assert "robot1" in str(info.value) and state.steps == []


def test_a_base_moves_under_a_still_gripper():
    # a side grasp 0.55 m ahead at 0.30 m; the base moves 5 cm forward under it
    target = Pose((0.55, 0.0, 0.30), rpy_to_quat(0.0, math.pi / 2, 0.0))
    (start,) = ik_for_base(target, np.zeros(3))
    (goal,) = ik_for_base(target, np.array([0.05, 0.0, 0.0]))
    points = still_tcp_waypoints(start, goal)
    # 5 cm of base at 1 cm a step: 6 waypoints, the TCP still at every one
    assert points is not None and len(points) == 6
    np.testing.assert_allclose(points[:, 0], np.linspace(0.0, 0.05, 6), atol=1e-12)
    for q in points:
        dp, da = world_T_tcp(q).distance(target)
        assert dp < 1e-9 and da < 1e-9
    # the straight joint segment between the same ends lets the TCP wander (1.3 mm here)
    middle = world_T_tcp(0.5 * (start + goal))
    assert middle.distance(target)[0] > 0.001
    moved = goal.copy()
    moved[7] += 0.1
    assert still_tcp_waypoints(start, moved) is None
