"""What a physics run is asked (ExecutionParams: timing, tolerances, noise) and what it did
(ExecutionRecord); cell.physics runs it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from assembly_cell.cell.carry_watch import CarryRecord
from assembly_cell.cell.success import weld_groups
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose


@dataclass(frozen=True)
class ExecutionParams:
    """Timing and tolerances of physics execution."""

    grip_s: float = 0.25
    """Simulated time (s) a grasp, release or fasten takes (fingers close or open)."""
    fasten_position_m: float = 0.005
    """Largest position error (m) of two parts' relative pose that a fasten accepts."""
    fasten_angle_deg: float = 3.0
    """Largest angle error (deg) of two parts' relative pose that a fasten accepts."""
    drop_m: float = 0.05
    """A picked part no gripper holds that falls this far (m) counts as dropped."""
    check_every: int = 10
    """Physics steps (count) between drop checks."""
    frame_every: int = 13
    """Physics steps (count) between frame callbacks: 13 is about 30 frames per simulated
    second at the model's 2.5 ms."""
    max_sim_s: float = 3600.0
    """Simulated time budget (s) of one run."""
    feedforward: bool = True
    """Whether joint commands lead the path by each joint's servo lag (flag; see _leads)."""
    sleep: bool = True
    """Whether MuJoCo's sleeping is on during the run (flag)."""
    correct: bool = True
    """Whether approaches and insertions are corrected from sensed poses (flag)."""
    compensate_base: bool = True
    """Whether the executor senses each base after its moves (motion capture, the sensing
    noise) and the arm makes up for the base's tracking error (flag; needs `correct`)."""
    sensor_noise_m: float = 0.0
    """Standard deviation (m) of the sensed positions of parts."""
    sensor_noise_deg: float = 0.0
    """Standard deviation (deg) of the sensed orientations of parts."""
    part_noise_m: float = 0.0
    """Standard deviation (m) of the parts' initial x and y about the plan's."""
    part_noise_deg: float = 0.0
    """Standard deviation (deg) of the parts' initial yaw about the plan's."""
    base_noise_m: float = 0.0
    """Standard deviation (m) of a base's tracking error in x and y: drawn anew for every
    move that drives the base, blended in over it and kept while the base stands."""
    base_noise_deg: float = 0.0
    """Standard deviation (deg) of a base's tracking error in yaw (as base_noise_m)."""
    noise_seed: int = 0
    """Seed of the noise (integer)."""

    def __post_init__(self):
        noises = ("sensor_noise_m", "sensor_noise_deg", "part_noise_m", "part_noise_deg")
        for name in (*noises, "base_noise_m", "base_noise_deg"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise InputError(f"ExecutionParams.{name} must be >= 0, got {value!r}")
        for name in ("grip_s", "fasten_position_m", "fasten_angle_deg", "drop_m", "max_sim_s"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise InputError(f"ExecutionParams.{name} must be positive, got {value!r}")
        for name in ("check_every", "frame_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"ExecutionParams.{name} must be a positive integer")


@dataclass(frozen=True)
class ExecutionRecord:
    """What physics did: steps carried out, contacts, drops, final part poses, timings."""

    steps_done: int
    steps_total: int
    robot_contacts: int
    dropped: tuple[str, ...]
    failure: str | None
    world_T_parts: dict[str, Pose] = field(repr=False)
    active_joints: tuple[tuple[str, str], ...]
    sim_s: float
    physics_steps: int
    wall_s: float
    contact_pairs: tuple[tuple[str, str], ...] = ()
    contacts_by_step: dict[int, int] = field(default_factory=dict)
    fasten_errors: tuple[tuple[str, str, float, float], ...] = ()
    grasp_errors: tuple[tuple[int, str, float, float], ...] = ()
    peak_effort: tuple[tuple[float, ...], ...] = ()
    peak_demand: tuple[tuple[float, ...], ...] = ()
    corrections: tuple[tuple[int, str, float], ...] = ()
    carries: tuple[CarryRecord, ...] = ()
    """Every carry by several holders (cell.carry_watch): pose errors, joint loads."""

    @property
    def realtime_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else math.inf

    @property
    def weld_groups(self) -> list[frozenset[str]]:
        return weld_groups(self.world_T_parts, self.active_joints)
