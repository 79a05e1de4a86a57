"""CSP domains: for every variable, the robot configurations that grasp its assembly.

A value is a configuration q = (x, y, yaw, q1..q5) and the `Label` (part, grasp) it realises:
every grasp of every part of the assembly, several base placements per grasp through the
analytic IK, kept only if stable, within the cell, free of self-collision, of the floor and of
the operation's whole output assembly at the operation pose (the grasped part's contact with
the fingers excepted). Domains are deterministic for the sampling parameters, cached on disk
keyed by the task's content and those parameters, and shuffled per run by the run's seed, as
in the paper's experiments.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from cell import kinematics
from cell.kinematics import grasp_configurations
from planners.csp import Label, Variable
from scenarios.files import write_bytes_atomic
from scenarios.geometry import assembly_mass_com, part_lowest_z
from scenarios.grasps import grasp_is_stable
from scenarios.poses import Pose, axis_angle_quat
from scenarios.task import Task
from scenarios.taskfile import dumps_task

DOMAIN_FORMAT = 2
"""Bumped whenever the sampling or the filters change, so stale cache entries are ignored."""


class DomainChecker(Protocol):
    """The collision query a domain needs (cell.collision answers it with MuJoCo)."""

    def configuration_collisions(
        self, q: np.ndarray, world_T_parts: Mapping[str, Pose], grasped: str
    ) -> dict[str, bool]:
        """{"environment", "self", "assembly"} answers for q from one collision pass."""
        ...


@dataclass(frozen=True)
class DomainParams:
    """How densely grasping configurations are sampled; part of the cache key."""

    base_samples: int = 24
    sampling_seed: int = 0


DEFAULT_PARAMS = DomainParams()


@dataclass(frozen=True)
class DomainStats:
    """How a domain was built: what was tried and what removed the rest."""

    grasps: int = 0
    unstable_grasps: int = 0
    base_samples: int = 0
    unreachable: int = 0
    outside_cell: int = 0
    self_collision: int = 0
    floor_collision: int = 0
    assembly_collision: int = 0
    kept: int = 0

    def explain(self, what: str) -> str:
        return (
            f"{what} has an empty domain: {self.grasps} grasps ({self.unstable_grasps} unstable) "
            f"x {self.base_samples} base samples tried; removed: {self.unreachable} out of reach "
            f"or joint limits, {self.outside_cell} outside the cell, {self.self_collision} "
            f"self-collision, {self.floor_collision} floor collision, {self.assembly_collision} "
            "assembly collision; raise --base-samples, add grasps or move the operation pose"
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
    rng: np.random.Generator,
) -> Domain:
    """Configurations that hold `assembly` with its parts at `world_T_parts` (the obstacles)."""
    half = np.asarray(task.cell_size, dtype=float) / 2.0
    stats = dict.fromkeys(DomainStats.__dataclass_fields__, 0)
    configs: list[np.ndarray] = []
    labels: list[Label] = []
    for part in task.assembly_parts(assembly):
        for gi, grasp in enumerate(task.grasps(part)):
            stats["grasps"] += 1
            world_T_goal = world_T_parts[part] @ task.goal[part].inverse()
            if not grasp_is_stable(task, assembly, part, grasp, world_T_goal):
                stats["unstable_grasps"] += 1
                continue
            world_T_tcp = world_T_parts[part] @ grasp.part_T_tcp
            stats["base_samples"] += params.base_samples
            candidates = grasp_configurations(world_T_tcp, params.base_samples, rng)
            stats["unreachable"] += max(0, params.base_samples - len(candidates))
            for q in candidates:
                if np.any(np.abs(q[:2]) > half):
                    stats["outside_cell"] += 1
                    continue
                hits = checker.configuration_collisions(q, world_T_parts, part)
                if hits["self"]:
                    stats["self_collision"] += 1
                elif hits["environment"]:
                    stats["floor_collision"] += 1
                elif hits["assembly"]:
                    stats["assembly_collision"] += 1
                else:
                    configs.append(q)
                    labels.append(Label(part, gi))
    stats["kept"] = len(labels)
    return Domain(np.array(configs).reshape(-1, 8), labels, DomainStats(**stats))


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
    """Where Algorithm 2 may hold `assembly` (its goal-frame pose), best guesses first.

    First the paper's single location: the assembly's centre of mass at the task's hand-off
    position, oriented by the hand-off quaternion. Then, only tried when that fails: the
    orientations the assembly has at the former and at the latter operation, and for each
    grasp in `grasps` (the giver's and the taker's) the orientations that turn its approach
    horizontal, where the arm reaches best, towards the four sides. All at the hand-off
    position, kept only where the assembly stays clear of the floor.
    """
    _, com = assembly_mass_com(task, assembly)
    site = task.handoff.pos
    orientations = [
        task.handoff.quat,
        task.sequence[former].world_T_goal.quat,
        task.sequence[latter].world_T_goal.quat,
    ]
    for label in grasps:
        goal_T_tcp = task.goal[label.part] @ task.grasps(label.part)[label.grasp].part_T_tcp
        approach = goal_T_tcp.rotation[:, 2]
        for side in ((1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)):
            orientations.append(_turn(approach, np.array(side, dtype=float)))
    frames: list[Pose] = []
    for quat in orientations:
        rotated = Pose((0, 0, 0), quat)
        frame = Pose(site - rotated.apply(com), quat)
        lowest = min(
            part_lowest_z(task.part(p), frame @ task.goal[p]) for p in task.assembly_parts(assembly)
        )
        if lowest >= HANDOFF_FLOOR_CLEARANCE and frame not in frames:
            frames.append(frame)
    return frames


HANDOFF_FLOOR_CLEARANCE = 0.03
"""An assembly held for a hand-off keeps this much room (m) under its lowest point."""


def _variable_rng(params: DomainParams, *key) -> np.random.Generator:
    digest = hashlib.sha256(json.dumps([params.sampling_seed, *key]).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def build_domains(
    task: Task, checker: DomainChecker, params: DomainParams = DEFAULT_PARAMS
) -> dict[Variable, Domain]:
    """Every variable's domain, in sampling order (deterministic for `params`)."""
    domains: dict[Variable, Domain] = {}
    for v in task_variables(task):
        poses = operation_part_poses(task, v.op)
        rng = _variable_rng(params, v.op, v.assembly)
        domains[v] = holding_configurations(task, v.assembly, poses, checker, params, rng)
    return domains


