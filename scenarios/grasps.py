"""Grasps of parts: explicit ones from the task, or generated on thin edges and pegs; stability.

A grasp is the TCP pose in the part frame: z the approach (palm to fingertips), y the closing
direction, the TCP midway along the finger pads. The YouBot's fingers open 0 to 23 mm, so only
features at most 20 mm thick are grasped:

- box plates (smallest full size <= 20 mm): along every edge of the broad face, every `spacing`
  metres (keeping `EDGE_MARGIN` from the corners), approach in the plate's plane perpendicular
  to the edge, closing across the thickness, the TCP `EDGE_INSET` inside the edge; both
  180-degree-about-approach variants;
- cylinders and capsules (pegs) of diameter <= 20 mm: end-on (approach along the axis into the
  peg, TCP `EDGE_INSET` inside the end, closing across the axis, `END_ROLLS` rolls) and from the
  side (approach perpendicular to the axis from `PEG_SIDE_DIRECTIONS` = 8 directions 45 degrees
  apart, stations along the axis every `spacing`, both variants). The diagonal directions let a
  robot reach a walled-in peg between the robots on its two sides: the inner-corner plate of a
  grid cell whose two neighbour cells are built (grid-3x3 and grid-4x4, cell 2_2) has no
  collision-free assignment with the four axis directions alone.

A candidate is kept only if the gripper's palm clears every geom of the part and the finger
region clears every geom but the grasped one (oriented bounding boxes), so the fingers never pass
through the part's own pegs or plates.

Stability (docs/design.md), the grip's part: the held assembly's weight torque about the TCP
must stay within `GRIPPER_TORQUE_LIMIT` = 1.0 N m. Source: the youBot description's limits give
joint 5 (the wrist roll) an effort of 1 N m, the weakest joint of the arm; in simulation the grip
is a weld, so this bounds what the weld may pass on. The arm's part (the static torques of all
five joints within their efforts) is checked per configuration by the domains (cell.statics).
A weight torque about the TCP can load joint 5 fully (a horizontal approach with the load
beside the fingers), so 1.0 N m is the conservative bound. For comparison, friction alone (two
fingers at the description's 1 N each, mu ~1, 10 mm lever) holds ~0.02 N m: a real YouBot's
grip would be weaker still (the weld stands in for it). The limit is a parameter of
`grasp_is_stable` and of the planners' domains (`planners.domains.DomainParams.torque_limit`,
`--torque-limit` on the command line), so that experiments with heavier structures than one
wrist can hold (grid-4x4's sheet of 1.7 kg) can be run with the check relaxed, and labelled so.
"""

from __future__ import annotations

import functools

import numpy as np

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.geometry import GRAVITY, assembly_mass_com, box_hits_geoms
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Geom, Grasp, Part, Task, TaskError

MAX_GRASP_THICKNESS = 0.020
EDGE_INSET = 0.015
EDGE_MARGIN = 0.010
DEFAULT_GRASP_SPACING = 0.03
END_ROLLS = 4
PEG_SIDE_DIRECTIONS = 8
GRIPPER_TORQUE_LIMIT = 1.0

# The gripper in the TCP frame, from models/youbot/youbot.xml (arm_link_5 origin at z = -0.0564):
# finger pads 45 mm long centred on the TCP, each 19 mm thick, open to +-30.5 mm (finger
# region, may touch only the grasped geom); palm and wrist flange behind them, from 23.9 mm
# behind the TCP back to the arm_link_5 flange (may touch nothing).
FINGER_REACH = 0.0225
FINGER_CENTRE = np.array([0.004, 0.0, 0.0])
FINGER_HALF = np.array([0.007, 0.0305, 0.0225])
PALM_BOXES = ((np.array([0.003, 0.0, -0.0628]), np.array([0.0265, 0.0482, 0.0389])),)


def _frame(approach, closing) -> np.ndarray:
    """Rotation with columns x = y cross z, y = closing, z = approach."""
    z = np.asarray(approach, dtype=float)
    y = np.asarray(closing, dtype=float)
    z = z / np.linalg.norm(z)
    y = y - (y @ z) * z
    y = y / np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def _stations(length: float, spacing: float) -> np.ndarray:
    """Offsets from the middle of a segment, `spacing` apart, EDGE_MARGIN from its ends."""
    usable = length - 2 * EDGE_MARGIN
    if usable < 0:
        return np.zeros(0)
    n = int(np.floor(usable / spacing + 1e-9)) + 1
    return (np.arange(n) - (n - 1) / 2) * spacing


def _box_edge_grasps(half: np.ndarray, spacing: float) -> list[np.ndarray]:
    thin = int(np.argmin(half))
    if 2 * half[thin] > MAX_GRASP_THICKNESS + 1e-12:
        return []
    e = np.eye(3)
    out = []
    for along in range(3):
        if along == thin:
            continue
        normal = 3 - thin - along
        for side in (1.0, -1.0):
            for s in _stations(2 * half[along], spacing):
                pos = s * e[along] + side * (half[normal] - EDGE_INSET) * e[normal]
                for flip in (1.0, -1.0):
                    rot = _frame(-side * e[normal], flip * e[thin])
                    out.append(_homogeneous(rot, pos))
    return out


def _peg_grasps(radius: float, half_length: float, spacing: float) -> list[np.ndarray]:
    if 2 * radius > MAX_GRASP_THICKNESS + 1e-12:
        return []
    e = np.eye(3)
    out = []
    for end in (1.0, -1.0):
        pos = end * (half_length - EDGE_INSET) * e[2]
        for k in range(2 * END_ROLLS):
            angle = np.pi * k / END_ROLLS
            closing = np.cos(angle) * e[0] + np.sin(angle) * e[1]
            out.append(_homogeneous(_frame(-end * e[2], closing), pos))
    for s in _stations(2 * half_length, spacing):
        for k in range(PEG_SIDE_DIRECTIONS):
            angle = 2 * np.pi * k / PEG_SIDE_DIRECTIONS
            approach = np.array([np.cos(angle), np.sin(angle), 0.0])
            for flip in (1.0, -1.0):
                closing = flip * np.cross(e[2], approach)
                out.append(_homogeneous(_frame(approach, closing), s * e[2]))
    return out


