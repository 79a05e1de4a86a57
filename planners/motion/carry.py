"""Carrying together: an assembly held by several robots moves along a path of its poses.

Every holder's gripper stays fixed to the assembly, so each holder's TCP follows the
assembly's motion: tcp_i(t) = D(t) world_T_tcp_i(0), D(t) = world_T_assembly(t)
world_T_assembly(0)^-1. The formation moves as one: each base rides along with the planar part
of D (its translation in x, y and its turn about z), and the arm takes the rest (the height)
by the analytic IK (cell.kinematics) with continuity: of the arm solutions at the carried base,
the one nearest the previous configuration, and none that jumps more than `max_joint_step`. For
a level carry (D turns about z only) the carried base keeps the TCP's approach in the arm's
vertical plane, which the 5-DOF arm needs; a tilting path leaves the plane and is reported as
unreachable where it does.

Every sample of the path (at most `resolution_m` / `resolution_rad` apart) is checked: each
holder against the floor, itself and the parts (its own grasped part may touch its fingers,
MuJoCo queries of cell.collision), every pair of holders and every standing robot against the
holders, every standing robot against the moving assembly, the assembly's lowest point against
the floor, and every holder's arm joints under its minimum-norm share of the weight
(cell.load_shares, cell.statics) within `effort_fraction` of their efforts. The samples are timed
together (one clock for all holders): each segment takes the longest its holders' base, yaw and
joint speeds and the carry's own speed limits allow, then the whole carry is re-timed to start
and stop smoothly (a cubic ease, peak speed 1.5 times the mean, so 1.5 times as long).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp_matrix
from assembly_cell.cell.load_shares import LOAD_SHARE_LENGTH, shares_batch
from assembly_cell.cell.statics import ArmStatics
from assembly_cell.planners.motion.planning import (
    BASE_SPEED,
    BASE_YAW_RATE,
    JOINT_VELOCITY,
    TimedPath,
    wrap_angle,
)
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.geometry import GRAVITY, part_com, part_lowest_z
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Part

EASE_FACTOR = 1.5
"""Peak over mean speed of the cubic ease 3 s^2 - 2 s^3: the eased carry takes this much
longer than one at constant speed."""


@dataclass(frozen=True)
class CarryLimits:
    """How finely a carry is checked and how fast it may go (SI units)."""

    resolution_m: float = 0.01
    """Largest step (m) of the assembly between two checked samples."""
    resolution_rad: float = 0.02
    """Largest turn (rad) of the assembly between two checked samples."""
    speed_m_s: float = 0.1
    """The assembly's largest speed (m/s): slow enough that the holders' servos, only as
    strong as the real arms, keep their grippers together."""
    yaw_rate: float = 0.3
    """The assembly's largest turn rate (rad/s)."""
    joint_velocity: float = JOINT_VELOCITY / 2
    """Every arm joint's largest speed (rad/s) during a carry."""
    max_joint_step: float = 0.15
    """The most any arm joint may change (rad) between two samples: larger is an IK branch
    jump, not a continuous motion."""
    effort_fraction: float = 0.95
    """Every holder's arm joints stay within this fraction of their efforts under its share."""
    step_s: float = 0.025
    """Spacing (s) of the timed paths' waypoints."""
    floor_slack_m: float = 1e-4
    """The assembly's lowest point may not sink more than this (m) below the floor, or below
    where it started when it started lower (resting on the floor)."""

    def __post_init__(self):
        for name in (
            "resolution_m",
            "resolution_rad",
            "speed_m_s",
            "yaw_rate",
            "joint_velocity",
            "max_joint_step",
            "effort_fraction",
            "step_s",
        ):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise InputError(f"CarryLimits.{name} must be positive, got {value!r}")


@dataclass(frozen=True, eq=False)
class Carry:
    """A carry found. The timed paths: every holder's configurations `configs` (k, M, 8) at
    the common `times` (M,) s. The checked samples: the assembly's poses `samples` (N), each
    passed at `sample_times` (N,) s, the holders' configurations there `sample_configs`
    (k, N, 8) and their static |torque| / effort under their shares `loads` (k, N, 5)."""

    times: np.ndarray
    configs: np.ndarray
    samples: tuple[Pose, ...] = field(repr=False)
    sample_times: np.ndarray = field(repr=False)
    sample_configs: np.ndarray = field(repr=False)
    loads: np.ndarray = field(repr=False)

    @property
    def found(self) -> bool:
        return True

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def paths(self) -> tuple[TimedPath, ...]:
        """One TimedPath per holder, all on the carry's clock."""
        return tuple(TimedPath(self.times, q) for q in self.configs)

    def assembly_at(self, t: float) -> Pose:
        """The planned assembly pose at time t (s), between the checked samples."""
        times = self.sample_times
        t = min(max(float(t), 0.0), float(times[-1]))
        k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
        s = (t - times[k]) / (times[k + 1] - times[k])
        return slerp_between(self.samples[k], self.samples[k + 1], s)


