"""Collision queries answered by MuJoCo contacts, on dedicated query worlds.

The execution world is never touched: a `CollisionChecker` compiles its own small worlds from the
same robot MJCF and the same parts, each with its own MjData, and sets geom contype/conaffinity
bits (cell/collision_bits.py) in those query models so that MuJoCo only generates the contacts a
query can be about.

- pair world: two robots, no floor, no parts. Robot A's collision geoms ROBOT_A / ROBOT_B, robot
  B's ROBOT_B / ROBOT_A (`PairBit`), so A touches B and neither touches itself. Any contact is a
  robot-robot collision. A robot-robot check between two configurations does not depend on which
  physical robots they are, so every such query runs on robots 0 and 1 of this world. A
  bounding-sphere test (`may_touch`, cell/robot_bounds.py) rejects far-apart pairs first.
- single world: one robot, the floor and every part. Robot geoms ROBOT / ROBOT (`SingleBit`: they
  touch each other, the floor and parts), static world geoms and part geoms none / ROBOT (they
  touch the robot only, never each other). Parts not in a query are parked far above the cell
  (cell/query_worlds.py).
- scene world (`motion_scene`, for motion planning): all K robots and parts, shared by the motion
  scenes of this checker (cell/motion_scene.py).

Contacts in the single world are then classified by geom pair (vectorised over the contact list):

- environment: a robot geom against a static world geom, except base_link geoms (chassis,
  wheels) against a plane (the floor they stand on);
- self: two geoms of the robot on bodies that are not adjacent (MuJoCo's parent-child filter
  drops adjacent pairs; the two sibling fingers are excluded explicitly, and so is any body pair
  the robot MJCF excludes);
- assembly: a robot geom against a part geom, except the grasped part against the finger geoms
  (palm contact still counts).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from assembly_cell.cell.collision_bits import (
    Bits,
    PairBit,
    SingleBit,
    refresh_body_bits,
    set_bits,
)
from assembly_cell.cell.motion_scene import MotionScene, SceneWorld
from assembly_cell.cell.query_worlds import fast_configuration, geom_name, parked_qpos, readonly
from assembly_cell.cell.robot_bounds import robot_bounds
from assembly_cell.cell.world import (
    CONFIG_DIM,
    FINGER_BODIES,
    FINGER_OPEN,
    World,
    check_configuration,
    set_robot_configuration,
)
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose

SELF_EXCLUDED_BODY_PAIRS = (FINGER_BODIES,)


ROBOT_CLEARANCE_M = 0.003
"""Two robots' configurations in a plan keep at least this distance (m) between their arms'
geoms (arm_link_2 to the fingers): the executor's arm makes up for its base's sensed tracking
error, so an arm strays from its plan only by the sensing noise and the corrections."""
BASE_CLEARANCE_M = 0.008
"""Two robots' geoms that move rigidly with their bases (chassis, wheels, arm_link_0 and
arm_link_1: `BASE_CARRIED_BODIES`) keep at least this distance (m) in a plan: the base's
tracking error (2 mm per axis and robot, so about 2.8 mm between two bases, one standard
deviation) is not made up for there; 8 mm is nearly three of them. A base-carried geom and an
arm geom keep the mean of the two clearances (5.5 mm)."""
BASE_CARRIED_BODIES = ("base_link", "arm_link_0", "arm_link_1")
"""The robot bodies that follow the base's pose rigidly (arm_link_1 turns with joint 1 only)."""


def inflate_geoms(m: mujoco.MjModel, geoms: np.ndarray, by: float) -> None:
    """Grow primitive geoms by `by` (m) on every side, bounding radii and boxes with them, so
    that two inflated geoms touch where the real ones come within 2 * `by` (MuJoCo's geom
    margin is not honoured by every pair's collider: cylinder pairs ignore it). The bodies'
    compiled bounding-volume boxes grow with them, or the midphase would skip the new
    contacts."""
    if by <= 0:
        return
    geoms = np.asarray(geoms, dtype=int)
    kinds = m.geom_type[geoms]
    grow = {
        int(mujoco.mjtGeom.mjGEOM_BOX): 3,
        int(mujoco.mjtGeom.mjGEOM_CYLINDER): 2,
        int(mujoco.mjtGeom.mjGEOM_CAPSULE): 1,
        int(mujoco.mjtGeom.mjGEOM_SPHERE): 1,
        int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): 3,
    }
    for g, kind in zip(geoms, kinds, strict=True):
        n = grow.get(int(kind))
        if n is None:
            raise InputError(f"geom {m.geom(int(g)).name!r}: only primitive robot geoms inflate")
        m.geom_size[g, :n] += by
    m.geom_rbound[geoms] += by * math.sqrt(3.0)
    m.geom_aabb[geoms, 3:] += by
    bodies = np.unique(m.geom_bodyid[geoms])
    for b in bodies:
        first, count = int(m.body_bvhadr[b]), int(m.body_bvhnum[b])
        if first >= 0:
            m.bvh_aabb[first : first + count, 3:] += by


