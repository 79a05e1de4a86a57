"""YouBot kinematics: FK by hand, IK round trips (scalar and batch), unreachable poses, base
placement (line, circle, over-the-top share), bad input."""

import math

import numpy as np
import pytest

from assembly_cell.cell import kinematics as k
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose, rpy_to_quat


def wrapped_distance(a, b) -> float:
    return float(np.abs(np.remainder(np.asarray(a) - b + np.pi, 2 * np.pi) - np.pi).max())


def assert_same_transform(a, b, tol=1e-9):
    assert np.abs(np.asarray(a) - np.asarray(b)).max() <= tol


def random_config(rng) -> np.ndarray:
    return np.concatenate(
        [
            rng.uniform(-3, 3, 2),
            rng.uniform(-np.pi, np.pi, 1),
            rng.uniform(k.HARDWARE_LOWER, k.HARDWARE_UPPER),
        ]
    )


def test_candle_by_hand():
    """Arm straight up (every URDF offset cancelled): TCP above joint 1, at the summed lengths.

    Height above the floor: base 0.0815 + mount 0.046 + joint-1 offset 0.096 + shoulder 0.019
    + upper arm 0.155 + forearm 0.135 + wrist 0.130 + TCP 0.0564 = 0.7189 m.
    Ahead of the base centre: mount 0.143 + joint-1 offset 0.024 (the joint-1 axis, 0.167)
    + shoulder 0.033 - wrist offset 0.002 = 0.198 m, i.e. 0.031 m ahead of the joint-1 axis.
    """
    candle = np.array([k.Q1_ZERO, k.Q2_ZERO, k.Q3_ZERO, k.Q4_ZERO, k.Q5_ZERO])
    assert k.in_hardware_limits(candle)
    world_T_tcp = k.world_T_tcp_matrix(np.concatenate([[0.0, 0.0, 0.0], candle]))
    np.testing.assert_allclose(world_T_tcp[:3, 3], [0.198, 0.0, 0.7189], atol=1e-12)
    np.testing.assert_allclose(world_T_tcp[:3, :3], np.eye(3), atol=1e-12)
    base_T_tcp = k.arm_base_T_tcp_matrix(candle)
    np.testing.assert_allclose(base_T_tcp[:3, 3], [0.024 + 0.031, 0.0, 0.5914], atol=1e-12)
    # The published, rounded candle agrees to a millimetre, joint 1 turned 1 degree off straight
    rounded = k.arm_base_T_tcp_matrix(k.CANDLE)
    assert rounded[2, 3] == pytest.approx(0.5914, abs=1e-3)
    assert math.hypot(rounded[0, 3] - 0.024, rounded[1, 3]) == pytest.approx(0.031, abs=1e-3)


def test_base_pose_moves_and_turns_the_tcp():
    q_arm = np.array([k.Q1_ZERO, k.Q2_ZERO, k.Q3_ZERO, k.Q4_ZERO, k.Q5_ZERO])
    world_T_tcp = k.world_T_tcp_matrix(np.concatenate([[1.0, 2.0, np.pi / 2], q_arm]))
    np.testing.assert_allclose(world_T_tcp[:3, 3], [1.0, 2.198, 0.7189], atol=1e-12)


def test_pose_and_batch_agree_with_matrix():
    rng = np.random.default_rng(5)
    qs = np.array([random_config(rng) for _ in range(200)])
    batch = k.world_T_tcp_batch(qs)
    assert batch.shape == (200, 4, 4)
    for q, world_T_tcp in zip(qs, batch, strict=True):
        assert_same_transform(world_T_tcp, k.world_T_tcp_matrix(q), 1e-12)
        assert_same_transform(k.world_T_tcp(q).matrix(), world_T_tcp, 1e-12)
        world_T_arm_base = k.world_T_arm_base_matrix(q[:3])
        assert_same_transform(world_T_arm_base @ k.arm_base_T_tcp_matrix(q[3:]), world_T_tcp)


