"""The compiled cell carries exactly the collision bits cell/collision_bits.py names."""

import mujoco
import numpy as np

from assembly_cell.cell.collision_bits import (
    PART_TOUCHING_ALL,
    ROBOT_TOUCHING_ALL,
    ROBOT_TOUCHING_ROBOT_PART,
    STATIC_TOUCHING_PART,
    VISUAL,
    Bits,
    ModelBit,
    refresh_body_bits,
    set_bits,
)
from assembly_cell.cell.world import World
from assembly_cell.models import YOUBOT_SCENE_XML
from tests.conftest import block_part, plate_part

VISUAL_GROUP, COLLISION_GROUP = 2, 3


def _bits(m: mujoco.MjModel, g: int) -> Bits:
    return Bits(ModelBit(int(m.geom_contype[g])), ModelBit(int(m.geom_conaffinity[g])))


def test_bit_values_are_the_ones_the_mjcf_spells():
    assert (ModelBit.ROBOT, ModelBit.PART, ModelBit.STATIC) == (1, 2, 4)
    assert (ROBOT_TOUCHING_ALL.contype, ROBOT_TOUCHING_ALL.conaffinity) == (1, 7)
    assert (ROBOT_TOUCHING_ROBOT_PART.contype, ROBOT_TOUCHING_ROBOT_PART.conaffinity) == (1, 3)
    assert (STATIC_TOUCHING_PART.contype, STATIC_TOUCHING_PART.conaffinity) == (4, 2)
    assert (PART_TOUCHING_ALL.contype, PART_TOUCHING_ALL.conaffinity) == (2, 7)


def test_every_geom_of_the_compiled_cell_carries_its_named_bits():
    world = World((plate_part(), block_part()), robots=2)
    m = world.model
    expected = {}
    for robot in world.robots:
        for g in range(m.ngeom):
            if m.geom_bodyid[g] not in robot.body_ids:
                continue
            if m.geom_group[g] == VISUAL_GROUP:
                expected[g] = VISUAL
            elif g in robot.base_geom_ids:
                expected[g] = ROBOT_TOUCHING_ROBOT_PART
            else:
                expected[g] = ROBOT_TOUCHING_ALL
    for part in world.parts:
        expected.update({int(g): PART_TOUCHING_ALL for g in part.geom_ids})
    expected.update({int(g): STATIC_TOUCHING_PART for g in world.floor_geom_ids})
    assert sorted(expected) == list(range(m.ngeom))
    assert {g: _bits(m, g) for g in range(m.ngeom)} == expected
    touching_all = [g for g, bits in expected.items() if bits == ROBOT_TOUCHING_ALL]
    # per robot: arm links 0 to 4 (links 1 and 4 two primitives each), palm, two fingers
    assert len(touching_all) == 2 * 10
    assert all(m.geom_group[g] == COLLISION_GROUP for g in touching_all)
    assert len(world.robots[0].base_geom_ids) == 5  # chassis and four wheels


def test_the_scene_file_floor_is_static_touching_parts():
    m = mujoco.MjModel.from_xml_path(str(YOUBOT_SCENE_XML))
    assert _bits(m, m.geom("floor").id) == STATIC_TOUCHING_PART
    assert _bits(m, m.geom("chassis").id) == ROBOT_TOUCHING_ROBOT_PART
    assert _bits(m, m.geom("palm_collision").id) == ROBOT_TOUCHING_ALL


def test_set_bits_and_body_bits_follow_the_geoms():
    m = mujoco.MjModel.from_xml_path(str(YOUBOT_SCENE_XML))
    palm = m.geom("palm_collision").id
    set_bits(m, np.arange(m.ngeom), VISUAL)
    set_bits(m, [palm], STATIC_TOUCHING_PART)
    refresh_body_bits(m)
    body = m.geom_bodyid[palm]
    assert (m.body_contype[body], m.body_conaffinity[body]) == (4, 2)
    assert int(np.count_nonzero(m.body_contype)) == 1
