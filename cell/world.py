"""The composed MuJoCo world: scene, K YouBots, free-body parts and magnet welds.

Every robot is `models/youbot/youbot.xml` loaded once per instance, renamed `robot{i}` and attached
at a site at the world origin, so the qpos of (base_x, base_y, base_yaw) is the world pose of its
base_link. Parts are free bodies; their collision geoms carry `PART_TOUCHING_ALL` (contype PART,
conaffinity ROBOT|PART|STATIC, cell/collision_bits.py), so they touch robots, the floor and each
other. Magnets are weld equality constraints that start
inactive: one per (robot, part), body1 = the robot's arm_link_5, its relative pose written at
activation time; one per pair of parts joined in the goal, relative pose = the goal's.

`World` holds the compiled model, the execution `data` and read-only index maps; the functions
below set and read configurations and poses with checked input.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from assembly_cell.cell import model_cache
from assembly_cell.cell.collision_bits import PART_TOUCHING_ALL
from assembly_cell.cell.gl_backend import import_mjcf
from assembly_cell.models import YOUBOT_SCENE_XML, YOUBOT_XML
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Part

JOINT_NAMES = (
    "base_x",
    "base_y",
    "base_yaw",
    "joint1",
    "joint2",
    "joint3",
    "joint4",
    "joint5",
    "finger_left",
    "finger_right",
)
FEEDFORWARD_ACTUATORS = ("joint1_ff", "joint2_ff", "joint3_ff", "joint4_ff", "joint5_ff")
CONFIG_DIM = 8
BASE_BODY = "base_link"
GRIPPER_BODY = "arm_link_5"
FINGER_BODIES = ("finger_left", "finger_right")
TCP_SITE = "tcp"
FINGER_OPEN = 0.0115
MAGNET_SOLREF = (0.004, 1.0)
MAGNET_SOLIMP = (0.99, 0.999, 0.001)
JOINT_SOLIMP = (0.9999, 0.9999, 0.001)
"""Impedance of the part-part welds (fastened joints): MuJoCo lets a soft constraint give by
(1 - d) of its load; at the magnets' 0.99 to 0.999 each joint of a staircase held at one plate
turned 0.1 degrees under its own weight (stairs-9's landing 8.4 mm off, 0.8 degrees, at 15
plates), at 0.9999 0.006 degrees (0.7 mm)."""
DEFAULT_CELL_SIZE = (6.0, 6.0)
PARKING_INSET = 0.45
PARKING_SPACING = 1.0
JOINT_TOLERANCE = 0.002
OFFSCREEN_SIZE = (1920, 1080)

mjcf = import_mjcf()


def _readonly(values, dtype=int) -> np.ndarray:
    arr = np.array(values, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RobotIndex:
    """Where one robot lives in the compiled model (ids and addresses, read-only arrays)."""

    prefix: str
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    feedforward_ids: np.ndarray
    body_ids: np.ndarray
    geom_ids: np.ndarray
    base_geom_ids: np.ndarray
    finger_geom_ids: np.ndarray
    base_body: int
    arm_link_5: int
    tcp_site: int


@dataclass(frozen=True, eq=False)
class PartIndex:
    """Where one part lives: body id, free-joint qpos/dof start addresses, collision geoms."""

    name: str
    body_id: int
    qpos_adr: int
    dof_adr: int
    geom_ids: np.ndarray


def home_configuration(robot_xml: Path = YOUBOT_XML) -> np.ndarray:
    """The robot's `home` keyframe as an 8-vector (x, y, yaw, q1..q5), read from the MJCF."""
    for key in ET.parse(robot_xml).getroot().iter("key"):
        if key.get("name") == "home" and key.get("qpos"):
            qpos = np.array(key.get("qpos").split(), dtype=float)
            return _readonly(qpos[:CONFIG_DIM], float)
    raise InputError(f"{robot_xml} has no keyframe 'home' with qpos")


