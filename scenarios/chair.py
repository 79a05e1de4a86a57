"""The chair tasks of the paper (section 6.1, Fig. 5a): "chair", "chair-regrasp", "simple-chair".

Geometry (goal frame at the seat centre, x forward, y left, z up; panels 12 mm extruded
polystyrene foam board, 40 kg/m^3, each with a 16 mm x 50 mm grasping peg on its outer face, see
models/parts/):

- seat 240 x 240 mm, horizontal, peg up 60 mm behind its front edge;
- left/right sides 280 x 240 mm, vertical, flanking the seat with 1 mm gaps, raised SIDE_RISE =
  0.08 m above it, pegs pointing outward (+-y) at their centres;
- back 240 x 200 mm, vertical, behind the seat from its underside up, peg pointing back (-x);
- fasteners: angle brackets 120 mm long (models/parts/fastener.xml), 1 mm off the faces they
  touch, two pegs on the foot: fastener1 in the inner corner of the right side and the back
  (foot flat on the side, web on the back) and fastener2 below it in the same corner, just
  above the seat, both with their pegs pointing left into the frame. Then, in "chair":
  fastener3, a wide bracket (models/parts/wide_fastener.xml: the same web, a foot 95 mm wide
  with its pegs 87 mm from the web's outer face), in the inner corner of the back and the
  left side (foot flat on the back's front face, web on the left side, centre
  OPEN_FASTENER3_Z up), pegs pointing forward (+x); fastener4 in the inner corner of the seat
  and the right side at the seat's front (OPEN_FASTENER4_X), pegs up. In "chair-regrasp" and
  "simple-chair": fastener3 (a plain bracket) upright, flat
  on the back's rear face by its left end, pegs pointing back; fastener4 in the inner corner of
  the seat and the left side, pegs up.

Operations (a part is picked from the floor from above by a peg, the only grasp that clears the
floor, and a grasp is rigid, so a part keeps that grasp into its first operation):

1. side_back: right_side + back + fastener1 -> right_frame, upright, the seat centre at
   SEAT_HEIGHT = 0.10 m: the right side and the back held by their pegs from outside, fastener1
   reached through the open left face;
2. add_seat: right_frame + seat + fastener2 -> seat_frame, upright: the seat from above at its
   front, fastener2 through the open left face, right_frame still on its right or back peg;
3. add_left: seat_frame + left_side + fastener3 (+ fastener4) -> chair, with the frame tipped
   LAST_ROLL_DEG = 30 degrees onto its right side, its lowest point LAST_CLEARANCE = 0.06 m up:
   the open left face turns up to the left side coming down onto it (its peg approached 30
   degrees from above).

Why "chair-regrasp" has no plan without a regrasp (tests/test_chair.py proves it by complete
search of add_left): with four robots no grasp the seat frame can arrive with is usable there.
The right side's peg points 30 degrees below horizontal at the frame's low side, 0.15 m up,
where the arm cannot reach up into it; the inner brackets' pegs point at the arriving left
side, which boxes them in; so the frame arrives on the back's or the seat's peg. fastener4's
robot stands at the low right side and reaches over it into the left corner: its chassis meets
the low right side, so it has at most 5 configurations, every one of them in the way of the
seat's robot, which stands there too; and fastener3's robot stands behind the back, where the
back's robot stands (two YouBots do not fit behind a 240 mm panel). The naive planner, which
must first exhaust every plan without a regrasp, runs out of time.

"chair" moves the two brackets of add_left out of those two conflicts: fastener3 is reached
from the front, horizontally, so the back's robot keeps the space behind the frame; fastener4
sits in the near corner of the low right side, where its robot reaches it without leaning over
the frame. fastener4's robot still crowds out the seat's, so every plan without regrasps holds
the frame by the back's peg from the first operation to the last. fastener3 is the wide
bracket because the real wrist (98.7 mm wide along its pitch axis, models/youbot/README.md)
and forearm reaching into that corner meet the left side when the pegs stand 52 mm from it:
with the plain bracket fastener3 keeps none of its floor-pick grasps into add_left and the
chair needs two regrasps.

Why the plan without regrasps is rare (tests/test_chair.py counts it): fastener3's and
fastener4's robots both stand in front of the frame, and their configurations collide in all
but 100 of the 77 x 58 pairs in which both keep a floor-pick grasp; those 100 pairs all hold
fastener4 by one grasp (grasp 11, 6 of its 110 configurations at add_left) and fastener3 by
two of its seven floor-pick grasps. Of the last operation's 1.05e9 assignments, 887,640
(0.085%) are collision-free and keep every input's grasp. Pegs 8 mm further from the web (95
mm) or fastener4 1 cm further back (OPEN_FASTENER4_X 0.052) leave none.
Without fastener4 (simple-chair) the seat's robot can carry the frame on: a plan without
regrasps exists too.

"chair" and "chair-regrasp": 8 parts, 11 operations, team 5; "simple-chair" is chair-regrasp
without fastener4: 7 parts, 10 operations, the last with 3 robots, team 4. Parts lie on their
faces, pegs up, 1.2 m apart, clear of the three operation sites; the hand-off pose is between
the sites at 0.30 m.

Why foam: the chairs are built by one holder per assembly, as in the paper, at the real arm's
strength. The peg grasps hold the frame with the gripper horizontal, where the arm's own weight
alone takes a median 67% of joint 4's 2 N m. In 150 kg/m^3 board (a right frame of 0.235 kg)
most of the frame's configurations at the seat operation were beyond the planner's 95% (323 of
445), so simple-chair needed a regrasp, and chair's last operation had no assignment within
95%. In 40 kg/m^3 XPS the whole chair weighs 0.14 kg, the right frame 0.063 kg, and its holds
need a median 79% of the most loaded joint's effort.
"""

