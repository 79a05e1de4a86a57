"""Mass properties and simple geometric queries on parts' primitive geoms (pure numpy).

Parts have uniform density: a part's centre of mass is the volume-weighted mean of its geoms'
centres (overlaps counted twice, which our parts avoid). Overlap tests use oriented bounding boxes
(cylinders and capsules by their bounding boxes), a conservative stand-in for exact contact.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Geom, Part, Task

GRAVITY = 9.81


def geom_volume(geom: Geom) -> float:
    s = geom.size
    if geom.type == "box":
        return float(8.0 * s[0] * s[1] * s[2])
    if geom.type == "cylinder":
        return float(np.pi * s[0] ** 2 * 2.0 * s[1])
    if geom.type == "capsule":
        return float(np.pi * s[0] ** 2 * 2.0 * s[1] + 4.0 / 3.0 * np.pi * s[0] ** 3)
    return float(4.0 / 3.0 * np.pi * s[0] ** 3)


def geom_half_extents(geom: Geom) -> np.ndarray:
    """Half-sizes of the geom's bounding box in its own frame."""
    s = geom.size
    if geom.type == "box":
        return np.array(s, dtype=float)
    if geom.type == "cylinder":
        return np.array([s[0], s[0], s[1]])
    if geom.type == "capsule":
        return np.array([s[0], s[0], s[1] + s[0]])
    return np.array([s[0], s[0], s[0]])


def part_com(part: Part) -> np.ndarray:
    """Centre of mass in the part frame (uniform density)."""
    volumes = np.array([geom_volume(g) for g in part.geoms])
    centres = np.array([g.part_T_geom.pos for g in part.geoms])
    return volumes @ centres / volumes.sum()


def assembly_mass_com(task: Task, assembly: str) -> tuple[float, np.ndarray]:
    """(mass in kg, centre of mass in the goal-assembly frame) of an assembly."""
    names = task.assembly_parts(assembly)
    masses = np.array([task.part(n).mass for n in names])
    coms = np.array([task.goal[n].apply(part_com(task.part(n))) for n in names])
    return float(masses.sum()), masses @ coms / masses.sum()


def geom_lowest_z(world_T_geom: Pose, geom: Geom) -> float:
    """Lowest world z of the geom's surface."""
    s = geom.size
    rot = world_T_geom.rotation
    z = world_T_geom.pos[2]
    if geom.type == "box":
        return float(z - np.abs(rot[2, :]) @ s)
    if geom.type == "sphere":
        return float(z - s[0])
    axis_z = abs(rot[2, 2])
    if geom.type == "capsule":
        return float(z - axis_z * s[1] - s[0])
    return float(z - axis_z * s[1] - s[0] * np.sqrt(max(0.0, 1.0 - axis_z**2)))


def part_lowest_z(part: Part, world_T_part: Pose) -> float:
    return min(geom_lowest_z(world_T_part @ g.part_T_geom, g) for g in part.geoms)


def support_points(part: Part, world_T_part: Pose, tol: float = 1e-6) -> np.ndarray:
    """World points of box corners and sphere/cylinder bottoms touching the lowest level."""
    lowest = part_lowest_z(part, world_T_part)
    points = []
    for g in part.geoms:
        world_T_geom = world_T_part @ g.part_T_geom
        if g.type == "box":
            signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
            corners = world_T_geom.pos + (signs * g.size) @ world_T_geom.rotation.T
            points.extend(c for c in corners if c[2] <= lowest + tol)
        elif geom_lowest_z(world_T_geom, g) <= lowest + tol:
            points.append(np.array([*world_T_geom.pos[:2], lowest]))
    return np.array(points)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def rests_stably(part: Part, world_T_part: Pose, tol: float = 1e-9) -> bool:
    """On the floor (lowest point at z = 0) with its centre of mass inside its support polygon."""
    if abs(part_lowest_z(part, world_T_part)) > 1e-6:
        return False
    hull = convex_hull_2d(support_points(part, world_T_part)[:, :2])
    if len(hull) < 3:
        return False
    com = world_T_part.apply(part_com(part))[:2]
    edges = np.roll(hull, -1, axis=0) - hull
    rel = com - hull
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] > tol))


def obb_overlap(centre_a, rot_a, half_a, centre_b, rot_b, half_b, margin: float = 0.0) -> bool:
    """Separating-axis test of two oriented boxes (each inflated by `margin`/2)."""
    rot_a = np.asarray(rot_a, dtype=float)
    rot_b = np.asarray(rot_b, dtype=float)
    half_a = np.asarray(half_a, dtype=float) + margin / 2
    half_b = np.asarray(half_b, dtype=float) + margin / 2
    d = np.asarray(centre_b, dtype=float) - np.asarray(centre_a, dtype=float)
    for axis in _sat_axes(rot_a, rot_b):
        ra = np.abs(rot_a.T @ axis) @ half_a
        rb = np.abs(rot_b.T @ axis) @ half_b
        if abs(d @ axis) > ra + rb:
            return False
    return True


def _sat_axes(rot_a: np.ndarray, rot_b: np.ndarray):
    """The separating-axis candidates in order, lazily (most pairs part on a face axis, so the
    nine edge cross products are rarely needed): both boxes' face normals, then the unit cross
    products of their edges that are not parallel."""
    for i in range(3):
        yield rot_a[:, i]
    for i in range(3):
        yield rot_b[:, i]
    for i in range(3):
        for j in range(3):
            c = np.cross(rot_a[:, i], rot_b[:, j])
            if np.linalg.norm(c) > 1e-9:
                yield c / np.linalg.norm(c)


def geoms_overlap(
    frame_T_a: Pose, geom_a: Geom, frame_T_b: Pose, geom_b: Geom, margin: float = 0.0
) -> bool:
    return obb_overlap(
        frame_T_a.pos,
        frame_T_a.rotation,
        geom_half_extents(geom_a),
        frame_T_b.pos,
        frame_T_b.rotation,
        geom_half_extents(geom_b),
        margin,
    )


def box_hits_geoms(
    frame_T_box: Pose, half: np.ndarray, placed: Iterable[tuple[Pose, Geom]], margin: float = 0.0
) -> bool:
    """Whether a box overlaps any of the (frame_T_geom, geom) pairs."""
    return any(
        obb_overlap(
            frame_T_box.pos,
            frame_T_box.rotation,
            half,
            pose.pos,
            pose.rotation,
            geom_half_extents(geom),
            margin,
        )
        for pose, geom in placed
    )