def test_ik_round_trip_over_random_reachable_poses():
    rng = np.random.default_rng(0)
    counts = np.zeros(9, dtype=int)
    branches = set()
    for _ in range(2500):
        q_arm = rng.uniform(k.HARDWARE_LOWER, k.HARDWARE_UPPER)
        base_T_tcp = k.arm_base_T_tcp_matrix(q_arm)
        solutions = k.arm_ik(base_T_tcp)
        counts[len(solutions)] += 1
        assert min(wrapped_distance(q, q_arm) for q in solutions) < 1e-7
        for q in solutions:
            assert k.in_hardware_limits(q)
            assert_same_transform(k.arm_base_T_tcp_matrix(q), base_T_tcp)
        plane = math.atan2(base_T_tcp[1, 3], base_T_tcp[0, 3] - k.JOINT1_OFFSET[0])
        branches |= {round(wrapped_distance(k.Q1_ZERO - q[0], plane) / np.pi) for q in solutions}
    assert counts[0] == 0
    assert counts[2:].sum() > 0, "elbow up and down both reachable somewhere"
    assert branches == {0, 1}, "facing and over-the-top joint-1 branches both appear"


def test_ik_accepts_pose_and_finds_every_distinct_solution():
    q_arm = np.array([2.5, 1.2, -2.0, 1.6, 3.0])
    solutions = k.arm_ik(k.arm_base_T_tcp(q_arm))
    assert any(wrapped_distance(q, q_arm) < 1e-6 for q in solutions)
    for i, a in enumerate(solutions):
        for b in solutions[i + 1 :]:
            assert np.abs(a - b).max() > 1e-9


def test_unreachable_poses_give_no_solution():
    far = np.eye(4)
    far[:3, 3] = [0.8, 0.0, 0.3]
    assert k.arm_ik(far) == []
    too_high = np.eye(4)
    too_high[:3, 3] = [0.05, 0.0, 0.7]
    assert k.arm_ik(too_high) == []
    # an in-plane side pose, then its approach turned out of the arm plane by 1e-6 rad
    q_arm = np.array([2.6, 1.3, -1.2, 1.4, 2.9])
    base_T_tcp = k.arm_base_T_tcp_matrix(q_arm)
    assert k.arm_ik(base_T_tcp)
    turn = 1e-6
    rz = np.array([[np.cos(turn), -np.sin(turn), 0], [np.sin(turn), np.cos(turn), 0], [0, 0, 1]])
    tilted = base_T_tcp.copy()
    tilted[:3, :3] = rz @ base_T_tcp[:3, :3]
    assert math.hypot(*base_T_tcp[:2, 2]) > 0.1
    assert k.arm_ik(tilted) == []
    shifted = base_T_tcp.copy()
    plane = math.atan2(base_T_tcp[1, 3], base_T_tcp[0, 3] - k.JOINT1_OFFSET[0])
    shifted[:2, 3] += 1e-6 * np.array([-np.sin(plane), np.cos(plane)])
    assert k.arm_ik(shifted) == []


