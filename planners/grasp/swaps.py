"""Planning for inputs held by several robots (docs/holders.md): how many holders, and the
holder swaps of Algorithm 2 for them (planned, and replayed for verification).

`planning.plan_task` calls `more_holders` when an operation has no collision-free assignment and
`plan_swap` for a regrasp into an input with several holders (and when a one-holder chain of
hand-offs fails); `verification.verify_plan` replays every swap with `swap_problems`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np

from assembly_cell.planners.grasp.csp import GraspCSP, GraspPlan, Variable
from assembly_cell.planners.grasp.domains import (
    DEFAULT_PARAMS,
    DomainCache,
    DomainParams,
    clear_of_lying_parts,
    shuffled,
)
from assembly_cell.planners.grasp.holders import MAX_HOLDERS, holders_can_hold
from assembly_cell.planners.grasp.plan_file import HandoffStep, Holding
from assembly_cell.planners.grasp.regrasp import HolderSwap, plan_holder_swap
from assembly_cell.planners.grasp.search import SearchOutcome, backtrack
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.geometry import assembly_mass_com
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Task


class HandoffError(InfeasibleError):
    """Algorithm 2 found no hand-off chain for a regrasp of an otherwise complete grasp plan
    (not a time-out: Algorithm 1 had a plan); `plan_task` plans the grasps again before it
    lets one through."""


def holder_numbers(variables) -> dict[tuple[int, str], int]:
    """{(operation, input): holders} of a set of variables (1 where there is one)."""
    out: dict[tuple[int, str], int] = {}
    for v in variables:
        out[(v.op, v.assembly)] = max(out.get((v.op, v.assembly), 0), v.holder + 1)
    return out


SAME_POSE_TOLERANCE = 1e-9
"""Two operation poses closer than this (m, rad) are the same site."""
HOLDER_RETRY_S = 60.0
"""Seconds the search for an operation's collision-free assignment may take when the planner
looks for the operations that need another holder."""


def more_holders(task, checker, problem, domains, cache, params, seed):
    """After an infeasible grasp plan: every operation without a collision-free assignment
    gets one more holder for each input whose stability check removed most grasps (up to
    MAX_HOLDERS): the fewest holders with a domain may still leave too few values to fit the
    operation's team (docs/holders.md). The new domains, or None when no input can have more."""
    csp = problem.csp
    counts = holder_numbers(csp.variables)
    out = dict(domains)
    changed = False
    for group in csp.groups:
        res = backtrack(problem, variables=group, deadline=time.monotonic() + HOLDER_RETRY_S)
        if res.outcome is not SearchOutcome.NO_SOLUTION:
            continue
        for k in group:
            v = csp.variables[k]
            n = counts[(v.op, v.assembly)]
            if v.holder or n >= MAX_HOLDERS or not domains[v].stats.too_heavy:
                continue
            d = cache.input_domain(task, v.op, v.assembly, n + 1, checker, params)
            d = shuffled({None: d}, seed)[None]
            for h in range(n + 1):
                out[Variable(v.op, v.assembly, h)] = d
            changed = True
    return out if changed else None


