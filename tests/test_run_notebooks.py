"""Executing notebooks in place: outputs written back, a missing notebook refused."""

import nbformat
import pytest

from assembly_cell.scripts.run_notebooks import execute_in_place, main

pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")


def test_a_notebook_is_written_back_with_its_outputs(tmp_path, monkeypatch):
    from ipykernel.kernelspec import write_kernel_spec

    write_kernel_spec(tmp_path / "jupyter" / "kernels" / "python3")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    path = tmp_path / "tiny.ipynb"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import os\nprint(6 * 7, os.getcwd())")]
    nbformat.write(nb, path)
    assert execute_in_place(path, timeout_s=60) > 0
    (cell,) = nbformat.read(path, as_version=4).cells
    assert cell.execution_count == 1
    assert cell.outputs[0].text == f"42 {tmp_path}\n"  # run in the notebook's folder


def test_a_missing_notebook_is_refused_with_status_2(tmp_path, capsys):
    assert main([str(tmp_path / "none.ipynb")]) == 2
    assert capsys.readouterr().err == f"run_notebooks: error: no notebook {tmp_path}/none.ipynb\n"
