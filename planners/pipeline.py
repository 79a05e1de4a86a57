"""The execution pipeline: plan -> allocation -> schedule (motions) -> physics -> result.

`execute_plan` runs a grasp plan in MuJoCo physics and judges it (docs/design.md, "Execution");
`plan_and_schedule` plans the grasps and every motion and, when a move has no path, drops the
configuration it ends at from its domain and plans the grasps again (the paper's section 7
remedy), a few times at most, through planners.grasp.exclusion's `ExcludingDomainCache`; its
final plan is one that `execute_plan` schedules the same way. `run_task` is
plan_and_schedule, then physics. The hand-off rules physics needs (no hand-off value on a part
lying on the floor, room between giver and taker) live in the domains and in Algorithm 2
(planners.grasp), so every caller gets them. Result types are in planners.results; video and
viewer in cell.video.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.physics import ExecutionParams
from assembly_cell.cell.video import NO_VIEW, ViewOptions, require_display, run_physics
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.config import DEFAULT_PLANNING, PlanningConfig
from assembly_cell.planners.grasp.domains import DomainCache
from assembly_cell.planners.grasp.exclusion import ExcludingDomainCache
from assembly_cell.planners.grasp.handoff_gap import HandoffGap
from assembly_cell.planners.grasp.plan_file import Plan
from assembly_cell.planners.grasp.planning import plan_task
from assembly_cell.planners.motion.saved import SavedMotions
from assembly_cell.planners.results import (
    ExecutionResult,
    RunResult,
    ScheduledPlan,
    failed_before_physics,
    judge_record,
)
from assembly_cell.planners.scheduling.allocation import Allocation, allocate
from assembly_cell.planners.scheduling.results import MoveStat
from assembly_cell.planners.scheduling.scheduler import (
    MotionPlanningError,
    ScheduleParams,
    ScheduleResult,
    build_schedule,
)
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.task import Task

DEFAULT_REPLANS = 3
"""Most replans (count) after moves without path."""


@dataclass
class CellSession:
    """The execution world and the collision checker of one task, built once and reused."""

    task: Task
    world: World = None
    checker: CollisionChecker = None
    _handoff_gap: HandoffGap | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        if self.world is None:
            self.world = World(self.task)
        if self.checker is None:
            self.checker = CollisionChecker(self.world)

    @property
    def handoff_gap(self) -> HandoffGap:
        """Algorithm 2's giver-taker gap for this task, kept across replans (its distances are
        memoised)."""
        if self._handoff_gap is None:
            self._handoff_gap = HandoffGap.for_checker(self.task, self.checker)
        return self._handoff_gap


def prepare(
    task: Task,
    plan: Plan,
    session: CellSession,
    *,
    seed: int = 0,
    schedule_params: ScheduleParams | None = None,
) -> tuple[Allocation, ScheduleResult]:
    """Allocation and schedule of a plan (MotionPlanningError when a move has no path)."""
    allocation = allocate(task, plan)
    sched = build_schedule(task, allocation, session.checker, schedule_params, seed=seed)
    return allocation, sched


def with_motions(plan: Plan, sched: ScheduleResult, motion_planner: str) -> Plan:
    """The plan carrying its schedule's timed trajectories (what `plan --motions` saves)."""
    moves = tuple((m.name, m.method, m.planning_s, m.checks, m.duration_s) for m in sched.moves)
    saved = SavedMotions(motion_planner, sched.schedule, moves, sched.motion_s, sched.waits)
    return replace(plan, motions=saved)


def saved_schedule(saved: SavedMotions) -> ScheduleResult:
    """The schedule result of a plan's saved motions: nothing is planned again, so its
    scheduling time is 0 s (the moves keep how they were found when the plan was made)."""
    stats = tuple(MoveStat(*m) for m in saved.moves)
    return ScheduleResult(saved.schedule, stats, 0.0, saved.waits)


def execute_plan(
    task: Task,
    plan: Plan,
    *,
    seed: int = 0,
    session: CellSession | None = None,
    schedule_params: ScheduleParams | None = None,
    execution_params: ExecutionParams | None = None,
    view: ViewOptions = NO_VIEW,
) -> ExecutionResult:
    """Allocate robots, plan every move (or take the plan's saved motions, planning nothing),
    run the schedule in physics and judge the result.

    `view` says how the run is watched (cell.video.ViewOptions: video, viewer, speedup, the
    longest video; InputError for a viewer without display). Planning failures before
    physics are reported as an unsuccessful result with the failure named.
    """
    session = session or CellSession(task)
    require_display(view)
    clock = time.perf_counter()
    try:
        if plan.motions is not None:
            allocation, sched = allocate(task, plan), saved_schedule(plan.motions)
        else:
            allocation, sched = prepare(
                task, plan, session, seed=seed, schedule_params=schedule_params
            )
    except InfeasibleError as exc:
        return failed_before_physics(str(exc), time.perf_counter() - clock)
    record = run_physics(session.world, sched.schedule, execution_params, view)
    return judge_record(task, record, sched, allocation)