@dataclass(frozen=True)
class CarryFailure:
    """No carry: why, and at which sample of the path (index into the checked samples)."""

    reason: str
    sample: int

    @property
    def found(self) -> bool:
        return False


def slerp_between(a: Pose, b: Pose, s: float) -> Pose:
    """The pose a fraction s of the way from a to b: position linear, orientation by slerp."""
    qa, qb = a.quat, b.quat
    dot = float(np.dot(qa, qb))
    if dot < 0.0:
        qb, dot = -qb, -dot
    angle = math.acos(min(1.0, dot))
    if angle < 1e-9:
        q = qa + s * (qb - qa)
    else:
        q = (math.sin((1 - s) * angle) * qa + math.sin(s * angle) * qb) / math.sin(angle)
    return Pose(a.pos + s * (b.pos - a.pos), q)


def _densify(path: Sequence[Pose], limits: CarryLimits) -> list[Pose]:
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        dp, da = a.distance(b)
        n = max(1, math.ceil(max(dp / limits.resolution_m, da / limits.resolution_rad) - 1e-9))
        out += [slerp_between(a, b, s) for s in np.linspace(0.0, 1.0, n + 1)[1:]]
    return out


def _yaw_of(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


def _carried_base(base0: np.ndarray, motion: np.ndarray, psi: float) -> np.ndarray:
    """A base pose (x, y, yaw) moved by the planar part of a world motion (4x4) that turns by
    `psi` (rad, continuous along the path: the yaw is not wrapped, so a path's yaw never
    jumps by 2 pi)."""
    c, s = math.cos(psi), math.sin(psi)
    x, y = base0[0], base0[1]
    return np.array([c * x - s * y + motion[0, 3], s * x + c * y + motion[1, 3], base0[2] + psi])


def _lowest_z(assembly: Sequence[Part], world_T_parts: Mapping[str, Pose]) -> float:
    return min(part_lowest_z(p, world_T_parts[p.name]) for p in assembly)


def _eased(durations: np.ndarray, configs: np.ndarray, step_s: float):
    """The samples re-timed by the cubic ease 3 u^2 - 2 u^3 of progress over time: (times
    every `step_s` s, configs (k, M, 8) there, the time each checked sample is passed). Each
    holder's configuration is interpolated linearly in progress between its checked samples,
    so the velocity ramps up and down smoothly instead of jumping at the first sample."""
    progress = np.concatenate([[0.0], np.cumsum(durations)])
    total = float(progress[-1])
    duration = EASE_FACTOR * total
    times = np.linspace(0.0, duration, max(2, math.ceil(duration / step_s) + 1))
    u = times / duration
    at = total * (3 * u * u - 2 * u**3)
    out = np.empty((configs.shape[0], len(times), configs.shape[2]))
    for i in range(configs.shape[0]):
        for j in range(configs.shape[2]):
            out[i, :, j] = np.interp(at, progress, configs[i, :, j])
    dense = np.linspace(0.0, 1.0, 4001)
    sample_times = duration * np.interp(progress / total, 3 * dense**2 - 2 * dense**3, dense)
    sample_times[0], sample_times[-1] = 0.0, duration
    return times, out, sample_times


def plan_carry(
    checker: CollisionChecker,
    starts,
    grasped: Sequence[str],
    assembly: Sequence[Part],
    world_T_parts: Mapping[str, Pose],
    path: Sequence[Pose],
    others=(),
    resting: Mapping[str, Pose] | None = None,
    limits: CarryLimits | None = None,
    statics: ArmStatics | None = None,
) -> Carry | CarryFailure:
    """Carry the assembly (its parts `assembly` at `world_T_parts`, held by robots at `starts`
    (k, 8), holder i gripping part `grasped[i]`) along `path`, poses of the assembly frame
    whose first is where it is; `others` are the standing robots' configurations, `resting`
    the parts that stay where they are. See the module docstring for what is checked."""
    limits = limits or CarryLimits()
    starts = np.asarray(starts, dtype=float)
    if starts.ndim != 2 or starts.shape[1] != 8 or len(starts) < 1:
        raise InputError(f"carry starts must be (k, 8) configurations, got {starts.shape}")
    if len(grasped) != len(starts):
        raise InputError(f"{len(starts)} holders need as many grasped parts, got {len(grasped)}")
    names = [p.name for p in assembly]
    missing = [n for n in (*names, *grasped) if n not in world_T_parts]
    if missing or len(path) < 2:
        raise InputError(
            f"a carry needs the assembly's poses and a path of 2 or more poses; missing {missing}"
        )
    others = np.asarray(others, dtype=float).reshape(-1, 8)
    resting = dict(resting or {})
    statics = statics or ArmStatics()
    samples = _densify(list(path), limits)
    start_inv = samples[0].inverse()
    tcp0 = [world_T_tcp_matrix(q) for q in starts]
    mass = sum(p.mass for p in assembly)
    com0 = sum(p.mass * world_T_parts[p.name].apply(part_com(p)) for p in assembly) / mass
    floor0 = _lowest_z(assembly, world_T_parts)
    floor_min = min(floor0, 0.0) - limits.floor_slack_m

    configs = np.empty((len(starts), len(samples), 8))
    loads = np.empty((len(starts), len(samples), 5))
    poses = []
    previous = starts.copy()
    psi = 0.0
    for k, world_T_a in enumerate(samples):
        motion = (world_T_a @ start_inv).matrix()
        psi += float(wrap_angle(_yaw_of(motion[:3, :3]) - psi))
        parts_now = {n: Pose.from_matrix(motion @ world_T_parts[n].matrix()) for n in names}
        if _lowest_z(assembly, parts_now) < floor_min:
            return CarryFailure("the assembly would sink into the floor", k)
        for i, q0 in enumerate(starts):
            base = _carried_base(q0[:3], motion, psi)
            options = ik_for_base(motion @ tcp0[i], base)
            if not options:
                return CarryFailure(f"holder {i} cannot reach its grasp (out of reach)", k)
            step = [np.abs(q[3:] - previous[i, 3:]).max() for q in options]
            best = int(np.argmin(step))
            if step[best] > limits.max_joint_step:
                return CarryFailure(
                    f"holder {i}'s arm would jump {step[best]:.2f} rad (no continuous IK)", k
                )
            configs[i, k] = options[best]
        reason = _collision(checker, configs[:, k], grasped, {**resting, **parts_now}, others)
        if reason:
            return CarryFailure(reason, k)
        com = motion[:3, :3] @ com0 + motion[:3, 3]
        points = np.array([world_T_tcp_matrix(q)[:3, 3] for q in configs[:, k]])
        forces, moments = shares_batch(points[None], com, mass * GRAVITY, LOAD_SHARE_LENGTH)
        loads[:, k] = statics.wrench_loads(configs[:, k], forces[0], moments[0], points)
        if loads[:, k].max() > limits.effort_fraction:
            i, j = np.unravel_index(int(np.argmax(loads[:, k])), loads[:, k].shape)
            return CarryFailure(
                f"holder {i}'s joint {j + 1} would need {loads[i, k, j]:.2f} of its effort", k
            )
        previous = configs[:, k]
        poses.append(world_T_a)
    durations = _durations(configs, samples, limits)
    times, timed, sample_times = _eased(durations, configs, limits.step_s)
    return Carry(times, timed, tuple(poses), sample_times, configs, loads)


def _collision(checker, qs, grasped, parts_now, others) -> str | None:
    for i, q in enumerate(qs):
        hit = checker.configuration_collisions(q, parts_now, grasped=grasped[i])
        kinds = [kind for kind, v in hit.items() if v]
        if kinds:
            return f"holder {i} collides ({', '.join(kinds)})"
    for i in range(len(qs)):
        for j in range(i + 1, len(qs)):
            if checker.robots_collide(qs[i], qs[j]):
                return f"holders {i} and {j} collide"
        for j, q in enumerate(others):
            if checker.robots_collide(qs[i], q):
                return f"holder {i} collides with standing robot {j}"
    for j, q in enumerate(others):
        if checker.assembly_collides(q, parts_now):
            return f"the assembly hits standing robot {j}"
    return None


def _durations(configs: np.ndarray, samples: Sequence[Pose], limits: CarryLimits) -> np.ndarray:
    """Each segment's time at constant speed: the longest any holder's base, yaw or joints,
    or the assembly itself, need within their limits."""
    delta = np.diff(configs, axis=1)
    delta[..., 2] = wrap_angle(delta[..., 2])
    need = [
        np.linalg.norm(delta[..., :2], axis=-1).max(axis=0) / BASE_SPEED,
        np.abs(delta[..., 2]).max(axis=0) / BASE_YAW_RATE,
        np.abs(delta[..., 3:]).max(axis=(0, 2)) / limits.joint_velocity,
    ]
    dp = np.array([a.distance(b) for a, b in zip(samples[:-1], samples[1:], strict=True)])
    need += [dp[:, 0] / limits.speed_m_s, dp[:, 1] / limits.yaw_rate]
    durations = np.maximum.reduce(need)
    if np.any(durations <= 0):
        raise InputError("a carry path repeats a pose: every step must move the assembly")
    return durations
