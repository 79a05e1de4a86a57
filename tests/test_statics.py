"""Static arm torques: the robot model's own gravity torques and a held load's lever."""

import mujoco
import numpy as np
import pytest

from assembly_cell.cell.statics import ArmStatics
from assembly_cell.cell.world import World, home_configuration
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError

EFFORTS = (9.5, 9.5, 6.0, 2.0, 1.0)  # youbot_description limits.urdf.xacro, N m


@pytest.fixture(scope="module")
def arm():
    return ArmStatics()


def test_efforts_are_the_urdf_ones(arm):
    np.testing.assert_array_equal(arm.effort, EFFORTS)


def test_own_weight_matches_the_models_gravity_compensation(arm):
    """The torques equal what MuJoCo's actuator gravity compensation applies in the cell."""
    world = World(builtin_task("stairs-2"))
    rng = np.random.default_rng(3)
    lo = np.array([0.0101, 0.0101, -5.0266, 0.0221, 0.1106])
    hi = np.array([5.8401, 2.6180, -0.0157, 3.4292, 5.6416])
    m, d = world.model, world.data
    dofs = np.asarray(world.robots[0].dof_adr[3:8])
    for _ in range(5):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi), rng.uniform(lo, hi)]
        d.qpos[np.asarray(world.robots[0].qpos_adr[:8])] = q
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(arm.torques(q), d.qfrc_gravcomp[dofs], atol=1e-9)


def test_a_load_adds_its_weight_times_its_lever(arm):
    """0.5 kg 0.3 m out horizontally from joint 2's axis (perpendicular to it): joint 2 holds
    0.5 x 9.81 x 0.3 = 1.4715 N m more; joint 1 (vertical axis) nothing more."""
    q = home_configuration()
    bare = arm.torques(q)
    m, d = arm.m, arm.d
    j2 = m.joint("joint2").id
    anchor, axis = d.xanchor[j2].copy(), d.xaxis[j2].copy()
    out = np.cross(axis, [0.0, 0.0, 1.0])
    out /= np.linalg.norm(out)
    loaded = arm.torques(q, 0.5, anchor + 0.3 * out)
    assert abs(loaded[1] - bare[1]) == pytest.approx(0.5 * 9.81 * 0.3, abs=1e-9)
    assert loaded[0] == pytest.approx(bare[0], abs=1e-12)
    fractions = arm.load(q, 0.5, anchor + 0.3 * out)
    np.testing.assert_allclose(fractions, np.abs(loaded) / EFFORTS)


def test_a_configuration_needs_eight_numbers(arm):
    with pytest.raises(InputError, match="8 numbers"):
        arm.torques(np.zeros(5))


def test_loads_of_a_batch_are_each_load(arm):
    """ArmStatics.loads over N configurations: row by row, bit for bit, what load gives."""
    rng = np.random.default_rng(8)
    lo = np.array([-1.0, -1.0, -3.0, 0.0101, 0.0101, -5.0266, 0.0221, 0.1106])
    hi = np.array([1.0, 1.0, 3.0, 5.8401, 2.6180, -0.0157, 3.4292, 5.6416])
    qs = rng.uniform(lo, hi, size=(20, 8))
    com = np.array([0.4, 0.1, 0.5])
    for kg in (0.0, 0.35):
        rows = arm.loads(qs, kg, com)
        assert rows.shape == (20, 5)
        for q, row in zip(qs, rows, strict=True):
            np.testing.assert_array_equal(row, arm.load(q, kg, com))
    assert arm.loads(np.zeros((0, 8)), 0.2, com).shape == (0, 5)


def test_a_share_at_the_tcp_is_the_weight_at_its_centre(arm):
    """One holder's share of a 0.3 kg load centred 0.2 m beside its TCP p: the force m g up
    at p and the moment -(p - c) x f, the wrench that moves the weight from c to p; as
    wrench_loads it is, to 1e-9, what `load` says of the weight at c. Halving the force and
    the moment halves the load's part of every joint's torque."""
    rng = np.random.default_rng(5)
    lo = np.array([-1.0, -1.0, -3.0, 0.0101, 0.0101, -5.0266, 0.0221, 0.1106])
    hi = np.array([1.0, 1.0, 3.0, 5.8401, 2.6180, -0.0157, 3.4292, 5.6416])
    qs = rng.uniform(lo, hi, size=(6, 8))
    for q in qs:
        arm.torques(q)
        p = arm.d.xpos[arm.gripper].copy()
        c = p + np.array([0.2, 0.0, 0.0])
        f = np.array([0.0, 0.0, 0.3 * 9.81])
        mom = -np.cross(p - c, f)
        whole = arm.wrench_loads(q[None], f[None], mom[None], p[None])[0]
        np.testing.assert_allclose(whole, arm.load(q, 0.3, c), atol=1e-9)
        bare, loaded = arm.torques(q), arm.torques(q, 0.3, c)
        half = arm.wrench_loads(q[None], f[None] / 2, mom[None] / 2, p[None])[0]
        np.testing.assert_allclose(half, np.abs(bare + (loaded - bare) / 2) / EFFORTS, atol=1e-9)