def parking_configurations(
    robots: int, cell_size=DEFAULT_CELL_SIZE, home: np.ndarray | None = None
) -> np.ndarray:
    """(robots, 8) configurations spread evenly along the cell's edge, arms at home.

    The bases sit `PARKING_INSET` inside the edge, long axis along it, walking the perimeter
    anticlockwise from the middle of the -y edge.
    """
    robots = _count(robots)
    sx, sy = (float(v) for v in np.asarray(cell_size, dtype=float).reshape(2))
    hx, hy = sx / 2 - PARKING_INSET, sy / 2 - PARKING_INSET
    perimeter = 4 * (hx + hy)
    if hx <= 0 or hy <= 0 or perimeter / robots < PARKING_SPACING:
        need = robots * PARKING_SPACING / 4 + 2 * PARKING_INSET
        raise InputError(
            f"cell {sx} x {sy} m is too small to park {robots} robots; "
            f"use a square cell of at least {need:.2f} m"
        )
    home = home_configuration() if home is None else np.asarray(home, dtype=float)
    # perimeter legs: (start point, direction, length, yaw)
    legs = (
        ((0.0, -hy), (1.0, 0.0), hx, 0.0),
        ((hx, -hy), (0.0, 1.0), 2 * hy, math.pi / 2),
        ((hx, hy), (-1.0, 0.0), 2 * hx, math.pi),
        ((-hx, hy), (0.0, -1.0), 2 * hy, -math.pi / 2),
        ((-hx, -hy), (1.0, 0.0), hx, 0.0),
    )
    out = np.tile(home, (robots, 1))
    for k in range(robots):
        s = (k + 0.5) * perimeter / robots
        for (x0, y0), (dx, dy), length, yaw in legs:
            if s <= length:
                out[k, :3] = (x0 + dx * s, y0 + dy * s, yaw)
                break
            s -= length
    out.setflags(write=False)
    return out


def _count(robots) -> int:
    if isinstance(robots, bool) or not isinstance(robots, int | np.integer) or robots < 1:
        raise InputError(f"the number of robots must be a positive integer, got {robots!r}")
    return int(robots)


def _scene_root(scene_xml: Path) -> mjcf.RootElement:
    """The scene without its robot: scene.xml with its <include> and keyframes dropped."""
    if not Path(scene_xml).is_file():
        root = mjcf.RootElement(model="assembly_cell")
        root.worldbody.add("light", name="sun", pos=[0, 0, 5], dir=[0, 0, -1], directional=True)
        root.worldbody.add("geom", name="floor", type="plane", size=[0, 0, 0.05])
        return root
    tree = ET.parse(scene_xml).getroot()
    for parent in list(tree.iter()):
        for child in list(parent):
            if child.tag in ("include", "keyframe"):
                parent.remove(child)
    return mjcf.from_xml_string(
        ET.tostring(tree, encoding="unicode"), model_dir=str(scene_xml.parent)
    )


def _geom_volume(geom) -> float:
    s = geom.size
    if geom.type == "box":
        return 8 * s[0] * s[1] * s[2]
    if geom.type == "sphere":
        return 4 / 3 * math.pi * s[0] ** 3
    if geom.type == "cylinder":
        return 2 * math.pi * s[0] ** 2 * s[1]
    return 2 * math.pi * s[0] ** 2 * s[1] + 4 / 3 * math.pi * s[0] ** 3


def _add_part(root: mjcf.RootElement, part: Part):
    body = root.worldbody.add(
        "body",
        name=part.name,
        pos=part.world_T_initial.pos.tolist(),
        quat=part.world_T_initial.quat.tolist(),
    )
    body.add("freejoint", name=part.name)
    volumes = np.array([_geom_volume(g) for g in part.geoms])
    rgba = list(part.color) if part.color is not None else [0.7, 0.5, 0.3, 1.0]
    for k, (geom, vol) in enumerate(zip(part.geoms, volumes, strict=True)):
        body.add(
            "geom",
            name=f"{part.name}_geom{k}",
            type=geom.type,
            size=geom.size.tolist(),
            pos=geom.part_T_geom.pos.tolist(),
            quat=geom.part_T_geom.quat.tolist(),
            mass=float(part.mass * vol / volumes.sum()),
            rgba=rgba,
            contype=int(PART_TOUCHING_ALL.contype),
            conaffinity=int(PART_TOUCHING_ALL.conaffinity),
        )
    return body


