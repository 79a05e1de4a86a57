"""Parking, waiting and backing out: where released robots go, and robots that wait in the way.

A released robot parks at its parking spot or, when it cannot get there, at the nearest other
free spot; failing that it waits where it is (stranded), and moves away (to a spot) only when
it blocks a later move. A robot that let go inside the structure and cannot fold its arm there
first backs out on a straight base line.
"""

from __future__ import annotations

import math

import numpy as np

from assembly_cell.cell.kinematics import HOME, world_T_tcp
from assembly_cell.planners.motion.planning import wrap_angle
from assembly_cell.planners.scheduling.cascade import MoveCascade, polyline_valid
from assembly_cell.planners.scheduling.errors import ExcludeKey, MotionPlanningError
from assembly_cell.planners.scheduling.nearby import NearbyPoses
from assembly_cell.planners.scheduling.params import ScheduleParams
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.poses import Pose


def part_axes(pose: Pose) -> list[np.ndarray]:
    """The axes of `pose` (all three) that lie within 60 degrees of horizontal, as their
    horizontal directions (unit 2-vectors): the ways a part slides out along itself. A part
    standing on its edge (a bracket whose z axis is horizontal) has its z axis among them."""
    out = []
    for axis in pose.rotation.T:
        flat = np.asarray(axis[:2], dtype=float)
        norm = float(np.linalg.norm(flat))
        if norm > 0.5:
            out.append(flat / norm)
    return out


