"""Table 1 (section 6.1): naive and anytime on Simple Chair and Chair, the paper beside ours.

Files `table1.{txt,csv,json}` in the output folder (`table1-torque<N>.*` with a torque limit
other than the default), written through `scripts.bench_sweep.sweep_and_write`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scripts.bench_sweep import (
    BenchOutput,
    Report,
    check_runs,
    experiment_stem,
    sweep_and_write,
    torque_fields,
)
from assembly_cell.scripts.paper_figures import (
    PAPER_RUNS_TABLE1,
    PAPER_TABLE1,
    PLANNERS,
    TABLE1_TASKS,
)
from assembly_cell.scripts.plan_worker import plan_run, torque_of
from assembly_cell.scripts.run_statistics import summarize
from assembly_cell.scripts.sweep import Progress, RunFn, RunSpec
from assembly_cell.scripts.table_format import (
    PLANNER_TITLES,
    TASK_TITLES,
    csv_text,
    fixed,
    format_rows,
    histogram_cell,
    paper_time_cell,
    time_cell,
    torque_label,
)


def table1_specs(
    runs: int,
    time_limit: float | None,
    patience: float | None,
    torque_limit: float | None = None,
    tasks: Sequence[str] = TABLE1_TASKS,
) -> list[RunSpec]:
    """Both planners on each of `tasks` (default the two chairs), seeds 0..runs-1 (the seed
    shuffles the domains)."""
    check_runs(runs)
    check_tasks(tasks)
    return [
        RunSpec(
            task,
            planner,
            seed,
            time_limit,
            patience if planner == "anytime" else None,
            torque_limit=torque_limit,
        )
        for task in tasks
        for planner in PLANNERS
        for seed in range(runs)
    ]


TABLE1_COLUMNS = (
    "task",
    "planner",
    "runs",
    "solved",
    "timeouts",
    "errors",
    "planning_mean_s",
    "planning_sd_s",
    "planning_lower_bound_s",
    "algorithm2_per_regrasp_mean_s",
    "algorithm2_per_regrasp_sd_s",
    "handoffs_mean",
    "first_solution_mean_s",
    "best_solution_mean_s",
    "collision_checks_mean",
    "paper_planning_s",
    "paper_sd_s",
    "paper_timeouts",
    "torque_limit_n_m",
)


def check_tasks(tasks: Sequence[str]) -> None:
    """One clear InputError for an empty or unknown task list (built-in tasks only)."""
    if not tasks:
        raise InputError("table1 needs at least one task (e.g. --tasks simple-chair,chair)")
    for task in tasks:
        builtin_task(task)


def table1_rows(records: Mapping[str, Mapping], specs: Sequence[RunSpec], time_limit):
    """Aggregates per (task, planner) in table order."""
    rows = []
    for task in dict.fromkeys(s.task for s in specs):
        for planner in dict.fromkeys(s.planner for s in specs):
            group = [records.get(s.key) for s in specs if (s.task, s.planner) == (task, planner)]
            group = [r for r in group if r is not None]
            rows.append({"task": task, "planner": planner, **summarize(group, time_limit)})
    return rows


def format_table1(
    rows: Sequence[Mapping[str, Any]], time_limit, patience, torque_limit: float | None = None
) -> str:
    """The Table 1 text: planning times, how the runs ended, Algorithm 2 and plan figures."""
    by = {(r["task"], r["planner"]): r for r in rows}
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    runs = max((r["runs"] for r in rows), default=0)
    relaxed = torque_label(torque_limit)
    head = [
        f"Table 1: planning time (s) over {runs} runs per task and planner "
        f"(time limit {fixed(time_limit, 0)} s, patience {fixed(patience, 0)} s); "
        f"paper: {PAPER_RUNS_TABLE1} runs, 30 min, 15 s",
        *([relaxed] if relaxed else []),
        "",
    ]
    header = ["Task", "Naive CSP", "paper", "Our planner", "paper"]
    body = []
    for task in tasks:
        row = [TASK_TITLES.get(task, task)]
        for planner in PLANNERS:
            agg = by.get((task, planner))
            paper = PAPER_TABLE1.get((task, planner))
            row += [time_cell(agg) if agg else "-", paper_time_cell(paper) if paper else "-"]
        body.append(row)
    parts = head + [format_rows(header, body), ""]

    header = ["Task", "Planner", "solved", "timeouts", "errors", "regrasps at the end", "paper"]
    body = []
    for task in tasks:
        for planner in PLANNERS:
            agg = by.get((task, planner))
            if not agg:
                continue
            paper = PAPER_TABLE1.get((task, planner), {})
            paper_hist = paper.get("regrasps")
            paper_cell = (
                histogram_cell({str(k): v for k, v in paper_hist.items()}, PAPER_RUNS_TABLE1)
                if paper_hist
                else ("0: 50 (of 50)" if task == "simple-chair" and planner == "naive" else "-")
            )
            body.append(
                [
                    TASK_TITLES.get(task, task),
                    PLANNER_TITLES[planner],
                    str(agg["solved"]),
                    f"{agg['timeouts']} (paper {paper.get('timeouts', '-')})",
                    str(agg["errors"]),
                    histogram_cell(agg["regrasps_histogram"], agg["runs"]),
                    paper_cell,
                ]
            )
    parts += [format_rows(header, body), ""]

    header = [
        "Task",
        "Planner",
        "Alg. 2 s/regrasp",
        "paper",
        "hand-offs",
        "first plan s",
        "best plan s",
        "collision checks",
    ]
    body = []
    for task in tasks:
        for planner in PLANNERS:
            agg = by.get((task, planner))
            if not agg:
                continue
            paper = PAPER_TABLE1.get((task, planner), {})
            alg2 = agg["algorithm2_per_regrasp_mean_s"]
            alg2_cell = (
                "-"
                if alg2 is None
                else (
                    f"{alg2:.3f}"
                    + (
                        ""
                        if agg["algorithm2_per_regrasp_sd_s"] is None
                        else f" (SD {agg['algorithm2_per_regrasp_sd_s']:.3f})"
                    )
                    + f" n={agg['algorithm2_regrasps']}"
                )
            )
            body.append(
                [
                    TASK_TITLES.get(task, task),
                    PLANNER_TITLES[planner],
                    alg2_cell,
                    f"{paper['algorithm2_s']:.2f} (SD ~0)" if "algorithm2_s" in paper else "-",
                    fixed(agg["handoffs_mean"], 2),
                    fixed(agg["first_solution_mean_s"], 2),
                    fixed(agg["best_solution_mean_s"], 2),
                    fixed(agg["collision_checks_mean"], 0),
                ]
            )
    parts += [format_rows(header, body)]
    errors = sorted({m for r in rows for m in r["error_messages"]})
    if errors:
        parts += ["", "Errors:"] + [f"  {m}" for m in errors]
    return "\n".join(parts) + "\n"


def table1_csv(rows: Sequence[Mapping[str, Any]], torque_limit_n_m: float):
    """CSV rows (one per task x planner, with the paper's figures) and their columns; one
    `regrasps_<k>` column per final regrasp count up to the largest seen."""
    hist_max = max((int(k) for r in rows for k in r["regrasps_histogram"]), default=0)
    hist_cols = [f"regrasps_{k}" for k in range(hist_max + 1)]
    csv_rows = []
    for r in rows:
        paper = PAPER_TABLE1.get((r["task"], r["planner"]), {})
        csv_rows.append(
            {
                **r,
                **{
                    f"regrasps_{k}": r["regrasps_histogram"].get(str(k), 0)
                    for k in range(hist_max + 1)
                },
                "paper_planning_s": paper.get("mean_s", paper.get("lower_bound_s")),
                "paper_sd_s": paper.get("sd_s"),
                "paper_timeouts": paper.get("timeouts"),
                "torque_limit_n_m": torque_limit_n_m,
            }
        )
    columns = list(TABLE1_COLUMNS[:9]) + hist_cols + list(TABLE1_COLUMNS[9:])
    return csv_rows, columns


def table1(
    runs: int = PAPER_RUNS_TABLE1,
    time_limit: float | None = 1800.0,
    patience: float | None = 15.0,
    jobs: int | None = None,
    out_dir: str | os.PathLike = "bench",
    dask: str | None = None,
    *,
    run_one: RunFn = plan_run,
    progress: Progress | bool | None = None,
    torque_limit: float | None = None,
    tasks: Sequence[str] = TABLE1_TASKS,
) -> BenchOutput:
    """Table 1: naive and anytime on `tasks` (default Simple Chair and Chair); files
    table1.{txt,csv,json} (table1-torque<N>.* with a torque limit other than the default)."""
    specs = table1_specs(runs, time_limit, patience, torque_limit, tasks)

    def render(records: Mapping[str, Mapping[str, Any]]) -> Report:
        rows = table1_rows(records, specs, time_limit)
        csv_rows, columns = table1_csv(rows, torque_of(specs[0]))
        summary = {
            "experiment": "table1",
            "runs": runs,
            "time_limit_s": time_limit,
            "patience_s": patience,
            **torque_fields(specs[0]),
            "rows": rows,
            "paper": [
                {"task": t, "planner": p, **{str(k): v for k, v in d.items()}}
                for (t, p), d in PAPER_TABLE1.items()
            ],
            "records": list(records.values()),
        }
        text = format_table1(rows, time_limit, patience, torque_limit)
        return Report(
            text, summary, {"txt": text, "csv": csv_text(columns, csv_rows), "json": summary}
        )

    return sweep_and_write(
        experiment_stem("table1", torque_limit),
        specs,
        render,
        run_one=run_one,
        out_dir=out_dir,
        jobs=jobs,
        dask=dask,
        progress=progress,
    )
