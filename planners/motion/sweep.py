"""Whether a checked path can pass through something between its checks (conservative
advancement).

The planners check a path at configurations a resolution apart (2 cm of base, 3 degrees of
joint): enough to keep a robot's 3 cm clearance, not to see a 12 mm plate that a held plate
sweeps past with a 1 mm gap. stairs-9's riser8 came in to its pre-insert pose, 1 mm from
tread7's edge, on a 2 cm base leg whose two ends were free and whose middle went 5.9 mm into
tread7 (both plates where the plan put them); in physics the push rolled the holder's wrist
(joint 5, 1 N m) and the staircase turned 6 degrees.

Between two configurations no point of the mover and its held parts moves farther than the
largest of its geoms' displacements, each the centre's travel plus its bounding radius times
its turn (the ends' difference: the segments are short, their motion nearly straight). When
that is at most the room both ends keep from standing things, the segment cannot reach them;
otherwise it is split at its middle, which is checked, down to `SWEEP_MIN_M`.
"""

from __future__ import annotations

import numpy as np

from assembly_cell.cell.motion_scene import MotionScene
from assembly_cell.planners.motion.planning import wrap_angle

SWEEP_MIN_M = 0.0005
"""A segment moving no point farther than this (m) between two free ends is accepted
without a split: it can go at most about half of it into anything."""
SWEEP_DEPTH = 24
"""Most halvings (count) of one segment."""


def displacement(a, b, rbound: np.ndarray) -> float:
    """Largest travel (m) of a point of the geoms between two `MotionScene.sweep_state`s."""
    _, pa, ra = a
    _, pb, rb = b
    trace = np.einsum("kij,kij->k", ra, rb)
    turn = np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))
    return float(np.max(np.linalg.norm(pa - pb, axis=1) + rbound * turn))


def swept_clear(waypoints, scene: MotionScene, valid) -> bool:
    """Whether the straight joint-space segments between `waypoints` keep the mover and its
    held parts off every standing robot and resting part of `scene` (a scene with a margin;
    without one no distances are known and True is returned); `valid` checks the middles."""
    if scene.margin <= 0:
        return True
    points = [np.asarray(q, dtype=float) for q in waypoints]
    states: dict[int, tuple] = {}

    def state(i: int):
        if i not in states:
            states[i] = scene.sweep_state(points[i])
        return states[i]

    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        if _planar(valid, a, b):
            continue
        if not _segment(scene, valid, a, b, state(i), state(i + 1), 0):
            return False
    return True


def _planar(valid, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether a base-only segment with a fixed arm (`MoverValidity.planar_room`) is clear by
    its bounding circles alone: no point of the mover moves farther than the base's travel
    plus its reach times the turn, and that is within the room both ends keep."""
    if not np.array_equal(a[3:], b[3:]) or not hasattr(valid, "planar_room"):
        return False
    ends = valid.planar_room(a), valid.planar_room(b)
    if ends[0] is None or ends[1] is None or min(ends[0][0], ends[1][0]) < 0.0:
        return False
    reach = max(ends[0][1], ends[1][1])
    turn = abs(float(wrap_angle(b[2] - a[2])))
    travel = float(np.hypot(*(b[:2] - a[:2]))) + reach * turn
    return travel <= ends[0][0] + ends[1][0]


def _segment(scene, valid, a, b, sa, sb, depth: int) -> bool:
    if sa[0] < 0.0 or sb[0] < 0.0:
        return False
    travel = displacement(sa, sb, scene.moving_rbound)
    if travel <= sa[0] + sb[0] or travel <= SWEEP_MIN_M:
        return True
    if depth >= SWEEP_DEPTH:
        return False
    delta = b - a
    delta[2] = float(wrap_angle(delta[2]))
    mid = a + 0.5 * delta
    if not valid(mid):
        return False
    sm = scene.sweep_state(mid)
    return _segment(scene, valid, a, mid, sa, sm, depth + 1) and _segment(
        scene, valid, mid, b, sm, sb, depth + 1
    )