def roll_about_approach(base_T_tcp, angle):
    c, s = np.cos(angle), np.sin(angle)
    return base_T_tcp @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def test_batch_ik_agrees_with_scalar_ik():
    """arm_ik_batch lists, pose by pose, exactly arm_ik's solutions in arm_ik's order."""
    rng = np.random.default_rng(7)
    poses = [
        k.arm_base_T_tcp_matrix(rng.uniform(k.HARDWARE_LOWER, k.HARDWARE_UPPER))
        for _ in range(1500)
    ]
    candle = np.array([k.Q1_ZERO, k.Q2_ZERO, k.Q3_ZERO, k.Q4_ZERO, k.Q5_ZERO])
    straight_elbow = np.array([2.6, 1.3, k.Q3_ZERO, 1.4, 2.9])
    far = np.eye(4)
    far[:3, 3] = [0.8, 0.0, 0.3]
    on_axis_down = np.diag([1.0, -1.0, -1.0, 1.0])
    on_axis_down[:3, 3] = [k.JOINT1_OFFSET[0], 0.0, 0.1]
    q_arm = np.array([2.6, 1.3, -1.2, 1.4, 2.9])
    in_gap = roll_about_approach(k.arm_base_T_tcp_matrix(q_arm), q_arm[4] - 6.0)
    poses += [
        k.arm_base_T_tcp_matrix(candle),
        k.arm_base_T_tcp_matrix(straight_elbow),
        far,
        on_axis_down,
        in_gap,
    ]
    solutions, index = k.arm_ik_batch(np.array(poses))
    assert solutions.shape == (len(index), 5)
    assert np.all(np.diff(index) >= 0)
    counts = []
    for i, pose in enumerate(poses):
        scalar = k.arm_ik(pose)
        batch = solutions[index == i]
        assert len(batch) == len(scalar)
        for a, b in zip(batch, scalar, strict=True):
            assert np.abs(a - b).max() <= 1e-12
        counts.append(len(scalar))
    assert counts[-3] == 0, "out of reach"
    assert counts[-4] >= 1, "straight elbow reached"
    assert {0, 1, 2} <= set(counts), "no, one and several solutions all exercised"
    empty, none = k.arm_ik_batch(np.zeros((0, 4, 4)))
    assert empty.shape == (0, 5) and none.shape == (0,)


def test_every_hardware_range_is_narrower_than_a_turn():
    """The IK keeps one 2 pi alternative per joint: correct only while no range spans a turn."""
    span = k.HARDWARE_UPPER - k.HARDWARE_LOWER
    assert np.all(span < 2 * np.pi - 1e-6)


def test_joint5_gap_is_unreachable_on_that_branch():
    """Joint 5 covers 0.1106..5.6416 rad: a roll needing q5 in the gap fails on this branch
    (rolling the TCP by d about its approach turns q5 into q5 - d); the over-the-top branch
    turns joint 5 by pi and may still reach it."""
    q_arm = np.array([2.6, 1.3, -1.2, 1.4, 2.9])
    base_T_tcp = k.arm_base_T_tcp_matrix(q_arm)
    for q5 in (6.0, 6.2, 0.05):
        rolled = roll_about_approach(base_T_tcp, q_arm[4] - q5)
        assert all(wrapped_distance(q[0], q_arm[0]) > 1.0 for q in k.arm_ik(rolled))
    for q5 in (0.2, 3.0, 5.5):
        rolled = roll_about_approach(base_T_tcp, q_arm[4] - q5)
        solutions = k.arm_ik(rolled)
        assert any(wrapped_distance(q, np.r_[q_arm[:4], q5]) < 1e-7 for q in solutions)


SIDE = Pose([1.0, 0.5, 0.3], rpy_to_quat(0.0, np.pi / 2, 0.0))  # approach +x, horizontal
TOP = Pose([1.0, 0.5, 0.05], rpy_to_quat(np.pi, 0.0, 0.3))  # approach straight down
TILTED = Pose([0.0, 0.0, 0.25], rpy_to_quat(0.0, 2.3, 0.7))  # down and sideways


@pytest.mark.parametrize("target", [SIDE, TOP, TILTED], ids=["side", "top", "tilted"])
def test_grasp_configurations_reach_their_target(target):
    configs = k.grasp_configurations(target, 8, np.random.default_rng(2))
    assert configs
    for q in configs:
        assert q.shape == (8,)
        assert k.in_hardware_limits(q[3:])
        assert_same_transform(k.world_T_tcp_matrix(q), target.matrix())
    again = k.grasp_configurations(target, 8, np.random.default_rng(2))
    assert all(np.array_equal(a, b) for a, b in zip(configs, again, strict=True))
    bases = k.base_placements(target, 8, np.random.default_rng(2))
    assert 1 <= len(bases) <= 8
    for base in bases:
        assert k.ik_for_base(target, base)


