"""The command line: listing, export, planning files and reports, and bad input as exit 2."""

import json
from pathlib import Path

import jsonschema
import pytest

from assembly_cell.scripts.cli import main

REPORT_SCHEMA = Path(__file__).resolve().parents[1] / "docs" / "schemas" / "report.schema.json"

REPORT_KEYS = {
    "task",
    "planner",
    "seed",
    "robots",
    "operations",
    "variables",
    "transfers_total",
    "transfers_solved",
    "regrasps",
    "handoffs",
    "domain_sizes",
    "timings",
    "profile",
    "collision_checks",
    "video",
}
TIMING_KEYS = {
    "domains_s",
    "first_solution_s",
    "best_solution_s",
    "algorithm1_s",
    "regrasp_s",
    "planning_s",
    "motion_s",
    "execution_s",
    "total_s",
}


@pytest.fixture(autouse=True)
def private_cache(domain_directory, monkeypatch):
    monkeypatch.setenv("ASSEMBLY_CELL_CACHE", str(domain_directory))


def test_tasks_lists_every_family(capsys):
    assert main(["tasks"]) == 0
    out = capsys.readouterr().out
    for name in ("simple-chair", "chair", "chair-regrasp", "stairs-N", "grid-NxN"):
        assert name in out


def test_task_export_round_trips_through_a_file(capsys, tmp_path):
    assert main(["task", "export", "chair"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "chair.toml"
    path.write_text(text)
    assert main(["task", "export", str(path)]) == 0
    assert capsys.readouterr().out == text


def test_plan_writes_the_plan_and_a_report(tmp_path, capsys):
    out, report = tmp_path / "plan.json", tmp_path / "report.json"
    code = main(["plan", "stairs-1", "--out", str(out), "--report", str(report), "--patience", "1"])
    assert code == 0
    plan = json.loads(out.read_text())
    assert plan["task"] == "stairs-1" and len(plan["variables"]) == 6
    rep = json.loads(report.read_text())
    assert rep.keys() >= REPORT_KEYS and "execution" not in rep
    assert rep["timings"].keys() >= TIMING_KEYS
    assert rep["operations"] == 4 and rep["variables"] == 6
    assert rep["transfers_total"] == 3
    assert rep["transfers_solved"] + rep["regrasps"] == 3
    assert all(n > 0 for n in rep["domain_sizes"].values())
    assert (rep["torque_limit_n_m"], rep["stability_relaxed"]) == (1.0, False)
    assert len(rep["handoff_sites"]) == rep["regrasps"] == len(rep["regrasp_wall_s"])
    err = capsys.readouterr().err
    assert "regrasps" in err and "stability" not in err


def test_a_torque_limit_relaxes_the_check_and_the_report_says_so(tmp_path, capsys):
    out, report = tmp_path / "plan.json", tmp_path / "report.json"
    argv = ["plan", "stairs-1", "--out", str(out), "--report", str(report), "--patience", "0"]
    assert main([*argv, "--torque-limit", "2.5"]) == 0
    rep = json.loads(report.read_text())
    assert (rep["torque_limit_n_m"], rep["stability_relaxed"]) == (2.5, True)
    assert "stability check relaxed: gripper torque limit 2.5 N m" in capsys.readouterr().err


def test_an_assembly_too_heavy_for_the_limit_fails_naming_the_option(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", "stairs-1", "--out", str(out), "--torque-limit", "0.0001"]) == 1
    err = capsys.readouterr().err
    assert "too heavy" in err and "--torque-limit" in err and "Traceback" not in err
    assert not out.exists()


def test_the_torque_limit_is_refused_where_it_does_not_apply(capsys):
    assert main(["bench", "planners", "--torque-limit", "2"]) == 2
    assert "applies to bench table1, table2 and profile" in capsys.readouterr().err


def test_quiet_silences_progress(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", "stairs-1", "--out", str(out), "--quiet", "--patience", "0"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["plan", "no-such-task", "--out", "{out}"], "no built-in task"),
        (["plan", "stairs-1", "--robots", "2", "--out", "{out}"], "team of 2"),
        (["plan", "grid-2x3", "--out", "{out}"], "square"),
        (["plan", "{bad}", "--out", "{out}"], "bad.toml"),
        (["task", "export", "{bad}"], "bad.toml"),
    ],
)
def test_bad_input_exits_2_with_a_message_and_writes_nothing(tmp_path, capsys, argv, needle):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nrobots = "four"\n')
    out = tmp_path / "plan.json"
    argv = [a.format(out=out, bad=bad) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "stairs-1", "--time-limit", "-1", "--out", "x.json"],
        ["plan", "stairs-1", "--seed", "abc", "--out", "x.json"],
        ["plan", "stairs-1", "--planner", "greedy", "--out", "x.json"],
        ["plan", "stairs-1", "--torque-limit", "0", "--out", "x.json"],
        ["plan", "stairs-1", "--torque-limit", "heavy", "--out", "x.json"],
        ["bench", "table2", "--torque-limit", "-1"],
        ["run", "stairs-1", "--noise", "parts=3in"],
        ["run", "stairs-1", "--noise", "wheels=1mm"],
        ["execute", "x.json", "--noise", "sensing=-1mm"],
        ["run", "stairs-1", "--noise", "--noise-seed", "-1"],
        ["bench", "noise", "--noise", "parts"],
        ["bench", "noise", "--noise-seed", "1"],
        ["plan", "stairs-1"],
        ["plan", "stairs-1", "--out", "x.json", "--effort-fraction", "0"],
        ["plan", "stairs-1", "--out", "x.json", "--effort-fraction", "many"],
        ["frobnicate"],
    ],
)
def test_malformed_options_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert not (tmp_path / "x.json").exists()


