"""The pipeline one step at a time, as the notebooks show it: planners compared, their time
profiles plotted, a run executed with its video and its recorded states, summaries in words.

Each function is one notebook cell's work, so that the cells stay short calls; the same calls
work in a script. Nothing here prints: the functions return text or figures.
"""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass, replace
from pathlib import Path

from assembly_cell.cell.render import VideoWriter
from assembly_cell.cell.state_record import RecordedStates, StateRecorder
from assembly_cell.cell.video import ViewOptions
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.planning import plan_task
from assembly_cell.planners.pipeline import CellSession, run_task
from assembly_cell.planners.results import RunResult
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.geometry import assembly_mass_com
from assembly_cell.scenarios.grasps import grasp_torque, task_grasps
from assembly_cell.scenarios.task import Task

TABLE_HEADER = (
    f"{'planner':8} {'regrasps':>8} {'hand-offs':>9} {'first s':>8} {'Alg. 1 s':>9} "
    f"{'Alg. 2 s':>9} {'total s':>8}  stop"
)


def task_summary(task: Task) -> str:
    """The task in a few lines: parts, team, cell, and each operation's inputs and output."""
    lines = [
        f"{task.name}: {len(task.parts)} parts, team of {task.robots}, cell {task.cell_size} m",
        f"{len(task.sequence)} operations ({len(task.operations)} assembly operations):",
    ]
    lines += [f"  {op.name:16} {' + '.join(op.inputs)} -> {op.output}" for op in task.sequence]
    return "\n".join(lines)


def peg_grasps(task: Task, name: str) -> list:
    """The part's generated grasps end-on into its peg (approach along the part's -z): the
    grasps that pick a pegged part up from the floor."""
    return [g for g in task_grasps(task, name) if g.part_T_tcp.rotation[2, 2] < -0.999]


def peg_grasp_check(task: Task) -> str:
    """For every part joining an assembly operation: its number of grasps, and the height (m)
    and approach of its first peg grasp there, horizontal or not (the YouBot assembles best
    with horizontal grasps at 0.20-0.40 m)."""
    lines = []
    for op in task.operations:
        for name in [n for n in op.inputs if n in task.goal]:
            world_T_tcp = task.world_T_part(op, name) @ peg_grasps(task, name)[0].part_T_tcp
            approach = world_T_tcp.rotation[:, 2]
            flat = "horizontal" if abs(approach[2]) < 1e-9 else "not horizontal"
            lines.append(
                f"{op.name}: {name:5} {len(task_grasps(task, name)):3d} grasps; peg grasp TCP "
                f"at {world_T_tcp.pos[2]:.3f} m, approach {approach.round(3)} ({flat})"
            )
    return "\n".join(lines)


def carry_check(task: Task, assembly: str, holder: str, world_T_assembly, limit_nm=1.0) -> str:
    """The assembly's mass and its weight torque (N m) about `holder`'s first peg grasp with
    the assembly at `world_T_assembly`, against the grip's `limit_nm`."""
    mass, _ = assembly_mass_com(task, assembly)
    grasp = peg_grasps(task, holder)[0]
    torque = grasp_torque(task, assembly, holder, grasp, world_T_assembly)
    return (
        f"{assembly} {1000 * mass:.0f} g held by the {holder}'s peg: {torque:.2f} N m "
        f"(limit {limit_nm} N m)"
    )


def compare_planners(
    task: Task, session: CellSession, config: PlanningConfig, planners=("naive", "anytime")
) -> dict:
    """{planner: its PlanningResult, or the InfeasibleError's message} for each of `planners`
    with `config` otherwise; the session's domain cache is shared, so the second reuses it."""
    plans = {}
    for name in planners:
        try:
            plans[name] = plan_task(task, session.checker, replace(config, planner=name))
        except InfeasibleError as exc:
            plans[name] = str(exc)
    return plans


def planner_table(plans: dict) -> str:
    """One line per planner: regrasps, hand-offs, seconds to the first plan, Algorithm 1's and
    Algorithm 2's seconds, the total and why it stopped ("no plan (why)" without one)."""
    lines = [TABLE_HEADER]
    for name, res in plans.items():
        if isinstance(res, str):
            lines.append(f"{name:8} no plan ({res})")
            continue
        gp = res.grasp_plan
        lines.append(
            f"{name:8} {res.plan.regrasps:8d} {res.plan.handoffs:9d} {gp.first_solution_s:8.3f} "
            f"{gp.elapsed_s:9.3f} {res.regrasp_s:9.3f} {res.planning_s:8.2f}  {gp.stop.value}"
        )
    return "\n".join(lines)


def plot_profiles(plans: dict, title: str):
    """A matplotlib figure of each planner's time profile: regrasps of the best plan against
    planning seconds, held to the end of its search."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, res in plans.items():
        if isinstance(res, str) or not res.grasp_plan.profile:
            continue
        gp = res.grasp_plan
        times = [s for s, _ in gp.profile] + [gp.elapsed_s]
        regrasps = [r for _, r in gp.profile] + [gp.profile[-1][1]]
        ax.step(times, regrasps, where="post", marker="o", ms=5, label=name)
    ax.set_xlabel("planning time (s, after the domains)")
    ax.set_ylabel("regrasps of the best plan")
    ax.set_title(title)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


@dataclass(frozen=True)
class RecordedRun:
    """A run with what was kept of it: the video's path (None without video) and the states
    recorded during physics (cell.state_record)."""

    result: RunResult
    video: Path | None
    states: RecordedStates


def run_recorded(
    task: Task,
    config: PlanningConfig,
    session: CellSession,
    out_dir,
    *,
    video: bool = True,
    fps: float = 10.0,
    speedup: float = 20.0,
    max_video_s: float = 10.0,
    record_hz: float = 5.0,
    progress=None,
) -> RecordedRun:
    """run_task with a video in `out_dir`/<task>.mp4 (with `video`; `fps` Hz, `speedup` x real
    time, at most `max_video_s` s) and the physics states recorded (at the video's frames,
    else `record_hz` per simulated second); `progress(message)` as run_task's."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{task.name}.mp4"
    recorder = StateRecorder(record_hz)
    with VideoWriter(path, fps=fps) if video else contextlib.nullcontext() as writer:
        view = ViewOptions(
            video=writer, speedup=speedup, max_video_s=max_video_s, recorder=recorder
        )
        result = run_task(task, config, session=session, view=view, progress=progress)
    return RecordedRun(result, path if video and path.exists() else None, recorder.states())


def run_summary(result: RunResult) -> str:
    """The plan executed and where the time went."""
    lines = []
    if result.planning is not None:
        plan = result.planning.plan
        lines.append(f"planned: {plan.regrasps} regrasps, {plan.handoffs} hand-offs")
    lines.append(
        f"planning {result.planning_s:.1f} s, motion {result.motion_s:.1f} s, "
        f"physics {result.execution_s:.1f} s, total {result.total_s:.1f} s, "
        f"replans {result.replans}"
    )
    return "\n".join(lines)


def execution_summary(result: RunResult) -> str:
    """The report's execution block as indented JSON, then whether it succeeded."""
    report = json.dumps(result.execution.report(), indent=2)
    return f"{report}\nsuccess: {result.execution.success}"
