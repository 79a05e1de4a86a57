"""A path checked at its waypoints can still pass through a thin part between them; the sweep
(planners.motion.sweep) sees it from the room the ends keep (stairs-9's riser8 went 5.9 mm
into tread7 on a 2 cm base leg whose ends were free)."""

import numpy as np
import pytest

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.planners.motion.sweep import displacement, swept_clear
from assembly_cell.planners.motion.validity import MoverValidity
from assembly_cell.scenarios.poses import Pose


def _scene(checker, candle, above_m):
    """The robot at the candle holding the 1.6 cm block 0.1 m above its TCP, the 1 cm plate
    standing `above_m` above the TCP (both thin along y), a 3 cm margin."""
    tcp = world_T_tcp(candle)
    plate = Pose(tcp.pos + np.array([0.0, 0.0, above_m]))
    return checker.motion_scene(
        world_T_parts={"plate": plate}, held={"block": Pose((0.0, 0.0, 0.1))}, margin=0.03
    )


def _at(candle, y):
    q = candle.copy()
    q[1] = y
    return q


def test_a_held_part_swept_through_a_plate_between_free_ends_is_seen(checker, candle):
    # the plate's lower 5 mm overlaps the block's upper 5 mm; the base moves 5 cm along y
    scene = _scene(checker, candle, 0.165)
    a, b, mid = _at(candle, -0.025), _at(candle, 0.025), _at(candle, 0.0)
    assert not scene.collides(a) and not scene.collides(b) and scene.collides(mid)
    sa, sb = scene.sweep_state(a), scene.sweep_state(b)
    # 25 mm off centre less the block's 8 and the plate's 5 mm half thickness: 12 mm, less
    # the candle TCP's 0.5 mm offset in y and 1 degree turn
    assert sa[0] == pytest.approx(0.0117, abs=0.0005)
    assert sb[0] == pytest.approx(0.0117, abs=0.0005)
    assert scene.held_room(a) == pytest.approx(sa[0], abs=1e-9)
    assert displacement(sa, sb, scene.moving_rbound) == pytest.approx(0.05, abs=1e-6)
    assert not swept_clear([a, b], scene, MoverValidity(scene))


def test_a_path_that_keeps_its_room_is_not_split(checker, candle):
    scene = _scene(checker, candle, 0.3)
    a, b = _at(candle, -0.025), _at(candle, 0.025)
    before = checker.counts["motion"]
    assert swept_clear([a, b], scene, MoverValidity(scene))
    # 5 cm of travel within the 3 cm of room at each end: the two ends' queries only
    assert checker.counts["motion"] - before == 2
    assert scene.held_room(a) == 0.03


def test_without_a_margin_no_distances_are_known_and_the_sweep_is_not_asked(checker, candle):
    scene = checker.motion_scene(held={"block": Pose((0.0, 0.0, 0.1))})
    before = checker.counts["motion"]
    assert swept_clear([_at(candle, -0.025), _at(candle, 0.025)], scene, MoverValidity(scene))
    assert checker.counts["motion"] == before
