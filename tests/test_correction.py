"""Correction from sensed poses: the gripper IK, the blended path, the sensor noise."""

import numpy as np
import pytest

from assembly_cell.cell.correction import GripperIK, sensed, shifted
from assembly_cell.cell.world import World, robot_configuration
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.poses import Pose


@pytest.fixture(scope="module")
def world():
    return World(builtin_task("stairs-2"))


def test_ik_reaches_a_gripper_pose_a_few_millimetres_away(world):
    ik = GripperIK(world)
    q = robot_configuration(world, 0)
    q[3:] = [2.9671, 1.6, -2.2, 2.0, 2.9234]  # reaching forward, not at a joint limit
    moved = q + np.array([0.004, -0.003, 0.01, 0.0, 0.02, -0.01, 0.015, 0.0])
    target = ik.gripper_pose(0, moved)
    solved = ik.solve(0, q, target)
    assert solved is not None
    dp, da = ik.gripper_pose(0, solved).distance(target)
    assert dp < 1e-5 and da < 1e-4


def test_a_tilt_the_arm_cannot_take_leaves_a_residual_not_a_far_move():
    """The approach of a bracket pick recorded in a noisy simple-chair run (noise seed 0): the
    gripper points almost straight down, and the sensed pose asks for 4.4 mm and a 0.5 degree
    turn, partly a tilt out of the arm's plane that the 5-joint arm on its planar base cannot
    take. The least-squares IK gave up on it (30 iterations) or, run longer, moved the base
    0.22 m; the position-first IK puts the gripper exactly there, leaves the tilt as a
    0.29 degree residual and moves the base by 5.3 mm."""
    world = World(builtin_task("simple-chair"))
    ik = GripperIK(world)
    q = np.array(
        [
            2.251857294,
            0.429948394,
            -1.158784246,
            2.967059728,
            2.396412373,
            -2.052213031,
            3.172639101,
            4.867608907,
        ]
    )
    target = Pose(
        [2.444614218, -0.007673659, 0.134039809], [0.00260278, -0.38227314, 0.92403778, -0.00382663]
    )
    assert ik.gripper_pose(1, q).rotation[2, 2] < -0.99  # pointing down
    solved = ik.solve(1, q, target)
    assert solved is not None
    dp, da = ik.gripper_pose(1, solved).distance(target)
    assert dp < 1e-5 and 0.001 < da < 0.006
    assert np.linalg.norm(solved[:2] - q[:2]) < 0.01


def test_an_unreachable_pose_gives_none(world):
    ik = GripperIK(world)
    q = robot_configuration(world, 0)
    far = ik.gripper_pose(0, q)
    assert ik.solve(0, q, Pose(far.pos + [0.0, 0.0, 3.0], far.quat)) is None


def test_the_correction_is_blended_in_over_the_move():
    q0, q1 = np.zeros(8), np.r_[0.5, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0]
    path = time_parameterize([q0, q1])
    dq = np.r_[0.002, -0.001, 0.0, 0.0, 0.003, 0.0, 0.0, 0.0]
    out = shifted(path, dq)
    np.testing.assert_allclose(out.sample(0.0), q0)
    np.testing.assert_allclose(out.sample(out.duration), q1 + dq)
    np.testing.assert_allclose(out.sample(out.duration / 2), (q0 + q1 + dq) / 2)
    assert shifted(object(), dq) is None


def test_sensor_noise_has_the_stated_spread():
    pose = Pose(np.zeros(3), np.array([1.0, 0, 0, 0]))
    assert sensed(pose) is pose
    rng = np.random.default_rng(0)
    noise = (0.002, np.radians(1.0))
    errors = np.array([sensed(pose, rng, *noise).distance(pose) for _ in range(400)])
    # 3-D Gaussian of sigma 2 mm per axis: rms distance 2*sqrt(3) = 3.46 mm
    assert np.sqrt(np.mean(errors[:, 0] ** 2)) == pytest.approx(0.00346, rel=0.1)
    assert np.degrees(np.sqrt(np.mean(errors[:, 1] ** 2))) == pytest.approx(1.0, rel=0.15)


