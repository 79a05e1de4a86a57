"""OMPL's tooling: the motion planner chosen by name, plan files that carry timed trajectories
(replayed without planning, exported per robot) and `bench motion` through ompl.tools.Benchmark."""

import contextlib
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

import assembly_cell.planners.motion.planning as planning
import assembly_cell.planners.scheduling.cascade as cascade
from assembly_cell.cell.steps import Fasten, Give, Grip, Move, Parallel, Release, Schedule
from assembly_cell.planners.grasp.plan_file import PLAN_FORMAT, load_plan
from assembly_cell.planners.motion.benchmark import MotionProblem, benchmark_problems, summarise
from assembly_cell.planners.motion.export import COLUMNS, track_arrays
from assembly_cell.planners.motion.planning import MotionBounds, Resolution, TimedPath
from assembly_cell.planners.motion.saved import (
    SavedMotions,
    motions_from_json,
    motions_to_json,
    robot_tracks,
)
from assembly_cell.planners.scheduling.params import ScheduleParams
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scripts.cli import main


def q(x, arm=0.5):
    return np.r_[x, 0.0, 0.0, np.full(5, arm)]


def tiny_schedule() -> Schedule:
    """Robot 0 moves 1 s and settles 0.5 s, grips; both move together (robot 1 from 0.5 s),
    robot 0 gives to robot 1, which releases."""
    a = Move(0, TimedPath([0.0, 1.0], [q(0.0), q(1.0)]), "a", 0.5)
    b = Move(0, TimedPath([0.0, 2.0], [q(1.0), q(2.0)]), "b", 0.0)
    c = Move(1, TimedPath([0.0, 0.5, 1.5], [q(5.0), q(5.0), q(4.0)]), "c", 0.2)
    return Schedule(
        np.array([q(0.0), q(5.0)]),
        (
            a,
            Grip(0, "p", "grip", Pose([0.0, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0])),
            Parallel((b, c), "b | c"),
            Give(0, "p", 1, "p", "give", None),
            Fasten((("p", "q"),), "fasten"),
            Release(1, "p", "release"),
        ),
    )


