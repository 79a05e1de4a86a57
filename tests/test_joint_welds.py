"""Fastened joints are stiff: a chain of plates held at one end keeps its shape under its own
weight (the cause of stairs-9's miss: at the magnets' impedance each joint of the held
staircase turned 0.1 degrees, the landing ended 8.4 mm off and the final check failed)."""

import math

import mujoco
import numpy as np
import pytest

import assembly_cell.cell.world as world_module
from assembly_cell.cell import model_cache
from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.cell.world import World, activate_magnet, set_part_pose, set_robot_configuration
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Geom, Part

PITCH = 0.101
"""Centre distance (m) of two 10 cm plates joined edge to edge with a 1 mm gap."""


def _plate(name: str, k: int) -> Part:
    """A 10 x 1 x 10 cm plate of 0.2 kg (thin along y), lying on the floor out of the way."""
    return Part(name, 0.2, (Geom("box", [0.05, 0.005, 0.05]),), Pose((1.0 + k, 2.0, 0.05)))


def _chain_bend(candle, solimp) -> tuple[float, float, float]:
    """(turn of the far plate relative to the held one in degrees, its drop in mm, the moment
    on the first joint in N m) after 1 s of three 0.2 kg plates held at one end by a robot
    standing still."""
    names = ("a", "b", "c")
    goal = {n: Pose((k * PITCH, 0.0, 0.0)) for k, n in enumerate(names)}
    held = world_T_tcp(candle) @ Pose((0.0, 0.0, 0.08))
    parts = [_plate(n, k) for k, n in enumerate(names)]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(world_module, "JOINT_SOLIMP", solimp)
        patch.setattr(model_cache, "lookup", lambda key: None)
        world = World(parts, robots=1, goal=goal)
    np.testing.assert_allclose(world.model.eq_solimp[world.joint_weld_ids, :3], [solimp] * 2)
    m, d = world.model, world.data
    mujoco.mj_resetData(m, d)
    set_robot_configuration(world, 0, candle, 0.0115)
    for n in names:
        set_part_pose(world, n, held @ goal[n])
    activate_magnet(world, 0, "a")
    d.eq_active[np.asarray(world.joint_weld_ids)] = 1
    assert len(world.joint_pairs) == 2
    for _ in range(int(1.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    pose = {n: Pose(d.xpos[m.body(n).id], d.xquat[m.body(n).id]) for n in names}
    rel = pose["a"].inverse() @ pose["c"]
    dp, da = rel.distance(goal["c"])
    moment = 0.2 * 9.81 * (0.5 * PITCH + 1.5 * PITCH)
    return math.degrees(float(da)), float(dp) * 1000.0, moment


def test_a_held_chain_of_plates_keeps_its_shape(candle):
    turn, drop, moment = _chain_bend(candle, world_module.JOINT_SOLIMP)
    # b and c (0.2 kg each) hang 0.0505 and 0.1515 m beyond the first joint
    assert moment == pytest.approx(0.396, abs=0.001)
    # measured 0.0011 degrees and 0.002 mm: 0.5 N m over the two joints per 2e-5 rad
    assert turn < 0.005 and drop < 0.01


def test_at_the_magnets_impedance_the_chain_bends(candle):
    turn, drop, _ = _chain_bend(candle, world_module.MAGNET_SOLIMP)
    # measured 0.059 degrees and 0.11 mm: about 480 N m/rad per joint, 50 times softer
    assert turn > 0.04 and drop > 0.08
