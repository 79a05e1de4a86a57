"""The validity query of one robot's move, with a cheap answer for base-only motion.

A motion planner asks thousands of times per move whether the mover is free at q. Most of a
base move's configurations stand far from everything: when q's arm is that of a configuration
already seen free (`fix_arm`), planar motion keeps the mover's contacts with itself, its held
parts and the floor plane unchanged, so a bounding-circle test against the standing robots and
resting parts (`cell.motion_scene.MotionScene.planar_clear`) answers "free" without MuJoCo. Every
other query is one MuJoCo query answering both contact and, with a room requirement, the room
kept from standing things (`MotionScene.clearance`, the scene built with that margin).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from assembly_cell.cell.motion_scene import MotionScene


class MoverValidity:
    """q -> whether the mover is valid at q: no contact in `scene` and, with `need`, at least
    need(q) metres from every standing robot and resting part (at most the scene's margin,
    which a planar answer keeps)."""

    def __init__(self, scene: MotionScene, need: Callable[[np.ndarray], float] | None = None):
        self.scene, self.need = scene, need
        self.margin = scene.margin if need is not None else 0.0
        self._reach: dict[bytes, float | None] = {}
        self.planar = 0

    def fix_arm(self, q) -> None:
        """Let configurations with q's arm be answered in the plane where they can be (nothing
        changes when q itself collides)."""
        q = np.asarray(q, dtype=float)
        key = q[3:].tobytes()
        if key not in self._reach:
            self._reach[key] = self.scene.planar_reach(q)

    def planar_room(self, q) -> tuple[float, float] | None:
        """(room, reach) in m for q whose arm was fixed (`fix_arm`): the gap seen from above
        between the circle of `reach` about q's base axis, which holds the mover and its held
        parts, and the standing things' bounding circles (no MuJoCo query); None otherwise."""
        reach = self._reach.get(np.asarray(q, dtype=float)[3:].tobytes())
        gap = None if reach is None else self.scene.planar_gap(q)
        return None if gap is None else (gap - reach, reach)

    def __call__(self, q) -> bool:
        if self._reach:
            reach = self._reach.get(np.asarray(q, dtype=float)[3:].tobytes())
            if reach is not None and self.scene.planar_clear(q, reach, self.margin):
                self.planar += 1
                return True
        if self.need is None:
            return not self.scene.collides(q)
        room = self.scene.clearance(q)
        return room >= 0.0 and room >= self.need(q)