def base_carried_geoms(m: mujoco.MjModel, robot) -> np.ndarray:
    """The robot's collision geoms on `BASE_CARRIED_BODIES` (ids, sorted)."""
    bodies = {m.body(robot.prefix + name).id for name in BASE_CARRIED_BODIES}
    geoms = np.asarray(robot.geom_ids, dtype=int)
    return np.sort(geoms[np.isin(m.geom_bodyid[geoms], list(bodies))])


class CollisionChecker:
    """MuJoCo contact queries for planners; counts its queries in `counts` / `checks`.

    Build it from a World (its robot model and parts are used; its data is never touched).
    """

    def __init__(self, world: World):
        self._pair = World((), robots=2, floor=False, robot_xml=world.robot_xml)
        self._single = World(
            world.part_specs,
            robots=1,
            floor=True,
            robot_xml=world.robot_xml,
            cell_size=world.cell_size,
        )
        self.part_names = world.part_names
        self._world_spec = world
        self._scene: SceneWorld | None = None
        self.bounds = robot_bounds(self._pair, 0)
        self._spheres = tuple(tuple(float(v) for v in row) for row in self.bounds.spheres)
        self.counts = {"robot_robot": 0, "environment": 0, "self": 0, "assembly": 0, "motion": 0}
        self._setup_pair()
        self._setup_single()

    @property
    def pair_world(self) -> World:
        """The two-robot query world (read it, e.g. for benchmarks; do not change it)."""
        return self._pair

    @property
    def checks(self) -> int:
        """Total number of queries answered (bounding-sphere rejections included)."""
        return sum(self.counts.values())

    def _setup_pair(self) -> None:
        w = self._pair
        m = w.model
        set_bits(m, np.arange(m.ngeom), Bits(PairBit(0), PairBit(0)))
        set_bits(m, w.robots[0].geom_ids, Bits(PairBit.ROBOT_A, PairBit.ROBOT_B))
        set_bits(m, w.robots[1].geom_ids, Bits(PairBit.ROBOT_B, PairBit.ROBOT_A))
        refresh_body_bits(m)
        for r in w.robots:
            carried = base_carried_geoms(m, r)
            arm = np.setdiff1d(np.asarray(r.geom_ids, dtype=int), carried)
            inflate_geoms(m, carried, BASE_CLEARANCE_M / 2)
            inflate_geoms(m, arm, ROBOT_CLEARANCE_M / 2)
        for i in range(2):
            set_robot_configuration(w, i, w.home, FINGER_OPEN)
        self._pair_adr = [r.qpos_adr[:CONFIG_DIM] for r in w.robots]
        starts = [int(a[0]) for a in self._pair_adr]
        contiguous = all(
            np.array_equal(a, np.arange(s, s + CONFIG_DIM))
            for a, s in zip(self._pair_adr, starts, strict=True)
        )
        self._pair_slices = [slice(s, s + CONFIG_DIM) for s in starts] if contiguous else None

    def _setup_single(self) -> None:
        w = self._single
        m = w.model
        robot = w.robots[0]
        touching_robot = Bits(SingleBit(0), SingleBit.ROBOT)
        set_bits(m, np.arange(m.ngeom), Bits(SingleBit(0), SingleBit(0)))
        set_bits(m, robot.geom_ids, Bits(SingleBit.ROBOT, SingleBit.ROBOT))
        set_bits(m, w.floor_geom_ids, touching_robot)
        for p in w.parts:
            set_bits(m, p.geom_ids, touching_robot)
        refresh_body_bits(m)
        set_robot_configuration(w, 0, w.home, FINGER_OPEN)
        n = m.ngeom
        is_robot = np.zeros(n, bool)
        is_robot[robot.geom_ids] = True
        is_static = np.zeros(n, bool)
        is_static[w.floor_geom_ids] = True
        is_plane = is_static & (m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
        is_base = np.zeros(n, bool)
        is_base[robot.base_geom_ids] = True
        part_of = np.full(n, -1)
        for k, p in enumerate(w.parts):
            part_of[p.geom_ids] = k
        finger = np.zeros(n, bool)
        finger[robot.finger_geom_ids] = True

        env = np.outer(is_robot, is_static) & ~np.outer(is_base, is_plane)
        self_pairs = np.outer(is_robot, is_robot)
        body = m.geom_bodyid
        excluded = {
            frozenset((m.body(robot.prefix + a).id, m.body(robot.prefix + b).id))
            for a, b in SELF_EXCLUDED_BODY_PAIRS
        }
        for g1 in robot.geom_ids:
            for g2 in robot.geom_ids:
                if frozenset((int(body[g1]), int(body[g2]))) in excluded:
                    self_pairs[g1, g2] = False
        assembly = np.outer(is_robot, part_of >= 0)
        self._env = readonly(env | env.T)
        self._self = readonly(self_pairs)
        self._assembly = readonly(assembly | assembly.T)
        self._part_of = readonly(part_of)
        self._finger = readonly(finger)
        self._parked = [parked_qpos(k) for k in range(len(w.parts))]
        self._part_index = {p.name: k for k, p in enumerate(w.parts)}
        self._single_adr = robot.qpos_adr[:CONFIG_DIM]
        self._place_parts({})

    def motion_scene(
        self,
        others=(),
        world_T_parts: Mapping[str, Pose] | None = None,
        held: Mapping[str, Pose] | None = None,
        margin: float = 0.0,
    ) -> MotionScene:
        """A validity query for one moving robot: `others` are the standing robots'
        configurations, `world_T_parts` the resting parts, `held` maps each carried part to its
        pose in the TCP frame (tcp_T_part). Parts in neither are out of the way. With `margin`
        (m) the scene also measures the mover's clearance from standing things up to it."""
        others = list(others)
        robots = max(len(self._world_spec.robots), len(others) + 1)
        if self._scene is None or len(self._scene.world.robots) < robots:
            spec = self._world_spec
            world = World(
                spec.part_specs,
                robots=robots,
                floor=True,
                robot_xml=spec.robot_xml,
                cell_size=spec.cell_size,
            )
            self._scene = SceneWorld(world)
        return MotionScene(
            self._scene, self.counts, others, world_T_parts or {}, held or {}, margin
        )

    # -- robot against robot -------------------------------------------------------------------

    def may_touch(self, qa, qb) -> bool:
        """False when the two robots' bounding spheres are apart (then they cannot collide)."""
        ca, sa = math.cos(qa[2]), math.sin(qa[2])
        cb, sb = math.cos(qb[2]), math.sin(qb[2])
        dx0, dy0 = qa[0] - qb[0], qa[1] - qb[1]
        for xa, ya, za, ra in self._spheres:
            ax, ay = ca * xa - sa * ya, sa * xa + ca * ya
            for xb, yb, zb, rb in self._spheres:
                dx = dx0 + ax - (cb * xb - sb * yb)
                dy = dy0 + ay - (sb * xb + cb * yb)
                dz = za - zb
                reach = ra + rb + BASE_CLEARANCE_M
                if dx * dx + dy * dy + dz * dz <= reach * reach:
                    return True
        return False

    def may_touch_batch(self, qa, qb) -> np.ndarray:
        """`may_touch` for (n, 8) arrays of configuration pairs, vectorised."""
        sa = self.bounds.world_spheres_batch(np.atleast_2d(qa))
        sb = self.bounds.world_spheres_batch(np.atleast_2d(qb))
        diff = sa[:, :, None, :3] - sb[:, None, :, :3]
        reach = sa[:, :, None, 3] + sb[:, None, :, 3] + BASE_CLEARANCE_M
        return np.any(np.sum(diff * diff, axis=-1) <= reach * reach, axis=(1, 2))

    def robots_collide(self, qa, qb) -> bool:
        """Whether a robot at qa and another at qb (8-vectors, fingers open) touch."""
        qa, qb = fast_configuration(qa), fast_configuration(qb)
        self.counts["robot_robot"] += 1
        if not self.may_touch(qa, qb):
            return False
        w = self._pair
        if self._pair_slices is not None:
            w.data.qpos[self._pair_slices[0]] = qa
            w.data.qpos[self._pair_slices[1]] = qb
        else:
            w.data.qpos[self._pair_adr[0]] = qa
            w.data.qpos[self._pair_adr[1]] = qb
        mujoco.mj_kinematics(w.model, w.data)
        mujoco.mj_collision(w.model, w.data)
        return w.data.ncon > 0

    # -- one robot against itself, the environment and an assembly -----------------------------

    def _place_parts(self, world_T_parts: Mapping[str, Pose]) -> None:
        unknown = [n for n in world_T_parts if n not in self._part_index]
        if unknown:
            raise InputError(
                f"unknown parts {unknown}; parts are: {', '.join(self.part_names) or 'none'}"
            )
        qpos = self._single.data.qpos
        for k, p in enumerate(self._single.parts):
            pose = world_T_parts.get(p.name)
            if pose is None:
                qpos[p.qpos_adr : p.qpos_adr + 7] = self._parked[k]
            elif isinstance(pose, Pose):
                qpos[p.qpos_adr : p.qpos_adr + 3] = pose.pos
                qpos[p.qpos_adr + 3 : p.qpos_adr + 7] = pose.quat
            else:
                raise InputError(
                    f"pose of part {p.name!r} must be a Pose, got {type(pose).__name__}"
                )

    def _single_contacts(self, q, world_T_parts, fingers) -> np.ndarray:
        w = self._single
        q = check_configuration(q)
        w.data.qpos[self._single_adr] = q
        if fingers is not None:
            w.data.qpos[w.robots[0].qpos_adr[CONFIG_DIM:]] = np.broadcast_to(fingers, (2,))
        self._place_parts(world_T_parts or {})
        mujoco.mj_kinematics(w.model, w.data)
        mujoco.mj_collision(w.model, w.data)
        return w.data.contact.geom[: w.data.ncon].copy()

    def _grasped_index(self, grasped: str | None) -> int:
        if grasped is None:
            return -2
        if grasped not in self._part_index:
            raise InputError(
                f"grasped part {grasped!r} unknown; parts are: {', '.join(self.part_names)}"
            )
        return self._part_index[grasped]

    def _classify(self, pairs: np.ndarray, grasped: int) -> dict[str, np.ndarray]:
        a, b = pairs[:, 0], pairs[:, 1]
        part = np.maximum(self._part_of[a], self._part_of[b])
        held = (self._finger[a] | self._finger[b]) & (part == grasped)
        return {
            "environment": self._env[a, b],
            "self": self._self[a, b],
            "assembly": self._assembly[a, b] & ~held,
        }

    def environment_collides(self, q) -> bool:
        """Robot at q against the floor and fixed bodies (the base on the floor is fine)."""
        self.counts["environment"] += 1
        return bool(np.any(self._classify(self._single_contacts(q, {}, None), -2)["environment"]))

    def self_collides(self, q, fingers=None) -> bool:
        """Robot at q touching itself between non-adjacent links."""
        self.counts["self"] += 1
        return bool(np.any(self._classify(self._single_contacts(q, {}, fingers), -2)["self"]))

    def assembly_collides(
        self, q, world_T_parts: Mapping[str, Pose], grasped: str | None = None, fingers=None
    ) -> bool:
        """Robot at q against parts at world poses; the grasped part may touch the fingers."""
        g = self._grasped_index(grasped)
        self.counts["assembly"] += 1
        kinds = self._classify(self._single_contacts(q, world_T_parts, fingers), g)
        return bool(np.any(kinds["assembly"]))

    def configuration_collisions(
        self,
        q,
        world_T_parts: Mapping[str, Pose] | None = None,
        grasped: str | None = None,
        fingers=None,
    ) -> dict[str, bool]:
        """Environment, self and assembly answers for q from one MuJoCo collision pass."""
        g = self._grasped_index(grasped)
        for kind in ("environment", "self", "assembly"):
            self.counts[kind] += 1
        kinds = self._classify(self._single_contacts(q, world_T_parts, fingers), g)
        return {k: bool(np.any(v)) for k, v in kinds.items()}

    def configurations_collisions(
        self, qs, world_T_parts: Mapping[str, Pose] | None = None, grasped: str | None = None
    ) -> np.ndarray:
        """configuration_collisions for N configurations (N, 8) with the parts placed once:
        (N, 3) booleans, columns environment, self, assembly (the fingers as they are)."""
        g = self._grasped_index(grasped)
        qs = np.asarray(qs, dtype=float).reshape(-1, CONFIG_DIM)
        if not np.all(np.isfinite(qs)):
            for q in qs:
                check_configuration(q)
        for kind in ("environment", "self", "assembly"):
            self.counts[kind] += len(qs)
        w = self._single
        self._place_parts(world_T_parts or {})
        m, d = w.model, w.data
        adr = self._single_adr
        found = [np.zeros((0, 2), np.int32)]
        counts = np.zeros(len(qs), int)
        for i, q in enumerate(qs):
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            if d.ncon:
                counts[i] = d.ncon
                found.append(d.contact.geom[: d.ncon].copy())
        pairs = np.concatenate(found)
        kinds = self._classify(pairs, g)
        owner = np.repeat(np.arange(len(qs)), counts)
        out = np.zeros((len(qs), 3), bool)
        for k, kind in enumerate(("environment", "self", "assembly")):
            out[owner[kinds[kind]], k] = True
        return out

    def explain(
        self, q, world_T_parts=None, grasped=None, fingers=None
    ) -> tuple[tuple[str, str, str], ...]:
        """The counted contacts at q as (kind, geom name, geom name), for messages and tests."""
        pairs = self._single_contacts(q, world_T_parts, fingers)
        kinds = self._classify(pairs, self._grasped_index(grasped))
        m = self._single.model
        out = []
        for kind, hit in kinds.items():
            for g1, g2 in pairs[hit]:
                out.append((kind, geom_name(m, g1), geom_name(m, g2)))
        return tuple(out)