from __future__ import annotations

import math

import numpy as np

from assembly_cell.scenarios.geometry import part_lowest_z
from assembly_cell.scenarios.layout import around, floor_slots
from assembly_cell.scenarios.parts_library import load_part_kind
from assembly_cell.scenarios.poses import Pose, mat_to_quat, rpy_to_quat
from assembly_cell.scenarios.task import Operation, Task

SEAT_HEIGHT = 0.10
SIDE_RISE = 0.08
GAP = 0.001
CELL = (8.0, 8.0)
SITES = {"side_back": (-1.2, 1.0), "add_seat": (1.2, 1.0), "add_left": (0.0, -1.2)}
HANDOFF = Pose((0.0, 0.0, 0.30))
LAST_ROLL_DEG = 30.0
LAST_CLEARANCE = 0.06

FASTENER1_Z = 0.14
FASTENER2_AT = (-0.06, 0.045)
FASTENER3_AT = (0.08, 0.07)
FASTENER4_X = -0.02
OPEN_FASTENER3_Z = 0.10
OPEN_FASTENER4_X = 0.062

_RIGHT = rpy_to_quat(math.pi / 2, 0.0, 0.0)
_LEFT = rpy_to_quat(-math.pi / 2, 0.0, 0.0)
_BACK = Pose.from_matrix(
    np.array([[0.0, 0.0, -1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0, 0, 0, 1]])
).quat
_X, _Y, _Z = np.eye(3)


def _bracket(x_axis, z_axis, pos) -> Pose:
    """A fastener pose from its foot's long axis and its pegs' axis (the web on its +y edge)."""
    y_axis = np.cross(z_axis, x_axis)
    return Pose(pos, mat_to_quat(np.column_stack([x_axis, y_axis, z_axis])))


def _fasteners(seat, back, fastener, open_layout: bool) -> dict[str, Pose]:
    """goal_T_fastener of the four brackets (module docstring), from the parts' dimensions:
    `open_layout` places fastener3 and fastener4 as in "chair", otherwise as in
    "chair-regrasp" and "simple-chair"."""
    foot_t = float(fastener.geoms[0].size[2])
    web = fastener.geoms[1]
    web_face = float(web.part_T_geom.pos[1] + web.size[1])
    inner = float(seat.geoms[0].size[0]) + GAP
    back_front = -inner
    back_rear = back_front - 2 * float(back.geoms[0].size[2])
    seat_top = float(seat.geoms[0].size[2])
    on_inner = inner - GAP - foot_t
    if open_layout:
        return {
            "fastener1": _bracket(-_Z, _Y, (back_front + GAP + web_face, -on_inner, FASTENER1_Z)),
            "fastener2": _bracket(_X, _Y, (FASTENER2_AT[0], -on_inner, FASTENER2_AT[1])),
            "fastener3": _bracket(
                -_Z, _X, (back_front + GAP + foot_t, inner - GAP - web_face, OPEN_FASTENER3_Z)
            ),
            "fastener4": _bracket(
                -_X, _Z, (OPEN_FASTENER4_X, -(inner - GAP - web_face), seat_top + GAP + foot_t)
            ),
        }
    return {
        "fastener1": _bracket(-_Z, _Y, (back_front + GAP + web_face, -on_inner, FASTENER1_Z)),
        "fastener2": _bracket(_X, _Y, (FASTENER2_AT[0], -on_inner, FASTENER2_AT[1])),
        "fastener3": _bracket(_Z, -_X, (back_rear - GAP - foot_t, *FASTENER3_AT)),
        "fastener4": _bracket(
            _X, _Z, (FASTENER4_X, inner - GAP - web_face, seat_top + GAP + foot_t)
        ),
    }


