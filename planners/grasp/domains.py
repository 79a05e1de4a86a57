"""CSP domains: for every variable, the robot configurations that grasp its assembly.

A value is a configuration q = (x, y, yaw, q1..q5) and the `Label` (part, grasp) it realises:
every grasp of every part of the assembly, several base placements per grasp through the
analytic IK, kept only if stable: the assembly's weight torque about the grasp within the
gripper torque limit, a domain parameter, alone or, for an assembly that no single grasp
holds, with some partner grasp (planners.grasp.holders); and the static torques of all five arm
joints, the arm's own links plus the held assembly, within `effort_fraction` of the joints'
efforts, as cell.statics computes them on the robot model: one holder carries the whole
weight at the centre of mass; each of k holders is pre-filtered with an equal share, 1/k of
the weight at its TCP, and the pair's actual shares are checked by the joint stability
constraint of the CSP (`holders.holders_can_hold`). Kept values are within the cell, free
of self-collision, of the floor and of the operation's whole output assembly at the operation
pose (the grasped part's contact with the fingers excepted). A hand-off domain also leaves
out the values that stand on a part still lying on the floor (every part outside the
assembly, at its initial pose). Domains are deterministic for the parameters, cached on disk
keyed by the task's content and those parameters, and shuffled per run by the run's seed, as
in the paper's experiments.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import math
import os
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Protocol

import numpy as np

from assembly_cell.cell import kinematics, statics
from assembly_cell.cell.kinematics import grasp_configurations_batch
from assembly_cell.planners.grasp import holders as holders_module
from assembly_cell.planners.grasp import liftable as liftable_module
from assembly_cell.planners.grasp.csp import Label, Variable
from assembly_cell.planners.grasp.holders import (
    MAX_HOLDERS,
    arm_statics,
    fewest_holders,
    grasp_labels,
    stable_alone,
    stable_with_partner,
)
from assembly_cell.planners.grasp.liftable import liftable
from assembly_cell.scenarios import geometry as scenario_geometry
from assembly_cell.scenarios import grasps as scenario_grasps
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.files import write_bytes_atomic
from assembly_cell.scenarios.geometry import assembly_mass_com, part_lowest_z
from assembly_cell.scenarios.grasps import GRIPPER_TORQUE_LIMIT, grasp_torque, task_grasps
from assembly_cell.scenarios.poses import Pose, axis_angle_quat
from assembly_cell.scenarios.progress import Phase
from assembly_cell.scenarios.task import Task
from assembly_cell.scenarios.taskfile import dumps_task

DOMAIN_FORMAT = 7
"""Bumped whenever the sampling or the filters change, so stale cache entries are ignored."""
LOG = logging.getLogger("assembly_cell.planners.grasp")


class DomainChecker(Protocol):
    """The collision query a domain needs (cell.collision answers it with MuJoCo)."""

    def configuration_collisions(
        self, q: np.ndarray, world_T_parts: Mapping[str, Pose], grasped: str | None
    ) -> dict[str, bool]:
        """{"environment", "self", "assembly"} answers for q from one collision pass (every
        part of `world_T_parts` counts for "assembly" unless it is `grasped`, on the fingers)."""
        ...


STATIC_EFFORT_FRACTION = 0.95
"""At most this fraction of every arm joint's effort may go to holding a grasping configuration
still (own links plus the held assembly): the rest is the servo's headroom for accelerating and
for correcting its tracking error."""


@dataclass(frozen=True)
class DomainParams:
    """How densely grasping configurations are sampled, the stability check's gripper torque
    limit (N m; default the YouBot wrist's 1.0, scenarios.grasps) and the fraction of the arm
    joints' efforts a static hold may use; part of the cache key."""

    base_samples: int = 24
    """Base placements sampled per grasp (count, >= 1)."""
    sampling_seed: int = 0
    """Seed of the base placement sampling (dimensionless)."""
    torque_limit: float = GRIPPER_TORQUE_LIMIT
    """Grip torque limit (N m): the held load's weight torque about the grasp."""
    effort_fraction: float = STATIC_EFFORT_FRACTION
    """Largest static torque of any arm joint, as a fraction of its effort (ratio)."""

    def __post_init__(self):
        n = self.base_samples
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InputError(f"base samples must be a whole number >= 1, got {n!r}")
        fraction = self.effort_fraction
        if isinstance(fraction, bool) or not isinstance(fraction, (int, float)):
            raise InputError(f"effort fraction must be a number, got {fraction!r}")
        if not math.isfinite(fraction) or fraction <= 0:
            raise InputError(f"effort fraction must be a finite number > 0, got {fraction!r}")
        object.__setattr__(self, "effort_fraction", float(fraction))
        limit = self.torque_limit
        if isinstance(limit, bool) or not isinstance(limit, (int, float)):
            raise InputError(f"torque limit must be a number of N m, got {limit!r}")
        if not math.isfinite(limit) or limit <= 0:
            raise InputError(f"torque limit must be a finite number of N m > 0, got {limit!r}")
        object.__setattr__(self, "torque_limit", float(limit))

    @property
    def stability_relaxed(self) -> bool:
        """Whether grasps beyond the YouBot's own torque limit, or holds beyond the stated
        share of its joints' efforts, are accepted."""
        return (
            self.torque_limit > GRIPPER_TORQUE_LIMIT
            or self.effort_fraction > STATIC_EFFORT_FRACTION
        )


DEFAULT_PARAMS = DomainParams()


@dataclass(frozen=True)
class DomainStats:
    """How a domain was built: what was tried and what removed the rest."""

    grasps: int = 0
    unstable_grasps: int = 0
    base_samples: int = 0
    unreachable: int = 0
    outside_cell: int = 0
    overloaded: int = 0
    self_collision: int = 0
    floor_collision: int = 0
    assembly_collision: int = 0
    lying_part_collision: int = 0
    unliftable: int = 0
    """Values of a part lying on the floor from which no raised pose is free of the robot."""
    kept: int = 0
    mass_kg: float = 0.0
    torque_limit: float = GRIPPER_TORQUE_LIMIT
    least_unstable_torque: float | None = None
    holders: int = 1
    """Holders the variable's assembly needs (its grasps' stability judged with a partner
    when 2)."""

    @property
    def too_heavy(self) -> bool:
        """Whether stability removed most grasps: the assembly outweighs one gripper."""
        return self.grasps > 0 and self.unstable_grasps >= self.grasps / 2

    def explain(self, what: str) -> str:
        removed = (
            f"removed: {self.unreachable} out of reach or joint limits, {self.outside_cell} "
            f"outside the cell, {self.overloaded} beyond the arm joints' efforts, "
            f"{self.self_collision} self-collision, {self.floor_collision} "
            f"floor collision, {self.assembly_collision} assembly collision"
        )
        if self.lying_part_collision:
            removed += f", {self.lying_part_collision} on a part lying on the floor"
        if self.unliftable:
            removed += f", {self.unliftable} unable to lift the part off the floor"
        if self.too_heavy and self.holders > 1:
            return (
                f"{what} has an empty domain: the assembly ({self.mass_kg:.3g} kg) is too heavy "
                f"for {self.holders} holders: {self.unstable_grasps} of {self.grasps} grasps have "
                f"no partner grasp sharing its weight within the gripper torque limit of "
                f"{self.torque_limit:g} N m; {removed}; --torque-limit N_M relaxes the stability "
                "check"
            )
        if self.too_heavy:
            others = self.grasps - self.unstable_grasps
            rest = (
                f"; of the {self.base_samples} base samples of the other {others} grasps {removed}"
                if others
                else ""
            )
            return (
                f"{what} has an empty domain: the assembly ({self.mass_kg:.3g} kg) is too heavy "
                f"for one gripper: {self.unstable_grasps} of {self.grasps} grasps load the wrist "
                f"beyond the gripper torque limit of {self.torque_limit:g} N m (the least loaded "
                f"of them {self.least_unstable_torque or 0.0:.3g} N m){rest}; --torque-limit N_M "
                "relaxes the stability check"
            )
        return (
            f"{what} has an empty domain: {self.grasps} grasps ({self.unstable_grasps} unstable "
            f"beyond {self.torque_limit:g} N m) x {self.base_samples} base samples tried; "
            f"{removed}; raise --base-samples, add grasps or move the operation pose"
        )


@dataclass(frozen=True, eq=False)
class Domain:
    """The values of one variable: configs[i] realises labels[i]."""

    configs: np.ndarray
    labels: tuple[Label, ...]
    stats: DomainStats = field(default_factory=DomainStats)

    def __post_init__(self):
        configs = np.array(self.configs, dtype=float).reshape(-1, 8)
        configs.setflags(write=False)
        object.__setattr__(self, "configs", configs)
        object.__setattr__(self, "labels", tuple(self.labels))

    def __len__(self) -> int:
        return len(self.labels)

    def permuted(self, order: np.ndarray) -> Domain:
        return Domain(self.configs[order], tuple(self.labels[i] for i in order), self.stats)


def holding_configurations(
    task: Task,
    assembly: str,
    world_T_parts: Mapping[str, Pose],
    checker: DomainChecker,
    params: DomainParams,
    rng_key: tuple,
    world_T_goal: Pose | None = None,
    holders: int = 1,
    lying: bool = False,
) -> Domain:
    """Configurations that hold `assembly` with its parts at `world_T_parts` (the obstacles).

    With `lying` (an initial grasp: the part lies on the floor) a value is kept only if the
    robot can lift the part from it (planners.grasp.liftable).

    A grasp is kept when `holders` robots can hold the assembly at `world_T_goal` (its goal
    frame; default from the parts' poses) with it: alone, or with some partner grasp.
    Each grasp samples its base placements from its own generator (seeded by `rng_key`, the
    part and the grasp index), so a grasp's values do not depend on which other grasps the
    stability check removed: the domain at a lower torque limit is exactly the values of the
    domain at a higher one whose grasps are stable at the lower limit."""
    half = np.asarray(task.cell_size, dtype=float) / 2.0
    stats: dict = dict.fromkeys(DomainStats.__dataclass_fields__, 0)
    mass_com = assembly_mass_com(task, assembly)
    stats["mass_kg"], goal_com = mass_com
    arm = arm_statics()
    stats["torque_limit"] = params.torque_limit
    stats["holders"] = holders
    unstable: list[float] = []
    configs: list[np.ndarray] = []
    labels: list[Label] = []
    parts = task.assembly_parts(assembly)
    if world_T_goal is None:
        world_T_goal = world_T_parts[parts[0]] @ task.goal[parts[0]].inverse()
    every = grasp_labels(task, assembly)
    judge = stable_alone if holders == 1 else stable_with_partner
    stable = dict(
        zip(every, judge(task, assembly, every, world_T_goal, params.torque_limit), strict=True)
    )
    world_com = world_T_goal.apply(goal_com)

    def collide(qs, poses, grasped):
        return _collisions(checker, qs, poses, grasped)

    for part in parts:
        reachable = []
        for gi, grasp in enumerate(task_grasps(task, part)):
            stats["grasps"] += 1
            if not stable[Label(part, gi)]:
                unstable.append(grasp_torque(task, assembly, part, grasp, world_T_goal, mass_com))
                continue
            stats["base_samples"] += params.base_samples
            reachable.append((gi, world_T_parts[part] @ grasp.part_T_tcp))
        tcp_point = {gi: tcp.pos for gi, tcp in reachable}
        rngs = [_variable_rng(params, *rng_key, part, gi) for gi, _ in reachable]
        found = grasp_configurations_batch([tcp for _, tcp in reachable], params.base_samples, rngs)
        for (gi, _), qs in zip(reachable, found, strict=True):
            stats["unreachable"] += max(0, params.base_samples - len(qs))
            if not len(qs):
                continue
            inside = ~np.any(np.abs(qs[:, :2]) > half, axis=1)
            stats["outside_cell"] += int(np.count_nonzero(~inside))
            qs = qs[inside]
            if holders == 1:
                loads = arm.loads(qs, stats["mass_kg"], world_com)
            else:
                loads = arm.loads(qs, stats["mass_kg"] / holders, tcp_point[gi])
            held = loads.max(axis=1) <= params.effort_fraction
            stats["overloaded"] += int(np.count_nonzero(~held))
            qs = qs[held]
            hits = _collisions(checker, qs, world_T_parts, part)
            env, own, other = hits[:, 0], hits[:, 1], hits[:, 2]
            stats["self_collision"] += int(np.count_nonzero(own))
            stats["floor_collision"] += int(np.count_nonzero(env & ~own))
            stats["assembly_collision"] += int(np.count_nonzero(other & ~own & ~env))
            free = ~(env | own | other)
            if lying and free.any():
                lifts = liftable(qs[free], part, world_T_parts[part], collide)
                stats["unliftable"] += int(np.count_nonzero(~lifts))
                free[free] = lifts
            configs.extend(qs[free])
            labels.extend([Label(part, gi)] * int(np.count_nonzero(free)))
    stats["kept"] = len(labels)
    stats["unstable_grasps"] = len(unstable)
    stats["least_unstable_torque"] = min(unstable) if unstable else None
    return Domain(np.array(configs).reshape(-1, 8), labels, DomainStats(**stats))


def _collisions(
    checker: DomainChecker,
    qs: np.ndarray,
    world_T_parts: Mapping[str, Pose],
    grasped: str | None,
) -> np.ndarray:
    """(N, 3) environment, self, assembly answers for the configurations qs: in one batch when
    the checker has `configurations_collisions` (cell.collision), else one query each."""
    batch = getattr(checker, "configurations_collisions", None)
    if batch is not None:
        return np.asarray(batch(qs, world_T_parts, grasped), bool).reshape(-1, 3)
    out = np.zeros((len(qs), 3), bool)
    for i, q in enumerate(qs):
        hits = checker.configuration_collisions(q, world_T_parts, grasped)
        out[i] = hits["environment"], hits["self"], hits["assembly"]
    return out


def operation_part_poses(task: Task, op_index: int) -> dict[str, Pose]:
    """World poses of every part of the operation's output at the operation pose."""
    op = task.sequence[op_index]
    return {p: task.world_T_part(op, p) for p in task.assembly_parts(op.output)}


def handoff_part_poses(task: Task, assembly: str, world_T_goal: Pose) -> dict[str, Pose]:
    """World poses of the assembly's parts when its goal frame is at `world_T_goal`."""
    return {p: world_T_goal @ task.goal[p] for p in task.assembly_parts(assembly)}


def _turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (quaternion) taking unit vector a onto unit vector b."""
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.dot(a, b))
    if s < 1e-12:
        if c > 0:
            return np.array([1.0, 0.0, 0.0, 0.0])
        perp = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0.0, 1.0, 0.0])
        return axis_angle_quat(perp, np.pi)
    return axis_angle_quat(axis, float(np.arctan2(s, c)))


def handoff_frames(
    task: Task, former: int, latter: int, assembly: str, grasps: Iterable[Label] = ()
) -> list[Pose]:
    """Where a giver may carry `assembly` for Algorithm 2 (its goal-frame pose), best first.

    First the paper's single location: the assembly's centre of mass at the task's hand-off
    position, oriented by the hand-off quaternion. Then, only tried when that fails: the
    orientations the assembly has at the former and at the latter operation, and for each
    grasp in `grasps` (the giver's and the taker's) the orientations that turn its approach
    horizontal, where the arm reaches best, towards the four sides, all at the hand-off
    position; last the latter operation's own pose (the taker then holds it where it will be
    used). Kept only where the assembly stays clear of the floor. The hand-off at the former
    operation's site, where its team still holds the assembly, is not a carry frame (see
    planners.grasp_planning).
    """
    _, com = assembly_mass_com(task, assembly)
    site = task.handoff.pos
    orientations = [
        task.handoff.quat,
        task.sequence[former].world_T_goal.quat,
        task.sequence[latter].world_T_goal.quat,
    ]
    for label in grasps:
        goal_T_tcp = task.goal[label.part] @ task_grasps(task, label.part)[label.grasp].part_T_tcp
        approach = goal_T_tcp.rotation[:, 2]
        for side in ((1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)):
            orientations.append(_turn(approach, np.array(side, dtype=float)))
    candidates = [Pose(site - Pose((0, 0, 0), q).apply(com), q) for q in orientations]
    candidates.append(task.sequence[latter].world_T_goal)
    frames: list[Pose] = []
    for frame in candidates:
        if clear_of_floor(task, assembly, frame) and frame not in frames:
            frames.append(frame)
    return frames


def clear_of_floor(task: Task, assembly: str, world_T_goal: Pose) -> bool:
    """Whether the assembly at this pose keeps HANDOFF_FLOOR_CLEARANCE under its lowest point."""
    lowest = min(
        part_lowest_z(task.part(p), world_T_goal @ task.goal[p])
        for p in task.assembly_parts(assembly)
    )
    return lowest >= HANDOFF_FLOOR_CLEARANCE


def label_torque(
    task: Task, assembly: str, label: Label, world_T_goal: Pose, mass_com=None
) -> float:
    """Weight torque (N m) of `assembly` at `world_T_goal` about the TCP of grasp `label`
    (`mass_com`: the assembly's mass and centre of mass, when known)."""
    grasp = task_grasps(task, label.part)[label.grasp]
    return grasp_torque(task, assembly, label.part, grasp, world_T_goal, mass_com)


HANDOFF_FLOOR_CLEARANCE = 0.03
"""An assembly held for a hand-off keeps this much room (m) under its lowest point."""


def _variable_rng(params: DomainParams, *key) -> np.random.Generator:
    digest = hashlib.sha256(json.dumps([params.sampling_seed, *key]).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def build_domains(
    task: Task,
    checker: DomainChecker,
    params: DomainParams = DEFAULT_PARAMS,
    holders: Mapping[tuple[int, str], int] | None = None,
) -> dict[Variable, Domain]:
    """Every variable's domain, in sampling order (deterministic for `params`); the holder
    variables of one input share one domain. Each input gets the fewest holders whose domain
    is not empty: from `holder_counts` (stability alone) up to MAX_HOLDERS, since the stable
    grasps of a large assembly may all be out of reach (near its centre). A given `holders`
    is used as it is."""
    fixed = holders is not None
    if holders is None:
        holders = holder_counts(task, params)
    domains: dict[Variable, Domain] = {}
    with Phase(LOG, "domains", len(task_variables(task)), "variables") as phase:
        for k, op in enumerate(task.sequence):
            poses = operation_part_poses(task, k)
            for a in op.inputs:
                phase.update(note=f"building op {k} {a}")
                n = holders.get((k, a), 1)
                while True:
                    domain = holding_configurations(
                        task, a, poses, checker, params, (k, a), op.world_T_goal, n, op.initial
                    )
                    if len(domain) or fixed or n >= MAX_HOLDERS:
                        break
                    n += 1
                for h in range(n):
                    domains[Variable(k, a, h)] = domain
                phase.advance(note=f"op {k} {a}: {len(domain)} values, {n} holder(s)")
    return domains


def holder_counts(task: Task, params: DomainParams = DEFAULT_PARAMS) -> dict[tuple[int, str], int]:
    """For every (operation, input): the fewest holders whose grasps can hold the input at the
    operation pose (planners.grasp.holders; MAX_HOLDERS where even they cannot, which leaves
    the domain empty and says why)."""
    out = {}
    for k, op in enumerate(task.sequence):
        for a in op.inputs:
            labels = grasp_labels(task, a)
            n = fewest_holders(task, a, labels, op.world_T_goal, params.torque_limit)
            out[(k, a)] = MAX_HOLDERS if n is None else n
    return out


def value_torques(task: Task, v: Variable, domain: Domain) -> np.ndarray:
    """The weight torque (N m) each value of v's domain puts on its gripper at v's operation."""
    pose = task.sequence[v.op].world_T_goal
    mass_com = assembly_mass_com(task, v.assembly)
    return np.array([label_torque(task, v.assembly, lab, pose, mass_com) for lab in domain.labels])


def least_torque_limit(task: Task, domains: Mapping[Variable, Domain]) -> tuple[float, Variable]:
    """The smallest gripper torque limit (N m) at which no domain is empty, and the variable
    that sets it, from domains built at a higher limit (by the subset property of
    holding_configurations, exact for the same sampling); inf when one is empty already."""
    need = {
        v: float(value_torques(task, v, d).min()) if len(d) else math.inf
        for v, d in domains.items()
    }
    worst = max(need, key=need.__getitem__)
    return need[worst], worst


def task_variables(
    task: Task, holders: Mapping[tuple[int, str], int] | None = None
) -> list[Variable]:
    """One variable per (operation, input assembly, holder), in sequence order; `holders`
    gives each input's holders (default 1)."""
    holders = holders or {}
    return [
        Variable(k, a, h)
        for k, op in enumerate(task.sequence)
        for a in op.inputs
        for h in range(holders.get((k, a), 1))
    ]


def handoff_domain(
    task: Task,
    assembly: str,
    world_T_goal: Pose,
    checker: DomainChecker,
    params: DomainParams = DEFAULT_PARAMS,
    holders: int = 1,
) -> Domain:
    """Configurations holding `assembly` with its goal frame at `world_T_goal` (Q of
    Algorithm 2; with `holders` 2, of a holder swap), without those that stand on a part
    still lying on the floor: every part outside the assembly is taken to lie at its initial
    pose (a robot standing on one would push it away in physics)."""
    key = ("handoff", assembly, world_T_goal.pos.tolist(), world_T_goal.quat.tolist())
    poses = handoff_part_poses(task, assembly, world_T_goal)
    domain = holding_configurations(
        task, assembly, poses, checker, params, key, world_T_goal, holders
    )
    keep = clear_of_lying_parts(task, assembly, domain.configs, checker)
    stats = replace(
        domain.stats,
        lying_part_collision=int(np.count_nonzero(~keep)),
        kept=int(np.count_nonzero(keep)),
    )
    labels = tuple(lab for lab, k in zip(domain.labels, keep, strict=True) if k)
    return Domain(domain.configs[keep], labels, stats)


def clear_of_lying_parts(
    task: Task, assembly: str, configs: np.ndarray, checker: DomainChecker
) -> np.ndarray:
    """Which configurations touch no part outside `assembly` at its initial pose. Bounding
    circles seen from above (the checker's robot `bounds` when it has them) skip the far parts;
    one MuJoCo pass answers for the near ones (a batch per set of near parts)."""
    inside = set(task.assembly_parts(assembly))
    lying = [p for p in task.parts if p.name not in inside]
    keep = np.ones(len(configs), bool)
    if not lying or len(configs) == 0:
        return keep
    near = near_parts(configs, lying, getattr(checker, "bounds", None))
    rows = np.flatnonzero(near.any(axis=1))
    patterns, group = np.unique(near[rows], axis=0, return_inverse=True)
    for g, pattern in enumerate(patterns):
        mine = rows[group.reshape(-1) == g]
        poses = {p.name: p.world_T_initial for p, n in zip(lying, pattern, strict=True) if n}
        keep[mine] = ~_collisions(checker, configs[mine], poses, None)[:, 2]
    return keep


def near_parts(configs: np.ndarray, parts, bounds) -> np.ndarray:
    """(configs x parts) whether a robot's bounding spheres may reach a part's bounding sphere
    at its initial pose, seen from above (heights left out, which only errs towards near);
    all True without bounds."""
    if bounds is None or not parts:
        return np.ones((len(configs), len(parts)), bool)
    sph = np.asarray(bounds.spheres, dtype=float)
    c, s = np.cos(configs[:, 2])[:, None], np.sin(configs[:, 2])[:, None]
    x = configs[:, :1] + c * sph[None, :, 0] - s * sph[None, :, 1]
    y = configs[:, 1:2] + s * sph[None, :, 0] + c * sph[None, :, 1]
    centres = np.array([p.world_T_initial.pos[:2] for p in parts])
    radii = np.array(
        [
            max(float(np.linalg.norm(g.part_T_geom.pos) + np.linalg.norm(g.size)) for g in p.geoms)
            for p in parts
        ]
    )
    dist = np.hypot(
        x[:, :, None] - centres[None, None, :, 0], y[:, :, None] - centres[None, None, :, 1]
    )
    gap = dist - sph[None, :, 3, None] - radii[None, None, :]
    return (gap <= 0.0).any(axis=1)


def shuffled(domains: Mapping[Variable, Domain], seed: int) -> dict[Variable, Domain]:
    """The same domains with each value order shuffled by `seed` (seed 0 shuffles too)."""
    rng = np.random.default_rng(seed)
    return {v: d.permuted(rng.permutation(len(d))) for v, d in domains.items()}


def default_cache_dir() -> Path:
    env = os.environ.get("ASSEMBLY_CELL_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "assembly-cell" / "domains"


def cache_key(task: Task, params: DomainParams, salt: str = "") -> str:
    """Hash of everything a domain depends on: the task, the parameters, the robot model and
    its scene (shapes, TCP, collision classes) and the modules that sample and check values."""
    from assembly_cell import models

    h = hashlib.sha256()
    h.update(dumps_task(task).encode())
    h.update(json.dumps(asdict(params), sort_keys=True).encode())
    h.update(f"{DOMAIN_FORMAT}:{salt}".encode())
    h.update(models.YOUBOT_XML.read_bytes())
    h.update(models.YOUBOT_SCENE_XML.read_bytes())
    modules = (
        kinematics,
        statics,
        scenario_grasps,
        scenario_geometry,
        holders_module,
        liftable_module,
        sys.modules[__name__],
    )
    for module in modules:
        h.update(Path(module.__file__).read_bytes())
    return h.hexdigest()[:32]


def _save(path: Path, domains: Mapping[str, Domain]) -> None:
    names = list(domains)
    meta = {
        "names": names,
        "labels": [[[lab.part, lab.grasp] for lab in domains[n].labels] for n in names],
        "stats": [asdict(domains[n].stats) for n in names],
    }
    arrays = {f"c{i}": domains[n].configs for i, n in enumerate(names)}
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
    write_bytes_atomic(path, buffer.getvalue())


def _load(path: Path) -> dict[str, Domain] | None:
    """The cached domains, or None when the entry is missing or unreadable (then rebuilt)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            return {
                n: Domain(
                    z[f"c{i}"],
                    [Label(str(p), int(g)) for p, g in meta["labels"][i]],
                    DomainStats(**meta["stats"][i]),
                )
                for i, n in enumerate(meta["names"])
            }
    except Exception:
        return None


def _var_name(v: Variable) -> str:
    return f"{v.op}:{v.assembly}" + (f"#{v.holder}" if v.holder else "")


@dataclass
class DomainCache:
    """Domains on disk, keyed by task content and parameters; safe to delete at any time."""

    directory: Path | None = None
    hits: int = 0
    builds: int = 0
    build_s: float = 0.0

    def __post_init__(self):
        if self.directory is None:
            self.directory = default_cache_dir()

    def domains(
        self, task: Task, checker: DomainChecker, params: DomainParams = DEFAULT_PARAMS
    ) -> dict[Variable, Domain]:
        path = self.directory / f"{task.name}-{cache_key(task, params)}.npz"
        cached = _load(path)
        if cached is not None:
            holders = {}
            for d_name, d in cached.items():
                op, rest = d_name.split(":", 1)
                holders[(int(op), rest.split("#")[0])] = d.stats.holders
            by_name = {_var_name(v): v for v in task_variables(task, holders)}
            if set(cached) == set(by_name):
                self.hits += 1
                return {by_name[n]: d for n, d in cached.items()}
        t0 = time.perf_counter()
        built = build_domains(task, checker, params)
        self.build_s += time.perf_counter() - t0
        self.builds += 1
        _save(path, {_var_name(v): d for v, d in built.items()})
        return built

    def input_domain(
        self,
        task: Task,
        op_index: int,
        assembly: str,
        holders: int,
        checker: DomainChecker,
        params: DomainParams = DEFAULT_PARAMS,
    ) -> Domain:
        """The domain of one input at its operation for `holders` holders (the planner's
        retry when the fewest holders with a domain leave the operation without a
        collision-free assignment)."""
        where = f"input:{op_index}:{assembly}:holders={holders}"
        path = self.directory / f"{task.name}-{cache_key(task, params, where)}.npz"
        cached = _load(path)
        if cached is not None and set(cached) == {assembly}:
            self.hits += 1
            return cached[assembly]
        t0 = time.perf_counter()
        op = task.sequence[op_index]
        built = holding_configurations(
            task,
            assembly,
            operation_part_poses(task, op_index),
            checker,
            params,
            (op_index, assembly),
            op.world_T_goal,
            holders,
            op.initial,
        )
        self.build_s += time.perf_counter() - t0
        self.builds += 1
        _save(path, {assembly: built})
        return built

    def handoff(
        self,
        task: Task,
        assembly: str,
        world_T_goal: Pose,
        checker: DomainChecker,
        params: DomainParams = DEFAULT_PARAMS,
        holders: int = 1,
    ) -> Domain:
        where = f"handoff:{assembly}:{world_T_goal.pos.tolist()}:{world_T_goal.quat.tolist()}"
        if holders != 1:
            where += f":holders={holders}"
        path = self.directory / f"{task.name}-{cache_key(task, params, where)}.npz"
        cached = _load(path)
        if cached is not None and set(cached) == {assembly}:
            self.hits += 1
            return cached[assembly]
        t0 = time.perf_counter()
        built = handoff_domain(task, assembly, world_T_goal, checker, params, holders)
        self.build_s += time.perf_counter() - t0
        self.builds += 1
        _save(path, {assembly: built})
        return built