def joined_pairs(
    parts: Sequence[Part], goal: Mapping[str, Pose], tolerance: float = JOINT_TOLERANCE
) -> tuple[tuple[str, str], ...]:
    """Pairs of parts whose geoms touch (within `tolerance` m) in the goal assembly."""
    missing = [p.name for p in parts if p.name not in goal]
    if missing:
        raise InputError(f"goal has no pose for parts {missing}; it has {sorted(goal)}")
    root = mjcf.RootElement()
    for part in parts:
        body = _add_part(root, part)
        body.freejoint.remove()
        body.pos, body.quat = goal[part.name].pos.tolist(), goal[part.name].quat.tolist()
    model = mujoco.MjModel.from_xml_string(root.to_xml_string())
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    geoms = {
        p.name: [model.geom(f"{p.name}_geom{k}").id for k in range(len(p.geoms))] for p in parts
    }
    pairs = []
    for a in range(len(parts)):
        for b in range(a + 1, len(parts)):
            ga, gb = geoms[parts[a].name], geoms[parts[b].name]
            dist = min(
                mujoco.mj_geomDistance(model, data, i, j, tolerance, None) for i in ga for j in gb
            )
            if dist < tolerance:
                pairs.append((parts[a].name, parts[b].name))
    return tuple(pairs)


def _joined(parts, goal) -> tuple[tuple[str, str], ...]:
    return joined_pairs(parts, goal) if goal is not None and len(parts) > 1 else ()


def _build_mjcf(parts, robots, goal, floor, robot_xml: Path, scene_xml: Path):
    """The MJCF tree of a World: the scene, the robots attached at their mounts, the parts on
    free joints, every magnet and joint weld (inactive)."""
    pairs = _joined(parts, goal)
    root = _scene_root(scene_xml) if floor else mjcf.RootElement(model="query")
    offscreen = getattr(root.visual, "global")
    offscreen.offwidth, offscreen.offheight = OFFSCREEN_SIZE
    robot_models = []
    for i in range(robots):
        robot = mjcf.from_path(str(robot_xml))
        robot.model = f"robot{i}"
        for key in robot.find_all("key"):
            key.remove()
        root.worldbody.add("site", name=f"robot{i}_mount", pos=[0, 0, 0]).attach(robot)
        robot_models.append(robot)
    part_bodies = {p.name: _add_part(root, p) for p in parts}
    for i, robot in enumerate(robot_models):
        gripper = robot.find("body", GRIPPER_BODY)
        for p in parts:
            root.equality.add(
                "weld",
                name=f"magnet_robot{i}_{p.name}",
                body1=gripper,
                body2=part_bodies[p.name],
                active="false",
                solref=list(MAGNET_SOLREF),
                solimp=list(MAGNET_SOLIMP),
            )
    for a, b in pairs:
        a_T_b = goal[a].inverse() @ goal[b]
        root.equality.add(
            "weld",
            name=f"joint_{a}_{b}",
            body1=part_bodies[a],
            body2=part_bodies[b],
            active="false",
            solref=list(MAGNET_SOLREF),
            solimp=list(JOINT_SOLIMP),
            relpose=[*a_T_b.pos.tolist(), *a_T_b.quat.tolist()],
        )
    return root


