"""World composition: compiles, names, physics without warnings, poses, magnets, bad input."""

import dataclasses

import mujoco
import numpy as np
import pytest

from assembly_cell.cell import kinematics as kin
from assembly_cell.cell import world as W
from assembly_cell.cell.collision_bits import PART_TOUCHING_ALL
from assembly_cell.cell.world import World
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose, axis_angle_quat
from tests.conftest import CANDLE, block_part, plate_part


@pytest.fixture(scope="module")
def world5(parts):
    return World(parts, robots=5)


def test_one_robot_world_compiles_with_contract_names(world1):
    m = world1.model
    assert m.nu == 15 and m.nq == 10 + 2 * 7
    for name in W.JOINT_NAMES:
        assert m.joint(f"robot0/{name}").id >= 0
        assert m.actuator(f"robot0/{name}").id >= 0
    assert world1.robots[0].qpos_adr.tolist() == list(range(10))
    assert world1.parts[0].qpos_adr == 10 and world1.parts[1].qpos_adr == 17
    assert m.geom_contype[world1.parts[0].geom_ids].tolist() == [PART_TOUCHING_ALL.contype]
    assert m.geom_conaffinity[world1.parts[0].geom_ids].tolist() == [PART_TOUCHING_ALL.conaffinity]


def test_five_robot_world_prefixes_and_index_maps(world5):
    m = world5.model
    assert len(world5.robots) == 5
    qpos = np.concatenate([r.qpos_adr for r in world5.robots])
    assert sorted(qpos.tolist()) == list(range(50))
    for i, robot in enumerate(world5.robots):
        assert robot.prefix == f"robot{i}/"
        assert m.body(robot.base_body).name == f"robot{i}/base_link"
        assert m.body(robot.arm_link_5).name == f"robot{i}/arm_link_5"
        assert m.site(robot.tcp_site).name == f"robot{i}/tcp"
        names = {m.geom(g).name for g in robot.geom_ids}
        assert all(n.startswith(f"robot{i}/") for n in names)
        assert f"robot{i}/chassis" in names and f"robot{i}/palm_collision" in names
        assert not any(n.endswith("_visual") for n in names)
        assert len(robot.finger_geom_ids) == 2 and len(robot.body_ids) == 9
    assert world5.magnet_ids.shape == (5, 2)
    assert len(set(world5.magnet_ids.ravel().tolist())) == 10
    assert not world5.data.eq_active.any()
    with pytest.raises(ValueError):
        world5.magnet_ids[0, 0] = 3


def test_robots_start_parked_apart_inside_the_cell(world5):
    xy = np.array([W.robot_configuration(world5, i)[:2] for i in range(5)])
    assert np.all(np.abs(xy) < 3.0 - 0.3)
    gaps = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(5) * 10
    assert gaps.min() >= W.PARKING_SPACING


def test_parking_rejects_a_cell_too_small():
    with pytest.raises(InputError, match="too small"):
        W.parking_configurations(8, (1.5, 1.5))
    assert W.parking_configurations(3, (4.0, 4.0)).shape == (3, 8)


def _step_random_controls(world, steps: int, seed: int) -> None:
    """Bounded pseudo-random controls: arm and fingers within ctrlrange, bases near parking."""
    m, d = world.model, world.data
    rng = np.random.default_rng(seed)
    start = d.ctrl.copy()
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    limited = m.actuator_ctrllimited.astype(bool)
    for step in range(steps):
        if step % 100 == 0:
            ctrl = start + rng.uniform(-0.2, 0.2, m.nu)
            ctrl[limited] = rng.uniform(lo[limited], hi[limited])
            d.ctrl[:] = ctrl
        mujoco.mj_step(m, d)


def test_five_robots_step_under_random_controls_without_warnings(parts):
    world = World(parts, robots=5)
    _step_random_controls(world, 1000, seed=3)
    assert [w.number for w in world.data.warning] == [0] * len(world.data.warning)
    assert np.all(np.isfinite(world.data.qpos))


