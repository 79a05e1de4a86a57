"""Correcting a move's goal from a sensed pose: where the gripper must end up, and the IK.

The paper's cell localised robots and parts by motion capture. Before a grasp the executor
senses the part and asks for the gripper pose that puts the planned grasp on the part where it
really is; before an insertion it senses the held part and asks for the gripper pose that puts
the part, as it really sits in the fingers, where the plan wanted it. `solve` finds the robot
configuration (base and arm, 8 joints) nearest the planned one that reaches that gripper pose
(damped least squares on MuJoCo's body Jacobian, on a scratch copy of the world), and
`shifted` turns the planned move into the corrected one: the same path with the correction
blended in linearly over its duration, so the move starts where the robot is (the previous
correction's end) and ends corrected.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from assembly_cell.cell.world import CONFIG_DIM, World
from assembly_cell.scenarios.poses import Pose

IK_ITERATIONS = 50
IK_ORIENTATION_DAMPING = 0.1
"""Damping (rad^2) of the orientation task: measured on the corrections of a noisy
simple-chair run, 0.1 keeps every correction's base shift under 20 mm (1e-3 moved a base
up to 0.13 m chasing a 0.3 degree tilt the arm cannot take) at a residual under 0.3 degrees."""
IK_JOINT_WEIGHTS = np.array([0.3, 0.3, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0])
"""How readily the IK moves each configuration joint (x, y, yaw, q1..q5): the base less."""
ARM_ONLY_WEIGHTS = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
"""IK weights that keep the base where it is and move only the arm's five joints."""
IK_TOLERANCE_M = 1e-5
IK_TOLERANCE_RAD = 0.02
"""The 5-joint arm cannot tilt its gripper out of the arm's plane: what is left of a sensed
rotation about that axis (noise, mostly) after the least-squares solution may stay, up to this."""
MAX_CORRECTION_M = 0.03
"""A correction moving the gripper further than this is not a correction: the move stays as
planned (and physics shows what the error does)."""


def sensed(
    pose: Pose,
    rng: np.random.Generator | None = None,
    noise_m: float = 0.0,
    noise_rad: float = 0.0,
) -> Pose:
    """The pose as a motion-capture system reports it: Gaussian position (m) and rotation
    (rad, about a random axis) noise when an rng is given."""
    if rng is None or (noise_m <= 0 and noise_rad <= 0):
        return pose
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.normal(scale=noise_rad)
    quat = np.r_[np.cos(angle / 2), np.sin(angle / 2) * axis]
    return Pose(pose.pos + rng.normal(scale=noise_m, size=3), pose.quat) @ Pose(np.zeros(3), quat)


