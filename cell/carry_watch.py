"""What physics measures while several robots carry one assembly together.

A carry is a `Parallel` step in which some weld group (parts welded together) is held by two
or more grippers and every one of its holders moves. While it runs, `CarryWatch` records:

- the pose error of the carried group: the part the first holder grips, against where that
  holder's planned path puts it (forward kinematics of `path.sample(t)` and the grasp as it
  was seated), peak position (m) and angle (deg) over the carry and its settle;
- the internal forces: every holder's peak arm-joint torque over the joint's effort during
  the carry, as applied (clamped at the effort) and as demanded before the clamp. Two arms
  that disagree about where the assembly is squeeze or twist it; their joints then carry
  more than their shares of the weight, so a peak near 1 says the carry strains the arms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from assembly_cell.cell.kinematics import TCP_OFFSET, world_T_tcp_matrix
from assembly_cell.cell.success import weld_groups
from assembly_cell.scenarios.poses import Pose

_TCP_T_GRIPPER = Pose((0.0, 0.0, -TCP_OFFSET))


@dataclass(frozen=True)
class CarryRecord:
    """One carry as physics ran it (SI units; efforts as fractions, 1.0 = at the effort)."""

    step: int
    """Index of the Parallel step in the schedule."""
    robots: tuple[int, ...]
    """The holders, in ascending order."""
    parts: tuple[str, ...]
    """The carried weld group."""
    duration_s: float
    """Simulated time of the step (the longest move and its settle)."""
    pose_error_m: float
    """Peak distance of the reference part from its planned position."""
    pose_error_deg: float
    """Peak angle of the reference part from its planned orientation."""
    peak_effort: tuple[tuple[float, ...], ...]
    """Per holder, each arm joint's peak |applied torque| / effort during the carry."""
    peak_demand: tuple[tuple[float, ...], ...]
    """Per holder, each arm joint's peak |demanded torque| / effort (before the clamp)."""

    @property
    def peak(self) -> float:
        """The highest applied joint torque over effort of any holder."""
        return max(max(row) for row in self.peak_effort)


class CarryWatch:
    """Samples one carry as it runs (see the module docstring); `record` sums it up."""

    def __init__(self, runner, robots, parts, paths, reference: tuple[int, int, Pose]):
        self.runner = runner
        self.robots = tuple(robots)
        self.parts = tuple(parts)
        self.paths = paths
        self.holder, self.part_body, self.gripper_T_part = reference
        self.error_m = 0.0
        self.error_rad = 0.0
        self.peak = np.zeros((len(self.robots), runner.effort.shape[1]))
        self.demand = np.zeros_like(self.peak)
        self.t0 = runner.d.time

    @classmethod
    def start(cls, runner, moves) -> CarryWatch | None:
        """A watch over the Parallel step's moves (as they will be commanded) when they carry
        a group together (the first such group), else None."""
        found = carried_group(runner, [mv.robot for mv in moves])
        if found is None:
            return None
        robots, parts, reference = found
        paths = {mv.robot: mv.path for mv in moves}
        return cls(runner, robots, parts, [paths[r] for r in robots], reference)

    def sample(self) -> None:
        """After a physics step: the holders' joint loads, and the reference part's error."""
        r = self.runner
        rows = list(self.robots)
        np.maximum(self.peak, r.applied[rows], out=self.peak)
        np.maximum(self.demand, r.demand[rows], out=self.demand)
        if r.steps % r.p.check_every:
            return
        t = r.d.time - self.t0
        q = self.paths[self.robots.index(self.holder)].sample(t)
        planned = Pose.from_matrix(world_T_tcp_matrix(q)) @ _TCP_T_GRIPPER @ self.gripper_T_part
        actual = Pose(r.d.xpos[self.part_body], r.d.xquat[self.part_body])
        dp, da = actual.distance(planned)
        self.error_m = max(self.error_m, dp)
        self.error_rad = max(self.error_rad, da)

    def record(self, step: int) -> CarryRecord:
        return CarryRecord(
            step=step,
            robots=self.robots,
            parts=self.parts,
            duration_s=float(self.runner.d.time - self.t0),
            pose_error_m=float(self.error_m),
            pose_error_deg=math.degrees(self.error_rad),
            peak_effort=tuple(tuple(float(v) for v in row) for row in self.peak),
            peak_demand=tuple(tuple(float(v) for v in row) for row in self.demand),
        )


def carried_group(runner, moving) -> tuple[list[int], list[str], tuple[int, int, Pose]] | None:
    """(holders, parts, reference) of the first weld group that two or more grippers hold and
    whose holders are all among the `moving` robots, else None. The reference is the first
    holder, the body of the part it grips and the grasp as seated (arm_link_5 frame)."""
    w, d = runner.w, runner.d
    grips: dict[str, list[tuple[int, int]]] = {}
    for i in range(len(w.robots)):
        for k, name in enumerate(runner.names):
            eq = int(w.magnet_ids[i, k])
            if d.eq_active[eq]:
                grips.setdefault(name, []).append((i, eq))
    welds = [
        (runner.names[a], runner.names[b])
        for (a, b), eq in zip(w.joint_pairs, w.joint_weld_ids, strict=True)
        if d.eq_active[eq]
    ]
    for group in weld_groups(runner.names, welds):
        held = sorted((i, eq, n) for n in group for i, eq in grips.get(n, ()))
        robots = sorted({i for i, _, _ in held})
        if len(robots) < 2 or not all(i in moving for i in robots):
            continue
        i, eq, name = held[0]
        seat = Pose(runner.m.eq_data[eq, 3:6], runner.m.eq_data[eq, 6:10])
        return robots, sorted(group), (i, w.part(name).body_id, seat)
    return None
