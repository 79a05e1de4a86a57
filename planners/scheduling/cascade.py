"""The move cascade: how one robot gets from its configuration to a goal, the others standing.

One robot moves at a time, the others standing still, so a move is valid when the mover
(carrying its assembly rigidly) touches nothing: its validity is a `MotionScene` of the
collision checker. A move is, in order of preference: the straight segment; a base-first or
arm-first dog-leg (the arm tucked at home when nothing is carried); the arm to a travel pose
(tucked, or the start's or the goal's arm) where the robot stands, the base alone planned by
RRT-Connect (a 3-D search), the arm to the goal's where it arrives; RRT-Connect
(planners.motion) in the whole 8-D space within the cell's bounds and the hardware joint
limits. Both searches use `ScheduleParams.motion_planner` (RRT-Connect by default; the
methods keep their names "base-rrt" and "rrt-connect" whichever planner runs). The search
stops after a budget of validity checks, so a schedule does not depend on the machine's speed.
Long free-space moves are planned at a coarse validity resolution first and checked at the
normal one before use. Straight TCP lines (cartesian moves) and unchecked
scripted moves complete the primitives.

Every planned move is timed here: its planning time and validity checks are measured by a
`Watch` and recorded with the move by `add_move`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import (
    HARDWARE_LOWER,
    HARDWARE_UPPER,
    HOME,
    ik_for_base,
    world_T_tcp,
)
from assembly_cell.cell.steps import Move
from assembly_cell.planners.motion.benchmark import MotionProblem
from assembly_cell.planners.motion.clearance import Clearance
from assembly_cell.planners.motion.planning import (
    MotionBounds,
    Resolution,
    TimedPath,
    plan_motion,
    time_parameterize,
    wrap_angle,
)
from assembly_cell.planners.motion.sweep import swept_clear
from assembly_cell.planners.motion.validity import MoverValidity
from assembly_cell.planners.scheduling.easing import eased
from assembly_cell.planners.scheduling.errors import ExcludeKey, MotionPlanningError
from assembly_cell.planners.scheduling.params import ScheduleParams
from assembly_cell.planners.scheduling.results import MoveStat
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Task

CARTESIAN_STEP_M = 0.01
FINE_METHODS = ("cartesian", "scripted", "slide")


@dataclass(frozen=True)
class Watch:
    """Wall-clock planning time (s) and motion validity checks (count) since it started."""

    checker: CollisionChecker
    clock: float
    counter: int

    @classmethod
    def start(cls, checker: CollisionChecker) -> Watch:
        return cls(checker, time.perf_counter(), checker.counts["motion"])

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.clock

    def checks(self) -> int:
        """Motion validity checks since the start."""
        return self.checker.counts["motion"] - self.counter

    def recount(self) -> Watch:
        """The same clock, checks counted from now (those spent setting up left out)."""
        return replace(self, counter=self.checker.counts["motion"])


def toward(start: np.ndarray, goal) -> np.ndarray:
    """`goal` (8-vector) with its yaw taken to within pi of the start's."""
    goal = np.array(goal, dtype=float)
    goal[2] = start[2] + float(wrap_angle(goal[2] - start[2]))
    return goal


def segment(a: np.ndarray, b: np.ndarray, res: Resolution) -> np.ndarray:
    """The straight joint-space segment a -> b (yaw the short way) in steps of `res`."""
    delta = b - a
    delta[2] = float(wrap_angle(delta[2]))
    n = max(
        1,
        math.ceil(
            max(
                np.linalg.norm(delta[:2]) / res.base_m,
                abs(delta[2]) / res.angle_rad,
                np.linalg.norm(delta[3:]) / res.angle_rad,
            )
            - 1e-9
        ),
    )
    return a + np.linspace(0.0, 1.0, n + 1)[:, None] * delta


