"""What plan_and_schedule and run_task add to planning: the replanning hook (excluded values left
out of the domains, a replan per move without path), and one hand-off gap per session, reused
across replans; the hand-off rules themselves live in the domains and in Algorithm 2
(tests/test_domains.py, tests/test_grasp_planning.py)."""

import numpy as np
import pytest

from assembly_cell.planners import pipeline as execution
from assembly_cell.planners.grasp.config import DEFAULT_PLANNING, PlanningConfig
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.domains import DomainCache, DomainParams
from assembly_cell.planners.grasp.exclusion import ExcludingDomainCache
from assembly_cell.planners.grasp.handoff_gap import HANDOFF_GAP_M, HandoffGap
from assembly_cell.planners.grasp.swaps import HandoffError
from assembly_cell.planners.pipeline import CellSession, plan_and_schedule, run_task
from assembly_cell.planners.scheduling.scheduler import (
    MotionPlanningError,
    exclude_key_handoff,
    exclude_key_variable,
)
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.poses import Pose


@pytest.fixture(scope="module")
def session():
    return CellSession(builtin_task("stairs-2"))


def test_excluding_cache_drops_excluded_hand_off_values_from_the_built_domain(session, tmp_path):
    task = session.task
    params = DomainParams(base_samples=2)
    frame = Pose((0.0, -2.5, 0.3)) @ task.goal["riser1"].inverse()
    built = DomainCache(tmp_path).handoff(task, "riser1", frame, session.checker, params)
    assert len(built) > 2
    cache = ExcludingDomainCache(directory=tmp_path)
    cache.excluded.add(exclude_key_handoff("riser1", built.configs[1]))
    cache.excluded.add(exclude_key_handoff("tread1", built.configs[2]))  # another assembly
    cache.excluded.add(exclude_key_variable(Variable(0, "landing"), built.configs[0]))
    d = cache.handoff(task, "riser1", frame, session.checker, params)
    assert cache.hits == 1
    keep = [i for i in range(len(built)) if i != 1]
    np.testing.assert_array_equal(d.configs, built.configs[keep])
    assert d.labels == tuple(built.labels[i] for i in keep)


def test_the_session_builds_one_hand_off_gap_for_the_task(session):
    gap = session.handoff_gap
    assert isinstance(gap, HandoffGap) and gap.gap == HANDOFF_GAP_M
    assert session.handoff_gap is gap and gap.task is session.task


def test_run_task_plans_with_the_sessions_gap_and_the_plain_checker(session, monkeypatch):
    """Every replan asks plan_task with the session's checker (no wrapper) and its gap."""
    seen = []

    def plan_task(task, checker, config, **kwargs):
        seen.append((checker, config, kwargs["handoff_gap"], type(kwargs["cache"])))
        raise InfeasibleError("stop here")

    monkeypatch.setattr(execution, "plan_task", plan_task)
    with pytest.raises(InfeasibleError, match="stop here"):
        run_task(session.task, session=session)
    assert seen == [(session.checker, DEFAULT_PLANNING, session.handoff_gap, ExcludingDomainCache)]
    config = PlanningConfig(planner="naive", seed=7)
    with pytest.raises(InfeasibleError):
        run_task(session.task, config, session=session)
    assert seen[-1][1] is config


class _Planned:
    """A stand-in for plan_task's result: only `plan` is read by the loop."""

    def __init__(self, n):
        self.plan = f"plan {n}"


def test_a_move_without_path_drops_its_value_and_plans_again(session, monkeypatch):
    """plan_and_schedule: the first schedule has no path for a move ending at a value; that
    value is excluded from the domains of the second planning, whose schedule is returned."""
    key = exclude_key_variable(Variable(3, "tread1"), np.zeros(8))
    caches, schedules = [], iter(["fail", "ok"])

    def plan_task(task, checker, config, *, cache, **kwargs):
        caches.append(set(cache.excluded))
        return _Planned(len(caches))

    def prepare(task, plan, session, **kwargs):
        if next(schedules) == "fail":
            raise MotionPlanningError("no path", "lift tread1", key)
        return "allocation", f"schedule of {plan}"

    monkeypatch.setattr(execution, "plan_task", plan_task)
    monkeypatch.setattr(execution, "prepare", prepare)
    said = []
    out = plan_and_schedule(session.task, session=session, progress=said.append)
    assert caches == [set(), {key}]
    assert out.failure is None and out.replans == 1 and out.excluded == (key,)
    assert out.planning.plan == "plan 2" and out.schedule == "schedule of plan 2"
    assert out.failed_moves == ("lift tread1",) and "lift tread1" in said[0]


def test_the_same_move_failing_again_ends_with_its_name(session, monkeypatch):
    key = exclude_key_variable(Variable(3, "tread1"), np.zeros(8))
    monkeypatch.setattr(execution, "plan_task", lambda task, checker, config, **kw: _Planned(0))

    def prepare(task, plan, session, **kwargs):
        raise MotionPlanningError("no path for the lift", "lift tread1", key)

    monkeypatch.setattr(execution, "prepare", prepare)
    out = plan_and_schedule(session.task, session=session, max_replans=3)
    assert out.failure == "no path for the lift" and out.schedule is None
    assert out.replans == 1 and out.failed_moves == ("lift tread1",) * 2
    run = run_task(session.task, session=session)
    assert not run.execution.success and run.execution.failure == "no path for the lift"
    assert run.replans == 1 and run.execution_s == 0.0 and run.schedule is None


def test_a_regrasp_without_chain_drops_its_grasps_values_and_plans_again(session, monkeypatch):
    """plan_and_schedule: the first planning's Algorithm 2 finds no chain and names two values
    to leave out; the second planning runs without them. A chain failing again with nothing
    new to leave out propagates."""
    keys = tuple(exclude_key_variable(Variable(0, "tread1"), np.full(8, k)) for k in (1.0, 2.0))
    caches = []

    def plan_task(task, checker, config, *, cache, **kwargs):
        caches.append(set(cache.excluded))
        if len(caches) == 1:
            error = HandoffError("no hand-off chain")
            error.exclude = keys
            raise error
        return _Planned(len(caches))

    monkeypatch.setattr(execution, "plan_task", plan_task)
    monkeypatch.setattr(execution, "prepare", lambda task, plan, session, **kw: ("a", "s"))
    said = []
    out = plan_and_schedule(session.task, session=session, progress=said.append)
    assert caches == [set(), set(keys)]
    assert out.failure is None and out.replans == 1 and set(out.excluded) == set(keys)
    assert "no hand-off chain" in said[0]

    def always(task, checker, config, *, cache, **kwargs):
        error = HandoffError("still no chain")
        error.exclude = keys
        raise error

    monkeypatch.setattr(execution, "plan_task", always)
    caches.clear()
    with pytest.raises(HandoffError, match="still no chain"):
        plan_and_schedule(session.task, session=session, max_replans=3)
