"""Lifting a just-grasped part: the slide out from under the chassis before it rises."""

import math

import numpy as np
import pytest

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.planners.scheduling.allocation import Pick
from assembly_cell.planners.scheduling.cascade import CARTESIAN_STEP_M
from assembly_cell.planners.scheduling.scheduler import Scheduler


def reach(q) -> float:
    """The TCP's horizontal distance (m) from the base centre."""
    return float(np.linalg.norm(world_T_tcp(q).pos[:2] - q[:2]))


@pytest.fixture(scope="module")
def floor_pick(planned):
    """The stairs-2 floor pick grasping nearest its base (its arm has room to reach out), its
    TCP and the way out."""
    task, session, _, allocation, _ = planned
    picks = [e for e in allocation.events if isinstance(e, Pick)]
    pick = min(picks, key=lambda e: reach(e.holding.config))
    nearby = Scheduler(task, session.checker).nearby
    q = np.array(pick.holding.config)
    tcp = world_T_tcp(q)
    out = tcp.pos[:2] - q[:2]
    return nearby, q, tcp, np.r_[out / np.linalg.norm(out), 0.0]


def test_a_part_under_the_chassis_slides_out_at_its_height_then_rises(floor_pick):
    """A stand-in chassis: nothing may rise more than 5 mm above the grasp while the TCP is
    within 5.8 cm further out than it was grasped (joint-space steps between the IK points
    bow by less than 2 mm); the slide must go 6 cm (six 1 cm steps, the first reach clear),
    at the grasp's height, then rise approach_m (8 cm) there."""
    nearby, q, tcp, out = floor_pick
    r0, limit = reach(q), 0.06

    def valid(c) -> bool:
        low = world_T_tcp(c).pos[2] <= tcp.pos[2] + 0.005
        return bool(low or reach(c) >= r0 + limit - 0.002)

    path = nearby.slide_out_path(q, out, valid)
    assert path is not None
    assert all(valid(c) for c in path)
    assert np.allclose(path[:, :3], q[:3])  # the base never moves
    z = np.array([world_T_tcp(c).pos[2] for c in path])
    r = np.array([reach(c) for c in path])
    rising = int(np.argmax(z > tcp.pos[2] + 1e-4))
    assert np.allclose(z[:rising], tcp.pos[2], atol=1e-4)  # level while under the chassis
    steps = math.ceil(limit / CARTESIAN_STEP_M - 1e-9)
    assert r[rising - 1] == pytest.approx(r0 + steps * CARTESIAN_STEP_M, abs=1e-4)
    assert z[-1] - tcp.pos[2] == pytest.approx(nearby.p.approach_m, abs=1e-4)
    assert r[-1] == pytest.approx(r[rising - 1], abs=1e-4)  # straight up at that reach


def test_a_slide_that_meets_something_first_finds_no_lift(floor_pick):
    """A wall 3 cm further out stops the slide before the 6 cm chassis is cleared: None."""
    nearby, q, tcp, out = floor_pick
    r0 = reach(q)

    def valid(c) -> bool:
        if reach(c) > r0 + 0.03 + 0.002:
            return False
        return bool(world_T_tcp(c).pos[2] <= tcp.pos[2] + 0.005 or reach(c) >= r0 + 0.058)

    assert nearby.slide_out_path(q, out, valid) is None
