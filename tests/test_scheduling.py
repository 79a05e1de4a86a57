"""Scheduling a real stairs-2 plan: step order, continuity of motion, the replanning hook."""

import logging

import numpy as np
import pytest

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.cell.steps import Fasten, Grip, Move, Release
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.plan_file import Holding, Plan
from assembly_cell.planners.motion.planning import wrap_angle
from assembly_cell.planners.scheduling.allocation import Assemble, allocate
from assembly_cell.planners.scheduling.scheduler import (
    MotionPlanningError,
    build_schedule,
    exclude_key_variable,
)
from assembly_cell.scenarios.progress import END
from tests.conftest import flat


def same_config(a, b, tol=1e-6) -> bool:
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[2] = float(wrap_angle(d[2]))
    return bool(np.max(np.abs(d)) < tol)


def test_moves_are_continuous_per_robot(planned):
    task, _, _, _, sched = planned
    at = {r: q for r, q in enumerate(sched.schedule.initial)}
    for step in flat(sched.schedule.steps):
        if isinstance(step, Move):
            assert same_config(step.path.sample(0.0), at[step.robot]), step.name
            assert step.path.duration > 0
            at[step.robot] = step.path.sample(step.path.duration)


def test_grasps_are_approached_and_reach_the_planned_grasp(planned):
    task, _, plan, _, sched = planned
    steps = flat(sched.schedule.steps)
    grasps = [k for k, s in enumerate(steps) if isinstance(s, Grip)]
    assert len(grasps) == len(task.parts)
    for k in grasps:
        before = next(s for s in steps[k - 1 :: -1] if s.robots == steps[k].robots)
        assert isinstance(before, Move)
        assert "approach" in before.name
        op = next(i for i, o in enumerate(task.sequence) if o.initial and o.output == steps[k].part)
        holding = plan.values[Variable(op, steps[k].part)]
        dp, da = world_T_tcp(before.path.sample(before.path.duration)).distance(
            world_T_tcp(holding.config)
        )
        assert dp < 1e-6 and da < 1e-6


def test_fasten_after_every_input_arrives_and_before_releases(planned):
    task, _, _, allocation, sched = planned
    steps = flat(sched.schedule.steps)
    fastens = [k for k, s in enumerate(steps) if isinstance(s, Fasten)]
    assemblies = [e for e in allocation.events if isinstance(e, Assemble)]
    assert len(fastens) == len(assemblies) == len(task.operations)
    start = 0
    for k, event in zip(fastens, assemblies, strict=True):
        op = task.sequence[event.op]
        window = steps[start:k]
        for m in event.members:
            brings = [s for s in window if isinstance(s, Move) and s.robot == m.robot]
            assert brings and m.variable.assembly in brings[-1].name
            assert same_config(brings[-1].path.sample(1e9), m.holding.config)
        assert steps[k].pairs, op.name
        releases = [s for s in steps[k + 1 :] if isinstance(s, Release)][: len(event.members) - 1]
        assert {s.robot for s in releases} == {m.robot for m in event.members} - {event.keeper}
        start = k + 1


def test_released_robots_park(planned):
    _, _, _, _, sched = planned
    steps = flat(sched.schedule.steps)
    assert sched.waits == ()
    for k, s in enumerate(steps):
        if isinstance(s, Release):
            moves = [m for m in steps[k + 1 :] if isinstance(m, Move) and m.robot == s.robot]
            index, park = next((i, m) for i, m in enumerate(moves) if m.name.endswith("park"))
            before = [m.name.rsplit(": ", 1)[1] for m in moves[:index]]
            assert before in ([], ["retreat"], ["back out"], ["retreat", "back out"])
            assert same_config(park.path.sample(1e9), sched.schedule.initial[s.robot])


def test_move_without_path_names_the_value_to_exclude(planned):
    task, session, plan, _, _ = planned
    values = dict(plan.values)
    landing, tread = Variable(3, "landing"), Variable(3, "tread1")
    inside = values[landing].config.copy()
    values[tread] = Holding(values[tread].label, inside)  # on top of the landing's robot
    broken = Plan(plan.task, plan.digest, plan.planner, plan.seed, values, plan.links)
    with pytest.raises(MotionPlanningError) as info:
        build_schedule(task, allocate(task, broken), session.checker)
    assert info.value.exclude == exclude_key_variable(tread, inside)
    assert "tread1" in info.value.move


def test_a_move_without_path_ends_the_moves_phase_naming_it(planned):
    """The replan that follows plans grasps again: the "moves" phase must not stay open (the
    command line would keep showing it, its clock running, as if moves were still planned)."""
    task, session, plan, _, _ = planned
    values = dict(plan.values)
    landing, tread = Variable(3, "landing"), Variable(3, "tread1")
    values[tread] = Holding(values[tread].label, values[landing].config.copy())
    broken = Plan(plan.task, plan.digest, plan.planner, plan.seed, values, plan.links)
    events = []
    handler = logging.Handler(logging.INFO)
    handler.emit = lambda record: events.append(record.progress)
    logger = logging.getLogger("assembly_cell.planners.scheduling")
    logger.addHandler(handler)
    level = logger.level
    logger.setLevel(logging.INFO)
    try:
        with pytest.raises(MotionPlanningError) as info:
            build_schedule(task, allocate(task, broken), session.checker)
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)
    last = [e for e in events if e.phase == "moves"][-1]
    assert last.kind == END and f"stopped: no path for '{info.value.move}'" in last.note
