"""The chair tasks of the paper (section 6.1, Fig. 5a): "chair" and "simple-chair".

Geometry (goal frame at the seat centre, x forward, y left, z up; panels 12 mm foam board, each
with a 16 mm grasping peg on its outer face, see models/parts/):

- seat 240 x 240 mm, horizontal, peg up at its centre;
- left/right sides 280 x 240 mm, vertical, flanking the seat, pegs pointing outward (+-y);
- back 240 x 200 mm, vertical, behind the seat rising 194 mm above it, peg pointing back (-x);
- fasteners (cleats, 50 x 50 mm with a peg) pressed on the sides' outer faces: fastener1 right
  front-low, fastener2 right front-high, fastener3 left front-low, fastener4 left back-high.

Operations (seat at 0.20 m so the sides' pegs are held with side grasps at 0.14 to 0.26 m and
the seat's peg top-down at 0.24 m):

1. side_back: right_side + back + fastener1 -> right_frame   (robots right, behind, in front)
2. add_seat: right_frame + seat + fastener2 -> seat_frame   (seat from its free left or front)
3. add_left: seat_frame + left_side + fastener3 (+ fastener4) -> chair   (4 robots in "chair")

"chair": 8 parts, 11 operations, team 5; "simple-chair" drops fastener4: 7 parts, 10
operations, the last with 3 robots, team 4. Parts lie on their faces, pegs up, 1.2 m apart,
clear of the three operation sites; the hand-off pose is between the sites at 0.30 m.
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.layout import around, floor_slots
from scenarios.parts_library import load_part_kind
from scenarios.poses import Pose, rpy_to_quat
from scenarios.task import Operation, Task

SEAT_HEIGHT = 0.20
GAP = 0.001
CELL = (8.0, 8.0)
SITES = {"side_back": (-1.2, 1.0), "add_seat": (1.2, 1.0), "add_left": (0.0, -1.2)}
HANDOFF = Pose((0.0, 0.0, 0.30))

_RIGHT = rpy_to_quat(math.pi / 2, 0.0, 0.0)
_LEFT = rpy_to_quat(-math.pi / 2, 0.0, 0.0)
_BACK = Pose.from_matrix(
    np.array([[0.0, 0.0, -1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0, 0, 0, 1]])
).quat

FASTENER_SITES = {
    "fastener1": ("right", 0.10, -0.06),
    "fastener2": ("right", 0.10, 0.06),
    "fastener3": ("left", 0.10, -0.06),
    "fastener4": ("left", -0.10, 0.06),
}


def chair_task(fasteners: int = 4) -> Task:
    """The chair with 4 fasteners ("chair") or 3 ("simple-chair")."""
    side = load_part_kind("chair_side")
    seat = load_part_kind("chair_seat")
    back = load_part_kind("chair_back")
    fastener = load_part_kind("fastener")
    t_side = float(side.geoms[0].size[2])
    seat_half = float(seat.geoms[0].size[0])
    side_y = seat_half + GAP + t_side
    back_t = float(back.geoms[0].size[2])
    back_x = -(seat_half + GAP + back_t)
    back_z = float(back.geoms[0].size[1]) - float(seat.geoms[0].size[2])
    fastener_y = side_y + t_side + GAP + float(fastener.geoms[0].size[2])

    names = ["right_side", "back", "fastener1", "seat", "fastener2", "left_side", "fastener3"]
    if fasteners == 4:
        names.append("fastener4")
    goal = {
        "seat": Pose((0.0, 0.0, 0.0)),
        "right_side": Pose((0.0, -side_y, 0.0), _RIGHT),
        "left_side": Pose((0.0, side_y, 0.0), _LEFT),
        "back": Pose((back_x, 0.0, back_z), _BACK),
    }
    for name in names:
        if name.startswith("fastener"):
            which, x, z = FASTENER_SITES[name]
            sign = 1.0 if which == "left" else -1.0
            goal[name] = Pose((x, sign * fastener_y, z), _LEFT if which == "left" else _RIGHT)

    keepout = [around(x, y, 1.0, 1.0) for x, y in SITES.values()]
    keepout.append(around(*HANDOFF.pos[:2], 0.7, 0.7))
    slots = floor_slots(len(names), CELL, keepout)
    kinds = {"seat": seat, "back": back, "right_side": side, "left_side": side}
    parts = tuple(
        kinds.get(name, fastener).make(name, x, y, grasp_spacing=0.04 if name in kinds else 0.03)
        for name, (x, y) in zip(names, slots, strict=True)
    )

    def site(op: str) -> Pose:
        x, y = SITES[op]
        return Pose((x, y, SEAT_HEIGHT))

    last = ("seat_frame", "left_side", "fastener3") + (("fastener4",) if fasteners == 4 else ())
    operations = (
        Operation(
            "side_back", ("right_side", "back", "fastener1"), "right_frame", site("side_back")
        ),
        Operation("add_seat", ("right_frame", "seat", "fastener2"), "seat_frame", site("add_seat")),
        Operation("add_left", last, "chair", site("add_left")),
    )
    return Task(
        name="chair" if fasteners == 4 else "simple-chair",
        robots=fasteners + 1,
        parts=parts,
        goal=goal,
        operations=operations,
        handoff=HANDOFF,
        cell_size=CELL,
    )
