"""The grasp CSP of a task with its MuJoCo collision constraints, as the planners search it.

One `GraspProblem` per task and set of domains: the CSP of the paper built from the task's
sequence, the robots' pairwise collisions answered by `CollisionChecker.robots_collide`, and,
for two holders of one input, their joint stability (docs/holders.md) folded into the same
predicate, with a shortcut by grasps that the exact planner's pair tables use.
"""

from __future__ import annotations

from collections.abc import Mapping

from assembly_cell.planners.grasp.csp import GraspCSP, GraspProblem, Label, Variable
from assembly_cell.planners.grasp.domains import DEFAULT_PARAMS, Domain
from assembly_cell.planners.grasp.holders import WristShares, arm_loads
from assembly_cell.planners.grasp.swaps import holder_numbers
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.task import Task


def build_problem(
    task: Task,
    domains: Mapping[Variable, Domain],
    checker,
    torque_limit: float = DEFAULT_PARAMS.torque_limit,
    effort_fraction: float = DEFAULT_PARAMS.effort_fraction,
) -> GraspProblem:
    """The CSP of the task sequence with MuJoCo collision constraints (memoised, counted).

    Two holders of one input (docs/holders.md) also conflict when their grasps are equal or
    cannot hold the input together (`holders_can_hold` at the operation pose, within
    `torque_limit` N m at the wrists and `effort_fraction` of every arm joint's effort under
    its share): with at most two holders the joint stability is this binary constraint,
    asked before the MuJoCo query."""
    for v, d in domains.items():
        if len(d) == 0:
            raise InfeasibleError(d.stats.explain(f"operation {task.sequence[v.op].name!r}, {v}"))
    csp = GraspCSP.from_sequence(
        [(op.inputs, op.output) for op in task.sequence],
        task.assembly_parts,
        {v: d.labels for v, d in domains.items()},
        holder_numbers(domains),
    )
    shares = WristShares(task, torque_limit)  # holders_can_hold's wrist half, memoised

    arms: dict[tuple, bool] = {}  # per (variable, value, the pair's grasps, side): fits

    def fits(v: Variable, i: int, labels: tuple[Label, Label], side: int, pair) -> bool:
        """Whether holder `side` of the pair, at value i of v, bears its own share within
        `effort_fraction`: an arm's load depends only on its configuration and its share, so
        it is computed once per value and pair of grasps, not once per pair of values."""
        key = (v, i, labels, side)
        if key not in arms:
            forces, moments, points = pair
            load = arm_loads(
                domains[v].configs[i][None],
                forces[side : side + 1],
                moments[side : side + 1],
                points[side : side + 1],
            )
            arms[key] = bool(load.max() <= effort_fraction)
        return arms[key]

    def collides(va: Variable, i: int, vb: Variable, j: int) -> bool:
        qa, qb = domains[va].configs[i], domains[vb].configs[j]
        if va.assembly == vb.assembly:
            labels = (domains[va].labels[i], domains[vb].labels[j])
            pair = shares(va.op, va.assembly, labels)
            if pair is None or not fits(va, i, labels, 0, pair) or not fits(vb, j, labels, 1, pair):
                return True
        return checker.robots_collide(qa, qb)

    def excludes(va: Variable, i: int, vb: Variable, lb: Label) -> bool:
        """Value i of va against every value of vb with grasp lb, as `collides` orders them
        (the lower variable index first): the pair's shares, or i's own share, rule it out."""
        if va.assembly != vb.assembly:
            return False
        first = csp.index[va] < csp.index[vb]
        la = domains[va].labels[i]
        labels = (la, lb) if first else (lb, la)
        pair = shares(va.op, va.assembly, labels)
        return pair is None or not fits(va, i, labels, 0 if first else 1, pair)

    return GraspProblem(csp, collides, excludes)
