"""The notebooks run top to bottom with small settings, are committed with their outputs, and
the shipped table task file is sound.

Each notebook is executed with nbclient in a kernel of this interpreter (a kernel spec written
to a temporary JUPYTER_PATH, so no registered kernel is needed and none of the user's is used),
its parameter cell overridden by a cell inserted right after it: a short patience, few video
frames, outputs in a temporary directory, domains cached in a temporary directory.
"""

import os
import textwrap
from pathlib import Path

import pytest

from assembly_cell.scenarios.geometry import geom_volume
from assembly_cell.scenarios.grasps import MAX_GRASP_THICKNESS, grasp_is_stable
from assembly_cell.scenarios.taskfile import load_task
from assembly_cell.scripts.walkthrough import peg_grasps

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
TABLE = NOTEBOOKS / "table.toml"
CELL_TIMEOUT_S = 300


@pytest.fixture
def kernel_env(tmp_path, monkeypatch):
    """A python3 kernel spec for sys.executable, the checkout importable, a private cache."""
    from ipykernel.kernelspec import write_kernel_spec

    write_kernel_spec(tmp_path / "jupyter" / "kernels" / "python3")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    path = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), *([path] if path else [])]))
    monkeypatch.setenv("ASSEMBLY_CELL_CACHE", str(tmp_path / "cache"))
    return tmp_path


