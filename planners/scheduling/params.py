"""The scheduler's settings: planning budgets, resolutions, clearances, speeds, packing."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from assembly_cell.planners.motion.planner_names import (
    DEFAULT_MOTION_PLANNER,
    check_motion_planner,
)
from assembly_cell.planners.motion.planning import Resolution


@dataclass(frozen=True)
class ScheduleParams:
    """Motion planning settings for scheduling (SI units: m, s, rad).

    Attributes:
        motion_planner: the OMPL planner (planners.motion.planner_names) of the cascade's
            sampling-based searches, the base-only one and the full 8-D one; RRT-Connect, the
            design's, by default. The budgets below (`rrt_*`, `base_rrt_*`) hold for any.
        rrt_checks: validity checks (count) a full 8-D RRT-Connect may spend on one move; a
            budget of checks rather than time, so a schedule does not depend on the machine.
        rrt_time_s: wall-clock limit (s) of one full RRT-Connect search, a safety net.
        approach_m: distance (m) a pre-grasp pose is backed off along the TCP z axis; also
            the height a picked part is lifted by.
        insert_m: distance (m) an input is held away from (or above) its place before it is
            brought in on a straight TCP line.
        settle_s: time (s) every move holds its end before the next step.
        resolution: largest motion (m of base, rad otherwise) between validity checks of an
            ordinary move.
        fine_resolution: the same for fine moves (straight TCP lines, lowering, backing out).
        coarse_resolution: the resolution a long move's RRT-Connect is tried at first (its
            path then checked at `resolution`); None plans at `resolution` only.
        coarse_min_m: base travel (m) from which a move counts as long.
        park_spots: free parking spots (count) tried, nearest first, before a robot waits.
        base_rrt_checks: validity checks (count) the 3-D base-only RRT-Connect may spend.
        base_rrt_time_s: wall-clock limit (s) of one base-only RRT-Connect search.
        back_out_m: distances (m) along a straight base line tried, in order, to get out of a
            structure or to find the way into one.
        back_out_directions: directions (count, evenly around) tried for such a line after
            the part's axes.
        speed_scale: factor (1) on every speed below.
        joint_velocity: largest joint speed (rad/s) of the arm.
        base_speed: largest base speed (m/s).
        base_yaw_rate: largest base yaw rate (rad/s).
        fine_speed: factor (1) on the speeds of fine moves (cartesian, scripted, slide).
        ease_s: time (s) a move's speed ramps up at its start and down at its end.
        clearance_m: distance (m) moves keep from standing robots and resting parts; 0 turns
            clearance off (and with it parallel packing).
        near_clearance_m: the smaller distance (m) kept near a move's ends.
        near_end_m: base distance (m) from a move's end within which `near_clearance_m`
            applies.
        unstick_m: height (m) a just-grasped part is first lifted straight up, unchecked, off
            its floor contact.
        lift_reach_m: outward distances (m) of the TCP tried when lifting a part clear of the
            chassis.
        slide_out_m: farthest (m) the TCP slides a just-lifted part outward, at `unstick_m`
            above the floor, when no lift rises clear of the chassis from where it was
            grasped (the part lies partly under it).
        reorders: times (count) the inputs of an operation are brought in another order when
            one finds no path.
        raise_base_m: base offsets (m, along and across the arm) tried for a raised pose.
        parallel: whether consecutive moves of different robots are packed to run together.
        parallel_dt_s: time step (s) at which packed moves are checked for clearance.
        parallel_delays: start delays tried for a packed move, as fractions (1) of the
            group's span.
    """

    motion_planner: str = DEFAULT_MOTION_PLANNER
    rrt_checks: int = 20000
    rrt_time_s: float = 10.0
    approach_m: float = 0.08
    insert_m: float = 0.06
    settle_s: float = 0.3
    resolution: Resolution = field(
        default_factory=lambda: Resolution(base_m=0.02, angle_rad=math.radians(3.0))
    )
    fine_resolution: Resolution = field(
        default_factory=lambda: Resolution(base_m=0.01, angle_rad=math.radians(1.0))
    )
    coarse_resolution: Resolution | None = field(
        default_factory=lambda: Resolution(base_m=0.05, angle_rad=math.radians(6.0))
    )
    coarse_min_m: float = 1.0
    park_spots: int = 3
    base_rrt_checks: int = 6000
    base_rrt_time_s: float = 5.0
    back_out_m: tuple[float, ...] = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6)
    back_out_directions: int = 16
    speed_scale: float = 1.0
    joint_velocity: float = 0.8
    base_speed: float = 0.8
    base_yaw_rate: float = 1.0
    fine_speed: float = 0.5
    ease_s: float = 0.6
    clearance_m: float = 0.03
    near_clearance_m: float = 0.01
    near_end_m: float = 0.3
    unstick_m: float = 0.005
    lift_reach_m: tuple[float, ...] = (0.0, 0.02, 0.04, 0.07, 0.1)
    slide_out_m: float = 0.3
    reorders: int = 4
    raise_base_m: tuple[float, ...] = (0.0, -0.05, 0.05, -0.1, 0.1, -0.15, 0.15)
    parallel: bool = True
    parallel_dt_s: float = 0.02
    parallel_delays: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75)

    def __post_init__(self):
        check_motion_planner(self.motion_planner)
