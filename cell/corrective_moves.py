"""The executor's corrective moves: it senses poses (as the paper's motion-capture system did)
and corrects approaches and insertions instead of trusting the plan blindly.

A mixin of the physics runner (`cell.physics._Runner`): the runner's state (model, data, the
world's indices, the parameters, the noise, the corrections made) is its own.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np

from assembly_cell.cell.correction import (
    ARM_ONLY_WEIGHTS,
    MAX_CORRECTION_M,
    Line,
    sensed,
    shifted,
)
from assembly_cell.cell.mates import holding, mate_target, settled_mate
from assembly_cell.cell.noise import base_error
from assembly_cell.cell.steps import Give, Grip, Move, Parallel, Step
from assembly_cell.cell.world import CONFIG_DIM, part_pose
from assembly_cell.scenarios.poses import Pose

TOUCH_UP_M = 0.0015
"""A joined part this far (m) from its goal relative to its mate, sensed after the insertion,
is touched up by a short corrective move: above the noise of two sensed poses (the default
0.5 mm per axis gives about 1.2 mm rms), well below the fasten's 5 mm."""
TOUCH_UP_S = 0.5
"""Duration (s) of a touch-up move (a millimetre in half a second: slow enough not to swing
the held assembly)."""
TOUCH_UP_SETTLE_S = 0.5
"""Simulated time (s) the held assembly settles after a touch-up, before it is sensed again."""
TOUCH_UPS = 3
"""Most touch-ups (count) after one insertion."""
TOUCH_UP_CLEARANCE_M = 0.001
"""A touch-up is checked for robot contacts carried this much (m) further than it moves the
gripper: room for the sensing noise of the two robots' bases."""
BASE_MARKER_SPREAD_M = 0.4
"""Distance (m) between the motion-capture markers on a base: the chassis is 0.58 by 0.38 m,
so markers at its corners are about 0.4 m apart or more; half a millimetre of marker noise
over them turns the sensed base by about 0.07 degrees."""
KEEP_CLEAR_M = 0.002
"""An aimed insertion (a move aimed at its mate, a way in, a touch-up) keeps its robot, as the
executor believes it stands, this far (m) from the other robots where they stand: the plans
leave 3 mm between arms, and the belief of its own base and the sensed neighbour are each about
half a millimetre off (the palms of simple-chair's seat and fastener2 holders, 3.3 mm apart in
the plan, met when the fastener's aim drew its palm 2.4 mm towards the seat holder's)."""
MAX_TRADE_M = 0.0025
"""The most (m) an aimed insertion's gripper goal is moved off its aim, away from a neighbour,
to keep `KEEP_CLEAR_M`: half the fasten's 5 mm tolerance, the other half left for the errors
the aim does not see."""
TRADE_STEPS = 4
"""Most re-solutions (count) of the IK while an aim is traded for clearance: each moves the
goal by the clearance missing at the nearest pair of geoms."""
TRADE_STEP_MIN_M = 1e-6
"""A trade step moving the goal less than this (m) is not made: the cap is reached."""
COMPENSATION_CHECKS = 12
"""Configurations (count, evenly in time, both ends included) along a move at which the
base compensation is checked for robot contacts: the moves are the plan's, so only the
compensation's few millimetres are new."""


AIMED = frozenset({"mate", "way in", "touch-up", "pre-insert"})
"""Kinds of correction that aim a held part at its mate next to the robots it joins."""


