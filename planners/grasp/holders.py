"""Several robots holding one assembly (the paper's footnote 1): load shares and stability.

Every stability decision of the grasp planners goes through `holders_can_hold`, so that a
stronger model (the arm's joint torques) replaces the wrist check in one place.

Load-share model (docs/holders.md, cell.load_shares): the minimum-norm distribution of the
weight over the holders' wrenches at their TCPs, the least-effort split with no internal
squeeze; physics feeds the same shares forward.

A set of holders can hold the assembly when its grasps are distinct and every holder's moment
is within the gripper torque limit (the wrist check of scenarios.grasps, per share). The forces
are computed and returned for a model that also loads the arm's other joints.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from assembly_cell.cell.load_shares import LOAD_SHARE_LENGTH as LOAD_SHARE_LENGTH
from assembly_cell.cell.load_shares import share_wrenches as share_wrenches
from assembly_cell.cell.load_shares import shares_batch as _shares_batch
from assembly_cell.cell.statics import ArmStatics
from assembly_cell.planners.grasp.csp import Label
from assembly_cell.scenarios.geometry import GRAVITY, assembly_mass_com
from assembly_cell.scenarios.grasps import GRIPPER_TORQUE_LIMIT, task_grasps
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Task

MAX_HOLDERS = 2
"""The most holders one variable may need. With two, the joint stability of a set is a binary
constraint between the two holder variables, which every solver already handles (it is folded
into the operation's collision predicate); more would need a k-ary constraint."""
MIN_HOLDER_SPACING = 0.05
"""Two holders' TCPs at least this far apart (m): closer, their grippers would overlap."""
PARTNER_CANDIDATES = 64
"""Partners tried per grasp when filtering a two-holder domain (the most promising first)."""
_ARM_STATICS: list[ArmStatics] = []


@dataclass(frozen=True)
class Share:
    """One holder's part of the load: force (N) and moment (N m) it applies at its TCP, world
    frame."""

    force: np.ndarray
    moment: np.ndarray

    @property
    def torque(self) -> float:
        """The moment's magnitude (N m), what the wrist check bounds."""
        return float(np.linalg.norm(self.moment))


def _decide(moments: np.ndarray, torque_limit: float) -> np.ndarray:
    """Per set (moments (N, k, 3)): every holder's moment within the limit (N m)."""
    return np.all(np.linalg.norm(moments, axis=-1) <= torque_limit, axis=-1)


def grasp_labels(task: Task, assembly: str) -> list[Label]:
    """Every grasp of every part of the assembly, as labels, in part then grasp order."""
    parts = task.assembly_parts(assembly)
    return [Label(p, gi) for p in parts for gi in range(len(task_grasps(task, p)))]


def tcp_points(task: Task, labels: Sequence[Label], world_T_goal: Pose) -> np.ndarray:
    """World TCP positions (k, 3) of the grasps `labels` with the assembly at `world_T_goal`:
    (world_T_goal @ goal_T_part @ part_T_tcp).pos, the part's world frame composed once."""
    frames: dict[str, tuple] = {}
    points = []
    for lab in labels:
        if lab.part not in frames:
            world_T_part = world_T_goal @ task.goal[lab.part]
            grasps = task_grasps(task, lab.part)
            frames[lab.part] = (world_T_part.pos, world_T_part.rotation, grasps)
        pos, rot, grasps = frames[lab.part]
        points.append(pos + rot @ grasps[lab.grasp].part_T_tcp.pos)
    return np.array(points).reshape(-1, 3)


def world_com(task: Task, assembly: str, world_T_goal: Pose) -> tuple[float, np.ndarray]:
    """(mass kg, world centre of mass) of the assembly at `world_T_goal`."""
    mass, com = assembly_mass_com(task, assembly)
    return mass, world_T_goal.apply(com)


def load_shares(
    task: Task,
    assembly: str,
    labels: Sequence[Label],
    world_T_goal: Pose,
    length: float = LOAD_SHARE_LENGTH,
) -> tuple[Share, ...]:
    """Every holder's share of the assembly's weight (module docstring), in `labels` order."""
    mass, com = world_com(task, assembly, world_T_goal)
    forces, moments = _shares_batch(
        tcp_points(task, labels, world_T_goal)[None], com, mass * GRAVITY, length
    )
    return tuple(Share(f, m) for f, m in zip(forces[0], moments[0], strict=True))


def holders_can_hold(
    task: Task,
    assembly: str,
    labels: Sequence[Label],
    world_T_goal: Pose,
    configs: Sequence[np.ndarray] | None = None,
    torque_limit: float = GRIPPER_TORQUE_LIMIT,
    effort_fraction: float | None = None,
) -> bool:
    """Whether robots at grasps `labels` (at `configs`, when known) can together hold the
    assembly at `world_T_goal`: distinct grasps, every share's moment within `torque_limit`,
    and, with `effort_fraction` and the configurations of two or more holders, every holder's
    arm joints within that fraction of their efforts under its own share (`arm_loads`; one
    holder's arm is checked with the whole weight when its domain is built).

    The one stability decision of the planners."""
    shares = wrist_shares(task, assembly, labels, world_T_goal, torque_limit)
    if shares is None:
        return False
    if effort_fraction is None or configs is None or len(labels) < 2:
        return True
    return bool(arm_loads(configs, *shares).max() <= effort_fraction)


def wrist_shares(
    task: Task,
    assembly: str,
    labels: Sequence[Label],
    world_T_goal: Pose,
    torque_limit: float = GRIPPER_TORQUE_LIMIT,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The half of `holders_can_hold` that needs no configurations: None unless the grasps
    are distinct and every share's moment is within `torque_limit`; else the shares' forces
    (k, 3), moments (k, 3) and TCP points (k, 3), in `labels` order, for `arm_loads`."""
    if not labels or len(set(labels)) != len(labels):
        return None
    mass, com = world_com(task, assembly, world_T_goal)
    return _wrist_decision(tcp_points(task, labels, world_T_goal), mass, com, torque_limit)


def _wrist_decision(points: np.ndarray, mass: float, com, torque_limit: float):
    """`wrist_shares` from the TCP points (k, 3) and the assembly's mass and world centre."""
    forces, moments = _shares_batch(points[None], com, mass * GRAVITY, LOAD_SHARE_LENGTH)
    if not _decide(moments, torque_limit)[0]:
        return None
    return forces[0], moments[0], points


class WristShares:
    """`wrist_shares` at the operation poses of one task, memoised per operation, assembly and
    grasps, the centres of mass and TCP points computed once: the planners' collision
    predicate asks it millions of times (two holders' pair tables ask every pair of grasps)."""

    def __init__(self, task: Task, torque_limit: float = GRIPPER_TORQUE_LIMIT):
        self.task, self.torque_limit = task, torque_limit
        self._memo: dict[tuple, tuple | None] = {}
        self._coms: dict[tuple[int, str], tuple[float, np.ndarray]] = {}
        self._tcps: dict[tuple[int, Label], np.ndarray] = {}

    def __call__(self, op: int, assembly: str, labels: tuple[Label, ...]):
        key = (op, assembly, labels)
        if key not in self._memo:
            self._memo[key] = self._compute(op, assembly, labels)
        return self._memo[key]

    def _compute(self, op: int, assembly: str, labels: tuple[Label, ...]):
        if not labels or len(set(labels)) != len(labels):
            return None
        pose = self.task.sequence[op].world_T_goal
        if (op, assembly) not in self._coms:
            self._coms[(op, assembly)] = world_com(self.task, assembly, pose)
        for lab in labels:
            if (op, lab) not in self._tcps:
                self._tcps[(op, lab)] = tcp_points(self.task, (lab,), pose)[0]
        points = np.array([self._tcps[(op, lab)] for lab in labels])
        return _wrist_decision(points, *self._coms[(op, assembly)], self.torque_limit)


def arm_loads(configs, forces, moments, points) -> np.ndarray:
    """(k, 5) |torque| / effort of the arm joints of k holders at `configs`, holder i applying
    its share (forces[i], moments[i]) at its TCP points[i] (cell.statics)."""
    return arm_statics().wrench_loads(configs, forces, moments, points)


def arm_statics() -> ArmStatics:
    """One static-torque model of the robot per process (built on first use)."""
    if not _ARM_STATICS:
        _ARM_STATICS.append(ArmStatics())
    return _ARM_STATICS[0]


def stable_alone(
    task: Task, assembly: str, labels: Sequence[Label], world_T_goal: Pose, torque_limit: float
) -> np.ndarray:
    """For each grasp, whether one robot can hold the assembly by it (`holders_can_hold` with
    one holder, vectorised)."""
    if not labels:
        return np.zeros(0, bool)
    mass, com = world_com(task, assembly, world_T_goal)
    pts = tcp_points(task, labels, world_T_goal)
    _, moments = _shares_batch(pts[:, None, :], com, mass * GRAVITY, LOAD_SHARE_LENGTH)
    return _decide(moments, torque_limit)


def stable_with_partner(
    task: Task,
    assembly: str,
    labels: Sequence[Label],
    world_T_goal: Pose,
    torque_limit: float,
    candidates: int = PARTNER_CANDIDATES,
) -> np.ndarray:
    """For each grasp, whether some other grasp of `labels` holds the assembly with it
    (`holders_can_hold` with two holders, vectorised). Tried per grasp: the `candidates`
    partners whose line to it passes nearest the centre of mass seen from above (sound: a
    grasp is kept only with a verified partner; one whose partners all lie further is not),
    none nearer than MIN_HOLDER_SPACING."""
    n = len(labels)
    keep = np.zeros(n, bool)
    if n < 2:
        return keep
    mass, com = world_com(task, assembly, world_T_goal)
    pts = tcp_points(task, labels, world_T_goal)
    for i in range(n):
        d = pts[:, :2] - pts[i, :2]
        rel = com[:2] - pts[i, :2]
        t = np.clip((d @ rel) / np.maximum((d * d).sum(axis=1), 1e-12), 0.0, 1.0)
        gap = np.linalg.norm(pts[i, :2] + t[:, None] * d - com[:2], axis=1)
        gap[np.linalg.norm(pts - pts[i], axis=1) < MIN_HOLDER_SPACING] = np.inf
        order = np.argsort(gap, kind="stable")[: min(candidates, n - 1)]
        order = order[np.isfinite(gap[order])]
        if order.size == 0:
            continue
        sets = np.stack([np.broadcast_to(pts[i], (order.size, 3)), pts[order]], axis=1)
        _, moments = _shares_batch(sets, com, mass * GRAVITY, LOAD_SHARE_LENGTH)
        keep[i] = bool(_decide(moments, torque_limit).any())
    return keep


def fewest_holders(
    task: Task, assembly: str, labels: Sequence[Label], world_T_goal: Pose, torque_limit: float
) -> int | None:
    """The fewest holders (1..MAX_HOLDERS) that some set of distinct grasps of `labels` lets
    hold the assembly at `world_T_goal`; None when even MAX_HOLDERS cannot."""
    if stable_alone(task, assembly, labels, world_T_goal, torque_limit).any():
        return 1
    if stable_with_partner(task, assembly, labels, world_T_goal, torque_limit).any():
        return 2
    return None
