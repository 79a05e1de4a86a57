"""End-to-end execution regressions: built-in tasks planned, scheduled and run in physics.

Every run is judged on the measured numbers, not only on its verdict. The stairs-2 run is
planned, scheduled and executed once per module and shared; broken variants of its schedule
run only as far as they need to. Patience and time limits are kept short.
"""

from dataclasses import replace

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from assembly_cell.cell.noise import DEFAULT_NOISE
from assembly_cell.cell.physics import ExecutionParams, _Runner, execute_schedule, reset_world
from assembly_cell.cell.render import VideoWriter
from assembly_cell.cell.steps import Fasten, Give, Grip, Move, Release, Schedule
from assembly_cell.cell.video import ViewOptions, run_physics
from assembly_cell.cell.world import set_part_pose
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.domains import handoff_frames
from assembly_cell.planners.grasp.plan_file import HandoffStep, Holding, LinkState
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.planners.pipeline import CellSession, execute_plan, prepare, run_task
from assembly_cell.planners.results import judge_record
from assembly_cell.planners.scheduling.allocation import Assemble, Pass, busy_profile
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose

PLANNING = PlanningConfig(seed=0, patience_s=1.0, time_limit_s=30.0)


@pytest.fixture(scope="module")
def cache(domain_cache):
    """Domains shared with the rest of the run (tests/conftest.py)."""
    return domain_cache


@pytest.fixture(scope="module")
def stairs(cache):
    task = builtin_task("stairs-2")
    session = CellSession(task)
    run = run_task(task, PLANNING, session=session, cache=cache)
    return task, session, run


def assert_built(execution):
    assert execution.failure is None, execution.failure
    assert execution.max_position_error_m <= 0.005
    assert execution.max_angle_error_deg <= 2.0
    assert execution.dropped_parts == 0
    assert execution.robot_contacts == 0
    assert execution.steps == execution.steps_total > 0
    assert execution.weld_groups == 1
    assert all(dp <= 0.005 and da <= 3.0 for _, _, dp, da in execution.fasten_errors)
    assert all(v <= 1.0 + 1e-9 for row in execution.peak_effort for v in row)
    assert execution.success


def test_stairs_2_is_built(stairs):
    """Measured: final error 0.34 mm, fasten misalignments at most 0.17 mm 0.04 deg, grasps
    0.01 mm off their plan after the sensed-pose corrections (0.11 mm without)."""
    task, _, run = stairs
    assert_built(run.execution)
    execution = run.execution
    assert execution.max_position_error_m < 0.001
    assert len(execution.fasten_errors) == 4
    assert max(e[2] for e in execution.fasten_errors) < 0.001
    assert len(execution.grasp_errors) == len(task.parts)
    assert max(e[2] for e in execution.grasp_errors) < 0.0005
    assert len(execution.peak_effort) == task.robots
    assert max(max(row) for row in execution.peak_effort) > 0.5  # the arms carry themselves
    report = execution.report()
    assert set(report["peak_effort_fraction"]["robot0"]) == {f"joint{j}" for j in range(1, 6)}
    assert report["max_fasten_position_m"] == max(e[2] for e in execution.fasten_errors)
    assert run.execution.robots_busy_max <= task.robots
    assert run.execution.sim_s > 0 and run.execution.moves > 0
    assert set(run.execution.report()) >= {
        "success",
        "max_position_error_m",
        "max_angle_error_deg",
        "dropped_parts",
        "robot_contacts",
        "steps",
    }


SIMPLE_CHAIR_NOISE = ExecutionParams(noise_seed=1, **DEFAULT_NOISE)
"""The documented default noise (docs/robustness.md) at seed 1, one of the seeds that `bench
noise` measures building simple-chair; docs/robustness.md has the others and their failures."""


@pytest.mark.slow
def test_the_foam_simple_chair_is_built_at_the_real_strength_under_noise(cache):
    """simple-chair (12 mm XPS foam, 0.14 kg in all) plans within 95% of the real arm's efforts
    without a regrasp and is built under the default noise (seed 1): every grasp welded where
    the part really was, every fasten within 5 mm and 3 degrees before its weld, no robot
    touching another, every correction under 3 cm."""
    task = builtin_task("simple-chair")
    session = CellSession(task)
    run = run_task(task, PLANNING, session=session, cache=cache)
    assert run.planning.plan.regrasps == 0
    record = execute_schedule(session.world, run.schedule.schedule, SIMPLE_CHAIR_NOISE)
    result = judge_record(task, record, run.schedule, run.allocation)
    assert_built(result)
    assert len(result.fasten_errors) == len(session.world.joint_pairs)
    worst = max(e[2] for e in result.fasten_errors)
    assert 0.0005 < worst < 0.004  # the noise shows, the corrections keep it small
    assert {kind for _, kind, _ in record.corrections} >= {"grasp", "mate", "way in"}
    assert max(shift for _, _, shift in record.corrections) < 0.03


