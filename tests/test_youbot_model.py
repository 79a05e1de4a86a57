"""The YouBot MJCF: compiles, keeps the naming contract, steps cleanly, holds poses, matches FK."""

import math

import mujoco
import numpy as np
import pytest

from assembly_cell.cell import kinematics
from assembly_cell.cell.statics import ArmStatics
from assembly_cell.models import YOUBOT_SCENE_XML, YOUBOT_XML

JOINTS = [
    "base_x",
    "base_y",
    "base_yaw",
    "joint1",
    "joint2",
    "joint3",
    "joint4",
    "joint5",
    "finger_left",
    "finger_right",
]
BODIES = ["base_link", *[f"arm_link_{i}" for i in range(6)], "finger_left", "finger_right"]
# The URDF limits of joints 1..5
URDF_RANGES = [(0.0, 5.8992), (0.0, 2.7053), (-5.1836, 0.0), (0.0, 3.5779), (0.0, 5.8469)]


@pytest.fixture(scope="module")
def scene():
    return mujoco.MjModel.from_xml_path(str(YOUBOT_SCENE_XML))


def tcp_pose(model, data):
    site = model.site("tcp").id
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


def collides(model, geom_a: str, geom_b: str) -> bool:
    a, b = model.geom(geom_a), model.geom(geom_b)
    return bool((a.contype & b.conaffinity) or (b.contype & a.conaffinity))


def test_robot_and_scene_compile():
    robot = mujoco.MjModel.from_xml_path(str(YOUBOT_XML))
    scene = mujoco.MjModel.from_xml_path(str(YOUBOT_SCENE_XML))
    assert robot.nq == scene.nq == 10
    assert scene.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE
    assert scene.camera("overview").id >= 0


def test_naming_contract(scene):
    assert [scene.joint(i).name for i in range(scene.njnt)] == JOINTS
    names = [scene.actuator(i).name for i in range(scene.nu)]
    assert names == JOINTS + [f"joint{j}_ff" for j in range(1, 6)]
    assert scene.nu == 15
    for j in range(1, 6):
        assert scene.actuator(f"joint{j}_ff").trnid[0] == scene.joint(f"joint{j}").id
    for i, name in enumerate(JOINTS):
        assert scene.actuator(name).trnid[0] == scene.joint(name).id
        assert scene.joint(name).qposadr[0] == i
    for name in BODIES:
        assert scene.body(name).id > 0
    assert scene.site("tcp").bodyid[0] == scene.body("arm_link_5").id
    np.testing.assert_allclose(scene.site("tcp").pos, [0, 0, 0.0564])
    assert scene.key("home").id == 0


def test_joint_ranges_are_urdf_limits(scene):
    for i, (lower, upper) in enumerate(URDF_RANGES):
        joint = scene.joint(f"joint{i + 1}")
        assert joint.limited[0] == 1
        np.testing.assert_array_equal(joint.range, [lower, upper])
    np.testing.assert_array_equal(kinematics.URDF_LOWER, [r[0] for r in URDF_RANGES])
    np.testing.assert_array_equal(kinematics.URDF_UPPER, [r[1] for r in URDF_RANGES])
    for name in ("finger_left", "finger_right"):
        np.testing.assert_array_equal(scene.joint(name).range, [0.0, 0.0115])
    for name in ("base_x", "base_y", "base_yaw"):
        assert scene.joint(name).limited[0] == 0


