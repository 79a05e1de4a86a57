"""Exact counts of an operation's collision-free assignments by regrasp pattern (the chair)."""

import itertools

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.world import World
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scripts.operation_counts import (
    compatibility,
    count_operation,
    format_counts,
    kept_labels,
    main,
)


@pytest.fixture(scope="module")
def chair(domain_cache):
    task = builtin_task("chair")
    checker = CollisionChecker(World(task))
    return task, checker, domain_cache.domains(task, checker)


def index(task, name: str) -> int:
    return next(k for k, op in enumerate(task.sequence) if op.name == name)


def test_add_seat_counts_agree_with_brute_force(chair):
    """The recursive count equals the sum over every triple of the three pair matrices."""
    task, checker, domains = chair
    k = index(task, "add_seat")
    counts = count_operation(task, checker, domains, k)
    assert counts.sizes == (445, 8, 103) and counts.kept == (266, 8, 101)
    assert counts.pairs == 445 * 8 + 445 * 103 + 8 * 103
    doms = [domains[Variable(k, a)] for a in task.sequence[k].inputs]
    f = {
        (a, b): compatibility(checker, doms[a], doms[b])
        for a, b in itertools.combinations(range(3), 2)
    }
    free = f[0, 1][:, :, None] & f[0, 2][:, None, :] & f[1, 2][None, :, :]
    kept = [
        np.array([lab in kept_labels(task, domains, k, a) for lab in d.labels])
        for a, d in zip(task.sequence[k].inputs, doms, strict=True)
    ]
    brute = {}
    for flags in itertools.product((True, False), repeat=3):
        sel = free[np.ix_(*(m if f_ else ~m for m, f_ in zip(kept, flags, strict=True)))]
        if (n := int(sel.sum())) > 0:
            brute["".join("c" if f_ else "r" for f_ in flags)] = n
    assert brute == dict(counts.patterns) == {"ccc": 1788, "rcc": 19}


def test_add_left_has_one_regrasp_only_by_regrasping_the_frame(chair):
    """The chair's last operation: 887,640 of 4,249,800 collision-free assignments keep every
    input's grasp; the only ones that allow one regrasp but not none regrasp the frame."""
    task, checker, domains = chair
    counts = count_operation(task, checker, domains, index(task, "add_left"))
    assert counts.inputs == ("seat_frame", "left_side", "fastener3", "fastener4")
    assert dict(counts.patterns) == {
        "cccc": 887_640,
        "rccc": 136_560,
        "ccrr": 2_708_316,
        "rcrr": 501_804,
        "rrrr": 15_480,
    }
    assert counts.collision_free == 4_249_800
    text = format_counts(counts)
    assert "cccc: 887,640 (20.887%, 0 regrasp(s))" in text and "robot pairs 257,361" in text


@pytest.mark.parametrize(
    "argv, needle", [(["chair", "--op", "nope"], "no assembly operation"), (["sofa"], "sofa")]
)
def test_bad_input_exits_2_with_one_message(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