def forced_handoff_plan(task, plan, session, cache, assembly="riser1"):
    """The plan with the transfer of `assembly` replaced by a two-step hand-off chain: the
    picking robot gives it to a robot with another grasp, which gives it to a third robot with
    the original grasp, which carries it on."""
    lid, link = next((i, lk) for i, lk in enumerate(plan.links) if lk.assembly == assembly)
    label = plan.values[Variable(link.former, assembly)].label
    checker = session.checker
    for frame in handoff_frames(task, link.former, link.latter, assembly):
        domain = cache.handoff(task, assembly, frame, checker)
        same = [i for i, lab in enumerate(domain.labels) if lab == label]
        other = [i for i, lab in enumerate(domain.labels) if lab.part == label.part != lab]
        for g in same:
            for t in other:
                if checker.robots_collide(domain.configs[g], domain.configs[t]):
                    continue
                first = HandoffStep(
                    Holding(label, domain.configs[g]), Holding(domain.labels[t], domain.configs[t])
                )
                second = HandoffStep(first.taker, first.giver)
                links = list(plan.links)
                links[lid] = LinkState(
                    link.former, link.latter, assembly, False, False, (first, second), frame
                )
                return replace(plan, links=tuple(links))
    pytest.fail(f"no hand-off pair for {assembly} at any hand-off frame")


def operation_site_plan(task, plan, session, cache, assembly="stairs1"):
    """The plan with the transfer of `assembly` replaced by a two-step hand-off chain at its
    operation's site: the operation's robot of the carried grasp gives it where it stands to a
    robot with another grasp clear of the whole team, which gives it back to that grasp."""
    lid, link = next((i, lk) for i, lk in enumerate(plan.links) if lk.assembly == assembly)
    team = [h for v, h in plan.values.items() if v.op == link.former]
    giver = plan.values[Variable(link.former, "landing")]
    target = plan.values[Variable(link.latter, assembly)]
    frame = task.sequence[link.former].world_T_goal
    domain = cache.handoff(task, assembly, frame, session.checker)
    gap, collide = session.handoff_gap, session.checker.robots_collide
    for t in range(len(domain)):
        first = Holding(domain.labels[t], domain.configs[t])
        if first.label == giver.label or any(collide(h.config, first.config) for h in team):
            continue
        for u in np.flatnonzero([lab == target.label for lab in domain.labels]):
            last = Holding(target.label, domain.configs[u])
            if collide(first.config, last.config) or gap.too_close(first.config, last.config):
                continue
            steps = (HandoffStep(giver, first), HandoffStep(first, last))
            links = list(plan.links)
            links[lid] = LinkState(link.former, link.latter, assembly, False, False, steps, frame)
            return replace(plan, links=tuple(links))
    pytest.fail(f"no hand-off chain for {assembly} at its operation's site")


def test_the_team_holds_until_the_taker_has_it_at_an_operation_site(stairs, cache):
    """Algorithm 2 hands off at the operation's site when its robot alone may not carry the
    output: the team lets go only once the first taker holds it, then the chain goes on."""
    task, session, run = stairs
    plan = operation_site_plan(task, run.planning.plan, session, cache)
    allocation, sched = prepare(task, plan, session)
    step1 = next(e for e in allocation.events if isinstance(e, Assemble) and e.op == 3)
    first = next(e for e in allocation.events if isinstance(e, Pass))
    assert step1.team_holds and first.giver == step1.keeper
    assert first.taker not in {m.robot for m in step1.members}
    assert max(busy_profile(allocation)) == len(step1.members) + 1 <= task.robots
    steps = sched.schedule.steps
    fasten = next(k for k, s in enumerate(steps) if isinstance(s, Fasten) and "step1" in s.name)
    swaps = [k for k, s in enumerate(steps) if isinstance(s, Give)]
    team_releases = [
        k for k, s in enumerate(steps) if isinstance(s, Release) and s.name.startswith("step1:")
    ]
    assert len(swaps) == 2 and len(team_releases) == 2
    assert fasten < swaps[0] < min(team_releases) and max(team_releases) < swaps[1]
    record = execute_schedule(session.world, sched.schedule)
    assert_built(judge_record(task, record, sched, allocation))


def test_plan_with_handoffs_is_built(stairs, cache):
    task, session, run = stairs
    plan = forced_handoff_plan(task, run.planning.plan, session, cache)
    assert plan.handoffs == 2 and plan.regrasps == 1
    allocation, sched = prepare(task, plan, session)
    swaps = [s for s in sched.schedule.steps if isinstance(s, Give)]
    assert len(swaps) == 2 and swaps[1].giver == swaps[0].taker
    record = execute_schedule(session.world, sched.schedule)
    assert_built(judge_record(task, record, sched, allocation))


