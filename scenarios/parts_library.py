"""Part types read from models/parts/<kind>.xml, the single source of the parts' geometry.

Each file is an MJCF fragment `<mujoco><worldbody><body name=kind>` of primitive geoms with
`type`, `size`, optional `pos`/`quat`, one `density` shared by all geoms (uniform density) and an
optional `rgba`. The mass is density x volume, as MuJoCo computes it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from assembly_cell.models import PARTS_DIR
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.geometry import geom_volume, part_lowest_z
from assembly_cell.scenarios.poses import Pose, axis_angle_quat
from assembly_cell.scenarios.task import Geom, Part

PART_KINDS = (
    "chair_side",
    "chair_seat",
    "chair_back",
    "fastener",
    "wide_fastener",
    "square_plate",
    "grid_plate",
)


@dataclass(frozen=True)
class PartKind:
    """A part type: its geoms in the part frame, mass (kg), colour, rest height on its face."""

    kind: str
    geoms: tuple[Geom, ...]
    mass: float
    color: tuple[float, float, float, float] | None
    rest_height: float

    def make(
        self, name: str, x: float, y: float, yaw: float = 0.0, grasp_spacing: float | None = None
    ) -> Part:
        """A part of this kind lying on its -z face at (x, y), rotated by `yaw` (radians)."""
        world_T_initial = Pose((x, y, self.rest_height), axis_angle_quat((0, 0, 1), yaw))
        return Part(
            name=name,
            mass=self.mass,
            geoms=self.geoms,
            world_T_initial=world_T_initial,
            grasp_spacing=grasp_spacing,
            color=self.color,
        )


def _floats(text: str | None, n: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a list of numbers") from None
    if len(values) != n:
        raise InputError(f"{what}: expected {n} numbers, got {text!r}")
    return values


def load_part_kind(kind: str, parts_dir: Path = PARTS_DIR) -> PartKind:
    """Read models/parts/<kind>.xml."""
    path = Path(parts_dir) / f"{kind}.xml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in Path(parts_dir).glob("*.xml")))
        raise InputError(f"no part type {kind!r} ({path} missing); types are: {known}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"{path}: {exc}") from None
    body = root.find(f"./worldbody/body[@name='{kind}']")
    if body is None:
        raise InputError(f"{path}: no <worldbody><body name='{kind}'>")
    geoms, densities, color = [], set(), None
    for k, el in enumerate(body.findall("geom")):
        what = f"{path}: geom {k}"
        gtype = el.get("type", "sphere")
        size = [float(v) for v in el.get("size", "").split()]
        pos = _floats(el.get("pos", "0 0 0"), 3, f"{what} pos")
        quat = _floats(el.get("quat", "1 0 0 0"), 4, f"{what} quat")
        geoms.append(Geom(gtype, size, Pose(pos, quat)))
        densities.add(float(_floats(el.get("density"), 1, f"{what} density")[0]))
        if color is None and el.get("rgba"):
            color = tuple(_floats(el.get("rgba"), 4, f"{what} rgba"))
    if not geoms:
        raise InputError(f"{path}: body {kind!r} has no geoms")
    if len(densities) != 1:
        raise InputError(f"{path}: all geoms need the same density, got {sorted(densities)}")
    density = densities.pop()
    mass = density * sum(geom_volume(g) for g in geoms)
    probe = Part(kind, mass, tuple(geoms), Pose())
    return PartKind(kind, tuple(geoms), mass, color, -part_lowest_z(probe, Pose()))