def plan_swap(
    task: Task,
    checker,
    csp: GraspCSP,
    grasp_plan: GraspPlan,
    values: Mapping[Variable, Holding],
    group: list[int],
    *,
    params: DomainParams = DEFAULT_PARAMS,
    cache: DomainCache,
    seed: int = 0,
    max_spares: int = 3,
) -> tuple[HolderSwap, dict[int, tuple[HandoffStep, ...]], Pose]:
    """Algorithm 2 for an input that several robots hold at the latter operation (the links
    `group`, one per holder, some of them regrasps): at the former operation's site, where
    its whole team still holds the output, takers with the latter's grasps join one at a time
    and team members let go one at a time (`plan_holder_swap`), so the assembly is never free.
    Values: the team (the former's variables), then a two-holder hand-off domain there (every
    grasp with a partner; the sets on the way are judged whole). Also the fallback of a
    one-holder regrasp whose chain of hand-offs fails: the team is swapped for the one taker.
    Spare robots (other grasps) may hold in between, at most `max_spares` (the paper's
    intermediate hand-offs). Returns the swap, each regrasped link's steps (the swap split
    after each goal taker, in holder order) and the site's frame; HandoffError when there is
    no such swap."""
    first = csp.links[group[0]]
    former, latter, assembly = first.sources[0][0].op, first.target.op, first.target.assembly
    frame = task.sequence[former].world_T_goal
    team = [h for v, h in sorted(values.items()) if v.op == former]
    kept_labels = {values[csp.links[g].target].label for g in group if g in grasp_plan.transfers}
    wanted = [values[csp.links[g].target].label for g in group if g not in grasp_plan.transfers]
    domain = shuffled(
        {None: cache.handoff(task, assembly, frame, checker, params, holders=2)}, seed
    )[None]
    holdings_ = team + [
        Holding(lab, q) for lab, q in zip(domain.labels, domain.configs, strict=True)
    ]
    n = len(team)
    own = _latter_takers(task, checker, csp, grasp_plan, values, group, former, latter)
    kept = [i for i, h in enumerate(team) if h.label in kept_labels]
    takers = [
        [len(holdings_) + k for k, h in enumerate(own) if h.label == g]
        + [n + q for q, lab in enumerate(domain.labels) if lab == g]
        for g in wanted
    ]
    holdings_ += own

    def can_hold(members: frozenset[int]) -> bool:
        hs = [holdings_[i] for i in sorted(members)]
        return holders_can_hold(
            task,
            assembly,
            [h.label for h in hs],
            frame,
            [h.config for h in hs],
            params.torque_limit,
            params.effort_fraction,
        )

    def collides(a: int, b: int) -> bool:
        return checker.robots_collide(holdings_[a].config, holdings_[b].config)

    avoid = set(wanted) | {h.label for h in team}
    spares = [n + q for q, lab in enumerate(domain.labels) if lab not in avoid]
    swap = plan_holder_swap(
        range(n), kept, takers, can_hold, collides, spares=spares, max_spares=max_spares
    )
    if not swap.solved:
        mass, _ = assembly_mass_com(task, assembly)
        raise HandoffError(
            f"no holder swap at {task.sequence[former].name!r} regrasps {assembly!r} "
            f"({mass:.2f} kg) for the {len(group)} holders of {task.sequence[latter].name!r}: "
            f"the team holds {[h.label for h in team]}, the takers need {wanted} "
            f"({[len(t) for t in takers]} candidates of {len(domain)} values); "
            "--base-samples N samples more configurations"
        )
    regrasped = iter(g for g in group if g not in grasp_plan.transfers)
    steps: dict[int, tuple[HandoffStep, ...]] = {}
    segment: list[HandoffStep] = []
    goal_values = {t for pool in takers for t in pool}
    for st in swap.steps:
        leaving = tuple(holdings_[r] for r in st.leaving)
        segment.append(HandoffStep(holdings_[st.giver], holdings_[st.taker], leaving))
        if st.taker in goal_values:
            steps[next(regrasped)] = tuple(segment)
            segment = []
    return swap, steps, frame


def _latter_takers(task, checker, csp, grasp_plan, values, group, former, latter) -> list:
    """The latter operation's own planned holders of the regrasped links, as takers at the
    former's site, when both operations hold the assembly at the same world pose (the grids):
    each was checked against the latter's whole output there, of which the former's output is
    a part, so only the parts still lying on the floor are left to check."""
    there, here = task.sequence[former].world_T_goal, task.sequence[latter].world_T_goal
    if max(there.distance(here)) > SAME_POSE_TOLERANCE:
        return []
    mine = [values[csp.links[g].target] for g in group if g not in grasp_plan.transfers]
    if not mine:
        return []
    assembly = task.sequence[former].output
    clear = clear_of_lying_parts(task, assembly, np.array([h.config for h in mine]), checker)
    return [h for h, ok in zip(mine, clear, strict=True) if ok]


def swap_problems(task, checker, team, former: int, steps, limit: float) -> list[str]:
    """A holder swap at the former operation's site, replayed: every taker clears the robots
    still there when it grasps, and every set of holders on the way holds the assembly."""
    name = task.sequence[former].name
    assembly = task.sequence[former].output
    frame = task.sequence[former].world_T_goal
    present = [h for _, h in team]
    problems = []

    def holds(hs) -> bool:
        labels = [h.label for h in hs]
        return holders_can_hold(task, assembly, labels, frame, [h.config for h in hs], limit)

    def drop(h: Holding, what: str) -> None:
        match = [p for p in present if p.label == h.label and np.array_equal(p.config, h.config)]
        if not match:
            problems.append(f"holder swap at {name!r}: the {what} is not holding there")
            return
        present.remove(match[0])
        if not present or not holds(present):
            problems.append(f"holder swap at {name!r}: {len(present)} holders left cannot hold it")

    for s, step in enumerate(steps):
        for h in step.leaving:
            drop(h, f"robot leaving before taker {s}")
        if any(checker.robots_collide(step.taker.config, p.config) for p in present):
            problems.append(f"holder swap at {name!r}: taker {s} collides with a robot there")
        present.append(step.taker)
        if not holds(present):
            problems.append(f"holder swap at {name!r}: {len(present)} holders cannot hold it")
        drop(step.giver, f"giver {s}")
    return problems