def test_robot_driven_into_another_is_a_contact_failure(stairs):
    task, session, run = stairs
    allocation, sched = run.allocation, run.schedule
    start = sched.schedule.initial
    ram = start[0].copy()
    ram[:2] = start[1, :2] + 0.3 * (start[0, :2] - start[1, :2]) / np.linalg.norm(
        start[0, :2] - start[1, :2]
    )
    back = Move(0, time_parameterize(np.array([ram, start[0]])), "back")
    broken = Schedule(
        start,
        (Move(0, time_parameterize(np.array([start[0], ram])), "ram"), back)
        + sched.schedule.steps[:3],
    )
    result = judge_record(
        task, execute_schedule(session.world, broken), replace(sched, schedule=broken), allocation
    )
    assert result.robot_contacts > 0
    assert not result.success
    assert any("robots touched" in r for r in result.reasons)


def test_weld_never_switched_on_drops_a_part(stairs):
    task, session, run = stairs
    allocation, sched = run.allocation, run.schedule
    steps = list(sched.schedule.steps)
    k = next(i for i, s in enumerate(steps) if isinstance(s, Fasten))
    steps[k] = Fasten((), "fasten nothing")
    broken = Schedule(sched.schedule.initial, tuple(steps[: k + 4]))  # releases, retreats
    result = judge_record(
        task, execute_schedule(session.world, broken), replace(sched, schedule=broken), allocation
    )
    assert not result.success
    assert result.dropped_parts > 0
    assert result.weld_groups > 1
    assert result.max_position_error_m > 0.005


def test_execute_plan_reports_a_plan_it_cannot_schedule(stairs):
    task, session, run = stairs
    plan = run.planning.plan
    values = dict(plan.values)
    v = Variable(3, "tread1")
    values[v] = Holding(values[v].label, values[Variable(3, "landing")].config)
    result = execute_plan(task, replace(plan, values=values), session=session)
    assert not result.success and result.steps == 0
    assert "tread1" in result.failure and "no path" in result.failure


def test_video_of_a_short_run_reads_back(stairs, tmp_path):
    task, session, run = stairs
    sched = replace(run.schedule, schedule=Schedule(run.schedule.schedule.initial, ()))
    path = tmp_path / "run.mp4"
    with VideoWriter(path, fps=10) as video:
        record = run_physics(
            session.world,
            sched.schedule,
            None,
            ViewOptions(video=video, speedup=2.0, max_video_s=0.5),
        )
    assert record.failure is None and record.physics_steps == 200  # 0.5 s at 2.5 ms
    frames = imageio.mimread(path)
    # 0.5 s settle at 10 fps and speedup 2: a frame every 80 steps, two frames
    assert len(frames) == 2 and frames[0].shape[2] == 3
    assert not list(tmp_path.glob(".*partial*"))


def test_viewer_without_a_display_is_an_input_error(stairs, monkeypatch):
    task, session, run = stairs
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(InputError, match="DISPLAY is not set"):
        execute_plan(task, run.planning.plan, session=session, view=ViewOptions(viewer=True))


@pytest.mark.parametrize("correct, within_m", [(True, 0.0005), (False, None)])
def test_a_grasp_is_corrected_from_the_sensed_pose(stairs, correct, within_m):
    """The first part lies 4 mm (x) and 3 mm (y) away from where the plan expects it. Sensing
    it before the grasp moves the approach's goal: the grasp then sits within 0.5 mm of its
    plan; trusting the plan keeps the error (the weld is made where the part really is)."""
    task, session, run = stairs
    w, sched = session.world, run.schedule.schedule
    k = next(i for i, s in enumerate(sched.steps) if isinstance(s, Grip))
    part = sched.steps[k].part
    reset_world(w, sched.initial)
    spec = next(s for s in w.part_specs if s.name == part)
    off = np.array([0.004, 0.003, 0.0])
    set_part_pose(w, part, Pose(spec.world_T_initial.pos + off, spec.world_T_initial.quat))
    mujoco.mj_forward(w.model, w.data)
    runner = _Runner(w, ExecutionParams(correct=correct), None)
    for i in range(k + 1):
        runner.run(sched.steps[i], sched.steps[i + 1])
    ((_, name, dp, _),) = runner.grasp_errors
    assert name == part
    if correct:
        assert dp < within_m
        assert runner.corrections and runner.corrections[-1][1] == "grasp"
        assert runner.corrections[-1][2] == pytest.approx(0.005, abs=0.0005)
    else:
        assert dp > 0.002 and not runner.corrections
