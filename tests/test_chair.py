"""The chairs' last operation: why a plan without regrasps exists in simple-chair and (rarely) in
chair but not in chair-regrasp, from the geometry and from a complete search of add_left."""

import itertools
import math

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.world import World, joined_pairs
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.scenarios import chair
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.geometry import part_lowest_z


@pytest.fixture(scope="module")
def tasks():
    return {name: builtin_task(name) for name in ("chair", "chair-regrasp", "simple-chair")}


@pytest.fixture(scope="module")
def built(tasks, domain_cache):
    """(task, checker, domains) per chair task, domains built once into the run's cache at the
    real arm's strength (the foam chairs fit within 95% of its joints' efforts)."""
    out = {}
    for name, task in tasks.items():
        checker = CollisionChecker(World(task))
        out[name] = (task, checker, domain_cache.domains(task, checker))
    return out


def test_last_operation_tips_the_frame_onto_its_right_side(tasks):
    for task in tasks.values():
        last = task.operations[-1]
        rot = last.world_T_goal.rotation
        assert rot[:, 0] == pytest.approx([1.0, 0.0, 0.0])
        assert rot[:, 1] == pytest.approx([0.0, math.cos(math.pi / 6), 0.5])
        lowest = min(part_lowest_z(p, task.world_T_part(last, p.name)) for p in task.parts)
        assert lowest == pytest.approx(chair.LAST_CLEARANCE)
        assert [op.world_T_goal.quat.tolist() for op in task.operations[:2]] == [[1, 0, 0, 0]] * 2


def touching(task) -> dict[str, set[str]]:
    pairs = {frozenset(p) for p in joined_pairs(task.parts, task.goal)}
    return {
        name: {next(iter(p - {name})) for p in pairs if name in p}
        for name in ("fastener1", "fastener2", "fastener3", "fastener4")
    }


def test_fasteners_touch_the_panels_they_join(tasks):
    inner = {"fastener1": {"right_side", "back"}, "fastener2": {"right_side", "back"}}
    assert touching(tasks["chair-regrasp"]) == {
        **inner,
        "fastener3": {"back"},
        "fastener4": {"seat", "left_side"},
    }
    assert touching(tasks["chair"]) == {
        **inner,
        "fastener3": {"back", "left_side"},
        "fastener4": {"seat", "right_side"},
    }
    regrasp, chair_ = tasks["chair-regrasp"], tasks["chair"]
    assert [p.name for p in regrasp.parts] == [p.name for p in chair_.parts]
    moved = {n for n in regrasp.goal if regrasp.goal[n].pos.tolist() != chair_.goal[n].pos.tolist()}
    assert moved == {"fastener3", "fastener4"}


def carried(task, domains, k, assembly) -> set:
    """The grasps (labels) a robot can hold `assembly` with at operation k of the sequence when
    no link before it is regrasped: collisions ignored, so a superset of those of a plan."""
    labels = set(domains[Variable(k, assembly)].labels)
    if task.sequence[k].initial:
        return labels
    j = max(i for i in range(k) if task.sequence[i].output == assembly)
    return labels & set().union(*(carried(task, domains, j, b) for b in task.sequence[j].inputs))


def test_grasps_carried_from_add_seat_fail_at_add_left(built):
    """Of the grasps the seat frame can arrive with, the right side's peg (pointing 30 degrees
    below horizontal, low: out of reach) and the inner brackets' pegs (boxed in by the left
    side) are unusable at add_left though each part kept it into its first operation; the
    back's and the seat's pegs remain (fastener3's and fastener4's robots crowd them out)."""
    task, _, domains = built["chair-regrasp"]
    index = {op.name: k for k, op in enumerate(task.sequence)}
    for part, op in (("right_side", "side_back"), ("fastener1", "side_back"), ("seat", "add_seat")):
        assert carried(task, domains, index[op], part), part
    assert carried(task, domains, index["add_seat"], "fastener2")
    arriving = carried(task, domains, index["add_left"], "seat_frame")
    assert {lab.part for lab in arriving} == {"back", "seat"}


