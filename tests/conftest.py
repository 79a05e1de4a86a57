"""Shared fixtures: small composed worlds, a collision checker and a stairs-2 schedule, built once
per session, and one domain cache for the whole run.

The suite runs in parallel (pytest-xdist, docs/development.md): every worker is its own session,
so session fixtures are built once per worker; their expensive part, the domains, goes to one
cache directory shared by every worker of the run (entries are written atomically, keyed by
content, so a worker reads another's entry or builds the same one itself).
"""

import os
from pathlib import Path

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.steps import Parallel
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.domains import DomainCache
from assembly_cell.planners.grasp.planning import plan_task
from assembly_cell.planners.pipeline import CellSession
from assembly_cell.planners.scheduling.allocation import allocate
from assembly_cell.planners.scheduling.scheduler import build_schedule
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Geom, Part

# The arm straight up ("candle", docs/models.md), base at the origin.
CANDLE = np.array([0.0, 0.0, 0.0, 2.9496, 1.1345, -2.5482, 1.7890, 2.9234])


def plate_part(name: str = "plate", pos=(1.0, 0.0, 0.05)) -> Part:
    """A 10 x 1 x 10 cm plate standing on its edge (thin along y), 0.2 kg."""
    return Part(name, 0.2, (Geom("box", [0.05, 0.005, 0.05]),), Pose(pos), color=(0.2, 0.6, 0.9, 1))


def block_part(name: str = "block", pos=(1.5, 0.0, 0.02)) -> Part:
    """A 4 x 1.6 x 4 cm block, small enough to sit between open fingers, 0.05 kg."""
    return Part(name, 0.05, (Geom("box", [0.02, 0.008, 0.02]),), Pose(pos))


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """By default the suite runs in parallel, one worker per core, each taking whole modules
    (`-n auto --dist loadfile`); `-n N` chooses, `-n 0` or `-p no:xdist` runs in one process."""
    xdist = config.pluginmanager.has_plugin("xdist")
    if xdist and config.option.numprocesses is None and "PYTEST_XDIST_WORKER" not in os.environ:
        config.option.numprocesses = "auto"
        if config.option.dist == "no":
            config.option.dist = "loadfile"


def run_directory(tmp_path_factory) -> Path:
    """A temporary directory shared by every worker of this run (each pytest-xdist worker has its
    own base directory, popen-gwN, inside the run's)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def domain_directory(tmp_path_factory) -> Path:
    """The run's domain cache directory: domains built by one test, module or worker are read
    by the others instead of being built again (the user's own cache is never used)."""
    directory = run_directory(tmp_path_factory) / "domains"
    directory.mkdir(exist_ok=True)
    return directory


@pytest.fixture(scope="session", autouse=True)
def run_domain_cache(domain_directory):
    """Every DomainCache() and every command the tests start use the run's domain directory
    (a test may still point ASSEMBLY_CELL_CACHE elsewhere with monkeypatch)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ASSEMBLY_CELL_CACHE", str(domain_directory))
        yield domain_directory


@pytest.fixture(scope="session")
def domain_cache(domain_directory) -> DomainCache:
    """A DomainCache over the run's domain directory."""
    return DomainCache(domain_directory)


@pytest.fixture(scope="session")
def parts() -> tuple[Part, ...]:
    return (plate_part(), block_part())


@pytest.fixture(scope="session")
def world1(parts) -> World:
    """One robot and two parts (tests that move things set what they need first)."""
    return World(parts, robots=1)


@pytest.fixture(scope="session")
def checker(world1) -> CollisionChecker:
    return CollisionChecker(world1)


@pytest.fixture
def candle() -> np.ndarray:
    return CANDLE.copy()


@pytest.fixture(scope="session")
def planned(domain_cache):
    """A stairs-2 plan and its schedule (no physics); domains shared with the regressions."""
    task = builtin_task("stairs-2")
    session = CellSession(task)
    result = plan_task(
        task,
        session.checker,
        PlanningConfig(seed=0, patience_s=1.0, time_limit_s=30.0),
        cache=domain_cache,
    )
    plan = result.plan
    allocation = allocate(task, plan)
    sched = build_schedule(task, allocation, session.checker, seed=0)
    return task, session, plan, allocation, sched


def flat(steps):
    """The steps with every Parallel replaced by its moves (in order)."""
    out = []
    for s in steps:
        out.extend(s.moves if isinstance(s, Parallel) else (s,))
    return out


SLOW_MODULES_FIRST = (
    "test_execution_regression.py",
    "test_cli.py",
    "test_grasp_planning.py",
    "test_domains.py",
    "test_cli_process.py",
    "test_notebooks.py",
    "test_ompl_tooling.py",
    "test_chair.py",
)
"""The modules that take longest (tens of seconds each, measured), run first: in a parallel run,
where each worker takes a whole module at a time (--dist loadfile), the longest first keep the
workers busy to the end instead of one finishing a long module alone."""


def pytest_collection_modifyitems(items):
    """The slow modules first, in SLOW_MODULES_FIRST's order; every module's own order kept."""
    rank = {name: k for k, name in enumerate(SLOW_MODULES_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
