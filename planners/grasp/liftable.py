"""Can a robot that grasps a part lying on the floor lift it? A filter of initial-grasp domains.

A flat plate picked near its far edge may lie partly under the picker's chassis (its top is
below the chassis, so the grasping configuration itself is collision-free). To come up it must
first leave the chassis' footprint: the gripper raises it, reaching outward as far as the arm
goes, or the base backs away while the arm raises it. When the arm is already at full reach and
every raised pose puts the plate into its own chassis, no lift exists and the scheduler's pick
fails ("no way to lift ... off the floor"). Such values used to cost a replan each (grid-2x2
used up `run`'s three replans on them before its first physics step). This module keeps a
value only if some raised pose of the scheduler's kinds exists with the robot, at that pose,
free of the floor, of itself and of the raised part: a necessary condition of the scheduler's
lift (which also checks the straight line there and the other robots), so no value that the
scheduler could lift is removed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp
from assembly_cell.scenarios.poses import Pose

LIFT_HEIGHTS_M = (0.08, 0.048, 0.024)
"""TCP rises (m) tried, the scheduler's approach distance 0.08 m and fractions of it."""
REACH_STEP_M = 0.02
"""Step (m) of the outward reach of the raised TCP, as the scheduler's horizontal slide."""
MAX_REACH_M = 0.3
"""Farthest outward reach (m) of the TCP, the scheduler's `slide_out_m`."""
BACK_OFFS_M = (0.05, 0.1, 0.2, 0.3, 0.45)
"""Base back-offs (m) tried with the TCP raised in place, as the scheduler's `lift_pose`."""

Collisions = Callable[[np.ndarray, Mapping[str, Pose], str], np.ndarray]
"""(configs (N, 8), world_T_parts, grasped part) -> (N, 3) environment, self, assembly hits."""


def _raised_targets(q: np.ndarray):
    """(base, world_T_tcp) of every raised pose tried for q, straight up first."""
    tcp = world_T_tcp(q)
    out = tcp.pos[:2] - q[:2]
    out = np.r_[out / max(float(np.linalg.norm(out)), 1e-9), 0.0]
    steps = int(round(MAX_REACH_M / REACH_STEP_M))
    for k in range(steps + 1):
        for h in LIFT_HEIGHTS_M:
            yield q[:3], Pose(tcp.pos + k * REACH_STEP_M * out + (0.0, 0.0, h), tcp.quat)
    for back in BACK_OFFS_M:
        base = np.r_[q[:2] - back * out[:2], q[2]]
        for h in LIFT_HEIGHTS_M:
            yield base, Pose(tcp.pos + (0.0, 0.0, h), tcp.quat)


def can_lift(
    q: np.ndarray, part: str, world_T_part: Pose, collisions: Collisions
) -> tuple[bool, int]:
    """(whether some raised pose of q holds `part` free of the floor, the robot itself and
    the part, number of raised poses checked)."""
    world_T_tcp_q = world_T_tcp(q)
    tcp_T_part = world_T_tcp_q.inverse() @ world_T_part
    checked = 0
    for base, target in _raised_targets(q):
        options = ik_for_base(target, base)
        if not options:
            continue
        qs = np.array(options)
        hits = collisions(qs, {part: target @ tcp_T_part}, part)
        checked += 1
        if not np.all(np.any(hits, axis=1)):
            return True, checked
    return False, checked


def liftable(qs: np.ndarray, part: str, world_T_part: Pose, collisions: Collisions) -> np.ndarray:
    """Which configurations qs (N, 8), each grasping `part` lying at `world_T_part`, can lift
    it (see `can_lift`)."""
    return np.array([can_lift(q, part, world_T_part, collisions)[0] for q in qs], dtype=bool)
