"""Table 1 with an injected run function: its text, CSV and JSON, resumed without re-running."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from fake_runs import LIMIT, fake_run

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scripts.bench_table1 import table1, table1_specs


def test_table1_text_csv_and_json(tmp_path):
    out = table1(runs=2, time_limit=LIMIT, patience=1.0, jobs=2, out_dir=tmp_path, run_one=fake_run)
    with open(out.files["csv"], newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["task"], r["planner"]) for r in rows] == [
        ("simple-chair", "naive"),
        ("simple-chair", "anytime"),
        ("chair", "naive"),
        ("chair", "anytime"),
    ]
    for column in (
        "runs",
        "solved",
        "timeouts",
        "planning_mean_s",
        "planning_sd_s",
        "planning_lower_bound_s",
        "regrasps_0",
        "regrasps_1",
        "algorithm2_per_regrasp_mean_s",
        "paper_planning_s",
    ):
        assert column in rows[0]
    chair_naive, chair_any = rows[2], rows[3]
    assert (chair_naive["solved"], chair_naive["timeouts"]) == ("1", "1")
    assert float(chair_naive["planning_lower_bound_s"]) == pytest.approx((3.0 + LIMIT) / 2)
    assert float(chair_naive["paper_planning_s"]) == pytest.approx(711.9)
    assert (chair_any["regrasps_0"], chair_any["regrasps_1"]) == ("1", "1")
    assert float(chair_any["planning_mean_s"]) == pytest.approx(2.0)
    assert float(chair_any["planning_sd_s"]) == pytest.approx(np.std([1.0, 3.0], ddof=1))
    assert float(chair_any["algorithm2_per_regrasp_mean_s"]) == pytest.approx(0.05)

    text = out.files["txt"].read_text()
    assert text == out.text
    assert "> 6.5 (1/2 timed out)" in text and "> 711.9 (19/50 timed out)" in text
    assert "21.3 (SD 27.7)" in text and "25.6 (SD 10.7)" in text
    assert "0: 8, 1: 40, 2: 2 (of 50)" in text and "0: 1, 1: 1 (of 2)" in text
    data = json.loads(out.files["json"].read_text())
    assert len(data["records"]) == 8 and len(data["rows"]) == 4

    again = table1(
        runs=2, time_limit=LIMIT, patience=1.0, jobs=2, out_dir=tmp_path, run_one=_must_not_run
    )
    assert again.text == out.text


def _must_not_run(spec):
    raise AssertionError("a finished run was run again")


def test_table1_specs_give_patience_to_the_anytime_planner_only():
    specs = table1_specs(2, 30.0, 5.0, torque_limit=1.0)
    assert len(specs) == 2 * 2 * 2
    assert {s.patience for s in specs if s.planner == "naive"} == {None}
    assert {s.patience for s in specs if s.planner == "anytime"} == {5.0}
    assert {s.torque_limit for s in specs} == {None}
    with pytest.raises(InputError):
        table1(runs=0, run_one=fake_run)


def test_table1_runs_the_tasks_it_is_given(tmp_path):
    out = table1(
        runs=2,
        time_limit=LIMIT,
        patience=1.0,
        jobs=1,
        out_dir=tmp_path,
        run_one=fake_run,
        tasks=("chair-regrasp",),
    )
    rows = json.loads(out.files["json"].read_text())["rows"]
    assert [(r["task"], r["planner"]) for r in rows] == [
        ("chair-regrasp", "naive"),
        ("chair-regrasp", "anytime"),
    ]
    assert rows[1]["regrasps_histogram"] == {"0": 1, "1": 1}
    assert "Chair, no 0-regrasp plan" in out.text and "0: 8, 1: 40" not in out.text


@pytest.mark.parametrize("tasks, needle", [((), "at least one task"), (("sofa",), "sofa")])
def test_table1_refuses_unknown_or_no_tasks(tasks, needle):
    with pytest.raises(InputError, match=needle):
        table1_specs(1, 10.0, 1.0, tasks=tasks)
