"""The chair tasks of the paper (section 6.1, Fig. 5a): "chair" and "simple-chair".

Geometry (goal frame at the seat centre, x forward, y left, z up; panels 12 mm foam board, each
with a 16 mm x 50 mm grasping peg on its outer face, see models/parts/):

- seat 240 x 240 mm, horizontal at SEAT_HEIGHT = 0.10 m, peg up 60 mm behind its front edge;
- left/right sides 280 x 240 mm, vertical, flanking the seat with 1 mm gaps, raised SIDE_RISE =
  0.08 m above it (0.06 to 0.30 m above the floor), pegs pointing outward (+-y) at 0.18 m;
- back 240 x 200 mm, vertical, behind the seat from its underside up, peg pointing back (-x) at
  0.19 m;
- fasteners: angle brackets 120 mm long (models/parts/fastener.xml): the web's face pressed onto
  a side's outer face (1 mm gap), the 60 mm foot sticking out below it with two pegs up, 90 mm
  apart; fastener1 right front, fastener2 right back, fastener3 left front, fastener4 left back,
  all 0.03 m below the seat centre (feet 0.064 m above the floor, so the brackets' 120 mm fit
  side by side along a 280 mm side).

Why these heights (the floor pickup is top-down on a peg, the only grasp that clears the floor,
and a part's grasp is rigid, so that grasp must still be usable at the operation): the seat's peg
is then top-down at 0.14 m TCP height, within the top-down reach (about 0.28 m from the joint-1
axis at 0.14 m, nothing above about 0.20 m) while the chassis stays clear of the seat; the brackets'
pegs are top-down at 0.11 m; the sides' and back's pegs turn horizontal at 0.18 to 0.19 m. The
brackets' robots reach from above, so they do not line up beside the robot holding the side by
its peg (two horizontal approaches from the same side need bases 0.36 m apart). Two grippers
fit on one bracket (either peg, the foot's free edge, the web's rim and ends): hand-offs work.

Operations:

1. side_back: right_side + back + fastener1 -> right_frame   (robots right, behind, front-right)
2. add_seat: right_frame + seat + fastener2 -> seat_frame   (seat from its front)
3. add_left: seat_frame + left_side + fastener3 (+ fastener4) -> chair   (4 robots in "chair",
   the two left brackets side by side below the left side's peg)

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

SEAT_HEIGHT = 0.10
SIDE_RISE = 0.08
GAP = 0.001
CELL = (8.0, 8.0)
SITES = {"side_back": (-1.2, 1.0), "add_seat": (1.2, 1.0), "add_left": (0.0, -1.2)}
HANDOFF = Pose((0.0, 0.0, 0.30))

_RIGHT = rpy_to_quat(math.pi / 2, 0.0, 0.0)
_LEFT = rpy_to_quat(-math.pi / 2, 0.0, 0.0)
_TURNED = rpy_to_quat(0.0, 0.0, math.pi)
_BACK = Pose.from_matrix(
    np.array([[0.0, 0.0, -1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0, 0, 0, 1]])
).quat

FASTENER_SITES = {
    "fastener1": ("right", 0.07, -0.03),
    "fastener2": ("right", -0.07, -0.03),
    "fastener3": ("left", 0.07, -0.03),
    "fastener4": ("left", -0.07, -0.03),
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
    web = fastener.geoms[1]
    fastener_y = side_y + t_side + GAP + float(web.part_T_geom.pos[1] + web.size[1])

    names = ["right_side", "back", "fastener1", "seat", "fastener2", "left_side", "fastener3"]
    if fasteners == 4:
        names.append("fastener4")
    goal = {
        "seat": Pose((0.0, 0.0, 0.0)),
        "right_side": Pose((0.0, -side_y, SIDE_RISE), _RIGHT),
        "left_side": Pose((0.0, side_y, SIDE_RISE), _LEFT),
        "back": Pose((back_x, 0.0, back_z), _BACK),
    }
    for name in names:
        if name.startswith("fastener"):
            which, x, z = FASTENER_SITES[name]
            sign = 1.0 if which == "left" else -1.0
            goal[name] = Pose(
                (x, sign * fastener_y, z), _TURNED if which == "left" else (1, 0, 0, 0)
            )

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
