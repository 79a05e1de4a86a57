"""The mover's validity query: planar answers agree with MuJoCo and keep the room's margin."""

import numpy as np

from planners.validity import PLANAR_PAD_M, MoverValidity
from scenarios.poses import Pose
from tests.conftest import CANDLE


def at(x, y=0.0, yaw=0.0, arm=CANDLE[3:]):
    return np.r_[x, y, yaw, arm]


def scene_with_a_standing_robot(checker):
    parts = {"plate": Pose([0.0, 1.0, 0.05])}
    return checker.motion_scene(others=[at(0.0)], world_T_parts=parts)


def test_answers_equal_mujoco_and_most_far_ones_are_planar(checker):
    scene = scene_with_a_standing_robot(checker)
    valid = MoverValidity(scene)
    valid.fix_arm(at(2.5))
    rng = np.random.default_rng(5)
    qs = [at(*rng.uniform(-2.5, 2.5, 2), yaw=rng.uniform(-np.pi, np.pi)) for _ in range(300)]
    for q in qs:
        assert valid(q) == (not scene.collides(q))
    assert valid.planar > 150


def test_another_arm_or_a_colliding_reference_gets_no_planar_answer(checker):
    scene = scene_with_a_standing_robot(checker)
    valid = MoverValidity(scene)
    valid.fix_arm(at(0.3))  # inside the standing robot: no reach for this arm
    assert not valid(at(0.3))
    assert valid(at(2.5))
    assert valid.planar == 0
    other_arm = at(2.5, arm=CANDLE[3:] + 0.01)
    valid.fix_arm(at(2.5))
    assert valid(other_arm) and valid.planar == 0


def test_planar_answers_keep_the_rooms_margin(checker):
    """The room test refuses everything: every True is planar, and only beyond the margin."""
    scene = scene_with_a_standing_robot(checker)
    valid = MoverValidity(scene, room=lambda q: False, margin=0.5)
    valid.fix_arm(at(2.5))
    reach = scene.planar_reach(at(2.5))
    # Along +x the nearest standing geom is the robot's own chassis (bounding circle 0.3408 m).
    edge = reach + 0.3408 + 0.5 + PLANAR_PAD_M
    assert not valid(at(edge - 0.05))
    assert valid(at(edge + 0.05))
    assert valid.planar == 1