def test_a_move_after_a_correction_starts_where_it_left_the_robot():
    q0, q1 = np.zeros(8), np.r_[0.5, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0]
    path = time_parameterize([q0, q1])
    before = np.r_[0.0, 0.0, 0.0, 0.0, 0.002, 0.0, 0.0, 0.0]
    out = shifted(path, np.zeros(8), before)
    np.testing.assert_allclose(out.sample(0.0), q0 + before)
    np.testing.assert_allclose(out.sample(out.duration), q1)


def test_an_arm_only_solve_keeps_the_base_and_reaches_the_gripper_pose(world):
    """ARM_ONLY_WEIGHTS: the base stands 2 mm and 0.2 degrees off; the arm alone puts the
    gripper back where the base at its place would have it (position exact, the orientation
    within the 5-joint arm's residual)."""
    from assembly_cell.cell.correction import ARM_ONLY_WEIGHTS

    ik = GripperIK(world)
    q = robot_configuration(world, 0)
    q[3:] = [2.9671, 1.6, -2.2, 2.0, 2.9234]
    off = q + np.r_[0.002, -0.002, np.radians(0.2), np.zeros(5)]
    target = ik.gripper_pose(0, q)
    assert ik.gripper_pose(0, off).distance(target)[0] > 0.002
    solved = ik.solve(0, off, target, ARM_ONLY_WEIGHTS)
    assert solved is not None
    assert np.array_equal(solved[:3], off[:3])
    dp, da = ik.gripper_pose(0, solved).distance(target)
    assert dp < 1e-5 and da < 0.02
    assert np.abs(solved[3:] - q[3:]).max() < 0.05


def test_robot_contacts_on_the_scratch_copy(world):
    """touches_robots: the arm folded onto its own chassis touches itself; a robot driven onto
    another's base touches it, which only counts with `others`; the world's data is kept."""
    ik = GripperIK(world)
    before = world.data.qpos.copy()
    parked = [robot_configuration(world, i) for i in range(2)]
    assert not ik.touches_robots(0, parked[0])
    folded = np.r_[parked[0][:3], 0.486, 2.24, -0.711, 3.009, 2.721]
    assert ik.touches_robots(0, folded, others=False)
    onto = np.r_[parked[0][:3], parked[1][3:]]
    assert ik.touches_robots(1, onto)
    assert not ik.touches_robots(1, onto, others=False)
    assert np.array_equal(world.data.qpos, before)


def test_clearance_to_the_nearest_robot_on_the_scratch_copy(world):
    """clearance: robot 1 driven beside robot 0 at the same yaw, its chassis (0.57 m long) 5 mm
    past robot 0's centre plus 0.57 m, is 5 mm from it and pointed away along +x; 10 mm nearer
    it overlaps by 5 mm (negative), still pointed away; beyond the reach it reports the reach
    and no direction; the world's data is kept."""
    ik = GripperIK(world)
    before = world.data.qpos.copy()
    q0 = robot_configuration(world, 0)
    beside = q0 + np.r_[0.575, np.zeros(7)]
    dist, away = ik.clearance(1, beside, 0.01)
    assert dist == pytest.approx(0.005, abs=1e-9)
    np.testing.assert_allclose(away, [1.0, 0.0, 0.0], atol=1e-9)
    dist, away = ik.clearance(1, beside - np.r_[0.01, np.zeros(7)], 0.01)
    assert dist == pytest.approx(-0.005, abs=1e-9)
    np.testing.assert_allclose(away, [1.0, 0.0, 0.0], atol=1e-9)
    dist, away = ik.clearance(1, beside + np.r_[0.01, np.zeros(7)], 0.01)
    assert dist == 0.01 and not away.any()
    assert np.array_equal(world.data.qpos, before)