@dataclass(frozen=True, eq=False)
class World:
    """A compiled cell: `root` (mjcf), `model`, execution `data`, index maps (read-only).

    `World(parts, robots=K, goal=...)` with a sequence of Parts, or `World(task)` with a Task
    (robots, goal and cell size taken from it unless given). `floor=False` leaves out the scene
    (used by collision query worlds).
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    robots: tuple[RobotIndex, ...]
    parts: tuple[PartIndex, ...]
    part_specs: tuple[Part, ...]
    cell_size: tuple[float, float]
    home: np.ndarray
    magnet_ids: np.ndarray
    joint_pairs: np.ndarray
    joint_weld_ids: np.ndarray
    floor_geom_ids: np.ndarray
    robot_xml: Path

    def __init__(
        self,
        parts=(),
        robots: int | None = None,
        goal: Mapping[str, Pose] | None = None,
        *,
        cell_size=None,
        floor: bool = True,
        robot_xml: Path = YOUBOT_XML,
        scene_xml: Path = YOUBOT_SCENE_XML,
    ):
        if hasattr(parts, "parts") and hasattr(parts, "goal"):
            task = parts
            parts = tuple(task.parts)
            robots = task.robots if robots is None else robots
            goal = task.goal if goal is None else goal
            cell_size = getattr(task, "cell_size", None) if cell_size is None else cell_size
        parts = tuple(parts)
        robots = _count(1 if robots is None else robots)
        cell = tuple(float(v) for v in (cell_size or DEFAULT_CELL_SIZE))
        names = [p.name for p in parts]
        bad = [n for n in names if not n or "/" in n or n.startswith("robot") or n == "floor"]
        if len(set(names)) != len(names) or bad:
            raise InputError(f"part names must be unique, non-empty, without '/'; got {names}")
        robot_xml = Path(robot_xml)
        if not robot_xml.is_file():
            raise InputError(f"robot model {robot_xml} does not exist")
        inputs = (parts, robots, goal, floor, robot_xml, Path(scene_xml))
        key = model_cache.model_key(parts, robots, goal, cell, floor, robot_xml, Path(scene_xml))
        root, entry = None, model_cache.lookup(key)
        if entry is None:
            root = _build_mjcf(*inputs)
            entry = (root.to_xml_string(), root.get_assets(), _joined(parts, goal))
            model_cache.keep(key, entry)
        xml, assets, pairs = entry
        model = mujoco.MjModel.from_xml_string(xml, assets=assets)
        data = mujoco.MjData(model)

        robot_index = tuple(_index_robot(model, f"robot{i}/") for i in range(robots))
        robot_index = tuple(_index_robot(model, f"robot{i}/") for i in range(robots))
        part_index = tuple(_index_part(model, p) for p in parts)
        magnets = [
            [model.equality(f"magnet_robot{i}_{p}").id for p in names] for i in range(robots)
        ]
        floor_ids = [g for g in range(model.ngeom) if model.geom_bodyid[g] == 0]
        index = {n: k for k, n in enumerate(names)}
        for name, value in (
            ("_root", root),
            ("_inputs", inputs),
            ("model", model),
            ("data", data),
            ("robots", robot_index),
            ("parts", part_index),
            ("part_specs", parts),
            ("cell_size", (cell[0], cell[1])),
            ("home", home_configuration(robot_xml)),
            ("magnet_ids", _readonly(np.reshape(magnets, (robots, len(parts))))),
            (
                "joint_pairs",
                _readonly(np.reshape([[index[a], index[b]] for a, b in pairs], (-1, 2))),
            ),
            ("joint_weld_ids", _readonly([model.equality(f"joint_{a}_{b}").id for a, b in pairs])),
            ("floor_geom_ids", _readonly(floor_ids)),
            ("robot_xml", robot_xml),
        ):
            object.__setattr__(self, name, value)
        reset(self)

    @property
    def root(self) -> mjcf.RootElement:
        """The MJCF tree the model compiles (assembled again on first use when the World
        reused a kept XML, cell.model_cache)."""
        if self._root is None:
            object.__setattr__(self, "_root", _build_mjcf(*self._inputs))
        return self._root

    @property
    def part_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parts)

    def robot(self, i) -> RobotIndex:
        """The index of robot `i`; InputError naming the valid range otherwise."""
        if (
            isinstance(i, bool)
            or not isinstance(i, int | np.integer)
            or not 0 <= i < len(self.robots)
        ):
            raise InputError(f"robot {i!r} unknown; robots are 0..{len(self.robots) - 1}")
        return self.robots[int(i)]

    def part(self, name: str) -> PartIndex:
        """The index of part `name`; InputError listing the parts otherwise."""
        for p in self.parts:
            if p.name == name:
                return p
        raise InputError(
            f"part {name!r} unknown; parts are: {', '.join(self.part_names) or 'none'}"
        )


def reset(world: World) -> None:
    """Back to the start: robots parked at the cell's edge (fingers open), parts at their
    initial poses, every weld off."""
    mujoco.mj_resetData(world.model, world.data)
    parking = parking_configurations(len(world.robots), world.cell_size, world.home)
    for i in range(len(world.robots)):
        set_robot_configuration(world, i, parking[i], FINGER_OPEN)


def _index_robot(model: mujoco.MjModel, prefix: str) -> RobotIndex:
    def named(kind: str, name: str) -> int:
        try:
            return getattr(model, kind)(prefix + name).id
        except KeyError:
            raise InputError(
                f"robot model lacks {kind} {name!r} required by the naming contract"
            ) from None

    joints = [named("joint", n) for n in JOINT_NAMES]
    base = named("body", BASE_BODY)
    bodies = [b for b in range(model.nbody) if _has_ancestor(model, b, base)]
    geoms = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] in bodies and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]
    fingers = {named("body", n) for n in FINGER_BODIES}
    finger_bodies = [b for b in bodies if any(_has_ancestor(model, b, f) for f in fingers)]
    return RobotIndex(
        prefix=prefix,
        qpos_adr=_readonly(model.jnt_qposadr[joints]),
        dof_adr=_readonly(model.jnt_dofadr[joints]),
        actuator_ids=_readonly([named("actuator", n) for n in JOINT_NAMES]),
        feedforward_ids=_readonly([named("actuator", n) for n in FEEDFORWARD_ACTUATORS]),
        body_ids=_readonly(bodies),
        geom_ids=_readonly(geoms),
        base_geom_ids=_readonly([g for g in geoms if model.geom_bodyid[g] == base]),
        finger_geom_ids=_readonly([g for g in geoms if model.geom_bodyid[g] in finger_bodies]),
        base_body=base,
        arm_link_5=named("body", GRIPPER_BODY),
        tcp_site=named("site", TCP_SITE),
    )


def _has_ancestor(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = model.body_parentid[body]
    return ancestor == 0


def _index_part(model: mujoco.MjModel, part: Part) -> PartIndex:
    body = model.body(part.name).id
    joint = model.body_jntadr[body]
    return PartIndex(
        name=part.name,
        body_id=body,
        qpos_adr=int(model.jnt_qposadr[joint]),
        dof_adr=int(model.jnt_dofadr[joint]),
        geom_ids=_readonly([model.geom(f"{part.name}_geom{k}").id for k in range(len(part.geoms))]),
    )


def check_configuration(q, size: int = CONFIG_DIM) -> np.ndarray:
    """q as a float array of `size` finite numbers, or InputError."""
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"a configuration must be {size} numbers, got {q!r}") from None
    if arr.shape != (size,):
        raise InputError(f"a configuration must be {size} numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"a configuration must be finite, got {arr.tolist()}")
    return arr


def _fingers(fingers) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(fingers, dtype=float), (2,))
    except (TypeError, ValueError):
        arr = None
    if arr is None or not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > FINGER_OPEN):
        raise InputError(f"finger openings must be in [0, {FINGER_OPEN}] m, got {fingers!r}")
    return arr


def set_robot_configuration(world: World, i: int, q, fingers=None) -> None:
    """Teleport robot i to q (8) and make it the position target; fingers: opening per finger."""
    robot = world.robot(i)
    q = check_configuration(q)
    d = world.data
    d.qpos[robot.qpos_adr[:CONFIG_DIM]] = q
    if fingers is not None:
        d.qpos[robot.qpos_adr[CONFIG_DIM:]] = _fingers(fingers)
    d.qvel[robot.dof_adr] = 0.0
    d.ctrl[robot.actuator_ids] = d.qpos[robot.qpos_adr]
    mujoco.mj_kinematics(world.model, d)


def robot_configuration(world: World, i: int) -> np.ndarray:
    """Robot i's current 8-vector (x, y, yaw, q1..q5), a copy."""
    return world.data.qpos[world.robot(i).qpos_adr[:CONFIG_DIM]].copy()


