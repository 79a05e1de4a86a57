"""Execute the notebooks in place, so that they are committed with their outputs.

`python -m assembly_cell.scripts.run_notebooks [NOTEBOOK ...]` (default: every notebook in
notebooks/) runs each top to bottom with nbclient in the `python3` kernel of this interpreter
(ipykernel's), in the notebooks' folder, with the settings of its parameter cell, and writes it
back with its outputs and the widgets' state. A notebook whose cell fails is not written.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
CELL_TIMEOUT_S = 1200


def execute_in_place(path: Path, timeout_s: float = CELL_TIMEOUT_S) -> float:
    """Run the notebook at `path` and write it back with its outputs; the seconds it took.
    nbclient's CellExecutionError (the file left as it was) when a cell fails."""
    import nbclient
    import nbformat

    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    nbclient.NotebookClient(
        nb,
        kernel_name="python3",
        timeout=timeout_s,
        store_widget_state=True,
        resources={"metadata": {"path": str(path.parent)}},
    ).execute()
    nbformat.write(nb, path)
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="run_notebooks", description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", type=Path, help="default: notebooks/*.ipynb")
    args = parser.parse_args(argv)
    paths = args.notebooks or sorted(NOTEBOOKS.glob("*.ipynb"))
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        print(f"run_notebooks: error: no notebook {', '.join(missing)}", file=sys.stderr)
        return 2
    for path in paths:
        seconds = execute_in_place(path)
        print(f"{path}: executed in {seconds:.0f} s, {path.stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