def test_base_height_and_masses(scene):
    data = mujoco.MjData(scene)
    mujoco.mj_kinematics(scene, data)
    # base_link 0.0815 above the floor: wheel centre 0.034 below it, wheel radius 0.0475
    assert data.body("base_link").xpos[2] == pytest.approx(0.034 + 0.0475)
    arm = ["arm_link_0", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4"]
    masses = [scene.body(name).mass[0] for name in arm]
    np.testing.assert_allclose(masses, [0.961, 1.390, 1.318, 0.821, 0.769])
    gripper = sum(scene.body(n).mass[0] for n in ("arm_link_5", "finger_left", "finger_right"))
    assert gripper == pytest.approx(0.687)
    assert scene.body("base_link").mass[0] == pytest.approx(22.0)
    assert all(scene.body_gravcomp[scene.body(name).id] == 1 for name in BODIES[1:])


def test_collision_bits(scene):
    for wheel in ("wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr", "chassis"):
        assert not collides(scene, wheel, "floor")
        assert collides(scene, wheel, "arm_link_3_collision")
    for link in ("arm_link_2_collision", "palm_collision", "finger_left_collision"):
        assert collides(scene, link, "floor")
    visual = scene.geom("arm_link_2_visual")
    assert visual.contype[0] == 0 and visual.conaffinity[0] == 0 and visual.group[0] == 2
    assert scene.geom("arm_link_2_collision").group[0] == 3


def test_home_keyframe_is_folded_collision_free_and_open(scene):
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    assert data.ncon == 0
    q_arm = data.qpos[3:8]
    np.testing.assert_array_equal(q_arm, kinematics.HOME)
    assert kinematics.in_hardware_limits(q_arm)
    np.testing.assert_array_equal(data.qpos[8:], [0.0115, 0.0115])
    np.testing.assert_array_equal(scene.key("home").ctrl[:10], scene.key("home").qpos)
    np.testing.assert_array_equal(scene.key("home").ctrl[10:], 0.0)  # no feed-forward
    # compact: the TCP stays above the chassis footprint and below 0.35 m
    pos, _ = tcp_pose(scene, data)
    assert abs(pos[0]) < 0.285 and abs(pos[1]) < 0.18 and pos[2] < 0.35


def test_gripper_on_floor_makes_contact(scene):
    """Arm links touch the floor, the wheels resting on it do not (TCP 4 mm below the floor)."""
    data = mujoco.MjData(scene)
    q = np.array([0.0, 0.0, 0.0, kinematics.Q1_ZERO, 2.45, -1.0, 1.5, 2.9, 0.0, 0.0])
    data.qpos[:] = q
    mujoco.mj_forward(scene, data)
    floor = scene.geom("floor").id
    pairs = {frozenset((int(c.geom1), int(c.geom2))) for c in data.contact[: data.ncon]}
    touching = {scene.geom(g).name for pair in pairs if floor in pair for g in pair} - {"floor"}
    assert touching, "the gripper pushed into the floor must make a contact"
    assert not touching & {"wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr", "chassis"}


def test_steps_under_random_controls_without_warnings(scene):
    data = mujoco.MjData(scene)
    rng = np.random.default_rng(7)
    lower = scene.actuator_ctrlrange[:, 0].copy()
    upper = scene.actuator_ctrlrange[:, 1].copy()
    lower[:3], upper[:3] = [-0.5, -0.5, -np.pi], [0.5, 0.5, np.pi]
    for step in range(2000):
        if step % 50 == 0:
            data.ctrl[:] = rng.uniform(lower, upper)
        mujoco.mj_step(scene, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))


def test_holds_home_for_two_seconds(scene):
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    start, _ = tcp_pose(scene, data)
    steps = int(round(2.0 / scene.opt.timestep))
    drift = 0.0
    for _ in range(steps):
        mujoco.mj_step(scene, data)
        drift = max(drift, float(np.linalg.norm(data.site_xpos[scene.site("tcp").id] - start)))
    assert drift < 1e-3


def test_holds_commanded_configurations_within_its_strength(scene):
    """Collision-free in-limit targets whose static load is within 95% of every joint's effort
    (cell.statics), started 0.05 rad off: settled within 1 mm at the TCP."""
    arm = ArmStatics()
    data = mujoco.MjData(scene)
    rng = np.random.default_rng(11)
    held = 0
    while held < 4:
        q_arm = rng.uniform(kinematics.HARDWARE_LOWER, kinematics.HARDWARE_UPPER)
        target = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi, 1), q_arm])
        if arm.load(target).max() > 0.95:
            continue
        target = np.concatenate([target, [0.005, 0.005]])
        data.qpos[:] = target
        mujoco.mj_forward(scene, data)
        if data.ncon:
            continue
        goal, _ = tcp_pose(scene, data)
        mujoco.mj_resetData(scene, data)
        data.qpos[:] = target + np.concatenate([[0.02, -0.02, 0.03], np.full(5, 0.05), [0, 0]])
        data.ctrl[:10] = target
        for _ in range(1500):
            mujoco.mj_step(scene, data)
        reached, _ = tcp_pose(scene, data)
        assert np.linalg.norm(reached - goal) < 1e-3
        held += 1


def test_an_overloaded_arm_sags(scene):
    """The straight arm tilted 1.3 rad forward from upright holds itself (joint 2 at 7.98 of
    its 9.5 N m), but not 0.5 kg (the rated payload) at the TCP as well (10.23 N m): the joints'
    clamp lets it sink instead of holding it.

    By hand: 0.5 kg g at the TCP's lever (0.155 + 0.135 + 0.130 + 0.0564) sin 1.3 = 0.459 m
    adds 2.25 N m.
    """
    arm = ArmStatics()
    q = np.array([0.0, 0.0, 0.0, 2.9671, 1.1345 + 1.3, -2.5482, 1.7890, 2.9234])
    data = mujoco.MjData(scene)
    data.qpos[:8] = q
    mujoco.mj_kinematics(scene, data)
    tcp = data.site("tcp").xpos.copy()
    assert arm.torques(q)[1] == pytest.approx(-7.978, abs=1e-3)
    assert arm.torques(q, 0.5, tcp)[1] == pytest.approx(-10.23, abs=0.01)
    data.ctrl[:8] = q
    weight = np.array([0.0, 0.0, -0.5 * 9.81])
    gripper = scene.body("arm_link_5").id
    for _ in range(400):
        data.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(
            scene, data, weight, np.zeros(3), data.site("tcp").xpos, gripper, data.qfrc_applied
        )
        mujoco.mj_step(scene, data)
        assert abs(data.qfrc_actuator[4]) <= 9.5 + 1e-9
    assert data.qpos[4] - q[4] > 0.1  # sank more than 0.1 rad in 1 s


