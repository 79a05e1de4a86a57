"""Scheduling a real stairs-2 plan: step order, continuity of motion, the replanning hook."""

import numpy as np
import pytest

from cell.kinematics import world_T_tcp
from cell.schedule import Fasten, Grasp, Move, Release
from planners.allocation import Assemble, allocate
from planners.csp import Variable
from planners.domains import Domain, DomainCache
from planners.execution import CellSession, ExcludingDomainCache, run_task
from planners.motion import wrap_angle
from planners.plan import Holding, Plan
from planners.scheduling import MotionPlanningError, build_schedule, exclude_key_variable
from scenarios.builtin import builtin_task


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    task = builtin_task("stairs-2")
    session = CellSession(task)
    cache = DomainCache(tmp_path_factory.mktemp("domains"))
    run = run_task(task, session=session, cache=cache, seed=0, patience=1.0, time_limit=20)
    plan = run.planning.plan
    allocation = allocate(task, plan)
    sched = build_schedule(task, allocation, session.checker, seed=0)
    return task, session, plan, allocation, sched


def same_config(a, b, tol=1e-6) -> bool:
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[2] = float(wrap_angle(d[2]))
    return bool(np.max(np.abs(d)) < tol)


def test_moves_are_continuous_per_robot(planned):
    task, _, _, _, sched = planned
    at = {r: q for r, q in enumerate(sched.schedule.initial)}
    for step in sched.schedule.steps:
        if isinstance(step, Move):
            assert same_config(step.path.sample(0.0), at[step.robot]), step.name
            assert step.path.duration > 0
            at[step.robot] = step.path.sample(step.path.duration)


def test_grasps_are_approached_and_reach_the_planned_grasp(planned):
    task, _, plan, _, sched = planned
    steps = sched.schedule.steps
    grasps = [k for k, s in enumerate(steps) if isinstance(s, Grasp)]
    assert len(grasps) == len(task.parts)
    for k in grasps:
        before = steps[k - 1]
        assert isinstance(before, Move) and before.robot == steps[k].robot
        assert "approach" in before.name
        op = next(i for i, o in enumerate(task.sequence) if o.initial and o.output == steps[k].part)
        holding = plan.values[Variable(op, steps[k].part)]
        dp, da = world_T_tcp(before.path.sample(before.path.duration)).distance(
            world_T_tcp(holding.config)
        )
        assert dp < 1e-6 and da < 1e-6


def test_fasten_after_every_input_arrives_and_before_releases(planned):
    task, _, _, allocation, sched = planned
    steps = sched.schedule.steps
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
    steps = sched.schedule.steps
    for k, s in enumerate(steps):
        if isinstance(s, Release):
            moves = [m for m in steps[k + 1 :] if isinstance(m, Move) and m.robot == s.robot]
            index, park = next((i, m) for i, m in enumerate(moves) if "park" in m.name)
            assert index <= 1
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


def test_excluding_cache_drops_exactly_the_excluded_values():
    v = Variable(0, "a")
    configs = np.arange(24, dtype=float).reshape(3, 8)
    domain = Domain(configs, ["x", "y", "z"])
    kept = ExcludingDomainCache._filter(domain, [configs[1] + 1e-9])
    assert kept.labels == ("x", "z")
    assert np.array_equal(kept.configs, configs[[0, 2]])
    assert exclude_key_variable(v, configs[1])[1] == v
