"""Option groups shared by several subcommands: planning, execution, the torque limit."""

from __future__ import annotations

import argparse

from assembly_cell.scripts.cli_types import (
    nonnegative_float,
    positive_float,
    positive_int,
    seed,
    video_size,
)
from assembly_cell.scripts.noise_options import add_noise_options


def add_planning_options(p: argparse.ArgumentParser) -> None:
    from assembly_cell.planners.grasp.anytime import LOCAL_SEARCHES
    from assembly_cell.planners.grasp.config import DEFAULT_PLANNING, PLANNERS
    from assembly_cell.planners.grasp.domains import DEFAULT_PARAMS

    p.add_argument(
        "task", help="simple-chair, chair, chair-regrasp, stairs-N, grid-NxN or a task file"
    )
    p.add_argument("--planner", choices=PLANNERS, default=DEFAULT_PLANNING.planner)
    p.add_argument(
        "--seed",
        type=seed,
        default=DEFAULT_PLANNING.seed,
        help=f"shuffles the domains (default {DEFAULT_PLANNING.seed})",
    )
    p.add_argument(
        "--time-limit", type=nonnegative_float, default=DEFAULT_PLANNING.time_limit_s, metavar="S"
    )
    p.add_argument(
        "--patience",
        type=nonnegative_float,
        default=DEFAULT_PLANNING.patience_s,
        metavar="S",
        help="anytime: stop after S seconds without improvement "
        f"(default {DEFAULT_PLANNING.patience_s:g}, as the paper)",
    )
    p.add_argument("--robots", type=positive_int, default=None, metavar="K", help="team size")
    p.add_argument(
        "--base-samples",
        type=positive_int,
        default=DEFAULT_PARAMS.base_samples,
        metavar="N",
        help="base placements sampled per grasp when building domains "
        f"(default {DEFAULT_PARAMS.base_samples})",
    )
    add_torque_limit(p)
    add_effort_fraction(p)
    p.add_argument(
        "--local-search",
        choices=LOCAL_SEARCHES,
        default=DEFAULT_PLANNING.local_search,
        help="anytime's LOCALSEARCH: the paper's min-conflicts, or complete backtracking "
        "(Proposition 2: fewest regrasps, slower)",
    )
    p.add_argument("--cache-dir", default=None, help="domain cache folder")
    p.add_argument("--report", default=None, metavar="R.json")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def add_effort_fraction(p: argparse.ArgumentParser) -> None:
    from assembly_cell.planners.grasp.domains import DEFAULT_PARAMS

    p.add_argument(
        "--effort-fraction",
        type=positive_float,
        default=None,
        metavar="F",
        help="largest static torque of any arm joint, as a fraction of its effort, that a "
        f"holding configuration may use (default {DEFAULT_PARAMS.effort_fraction:g}); larger "
        "values relax the arm-strength check (heavy one-holder structures need it), and "
        "reports say so",
    )


def add_torque_limit(p: argparse.ArgumentParser) -> None:
    from assembly_cell.planners.grasp.domains import DEFAULT_PARAMS

    p.add_argument(
        "--torque-limit",
        type=positive_float,
        default=None,
        metavar="N_M",
        help="gripper torque limit (N m) of the grasp stability check (default "
        f"{DEFAULT_PARAMS.torque_limit}, the YouBot wrist's effort limit); larger values relax "
        "the check, and reports say so",
    )


def add_execution_options(p: argparse.ArgumentParser) -> None:
    from assembly_cell.cell.video import NO_VIEW

    p.add_argument("--video", default=None, metavar="FILE.mp4|.gif", help="record headless")
    p.add_argument(
        "--max-video-s",
        type=positive_float,
        default=NO_VIEW.max_video_s,
        metavar="S",
        help=f"longest video: frames are thinned to fit (default {NO_VIEW.max_video_s:g} s)",
    )
    p.add_argument(
        "--speedup",
        type=positive_float,
        default=NO_VIEW.speedup,
        help="video/viewer time x real time",
    )
    p.add_argument("--viewer", action="store_true", help="MuJoCo's viewer (needs a display)")
    add_noise_options(p)
    p.add_argument(
        "--video-size",
        type=video_size,
        default=NO_VIEW.size,
        metavar="WxH",
        help="video frame size in pixels (default {}x{}; e.g. 1280x720)".format(*NO_VIEW.size),
    )
