"""Scheduling a carry: an assembly held by several robots moves to an operation's pose.

An input that several robots hold (docs/holders.md) is carried by all of them together when
the operation needs it elsewhere than where it is: the assembly's path goes from its pose now
to the operation's (straight, else raised by `RAISE_M` on the way), and `plan_carry` gives
every holder's configurations along it, each MuJoCo-checked against the floor, the parts
lying free, the standing robots and the other holders, and every holder's arm within the
effort fraction under its minimum-norm share. The holders' moves run as one `Parallel` step
on the carry's clock (physics records it as a carry, cell/carry_watch.py). Where the
assembly already is at the operation's pose (the stairs and the grids build in one place)
nothing moves.
"""

from __future__ import annotations

import time

import numpy as np

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.cell.steps import Move, Parallel
from assembly_cell.planners.motion.carry import CarryLimits, plan_carry
from assembly_cell.planners.scheduling.errors import MotionPlanningError
from assembly_cell.planners.scheduling.results import MoveStat
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Operation, Task

AT_POSE_M = 1e-6
"""The assembly counts as at the operation's pose within this distance (m)..."""
AT_POSE_RAD = 1e-6
"""... and this angle (rad)."""
GRASP_KEPT_M = 1e-6
"""A carry's end must put every holder's TCP this close (m) to the operation's grasp..."""
GRASP_KEPT_RAD = 1e-6
"""... and this close (rad) in orientation."""
RAISE_M = 0.1
"""Height (m) of the raised path tried when the straight one is blocked."""


def carry_paths(here: Pose, there: Pose) -> list[list[Pose]]:
    """The assembly paths tried, in order: straight, then up by `RAISE_M`, across, down."""
    up = Pose((0.0, 0.0, RAISE_M))
    return [[here, there], [here, up @ here, up @ there, there]]


def carry_together(
    task: Task,
    checker,
    state: CellState,
    op: Operation,
    assembly: str,
    robots: list[int],
    goals: list[np.ndarray],
    name: str,
    settle_s: float,
    exclude=None,
    limits: CarryLimits | None = None,
) -> bool:
    """Carry `assembly`, held by `robots`, to its pose at `op` (their grasps' configurations
    there `goals`). False when it already is there (nothing planned); True with the carry
    appended to `state` as one `Parallel` step named `name`; `MotionPlanningError` when no
    path is found or the carry would not end at the operation's grasps (with `exclude`, the
    domain value to drop before the grasps are planned again). Every holder's move holds its
    end for `settle_s` (s)."""
    clock = time.perf_counter()
    parts = task.assembly_parts(assembly)
    ref = parts[0]
    poses = state.part_poses()
    here, there = poses[ref], task.world_T_part(op, ref)
    dp, da = here.distance(there)
    if dp <= AT_POSE_M and da <= AT_POSE_RAD:
        return False
    by_name = {p.name: p for p in task.parts}
    others = [state.q[r] for r in range(len(state.q)) if r not in robots]
    reasons = []
    for path in carry_paths(here, there):
        carry = plan_carry(
            checker,
            state.q[robots],
            [state.grip[r] for r in robots],
            [by_name[p] for p in parts],
            {p: poses[p] for p in parts},
            path,
            others,
            state.resting,
            limits,
        )
        if carry.found:
            break
        reasons.append(f"{carry.reason} at sample {carry.sample}")
    else:
        raise MotionPlanningError(
            f"no carry of {assembly!r} by robots {robots} to {op.name!r}'s pose: "
            + "; ".join(reasons),
            name,
            exclude,
        )
    ends = carry.sample_configs[:, -1]
    for robot, end, goal in zip(robots, ends, goals, strict=True):
        gp, ga = world_T_tcp(end).distance(world_T_tcp(goal))
        if gp > GRASP_KEPT_M or ga > GRASP_KEPT_RAD:
            raise MotionPlanningError(
                f"the carry of {assembly!r} leaves robot {robot}'s gripper {gp * 1000:.3f} mm "
                f"from {op.name!r}'s grasp",
                name,
                exclude,
            )
    moves = tuple(
        Move(r, p, f"{name}: robot {r}", settle_s)
        for r, p in zip(robots, carry.paths(), strict=True)
    )
    elapsed = time.perf_counter() - clock
    state.steps.append(Parallel(moves, name))
    for r, end, move in zip(robots, ends, moves, strict=True):
        state.stats.append(MoveStat(move.name, "carry", elapsed, 0, carry.duration))
        state.q[r] = end
        state.moves += 1
    return True
