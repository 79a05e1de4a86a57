"""The MJCF XML of recent Worlds, kept by everything it depends on.

Assembling a World's MJCF tree (parsing the robot model once per robot, attaching the parts
and welds) costs far more than compiling its XML; every CellSession, collision checker and
test of one task builds the same World again. Kept here: the XML, its assets and the parts'
joined pairs, most recent last, at most `KEPT` entries (a few hundred kB each, not the trees).
"""

from __future__ import annotations

import hashlib
import pickle
from pathlib import Path

KEPT = 32
_ENTRIES: dict[bytes, tuple] = {}


def model_key(parts, robots, goal, cell, floor, robot_xml: Path, scene_xml: Path) -> bytes:
    """Everything the MJCF of a World depends on, hashed: the parts (pickled, exact), the
    goal poses, the robots, the cell, the floor and the robot and scene files' bytes."""
    h = hashlib.sha256()
    h.update(pickle.dumps((parts, robots, cell, floor, str(robot_xml), str(scene_xml))))
    if goal is not None:
        poses = sorted((k, v.pos.tobytes(), v.quat.tobytes()) for k, v in goal.items())
        h.update(pickle.dumps(poses))
    h.update(robot_xml.read_bytes())
    if scene_xml.is_file():
        h.update(scene_xml.read_bytes())
    return h.digest()


def lookup(key: bytes) -> tuple | None:
    """The kept (XML, assets, joined pairs) of `key`, now the most recent; None if not kept."""
    entry = _ENTRIES.pop(key, None)
    if entry is not None:
        _ENTRIES[key] = entry
    return entry


def keep(key: bytes, entry: tuple) -> None:
    """Keep (XML, assets, joined pairs) for `key`, dropping the least recent beyond KEPT."""
    _ENTRIES[key] = entry
    while len(_ENTRIES) > KEPT:
        _ENTRIES.pop(next(iter(_ENTRIES)))


def clear() -> None:
    _ENTRIES.clear()