class Parking:
    """Moves that keep the cell clear: park, wait, back out, and every planned move that may
    first have to send waiting robots away. `spots` are the parking configurations (robots x 8,
    robot r's own spot is row r)."""

    def __init__(
        self,
        cascade: MoveCascade,
        nearby: NearbyPoses,
        spots: np.ndarray,
        params: ScheduleParams | None = None,
    ):
        self.cascade = cascade
        self.nearby = nearby
        self.spots = np.asarray(spots, dtype=float)
        self.p = params or cascade.p

    def plan_move(
        self,
        state: CellState,
        robot: int,
        goal,
        name: str,
        *,
        ignore=(),
        exclude: ExcludeKey | None = None,
        fine: bool = False,
    ) -> None:
        """Append a move of `robot` to `goal` (8-vector) and update the state, or raise.

        When no path is found and robots wait in place (stranded), they are parked first and the
        move is planned again; a stranded robot that cannot leave raises its own park's error."""
        stuck = state.stranded.pop(robot, None)
        state.spot_of.pop(robot, None)
        try:
            self.cascade.plan(state, robot, goal, name, ignore, exclude, fine)
        except MotionPlanningError as exc:
            if stuck is not None:
                raise MotionPlanningError(
                    f"{exc}; robot {robot} waited there since '{stuck[0]}' found no path",
                    stuck[0],
                    stuck[1],
                ) from exc
            if not state.stranded:
                raise
            for other in sorted(state.stranded):
                park_name, park_exclude = state.stranded[other]
                if not self._park_somewhere(state, other, park_name):
                    raise MotionPlanningError(
                        f"no path for move '{park_name}' (robot {other} waits where it blocks "
                        f"'{name}'): {exc}",
                        park_name,
                        park_exclude,
                    ) from exc
                del state.stranded[other]
            self.cascade.plan(state, robot, goal, name, ignore, exclude, fine)

    def park(self, state: CellState, robot: int, name: str, exclude=None) -> None:
        """Park at the robot's spot or another free one; else wait in place (stranded) until
        it is in the way of a later move."""
        state.stranded.pop(robot, None)
        state.spot_of.pop(robot, None)
        if not self._park_somewhere(state, robot, name):
            state.stranded[robot] = (name, exclude)
            state.waits.append(name)

    def free_spots(self, state: CellState, robot: int) -> list[int]:
        """Parking spots nobody is parked at: the robot's own first, then nearest first."""
        taken = {s for r, s in state.spot_of.items() if r != robot}
        spots = [s for s in range(len(self.spots)) if s not in taken]
        here = state.q[robot][:2]
        return sorted(
            spots,
            key=lambda s: (s != robot, float(np.hypot(*(self.spots[s, :2] - here)))),
        )

    def _park_somewhere(self, state: CellState, robot: int, name: str) -> bool:
        """Move `robot` to one of the first `park_spots` free spots; whether it got to one.
        A carrying robot keeps its arm as it is, an empty one tucks it at home (backing out
        first where it cannot, see `back_out`)."""
        carrying = robot in state.held
        self.back_out(state, robot, f"{name}: back out")
        for spot in self.free_spots(state, robot)[: self.p.park_spots]:
            goal = self.spots[spot].copy()
            if carrying:
                goal[3:] = state.q[robot][3:]
            try:
                self.cascade.plan(state, robot, goal, name)
            except MotionPlanningError:
                continue
            state.spot_of[robot] = spot
            return True
        return False

    def can_tuck(self, state: CellState, robot: int, q: np.ndarray) -> bool:
        """Whether the arm can fold to home at q's base on a straight joint move, with the
        folded robot `clearance_m` clear of the standing robots and resting parts."""
        tucked = np.r_[q[:3], HOME]
        valid = self.cascade.validity(state, robot)
        if polyline_valid([q, tucked], valid, self.p.resolution) is None:
            return False
        return self.nearby.roomy(state, robot, tucked)

    def back_out(self, state: CellState, robot: int, name: str) -> bool:
        """Whether an empty robot can tuck its arm, after driving out if need be: one that let
        go inside a structure (chassis under the assembly, arm folded over it: the trap of the
        paper's section 7) first drives straight out, arm and yaw unchanged, to the nearest
        place where it can tuck (see `way_out`); the directions away from the part it let go
        of are tried first. False (and no move) when no straight way out is found: it is
        trapped, for now. A carrying robot is never trapped."""
        watch = self.cascade.watch()
        q = state.q[robot].copy()
        if robot in state.held or self.can_tuck(state, robot, q):
            return True
        near = state.released_pose.get(robot, world_T_tcp(q))
        path = self.way_out(state, robot, q, near, lambda g: self.can_tuck(state, robot, g))
        if path is None:
            return False
        self.cascade.add_timed(state, robot, path, name, "slide", watch)
        return True

    def way_out(
        self, state: CellState, robot: int, q: np.ndarray, near: Pose, out
    ) -> np.ndarray | None:
        """Waypoints of the first straight base line from q (arm and yaw unchanged, every state
        valid) to the nearest place where `out(q')` holds, out to `back_out_m`; None when there
        is none. Directions: first the horizontal axes of the part pose `near`, both ways (a
        plate slides out of its row along them, a bracket out of its corner, with a millimetre
        to spare), then `back_out_directions` around;
        those away from `near` first."""
        away = q[:2] - near.pos[:2]
        heading = math.atan2(away[1], away[0]) if np.linalg.norm(away) > 1e-6 else q[2]
        n = self.p.back_out_directions
        fan = [heading + 2 * math.pi * k / n for k in range(n)]
        along = [math.atan2(*(sign * a)[::-1]) for a in part_axes(near) for sign in (1.0, -1.0)]
        angles = sorted(along, key=lambda a: abs(wrap_angle(a - heading)))
        angles += sorted(fan, key=lambda a: abs(wrap_angle(a - heading)))
        valid = self.cascade.validity(state, robot)
        res = self.p.fine_resolution
        for angle in angles:
            d = np.array([math.cos(angle), math.sin(angle)])
            path = [q]
            for s in self.p.back_out_m:
                goal = np.r_[q[:2] + s * d, q[2:]]
                if not self.cascade.bounds.contains(goal):
                    break
                leg = polyline_valid([path[-1], goal], valid, res)
                if leg is None:
                    break
                path.extend(leg[1:])
                if out(goal):
                    return np.array(path)
        return None
