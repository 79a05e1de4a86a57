"""A pick whose plate lies under the picker's own chassis with the arm at full reach is kept
out of the initial-grasp domain (planners.grasp.liftable): grid-2x2 lost `run`'s three replans
to such picks before its first physics step."""

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.domains import (
    DomainParams,
    _collisions,
    holding_configurations,
    operation_part_poses,
)
from assembly_cell.planners.grasp.liftable import can_lift
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.poses import Pose

PART = "plate_0_0_00"
UNDER_CHASSIS = np.array(
    [2.160396883884089, -0.25239375244555845, 0.8053187346836981, 2.967059728390361]
    + [2.2630453631752268, -1.5130894846426939, 2.766882564236041, 0.547311435611908]
)
"""grid-2x2 seed 0's pick of plate_0_0_00 (grasp 52), whose lift found no path."""


@pytest.fixture(scope="module")
def grid():
    task = builtin_task("grid-2x2")
    checker = CollisionChecker(World(task))

    def collide(qs, poses, grasped):
        return _collisions(checker, qs, poses, grasped)

    return task, checker, collide


def test_a_plate_under_the_chassis_at_full_reach_cannot_be_lifted(grid):
    """Hand-checked: the plate's centre (2.40, 0.00) is 0.27 m from the base centre (2.16,
    -0.25), inside the chassis' 0.29 m half length; the TCP is 0.454 m out. The pose itself is
    free (the plate lies below the chassis); every raised pose the arm reaches (0 and 2 cm
    out, 2.4 to 8 cm up: 6 of them) puts the plate into the chassis, and 4 cm out is beyond
    reach."""
    task, checker, collide = grid
    plate = task.part(PART).world_T_initial
    np.testing.assert_allclose(plate.pos[:2], (2.4, 0.0), atol=1e-9)
    tcp = world_T_tcp(UNDER_CHASSIS)
    assert np.linalg.norm(tcp.pos[:2] - UNDER_CHASSIS[:2]) == pytest.approx(0.454, abs=1e-3)
    assert not any(checker.configuration_collisions(UNDER_CHASSIS, {PART: plate}, PART).values())
    out = np.r_[(tcp.pos[:2] - UNDER_CHASSIS[:2]) / 0.454, 0.0]
    assert (
        ik_for_base(Pose(tcp.pos + 0.04 * out + (0, 0, 0.024), tcp.quat), UNDER_CHASSIS[:3]) == []
    )
    assert can_lift(UNDER_CHASSIS, PART, plate, collide) == (False, 6)


def _plate_ahead(q: np.ndarray, plate: Pose) -> float:
    """The plate centre's distance (m) ahead of the base centre, along the base's heading."""
    rel = plate.pos[:2] - q[:2]
    return float(np.cos(q[2]) * rel[0] + np.sin(q[2]) * rel[1])


def test_a_plate_ahead_of_the_chassis_lifts_straight_up(grid):
    """grid-2x2's first pick, 4 base samples per grasp (6 values kept by the other filters).
    Hand-checked: a plate whose near edge (its centre less the 0.11 m half side) is ahead of
    the chassis front (0.285 m, half the 0.57 m chassis) lifts at the first raised pose,
    straight up 8 cm; the one whose centre is 0.334 m ahead (near edge 6.1 cm under the
    chassis) has no raised pose free of it."""
    task, checker, collide = grid
    poses = operation_part_poses(task, 0)
    raw = holding_configurations(
        task, PART, poses, checker, DomainParams(base_samples=4), (0, PART)
    )
    ahead = [_plate_ahead(q, poses[PART]) for q in raw.configs]
    answers = [can_lift(q, PART, poses[PART], collide) for q in raw.configs]
    clear = [a for x, a in zip(ahead, answers, strict=True) if x - 0.11 > 0.285]
    assert len(clear) == 4 and all(a == (True, 1) for a in clear)
    under = [a for x, a in zip(ahead, answers, strict=True) if abs(x - 0.334) < 0.001]
    assert len(under) == 1 and not under[0][0]


def test_the_initial_grasp_domain_keeps_only_liftable_values(grid):
    """grid-2x2's first pick, 4 base samples per grasp: the values dropped as unliftable are
    exactly those `can_lift` refuses among the values the other filters keep."""
    task, checker, collide = grid
    params = DomainParams(base_samples=4)
    poses = operation_part_poses(task, 0)
    assert task.sequence[0].initial and set(poses) == {PART}
    key = (0, PART)
    kept = holding_configurations(task, PART, poses, checker, params, key, lying=True)
    raw = holding_configurations(task, PART, poses, checker, params, key)
    lifts = [can_lift(q, PART, poses[PART], collide)[0] for q in raw.configs]
    assert 0 < sum(lifts) < len(raw)
    np.testing.assert_array_equal(kept.configs, raw.configs[lifts])
    assert kept.stats.unliftable == len(raw) - sum(lifts)
    assert raw.stats.unliftable == 0
