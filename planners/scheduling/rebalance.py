"""A holder's configuration at an operation that keeps its arm branch.

Between two operations at the same place (the stairs hold their structure still while it
grows) a holder keeps its grasp and the structure stays put, but the plan may give it a
configuration on the other branch of its arm: the base turned half round, the arm reaching over
the top. No move gets there with the gripper still, and every other move swings the structure:
stairs-9's first plans found no path for such a move ("step7: robot 0 brings stairs6"), and
under load three replans in a row landed on another configuration of the same kind.
`same_branch_goal` then looks for a configuration of the same TCP pose reached from where the
holder stands with the gripper still (its base moved along its own heading), clear of the
operation's other robots at their planned configurations and of the operation's parts, and
whose static joint torques holding the assembly stay within the planners' effort fraction.
"""

from __future__ import annotations

import numpy as np

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp
from assembly_cell.planners.grasp.domains import STATIC_EFFORT_FRACTION
from assembly_cell.planners.grasp.holders import arm_statics, world_com
from assembly_cell.planners.scheduling.cascade import (
    STILL_TCP_M,
    STILL_TCP_RAD,
    nearest_arm_first,
    still_tcp_waypoints,
    toward,
)
from assembly_cell.scenarios.task import Operation, Task

BASE_SHIFTS_M = (0.0, -0.05, 0.05, -0.1, 0.1, -0.15, 0.15, -0.2, 0.2)
"""Base moves (m) along the holder's heading tried, in order, for a same-branch configuration."""


def same_branch_goal(
    task: Task,
    checker: CollisionChecker,
    op: Operation,
    assembly: str,
    grasped: str,
    start: np.ndarray,
    goal: np.ndarray,
    team: list[np.ndarray],
    effort_fraction: float = STATIC_EFFORT_FRACTION,
) -> np.ndarray | None:
    """A configuration for the holder of `assembly` (gripping `grasped`) at `op` that a still
    gripper reaches from `start`, when `goal` puts the TCP where `start` does but on another
    arm branch; None when `goal` is fine as it is or no such configuration is found. `team`:
    the other robots' configurations at the operation."""
    here, there = world_T_tcp(start), world_T_tcp(goal)
    dp, da = here.distance(there)
    if dp > STILL_TCP_M or da > STILL_TCP_RAD:
        return None
    if still_tcp_waypoints(start, toward(start, goal)) is not None:
        return None
    parts = {p: task.world_T_part(op, p) for p in task.assembly_parts(op.output)}
    mass, com = world_com(task, assembly, op.world_T_goal)
    heading = np.array([np.cos(start[2]), np.sin(start[2]), 0.0])
    for shift in BASE_SHIFTS_M:
        base = start[:3] + shift * heading
        options = ik_for_base(there, base)
        if not options:
            continue
        q = nearest_arm_first(options, start)[0]
        if still_tcp_waypoints(start, q) is None:
            continue
        if any(checker.robots_collide(q, other) for other in team):
            continue
        if any(checker.configuration_collisions(q, parts, grasped).values()):
            continue
        if float(np.max(arm_statics().load(q, mass, com))) > effort_fraction:
            continue
        return q
    return None
