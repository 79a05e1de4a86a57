"""What run_task adds to planning: hand-off values off the floor's parts, and hand-off givers and
takers that keep a gap between them."""

import numpy as np
import pytest

from cell.kinematics import HOME
from planners.csp import Label
from planners.domains import Domain
from planners.execution import (
    HANDOFF_GAP_M,
    CellSession,
    ExcludingDomainCache,
    HandoffGapChecker,
    _gap,
)
from scenarios.builtin import builtin_task


@pytest.fixture(scope="module")
def session():
    return CellSession(builtin_task("stairs-2"))


def at(x, y, yaw=0.0):
    return np.r_[x, y, yaw, HOME]


def test_hand_off_values_standing_on_a_lying_part_are_dropped(session, tmp_path):
    task = session.task
    tread = task.part("tread1").world_T_initial.pos
    riser = task.part("riser1").world_T_initial.pos
    configs = [at(*tread[:2]), at(3.5, 3.5), at(*riser[:2])]
    labels = [Label("riser1", 0), Label("riser1", 1), Label("riser1", 2)]
    domain = Domain(np.array(configs), labels)
    cache = ExcludingDomainCache(directory=tmp_path)
    keep = cache._clear_of_floor_parts(task, "riser1", domain, session.checker)
    # on tread1 (lying): dropped; in the open: kept; on riser1, the assembly handed off: kept
    assert keep.tolist() == [False, True, True]
    kept = cache._filter(domain, [configs[2]], keep)
    assert kept.labels == (labels[1],)
    assert cache._clear_of_floor_parts(task, "riser1", domain, session.checker) is keep


def test_hand_off_values_must_keep_a_gap_other_pairs_only_not_touch(session):
    giver, close, apart = at(0.0, 0.0), at(0.0, 0.39), at(0.0, 0.8)
    assert not session.checker.robots_collide(giver, close)  # 4 mm apart: not touching
    assert _gap(session.open_fingers, close, giver) < HANDOFF_GAP_M
    registry = {q.tobytes() for q in (giver, close, apart)}
    checker = HandoffGapChecker(session.checker, session.open_fingers, registry)
    assert checker.robots_collide(giver, close) and checker.robots_collide(close, giver)
    assert not checker.robots_collide(giver, apart)
    other = at(0.0, 0.39 + 1e-9)  # not a hand-off value: only contact counts
    assert not checker.robots_collide(giver, other)
    assert checker.robots_collide(giver, at(0.0, 0.2))  # overlapping: collides either way
    assert checker.counts is session.checker.counts  # everything else is the checker's