def finger_openings(world: World, i: int) -> np.ndarray:
    """Robot i's two finger slide positions (0 closed, FINGER_OPEN open)."""
    return world.data.qpos[world.robot(i).qpos_adr[CONFIG_DIM:]].copy()


def set_part_pose(world: World, name: str, world_T_part: Pose) -> None:
    """Teleport a part (at rest) to a world pose."""
    part = world.part(name)
    if not isinstance(world_T_part, Pose):
        raise InputError(f"a part pose must be a Pose, got {type(world_T_part).__name__}")
    d = world.data
    d.qpos[part.qpos_adr : part.qpos_adr + 3] = world_T_part.pos
    d.qpos[part.qpos_adr + 3 : part.qpos_adr + 7] = world_T_part.quat
    d.qvel[part.dof_adr : part.dof_adr + 6] = 0.0
    mujoco.mj_kinematics(world.model, d)


def part_pose(world: World, name: str) -> Pose:
    """A part's current world pose (from its free joint)."""
    part = world.part(name)
    qpos = world.data.qpos[part.qpos_adr : part.qpos_adr + 7]
    return Pose(qpos[:3], qpos[3:])


def world_T_tcp_mj(world: World, i: int) -> Pose:
    """Robot i's TCP site pose computed by MuJoCo from the current qpos."""
    robot = world.robot(i)
    mujoco.mj_kinematics(world.model, world.data)
    mat = world.data.site_xmat[robot.tcp_site].reshape(3, 3)
    return Pose.from_matrix(np.block([[mat, world.data.site_xpos[robot.tcp_site][:, None]]]))


