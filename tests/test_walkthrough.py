"""The notebooks' glue: task and planner summaries, the profile plot, the YouBot checks."""

from pathlib import Path
from types import SimpleNamespace

import pytest

from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.taskfile import load_task
from assembly_cell.scripts.walkthrough import (
    TABLE_HEADER,
    carry_check,
    peg_grasp_check,
    planner_table,
    plot_profiles,
    task_summary,
)

TABLE = Path(__file__).resolve().parent.parent / "notebooks" / "table.toml"


def fake_result(profile, elapsed, regrasps, handoffs=0):
    gp = SimpleNamespace(
        profile=profile,
        elapsed_s=elapsed,
        first_solution_s=profile[0][0],
        stop=SimpleNamespace(value="patience"),
    )
    plan = SimpleNamespace(regrasps=regrasps, handoffs=handoffs)
    return SimpleNamespace(grasp_plan=gp, plan=plan, regrasp_s=0.5, planning_s=elapsed + 0.5)


def test_the_task_summary_names_every_operation():
    lines = task_summary(builtin_task("stairs-1")).splitlines()
    task = builtin_task("stairs-1")
    assert lines[0].startswith(f"stairs-1: {len(task.parts)} parts, team of {task.robots}")
    assert len(lines) == 2 + len(task.sequence)
    assert lines[2].split()[0] == task.sequence[0].name


def test_the_planner_table_and_the_profiles():
    plans = {
        "naive": fake_result([(0.25, 3)], 1.0, 3, 2),
        "anytime": fake_result([(0.1, 4), (0.6, 1)], 2.0, 1),
        "exact": "no collision-free assignment",
    }
    table = planner_table(plans).splitlines()
    assert table[0] == TABLE_HEADER
    assert table[1].split() == ["naive", "3", "2", "0.250", "1.000", "0.500", "1.50", "patience"]
    assert table[2].split()[:3] == ["anytime", "1", "0"]
    assert table[3] == "exact    no plan (no collision-free assignment)"
    fig = plot_profiles(plans, "t")
    lines = fig.axes[0].get_lines()
    assert [line.get_label() for line in lines] == ["naive", "anytime"]
    assert list(lines[1].get_xdata()) == [0.1, 0.6, 2.0]  # held to the end of the search
    assert list(lines[1].get_ydata()) == [4, 1, 1]


def test_the_table_parts_join_horizontally_and_the_half_table_is_light_enough():
    task = load_task(TABLE)
    lines = peg_grasp_check(task).splitlines()
    assert len(lines) == 5  # top, leg1, leg2 at the first operation, leg3, leg4 at the second
    assert all(line.endswith("(horizontal)") for line in lines)
    heights = [float(line.split(" at ")[1].split()[0]) for line in lines]
    assert all(0.20 <= h <= 0.40 for h in heights)
    text = carry_check(task, "half_table", "top", task.operations[1].world_T_goal)
    mass_g, torque = float(text.split()[1]), float(text.split(": ")[1].split()[0])
    assert mass_g == pytest.approx(1000 * (0.070628 + 2 * 0.015908), abs=1)
    assert 0 < torque < 1.0
