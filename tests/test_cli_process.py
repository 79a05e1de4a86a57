"""The command line as a process: interrupts, a closed stdout, --version, progress on stderr."""

import os
import re
import signal
import subprocess
import sys
import time

from assembly_cell.scripts.versions import package_version

CLI = [sys.executable, "-m", "assembly_cell.scripts.cli"]


def test_version_prints_the_package_version():
    out = subprocess.run([*CLI, "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    assert out.stdout == f"assembly-cell {package_version()}\n"


def test_a_closed_stdout_ends_quietly():
    done = subprocess.run(
        f"{sys.executable} -m assembly_cell.scripts.cli tasks | head -2",
        shell=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert len(done.stdout.splitlines()) == 2
    assert done.stderr == ""


def test_plain_progress_names_phases_and_the_files_written(tmp_path):
    out, report = tmp_path / "plan.json", tmp_path / "r.json"
    argv = ["plan", "stairs-1", "--out", str(out), "--report", str(report), "--patience", "1"]
    done = subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert "grasp search: Algorithm 1, 0.0 s" in lines
    assert any(line.startswith("grasp search: best ") and "(done)" in line for line in lines)
    assert lines[-2:] == [f"wrote plan: {out}", f"wrote report: {report}"]
    assert "\r" not in done.stderr  # plain lines, not bars, when stderr is not a terminal
    quiet = subprocess.run([*CLI, *argv, "--quiet"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_a_terminal_gets_bars(tmp_path):
    """On a 120-column pseudo-terminal stderr, the phases are tqdm bars: the domains counted to
    their total, the grasp search with its elapsed time (no rate of a count it does not have);
    the files written are still named on lines of their own."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    out = tmp_path / "plan.json"
    argv = ["plan", "stairs-1", "--out", str(out), "--patience", "1"]
    env = {**os.environ, "ASSEMBLY_CELL_CACHE": str(tmp_path / "cache")}
    process = subprocess.Popen([*CLI, *argv], stdout=slave, stderr=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # the terminal closed with the process
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert process.wait(timeout=300) == 0
    text = b"".join(chunks).decode("utf-8", "replace")
    assert "\r" in text and "domains: 100%|" in text
    assert re.search(r"grasp search: 00:0\d, best 0 regrasps", text), text[-2000:]
    assert "it/s" not in text
    assert f"wrote plan: {out}" in text.replace("\r\n", "\n").splitlines()


def _lines_until(process, needle: str, seen: list[str]) -> str:
    for line in process.stderr:
        seen.append(line)
        if needle in line:
            return line
    raise AssertionError(f"{needle!r} never came; stderr: {''.join(seen)}")


def test_ctrl_c_says_what_happens_and_a_second_one_ends_at_once_writing_nothing(tmp_path):
    """First Ctrl-C in Algorithm 1: said at once, hand-offs go on for the best plan; second:
    the process ends within a second, exit 130, no plan file, saying nothing was written."""
    out = tmp_path / "plan.json"
    process = subprocess.Popen(
        [*CLI, "plan", "stairs-9", "--out", str(out), "--patience", "60"],
        stderr=subprocess.PIPE,
        text=True,
    )
    seen: list[str] = []
    try:
        _lines_until(process, "grasp search: best", seen)  # the planner is running, has a plan
        os.kill(process.pid, signal.SIGINT)
        first = time.monotonic()
        warning = _lines_until(process, "Ctrl-C again", seen)
        assert time.monotonic() - first < 1.0
        assert warning == (
            "assembly-cell: Algorithm 1 stopped; planning hand-offs for the best plan "
            "(Ctrl-C again to abandon them)\n"
        )
        os.kill(process.pid, signal.SIGINT)
        second = time.monotonic()
        rest = process.stderr.read()
        status = process.wait(timeout=10)
        assert time.monotonic() - second < 1.0
    finally:
        process.kill()
        process.wait()
    assert status == 130
    assert rest.splitlines()[-1] == (
        "assembly-cell: interrupted during hand-offs (hand-offs abandoned: a plan without them "
        "is not a valid plan); nothing written"
    )
    assert list(tmp_path.iterdir()) == []


QUICK_COMMAND = """
import contextlib, io, json, sys
from assembly_cell.scenarios import grasps
from assembly_cell.scripts.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    status = main(sys.argv[1:])
print(json.dumps([status, grasps._generated.cache_info().misses, sorted(sys.modules)]))
"""
HEAVY = ("ompl", "ortools", "scipy", "matplotlib", "PIL", "imageio", "dask")


def test_tasks_and_task_export_start_fast_without_the_planners_libraries():
    """What keeps `tasks` and `task export` under a second: no grasp is generated and none of
    OMPL, CP-SAT, the motion planner or the plotting and imaging libraries is imported."""
    import json

    for argv in (["tasks"], ["task", "export", "chair"]):
        out = subprocess.run(
            [sys.executable, "-c", QUICK_COMMAND, *argv], capture_output=True, text=True, timeout=60
        )
        status, generated, modules = json.loads(out.stdout)
        assert (status, generated) == (0, 0), argv
        assert not [m for m in modules if m.split(".")[0] in HEAVY], argv
        motion = [m for m in modules if m.startswith("assembly_cell.planners.motion.")]
        assert motion == ["assembly_cell.planners.motion.planner_names"], argv
        assert "assembly_cell.planners.grasp.exact_master" not in modules, argv
