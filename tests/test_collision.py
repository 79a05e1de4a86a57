"""Collision queries on hand-built cases with known answers, pre-check soundness, bad input."""

import numpy as np
import pytest

from assembly_cell.cell import world as W
from assembly_cell.cell.kinematics import HARDWARE_LOWER, HARDWARE_UPPER
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose, axis_angle_quat
from tests.conftest import CANDLE

# Arm turned backwards (joint 1 at 0.486) and bent down (joint 2 at 2.24): gripper on the chassis.
FOLDED_ONTO_CHASSIS = np.array([0.0, 0.0, 0.0, 0.486, 2.24, -0.711, 3.009, 2.721])
# The candle tilted forward at joint 2 (to 2.6) and bent down at the elbow (to -1.0): the
# gripper reaches 9 cm below the floor.
INTO_FLOOR = np.r_[0.0, 0.0, 0.0, CANDLE[3], 2.6, -1.0, CANDLE[6:]]


def at(q, x=0.0, y=0.0, yaw=0.0):
    return np.r_[x, y, yaw, q[3:]]


def test_robots_three_metres_apart_are_free(checker, candle):
    assert not checker.robots_collide(candle, at(candle, x=3.0))
    assert not checker.may_touch(candle, at(candle, x=3.0))


def test_robots_side_by_side_keep_the_base_clearance(checker, candle):
    """The wheels (radius 0.0475 m, 0.035 m half-width, axles 0.158 m off the centre line)
    reach 0.193 m to each side: two robots side by side touch at 0.386 m between their
    centres, and a plan keeps BASE_CLEARANCE_M (8 mm) more between the wheels, which move
    with the base."""
    from assembly_cell.cell.collision import BASE_CLEARANCE_M, ROBOT_CLEARANCE_M

    assert (ROBOT_CLEARANCE_M, BASE_CLEARANCE_M) == (0.003, 0.008)
    assert checker.robots_collide(candle, at(candle, y=0.385))
    assert checker.robots_collide(candle, at(candle, y=0.386 + 0.007))
    assert not checker.robots_collide(candle, at(candle, y=0.386 + 0.009))
    assert checker.may_touch(candle, at(candle, y=0.386 + 0.007))


def test_base_carried_geoms_grow_by_half_the_base_clearance_the_arm_by_half_its_own(checker):
    """In the pair world every geom grows by half its pair's clearance (two grown geoms touch
    where the real ones come within the sum): the chassis, wheels and arm links 0 and 1 by
    4 mm, arm_link_2 to the fingers by 1.5 mm, against the uninflated single world."""
    from assembly_cell.cell.collision import base_carried_geoms

    pair, single = checker.pair_world, checker._single
    robot = pair.robots[0]
    carried = set(base_carried_geoms(pair.model, robot).tolist())
    names = {pair.model.geom(g).name.split("/", 1)[1] for g in carried}
    assert {"chassis", "wheel_fl", "arm_link_0_collision", "arm_link_1_collision"} <= names
    assert not any(n.startswith(("arm_link_2", "arm_link_3", "palm", "finger")) for n in names)
    for g in robot.geom_ids:
        name = pair.model.geom(int(g)).name.split("/", 1)[1]
        grown = pair.model.geom_size[g] - single.model.geom(single.robots[0].prefix + name).size
        expect = 0.004 if int(g) in carried else 0.0015
        assert grown.max() == pytest.approx(expect, abs=1e-12)


def test_overlapping_bases_collide(checker, candle):
    assert checker.robots_collide(candle, at(candle, x=0.3, yaw=0.5))
    assert checker.robots_collide(candle, candle)