class GripperIK:
    """Numerical IK of one robot's gripper body (arm_link_5) over its 8 configuration joints."""

    def __init__(self, world: World):
        self.m = world.model
        self.d = mujoco.MjData(self.m)
        self.world = world
        self.jacp = np.zeros((3, self.m.nv))
        self.jacr = np.zeros((3, self.m.nv))
        self.robot_of_geom = np.full(self.m.ngeom, -1)
        for i, r in enumerate(world.robots):
            self.robot_of_geom[np.asarray(r.geom_ids)] = i
        solid = (self.m.geom_contype != 0) | (self.m.geom_conaffinity != 0)
        self.solid_geoms = [
            np.asarray(r.geom_ids)[solid[np.asarray(r.geom_ids)]] for r in world.robots
        ]
        self.fromto = np.zeros(6)

    def gripper_pose(self, robot: int, q: np.ndarray) -> Pose:
        """World pose of robot's arm_link_5 at configuration q (others as in the world)."""
        r = self.world.robots[robot]
        self.d.qpos[:] = self.world.data.qpos
        self.d.qpos[np.asarray(r.qpos_adr[:CONFIG_DIM])] = q
        mujoco.mj_kinematics(self.m, self.d)
        return Pose(self.d.xpos[r.arm_link_5].copy(), self.d.xquat[r.arm_link_5].copy())

    def touches_robots(self, robot: int, q: np.ndarray, others: bool = True) -> bool:
        """Whether robot at configuration q (the rest of the world as it is now) touches itself
        or, with `others`, another robot: MuJoCo's contacts on the scratch copy."""
        self.gripper_pose(robot, q)
        mujoco.mj_collision(self.m, self.d)
        owners = self.robot_of_geom[self.d.contact.geom[: self.d.ncon]]
        if not others:
            return bool(np.any((owners == robot).all(axis=1)))
        return bool(np.any((owners == robot).any(axis=1) & (owners >= 0).all(axis=1)))

    def clearance(self, robot: int, q: np.ndarray, reach_m: float) -> tuple[float, np.ndarray]:
        """The distance (m, negative when they overlap) from robot at configuration q to the
        nearest other robot as the world stands now, and the unit vector pointing away from
        that robot at the nearest pair of geoms (zero when none is within `reach_m`, whose
        distance is then reported as `reach_m`): MuJoCo's geom distances on the scratch copy."""
        self.gripper_pose(robot, q)
        best, away = reach_m, np.zeros(3)
        others = [g for i, gs in enumerate(self.solid_geoms) if i != robot for g in gs]
        for own in self.solid_geoms[robot]:
            for other in others:
                dist = mujoco.mj_geomDistance(
                    self.m, self.d, int(own), int(other), reach_m, self.fromto
                )
                if dist >= best:
                    continue
                towards = self.fromto[3:] - self.fromto[:3]
                if abs(dist) < 1e-9 or not np.linalg.norm(towards) > 0:
                    continue
                best, away = dist, -towards / dist
                away /= np.linalg.norm(away)
        return float(best), away

    def solve(
        self, robot: int, q: np.ndarray, target: Pose, joint_weights: np.ndarray | None = None
    ) -> np.ndarray | None:
        """The configuration near q whose gripper is at `target`; None unless within
        `IK_TOLERANCE_M` and `IK_TOLERANCE_RAD` (the 5-joint arm on its 3-joint base cannot
        reach every orientation) and within the joint ranges.

        Position first, orientation second (task-priority IK on MuJoCo's body Jacobian): the
        position is solved exactly, the orientation in the position task's null space by damped
        least squares (`IK_ORIENTATION_DAMPING`), so an orientation the arm cannot take (a tilt
        out of a vertical approach's plane) leaves a small residual instead of driving the
        base far away; base joints are weighted by `IK_JOINT_WEIGHTS`."""
        r = self.world.robots[robot]
        dofs = np.asarray(r.dof_adr[:CONFIG_DIM])
        joints = self.m.dof_jntid[dofs]
        lo, hi = self.m.jnt_range[joints, 0], self.m.jnt_range[joints, 1]
        limited = self.m.jnt_limited[joints].astype(bool)
        weights = np.diag(IK_JOINT_WEIGHTS if joint_weights is None else joint_weights)
        q = np.array(q, dtype=float)
        err = np.zeros(6)
        for k in range(IK_ITERATIONS + 1):
            now = self.gripper_pose(robot, q)
            err[:3] = target.pos - now.pos
            mujoco.mju_subQuat(err[3:], target.quat, now.quat)
            err[3:] = now.rotation @ err[3:]
            if k == IK_ITERATIONS:
                break
            mujoco.mj_comPos(self.m, self.d)
            mujoco.mj_jacBody(self.m, self.d, self.jacp, self.jacr, r.arm_link_5)
            jp = self.jacp[:, dofs] @ weights
            jo = self.jacr[:, dofs] @ weights
            jp_pinv = jp.T @ np.linalg.inv(jp @ jp.T + 1e-10 * np.eye(3))
            first = jp_pinv @ err[:3]
            null = np.eye(CONFIG_DIM) - jp_pinv @ jp
            a = jo @ null
            second = (
                null
                @ a.T
                @ np.linalg.solve(
                    a @ a.T + IK_ORIENTATION_DAMPING * np.eye(3), err[3:] - jo @ first
                )
            )
            step = weights @ (first + second)
            if np.linalg.norm(step) < 1e-10:
                break
            q += step
        if np.linalg.norm(err[:3]) > IK_TOLERANCE_M or np.linalg.norm(err[3:]) > IK_TOLERANCE_RAD:
            return None
        if np.any(limited & ((q < lo) | (q > hi))):
            return None
        return q


def shifted(path, dq: np.ndarray, dq_start=None):
    """The path with an offset blended in linearly from `dq_start` (default none) at its start
    to `dq` at its end (a path given by `times` and `configs`, linear in between; None for any
    other): a move starts where the last correction left the robot and ends corrected."""
    times, configs = getattr(path, "times", None), getattr(path, "configs", None)
    if times is None or configs is None or path.duration <= 0:
        return None
    times = np.asarray(times, dtype=float)
    start = np.zeros_like(dq) if dq_start is None else np.asarray(dq_start, dtype=float)
    blend = (times / times[-1])[:, None]
    return type(path)(times, np.asarray(configs, dtype=float) + start + blend * (dq - start))


@dataclass(frozen=True)
class Line:
    """A straight configuration move: `configs` (2 x 8) at `times` (0 and the duration, s),
    linear in between (the shape `shifted` and the executor's batched commands read)."""

    times: np.ndarray
    configs: np.ndarray

    @classmethod
    def between(cls, start: np.ndarray, end: np.ndarray, duration_s: float) -> Line:
        return cls(np.array([0.0, duration_s]), np.array([start, end], dtype=float))

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def sample(self, t: float) -> np.ndarray:
        s = min(max(float(t) / self.duration, 0.0), 1.0)
        return self.configs[0] + s * (self.configs[1] - self.configs[0])