def test_execute_replays_a_saved_plan_and_reports(tmp_path, capsys):
    plan, report = tmp_path / "plan.json", tmp_path / "report.json"
    assert main(["plan", "stairs-1", "--out", str(plan), "--quiet", "--patience", "1"]) == 0
    assert main(["execute", str(plan), "--report", str(report), "--quiet"]) == 0
    rep = json.loads(report.read_text())
    assert rep.keys() >= REPORT_KEYS and rep["video"] is None
    jsonschema.validate(rep, json.loads(REPORT_SCHEMA.read_text()))
    execution = rep["execution"]
    assert execution["success"] is True
    assert execution["max_position_error_m"] <= 0.005
    assert execution["max_angle_error_deg"] <= 2.0
    assert execution["dropped_parts"] == 0 and execution["robot_contacts"] == 0
    assert execution["steps"] > 0
    assert (rep["torque_limit_n_m"], rep["stability_relaxed"]) == (1.0, False)


def test_a_seeded_noisy_run_of_stairs_2_succeeds_and_reports_its_noise(tmp_path, capsys):
    """Measured (noise seed 3): final error 0.34 mm, largest fasten misalignment 1.9 mm."""
    report = tmp_path / "report.json"
    argv = ["run", "stairs-2", "--noise", "--noise-seed", "3", "--patience", "1"]
    assert main([*argv, "--report", str(report), "--quiet"]) == 0
    rep = json.loads(report.read_text())
    jsonschema.validate(rep, json.loads(REPORT_SCHEMA.read_text()))
    execution = rep["execution"]
    assert execution["noise"] == {
        "part_noise_m": 0.003,
        "part_noise_deg": 2.0,
        "sensor_noise_m": 0.0005,
        "sensor_noise_deg": 0.3,
        "base_noise_m": 0.002,
        "base_noise_deg": 0.2,
        "seed": 3,
    }
    assert execution["success"] is True
    assert execution["max_position_error_m"] < 0.001
    assert execution["max_fasten_position_m"] < 0.0025
    kinds = {c["before"] for c in execution["corrections"]}
    assert {"grasp", "mate"} <= kinds


