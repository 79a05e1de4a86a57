"""Formatting of the benches' tables: aligned plain-text columns, table cells, CSV text.

Pure functions; cells read like the paper's ('21.3 (SD 27.7)', '> 711.9 (19/50 timed out)',
'No sol.'). A relaxed stability check is named in every title (`torque_label`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from assembly_cell.scenarios.grasps import GRIPPER_TORQUE_LIMIT
from assembly_cell.scripts.paper_figures import PAPER_RUNS_TABLE1

PLANNER_TITLES = {"naive": "Naive CSP", "anytime": "Our planner"}
TASK_TITLES = {
    "simple-chair": "Simple Chair",
    "chair": "Chair (Fig. 5a)",
    "chair-regrasp": "Chair, no 0-regrasp plan",
}


def format_rows(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A plain-text table with aligned columns."""
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=True)]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(header, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    for row in rows:
        lines.append("  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
    return "\n".join(lines)


def fixed(value: float | None, digits: int = 1) -> str:
    """`value` with `digits` decimals, '-' for None."""
    return "-" if value is None else f"{value:.{digits}f}"


def duration_label(seconds: float) -> str:
    """'1 h', '90 s', '2 min': a checkpoint as a column title."""
    if seconds >= 3600 and seconds % 3600 == 0:
        return f"{seconds / 3600:g} h"
    if seconds >= 60 and seconds % 60 == 0:
        return f"{seconds / 60:g} min"
    return f"{seconds:g} s"


def time_cell(agg: Mapping[str, Any]) -> str:
    """'21.3 (SD 27.7)', or '> 711.9 (19/50 timed out)' like the paper, or 'No sol.'."""
    if agg["solved"] == 0 and agg["timeouts"] > 0:
        return "No sol."
    if agg["planning_lower_bound_s"] is not None:
        return f"> {agg['planning_lower_bound_s']:.1f} ({agg['timeouts']}/{agg['runs']} timed out)"
    if agg["planning_mean_s"] is None:
        return "-"
    sd = agg["planning_sd_s"]
    return f"{agg['planning_mean_s']:.1f}" + ("" if sd is None else f" (SD {sd:.1f})")


def paper_time_cell(paper: Mapping[str, Any]) -> str:
    """A `PAPER_TABLE1` entry as `time_cell` writes ours."""
    if "lower_bound_s" in paper:
        return f"> {paper['lower_bound_s']:.1f} ({paper['timeouts']}/{PAPER_RUNS_TABLE1} timed out)"
    return f"{paper['mean_s']:.1f} (SD {paper['sd_s']:.1f})"


def histogram_cell(hist: Mapping[str, int], runs: int) -> str:
    """'0: 44, 1: 6 (of 50)': how many runs ended with each regrasp count."""
    if not hist:
        return "-"
    return ", ".join(f"{k}: {n}" for k, n in hist.items()) + f" (of {runs})"


def torque_label(torque_limit: float | None) -> str:
    """'' for the default limit, else a clear note that the stability check was relaxed."""
    if torque_limit is None or torque_limit == GRIPPER_TORQUE_LIMIT:
        return ""
    return (
        f"STABILITY CHECK CHANGED: gripper torque limit {torque_limit:g} N m "
        f"(the YouBot's is {GRIPPER_TORQUE_LIMIT:g} N m)"
    )


def csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    """CSV of `columns` (missing, None and non-finite values blank; floats at full precision)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: _csv_value(row.get(c)) for c in columns})
    return buf.getvalue()


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return value