def zero_regrasp_assignment(task, checker, domains):
    """A collision-free assignment of add_left in which no input was regrasped on its way (by
    `carried`), or None: complete search, forward checking, fewest candidates first."""
    k = len(task.sequence) - 1
    candidates = {}
    for a in task.sequence[k].inputs:
        keep = carried(task, domains, k, a)
        labels = domains[Variable(k, a)].labels
        candidates[Variable(k, a)] = [i for i, lab in enumerate(labels) if lab in keep]
    assert all(candidates.values())
    memo = {}

    def free(va, i, vb, j) -> bool:
        key = (va, i, vb, j)
        if key not in memo:
            memo[key] = not checker.robots_collide(domains[va].configs[i], domains[vb].configs[j])
        return memo[key]

    def search(chosen, left):
        if not left:
            return chosen
        v = min(left, key=lambda u: len(left[u]))
        for i in left[v]:
            rest = {u: [j for j in c if free(v, i, u, j)] for u, c in left.items() if u != v}
            if all(rest.values()) and (found := search({**chosen, v: i}, rest)) is not None:
                return found
        return None

    return search({}, candidates)


def test_no_plan_without_regrasps_in_chair_regrasp(built):
    task, checker, domains = built["chair-regrasp"]
    assert zero_regrasp_assignment(task, checker, domains) is None
    three, checker3, domains3 = built["simple-chair"]
    found = zero_regrasp_assignment(three, checker3, domains3)
    assert found is not None and {v.assembly for v in found} == set(three.operations[-1].inputs)


def test_chair_keeps_the_wide_fastener3s_floor_grasps(built):
    """fastener3 (the wide bracket) reaches add_left horizontally from the front; with its pegs
    87 mm from the left side 7 of its floor-pick grasps (peg end-on, 77 configurations) are
    usable there, beside 6 configurations of grasps it cannot be picked from the floor with."""
    task, checker, domains = built["chair"]
    k = len(task.sequence) - 1
    assert task.part("fastener3").geoms[2].part_T_geom.pos.tolist() == [0.045, -0.057, 0.031]
    at_add_left = domains[Variable(k, "fastener3")]
    kept = carried(task, domains, k, "fastener3")
    assert len(at_add_left) == 83
    assert sorted({lab.grasp for lab in kept}) == [41, 43, 44, 45, 46, 47, 48]
    assert sum(lab in kept for lab in at_add_left.labels) == 77
    found = zero_regrasp_assignment(task, checker, domains)
    assert found is not None and {v.assembly for v in found} == set(task.operations[-1].inputs)
    frame = next(v for v in found if v.assembly == "seat_frame")
    assert domains[frame].labels[found[frame]].part == "back"


def zero_regrasp_counts(task, checker, domains) -> tuple[int, int, int, dict[str, int]]:
    """(collision-free zero-regrasp assignments of add_left, assignments of carried values,
    assignments of all values, free ones per part holding the seat frame): exact counts."""
    k = len(task.sequence) - 1
    inputs = task.sequence[k].inputs
    values = {}
    for a in inputs:
        keep = carried(task, domains, k, a)
        values[a] = [i for i, lab in enumerate(domains[Variable(k, a)].labels) if lab in keep]
    free = {}
    for a, b in itertools.combinations(inputs, 2):
        da, db = domains[Variable(k, a)], domains[Variable(k, b)]
        free[a, b] = np.array(
            [
                [not checker.robots_collide(da.configs[i], db.configs[j]) for j in values[b]]
                for i in values[a]
            ],
            dtype=bool,
        ).reshape(len(values[a]), len(values[b]))
    a0, a1, a2, a3 = inputs
    by_part: dict[str, int] = {}
    labels = domains[Variable(k, a0)].labels
    for ii, i in enumerate(values[a0]):
        n = 0
        for jj in np.nonzero(free[a0, a1][ii])[0]:
            for kk in np.nonzero(free[a0, a2][ii] & free[a1, a2][jj])[0]:
                n += int((free[a0, a3][ii] & free[a1, a3][jj] & free[a2, a3][kk]).sum())
        by_part[labels[i].part] = by_part.get(labels[i].part, 0) + n
    carried_total = math.prod(len(v) for v in values.values())
    everything = math.prod(len(domains[Variable(k, a)]) for a in inputs)
    return sum(by_part.values()), carried_total, everything, by_part


