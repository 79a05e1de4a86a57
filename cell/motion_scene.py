"""The motion planners' validity query: one robot moving, carrying parts, among still things.

A checker's motion scenes share one compiled K-robot world (`SceneWorld`); each scene writes its
own collision bits, standing robots and resting parts into it when it is asked and the world is
set up for another scene, so switching between scenes costs one rewrite and asking the same
scene again costs nothing. Held parts follow the gripper (a second mj_kinematics pass after the
gripper pose is known).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from assembly_cell.cell.collision_bits import SceneBit, refresh_body_bits
from assembly_cell.cell.query_worlds import fast_configuration, geom_name, parked_qpos, readonly
from assembly_cell.cell.world import CONFIG_DIM, World, check_configuration
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose


class SceneWorld:
    """The K-robot scene world that motion scenes share, and the scene it is set up for."""

    def __init__(self, world: World):
        self.world = world
        self._set_up_for: MotionScene | None = None

    def set_up_for(self, scene: MotionScene, apply: Callable[[World], None]) -> World:
        """The world, set up for `scene`: `apply(world)` runs first when it was set up for
        another scene (or none)."""
        if self._set_up_for is not scene:
            apply(self.world)
            self._set_up_for = scene
        return self.world


class MotionScene:
    """One robot moving (with a held assembly) among robots and parts that stand still.

    Built by `CollisionChecker.motion_scene`; `collides(q)` is the validity query of a motion
    planner, counted in `counts["motion"]`. Scene world bits (`SceneBit`): the mover's geoms
    MOVER / MOVER|STANDING|HELD (itself, everything, held parts), standing robots, the floor and
    resting parts STANDING / none (the mover and held parts only), held parts HELD / STANDING (the
    mover and standing things, not each other). Filtered: the mover's fingers against held parts,
    the mover's base geoms against the floor plane. With a margin the mover's and its held
    parts' geoms carry it, so MuJoCo also reports the pairs closer than the margin, with their
    distance: `clearance` answers contact and the robot's room from standing robots and resting
    parts in one query, `sweep_state` the room of robot and held parts together.
    """

    def __init__(
        self, shared: SceneWorld, counts: dict[str, int], others, world_T_parts, held, margin=0.0
    ):
        world = shared.world
        self._shared, self._counts, self._world = shared, counts, world
        m = world.model
        mover = world.robots[0]
        names = world.part_names
        unknown = [n for n in [*world_T_parts, *held] if n not in names]
        if unknown:
            raise InputError(f"unknown parts {unknown}; parts are: {', '.join(names) or 'none'}")
        both = sorted(set(world_T_parts) & set(held))
        if both:
            raise InputError(f"parts {both} are both held and standing")
        others = [check_configuration(q) for q in others]
        if len(others) > len(world.robots) - 1:
            raise InputError(f"at most {len(world.robots) - 1} standing robots, got {len(others)}")
        self._others = others
        self._world_T_parts = dict(world_T_parts)
        site = mover.tcp_site
        gripper_T_tcp = Pose(m.site_pos[site], m.site_quat[site])
        self._held = []
        for name, tcp_T_part in held.items():
            if not isinstance(tcp_T_part, Pose):
                raise InputError(f"held pose of {name!r} must be a Pose (tcp_T_part)")
            gripper_T_part = gripper_T_tcp @ tcp_T_part
            adr = world.part(name).qpos_adr
            self._held.append((adr, np.array(gripper_T_part.pos), np.array(gripper_T_part.quat)))
        n = m.ngeom
        self._contype = np.zeros(n, np.int32)
        self._conaffinity = np.zeros(n, np.int32)
        self._contype[mover.geom_ids] = SceneBit.MOVER
        self._conaffinity[mover.geom_ids] = SceneBit.MOVER | SceneBit.STANDING | SceneBit.HELD
        for j in range(1, len(others) + 1):
            self._contype[world.robots[j].geom_ids] = SceneBit.STANDING
        self._contype[world.floor_geom_ids] = SceneBit.STANDING
        for p in world.parts:
            if p.name in self._world_T_parts:
                self._contype[p.geom_ids] = SceneBit.STANDING
        held_geoms = np.zeros(n, bool)
        for name in held:
            ids = world.part(name).geom_ids
            held_geoms[ids] = True
            self._contype[ids], self._conaffinity[ids] = SceneBit.HELD, SceneBit.STANDING
        finger = np.zeros(n, bool)
        finger[mover.finger_geom_ids] = True
        base = np.zeros(n, bool)
        base[mover.base_geom_ids] = True
        plane = np.zeros(n, bool)
        plane[world.floor_geom_ids] = (
            m.geom_type[world.floor_geom_ids] == mujoco.mjtGeom.mjGEOM_PLANE
        )
        ignored = np.outer(finger, held_geoms) | np.outer(base, plane)
        self._ignored = readonly(ignored | ignored.T)
        self._mover_adr = mover.qpos_adr[:CONFIG_DIM]
        self._moving_ids = np.flatnonzero((self._conaffinity & SceneBit.MOVER) | held_geoms)
        self._standing_ids = np.flatnonzero((self._contype == SceneBit.STANDING) & ~plane)
        if not (isinstance(margin, int | float) and math.isfinite(margin) and margin >= 0):
            raise InputError(f"margin must be a number of m >= 0, got {margin!r}")
        self.margin = float(margin)
        self._geom_margin = np.zeros(n)
        self._geom_margin[mover.geom_ids] = self.margin
        self._geom_margin[held_geoms] = self.margin
        self._body_margin = np.zeros(m.nbody)
        self._body_margin[np.asarray(mover.body_ids)] = self.margin
        self._body_margin[m.geom_bodyid[held_geoms]] = self.margin
        standing = np.zeros(n, bool)
        standing[self._standing_ids] = True
        standing[world.floor_geom_ids] = False
        robot = np.zeros(n, bool)
        robot[mover.geom_ids] = True
        room = np.outer(robot, standing)
        self._room = readonly(room | room.T)
        swept = np.outer(robot | held_geoms, standing)
        self._swept_room = readonly(swept | swept.T)
        apart = np.outer(held_geoms, standing)
        self._held_room = readonly(apart | apart.T)
        self.moving_rbound = readonly(m.geom_rbound[self._moving_ids].copy())
        self._standing: tuple[np.ndarray, np.ndarray] | None = None  # centres as x + iy, radii

    def _apply(self, w: World) -> None:
        """Make the shared scene world this scene's (bits, standing robots, resting parts)."""
        m = w.model
        m.geom_contype[:] = self._contype
        m.geom_conaffinity[:] = self._conaffinity
        m.geom_margin[:] = self._geom_margin
        m.body_margin[:] = self._body_margin
        refresh_body_bits(m)
        qpos = w.data.qpos
        for j, robot in enumerate(w.robots[1:], start=1):
            far = np.r_[1000.0 + 10.0 * j, 1000.0, 0.0, w.home[3:]]
            qpos[robot.qpos_adr[:CONFIG_DIM]] = (
                self._others[j - 1] if j <= len(self._others) else far
            )
        for k, p in enumerate(w.parts):
            pose = self._world_T_parts.get(p.name)
            if pose is None:
                qpos[p.qpos_adr : p.qpos_adr + 7] = parked_qpos(k)
            else:
                qpos[p.qpos_adr : p.qpos_adr + 3] = pose.pos
                qpos[p.qpos_adr + 3 : p.qpos_adr + 7] = pose.quat

    def _contacts(self, q) -> np.ndarray:
        w = self._shared.set_up_for(self, self._apply)
        m, d = w.model, w.data
        d.qpos[self._mover_adr] = fast_configuration(q)
        mujoco.mj_kinematics(m, d)
        if self._held:
            gripper = w.robots[0].arm_link_5
            xpos, xquat, qpos = d.xpos[gripper], d.xquat[gripper], d.qpos
            for adr, pos, quat in self._held:
                mujoco.mju_mulPose(
                    qpos[adr : adr + 3], qpos[adr + 3 : adr + 7], xpos, xquat, pos, quat
                )
            mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        pairs = d.contact.geom[: d.ncon]
        kept = ~self._ignored[pairs[:, 0], pairs[:, 1]]
        return pairs[kept], d.contact.dist[: d.ncon][kept]

    def _touching(self, q) -> np.ndarray:
        pairs, dist = self._contacts(q)
        return pairs[dist < 0.0] if self.margin > 0 else pairs

    def collides(self, q) -> bool:
        """Whether the mover at q (its held parts following the gripper) touches anything."""
        self._counts["motion"] += 1
        return len(self._touching(q)) > 0

    def clearance(self, q) -> float:
        """-1 when the mover at q touches anything, else its robot's distance (m) from the
        nearest standing robot or resting part, capped at the scene's margin (one query)."""
        self._counts["motion"] += 1
        pairs, dist = self._contacts(q)
        if self.margin > 0:
            if np.any(dist < 0.0):
                return -1.0
            near = dist[self._room[pairs[:, 0], pairs[:, 1]]]
            return float(min(self.margin, near.min())) if near.size else self.margin
        return -1.0 if len(pairs) else 0.0

    def sweep_state(self, q) -> tuple[float, np.ndarray, np.ndarray]:
        """(room, centres (k, 3), orientations (k, 3, 3)) of the mover's and its held parts'
        geoms at q (order of `moving_rbound`): room is -1 when the mover touches anything,
        else the distance (m) of the nearest of those geoms, held parts included, from a
        standing robot or resting part, capped at the scene's margin (0 without a margin:
        no distances known). One query; what `planners.motion.sweep` needs to tell whether
        the motion between two checked configurations can pass through something."""
        self._counts["motion"] += 1
        pairs, dist = self._contacts(q)
        d = self._world.data
        centres = d.geom_xpos[self._moving_ids].copy()
        frames = d.geom_xmat[self._moving_ids].reshape(-1, 3, 3).copy()
        if self.margin <= 0:
            return (-1.0 if len(pairs) else 0.0), centres, frames
        if np.any(dist < 0.0):
            return -1.0, centres, frames
        near = dist[self._swept_room[pairs[:, 0], pairs[:, 1]]]
        room = float(min(self.margin, near.min())) if near.size else self.margin
        return room, centres, frames

    def held_room(self, q) -> float:
        """-1 when the mover at q touches anything, else the distance (m) of its held parts
        from the nearest standing robot or resting part, capped at the scene's margin (the
        margin when it holds nothing; 0 without a margin). One query."""
        self._counts["motion"] += 1
        pairs, dist = self._contacts(q)
        if self.margin <= 0:
            return -1.0 if len(pairs) else 0.0
        if np.any(dist < 0.0):
            return -1.0
        near = dist[self._held_room[pairs[:, 0], pairs[:, 1]]]
        return float(min(self.margin, near.min())) if near.size else self.margin

    def planar_reach(self, q) -> float | None:
        """The radius about q's base axis, seen from above, that holds the mover and its held
        parts (bounding spheres), or None when q collides (counts as a check).

        Moving the base in the plane with the arm as at q keeps the mover's contacts with
        itself, its held parts and the floor plane as they are at q, so with a free q the
        standing things are all that `planar_clear` has to keep away."""
        if self.collides(q):
            return None
        d, m = self._world.data, self._world.model
        if self._standing is None:
            ids = self._standing_ids
            xy = d.geom_xpos[ids, :2]
            self._standing = (xy[:, 0] + 1j * xy[:, 1], m.geom_rbound[ids].copy())
        ids = self._moving_ids
        off = d.geom_xpos[ids, :2] - np.asarray(q[:2], dtype=float)
        return float(np.max(np.hypot(off[:, 0], off[:, 1]) + m.geom_rbound[ids]))

    def planar_gap(self, q) -> float | None:
        """The distance (m) seen from above from q's base axis to the nearest standing robot's
        or resting part's geom (bounding circles, no MuJoCo query; inf with none), or None
        before `planar_reach` has been asked."""
        if self._standing is None:
            return None
        centres, radius = self._standing
        if len(radius) == 0:
            return math.inf
        return float((np.abs(centres - complex(q[0], q[1])) - radius).min())

    def planar_clear(self, q, reach: float, margin: float = 0.0) -> bool:
        """Whether the circle of radius `reach` about q's base clears every standing robot's
        and resting part's geom (bounding circles seen from above) by more than `margin`: then
        q, with the arm of the `planar_reach` that gave `reach`, touches nothing (sufficient,
        not necessary; no MuJoCo query)."""
        if self._standing is None:
            return False
        centres, radius = self._standing
        if len(radius) == 0:
            return True
        gaps = np.abs(centres - complex(q[0], q[1])) - radius
        return bool(gaps.min() > reach + margin)

    def explain(self, q) -> tuple[tuple[str, str], ...]:
        """The counted contacts at q as geom-name pairs."""
        m = self._world.model
        return tuple((geom_name(m, a), geom_name(m, b)) for a, b in self._touching(q))