def test_part_pose_round_trip(world1):
    pose = Pose([0.4, -0.3, 0.25], axis_angle_quat([1, 2, 3], 0.7))
    W.set_part_pose(world1, "block", pose)
    back = W.part_pose(world1, "block")
    dp, da = back.distance(pose)
    assert dp < 1e-12 and da < 1e-7
    W.set_part_pose(world1, "block", block_part().world_T_initial)


def test_configuration_round_trip_and_fingers(world1, candle):
    W.set_robot_configuration(world1, 0, candle, fingers=0.005)
    assert np.allclose(W.robot_configuration(world1, 0), candle)
    assert np.allclose(W.finger_openings(world1, 0), [0.005, 0.005])
    assert np.allclose(world1.data.ctrl[world1.robots[0].actuator_ids[:8]], candle)


def test_mujoco_tcp_agrees_with_numpy_kinematics(world1):
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = np.r_[
            rng.uniform(-2, 2, 2),
            rng.uniform(-np.pi, np.pi),
            rng.uniform(kin.HARDWARE_LOWER, kin.HARDWARE_UPPER),
        ]
        W.set_robot_configuration(world1, 0, q)
        dp, da = W.world_T_tcp_mj(world1, 0).distance(kin.world_T_tcp(q))
        assert dp < 1e-6 and da < 1e-6


def test_candle_tcp_height_by_hand(world1, candle):
    """Arm straight up: TCP above the joint-2 axis by 0.155 + 0.135 + 0.130 + 0.0564 m."""
    W.set_robot_configuration(world1, 0, candle)
    tcp = W.world_T_tcp_mj(world1, 0).pos
    shoulder = 0.0815 + 0.046 + 0.096 + 0.019
    assert tcp[2] == pytest.approx(shoulder + 0.155 + 0.135 + 0.130 + 0.0564, abs=2e-3)


def test_magnet_holds_part_to_gripper_and_release_drops_it():
    world = World([block_part()], robots=1)
    W.set_robot_configuration(world, 0, CANDLE, fingers=W.FINGER_OPEN)
    tcp_T_part = Pose([0.0, 0.0, 0.0])
    W.set_part_pose(world, "block", W.world_T_tcp_mj(world, 0) @ tcp_T_part)
    W.activate_magnet(world, 0, "block")
    assert W.active_magnets(world) == [(0, "block")]
    target = CANDLE + [0, 0, 0, 0, 0.5, 1.2, 0.9, -0.8]  # gripper tilted to point down
    m, d = world.model, world.data
    ids = world.robots[0].actuator_ids[:8]
    worst = 0.0
    for step in range(1500):
        d.ctrl[ids] = CANDLE + (target - CANDLE) * min(1.0, step / 1000)
        mujoco.mj_step(m, d)
        if step % 50 == 0:
            held = W.world_T_tcp_mj(world, 0).inverse() @ W.part_pose(world, "block")
            worst = max(worst, held.distance(tcp_T_part)[0])
    assert np.abs(W.robot_configuration(world, 0) - target).max() < 0.02
    assert worst < 0.005
    assert W.world_T_tcp_mj(world, 0).rotation[2, 2] < -0.8
    z_held = W.part_pose(world, "block").pos[2]
    W.deactivate_magnet(world, 0, "block")
    assert W.active_magnets(world) == []
    for _ in range(250):
        mujoco.mj_step(m, d)
    assert W.part_pose(world, "block").pos[2] < z_held - 0.1


