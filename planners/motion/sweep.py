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
    states = [scene.sweep_state(q) for q in points]
    return all(
        _segment(scene, valid, points[i], points[i + 1], states[i], states[i + 1], 0)
        for i in range(len(points) - 1)
    )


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