def test_an_unknown_motion_planner_is_refused_by_the_params_and_the_command_line(capsys):
    with pytest.raises(InputError, match="rrt-connect"):
        ScheduleParams(motion_planner="a-star")
    assert ScheduleParams().motion_planner == "rrt-connect"
    with pytest.raises(SystemExit) as exit_:
        main(["plan", "stairs-1", "--out", "x.json", "--motion-planner", "a-star"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "a-star" in err and "rrt-connect" in err and "kpiece" in err


def test_the_cascade_searches_with_the_chosen_planner(monkeypatch):
    from assembly_cell.planners.pipeline import CellSession, prepare

    task = builtin_task("stairs-1")
    seen = []
    real = cascade.plan_motion

    def spy(*args, **kwargs):
        seen.append(kwargs["planner"])
        return real(*args, **kwargs)

    monkeypatch.setattr(cascade, "plan_motion", spy)
    from assembly_cell.planners.grasp.config import PlanningConfig
    from assembly_cell.planners.pipeline import plan_and_schedule

    session = CellSession(task)
    scheduled = plan_and_schedule(task, PlanningConfig(patience_s=1.0), session=session)
    seen.clear()
    params = ScheduleParams(motion_planner="kpiece")
    _, sched = prepare(task, scheduled.planning.plan, session, schedule_params=params)
    assert len(seen) >= 2 and set(seen) == {"kpiece"}  # stairs-1 searches two base moves
    assert all(m.duration_s > 0 for m in sched.moves)


def test_saved_motions_round_trip_through_json():
    saved = SavedMotions("rrt", tiny_schedule(), (("a", "straight", 0.01, 7, 1.0),), 0.5, ("w",))
    back = motions_from_json(json.loads(json.dumps(motions_to_json(saved))))
    assert back.motion_planner == "rrt" and back.moves == saved.moves and back.waits == ("w",)
    assert [type(s) for s in back.schedule.steps] == [type(s) for s in saved.schedule.steps]
    for mine, theirs in zip(saved.schedule.steps, back.schedule.steps, strict=True):
        for m, t in zip(
            getattr(mine, "moves", (mine,)), getattr(theirs, "moves", (theirs,)), strict=True
        ):
            if isinstance(m, Move):
                np.testing.assert_array_equal(m.path.times, t.path.times)
                np.testing.assert_array_equal(m.path.configs, t.path.configs)
                assert (m.robot, m.name, m.settle_s) == (t.robot, t.name, t.settle_s)
    grip = back.schedule.steps[1]
    np.testing.assert_array_equal(grip.gripper_T_part.pos, [0.0, 0.0, 0.1])
    assert back.schedule.steps[4].pairs == (("p", "q"),)


def test_robot_tracks_follow_the_steps_in_time():
    r0, r1 = robot_tracks(tiny_schedule())
    # robot 0: moves 0..1 s, settles to 1.5 s, grips, moves 1.5..3.5 s, gives at 3.5 s
    np.testing.assert_allclose(r0.times, [0.0, 1.0, 1.5, 3.5])
    np.testing.assert_allclose(r0.configs[:, 0], [0.0, 1.0, 1.0, 2.0])
    assert r0.closed.tolist() == [0, 0, 1, 0]
    # robot 1: stands to 1.5 s, path 1.5..3.0 s (its own 0.5 s hold first), the group ends
    # at 3.5 s (robot 0's 2 s), takes at 3.5 s and releases at the same instant
    np.testing.assert_allclose(r1.times, [0.0, 1.5, 2.0, 3.0, 3.5])
    np.testing.assert_allclose(r1.configs[:, 0], [5.0, 5.0, 5.0, 4.0, 4.0])
    assert r1.closed.tolist() == [0, 0, 0, 0, 0]
    arrays = track_arrays(tiny_schedule())
    assert arrays[0].shape == (4, len(COLUMNS)) and arrays[0][2, -1] == 0.0  # closed
    assert arrays[0][0, -1] == pytest.approx(0.0115)


@pytest.fixture(scope="module")
def motion_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("ompltools")
    plan, report = out / "plan.json", out / "report.json"
    argv = ["plan", "stairs-1", "--motions", "--motion-planner", "rrt", "--patience", "1"]
    assert main([*argv, "--out", str(plan), "--report", str(report), "--quiet"]) == 0
    return plan, json.loads(report.read_text())


def test_plan_with_motions_saves_every_timed_path_and_the_planner(motion_plan):
    plan, report = motion_plan
    data = json.loads(plan.read_text())
    assert data["format"] == PLAN_FORMAT == "assembly-cell-plan/2"
    assert data["motion_planner"] == report["motion_planner"] == "rrt"
    motions = data["motions"]
    assert len(motions["moves"]) == 19  # measured (20 before the 8 mm base clearance)
    kinds = {s["type"] for s in motions["steps"]}
    assert {"move", "grip", "release", "fasten"} <= kinds
    for step in motions["steps"]:
        for m in step.get("moves", [step] if step["type"] == "move" else []):
            assert m["times"][0] == 0.0 and len(m["configs"]) == len(m["times"])


def test_execute_replays_saved_motions_without_calling_ompl(motion_plan, monkeypatch, tmp_path):
    def forbidden(*args, **kwargs):
        raise AssertionError("motion planning called while replaying a saved plan")

    monkeypatch.setattr(planning, "plan_motion", forbidden)
    monkeypatch.setattr(planning, "_ompl_path", forbidden)
    monkeypatch.setattr(cascade, "plan_motion", forbidden)
    plan, _ = motion_plan
    report = tmp_path / "r.json"
    assert main(["execute", str(plan), "--quiet", "--report", str(report)]) == 0
    rep = json.loads(report.read_text())
    assert rep["execution"]["success"] and rep["motion_planner"] == "rrt"
    assert rep["execution"]["moves"] == 19
    assert rep["timings"]["motion_s"] == 0.0  # nothing planned in this command


def test_a_plan_file_of_format_1_is_still_read(motion_plan, tmp_path):
    plan, _ = motion_plan
    data = json.loads(plan.read_text())
    data["format"] = "assembly-cell-plan/1"
    del data["motions"], data["motion_planner"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    loaded = load_plan(old, builtin_task("stairs-1"))
    assert loaded.motions is None and loaded.motion_planner is None


def test_trajectories_export_writes_per_robot_arrays(motion_plan, tmp_path, capsys):
    plan, _ = motion_plan
    out = tmp_path / "tracks"
    assert main(["trajectories", "export", str(plan), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["robot0.csv", "robot1.csv", "robot2.csv", "robot3.csv", "trajectories.npz"]
    header, *rows = (out / "robot2.csv").read_text().splitlines()
    assert header.split(",") == list(COLUMNS)
    table = np.array([[float(v) for v in r.split(",")] for r in rows])
    assert np.all(np.diff(table[:, 0]) > 0)  # time increases
    npz = np.load(out / "trajectories.npz")
    np.testing.assert_allclose(npz["robot2_x_m"], table[:, 1], rtol=1e-8)
    assert set(np.unique(table[:, -1])) <= {0.0, 0.0115}
    assert "wrote" in capsys.readouterr().out


def test_trajectories_export_of_a_plan_without_motions_is_bad_input(tmp_path, capsys):
    plan = tmp_path / "p.json"
    assert main(["plan", "stairs-1", "--patience", "1", "--out", str(plan), "--quiet"]) == 0
    assert main(["trajectories", "export", str(plan), "--out", str(tmp_path / "t")]) == 2
    assert "plan --motions" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def wall(q) -> bool:
    """A wall at x = 0 with a gap at 0.4 < y < 0.8."""
    return not (abs(q[0]) < 0.1 and not 0.4 < q[1] < 0.8)


def test_benchmark_writes_ompl_logs_and_the_planner_arena_database(tmp_path):
    bounds = MotionBounds((-2.0, -2.0), (2.0, 2.0), np.zeros(5), np.zeros(5))
    problem = MotionProblem("wall", q(-1.0, 0.0), q(1.0, 0.0), wall, bounds, Resolution(0.03, 0.05))
    files = benchmark_problems(
        [problem, problem], ["rrt-connect", "kpiece"], tmp_path, stem="b", time_limit_s=1.0, runs=2
    )
    assert [p.name for p in files.logs] == ["b-00.log", "b-01.log"]
    text = files.logs[0].read_text()
    assert text.startswith("OMPL version") and "Experiment wall" in text
    assert "2 planners" in text
    with contextlib.closing(sqlite3.connect(files.database)) as db:
        assert db.execute("SELECT COUNT(*) FROM experiments").fetchone() == (2,)
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone() == (8,)  # 2 x 2 planners x 2
    rows = {r["planner"]: r for r in summarise(files.database)}
    assert set(rows) == {"geometric_RRTConnect", "geometric_KPIECE1"}
    assert all(r["runs"] == 4 and r["solved"] == 1.0 for r in rows.values())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b-00.log", "b-01.log", "b.db"]


def test_bench_motion_runs_a_tasks_searched_moves(tmp_path, capsys):
    argv = ["bench", "motion", "--task", "stairs-1", "--runs", "1", "--time-limit", "0.5"]
    argv += ["--torque-limit", "1.5"]  # accepted by bench motion, as by the other benches
    assert main([*argv, "--motion-planners", "rrt-connect", "--out-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "3 searched moves of stairs-1" in out and "geometric_RRTConnect" in out
    assert (tmp_path / "motion-stairs-1.db").exists()
    assert (tmp_path / "motion-stairs-1-01.log").exists()


def test_bench_motion_refuses_an_unknown_planner(tmp_path, capsys):
    argv = ["bench", "motion", "--motion-planners", "rrt,a-star", "--out-dir", str(tmp_path)]
    assert main(argv) == 2
    assert "a-star" in capsys.readouterr().err


def test_a_plan_with_motions_and_its_report_validate_against_the_schemas(motion_plan):
    import jsonschema

    plan, report = motion_plan
    schemas = Path(__file__).resolve().parents[1] / "docs" / "schemas"
    data = json.loads(plan.read_text())
    jsonschema.validate(data, json.loads((schemas / "plan.schema.json").read_text()))
    jsonschema.validate(report, json.loads((schemas / "report.schema.json").read_text()))
    data["motions"]["steps"][0]["times"] = "soon"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, json.loads((schemas / "plan.schema.json").read_text()))
