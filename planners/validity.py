"""The validity query of one robot's move, with a cheap answer for base-only motion.

A motion planner asks thousands of times per move whether the mover is free at q. Most of a
base move's configurations stand far from everything: when q's arm is that of a configuration
already seen free (`fix_arm`), planar motion keeps the mover's contacts with itself, its held
parts and the floor plane unchanged, so a bounding-circle test against the standing robots and
resting parts (`cell.collision.MotionScene.planar_clear`) answers "free" without MuJoCo. Every
other query goes to MuJoCo, then to the optional room test (clearance from standing things).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cell.collision import MotionScene

PLANAR_PAD_M = 0.02
"""Added to the room test's clearance in the planar answer: the room test measures the robot
with its fingers as its own model holds them, up to 11.5 mm from where the scene has them."""


class MoverValidity:
    """q -> whether the mover is valid at q: no contact in `scene` and, with `room`, room(q).

    `margin` is the largest clearance `room` asks for (0 without it): a planar answer keeps
    that much more `PLANAR_PAD_M` from every standing thing.
    """

    def __init__(
        self,
        scene: MotionScene,
        room: Callable[[np.ndarray], bool] | None = None,
        margin: float = 0.0,
    ):
        self.scene, self.room = scene, room
        self.margin = float(margin) + (PLANAR_PAD_M if room is not None else 0.0)
        self._reach: dict[bytes, float | None] = {}
        self.planar = 0

    def fix_arm(self, q) -> None:
        """Let configurations with q's arm be answered in the plane where they can be (nothing
        changes when q itself collides)."""
        q = np.asarray(q, dtype=float)
        key = q[3:].tobytes()
        if key not in self._reach:
            self._reach[key] = self.scene.planar_reach(q)

    def __call__(self, q) -> bool:
        if self._reach:
            reach = self._reach.get(np.asarray(q, dtype=float)[3:].tobytes())
            if reach is not None and self.scene.planar_clear(q, reach, self.margin):
                self.planar += 1
                return True
        if self.scene.collides(q):
            return False
        return self.room is None or self.room(q)
