"""The carry planner: holders' configurations along an assembly's path (no physics)."""

import math

import numpy as np
import pytest
from carry_cell import AWAY, BAR, HEIGHT, LIFTED, START, end_grasps

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import HOME, world_T_tcp_matrix
from assembly_cell.cell.statics import ArmStatics
from assembly_cell.cell.world import World
from assembly_cell.planners.motion.carry import (
    CarryLimits,
    plan_carry,
    slerp_between,
)
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose, rpy_to_quat

UP = LIFTED


@pytest.fixture(scope="module")
def checker():
    return CollisionChecker(World([BAR], robots=2))


@pytest.fixture(scope="module")
def lifted(checker):
    q0, q1 = end_grasps()
    lift = plan_carry(checker, [q0, q1], ["bar", "bar"], [BAR], {"bar": START}, [START, UP])
    assert lift.found
    return lift


def test_the_grippers_stay_fixed_to_the_assembly_all_along(checker, lifted):
    """A lift of 0.08 m then a carry 0.36 m sideways, 0.03 m up and 30 degrees round: at every
    checked sample both TCPs sit where the assembly's motion takes them (FK to 1e-9), the
    bases ride along with the planar motion and the arm joints never jump."""
    e0, e1 = lifted.sample_configs[:, -1]
    carry = plan_carry(checker, [e0, e1], ["bar", "bar"], [BAR], {"bar": UP}, [UP, AWAY])
    assert carry.found
    for plan, start in ((lifted, START), (carry, UP)):
        tcp0 = [world_T_tcp_matrix(q) for q in plan.sample_configs[:, 0]]
        for k, pose in enumerate(plan.samples):
            motion = (pose @ start.inverse()).matrix()
            for i in range(2):
                got = world_T_tcp_matrix(plan.sample_configs[i, k])
                np.testing.assert_allclose(got, motion @ tcp0[i], atol=1e-9)
        steps = np.abs(np.diff(plan.sample_configs[..., 3:], axis=1)).max()
        assert steps <= CarryLimits().max_joint_step
    # 0.36 m at 1 cm and 30 degrees at 0.02 rad: 37 segments, so 38 samples
    assert len(carry.samples) == 38
    np.testing.assert_allclose(
        carry.sample_configs[:, -1, 2], [math.radians(30), math.pi + math.radians(30)], atol=1e-12
    )
    # the lift leaves the bases where they are; the arms take the height
    np.testing.assert_allclose(lifted.sample_configs[:, -1, :3], lifted.sample_configs[:, 0, :3])
    assert lifted.sample_configs[0, -1, 4] < lifted.sample_configs[0, 0, 4]


def test_the_holders_share_one_clock_within_the_speed_limits(lifted):
    """Both paths have the same times; the lift of 0.08 m at 0.1 m/s takes 0.8 s at constant
    speed, 1.2 s eased; no joint moves faster than half the arm's 1.57 rad/s."""
    a, b = lifted.paths()
    np.testing.assert_array_equal(a.times, b.times)
    assert lifted.duration == pytest.approx(1.2, abs=1e-9)
    speed = np.abs(np.diff(lifted.configs[..., 3:], axis=1)) / np.diff(lifted.times)[:, None]
    assert speed.max() <= CarryLimits().joint_velocity * 1.5 + 1e-9
    # eased: over the first 25 ms of 1.2 s (u = 1/48) the speed is (3 u - 2 u^2) / 1.5 =
    # 0.041 of the peak in progress; the arm joints, linear between 1 cm samples, within 0.06
    first = np.abs(lifted.configs[:, 1, 3:] - lifted.configs[:, 0, 3:]).max() / 0.025
    assert first < 0.06 * speed.max()
    mid = lifted.assembly_at(lifted.duration / 2)
    assert mid.pos[2] == pytest.approx(HEIGHT / 2 + 0.04, abs=1e-9)


def test_the_static_loads_are_the_arms_shares_of_the_weight(lifted):
    """Each end holds half of 0.806 kg (3.955 N) and no moment (the minimum-norm shares of a
    symmetric hold): on joint 2, whose axis is 0.033 m ahead of joint 1 while the TCP is 0.20 m
    ahead of it, that is 3.955 N x 0.167 m = 0.660 N m more than the arm's own links need;
    the two mirrored holders alike."""
    statics = ArmStatics()
    for k in (0, -1):
        for i in range(2):
            q = lifted.sample_configs[i, k]
            loaded = lifted.loads[i, k] * statics.effort
            own = np.abs(statics.torques(q))
            assert loaded[1] - own[1] == pytest.approx(BAR.mass * 9.81 / 2 * 0.167, abs=2e-3)
    np.testing.assert_allclose(lifted.loads[0], lifted.loads[1], atol=1e-9)
    assert lifted.loads.max() < 0.6


def test_a_lift_out_of_reach_fails_where_the_arms_give_out(checker):
    q0, q1 = end_grasps()
    high = Pose(START.pos + [0.0, 0.0, 0.40])
    out = plan_carry(checker, [q0, q1], ["bar", "bar"], [BAR], {"bar": START}, [START, high])
    assert not out.found and "out of reach" in out.reason
    assert 10 < out.sample < 40


def test_a_standing_robot_in_the_way_is_reported(checker):
    """A robot standing (arm folded) 0.45 m to the side of the bar: carried 0.30 m towards it
    and 0.05 m up, the bar meets its chassis (0.27 m to 0.63 m from the bar's start line)."""
    q0, q1 = end_grasps()
    blocker = np.r_[0.0, 0.45, 0.0, HOME]
    sideways = Pose(START.pos + [0.0, 0.30, 0.05])
    out = plan_carry(
        checker, [q0, q1], ["bar", "bar"], [BAR], {"bar": START}, [START, sideways], [blocker]
    )
    assert not out.found and "standing robot 0" in out.reason
    clear = plan_carry(
        checker, [q0, q1], ["bar", "bar"], [BAR], {"bar": START}, [START, UP], [blocker]
    )
    assert clear.found


def test_bad_input_is_one_clear_error(checker):
    q0, q1 = end_grasps()
    with pytest.raises(InputError, match="as many grasped parts"):
        plan_carry(checker, [q0, q1], ["bar"], [BAR], {"bar": START}, [START, UP])
    with pytest.raises(InputError, match="2 or more poses"):
        plan_carry(checker, [q0, q1], ["bar", "bar"], [BAR], {"bar": START}, [START])
    with pytest.raises(InputError, match="must be positive"):
        CarryLimits(speed_m_s=0.0)


def test_slerp_between_halves_a_turn():
    a, b = Pose(), Pose((0.2, 0.0, 0.0), rpy_to_quat(0.0, 0.0, math.pi / 2))
    mid = slerp_between(a, b, 0.5)
    assert mid.pos.tolist() == pytest.approx([0.1, 0.0, 0.0])
    assert mid.distance(Pose((0.1, 0, 0), rpy_to_quat(0, 0, math.pi / 4)))[1] < 1e-12