class CorrectiveMoves:
    """Sensing, goal corrections, insertions aimed at their mates, touch-ups, base tracking."""

    def _sense(self, part: str) -> Pose:
        return sensed(
            part_pose(self.w, part),
            self.rng,
            self.p.sensor_noise_m,
            math.radians(self.p.sensor_noise_deg),
        )

    def _corrected(self, move: Move, upcoming: Step | None) -> Move:
        """The move, its goal corrected from a sensed pose when it is the approach of a grasp
        (the planned grasp put on the part where it really is) or brings a held assembly to an
        operation (a "brings" or "(insert)" move: the held part, as it really sits in the
        fingers, put where the plan wanted it). Every move of a robot starts from where its
        last correction left it, so the commands never jump."""
        if self.ik is None or move.path.duration <= 0:
            return move
        robot, q_end = move.robot, np.asarray(move.path.sample(move.path.duration))
        start = self.offset.pop(robot, None)
        dq = self._correction(move, upcoming, q_end, start)
        if dq is None and start is None:
            return move
        end = np.zeros(CONFIG_DIM) if dq is None else dq
        path = shifted(move.path, end, start)
        if path is None:
            return move
        if dq is not None:
            self.offset[robot] = dq
        return replace(move, path=path)

    def _correction(self, move: Move, upcoming: Step | None, q_end: np.ndarray, start):
        """The configuration change (8) that corrects the move's goal, or None."""
        robot = move.robot
        target = None
        if isinstance(upcoming, Grip) and upcoming.robot == robot and upcoming.gripper_T_part:
            target = self._sense(upcoming.part) @ upcoming.gripper_T_part.inverse()
            kind = "grasp"
        elif isinstance(upcoming, Give) and upcoming.taker == robot and upcoming.gripper_T_part:
            target = self._sense(upcoming.taker_part) @ upcoming.gripper_T_part.inverse()
            kind = "grasp"
        elif robot in self.planned_grasp and (" brings " in move.name or "(insert)" in move.name):
            q_now = np.asarray(move.path.sample(0.0)) + (0.0 if start is None else start)
            slide = self._slide_after(move)
            if slide is not None:
                return self._way_in(move, q_now, slide)
            if "(pre-insert)" in move.name:
                target, kind = self._pre_insert_target(move, q_now, q_end), "pre-insert"
            else:
                target, kind = self._mate_target(move, q_now), "mate"
            if target is None:
                part, planned = self.planned_grasp[robot]
                mujoco.mj_kinematics(self.m, self.d)
                gripper = Pose(self.d.xpos[self.gripper[robot]], self.d.xquat[self.gripper[robot]])
                actual = gripper.inverse() @ self._sense(part)
                target = self.ik.gripper_pose(robot, q_end) @ planned @ actual.inverse()
                kind = "insert"
        if target is None:
            return None
        return self._solve(robot, q_end, target, kind)

    def _solve(self, robot: int, q_end: np.ndarray, target: Pose, kind: str, clear=False):
        """q - q_end for the configuration near q_end whose gripper is at target, or None;
        with `clear` also None where that configuration, as the executor believes it (its
        sensed base and arm offset) and carried `TOUCH_UP_CLEARANCE_M` further on, would touch
        a robot as they stand now."""
        shift = float(np.linalg.norm(target.pos - self.ik.gripper_pose(robot, q_end).pos))
        if shift > MAX_CORRECTION_M:
            return None
        q = self.ik.solve(robot, q_end, target)
        if q is None:
            return None
        believed = self.base_believed.get(robot, np.zeros(CONFIG_DIM))
        if kind in AIMED:
            q = self._keep_clear(robot, q, target, believed)
        beyond = (q - q_end) * (1.0 + TOUCH_UP_CLEARANCE_M / max(shift, 1e-9))
        if clear and self.ik.touches_robots(robot, q_end + beyond + believed):
            return None
        self.corrections.append((robot, kind, shift))
        return q - q_end

    def _keep_clear(self, robot: int, q: np.ndarray, target: Pose, believed: np.ndarray):
        """The aimed configuration q, or, where the robot there (as believed: plus `believed`)
        would come within `KEEP_CLEAR_M` of another robot as it stands now, the configuration
        whose gripper goal is moved off `target` away from that robot by the clearance missing
        (re-solved up to `TRADE_STEPS` times, the goal never more than `MAX_TRADE_M` off): aim
        traded for clearance while the misalignment it costs stays inside the fasten's
        tolerance. The trade is recorded as a "clearance" correction (how far the goal moved)."""
        goal = target
        for _ in range(TRADE_STEPS):
            dist, away = self.ik.clearance(robot, q + believed, KEEP_CLEAR_M)
            if dist >= KEEP_CLEAR_M:
                break
            pos = goal.pos + away * (KEEP_CLEAR_M - dist)
            off = pos - target.pos
            if np.linalg.norm(off) > MAX_TRADE_M:
                pos = target.pos + off * (MAX_TRADE_M / np.linalg.norm(off))
            if np.linalg.norm(pos - goal.pos) < TRADE_STEP_MIN_M:
                break
            moved = self.ik.solve(robot, q, Pose(pos, goal.quat))
            if moved is None:
                break
            goal, q = Pose(pos, goal.quat), moved
        if goal is not target:
            self.corrections.append(
                (robot, "clearance", float(np.linalg.norm(goal.pos - target.pos)))
            )
        return q

    def _slide_after(self, move: Move) -> Move | None:
        """The robot's slide in that follows this move in the next step, if there is one."""
        if self.current + 1 >= len(self.steps_list):
            return None
        step = self.steps_list[self.current + 1]
        for mv in step.moves if isinstance(step, Parallel) else (step,):
            if isinstance(mv, Move) and mv.robot == move.robot and "(slide in)" in mv.name:
                return mv
        return None

    def _way_in(self, move: Move, q_now: np.ndarray, slide: Move):
        """The correction of a move to the way in of a slide in: the one that aims the slide's
        end at its mate, made already here, so that the slide in runs straight along the
        corrected line instead of sweeping the correction in sideways next to the robots it
        slides past (its own correction then adds only what fresh sensing changes)."""
        robot = move.robot
        found = settled_mate(self.steps_list, self.current, robot, *holding(self.w, robot))
        if found is None:
            return None
        target = self._aim_target(robot, q_now, *found)[0]
        return self._solve(
            robot, np.asarray(slide.path.sample(slide.path.duration)), target, "way in"
        )

    def _mate_target(self, move: Move, q_now: np.ndarray) -> Pose | None:
        """For a move that ends an insertion (not a pre-insert) whose joint's mate stays put
        until the fasten: the gripper goal putting the joined part, as it sits relative to the
        commanded gripper now (grasp error and sag included), at the goal pose relative to the
        mate's sensed pose. The aim is kept for the touch-up after the move."""
        if "(pre-insert)" in move.name or not self.steps_list:
            return None
        robot = move.robot
        found = settled_mate(self.steps_list, self.current, robot, *holding(self.w, robot))
        if found is None:
            return None
        self.aim[robot] = found
        return self._aim_target(robot, q_now, *found)[0]

    def _pre_insert_target(self, move: Move, q_now: np.ndarray, q_end: np.ndarray):
        """For a pre-insert followed by the robot's insertion whose mate then stays put: the
        gripper goal putting the joined part at the plan's pre-insert offset from its goal
        relative to the mate, where the mate will stand when this step ends (`_mate_after`).
        The plans slide new plates past the held structure's edges with 1 mm gaps, so a
        pre-insert aimed at the planned world pose meets a held structure that bends by more
        (stairs-9: tread7 2.4 mm off, its riser8 pushed it and rolled the holder's wrist)."""
        robot = move.robot
        found = self._next_insert(robot)
        if found is None:
            return None
        k, insert = found
        mate = settled_mate(self.steps_list, k, robot, *holding(self.w, robot))
        if mate is None:
            return None
        joined, mate_part = mate
        world_T_mate = self._mate_after(mate_part)
        mate_T_joined = self._mate_T_joined(joined, mate_part)
        gripper_T_joined = self.ik.gripper_pose(robot, q_now).inverse() @ self._sense(joined)
        aimed_end = mate_target(world_T_mate, mate_T_joined, gripper_T_joined)
        q_insert = np.asarray(insert.path.sample(insert.path.duration))
        planned_end = self.ik.gripper_pose(robot, q_insert)
        approach = self.ik.gripper_pose(robot, q_end) @ planned_end.inverse()
        return approach @ aimed_end

    def _next_insert(self, robot: int):
        """(step index, move) of the robot's next move after the current step, if it is an
        insertion; else None."""
        for k in range(self.current + 1, len(self.steps_list)):
            step = self.steps_list[k]
            for mv in step.moves if isinstance(step, Parallel) else (step,):
                if isinstance(mv, Move) and mv.robot == robot:
                    return (k, mv) if "(insert)" in mv.name else None
        return None

    def _mate_T_joined(self, joined: str, mate: str) -> Pose:
        """The goal pose of `joined` relative to `mate` (their goal joint's weld)."""
        eq = self.joint_of_pair[frozenset((joined, mate))]
        relpose = Pose(self.m.eq_data[eq, 3:6], self.m.eq_data[eq, 6:10])
        first = self.names[int(np.flatnonzero(self.part_body == self.m.eq_obj1id[eq])[0])]
        return relpose if first == mate else relpose.inverse()

    def _mate_after(self, mate: str) -> Pose:
        """Where the sensed mate will stand when the current step ends: as sensed, or, when a
        robot holding it moves in this step, carried with that robot's gripper from where it
        is now to the move's commanded end (its correction included: the runner corrects
        pre-inserts last; the held structure keeps its bend relative to the gripper)."""
        step = self.steps_list[self.current]
        moves = step.moves if isinstance(step, Parallel) else (step,)
        _, holders = holding(self.w, -1)  # no robot -1: only who holds each part
        world_T_mate = self._sense(mate)
        for mv in moves:
            if not isinstance(mv, Move) or mv.robot not in holders.get(mate, frozenset()):
                continue
            q = np.asarray(mv.path.sample(mv.path.duration)) + self.offset.get(mv.robot, 0.0)
            mujoco.mj_kinematics(self.m, self.d)
            g = self.gripper[mv.robot]
            now = Pose(self.d.xpos[g], self.d.xquat[g])
            return self.ik.gripper_pose(mv.robot, q) @ now.inverse() @ world_T_mate
        return world_T_mate

    def _aim_target(self, robot: int, q_now: np.ndarray, joined: str, mate: str):
        """The gripper goal aiming `joined` at `mate` (see _mate_target), and how far (m) the
        joined part is sensed from that goal now."""
        mate_T_joined = self._mate_T_joined(joined, mate)
        world_T_joined, world_T_mate = self._sense(joined), self._sense(mate)
        gripper_T_joined = self.ik.gripper_pose(robot, q_now).inverse() @ world_T_joined
        off_m = float(world_T_joined.distance(world_T_mate @ mate_T_joined)[0])
        return mate_target(world_T_mate, mate_T_joined, gripper_T_joined), off_m

    def _moved(self, moves) -> None:
        """Note where each move left its robot commanded, then touch up aimed insertions."""
        for mv in moves:
            self._last[mv.robot] = np.asarray(mv.path.sample(mv.path.duration), dtype=float)
        if self.aim:
            self._touch_up(moves)

    def _touch_up(self, moves) -> None:
        """After insertions aimed at a mate: sense again and, while the joined part is more
        than `TOUCH_UP_M` from its goal relative to the mate, a short corrective move
        (`TOUCH_UP_S`, then a settle), at most `TOUCH_UPS` times. A touch-up that would put
        the robot against another one (a palm 3 mm beside a neighbour's, as planned, creeping
        into it a millimetre per touch-up) is not made: the fasten's tolerance takes the rest."""
        aimed = [mv.robot for mv in moves if mv.robot in self.aim]
        for _ in range(TOUCH_UPS):
            tracks = []
            for robot in aimed:
                q_now = np.asarray(self._last[robot], dtype=float)
                mujoco.mj_kinematics(self.m, self.d)
                target, off_m = self._aim_target(robot, q_now, *self.aim[robot])
                if off_m < TOUCH_UP_M:
                    continue
                dq = self._solve(robot, q_now, target, "touch-up", clear=True)
                if dq is None:
                    continue
                path = Line.between(q_now, q_now + dq, TOUCH_UP_S)
                self._last[robot] = q_now + dq
                self.offset[robot] = self.offset.get(robot, np.zeros(CONFIG_DIM)) + dq
                tracks.append((robot, self._tracked(robot, path, drives=False)))
            if not tracks:
                break
            self.advance(TOUCH_UP_S + TOUCH_UP_SETTLE_S, tracks)
        for robot in aimed:
            self.aim.pop(robot, None)

    def _tracked(self, robot: int, path, drives: bool = True):
        """The path the robot really follows: the commanded one with its base's tracking
        error, drawn anew (`base_noise_m`, `_deg`) for a move that drives the base, blended in
        over the move from the last one, and kept while the base stands (a touch-up,
        `drives=False`, or an arm-only move). The executor does not know the error; with
        `compensate_base` motion capture tracks the base (`_sense_base`) and the arm makes up
        for the deviation it sees (`_compensation`) as the deviation builds up over the move:
        both are blended in together, as a controller reading the base's pose every frame
        would do."""
        if self.p.base_noise_m <= 0 and self.p.base_noise_deg <= 0:
            return path
        before = self.base_error.get(robot, np.zeros(CONFIG_DIM))
        error = np.r_[before[:3], np.zeros(CONFIG_DIM - 3)]
        base = np.asarray(path.sample(path.duration))[:3] - np.asarray(path.sample(0.0))[:3]
        if drives and np.abs(base).max() > 1e-6:
            error = base_error(self.base_rng, self.p.base_noise_m, self.p.base_noise_deg)
            self.base_seen.pop(robot, None)
        after = error
        if self.p.compensate_base and self.ik is not None:
            if robot not in self.base_seen:
                self.base_seen[robot] = self._sense_base(error)
            seen = np.r_[self.base_seen[robot], np.zeros(CONFIG_DIM - 3)]
            believed = self.base_believed.get(robot, np.zeros(CONFIG_DIM))
            arm = self._compensation(robot, path, seen, believed)
            after = error + arm
            self.base_believed[robot] = seen + arm
        out = shifted(path, after, before)
        if out is None:
            return path
        self.base_error[robot] = after
        return out

    def _sense_base(self, error: np.ndarray) -> np.ndarray:
        """The base's tracking error (x, y in m, yaw in rad) as motion capture reports it:
        `sensor_noise_m` per axis on x and y, and on yaw the noise those markers give over the
        chassis, `sensor_noise_m / BASE_MARKER_SPREAD_M` (the parts' `sensor_noise_deg` is the
        same marker noise over a part's 10 cm). One noise draw per stop, kept while the base
        stands, so corrections made while it stands agree."""
        noise = self.p.sensor_noise_m
        seen = np.asarray(error[:3], dtype=float).copy()
        if noise > 0:
            seen[:2] += self.base_sense_rng.normal(scale=noise, size=2)
            seen[2] += self.base_sense_rng.normal(scale=noise / BASE_MARKER_SPREAD_M)
        return seen

    def _compensation(self, robot: int, path, seen: np.ndarray, believed: np.ndarray):
        """The arm's offset (8, base entries zero) that keeps the gripper at the commanded end
        configuration's pose while the base stands off by `seen` (8, the sensed x, y, yaw):
        the arm-only IK from the sensed base. Zero if the IK finds no such arm pose, or if the
        move with it, as the executor believes it (from `believed`, the last move's sensed base
        and arm offset), would make the robot touch itself or another robot as they stand now
        (`COMPENSATION_CHECKS` configurations along it), or touch itself along its next moves
        while its base stands (`_standing_moves`; the others will have moved by then): an arm
        held in place over its own chassis while the chassis stands off can. The base error
        then stays uncorrected, unless the uncorrected move would touch as well: then the
        compensated one, which keeps the plan's clearances, is the better of the two (a slide
        in past a neighbour's palm, its base drifting by 3 mm at the palm, would meet it)."""
        q_end = np.asarray(path.sample(path.duration), dtype=float)
        start = q_end + seen
        q = self.ik.solve(robot, start, self.ik.gripper_pose(robot, q_end), ARM_ONLY_WEIGHTS)
        out = np.zeros(CONFIG_DIM)
        if q is None:
            return out
        arm = np.r_[np.zeros(3), q[3:] - q_end[3:]]
        if self._clear_with(robot, path, seen + arm, believed) or not self._clear_with(
            robot, path, seen, believed
        ):
            return arm
        return out

    def _clear_with(self, robot: int, path, offset: np.ndarray, believed: np.ndarray) -> bool:
        """Whether the move with the base error and arm offset `offset` (8) blended in from
        `believed`, as the executor believes it, keeps the robot off itself and the other
        robots as they stand now (`COMPENSATION_CHECKS` configurations along it), and off
        itself along its next moves while its base stands (`_standing_moves`)."""
        lines = [(shifted(path, offset, believed), True)]
        lines += [(shifted(p, offset, offset), False) for p in self._standing_moves(robot)]
        for line, now in lines:
            if line is None:
                continue
            for t in np.linspace(0.0, line.duration, COMPENSATION_CHECKS):
                if self.ik.touches_robots(robot, np.asarray(line.sample(t)), others=now):
                    return False
        return True

    def _standing_moves(self, robot: int) -> list:
        """The robot's planned moves after the current step up to and including the next
        one that drives its base: the compensation made now is carried into them (blended
        out only by a later compensation), so it must keep them clear too."""
        out = []
        for step in self.steps_list[self.current + 1 :]:
            moves = step.moves if isinstance(step, Parallel) else (step,)
            for mv in moves:
                if not isinstance(mv, Move) or mv.robot != robot or mv.path.duration <= 0:
                    continue
                out.append(mv.path)
                start, end = mv.path.sample(0.0), mv.path.sample(mv.path.duration)
                if np.abs(np.asarray(end)[:3] - np.asarray(start)[:3]).max() > 1e-6:
                    return out
        return out
