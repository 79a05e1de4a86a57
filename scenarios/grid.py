"""Grid-NxN (paper section 6.2, Fig. 9): an N x N grid of cells, each a 2 x 2 block of plates.

Construction: cell (i, j) is a block of four square plates (220 mm, 1 mm gaps, pitch 0.221 m),
so the finished grid is a flat 2N x 2N sheet. Cells are added in raster order (i fastest): the
first operation joins the four plates of cell (0, 0) (4 robots); every later operation brings the
structure so far plus the four plates of the next cell (5 robots, 6 where the structure needs
two holders). Parts 4N^2, assembly operations N^2, sequence 5N^2 operations, links 5N^2 - 1
(4N^2 initial-grasp links plus N^2 - 1 structure links): Grid-2x2 16 parts / 20 operations /
19 links, Grid-3x3 36 / 45 / 44, Grid-4x4 64 / 80 / 79. Team 6: the five robots of a cell's
operation plus the second holder that the larger partial grids need (docs/holders.md).

The plates are the grids' own `grid_plate`, not the stairs' 150 mm `square_plate`: around the
cell that is added next to two earlier ones only two sides of the block are free, and four
YouBots (0.57 x 0.36 m chassis, each facing the edge or peg it holds) must stand there beside
the structure's holder. With 150 mm plates no assignment of the last cell of Grid-2x2 is
collision-free (their bases collide); from about 220 mm on there is room. The plates are foam
board of 25 kg/m^3 (15 g each), so that one gripper holds the smaller partial grids (all of
Grid-2x2's) and two the larger ones within the real wrist and arm efforts.

The sheet is held horizontal with pegs up at 0.16 m (the same world pose for every operation, the
cells added at successive places). A cell's plates on the sheet's free border are held by their
outer edges with side grasps; the block's inner-corner plate (0, 0), walled in by the two
neighbour cells, has its peg turned toward the block centre, where a robot reaches it with a
horizontal approach over the block's other plates; (1, 0) and (0, 1) turn their pegs to their
outer corners and (1, 1) to its corner beside (0, 1), so that no other peg stands on the
block's diagonal, in the way of that approach.
"""

from __future__ import annotations

import math

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.layout import WORK_MARGIN, around, floor_slots, square_cell_for
from assembly_cell.scenarios.parts_library import load_part_kind
from assembly_cell.scenarios.poses import Pose, rpy_to_quat
from assembly_cell.scenarios.task import Operation, Task

GAP = 0.001
HEIGHT = 0.16
MAX_SIZE = 10
_YAW = {(0, 0): 0.0, (1, 0): -math.pi / 2, (0, 1): math.pi / 2, (1, 1): math.pi / 2}


def plate_name(i: int, j: int, u: int, v: int) -> str:
    return f"plate_{i}_{j}_{u}{v}"


def grid_task(n: int) -> Task:
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SIZE:
        raise InputError(f"grids are 1x1 to {MAX_SIZE}x{MAX_SIZE}, got {n!r}")
    plate = load_part_kind("grid_plate")
    pitch = 2 * float(plate.geoms[0].size[0]) + GAP
    cells = [(i, j) for j in range(n) for i in range(n)]
    goal = {}
    for i, j in cells:
        for u, v in ((0, 0), (1, 0), (0, 1), (1, 1)):
            pos = ((2 * i + u) * pitch, (2 * j + v) * pitch, 0.0)
            goal[plate_name(i, j, u, v)] = Pose(pos, rpy_to_quat(0.0, 0.0, _YAW[(u, v)]))

    width = (2 * n - 1) * pitch
    world_T_goal = Pose((-width / 2, -width / 2, HEIGHT))
    work = around(0.0, 0.0, width / 2 + 0.1 + WORK_MARGIN, width / 2 + 0.1 + WORK_MARGIN)
    handoff = Pose((0.0, work[1] - 1.0, 0.30))
    keepout = [work, around(*handoff.pos[:2], 0.7, 0.7)]
    cell = square_cell_for(len(goal), keepout)
    slots = floor_slots(len(goal), cell, keepout)
    parts = tuple(
        plate.make(name, x, y, grasp_spacing=0.03) for name, (x, y) in zip(goal, slots, strict=True)
    )

    operations = []
    previous: tuple[str, ...] = ()
    for k, (i, j) in enumerate(cells):
        output = "grid" if k == len(cells) - 1 else f"grid_{k + 1}"
        new = tuple(plate_name(i, j, u, v) for u, v in ((0, 0), (1, 0), (0, 1), (1, 1)))
        operations.append(Operation(f"cell_{i}_{j}", previous + new, output, world_T_goal))
        previous = (output,)
    return Task(
        name=f"grid-{n}x{n}",
        robots=6,
        parts=parts,
        goal=goal,
        operations=tuple(operations),
        handoff=handoff,
        cell_size=cell,
    )
