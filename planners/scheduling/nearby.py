"""Poses near a configuration, found by IK: backed off, lifted, raised, shifted; and the room a
robot has there.

Grasps are approached along the TCP z axis from a pre-grasp pose backed off `approach_m` and
left the same way; a picked part is lifted off the floor, an input raised above its place
before it comes down into it. All are valid configurations of the mover in the current state.
"""

from __future__ import annotations

import math

import numpy as np

from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp
from assembly_cell.planners.scheduling.cascade import (
    CARTESIAN_STEP_M,
    MoveCascade,
    cartesian_waypoints,
    nearest_arm_first,
    polyline_valid,
)
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.poses import Pose


def shifted_options(q: np.ndarray, world_T_new_tcp: Pose) -> list[np.ndarray]:
    """Configurations with q's base that put the TCP at world_T_new_tcp, nearest arm first."""
    return nearest_arm_first(ik_for_base(world_T_new_tcp, q[:3]), q)


class NearbyPoses:
    """Valid configurations near a given one, on the validity of a `MoveCascade`."""

    def __init__(self, cascade: MoveCascade):
        self.cascade = cascade
        self.p = cascade.p
        self.clearance = cascade.clearance

    def room(self, state: CellState, robot: int, q: np.ndarray) -> float:
        """The robot's distance at q (m, capped at `clearance_m`; what it carries left out)
        from the standing robots and resting parts. Needs a clearance (`clearance_m` > 0)."""
        self.clearance.place(object(), state.others(robot), state.part_poses(exclude_robot=robot))
        return self.clearance.distance(q)

    def roomy(self, state: CellState, robot: int, q: np.ndarray) -> bool:
        """Whether the robot at q (with what it carries, which only the collision check sees)
        keeps `clearance_m` from the standing robots and resting parts."""
        return self.clearance is None or self.room(state, robot, q) >= self.p.clearance_m - 1e-9

    def clear_pose(
        self, state: CellState, robot: int, q: np.ndarray, offsets, ignore=(), room: float = 0.0
    ):
        """The first valid configuration, base unchanged, with the TCP moved by one of the
        `offsets` (functions world_T_tcp -> new world_T_tcp), or None; with `room`, its held
        parts also at least that far (m) from the standing robots and resting parts."""
        valid = self.cascade.validity(state, robot, ignore)
        apart = self.cascade.held_room(state, robot, ignore) if room > 0 else None
        for offset in offsets:
            for option in shifted_options(q, offset(world_T_tcp(q))):
                if valid(option) and (apart is None or apart(option) >= room):
                    return option
        return None

    def backed_off(self, state: CellState, robot: int, q: np.ndarray, ignore=()):
        """A valid q with the TCP backed off along its approach (z) axis, base unchanged."""
        d = self.p.approach_m
        offsets = [
            (lambda t, s=s: t @ Pose((0.0, 0.0, -s))) for s in (d, 0.6 * d, 0.3 * d, 1.5 * d)
        ]
        return self.clear_pose(state, robot, q, offsets, ignore)

    def base_backed(self, state: CellState, robot: int, pre: np.ndarray) -> np.ndarray | None:
        """When the pre-grasp `pre` leaves the open fingers within `near_clearance_m` of
        something (they still straddle a plate gripped deep on its edge, the arm unable to back
        off further) and the approach is horizontal: `pre` with the base backed away along the
        approach, the arm unchanged, clear of it; else None. The planner finds no way into such
        a narrow pre-grasp; from the backed pose it is a straight base move."""
        if self.clearance is None or self.room(state, robot, pre) >= self.p.near_clearance_m:
            return None
        z = world_T_tcp(pre).rotation[:, 2]
        if abs(float(z[2])) > 0.3:
            return None
        back = z[:2] / float(np.linalg.norm(z[:2]))
        valid = self.cascade.validity(state, robot)
        for s in (0.05, 0.1, 0.15):
            option = np.r_[pre[:2] - s * back, pre[2:]]
            if valid(option) and self.room(state, robot, option) >= self.p.near_clearance_m:
                return option
        return None

    def lift_path(self, state: CellState, robot: int, q: np.ndarray) -> np.ndarray | None:
        """Waypoints lifting the just-grasped part with the arm, base unchanged: straight up by
        `unstick_m` (off its floor contact, unchecked), then on a checked straight TCP line up
        and out, away from the chassis, so that a part lying partly under the chassis front
        (a flat plate picked near its far edge) comes out from under it; None if no line is
        valid. When none is (the part lies so far under the chassis that it cannot rise within
        the arm's reach), see `slide_out_path`."""
        d = self.p.approach_m
        tcp = world_T_tcp(q)
        out = tcp.pos[:2] - q[:2]
        out = out / max(float(np.linalg.norm(out)), 1e-9)
        valid = self.cascade.validity(state, robot)
        unstuck = shifted_options(q, Pose(tcp.pos + (0.0, 0.0, self.p.unstick_m), tcp.quat))
        unstuck = [u for u in unstuck[:1] if valid(u)]
        if not unstuck:
            return None
        first = cartesian_waypoints(q, unstuck[0])
        if first is None:
            return None
        targets = (
            Pose(tcp.pos + np.r_[reach * out, h], tcp.quat)
            for reach in self.p.lift_reach_m
            for h in (d, 1.5 * d, 0.6 * d)
        )
        rest = self._straight_line(unstuck[0], q, targets, valid)
        if rest is not None:
            return np.concatenate([first, rest[1:]])
        slide = self.slide_out_path(unstuck[0], np.r_[out, 0.0], valid)
        return None if slide is None else np.concatenate([first, slide[1:]])

    def slide_out_path(self, q: np.ndarray, out: np.ndarray, valid) -> np.ndarray | None:
        """Waypoints from q (the part just off the floor) sliding the TCP horizontally along
        `out` (a unit 3-vector) in steps of `CARTESIAN_STEP_M`, base unchanged, then up on a
        straight TCP line at the first reach from which one is valid; None when the slide
        meets something or leaves the arm's reach first, out to `slide_out_m`. A panel
        picked by its centre with its near edge under the chassis slides out from under it
        at the unstick height before it rises. Every segment is checked at the fine
        resolution."""
        d = self.p.approach_m
        res = self.p.fine_resolution
        tcp = world_T_tcp(q)
        pieces = [q[None]]
        here = q
        for k in range(1, math.floor(self.p.slide_out_m / CARTESIAN_STEP_M + 1e-9) + 1):
            target = Pose(tcp.pos + k * CARTESIAN_STEP_M * out, tcp.quat)
            options = shifted_options(here, target)
            line = None if not options else cartesian_waypoints(here, options[0])
            leg = None if line is None else polyline_valid(list(line), valid, res)
            if leg is None:
                return None
            pieces.append(leg[1:])
            here = leg[-1]
            ups = (
                Pose(target.pos + (0.0, 0.0, h), tcp.quat) for h in (d, 1.5 * d, 0.6 * d, 0.3 * d)
            )
            rest = self._straight_line(here, here, ups, valid)
            if rest is not None:
                return np.concatenate([*pieces, rest[1:]])
        return None

    def _straight_line(self, start: np.ndarray, near: np.ndarray, targets, valid):
        """Waypoints of the first straight TCP line from configuration `start` to an IK option
        (near `near`, base unchanged) of one of `targets`, in their order, valid throughout at
        the fine resolution; None if there is none."""
        for target in targets:
            for option in shifted_options(near, target):
                if not valid(option):
                    continue
                line = cartesian_waypoints(start, option)
                rest = (
                    None
                    if line is None
                    else polyline_valid(list(line), valid, self.p.fine_resolution)
                )
                if rest is not None:
                    return rest
        return None

    def lift_pose(self, state: CellState, robot: int, q: np.ndarray) -> np.ndarray | None:
        """A valid configuration holding the just-grasped part higher: TCP raised, the base
        unchanged or, when the part would hit the chassis, backed away from it."""
        d = self.p.approach_m
        tcp = world_T_tcp(q)
        away = q[:2] - tcp.pos[:2]
        away = away / max(float(np.linalg.norm(away)), 1e-9)
        valid = self.cascade.validity(state, robot)
        for back in (0.0, 0.05, 0.1, 0.2, 0.3, 0.45):
            base = np.r_[q[:2] + back * away, q[2]]
            for h in (d, 1.5 * d, 0.6 * d, 0.3 * d):
                target = Pose(tcp.pos + (0.0, 0.0, h), tcp.quat)
                for option in nearest_arm_first(ik_for_base(target, base), q):
                    if valid(option):
                        return option
        return None

    def raised_pose(self, state: CellState, robot: int, q: np.ndarray) -> np.ndarray | None:
        """A valid configuration holding what the robot carries `insert_m` (or half that)
        higher, orientation kept, the base unchanged or shifted by up to `raise_base_m` (an arm
        folded over its own base cannot lift the TCP in place); nearest base first. From there
        the assembly comes down into its place, between neighbours a millimetre away."""
        tcp = world_T_tcp(q)
        out = tcp.pos[:2] - q[:2]
        out = out / max(float(np.linalg.norm(out)), 1e-9)
        side = np.array([-out[1], out[0]])
        offsets = sorted(
            {(a, b) for a in self.p.raise_base_m for b in self.p.raise_base_m},
            key=lambda ab: math.hypot(*ab),
        )
        valid = self.cascade.validity(state, robot)
        for h in (self.p.insert_m, 0.5 * self.p.insert_m):
            target = Pose(tcp.pos + (0.0, 0.0, h), tcp.quat)
            for a, b in offsets:
                base = np.r_[q[:2] + a * out + b * side, q[2]]
                for option in nearest_arm_first(ik_for_base(target, base), q):
                    if valid(option):
                        return option
        return None