def test_zero_regrasp_assignments_of_the_last_operation_counted(built):
    """How rare plans without regrasps are at add_left: of the 417 x 275 x 83 x 110 assignments
    (the four domains' sizes) 100 x 122 x 77 x 58 keep every input's floor-pick grasp (the
    carried values) and 887,640 of those are collision-free (1.6% of them, 0.085% of all), every
    one holding the frame by the back's peg: fastener3's and fastener4's robots, both in
    front of the frame, collide in all but 100 of their 77 x 58 carried pairs, all of which hold
    fastener4 by its grasp 11 (6 configurations) and fastener3 by grasp 41 (8 of its 9
    configurations x 6) or 45 (9 of 10 x 6); fastener4's robot excludes every seat-held frame."""
    task, checker, domains = built["chair"]
    inputs = task.sequence[-1].inputs
    assert inputs == ("seat_frame", "left_side", "fastener3", "fastener4")
    k = len(task.sequence) - 1
    assert [len(domains[Variable(k, a)]) for a in inputs] == [417, 275, 83, 110]
    found, carried_total, everything, by_part = zero_regrasp_counts(task, checker, domains)
    assert carried_total == 100 * 122 * 77 * 58
    assert everything == 417 * 275 * 83 * 110
    assert found == 887_640 and by_part == {"back": 887_640, "seat": 0}
    d3, d4 = domains[Variable(k, "fastener3")], domains[Variable(k, "fastener4")]
    keep3, keep4 = carried(task, domains, k, "fastener3"), carried(task, domains, k, "fastener4")
    pairs: dict[tuple[int, int], int] = {}
    for i, j in itertools.product(range(len(d3)), range(len(d4))):
        both_kept = d3.labels[i] in keep3 and d4.labels[j] in keep4
        if both_kept and not checker.robots_collide(d3.configs[i], d4.configs[j]):
            key = (d3.labels[i].grasp, d4.labels[j].grasp)
            pairs[key] = pairs.get(key, 0) + 1
    assert pairs == {(41, 11): 47, (45, 11): 53}
    assert sum(lab.grasp == 11 for lab in d4.labels) == 6


def test_fastener3_and_fastener4_regrasp_together_or_not_at_all(built):
    """Why no assignment of add_left needs a regrasp of one bracket alone: fastener3's and
    fastener4's robots are compatible in 100 of the 77 x 58 pairs where both hold a grasp they
    can keep from the floor (the zero-regrasp pairs), in all 6 x 52 pairs where both hold one
    they cannot, and in none of the mixed pairs (a kept and a regrasped grasp's robots stand in
    the same place, in front of the frame or at its low right side)."""
    task, checker, domains = built["chair"]
    k = len(task.sequence) - 1
    d3, d4 = domains[Variable(k, "fastener3")], domains[Variable(k, "fastener4")]
    keep3, keep4 = carried(task, domains, k, "fastener3"), carried(task, domains, k, "fastener4")
    blocks: dict[tuple[bool, bool], list[int]] = {}
    for i, j in itertools.product(range(len(d3)), range(len(d4))):
        key = (d3.labels[i] in keep3, d4.labels[j] in keep4)
        free = not checker.robots_collide(d3.configs[i], d4.configs[j])
        counts = blocks.setdefault(key, [0, 0])
        counts[0] += free
        counts[1] += 1
    assert blocks == {
        (True, True): [100, 77 * 58],
        (True, False): [0, 77 * 52],
        (False, True): [0, 6 * 58],
        (False, False): [6 * 52, 6 * 52],
    }