def task_variables(task: Task) -> list[Variable]:
    """One variable per (operation, input assembly), in sequence order."""
    return [Variable(k, a) for k, op in enumerate(task.sequence) for a in op.inputs]


def handoff_domain(
    task: Task,
    assembly: str,
    world_T_goal: Pose,
    checker: DomainChecker,
    params: DomainParams = DEFAULT_PARAMS,
) -> Domain:
    """Configurations holding `assembly` with its goal frame at `world_T_goal` (Q of
    Algorithm 2)."""
    rng = _variable_rng(params, "handoff", assembly, world_T_goal.pos.tolist())
    poses = handoff_part_poses(task, assembly, world_T_goal)
    return holding_configurations(task, assembly, poses, checker, params, rng)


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
    from models import YOUBOT_XML

    h = hashlib.sha256()
    h.update(dumps_task(task).encode())
    h.update(json.dumps(asdict(params), sort_keys=True).encode())
    h.update(f"{DOMAIN_FORMAT}:{salt}".encode())
    h.update(YOUBOT_XML.read_bytes())
    for module in (kinematics, sys.modules[__name__]):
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
    return f"{v.op}:{v.assembly}"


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
        by_name = {_var_name(v): v for v in task_variables(task)}
        if cached is not None and set(cached) == set(by_name):
            self.hits += 1
            return {by_name[n]: d for n, d in cached.items()}
        t0 = time.perf_counter()
        built = build_domains(task, checker, params)
        self.build_s += time.perf_counter() - t0
        self.builds += 1
        _save(path, {_var_name(v): d for v, d in built.items()})
        return built

    def handoff(
        self,
        task: Task,
        assembly: str,
        world_T_goal: Pose,
        checker: DomainChecker,
        params: DomainParams = DEFAULT_PARAMS,
    ) -> Domain:
        where = f"handoff:{assembly}:{world_T_goal.pos.tolist()}:{world_T_goal.quat.tolist()}"
        path = self.directory / f"{task.name}-{cache_key(task, params, where)}.npz"
        cached = _load(path)
        if cached is not None and set(cached) == {assembly}:
            self.hits += 1
            return cached[assembly]
        t0 = time.perf_counter()
        built = handoff_domain(task, assembly, world_T_goal, checker, params)
        self.build_s += time.perf_counter() - t0
        self.builds += 1
        _save(path, {assembly: built})
        return built
