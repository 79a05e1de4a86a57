"""How far from the best is Algorithm 1? The exact planner's proven minimum against anytime runs.

Per task: one exact run (the minimum does not depend on the seed; its time may) gives the
proven minimum, or the bound it reached within the time limit, and the time to prove it; N
anytime runs (seeds 0..N-1, the paper's patience) give the regrasps at 15 s, at 60 s and at
their end. Only grasp planning is timed (domains are cached and built before the clock
starts, with the holders `plan` adds where an operation has no assignment); hand-offs
(Algorithm 2) do not change the count and are not planned. Runs go through
`scripts.sweep.run_sweep`: resumable (`<out_dir>/optimality-runs.jsonl`), `jobs` worker
processes or a Dask cluster.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scripts.bench_sweep import (
    Report,
    experiment_stem,
    progress_printer,
    sweep_and_write,
)
from assembly_cell.scripts.paper_figures import TABLE2_GRIDS, TABLE2_STAIRS
from assembly_cell.scripts.sweep import RunFn, RunSpec

CHECKPOINTS_S = (15.0, 60.0)


def optimality_tasks(
    stairs: Sequence[int] | None = None, grids: Sequence[int] | None = None
) -> list[str]:
    """The chairs, then stairs-N and grid-NxN (default: Table 2's sizes)."""
    stairs = TABLE2_STAIRS if stairs is None else stairs
    grids = TABLE2_GRIDS if grids is None else grids
    return [
        "simple-chair",
        "chair",
        *(f"stairs-{n}" for n in stairs),
        *(f"grid-{n}x{n}" for n in grids),
    ]


def optimality_specs(
    tasks: Sequence[str],
    runs: int,
    time_limit: float | None,
    patience: float | None,
    torque_limit: float | None = None,
) -> list[RunSpec]:
    """Per task: the exact run (seed 0), then the anytime runs (seeds 0..runs-1); a
    `torque_limit` other than the YouBot's relaxes the domains' stability check."""
    if runs < 1:
        raise InputError(f"runs must be at least 1, not {runs}")
    specs = []
    for task in tasks:
        specs.append(RunSpec(task, "exact", 0, time_limit, None, torque_limit=torque_limit))
        specs += [
            RunSpec(task, "anytime", seed, time_limit, patience, torque_limit=torque_limit)
            for seed in range(runs)
        ]
    return specs


def grasp_run(spec: RunSpec) -> dict[str, Any]:
    """One grasp-planning run on the real domains (worker side): the planner's figures."""
    from assembly_cell.cell.collision import CollisionChecker
    from assembly_cell.cell.world import World
    from assembly_cell.planners.grasp.anytime import anytime
    from assembly_cell.planners.grasp.domains import DomainCache, DomainParams, shuffled
    from assembly_cell.planners.grasp.exact import exact
    from assembly_cell.planners.grasp.swaps import more_holders
    from assembly_cell.planners.grasp.task_problem import build_problem
    from assembly_cell.scenarios.builtin import builtin_task

    task = builtin_task(spec.task)
    checker = CollisionChecker(World(task))
    t0 = time.perf_counter()
    params = DomainParams(
        **({} if spec.torque_limit is None else {"torque_limit": spec.torque_limit})
    )
    cache = DomainCache()
    domains = shuffled(cache.domains(task, checker, params), spec.seed)
    limits = (params.torque_limit, params.effort_fraction)
    while True:  # the holders `plan` adds where an operation has no assignment (holders.md)
        probe = build_problem(task, domains, checker, *limits)
        more = more_holders(task, checker, probe, domains, cache, params, spec.seed)
        if more is None:
            break
        domains = more
    domains_s = time.perf_counter() - t0
    problem = build_problem(task, domains, checker, *limits)  # a fresh memo for the clock
    if spec.planner == "exact":
        plan = exact(problem, time_limit=spec.time_limit, seed=spec.seed)
        extra = {
            "lower_bound": plan.lower_bound,
            "optimal": plan.optimal,
            "proof_s": plan.elapsed_s if plan.optimal else None,
            "bounds": [list(b) for b in plan.bounds],
            "iterations": plan.iterations,
            "cuts": plan.cuts,
        }
    elif spec.planner == "anytime":
        plan = anytime(problem, time_limit=spec.time_limit, patience=spec.patience, seed=spec.seed)
        extra = {}
    else:
        raise InputError(f"bench optimality runs exact and anytime, not {spec.planner!r}")
    return {
        "links": len(problem.csp.links),
        "regrasps": plan.regrasps,
        "stop": plan.stop.value,
        "elapsed_s": plan.elapsed_s,
        "best_solution_s": plan.best_solution_s,
        "profile": [list(p) for p in plan.profile],
        "collision_checks": plan.collision_checks,
        "domains_s": domains_s,
        "torque_limit_n_m": params.torque_limit,
        **extra,
    }


def regrasps_at(profile: Sequence[Sequence[float]], at_s: float) -> int | None:
    """A run's regrasps at `at_s` seconds: its last new best by then (None: no plan yet)."""
    last = None
    for t, r in profile:
        if t > at_s:
            break
        last = int(r)
    return last


def _median(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return statistics.median(known) if known else None


def summarize(task: str, records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One task's row: the exact run's proof and the anytime runs at the checkpoints."""
    ok = [r for r in records if r.get("ok")]
    exact = next((r["result"] for r in ok if r["spec"]["planner"] == "exact"), None)
    runs = [r["result"] for r in ok if r["spec"]["planner"] == "anytime"]
    row: dict[str, Any] = {
        "task": task,
        "links": (exact or (runs[0] if runs else {})).get("links"),
        "errors": sorted({r["error"] for r in records if not r.get("ok")}),
        "anytime_runs": len(runs),
    }
    if exact is not None:
        row.update(
            minimum=exact["regrasps"] if exact["optimal"] else None,
            lower_bound=exact["lower_bound"],
            exact_best=exact["regrasps"],
            proof_s=exact["proof_s"],
            exact_elapsed_s=exact["elapsed_s"],
            iterations=exact["iterations"],
            cuts=exact["cuts"],
            exact_checks=exact.get("collision_checks"),
        )
    for at in CHECKPOINTS_S:
        values = [regrasps_at(r["profile"], at) for r in runs]
        row[f"anytime_at_{at:g}s"] = values
        row[f"anytime_at_{at:g}s_median"] = _median(values)
    ends = [r["regrasps"] for r in runs]
    row["anytime_end"] = ends
    row["anytime_end_median"] = _median(ends)
    row["anytime_end_s_median"] = _median([r["elapsed_s"] for r in runs])
    if row.get("minimum") is not None:
        row["anytime_optimal_runs"] = sum(e == row["minimum"] for e in ends)
    return row


def _cell(value: Any, digits: int = 1) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def format_table(
    rows: Sequence[Mapping[str, Any]], time_limit: float | None, torque_limit: float | None = None
) -> str:
    limit = "none" if time_limit is None else f"{time_limit:g} s"
    if torque_limit is not None:
        limit += f", stability relaxed: gripper torque limit {torque_limit:g} N m"
    header = (
        f"{'task':13} {'links':>5} {'minimum':>8} {'proof s':>8} {'anytime 15 s':>12} "
        f"{'60 s':>6} {'end':>6} {'end s':>6} {'at min':>7}"
    )
    lines = [
        f"Proven minimum regrasps (exact planner, limit {limit}) against Algorithm 1 "
        "(anytime, median over seeds)",
        header,
    ]
    for r in rows:
        if r.get("minimum") is not None:
            minimum = str(r["minimum"])
        elif r.get("lower_bound") is not None:
            minimum = f">={r['lower_bound']}"
        else:
            minimum = "-"
        at_min = (
            f"{r['anytime_optimal_runs']}/{r['anytime_runs']}"
            if "anytime_optimal_runs" in r
            else "-"
        )
        lines.append(
            f"{r['task']:13} {_cell(r['links']):>5} {minimum:>8} {_cell(r.get('proof_s'), 2):>8} "
            f"{_cell(r['anytime_at_15s_median']):>12} {_cell(r['anytime_at_60s_median']):>6} "
            f"{_cell(r['anytime_end_median']):>6} {_cell(r['anytime_end_s_median']):>6} "
            f"{at_min:>7}"
        )
        for e in r["errors"]:
            lines.append(f"  error: {e}")
    lines.append(
        "minimum: proven fewest regrasps ('>=b': the bound reached in the limit); anytime: "
        "regrasps at 15 s / 60 s of search and at its end ('-': no plan yet); at min: anytime "
        "runs ending at the minimum"
    )
    return "\n".join(lines) + "\n"


def optimality(
    tasks: Sequence[str],
    *,
    runs: int = 10,
    time_limit: float | None = 600.0,
    patience: float | None = 15.0,
    jobs: int | None = None,
    dask: str | None = None,
    out_dir: str | Path = "bench",
    progress: bool = True,
    torque_limit: float | None = None,
    run_one: RunFn | None = None,
) -> tuple[str, list[dict[str, Any]], dict[str, Path]]:
    """Run (or resume) the sweep (`run_one`, default `grasp_run`); (table text, rows, files
    written)."""
    specs = optimality_specs(tasks, runs, time_limit, patience, torque_limit)

    def render(records: Mapping[str, Mapping[str, Any]]) -> Report:
        results = list(records.values())
        rows = [summarize(t, [r for r in results if r["spec"]["task"] == t]) for t in tasks]
        text = format_table(rows, time_limit, torque_limit)
        payload = {
            "time_limit_s": time_limit,
            "patience_s": patience,
            "torque_limit_n_m": torque_limit,
            "runs": runs,
            "rows": rows,
        }
        return Report(text, {"rows": rows}, {"txt": text, "json": payload})

    out = sweep_and_write(
        experiment_stem("optimality", torque_limit),
        specs,
        render,
        run_one=run_one or grasp_run,
        out_dir=out_dir,
        jobs=jobs,
        dask=dask,
        progress=_printer() if progress else None,
    )
    files = {"table" if kind == "txt" else kind: path for kind, path in out.files.items()}
    return out.text, out.summary["rows"], files


def _printer():
    return progress_printer(
        "optimality", lambda res: f"{res.get('regrasps')} regrasps ({res.get('stop')})"
    )