def test_side_grasp_bases_stand_on_the_line_against_the_approach():
    bases = k.base_placements(SIDE, 6, np.random.default_rng(4))
    assert len(bases) >= 3
    axes = bases[:, :2] + k.JOINT1_FORWARD * np.c_[np.cos(bases[:, 2]), np.sin(bases[:, 2])]
    # approach is +x: joint-1 axes on y = 0.5, behind the grasp point (x < 1.0)
    np.testing.assert_allclose(axes[:, 1], 0.5, atol=1e-12)
    assert np.all(axes[:, 0] < 1.0)
    distances = 1.0 - axes[:, 0]
    assert distances.max() - distances.min() > 0.05, "distances spread across the band"
    assert distances.max() < 0.29 + k.TOOL_LENGTH + k.SHOULDER_FORWARD


def test_top_grasp_bases_sample_the_circle():
    bases = k.base_placements(TOP, 12, np.random.default_rng(4))
    assert len(bases) >= 6
    axes = bases[:, :2] + k.JOINT1_FORWARD * np.c_[np.cos(bases[:, 2]), np.sin(bases[:, 2])]
    bearings = np.arctan2(axes[:, 1] - 0.5, axes[:, 0] - 1.0)
    assert np.ptp(np.unwrap(np.sort(bearings))) > np.pi, "headings spread around the point"


def over_the_top(target_xy, bases) -> np.ndarray:
    """Whether each base reaches over the top: the target lies behind its joint-1 axis."""
    heading = np.c_[np.cos(bases[:, 2]), np.sin(bases[:, 2])]
    axes = bases[:, :2] + k.JOINT1_FORWARD * heading
    return np.sum((np.asarray(target_xy) - axes) * heading, axis=1) < 0


def test_placement_sampler_property_every_solution_reaches_its_target():
    """Over random reachable targets: the placements base_placements draws are those
    grasp_configurations solves, every solution at each is kept (the scalar ik_for_base
    agrees), each lies within the limits and reaches the target by FK, and most targets get
    their whole budget of placements (sampling may miss a narrow band when n is small)."""
    rng = np.random.default_rng(11)
    trials, full = 60, 0
    for trial in range(trials):
        target = k.world_T_tcp_matrix(random_config(rng))
        n = int(rng.integers(1, 13))
        configs = k.grasp_configurations(target, n, np.random.default_rng(trial))
        bases = k.base_placements(target, n, np.random.default_rng(trial))
        assert len(bases) <= n
        full += len(bases) == n
        expected = [q for base in bases for q in k.ik_for_base(target, base)]
        assert len(configs) == len(expected) >= len(bases)
        for got, want in zip(configs, expected, strict=True):
            assert np.abs(got - want).max() <= 1e-12
            assert k.in_hardware_limits(got[3:])
            assert_same_transform(k.world_T_tcp_matrix(got), target)
    assert full >= 0.75 * trials


def test_both_placement_variants_are_sampled_facing_first():
    bases = k.base_placements(TOP, 24, np.random.default_rng(0))
    assert len(bases) == 24
    over = over_the_top(TOP.pos[:2], bases)
    assert 0 < over.sum() < 24
    assert not over[: 24 - over.sum()].any(), "facing placements first"
    # joint 5 would need 6.0 rad (its gap) facing the target; over the top turns it by pi
    q = np.array([0.0, 0.0, 0.0, 2.6, 1.3, -1.2, 1.4, 0.3])
    in_gap = roll_about_approach(k.world_T_tcp_matrix(q), q[7] - 6.0)
    bases = k.base_placements(in_gap, 6, np.random.default_rng(0))
    assert len(bases) == 6 and over_the_top(in_gap[:2, 3], bases).all()


def test_unreachable_target_has_no_placement():
    high = Pose([0.0, 0.0, 1.2], rpy_to_quat(np.pi, 0.0, 0.0))
    assert len(k.base_placements(high, 5, np.random.default_rng(0))) == 0
    assert k.grasp_configurations(high, 5, np.random.default_rng(0)) == []


