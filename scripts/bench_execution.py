"""Where the time of a full run goes: planning, motion planning per move, physics.

`bench_execution(task, seed)` runs plan -> schedule -> physics once and returns the cost
breakdown; `python -m scripts.bench_execution chair --seed 0` prints it as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from cell.execute import execute_schedule
from planners.execution import CellSession, judge_record, prepare
from planners.grasp_planning import plan_task
from scenarios.builtin import builtin_task
from scenarios.task import Task


def bench_execution(task: Task, seed: int = 0, patience: float = 2.0, time_limit=30.0) -> dict:
    """One run's cost: setup, grasp planning, motion (per-move statistics), physics."""
    clock = time.perf_counter()
    session = CellSession(task)
    setup_s = time.perf_counter() - clock
    t0 = time.perf_counter()
    planning = plan_task(task, session.checker, seed=seed, patience=patience, time_limit=time_limit)
    planning_s = time.perf_counter() - t0
    allocation, sched = prepare(task, planning.plan, session, seed=seed)
    record = execute_schedule(session.world, sched.schedule)
    result = judge_record(task, record, sched, allocation)
    planned = [m for m in sched.moves if m.method != "scripted"]
    per_method: dict[str, dict] = {}
    for m in planned:
        entry = per_method.setdefault(m.method, {"moves": 0, "s": 0.0, "checks": 0})
        entry["moves"] += 1
        entry["s"] += m.planning_s
        entry["checks"] += m.checks
    times_ms = np.array([m.planning_s * 1000 for m in planned]) if planned else np.zeros(1)
    return {
        "task": task.name,
        "seed": seed,
        "success": result.success,
        "execution": result.report(),
        "setup_s": round(setup_s, 3),
        "planning_s": round(planning_s, 3),
        "domains_s": round(planning.domains_s, 3),
        "motion_s": round(sched.motion_s, 3),
        "moves": len(sched.moves),
        "move_ms_median": round(float(np.median(times_ms)), 2),
        "move_ms_p90": round(float(np.percentile(times_ms, 90)), 2),
        "move_ms_max": round(float(times_ms.max()), 2),
        "moves_by_method": {
            k: {"moves": v["moves"], "s": round(v["s"], 3), "checks": v["checks"]}
            for k, v in sorted(per_method.items())
        },
        "sim_s": round(record.sim_s, 2),
        "physics_steps": record.physics_steps,
        "execution_s": round(record.wall_s, 3),
        "realtime_factor": round(record.realtime_factor, 2),
        "us_per_physics_step": round(1e6 * record.wall_s / max(record.physics_steps, 1), 1),
        "total_s": round(time.perf_counter() - clock, 3),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", nargs="?", default="chair")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--patience", type=float, default=2.0)
    args = parser.parse_args(argv)
    out = bench_execution(builtin_task(args.task), args.seed, args.patience)
    json.dump(out, sys.stdout, indent=1)
    print()
    return 0 if out["success"] else 1


if __name__ == "__main__":
    sys.exit(main())