def plan_and_schedule(
    task: Task,
    planning: PlanningConfig = DEFAULT_PLANNING,
    *,
    max_replans: int = DEFAULT_REPLANS,
    session: CellSession | None = None,
    cache: DomainCache | None = None,
    schedule_params: ScheduleParams | None = None,
    progress: Callable[[str], None] | None = None,
    plan_progress: Callable[[int, float], None] | None = None,
) -> ScheduledPlan:
    """plan_task + allocate + schedule (every motion), replanning on a move without path: the
    configuration it ends at is dropped from its domain and the grasps are planned again, up
    to `max_replans` times. The final plan is one `execute_plan` schedules the same way (same
    seed), so it is the plan to save. InfeasibleError from grasp planning propagates (a
    regrasp without hand-off chain or swap after plan_task's own replans, which drop the grasps
    it needed); a move still without path, or another scheduling failure, is named in
    `failure`."""
    session = session or CellSession(task)
    base = cache or DomainCache()
    excl = ExcludingDomainCache(directory=base.directory)
    say = progress or (lambda message: None)
    seed = planning.seed
    planning_s = motion_s = 0.0
    failed: list[str] = []
    result = None

    def unsuccessful(message: str, attempt: int) -> ScheduledPlan:
        return ScheduledPlan(
            result,
            None,
            None,
            tuple(excl.excluded),
            attempt,
            planning_s,
            motion_s,
            tuple(failed),
            message,
        )

    for attempt in range(max_replans + 1):
        t0 = time.perf_counter()
        result = plan_task(
            task,
            session.checker,
            planning,
            cache=excl,
            progress=plan_progress,
            handoff_gap=session.handoff_gap,
        )
        planning_s += time.perf_counter() - t0
        t1 = time.perf_counter()
        try:
            allocation, sched = prepare(
                task, result.plan, session, seed=seed, schedule_params=schedule_params
            )
        except MotionPlanningError as exc:
            motion_s += time.perf_counter() - t1
            failed.append(exc.move)
            if exc.exclude is None or attempt == max_replans or exc.exclude in excl.excluded:
                return unsuccessful(str(exc), attempt)
            say(f"no path for '{exc.move}': dropping that configuration, planning grasps again")
            excl.excluded.add(exc.exclude)
            continue
        except InfeasibleError as exc:
            motion_s += time.perf_counter() - t1
            return unsuccessful(str(exc), attempt)
        motion_s += time.perf_counter() - t1
        return ScheduledPlan(
            result,
            allocation,
            sched,
            tuple(excl.excluded),
            attempt,
            planning_s,
            motion_s,
            tuple(failed),
        )
    raise AssertionError("unreachable")


def run_task(
    task: Task,
    planning: PlanningConfig = DEFAULT_PLANNING,
    *,
    max_replans: int = DEFAULT_REPLANS,
    session: CellSession | None = None,
    cache: DomainCache | None = None,
    schedule_params: ScheduleParams | None = None,
    execution_params: ExecutionParams | None = None,
    view: ViewOptions = NO_VIEW,
    progress: Callable[[str], None] | None = None,
    plan_progress: Callable[[int, float], None] | None = None,
) -> RunResult:
    """plan_and_schedule (replanning on a move without path) + physics, watched as `view`
    says, + the verdict.

    InfeasibleError from grasp planning propagates (the CLI reports it, exit 1). A move with no
    path after `max_replans` replans gives an unsuccessful result naming the move.
    """
    clock = time.perf_counter()
    require_display(view)
    session = session or CellSession(task)
    say = progress or (lambda message: None)
    scheduled = plan_and_schedule(
        task,
        planning,
        max_replans=max_replans,
        session=session,
        cache=cache,
        schedule_params=schedule_params,
        progress=progress,
        plan_progress=plan_progress,
    )
    if scheduled.failure is not None:
        execution, wall_s = failed_before_physics(scheduled.failure, scheduled.motion_s), 0.0
    else:
        sched = scheduled.schedule
        say(f"scheduled {len(sched.moves)} moves in {sched.motion_s:.2f} s; running physics")
        record = run_physics(session.world, sched.schedule, execution_params, view)
        execution = judge_record(task, record, sched, scheduled.allocation)
        execution, wall_s = replace(execution, motion_s=scheduled.motion_s), record.wall_s
    return RunResult(
        planning=scheduled.planning,
        execution=execution,
        excluded=scheduled.excluded,
        replans=scheduled.replans,
        planning_s=scheduled.planning_s,
        motion_s=scheduled.motion_s,
        execution_s=wall_s,
        total_s=time.perf_counter() - clock,
        failed_moves=scheduled.failed_moves,
        allocation=scheduled.allocation,
        schedule=scheduled.schedule,
    )