def chair_task(fasteners: int = 4, regrasp: bool = False) -> Task:
    """ "chair" (4 fasteners), "chair-regrasp" (4, `regrasp`) or "simple-chair" (3)."""
    if fasteners not in (3, 4):
        raise ValueError(f"a chair has 3 or 4 fasteners, got {fasteners!r}")
    open_layout = fasteners == 4 and not regrasp
    side = load_part_kind("chair_side")
    seat = load_part_kind("chair_seat")
    back = load_part_kind("chair_back")
    fastener = load_part_kind("fastener")
    wide = load_part_kind("wide_fastener")
    t_side = float(side.geoms[0].size[2])
    seat_half = float(seat.geoms[0].size[0])
    side_y = seat_half + GAP + t_side
    back_t = float(back.geoms[0].size[2])
    back_x = -(seat_half + GAP + back_t)
    back_z = float(back.geoms[0].size[1]) - float(seat.geoms[0].size[2])

    names = ["right_side", "back", "fastener1", "seat", "fastener2", "left_side", "fastener3"]
    if fasteners == 4:
        names.append("fastener4")
    brackets = _fasteners(seat, back, fastener, open_layout)
    goal = {
        "seat": Pose((0.0, 0.0, 0.0)),
        "right_side": Pose((0.0, -side_y, SIDE_RISE), _RIGHT),
        "left_side": Pose((0.0, side_y, SIDE_RISE), _LEFT),
        "back": Pose((back_x, 0.0, back_z), _BACK),
        **{name: brackets[name] for name in names if name.startswith("fastener")},
    }

    keepout = [around(x, y, 1.0, 1.0) for x, y in SITES.values()]
    keepout.append(around(*HANDOFF.pos[:2], 0.7, 0.7))
    slots = floor_slots(len(names), CELL, keepout)
    kinds = {"seat": seat, "back": back, "right_side": side, "left_side": side}
    if open_layout:
        kinds["fastener3"] = wide
    parts = tuple(
        kinds.get(name, fastener).make(
            name, x, y, grasp_spacing=0.03 if name.startswith("fastener") else 0.04
        )
        for name, (x, y) in zip(names, slots, strict=True)
    )

    tilt = rpy_to_quat(math.radians(LAST_ROLL_DEG), 0.0, 0.0)
    turned = Pose((0.0, 0.0, 0.0), tilt)
    lowest = min(part_lowest_z(p, turned @ goal[p.name]) for p in parts)

    def site(op: str, z: float = SEAT_HEIGHT, quat=(1.0, 0.0, 0.0, 0.0)) -> Pose:
        x, y = SITES[op]
        return Pose((x, y, z), quat)

    last = ("seat_frame", "left_side", "fastener3") + (("fastener4",) if fasteners == 4 else ())
    operations = (
        Operation(
            "side_back", ("right_side", "back", "fastener1"), "right_frame", site("side_back")
        ),
        Operation("add_seat", ("right_frame", "seat", "fastener2"), "seat_frame", site("add_seat")),
        Operation("add_left", last, "chair", site("add_left", LAST_CLEARANCE - lowest, tilt)),
    )
    return Task(
        name="simple-chair" if fasteners == 3 else ("chair" if open_layout else "chair-regrasp"),
        robots=fasteners + 1,
        parts=parts,
        goal=goal,
        operations=operations,
        handoff=HANDOFF,
        cell_size=CELL,
    )
