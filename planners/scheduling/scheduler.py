"""From an allocation to a schedule: every motion planned, steps in execution order.

The cell is tracked symbolically while planning (`state.CellState`); the allocation's events
(`events`) are planned one after the other, each move by the move cascade (`cascade`: straight,
dog-leg, base legs, RRT-Connect), released robots parked or left waiting (`parking`). Finally
consecutive moves of different robots that keep clear of each other run in parallel
(`ParallelPacker`).

A move that cannot be planned raises `MotionPlanningError`, which names the move and, when the
move ends at (or leaves from) a plan's configuration, the domain value to exclude before planning
grasps again.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.steps import Schedule
from assembly_cell.cell.world import parking_configurations
from assembly_cell.planners.motion.clearance import Clearance
from assembly_cell.planners.motion.parallel import ParallelPacker
from assembly_cell.planners.scheduling.allocation import Allocation
from assembly_cell.planners.scheduling.cascade import MoveCascade
from assembly_cell.planners.scheduling.easing import eased
from assembly_cell.planners.scheduling.errors import (
    ExcludeKey,
    MotionPlanningError,
    exclude_key_handoff,
    exclude_key_variable,
)
from assembly_cell.planners.scheduling.events import EventSequence
from assembly_cell.planners.scheduling.nearby import NearbyPoses
from assembly_cell.planners.scheduling.params import ScheduleParams
from assembly_cell.planners.scheduling.parking import Parking
from assembly_cell.planners.scheduling.results import RRT_METHODS, MoveStat, ScheduleResult
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.progress import Phase
from assembly_cell.scenarios.task import Task

LOG = logging.getLogger("assembly_cell.planners.scheduling")

__all__ = [
    "RRT_METHODS",
    "ExcludeKey",
    "MotionPlanningError",
    "MoveStat",
    "ScheduleParams",
    "ScheduleResult",
    "Scheduler",
    "build_schedule",
    "eased",
    "exclude_key_handoff",
    "exclude_key_variable",
]


class Scheduler:
    """The scheduling parts wired on one task's collision checker: the move cascade, the poses
    near a configuration, parking, the event sequence. `spots` are the parking configurations
    (robots x 8; default the task's parking spots), where every robot starts and ends."""

    def __init__(
        self,
        task: Task,
        checker: CollisionChecker,
        params: ScheduleParams | None = None,
        *,
        seed: int = 0,
        spots: np.ndarray | None = None,
    ):
        self.task = task
        self.checker = checker
        self.p = params or ScheduleParams()
        self.spots = (
            parking_configurations(task.robots, task.cell_size)
            if spots is None
            else np.asarray(spots, dtype=float)
        )
        self.clearance = (
            Clearance(task, checker.pair_world.robot_xml, self.p.clearance_m)
            if self.p.clearance_m > 0
            else None
        )
        self.cascade = MoveCascade(task, checker, self.p, self.clearance, seed)
        self.nearby = NearbyPoses(self.cascade)
        self.parking = Parking(self.cascade, self.nearby, self.spots)
        self.events = EventSequence(task, self.cascade, self.nearby, self.parking)

    def initial_state(self) -> CellState:
        """Every robot at its spot, every part where it starts."""
        return CellState.initial(self.task, self.spots)

    def build(self, allocation: Allocation) -> ScheduleResult:
        """Plan every event of `allocation`, then pack compatible moves in parallel. A move
        without path ends the "moves" phase (saying so) before it propagates, so that the
        progress shown while the grasps are planned again is not this phase's."""
        clock = time.perf_counter()
        self.cascade.attempts = 0
        state = self.initial_state()
        with Phase(LOG, "moves", len(allocation.events), "events") as phase:
            for e in allocation.events:
                try:
                    self.events.run(state, e)
                except MotionPlanningError as exc:
                    phase.end(
                        note=f"{len(state.stats)} moves planned, stopped: no path for '{exc.move}'"
                    )
                    raise
                phase.advance(note=f"{len(state.stats)} moves planned")
        steps = state.steps
        if self.p.parallel and self.clearance is not None:
            steps = ParallelPacker(self.task, self.checker, self.clearance, self.p).pack(
                state.steps, state.carried
            )
        schedule = Schedule(self.spots, tuple(steps))
        elapsed = time.perf_counter() - clock
        return ScheduleResult(schedule, tuple(state.stats), elapsed, tuple(state.waits))


def build_schedule(
    task: Task,
    allocation: Allocation,
    checker: CollisionChecker,
    params: ScheduleParams | None = None,
    *,
    seed: int = 0,
) -> ScheduleResult:
    """Plan every move of `allocation` and lay the steps out in execution order."""
    return Scheduler(task, checker, params, seed=seed).build(allocation)