def test_robot_pair_check_ignores_which_robot_and_is_symmetric(checker, candle):
    rng = np.random.default_rng(11)
    for _ in range(50):
        qa = at(np.r_[0, 0, 0, rng.uniform(HARDWARE_LOWER, HARDWARE_UPPER)], yaw=rng.uniform(-3, 3))
        qb = np.r_[
            rng.uniform(-0.9, 0.9, 2),
            rng.uniform(-3, 3),
            rng.uniform(HARDWARE_LOWER, HARDWARE_UPPER),
        ]
        assert checker.robots_collide(qa, qb) == checker.robots_collide(qb, qa)


def test_bounding_spheres_never_reject_a_colliding_pair(checker):
    """Soundness of the pre-check: every MuJoCo contact has may_touch True."""
    rng = np.random.default_rng(7)
    n, hits = 400, 0
    qa = np.c_[
        np.zeros((n, 2)), rng.uniform(-3, 3, n), rng.uniform(HARDWARE_LOWER, HARDWARE_UPPER, (n, 5))
    ]
    radius = rng.uniform(0.3, 1.4, n)
    angle = rng.uniform(-np.pi, np.pi, n)
    qb = np.c_[radius * np.cos(angle), radius * np.sin(angle), rng.uniform(-3, 3, n)]
    qb = np.c_[qb, rng.uniform(HARDWARE_LOWER, HARDWARE_UPPER, (n, 5))]
    batch = checker.may_touch_batch(qa, qb)
    for k in range(n):
        assert batch[k] == checker.may_touch(qa[k], qb[k])
        collide = checker.robots_collide(qa[k], qb[k])
        hits += collide
        assert not collide or batch[k]
    assert 20 < hits < n - 20


def test_arm_into_the_floor_collides_arm_up_is_free(checker, candle, world1):
    W.set_robot_configuration(world1, 0, INTO_FLOOR)
    assert W.world_T_tcp_mj(world1, 0).pos[2] < -0.05
    assert checker.environment_collides(INTO_FLOOR)
    assert any(
        kind == "environment" and "floor" in (a, b) for kind, a, b in checker.explain(INTO_FLOOR)
    )
    assert not checker.environment_collides(candle)
    assert not checker.environment_collides(at(candle, x=1.0, y=-2.0, yaw=2.0))
    assert checker.configuration_collisions(candle) == {
        "environment": False,
        "self": False,
        "assembly": False,
    }


def test_self_collision_folded_onto_chassis_but_not_home(checker, world1):
    assert checker.self_collides(FOLDED_ONTO_CHASSIS)
    names = {a for _, a, b in checker.explain(FOLDED_ONTO_CHASSIS)} | {
        b for _, a, b in checker.explain(FOLDED_ONTO_CHASSIS)
    }
    assert "robot0/chassis" in names
    assert not checker.self_collides(world1.home)
    assert not checker.self_collides(world1.home, fingers=0.0)
    assert not checker.environment_collides(world1.home)


def _edge_case(world1, candle, tcp_T_part: Pose):
    """Plate 'plate' (1 cm thick along y) placed relative to the candle TCP."""
    W.set_robot_configuration(world1, 0, candle)
    return {"plate": W.world_T_tcp_mj(world1, 0) @ tcp_T_part}


def test_fingers_around_a_thin_edge_allowed_palm_into_part_collides(checker, world1, candle):
    # Plate thin (1 cm) along the TCP's closing axis y, its edge 1 cm palm-side of the TCP, i.e.
    # between the fingertips (which span the TCP +- 2.25 cm along the approach z), 1.4 cm off the
    # palm (which starts 2.39 cm behind the TCP).
    edge = _edge_case(world1, candle, Pose([0, 0, 0.04]))
    assert not checker.assembly_collides(candle, edge, grasped="plate", fingers=W.FINGER_OPEN)
    assert not checker.assembly_collides(candle, edge, grasped=None, fingers=W.FINGER_OPEN)
    # Fingers closed to 4 mm each press 1 mm into the 5 mm half-thickness: only the grasped part
    # may touch the fingers.
    assert not checker.assembly_collides(candle, edge, grasped="plate", fingers=0.004)
    assert checker.assembly_collides(candle, edge, grasped=None, fingers=0.004)
    assert checker.assembly_collides(candle, edge, grasped="block", fingers=0.004)
    # Pushed 7 cm further towards the palm: the plate's edge enters the palm box.
    palm = _edge_case(world1, candle, Pose([0, 0, -0.03]))
    assert checker.assembly_collides(candle, palm, grasped="plate", fingers=W.FINGER_OPEN)
    kinds = {(k, a, b) for k, a, b in checker.explain(candle, palm, "plate", W.FINGER_OPEN)}
    assert ("assembly", "robot0/palm_collision", "plate_geom0") in kinds