def test_site_matches_forward_kinematics(scene):
    data = mujoco.MjData(scene)
    rng = np.random.default_rng(3)
    for _ in range(300):
        q = np.concatenate(
            [
                rng.uniform(-3, 3, 2),
                rng.uniform(-4, 4, 1),
                rng.uniform(kinematics.URDF_LOWER, kinematics.URDF_UPPER),
            ]
        )
        data.qpos[:8] = q
        mujoco.mj_kinematics(scene, data)
        pos, rot = tcp_pose(scene, data)
        world_T_tcp = kinematics.world_T_tcp_matrix(q)
        np.testing.assert_allclose(world_T_tcp[:3, 3], pos, rtol=0, atol=1e-9)
        np.testing.assert_allclose(world_T_tcp[:3, :3], rot, rtol=0, atol=1e-9)
        arm_base = data.body("arm_link_0")
        np.testing.assert_allclose(
            kinematics.world_T_arm_base_matrix(q[:3])[:3, 3], arm_base.xpos, atol=1e-12
        )


# The description's collision meshes (meshes/youbot_arm/armN_convex.dae, gripper palm_convex and
# finger_convex) in their link frames: the vertices' bounding boxes, shifted by each <collision>
# origin of urdf/youbot_arm/arm.urdf.xacro (models/youbot/README.md lists them).
MESH_EXTENTS = {
    "arm_link_0": ([-0.0895, -0.0936, -0.0325], [0.1168, 0.0929, 0.0456]),
    "arm_link_1": ([-0.0849, -0.0849, -0.0499], [0.0849, 0.0849, 0.0561]),
    "arm_link_2": ([-0.0364, -0.0820, -0.0360], [0.0381, 0.0003, 0.1840]),
    "arm_link_3": ([-0.0296, -0.0005, -0.0282], [0.0295, 0.0745, 0.1638]),
    "arm_link_4": ([-0.0291, -0.0493, -0.0330], [0.0290, 0.0494, 0.0838]),
    "arm_link_5": ([-0.0235, -0.0482, -0.0453], [0.0295, 0.0482, 0.0325]),
}


def _collision_box(scene, body: str) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of a body's collision geoms in its own frame (geoms are unrotated)."""
    lows, highs = [], []
    for g in range(scene.ngeom):
        if scene.geom_bodyid[g] != scene.body(body).id or scene.geom_contype[g] == 0:
            continue
        np.testing.assert_array_equal(scene.geom_quat[g], [1, 0, 0, 0])
        size = scene.geom_size[g]
        if scene.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            half = np.array([size[0], size[0], size[1]])
        else:
            assert scene.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            half = size
        lows.append(scene.geom_pos[g] - half)
        highs.append(scene.geom_pos[g] + half)
    return np.min(lows, axis=0), np.max(highs, axis=0)


@pytest.mark.parametrize("body", sorted(MESH_EXTENTS))
def test_link_collision_geoms_cover_the_real_links_tightly(scene, body):
    """Each link's primitives span its mesh's extent, to within 0.2 mm either way."""
    low, high = _collision_box(scene, body)
    mesh_low, mesh_high = (np.array(v) for v in MESH_EXTENTS[body])
    np.testing.assert_allclose(low, mesh_low, atol=2e-4)
    np.testing.assert_allclose(high, mesh_high, atol=2e-4)


def test_finger_pads_and_tcp_match_the_real_gripper(scene):
    """Pads 0.046 - 0.0121 = 0.0339 to 0.046 + 0.0329 = 0.0789 past arm_link_5; TCP midway."""
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("home").id)
    mujoco.mj_forward(scene, data)
    link5 = data.body("arm_link_5")
    for name in ("finger_left_collision", "finger_right_collision"):
        local = link5.xmat.reshape(3, 3).T @ (data.geom(name).xpos - link5.xpos)
        half_z = scene.geom(name).size[2]
        assert local[2] - half_z == pytest.approx(0.0339, abs=1e-9)
        assert local[2] + half_z == pytest.approx(0.0789, abs=1e-9)
    assert scene.site("tcp").pos[2] == pytest.approx((0.0339 + 0.0789) / 2)
    assert math.isclose(kinematics.TCP_OFFSET, 0.0564)