def polyline_valid(points, valid, res: Resolution) -> np.ndarray | None:
    """The waypoints of the polyline through `points` at `res`, or None if one is invalid."""
    pieces = [points[0][None]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        seg = segment(np.array(a), np.array(b), res)
        if not all(valid(q) for q in seg[1:]):
            return None
        pieces.append(seg[1:])
    return np.concatenate(pieces)


def dog_legs(a: np.ndarray, b: np.ndarray, carrying: bool) -> list[list[np.ndarray]]:
    """The polylines tried first: straight, base first, arm first, tucked (when empty)."""
    legs = [[a, b]]
    base_first = np.r_[b[:3], a[3:]]
    arm_first = np.r_[a[:3], b[3:]]
    legs += [[a, base_first, b], [a, arm_first, b]]
    if not carrying:
        tuck_a, tuck_b = np.r_[a[:3], HOME], np.r_[b[:3], HOME]
        legs.append([a, tuck_a, tuck_b, b])
    return legs


BRANCH_JUMP_RAD = 0.3
"""A straight-line IK path is refused where an arm joint would jump more than this (rad)
between two waypoints: the nearest IK branch is then another branch."""


def arm_change(a: np.ndarray, b: np.ndarray) -> float:
    """The largest arm-joint change (rad) between two configurations."""
    return float(np.max(np.abs(a[3:] - b[3:])))


def nearest_arm_first(options, q: np.ndarray) -> list[np.ndarray]:
    """IK options sorted by `arm_change` from q, nearest first (ties keep their order)."""
    return sorted(options, key=lambda c: arm_change(c, q))


def _nearest_branch(options, prev: np.ndarray) -> np.ndarray | None:
    """The IK option whose arm joints are nearest `prev`'s, or None when there is none or it
    jumps more than `BRANCH_JUMP_RAD`."""
    if not options:
        return None
    best = nearest_arm_first(options, prev)[0]
    return None if arm_change(best, prev) > BRANCH_JUMP_RAD else best


def cartesian_waypoints(start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
    """Joint waypoints (base fixed at goal's) moving the TCP on the straight line from
    start's TCP to goal's, orientation kept: IK every `CARTESIAN_STEP_M`, nearest branch."""
    a, b = world_T_tcp(start), world_T_tcp(goal)
    n = max(2, math.ceil(float(np.linalg.norm(b.pos - a.pos)) / CARTESIAN_STEP_M))
    out = [start]
    for s in np.linspace(0.0, 1.0, n + 1)[1:-1]:
        best = _nearest_branch(
            ik_for_base(Pose(a.pos + s * (b.pos - a.pos), b.quat), goal[:3]), out[-1]
        )
        if best is None:
            return None
        out.append(np.r_[goal[:3], best[3:]])
    out.append(goal)
    return np.array(out)


STILL_TCP_M = 0.001
"""A carrying move whose ends put the TCP within this (m, and `STILL_TCP_RAD`) of one pose is
a move of the base under a still gripper (`still_tcp_waypoints`)."""
STILL_TCP_RAD = 0.005


def still_tcp_waypoints(start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
    """Joint waypoints moving the base on the straight line from start's to goal's while the
    arm keeps the TCP where both put it (IK every `CARTESIAN_STEP_M` of base travel or
    degree of yaw, nearest branch), or None when the ends' TCPs differ or the arm cannot
    follow. A holder rebalancing under the structure it holds between two operations at the
    same place (the stairs) moved its gripper up to 23 mm on the straight joint segment,
    swinging the held staircase's far end by 22 mm past the robots beside it."""
    a, b = world_T_tcp(start), world_T_tcp(goal)
    turn = Pose(np.zeros(3), a.quat).inverse() @ Pose(np.zeros(3), b.quat)
    if (
        float(np.linalg.norm(b.pos - a.pos)) > STILL_TCP_M
        or turn.distance(Pose())[1] > STILL_TCP_RAD
    ):
        return None
    delta = goal[:3] - start[:3]
    delta[2] = float(wrap_angle(delta[2]))
    steps = max(
        float(np.linalg.norm(delta[:2])) / CARTESIAN_STEP_M, abs(delta[2]) / math.radians(1)
    )
    n = max(2, math.ceil(steps))
    out = [start]
    for s in np.linspace(0.0, 1.0, n + 1)[1:-1]:
        base = start[:3] + s * delta
        best = _nearest_branch(ik_for_base(b, base), out[-1])
        if best is None:
            return None
        out.append(np.r_[base, best[3:]])
    if arm_change(goal, out[-1]) > BRANCH_JUMP_RAD:
        return None
    out.append(goal)
    return np.array(out)


class MoveCascade:
    """Plans single moves on a collision checker of the task's world and appends them, timed,
    to a `CellState`. `attempts` counts planning attempts (it seeds RRT-Connect and, unlike
    the state, is never undone)."""

    def __init__(
        self,
        task: Task,
        checker: CollisionChecker,
        params: ScheduleParams,
        clearance: Clearance | None,
        seed: int = 0,
    ):
        self.checker = checker
        self.p = params
        self.clearance = clearance
        self.seed = int(seed)
        self.bounds = MotionBounds.for_cell(task.cell_size, HARDWARE_LOWER, HARDWARE_UPPER)
        self.attempts = 0
        self.problems: list[MotionProblem] | None = None
        """When a list, every sampling-based search is appended to it (`bench motion`)."""

    def watch(self) -> Watch:
        """A watch started now."""
        return Watch.start(self.checker)

    def validity(self, state: CellState, robot: int, ignore=(), ends=()) -> MoverValidity:
        """Validity of the mover's configurations; with `ends`, also clearance from the standing
        robots and resting parts: `clearance_m` in general, within `near_end_m` of an end's base
        position `near_clearance_m` or, where an end itself stands closer, that end's
        clearance less a millimetre (operation configurations may stand close)."""
        others = state.others(robot)
        poses = {n: p for n, p in state.part_poses(exclude_robot=robot).items() if n not in ignore}
        held = state.held.get(robot, {})
        if self.clearance is None or not ends:
            valid = MoverValidity(self.checker.motion_scene(others, poses, held))
        else:
            far = self.p.clearance_m
            scene = self.checker.motion_scene(others, poses, held, margin=far)
            near = self.p.near_end_m**2
            ends_xy = [np.asarray(e[:2], dtype=float) for e in ends]
            at_ends = min(scene.clearance(e) for e in ends)
            near_c = max(0.0, min(self.p.near_clearance_m, at_ends - 0.001))
            far_c = max(near_c, far - 1e-9)

            def need(q) -> float:
                d2 = min(float((q[0] - e[0]) ** 2 + (q[1] - e[1]) ** 2) for e in ends_xy)
                return near_c if d2 < near else far_c

            valid = MoverValidity(scene, need)
        for q in ends:
            valid.fix_arm(q)
        return valid

    def held_room(self, state: CellState, robot: int, ignore=()):
        """q -> the distance (m) of the mover's held parts from the standing robots and
        resting parts, capped at `clearance_m` (cell.motion_scene.MotionScene.held_room);
        None with clearance off."""
        if self.clearance is None:
            return None
        poses = {n: p for n, p in state.part_poses(exclude_robot=robot).items() if n not in ignore}
        scene = self.checker.motion_scene(
            state.others(robot), poses, state.held.get(robot, {}), margin=self.p.clearance_m
        )
        return scene.held_room

    def plan(
        self,
        state: CellState,
        robot: int,
        goal,
        name: str,
        ignore=(),
        exclude: ExcludeKey | None = None,
        fine: bool = False,
    ) -> None:
        """Append a move of `robot` to `goal` (8-vector) found by the cascade, or raise
        `MotionPlanningError` (naming `exclude`) when even RRT-Connect finds no path."""
        watch = self.watch()
        self.attempts += 1
        start = state.q[robot].copy()
        goal = toward(start, goal)
        valid = self.validity(state, robot, ignore, ends=(start, goal))
        res = self.p.fine_resolution if fine else self.p.resolution
        carrying = robot in state.held
        waypoints, method = None, "straight"
        watch = watch.recount()
        if carrying:
            still = still_tcp_waypoints(start, goal)
            if still is not None:
                waypoints = self._swept(polyline_valid(list(still), valid, res), valid)
                method = "still-tcp"
        for k, legs in enumerate([] if waypoints is not None else dog_legs(start, goal, carrying)):
            waypoints = self._swept(polyline_valid(legs, valid, res), valid)
            if waypoints is not None:
                method = "straight" if k == 0 else "dog-leg"
                break
        if waypoints is None:
            path = self._base_legs(state, start, goal, valid, res, carrying, name)
            waypoints, method = self._swept(path, valid), "base-rrt"
        if waypoints is None:
            for r in (res, self.p.fine_resolution):
                path = self._rrt(state, robot, start, goal, valid, r, name, ignore, exclude)
                waypoints, method = self._swept(path, valid), "rrt-connect"
                if waypoints is not None:
                    break
        if waypoints is None:
            raise MotionPlanningError(
                f"no path for move '{name}' (robot {robot}): every path found passes through "
                "something between its checks",
                name,
                exclude,
            )
        self.add_timed(state, robot, waypoints, name, method, watch)

    @staticmethod
    def _swept(waypoints, valid: MoverValidity):
        """`waypoints` when the motion between them keeps clear (planners.motion.sweep), else
        None (also for None)."""
        if waypoints is None or not swept_clear(waypoints, valid.scene, valid):
            return None
        return waypoints

    def _base_legs(
        self, state, start, goal, valid, res, carrying: bool, name: str = ""
    ) -> np.ndarray | None:
        """Arm to a travel pose where the robot stands, the base alone by RRT-Connect (a 3-D
        search, much faster than the 8-D one), arm to the goal's where it arrives; None when no
        travel pose works. Travel poses: the arm tucked at home (not when carrying), then the
        start's arm, then the goal's."""
        arms = [start[3:], goal[3:]] if carrying else [HOME, start[3:], goal[3:]]
        tried: list[np.ndarray] = []
        for arm in arms:
            if any(np.allclose(arm, t) for t in tried):
                continue
            tried.append(arm)
            a, b = np.r_[start[:3], arm], np.r_[goal[:3], arm]
            first = polyline_valid([start, a], valid, res)
            last = None if first is None else polyline_valid([b, goal], valid, res)
            if last is None:
                continue
            valid.fix_arm(a)
            bounds = self.bounds.with_arm_fixed(arm)
            middle, _ = self._rrt_path(
                state,
                a,
                b,
                valid,
                res,
                bounds,
                self.p.base_rrt_time_s,
                self.p.base_rrt_checks,
                f"{name} (base)",
            )
            if middle is None:
                continue
            last[:, 2] += middle[-1, 2] - last[0, 2]
            return np.concatenate([first, middle[1:], last[1:]])
        return None

    def _rrt_path(
        self, state, start, goal, valid, res, bounds, time_limit, max_checks, name: str = ""
    ):
        """RRT-Connect waypoints from start to goal at resolution `res` within `bounds`, or
        None, and the failure's reason. A long move is planned at the coarse resolution first
        (fewer checks per edge) and kept when its path, checked again at `res`, is valid;
        otherwise it is planned at `res`."""
        q0 = np.clip(start, bounds.low, bounds.high)
        q1 = np.clip(goal, bounds.low, bounds.high)
        q0[2], q1[2] = wrap_angle(start[2]), wrap_angle(goal[2])
        seed = (self.seed + state.moves + 7919 * (self.attempts - 1)) % (2**32 - 2)
        coarse = self.p.coarse_resolution
        long = float(np.linalg.norm(goal[:2] - start[:2])) >= self.p.coarse_min_m
        tries = [coarse, res] if coarse is not None and long and res is self.p.resolution else [res]
        result = None
        for k, r in enumerate(tries):
            if self.problems is not None:
                self.problems.append(MotionProblem(name, q0, q1, valid, bounds, r, max_checks))
            result = plan_motion(
                q0,
                q1,
                valid,
                bounds,
                time_limit=time_limit,
                seed=seed,
                resolution=r,
                try_direct=False,
                max_checks=max_checks,
                planner=self.p.motion_planner,
            )
            if not result.found:
                break
            waypoints = np.array(result.waypoints)
            waypoints[:, 2] += start[2] - waypoints[0, 2]
            waypoints[0] = start
            if k == len(tries) - 1:
                return waypoints, ""
            checked = polyline_valid(list(waypoints), valid, res)
            if checked is not None:
                return checked, ""
        return None, result.reason

    def _rrt(self, state, robot, start, goal, valid, res, name, ignore, exclude) -> np.ndarray:
        """RRT-Connect waypoints in the robot's whole space (see `_rrt_path`), or raise."""
        waypoints, reason = self._rrt_path(
            state,
            start,
            goal,
            valid,
            res,
            self.bounds,
            self.p.rrt_time_s,
            self.p.rrt_checks,
            name,
        )
        if waypoints is not None:
            return waypoints
        raise MotionPlanningError(
            f"no path for move '{name}' (robot {robot}): {reason}"
            + self._explain(state, robot, ignore, start, goal),
            name,
            exclude,
        )

    def _explain(self, state: CellState, robot: int, ignore, start, goal) -> str:
        """What the mover touches at the start and at the goal, for the error message."""
        poses = {n: p for n, p in state.part_poses(exclude_robot=robot).items() if n not in ignore}
        scene = self.checker.motion_scene(state.others(robot), poses, state.held.get(robot, {}))
        notes = []
        for what, q in (("start", start), ("goal", goal)):
            hits = scene.explain(q)
            if hits:
                shown = ", ".join(f"{a} - {b}" for a, b in hits[:3])
                notes.append(f"at the {what}: {shown}")
        return f" ({'; '.join(notes)})" if notes else ""

    def scripted_move(self, state: CellState, robot: int, goal, name: str) -> None:
        """A straight move not checked (the reverse of a checked approach)."""
        start = state.q[robot].copy()
        waypoints = segment(start, toward(start, goal), self.p.fine_resolution)
        self.add_move(state, robot, waypoints, name, "scripted", 0.0, 0)

    def cartesian_move(self, state: CellState, robot: int, goal, name: str, ignore=()) -> bool:
        """Append a checked straight TCP line to goal (base unchanged); whether one was valid
        (nothing appended when not)."""
        watch = self.watch()
        start = state.q[robot].copy()
        points = cartesian_waypoints(start, toward(start, goal))
        if points is None:
            return False
        watch = watch.recount()
        valid = self.validity(state, robot, ignore)
        waypoints = polyline_valid(list(points), valid, self.p.fine_resolution)
        if waypoints is None:
            return False
        self.add_timed(state, robot, waypoints, name, "cartesian", watch)
        return True

    def unchecked_tcp_move(self, state: CellState, robot: int, goal, name: str) -> None:
        """A straight TCP line to goal not checked (the reverse of a checked approach); a
        straight joint move where the line has no IK."""
        start = state.q[robot].copy()
        goal = toward(start, goal)
        points = cartesian_waypoints(start, goal)
        if points is not None:
            self.add_move(state, robot, points, name, "scripted", 0.0, 0)
        else:
            self.scripted_move(state, robot, goal, name)

    def add_timed(self, state, robot, waypoints, name, method, watch: Watch) -> None:
        """`add_move` with the planning time and validity checks measured by `watch`."""
        self.add_move(state, robot, waypoints, name, method, watch.elapsed(), watch.checks())

    def add_move(self, state, robot, waypoints, name, method, planning_s, checks) -> None:
        """Time `waypoints` (fine methods slower, eased at both ends) and append the move with
        its planning time (s) and validity checks."""
        s = self.p.speed_scale * (self.p.fine_speed if method in FINE_METHODS else 1.0)
        path: TimedPath = time_parameterize(
            waypoints,
            joint_velocity=self.p.joint_velocity * s,
            base_speed=self.p.base_speed * s,
            base_yaw_rate=self.p.base_yaw_rate * s,
        )
        path = eased(path, self.p.ease_s)
        move = Move(robot, path, name, self.p.settle_s)
        stat = MoveStat(name, method, planning_s, checks, path.duration)
        state.add_move(move, stat, waypoints[-1])