def test_parts_not_in_the_query_are_out_of_the_way(checker, world1, candle):
    on_gripper = _edge_case(world1, candle, Pose([0, 0, -0.03]))
    assert checker.assembly_collides(candle, on_gripper)
    assert not checker.assembly_collides(candle, {})
    far = {"block": Pose([2.0, 2.0, 0.02], axis_angle_quat([0, 0, 1], 0.3))}
    assert not checker.assembly_collides(candle, far)


def test_a_batch_answers_as_one_query_each(checker, world1, candle):
    """configurations_collisions over N configurations: row by row the environment, self and
    assembly answers of configuration_collisions, each kind and a free one among them,
    counted N."""
    checker.configuration_collisions(candle, fingers=W.FINGER_OPEN)
    poses = _edge_case(world1, candle, Pose([0, 0, -0.03]))
    rng = np.random.default_rng(6)
    qs = [candle, INTO_FLOOR, FOLDED_ONTO_CHASSIS, at(candle, x=0.02)] + [
        at(np.r_[0, 0, 0, rng.uniform(HARDWARE_LOWER, HARDWARE_UPPER)], x=0.6, y=-0.2)
        for _ in range(30)
    ]
    for grasped in (None, "plate"):
        before = checker.counts["assembly"]
        batch = checker.configurations_collisions(np.array(qs), poses, grasped)
        assert checker.counts["assembly"] == before + len(qs)
        one = [checker.configuration_collisions(q, poses, grasped) for q in qs]
        want = np.array([[h["environment"], h["self"], h["assembly"]] for h in one])
        np.testing.assert_array_equal(batch, want)
        assert batch.any(axis=0).all() and (~batch.any(axis=1)).any()
        assert batch[0].tolist() == [False, False, True]  # the palm in the plate
    assert checker.configurations_collisions(np.zeros((0, 8)), poses).shape == (0, 3)
    with pytest.raises(InputError, match="finite"):
        checker.configurations_collisions(np.full((2, 8), np.nan))


def test_queries_are_counted(checker, candle):
    before = dict(checker.counts)
    checker.robots_collide(candle, at(candle, x=3.0))
    checker.configuration_collisions(candle)
    assert checker.counts["robot_robot"] == before["robot_robot"] + 1
    assert checker.counts["self"] == before["self"] + 1
    assert checker.checks == sum(before.values()) + 4


def test_query_world_is_separate_from_execution_state(checker, world1, candle):
    W.set_robot_configuration(world1, 0, candle)
    qpos = world1.data.qpos.copy()
    checker.robots_collide(FOLDED_ONTO_CHASSIS, at(candle, x=0.5))
    checker.configuration_collisions(INTO_FLOOR, {"plate": Pose([0, 0, 0.3])}, "plate")
    assert np.array_equal(world1.data.qpos, qpos)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda c: c.robots_collide(CANDLE[:7], CANDLE), "8 numbers"),
        (lambda c: c.robots_collide(CANDLE, np.r_[CANDLE[:7], np.nan]), "finite"),
        (lambda c: c.robots_collide(CANDLE, list(CANDLE) + [0.0]), "8 numbers"),
        (lambda c: c.self_collides(np.r_[np.inf, CANDLE[1:]]), "finite"),
        (lambda c: c.assembly_collides(CANDLE, {"lid": Pose()}), "parts are: plate, block"),
        (lambda c: c.assembly_collides(CANDLE, {}, grasped="lid"), "parts are: plate, block"),
        (lambda c: c.assembly_collides(CANDLE, {"plate": (0, 0, 0)}), "must be a Pose"),
    ],
)
def test_bad_input_raises_input_error(checker, call, match):
    with pytest.raises(InputError, match=match):
        call(checker)