def run_notebook(name: str, overrides: str, workdir: Path):
    """Execute notebooks/<name> with `overrides` after its parameter cell; the executed notebook."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    tagged = [k for k, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, f"{name} needs exactly one cell tagged 'parameters'"
    nb.cells.insert(tagged[0] + 1, nbformat.v4.new_code_cell(textwrap.dedent(overrides)))
    client = nbclient.NotebookClient(
        nb,
        kernel_name="python3",
        timeout=CELL_TIMEOUT_S,
        resources={"metadata": {"path": str(workdir)}},
    )
    client.execute()
    return nb


def outputs(nb, kind: str) -> list:
    """Every output of one type ('stream', 'display_data', 'execute_result', 'error')."""
    return [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == kind
    ]


WIDGET = "application/vnd.jupyter.widget-view+json"


def interactive_view(nb) -> list:
    """The outputs of the cell tagged 'interactive-view' (the slider over the recorded states)."""
    cells = [c for c in nb.cells if "interactive-view" in c.metadata.get("tags", [])]
    assert len(cells) == 1, "a notebook needs exactly one cell tagged 'interactive-view'"
    return cells[0].outputs


def shows_a_view(outputs_: list) -> bool:
    """A widget (ipywidgets' slider) or a figure (the fallback strip) among the outputs."""
    data = [
        o.get("data", {}) for o in outputs_ if o.output_type in ("display_data", "execute_result")
    ]
    return any(WIDGET in d or "image/png" in d for d in data)


def text(nb) -> str:
    return "".join(o.get("text", "") for o in outputs(nb, "stream") if o.get("name") == "stdout")


def images(nb, mime: str) -> int:
    return sum(mime in o.get("data", {}) for o in outputs(nb, "display_data"))


def test_plan_and_execute_runs_stairs_1_with_a_short_video(kernel_env):
    out = kernel_env / "out"
    nb = run_notebook(
        "plan_and_execute.ipynb",
        f"""
        TASK = "stairs-1"
        PATIENCE = 1.0
        TIME_LIMIT = 20.0
        MAX_VIDEO_S = 1.0
        OUT_DIR = {str(out)!r}
        """,
        kernel_env,
    )
    assert not outputs(nb, "error")
    printed = text(nb)
    assert "success: True" in printed
    for planner in ("naive", "anytime"):
        assert any(line.split()[:1] == [planner] for line in printed.splitlines())
    video = out / "stairs-1.mp4"
    assert video.is_file() and video.stat().st_size > 1000
    assert "<video" in "".join(o["data"].get("text/html", "") for o in outputs(nb, "display_data"))
    assert images(nb, "image/png") >= 2  # the time profile, the final frame (and a strip)
    assert shows_a_view(interactive_view(nb))


def test_custom_task_writes_the_shipped_table_and_builds_it(kernel_env):
    out = kernel_env / "out"
    nb = run_notebook(
        "custom_task.ipynb",
        f"""
        PATIENCE = 1.0
        TIME_LIMIT = 20.0
        OUT_DIR = {str(out)!r}
        """,
        kernel_env,
    )
    assert not outputs(nb, "error")
    printed = text(nb)
    assert "success: True" in printed
    assert "not horizontal" not in printed
    assert load_task(out / "table.toml") == load_task(TABLE), "notebooks/table.toml is stale"
    assert images(nb, "image/png") >= 1  # the final frame (and a strip without ipywidgets)
    assert shows_a_view(interactive_view(nb))


@pytest.mark.parametrize("name", ["plan_and_execute.ipynb", "custom_task.ipynb"])
def test_the_committed_notebooks_carry_their_outputs(name):
    """Executed in place (scripts/run_notebooks.py): every code cell that prints or shows has
    its outputs, none an error, the interactive view's widget state is saved, the final frame
    is a PNG and no embedded video is over 1 MB."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    silent = [c for c in code if "print(" not in c.source and "display(" not in c.source]
    silent = [c for c in silent if "plt.show()" not in c.source]
    missing = [c.source.splitlines()[0] for c in code if c not in silent and not c.outputs]
    assert not missing, f"{name}: cells without their outputs: {missing}"
    assert all(c.execution_count is not None for c in code), f"{name} is not executed"
    assert not outputs(nb, "error")
    assert images(nb, "image/png") >= 1
    assert shows_a_view(interactive_view(nb))
    if any(WIDGET in o.get("data", {}) for o in interactive_view(nb)):
        assert nb.metadata.get("widgets", {}).get("application/vnd.jupyter.widget-state+json")
    html = "".join(o["data"].get("text/html", "") for o in outputs(nb, "display_data"))
    assert len(html) < 1_400_000  # an embedded mp4 of at most ~1 MB (base64 is 4/3 larger)


def test_table_task_file_fits_the_youbot():
    task = load_task(TABLE)
    assert (task.name, task.robots, len(task.parts), len(task.sequence)) == ("table", 4, 5, 7)
    assert [op.inputs for op in task.operations] == [
        ("top", "leg1", "leg2"),
        ("half_table", "leg3", "leg4"),
    ]
    assert task.assembly_parts("table") == ("top", "leg1", "leg2", "leg3", "leg4")
    for part in task.parts:
        panel, peg = part.geoms
        assert 2 * min(panel.size) <= MAX_GRASP_THICKNESS and 2 * peg.size[0] <= 0.020
        tip = part.world_T_initial.apply(peg.part_T_geom.apply([0.0, 0.0, peg.size[1]]))
        assert tip[2] - 2 * panel.size[2] >= 0.030  # the peg rises >= 30 mm above the panel
        assert part.world_T_initial.pos[2] == pytest.approx(panel.size[2])  # resting flat
        # balsa, 150 kg/m^3: light enough for one real arm to hold out at the operations
        assert part.mass == pytest.approx(150.0 * sum(map(geom_volume, part.geoms)), abs=1e-6)
        assert peg_grasps(task, part.name), f"{part.name} has no end-on peg grasp"
        world_T_tcp = part.world_T_initial @ peg_grasps(task, part.name)[0].part_T_tcp
        assert world_T_tcp.rotation[2, 2] == pytest.approx(-1.0)  # picked from above
        assert world_T_tcp.pos[2] <= 0.15
    top_peg = peg_grasps(task, "top")
    for op in task.operations:
        for name in op.inputs:
            if name in task.goal:  # a part (not an assembly) joins here: its pick-up grasp
                world_T_tcp = task.world_T_part(op, name) @ peg_grasps(task, name)[0].part_T_tcp
                assert abs(world_T_tcp.rotation[2, 2]) < 1e-9  # turned horizontal
                assert 0.20 <= world_T_tcp.pos[2] <= 0.40  # a side grasp the arm reaches
    # the robot holding the top carries the half table by that grasp to the second operation
    carry = task.operations[1].world_T_goal
    assert any(grasp_is_stable(task, "half_table", "top", g, carry) for g in top_peg)