def test_execute_refuses_a_plan_for_another_task(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    assert main(["plan", "stairs-1", "--out", str(plan), "--quiet", "--patience", "0"]) == 0
    assert main(["execute", str(plan), "--task", "stairs-2", "--quiet"]) == 2
    assert "not for 'stairs-2'" in capsys.readouterr().err


def test_bench_out_dir_that_is_a_file_is_bad_input(tmp_path, capsys):
    taken = tmp_path / "results"
    taken.write_text("keep me")
    assert main(["bench", "profile", "--task", "chair", "--out-dir", str(taken)]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert taken.read_text() == "keep me"


def test_plan_with_motions_saves_a_plan_whose_moves_were_all_found(tmp_path, capsys):
    out, report = tmp_path / "plan.json", tmp_path / "report.json"
    argv = ["plan", "stairs-1", "--motions", "--out", str(out), "--report", str(report)]
    assert main([*argv, "--patience", "1"]) == 0
    rep = json.loads(report.read_text())
    assert rep["replans"] == 0 and rep["timings"]["motion_s"] > 0
    assert "every move planned" in capsys.readouterr().err
    assert main(["execute", str(out), "--quiet"]) == 0


def test_plan_with_motions_that_find_no_path_exits_1_and_writes_nothing(
    tmp_path, capsys, monkeypatch
):
    import assembly_cell.planners.pipeline as execution
    from assembly_cell.planners.results import ScheduledPlan

    def no_path(task, planning, **kwargs):
        return ScheduledPlan(None, None, None, (), 3, 0.1, 0.2, ("m",), "no path for m")

    monkeypatch.setattr(execution, "plan_and_schedule", no_path)
    out = tmp_path / "plan.json"
    assert main(["plan", "stairs-1", "--motions", "--out", str(out), "--quiet"]) == 1
    assert "no plan with every move planned: no path for m" in capsys.readouterr().err
    assert not out.exists()


def test_bench_motion_plans_the_moves_asked_for(capsys):
    assert main(["bench", "motion", "--toy", "--n", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_moves"] == 2
    assert all(mode["found"] + mode["no_path"] == 2 for mode in out["modes"].values())


def _capture(monkeypatch, module, name, result):
    """Replace module.name by a stub recording its keyword arguments."""
    calls = []

    def stub(*args, **kwargs):
        calls.append(kwargs)
        return result

    monkeypatch.setattr(module, name, stub)
    return calls


def test_bench_tables_keep_their_own_defaults_unless_given(monkeypatch, tmp_path, capsys):
    """The CLI passes only the options given: runs and time limits default to the bench's."""
    from types import SimpleNamespace

    from assembly_cell.scripts import bench_table1, bench_table2

    out = SimpleNamespace(text="", files={})
    calls = _capture(monkeypatch, bench_table1, "table1", out)
    base = ["bench", "table1", "--out-dir", str(tmp_path), "--quiet"]
    assert main(base) == 0
    assert "runs" not in calls[0] and "time_limit" not in calls[0]
    assert calls[0]["patience"] == 15.0 and calls[0]["torque_limit"] is None
    assert main([*base, "--runs", "3", "--time-limit", "0"]) == 0
    assert calls[1]["runs"] == 3 and calls[1]["time_limit"] is None
    assert "tasks" not in calls[1]
    assert main([*base, "--tasks", "chair-regrasp,chair"]) == 0
    assert calls[2]["tasks"] == ["chair-regrasp", "chair"]
    calls = _capture(monkeypatch, bench_table2, "table2", out)
    assert main(["bench", "table2", "--out-dir", str(tmp_path), "--stairs", "3", "--quiet"]) == 0
    assert calls[0]["stairs"] == [3] and "grids" not in calls[0] and "checkpoints" not in calls[0]


def test_bench_planners_and_collisions_keep_their_own_defaults(monkeypatch, capsys):
    from assembly_cell.scripts import bench_collisions, bench_planners

    result = {"ours_checks_per_s": 1.0, "raw_checks_per_s": 1.0, "ratio": 1.0}
    calls = _capture(monkeypatch, bench_collisions, "bench_collisions", result)
    assert main(["bench", "collisions", "--out-dir", ""]) == 0
    assert calls == [{}]
    monkeypatch.setattr(bench_planners, "format_planners", lambda result: "")
    calls = _capture(monkeypatch, bench_planners, "bench_planners", {})
    assert main(["bench", "planners", "--out-dir", "", "--time-limit", "0"]) == 0
    assert calls == [{"patience": 15.0}]
    assert main(["bench", "planners", "--out-dir", "", "--runs", "2", "--time-limit", "5"]) == 0
    assert calls[1] == {"runs": 2, "naive_limit": 5.0, "patience": 15.0}


def test_backtracking_says_whether_it_proved_optimality(tmp_path, capsys):
    out, report = tmp_path / "plan.json", tmp_path / "report.json"
    argv = ["plan", "stairs-1", "--out", str(out), "--report", str(report)]
    assert main([*argv, "--local-search", "backtracking", "--patience", "0"]) == 0
    rep = json.loads(report.read_text())
    assert rep["stop"] == "patience" and rep["regrasps"] > 0
    err = capsys.readouterr().err
    assert "anytime: not proven optimal: backtracking was cut short (patience)" in err
    assert main([*argv, "--local-search", "backtracking"]) == 0
    assert json.loads(report.read_text())["stop"] == "complete"
    assert "anytime: optimal: no regrasp left" in capsys.readouterr().err


def test_the_arm_strength_check_is_relaxed_only_on_request_and_labelled(tmp_path, capsys):
    """The foam simple chair plans within 95% of the real arm's efforts; a stricter fraction
    (half the efforts: the arm's own weight alone takes about 69% of joint 4's) fails with
    nothing written; `--effort-fraction 100` relaxes the check and the report says so."""
    out, report = tmp_path / "plan.json", tmp_path / "report.json"
    argv = ["plan", "simple-chair", "--out", str(out), "--report", str(report), "--patience", "1"]
    assert main([*argv, "--effort-fraction", "0.5"]) == 1
    assert not out.exists() and not report.exists()
    assert main(argv) == 0
    rep = json.loads(report.read_text())
    assert (rep["effort_fraction"], rep["stability_relaxed"]) == (0.95, False)
    assert main([*argv, "--effort-fraction", "100"]) == 0
    rep = json.loads(report.read_text())
    assert (rep["effort_fraction"], rep["stability_relaxed"]) == (100.0, True)
    assert "static arm torques up to 100 of the efforts" in capsys.readouterr().err