def _homogeneous(rot: np.ndarray, pos) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = pos
    return m


def _gripper_hits(tcp: Pose, grasped: list, others: list) -> bool:
    """Whether palm or rail hit any geom, or the finger region one of `others`."""
    everything = grasped + others
    return any(
        box_hits_geoms(tcp @ Pose(centre), half, everything) for centre, half in PALM_BOXES
    ) or box_hits_geoms(tcp @ Pose(FINGER_CENTRE), FINGER_HALF, others)


def _gripper_clear(geoms: tuple[Geom, ...], grasped: int, part_T_tcp: Pose) -> bool:
    placed = [(g.part_T_geom, g) for g in geoms]
    return not _gripper_hits(
        part_T_tcp, placed[grasped : grasped + 1], placed[:grasped] + placed[grasped + 1 :]
    )


def generate_grasps(part: Part, spacing: float = DEFAULT_GRASP_SPACING) -> tuple[Grasp, ...]:
    """Grasps on the part's thin box edges and thin pegs, `spacing` metres apart."""
    if not np.isfinite(spacing) or spacing <= 0:
        raise InputError(f"grasp spacing must be a positive length, got {spacing!r}")
    return _generate(part.geoms, spacing)


def _generate(geoms: tuple[Geom, ...], spacing: float) -> tuple[Grasp, ...]:
    grasps = []
    for k, geom in enumerate(geoms):
        candidates: list[np.ndarray] = []
        if geom.type == "box":
            candidates = _box_edge_grasps(geom.size, spacing)
        elif geom.type in ("cylinder", "capsule"):
            half_length = geom.size[1] + (geom.size[0] if geom.type == "capsule" else 0.0)
            candidates = _peg_grasps(geom.size[0], half_length, spacing)
        for geom_T_tcp in candidates:
            part_T_tcp = geom.part_T_geom @ Pose.from_matrix(geom_T_tcp)
            if _gripper_clear(geoms, k, part_T_tcp):
                grasps.append(Grasp(part_T_tcp))
    return tuple(grasps)


@functools.lru_cache(maxsize=256)
def _generated(spacing: float, shape: tuple[tuple[str, tuple[float, ...], Pose], ...]):
    """Generated grasps by the geoms' (type, size, pose): parts of one shape (a task's legs,
    stairs' plates, the same part in a task for another team) generate once per process."""
    return _generate(tuple(Geom(kind, size, pose) for kind, size, pose in shape), spacing)


def part_grasps(part: Part) -> tuple[Grasp, ...]:
    """The part's explicit grasps, or generated ones at its spacing (default 0.03 m), cached."""
    if part.grasps:
        return part.grasps
    shape = tuple((g.type, tuple(g.size.tolist()), g.part_T_geom) for g in part.geoms)
    return _generated(part.grasp_spacing or DEFAULT_GRASP_SPACING, shape)


def task_grasps(task: Task, part_name: str) -> tuple[Grasp, ...]:
    """The grasps of a part of the task (`part_grasps`); TaskError naming the part if none."""
    grasps = part_grasps(task.part(part_name))
    if not grasps:
        k = next(k for k, p in enumerate(task.parts) if p.name == part_name)
        raise TaskError(f"parts[{k}]", f"part {part_name!r} has no grasps and no thin edge or peg")
    return grasps


def grasp_torque(
    task: Task,
    assembly: str,
    part: str,
    grasp: Grasp,
    world_T_goal: Pose | None = None,
    mass_com: tuple[float, np.ndarray] | None = None,
) -> float:
    """Weight torque (N m) of the assembly about the TCP of a grasp on one of its parts.

    With `world_T_goal` (the assembly's pose) only the horizontal lever counts; without it the
    full distance, the worst case over orientations. `mass_com` is the assembly's
    `assembly_mass_com` when the caller has it already (many grasps of one assembly).
    """
    if part not in task.assembly_parts(assembly):
        raise InputError(f"part {part!r} is not in assembly {assembly!r}")
    mass, goal_com = mass_com if mass_com is not None else assembly_mass_com(task, assembly)
    goal_tcp = (task.goal[part] @ grasp.part_T_tcp).pos
    lever = goal_com - goal_tcp
    if world_T_goal is not None:
        lever = (world_T_goal.rotation @ lever)[:2]
    return float(mass * GRAVITY * np.linalg.norm(lever))


def grasp_is_stable(
    task: Task,
    assembly: str,
    part: str,
    grasp: Grasp,
    world_T_goal: Pose | None = None,
    torque_limit: float = GRIPPER_TORQUE_LIMIT,
) -> bool:
    """Whether one robot can hold the assembly by this grasp: weight torque within the limit."""
    return grasp_torque(task, assembly, part, grasp, world_T_goal) <= torque_limit


def grasp_blocked(task: Task, operation, part: str, grasp: Grasp) -> bool:
    """Whether the gripper (palm and finger region, as boxes) at this grasp would overlap
    another part of the operation's output assembly: a cheap pre-filter, not the contact query."""
    goal_T_tcp = task.goal[part] @ grasp.part_T_tcp
    placed = [
        (task.goal[other] @ g.part_T_geom, g)
        for other in task.assembly_parts(operation.output)
        if other != part
        for g in task.part(other).geoms
    ]
    return _gripper_hits(goal_T_tcp, [], placed)