def test_goal_joints_found_and_weld_holds_relative_pose():
    a = plate_part("a", pos=(1.0, 0.0, 0.05))
    b = plate_part("b", pos=(1.5, 0.0, 0.05))
    c = plate_part("c", pos=(2.0, 0.0, 0.05))
    goal = {"a": Pose([0, 0, 0]), "b": Pose([0, 0.01, 0]), "c": Pose([0, 0.5, 0])}
    world = World([a, b, c], robots=1, goal=goal)
    assert world.joint_pairs.tolist() == [[0, 1]]
    with pytest.raises(InputError, match="not joined"):
        W.joint_weld_id(world, "a", "c")
    W.set_part_pose(world, "b", Pose([1.0, 0.01, 0.3]))
    W.set_joint_active(world, "a", "b", True)
    for _ in range(500):
        mujoco.mj_step(world.model, world.data)
    rel = W.part_pose(world, "a").inverse() @ W.part_pose(world, "b")
    assert rel.distance(Pose([0, 0.01, 0]))[0] < 0.003


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda w: W.set_robot_configuration(w, 1, CANDLE), "robots are 0..0"),
        (lambda w: W.set_robot_configuration(w, -1, CANDLE), "robots are 0..0"),
        (lambda w: W.robot_configuration(w, "0"), "robots are 0..0"),
        (lambda w: W.set_robot_configuration(w, 0, CANDLE[:7]), "8 numbers"),
        (lambda w: W.set_robot_configuration(w, 0, np.r_[CANDLE[:7], np.nan]), "finite"),
        (lambda w: W.set_robot_configuration(w, 0, CANDLE, fingers=0.05), "finger"),
        (lambda w: W.set_robot_configuration(w, 0, CANDLE, fingers=[0, 0, 0]), "finger"),
        (lambda w: W.set_part_pose(w, "lid", Pose()), "parts are: plate, block"),
        (lambda w: W.part_pose(w, "lid"), "parts are: plate, block"),
        (lambda w: W.set_part_pose(w, "plate", [0, 0, 0]), "must be a Pose"),
        (lambda w: W.activate_magnet(w, 3, "plate"), "robots are 0..0"),
    ],
)
def test_bad_input_raises_input_error(world1, call, match):
    with pytest.raises(InputError, match=match):
        call(world1)


def test_bad_world_arguments():
    with pytest.raises(InputError, match="unique"):
        World([plate_part("p"), plate_part("p")])
    with pytest.raises(InputError, match="positive integer"):
        World([], robots=0)
    with pytest.raises(InputError, match="goal has no pose"):
        World([plate_part("p"), block_part("q")], goal={"p": Pose()})


def test_world_from_a_task_joins_every_operation():
    from assembly_cell.scenarios.chair import chair_task

    task = chair_task()
    world = World(task)
    assert len(world.robots) == task.robots and world.cell_size == task.cell_size
    assert world.part_names == tuple(p.name for p in task.parts)
    joined = {frozenset((world.parts[a].name, world.parts[b].name)) for a, b in world.joint_pairs}
    for op in task.operations:
        inputs = [set(task.assembly_parts(i)) for i in op.inputs]
        for k, members in enumerate(inputs):
            rest = set().union(*inputs[:k], *inputs[k + 1 :])
            assert any(frozenset((p, q)) in joined for p in members for q in rest), op.name
    for k, (a, b) in enumerate(world.joint_pairs):
        pa, pb = world.part_specs[a].name, world.part_specs[b].name
        relpose = world.model.eq_data[world.joint_weld_ids[k], 3:10]
        want = task.goal[pa].inverse() @ task.goal[pb]
        assert Pose(relpose[:3], relpose[3:]).distance(want)[0] < 1e-9


def test_a_world_of_the_same_inputs_reuses_the_kept_xml_and_compiles_the_same_model():
    """cell.model_cache: the second World of a task compiles the kept XML (same model sizes,
    names and initial state), rebuilds its MJCF tree only when asked, to the same XML; a part
    moved by a millimetre is another key."""
    from assembly_cell.cell import model_cache

    task = builtin_task("stairs-2")
    model_cache.clear()
    first = World(task)
    assert len(model_cache._ENTRIES) == 1
    second = World(task)
    assert len(model_cache._ENTRIES) == 1 and second._root is None
    assert (second.model.ngeom, second.model.nbody, second.model.neq) == (
        first.model.ngeom,
        first.model.nbody,
        first.model.neq,
    )
    np.testing.assert_array_equal(second.data.qpos, first.data.qpos)
    assert second.root.to_xml_string() == first.root.to_xml_string()
    moved = dataclasses.replace(
        task.parts[0], world_T_initial=Pose(task.parts[0].world_T_initial.pos + [0.001, 0, 0])
    )
    key = model_cache.model_key
    args = (task.robots, task.goal, task.cell_size, True, W.YOUBOT_XML, W.YOUBOT_SCENE_XML)
    assert key(tuple(task.parts), *args) == key(tuple(task.parts), *args)
    assert key((moved, *task.parts[1:]), *args) != key(tuple(task.parts), *args)
