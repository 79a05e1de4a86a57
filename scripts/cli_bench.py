"""`assembly-cell bench`: its options and the dispatch to each experiment's driver."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scripts.cli_commands import EXIT_FAILED, EXIT_OK, resolve_task
from assembly_cell.scripts.cli_motion import add_bench_motion_options, cmd_bench_motion
from assembly_cell.scripts.cli_options import add_torque_limit
from assembly_cell.scripts.cli_types import (
    float_list,
    int_list,
    nonnegative_float,
    positive_int,
    seed,
)
from assembly_cell.scripts.noise_options import add_noise_options


def _limit(value: float | None) -> float | None:
    """0 means no limit on the command line of the sweeps."""
    return None if value is not None and value == 0 else value


def _given(**options) -> dict:
    """The options given on the command line (not None): the rest keep the bench's defaults."""
    return {k: v for k, v in options.items() if v is not None}


def cmd_bench(args: argparse.Namespace) -> int:
    which = args.experiment
    if args.out_dir and Path(args.out_dir).exists() and not Path(args.out_dir).is_dir():
        raise InputError(f"--out-dir {args.out_dir}: exists and is not a folder")
    if args.torque_limit is not None and which not in (
        *("table1", "table2", "profile", "optimality", "motion"),
    ):
        raise InputError(
            "--torque-limit applies to bench table1, table2 and profile, optimality and motion"
        )
    if which == "noise":
        from assembly_cell.scripts.bench_noise import BENCH_TASKS, bench_noise

        out = bench_noise(
            args.tasks or BENCH_TASKS,
            levels=args.noise,
            **_given(runs=args.runs, jobs=args.jobs),
            out_dir=args.out_dir,
            dask=args.dask,
            progress=not args.quiet,
        )
        print(out.text, end="")
        for kind, path in out.files.items():
            print(f"{kind}: {path}")
        return EXIT_OK
    if which == "collisions":
        from assembly_cell.scripts.bench_collisions import bench_collisions

        result = bench_collisions(**_given(robots=args.robots, n=args.n, seed=args.seed))
        print(json.dumps(result, indent=2))
        print(
            f"robot-robot checks: ours {result['ours_checks_per_s']:.0f}/s, raw mj_collision "
            f"{result['raw_checks_per_s']:.0f}/s, ratio {result['ratio']:.2f} (goal >= 0.5)"
        )
        return EXIT_OK
    if which == "planners":
        from assembly_cell.scripts.bench_planners import bench_planners, format_planners

        result = bench_planners(
            args.task,
            **_given(runs=args.runs, naive_limit=args.time_limit or None),
            patience=args.patience,
        )
        print(format_planners(result), end="")
        if args.out_dir:
            from assembly_cell.scripts.bench_sweep import write_files

            write_files(args.out_dir, f"planners-{args.task}", {"json": result})
        return EXIT_OK
    if which == "execution":
        from assembly_cell.scripts.bench_execution import bench_execution

        result = bench_execution(
            resolve_task(args.task), **_given(seed=args.seed), patience=args.patience
        )
        print(json.dumps(result, indent=2))
        return EXIT_OK if result["success"] else EXIT_FAILED
    if which == "optimality":
        from assembly_cell.scripts.bench_optimality import optimality, optimality_tasks

        limits = {} if args.time_limit is None else {"time_limit": _limit(args.time_limit)}
        text, _, files = optimality(
            optimality_tasks(args.stairs, args.grids),
            **_given(runs=args.runs),
            **limits,
            patience=args.patience,
            jobs=args.jobs,
            dask=args.dask,
            out_dir=args.out_dir,
            progress=not args.quiet,
            torque_limit=args.torque_limit,
        )
        print(text, end="")
        for kind, path in files.items():
            print(f"{kind}: {path}")
        return EXIT_OK
    if which == "motion":
        return cmd_bench_motion(args, _given)

    from assembly_cell.scripts.bench_profile import profile
    from assembly_cell.scripts.bench_table1 import table1
    from assembly_cell.scripts.bench_table2 import table2

    common = dict(
        jobs=args.jobs,
        out_dir=args.out_dir,
        dask=args.dask,
        progress=not args.quiet,
        torque_limit=args.torque_limit,
        **_given(runs=args.runs),
    )
    if args.time_limit is not None:
        common["time_limit"] = _limit(args.time_limit)
    if which == "table1":
        out = table1(
            patience=args.patience, **common, **({"tasks": args.tasks} if args.tasks else {})
        )
    elif which == "table2":
        out = table2(
            **_given(stairs=args.stairs, grids=args.grids, checkpoints=args.checkpoints),
            **common,
        )
    else:
        out = profile(
            task=args.task,
            patience=args.patience,
            final_regrasps=args.final_regrasps,
            **common,
        )
    print(out.text, end="")
    for kind, path in out.files.items():
        print(f"{kind}: {path}")
    return EXIT_OK


def add_bench_parser(sub) -> None:
    from assembly_cell.planners.grasp.config import DEFAULT_PLANNING

    p = sub.add_parser("bench", help="benchmarks and the paper's experiments")
    experiments = (
        *("table1", "table2", "profile", "optimality"),
        *("planners", "execution", "collisions", "motion", "noise"),
    )
    p.add_argument("experiment", choices=experiments)
    p.add_argument("--runs", type=positive_int, default=None, help="runs per row")
    p.add_argument(
        "--time-limit",
        type=nonnegative_float,
        default=None,
        metavar="S",
        help="per run (table1/profile 1800, table2 3600, optimality 600; 0 = none)",
    )
    p.add_argument(
        "--patience", type=nonnegative_float, default=DEFAULT_PLANNING.patience_s, metavar="S"
    )
    p.add_argument("--jobs", type=positive_int, default=None, help="worker processes")
    p.add_argument("--out-dir", default="bench", help="results folder (resumable)")
    p.add_argument("--dask", default=None, metavar="ADDRESS", help="Dask scheduler address")
    p.add_argument("--stairs", type=int_list, default=None, help="table2: e.g. 9,16,25")
    p.add_argument("--grids", type=int_list, default=None, help="table2: e.g. 2,3,4")
    p.add_argument("--checkpoints", type=float_list, default=None, help="table2: seconds")
    p.add_argument("--task", default="chair", help="profile/planners/execution: the task")
    p.add_argument("--final-regrasps", type=int, default=None, help="profile: runs to average")
    p.add_argument("--robots", type=positive_int, default=None, help="collisions: robots")
    p.add_argument(
        "--n",
        type=positive_int,
        default=None,
        help="collisions: sampled pairs (default 20000); motion: the first N searched moves "
        "(all by default; --toy: moves, default 20)",
    )
    p.add_argument("--seed", type=seed, default=None)
    add_torque_limit(p)
    add_bench_motion_options(p)
    p.add_argument(
        "--tasks",
        type=lambda text: [t for t in text.split(",") if t],
        default=None,
        help="table1: built-in tasks (default simple-chair,chair; e.g. chair-regrasp); "
        "noise: built-in tasks (default simple-chair,chair,stairs-3)",
    )
    add_noise_options(p, seed=False)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_bench)