def test_motion_scene_standing_robots(checker, candle):
    free = checker.motion_scene(others=[at(candle, x=3.0)])
    hit = checker.motion_scene(others=[at(candle, x=0.3, yaw=0.5)])
    assert not free.collides(candle)
    assert hit.collides(candle)
    assert not free.collides(candle)
    assert free.collides(INTO_FLOOR)


def test_motion_scene_held_part_follows_the_gripper(checker, world1, candle):
    W.set_robot_configuration(world1, 0, candle)
    world_T_tcp = W.world_T_tcp_mj(world1, 0)
    held = {"plate": Pose([0, 0, 0.04])}  # between the fingers, as in the edge case above
    in_front = {"block": world_T_tcp @ Pose([0, 0, 0.08])}  # clear of the fingertips
    assert not checker.motion_scene(held=held).collides(candle)
    assert not checker.motion_scene(world_T_parts=in_front).collides(candle)
    scene = checker.motion_scene(world_T_parts=in_front, held=held)
    assert scene.collides(candle)
    assert set(scene.explain(candle)) == {("plate_geom0", "block_geom0")}
    turned = at(candle, yaw=1.0)
    assert not scene.collides(turned)
    with pytest.raises(InputError, match="both held and standing"):
        checker.motion_scene(world_T_parts={"plate": Pose()}, held=held)


def test_bench_collisions_smoke():
    from assembly_cell.scripts.bench_collisions import bench_collisions

    result = bench_collisions(robots=2, n=300, seed=0)
    assert 0.3 < result["colliding_fraction"] < 0.7
    assert result["ours_checks_per_s"] > 0 and result["raw_checks_per_s"] > 0
    assert result["ratio"] == pytest.approx(
        result["ours_checks_per_s"] / result["raw_checks_per_s"]
    )


def test_planar_reach_holds_the_chassis_and_is_none_in_collision(checker, candle):
    scene = checker.motion_scene()
    reach = scene.planar_reach(candle)
    # The 0.570 x 0.360 x 0.100 m chassis box alone has a bounding sphere of 0.3408 m; the
    # candle arm stands over the chassis.
    assert 0.3407 <= reach < 0.6
    assert scene.planar_reach(INTO_FLOOR) is None


def test_planar_clear_is_sound_and_answers_far_from_standing_things(checker, world1, candle):
    """Wherever planar_clear says free, MuJoCo agrees; it says free far away, never in contact."""
    standing = at(candle, x=0.0)
    parts = {"plate": Pose([0.0, 1.0, 0.05]), "block": Pose([-1.0, -0.5, 0.02])}
    scene = checker.motion_scene(others=[standing], world_T_parts=parts)
    mover = at(candle, x=2.5)
    reach = scene.planar_reach(mover)
    assert reach is not None
    rng = np.random.default_rng(3)
    planar = colliding = 0
    for _ in range(400):
        q = at(candle, *rng.uniform(-2.5, 2.5, 2), yaw=rng.uniform(-np.pi, np.pi))
        clear = scene.planar_clear(q, reach)
        hit = scene.collides(q)
        assert not (clear and hit)
        planar += clear
        colliding += hit
    assert planar > 100 and colliding > 10
    assert scene.planar_clear(at(candle, x=2.5), reach)
    assert not scene.planar_clear(at(candle, x=2.5), reach, margin=2.5)
    assert not scene.planar_clear(at(candle, x=0.6), reach)  # the chassis circles overlap