def test_batch_over_targets_is_each_target_alone():
    """grasp_configurations_batch, target i drawing from generator i: per target exactly (bit
    for bit) what the scalar ik_for_base finds at the placements base_placements draws from
    that generator alone, in that order; an unreachable target gets none, in its place."""
    high = Pose([0.0, 0.0, 1.2], rpy_to_quat(np.pi, 0.0, 0.0))
    rng = np.random.default_rng(5)
    targets = [SIDE, high, TOP, TILTED] + [
        k.world_T_tcp_matrix(random_config(rng)) for _ in range(6)
    ]
    batch = k.grasp_configurations_batch(targets, 7, [np.random.default_rng(i) for i in range(10)])
    assert len(batch) == len(targets) and len(batch[1]) == 0
    for i, target in enumerate(targets):
        bases = k.base_placements(target, 7, np.random.default_rng(i))
        expected = np.array([q for b in bases for q in k.ik_for_base(target, b)]).reshape(-1, 8)
        assert batch[i].shape == expected.shape
        assert np.abs(batch[i] - expected).max(initial=0.0) <= 1e-12
    assert sum(len(b) for b in batch) > 40
    assert k.grasp_configurations_batch([], 3, []) == []
    with pytest.raises(InputError, match="generators"):
        k.grasp_configurations_batch([SIDE, TOP], 3, [np.random.default_rng(0)])


@pytest.mark.parametrize(
    "call",
    [
        lambda: k.world_T_tcp([0.0] * 7),
        lambda: k.world_T_tcp_matrix([0.0, 0.0, np.nan, 1, 1, -1, 1, 1]),
        lambda: k.arm_base_T_tcp([1.0, 1.0, -1.0, np.inf, 1.0]),
        lambda: k.world_T_tcp_batch(np.zeros((3, 7))),
        lambda: k.world_T_tcp_batch(np.full((2, 8), np.nan)),
        lambda: k.arm_ik(np.zeros((4, 4))),
        lambda: k.arm_ik(np.eye(3)),
        lambda: k.arm_ik(np.full((4, 4), np.nan)),
        lambda: k.arm_ik("pose"),
        lambda: k.arm_ik_batch(np.eye(4)),
        lambda: k.arm_ik_batch(np.zeros((2, 4, 4))),
        lambda: k.arm_ik_batch(np.full((1, 4, 4), np.nan)),
        lambda: k.arm_ik_batch("poses"),
        lambda: k.base_placements(SIDE, 0, np.random.default_rng(0)),
        lambda: k.base_placements(SIDE, 3, 42),
        lambda: k.grasp_configurations(SIDE, 2.5, np.random.default_rng(0)),
        lambda: k.ik_for_base(SIDE, [0.0, np.nan, 0.0]),
        lambda: k.in_hardware_limits([1.0, 2.0]),
    ],
)
def test_bad_input_raises_input_error(call):
    with pytest.raises(InputError):
        call()


def test_constants_match_youbot_md():
    np.testing.assert_array_equal(k.HARDWARE_LOWER, [0.0101, 0.0101, -5.0266, 0.0221, 0.1106])
    np.testing.assert_array_equal(k.HARDWARE_UPPER, [5.8401, 2.6180, -0.0157, 3.4292, 5.6416])
    assert np.all(k.HARDWARE_LOWER > k.URDF_LOWER) and np.all(k.HARDWARE_UPPER < k.URDF_UPPER)
    assert math.isclose(k.JOINT_VELOCITY_LIMIT, np.pi / 2)
    assert math.isclose(k.FINGER_OPENING_MAX, 0.023)
    assert math.isclose(k.JOINT1_FORWARD, 0.167)
    assert math.isclose(k.TOOL_LENGTH, 0.130 + 0.0564)
    with pytest.raises(ValueError):
        k.HARDWARE_LOWER[0] = 0.0
