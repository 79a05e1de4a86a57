"""Naive against anytime on the same domains: how much sooner Algorithm 1 reaches its best plan.

For each seed both planners get the same shuffled domains and fresh collision memos; the figure
of merit (issue 4) is naive's time to its plan over anytime's time to its best plan, median over
the seeds. A naive run that hits the time limit counts at the limit, so its ratio is a lower
bound (marked with '>').
"""

from __future__ import annotations

import statistics
import time

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.anytime import anytime
from assembly_cell.planners.grasp.domains import DomainCache, shuffled
from assembly_cell.planners.grasp.naive import naive
from assembly_cell.planners.grasp.task_problem import build_problem
from assembly_cell.scenarios.builtin import builtin_task


def bench_planners(
    task_name: str = "chair",
    runs: int = 10,
    naive_limit: float = 300.0,
    patience: float = 15.0,
    cache: DomainCache | None = None,
) -> dict:
    """Per seed: anytime's best-plan time and regrasps, naive's plan time and regrasps."""
    task = builtin_task(task_name)
    checker = CollisionChecker(World(task))
    t0 = time.perf_counter()
    domains = (cache or DomainCache()).domains(task, checker)
    domains_s = time.perf_counter() - t0
    rows = []
    for seed in range(runs):
        mine = shuffled(domains, seed)
        fast = anytime(build_problem(task, mine, checker), patience=patience, seed=seed)
        slow = naive(build_problem(task, mine, checker), time_limit=naive_limit)
        naive_s = slow.best_solution_s if slow.found else naive_limit
        rows.append(
            {
                "seed": seed,
                "anytime_best_s": fast.best_solution_s,
                "anytime_regrasps": fast.regrasps,
                "anytime_stop": fast.stop.value,
                "naive_s": naive_s,
                "naive_regrasps": slow.regrasps,
                "naive_timed_out": not slow.found,
                "ratio": naive_s / max(fast.best_solution_s, 1e-9),
                "lower_bound": not slow.found,
            }
        )
    return {
        "task": task_name,
        "runs": runs,
        "naive_limit_s": naive_limit,
        "patience_s": patience,
        "domains_s": domains_s,
        "median_anytime_best_s": statistics.median(r["anytime_best_s"] for r in rows),
        "median_naive_s": statistics.median(r["naive_s"] for r in rows),
        "median_ratio": statistics.median(r["ratio"] for r in rows),
        "ratio_is_lower_bound": any(r["lower_bound"] for r in rows),
        "rows": rows,
    }


def format_planners(result: dict) -> str:
    lines = [
        f"{result['task']}: naive vs anytime on the same domains, {result['runs']} seeds "
        f"(naive limit {result['naive_limit_s']:g} s, patience {result['patience_s']:g} s)",
        f"{'seed':>4} {'anytime best s':>15} {'regr':>4} {'naive s':>9} {'regr':>4} {'ratio':>9}",
    ]
    for r in result["rows"]:
        mark = ">" if r["lower_bound"] else " "
        lines.append(
            f"{r['seed']:4d} {r['anytime_best_s']:15.4f} {r['anytime_regrasps']!s:>4} "
            f"{mark}{r['naive_s']:8.2f} {r['naive_regrasps']!s:>4} {mark}{r['ratio']:8.1f}"
        )
    mark = ">" if result["ratio_is_lower_bound"] else ""
    lines.append(
        f"median: anytime best {result['median_anytime_best_s']:.4f} s, naive "
        f"{mark}{result['median_naive_s']:.2f} s, ratio {mark}{result['median_ratio']:.1f} "
        "(goal: >= 30 and anytime < 1 s)"
    )
    return "\n".join(lines) + "\n"