def _body_pose(world: World, body: int) -> Pose:
    return Pose(world.data.xpos[body], world.data.xquat[body])


def activate_magnet(world: World, i: int, name: str) -> int:
    """Weld part `name` to robot i's gripper in their current relative pose; returns the eq id."""
    robot, part = world.robot(i), world.part(name)
    mujoco.mj_kinematics(world.model, world.data)
    gripper_T_part = _body_pose(world, robot.arm_link_5).inverse() @ _body_pose(world, part.body_id)
    eq = int(world.magnet_ids[int(i), world.parts.index(part)])
    world.model.eq_data[eq, :3] = 0.0
    world.model.eq_data[eq, 3:6] = gripper_T_part.pos
    world.model.eq_data[eq, 6:10] = gripper_T_part.quat
    world.data.eq_active[eq] = 1
    return eq


def deactivate_magnet(world: World, i: int, name: str) -> None:
    """Release part `name` from robot i's gripper."""
    world.robot(i)
    part = world.part(name)
    world.data.eq_active[world.magnet_ids[int(i), world.parts.index(part)]] = 0


def joint_weld_id(world: World, a: str, b: str) -> int:
    """The part-part weld id of the goal joint between parts a and b; InputError if none."""
    ia, ib = world.parts.index(world.part(a)), world.parts.index(world.part(b))
    for k, (pa, pb) in enumerate(world.joint_pairs):
        if {int(pa), int(pb)} == {ia, ib}:
            return int(world.joint_weld_ids[k])
    joined = [f"{world.parts[x].name}-{world.parts[y].name}" for x, y in world.joint_pairs]
    raise InputError(f"parts {a!r} and {b!r} are not joined in the goal; joints: {joined}")


def set_joint_active(world: World, a: str, b: str, active: bool) -> None:
    """Switch the goal weld between parts a and b on or off."""
    world.data.eq_active[joint_weld_id(world, a, b)] = 1 if active else 0


def active_magnets(world: World) -> list[tuple[int, str]]:
    """(robot, part) pairs whose gripper weld is on."""
    on = world.data.eq_active[world.magnet_ids].astype(bool) if world.magnet_ids.size else []
    return [(int(i), world.parts[int(p)].name) for i, p in zip(*np.nonzero(on), strict=True)]
