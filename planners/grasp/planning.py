"""From a task to a grasp plan: domains, the CSP, a grasp planner, then Algorithm 2.

This is the one place that wires the abstract planners to the cell: the collision constraint
between two variables is the cell's MuJoCo robot-robot query on their configurations, and the
hand-off CSP draws its values from a domain at a hand-off site.

Hand-off sites, in order: the carry frames of `planners.domains.handoff_frames` (the paper's
hand-off location first), where the giver brings the assembly alone, so its grasp must hold
the assembly within the torque limit both at the former operation's pose and at the frame;
then the former operation's own site once it is done, where its team still holds the
assembly: the giver is the robot of the former operation at its operation configuration (it
does not move), and the first taker must clear every robot of that team. Every other value
holds the assembly alone and is stable. A large assembly (a long partial staircase) often has
no carrier: the grasps that built it hold parts at its ends, far from its centre of mass.

A giver and a taker that are both hand-off domain values collide when they come within
HANDOFF_GAP_M of each other with fingers open (`HandoffGap`), in Algorithm 2 and in
`verify_plan` alike, so every caller (plan, run, execute of a saved plan, the benches) plans
hand-offs that physics can hold.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from assembly_cell.planners.grasp.anytime import anytime
from assembly_cell.planners.grasp.config import DEFAULT_PLANNING, PlanningConfig
from assembly_cell.planners.grasp.csp import (
    GraspCSP,
    GraspPlan,
    GraspProblem,
    Stop,
    Variable,
)
from assembly_cell.planners.grasp.domains import (
    DEFAULT_PARAMS,
    Domain,
    DomainCache,
    DomainParams,
    handoff_frames,
    label_torque,
    shuffled,
)
from assembly_cell.planners.grasp.exact import exact
from assembly_cell.planners.grasp.exclusion import ExcludedValue, ExcludingDomainCache
from assembly_cell.planners.grasp.handoff_gap import HandoffGap
from assembly_cell.planners.grasp.naive import naive
from assembly_cell.planners.grasp.plan_file import (
    HandoffStep,
    Holding,
    LinkState,
    Plan,
    task_digest,
)
from assembly_cell.planners.grasp.regrasp import (
    HolderSwap,
    RegraspPlan,
    endpoint_values,
    plan_regrasp,
    regrasp_endpoints,
)
from assembly_cell.planners.grasp.swaps import (
    HandoffError,
    holder_numbers,
    more_holders,
    plan_swap,
)
from assembly_cell.planners.grasp.task_problem import build_problem
from assembly_cell.scenarios.errors import InfeasibleError
from assembly_cell.scenarios.geometry import assembly_mass_com
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.progress import Phase
from assembly_cell.scenarios.task import Task

LOG = logging.getLogger("assembly_cell.planners.grasp")
SEARCH_NAMES = {"anytime": "Algorithm 1", "naive": "naive planner", "exact": "exact planner"}


@dataclass(frozen=True)
class PlanningResult:
    """The plan and everything the report says about how it was made."""

    plan: Plan
    grasp_plan: GraspPlan
    regrasp_plans: tuple[RegraspPlan | HolderSwap, ...]
    domain_sizes: Mapping[Variable, int]
    domains_s: float
    regrasp_s: float
    planning_s: float
    collision_checks: int
    params: DomainParams = DEFAULT_PARAMS
    regrasp_wall_s: tuple[float, ...] = ()
    """Per regrasp: Algorithm 2 with its hand-off sites and domains (RegraspPlan.elapsed_s is
    the search alone)."""


HANDOFF_REPLANS = 3
"""Most grasp replans (count) after a regrasp that Algorithm 2 cannot plan: each drops the
grasp that the regrasp's new holders were to take from their domains."""


class _NoHandoff(Exception):
    """Algorithm 2 failed (`error`); `exclude`: the values whose grasp it could not reach."""

    def __init__(self, error: HandoffError, exclude: frozenset[ExcludedValue]):
        super().__init__(str(error))
        self.error, self.exclude = error, exclude


def plan_task(
    task: Task,
    checker,
    config: PlanningConfig = DEFAULT_PLANNING,
    *,
    cache: DomainCache | None = None,
    progress: Callable[[int, float], None] | None = None,
    handoff_gap: HandoffGap | None = None,
) -> PlanningResult:
    """Plan grasps for every operation, then a hand-off chain for every remaining regrasp, as
    `config` says (`handoff_gap`: giver and taker room, default HandoffGap.for_checker; pass one
    built once per task to reuse its distances across calls). Where Algorithm 2 finds no chain
    or holder swap for a regrasp, the grasp its new holders were to take is dropped from their
    domains and the grasps are planned again, up to `HANDOFF_REPLANS` times (the paper's
    Algorithm 2 would stop there); then HandoffError."""
    cache = cache or DomainCache()
    if handoff_gap is None:
        handoff_gap = HandoffGap.for_checker(task, checker)
    for attempt in range(HANDOFF_REPLANS + 1):
        try:
            return _plan_once(task, checker, config, cache, progress, handoff_gap)
        except _NoHandoff as failed:
            if not isinstance(cache, ExcludingDomainCache):
                # only once a replan needs it: the caller's cache keeps counting the first read
                cache = ExcludingDomainCache(directory=cache.directory)
            if attempt == HANDOFF_REPLANS or failed.exclude <= cache.excluded:
                raise failed.error from None
            LOG.warning("%s: dropping that grasp, planning grasps again", failed.error)
            cache.excluded |= failed.exclude
    raise AssertionError("unreachable")


def _plan_once(
    task: Task,
    checker,
    config: PlanningConfig,
    cache: DomainCache,
    progress: Callable[[int, float], None] | None,
    handoff_gap: HandoffGap,
) -> PlanningResult:
    """plan_task without its replans: _NoHandoff where Algorithm 2 fails."""
    params = config.domains
    seed = config.seed
    t0 = time.perf_counter()
    domains = shuffled(cache.domains(task, checker, params), seed)
    domains_s = time.perf_counter() - t0
    while True:
        problem = build_problem(task, domains, checker, params.torque_limit, params.effort_fraction)
        grasp_plan = _search(problem, config, progress)
        if grasp_plan.stop is not Stop.INFEASIBLE:
            break
        t2 = time.perf_counter()
        more = more_holders(task, checker, problem, domains, cache, params, seed)
        domains_s += time.perf_counter() - t2
        if more is None:
            break
        domains = more
    if grasp_plan.stop is Stop.INTERRUPTED and grasp_plan.assignment is None:
        raise KeyboardInterrupt  # nothing to keep: the caller's interrupt, not a failure
    if grasp_plan.stop is Stop.INFEASIBLE:
        raise InfeasibleError(grasp_plan.message + _stability_note(task, domains, params))
    assignment = grasp_plan.require()
    csp = problem.csp
    checks = problem.collision_checks

    values = holdings(csp, domains, assignment)
    counts = holder_numbers(csp.variables)
    t1 = time.perf_counter()
    links, regrasps, regrasp_wall = [], [], []
    to_plan = len(csp.links) - len(grasp_plan.transfers)
    handoffs = Phase(LOG, "hand-offs", to_plan, "regrasps") if to_plan else None
    if grasp_plan.stop is Stop.INTERRUPTED and to_plan:
        LOG.warning(
            "%s stopped; planning hand-offs for the best plan (Ctrl-C again to abandon them)",
            SEARCH_NAMES.get(config.planner, config.planner),
        )
    swapped: dict[int, tuple[tuple[HandoffStep, ...], Pose]] = {}  # holder swaps, by link
    for lid, link in enumerate(csp.links):
        former = link.sources[0][0].op
        latter, assembly = link.target.op, link.target.assembly
        transfer = lid in grasp_plan.transfers
        steps: tuple[HandoffStep, ...] = ()
        frame = None
        team = tuple(h for v, h in values.items() if v.op == former)
        if not transfer and counts[(latter, assembly)] > 1 and lid not in swapped:
            group = [
                g
                for g, other in enumerate(csp.links)
                if other.target.op == latter and other.target.assembly == assembly
            ]
            started = time.perf_counter()
            try:
                swap, swap_steps, frame = plan_swap(
                    task,
                    checker,
                    csp,
                    grasp_plan,
                    values,
                    group,
                    params=params,
                    cache=cache,
                    seed=seed,
                    max_spares=config.max_handoff_steps,
                )
            except HandoffError as exc:
                takers = [csp.links[g].target for g in group if g not in grasp_plan.transfers]
                raise _NoHandoff(exc, _grasp_values(takers, values, domains)) from None
            regrasp_wall.append(time.perf_counter() - started)
            regrasps.append(swap)
            checks += swap.collision_checks
            swapped.update({g: (chain, frame) for g, chain in swap_steps.items()})
        if lid in swapped:
            steps, frame = swapped[lid]
        elif not transfer:
            started = time.perf_counter()
            try:
                rp, steps, frame = plan_handoff(
                    task,
                    checker,
                    csp,
                    assignment,
                    lid,
                    team,
                    params=params,
                    cache=cache,
                    seed=seed,
                    max_steps=config.max_handoff_steps,
                    handoff_gap=handoff_gap,
                )
            except HandoffError as chain_error:
                # The team holds on while it is swapped for the one taker (docs/holders.md).
                try:
                    rp, swap_steps, frame = plan_swap(
                        task,
                        checker,
                        csp,
                        grasp_plan,
                        values,
                        [lid],
                        params=params,
                        cache=cache,
                        seed=seed,
                        max_spares=config.max_handoff_steps,
                    )
                except HandoffError as swap_error:
                    error = HandoffError(f"{chain_error}; {swap_error}")
                    both = (link.target, link.sources[0][0])
                    raise _NoHandoff(error, _grasp_values(both, values, domains)) from None
                steps = swap_steps[lid]
                swapped[lid] = (steps, frame)
            regrasp_wall.append(time.perf_counter() - started)
            regrasps.append(rp)
            if handoffs is not None:
                done = sum(len(link.handoffs) for link in links) + len(steps)
                handoffs.advance(note=f"{done} hand-offs")
            checks += rp.collision_checks
        imposed = lid in grasp_plan.imposed
        links.append(
            LinkState(
                former,
                latter,
                assembly,
                imposed,
                transfer,
                steps,
                frame,
                link.target.holder,
                lid in swapped,
            )
        )
    if handoffs is not None:
        handoffs.end()
    regrasp_s = time.perf_counter() - t1

    plan = Plan(
        task.name,
        task_digest(task),
        config.planner,
        seed,
        values,
        tuple(links),
        params.torque_limit,
    )
    return PlanningResult(
        plan=plan,
        grasp_plan=grasp_plan,
        regrasp_plans=tuple(regrasps),
        domain_sizes={v: len(d) for v, d in domains.items()},
        domains_s=domains_s,
        regrasp_s=regrasp_s,
        planning_s=grasp_plan.elapsed_s + regrasp_s,
        collision_checks=checks,
        params=params,
        regrasp_wall_s=tuple(regrasp_wall),
    )


def _grasp_values(
    variables, values: Mapping[Variable, Holding], domains: Mapping[Variable, Domain]
) -> frozenset[ExcludedValue]:
    """Every value of each variable's domain with the grasp it holds in `values`: the hand-off
    sites' domains do not depend on which of them a giver or taker stood at, so planning again
    without only the one value would most likely pick its twin."""
    return frozenset(
        ExcludedValue.of_variable(v, q)
        for v in variables
        for q, lab in zip(domains[v].configs, domains[v].labels, strict=True)
        if lab == values[v].label
    )


def holdings(
    csp: GraspCSP, domains: Mapping[Variable, Domain], assignment
) -> dict[Variable, Holding]:
    """Every variable's value of an assignment: its label and configuration."""
    return {
        v: Holding(csp.domains[k][assignment[k]], domains[v].configs[assignment[k]])
        for k, v in enumerate(csp.variables)
    }


def _stability_note(task: Task, domains: Mapping[Variable, Domain], params: DomainParams) -> str:
    """Why domains may be too small to fit an operation: stability removed most grasps."""
    heavy = [(v, d) for v, d in domains.items() if d.stats.too_heavy]
    if not heavy:
        return ""
    v, d = min(heavy, key=lambda vd: len(vd[1]))
    return (
        f"; the stability check removed most grasps of {len(heavy)} variables (the tightest: "
        f"{v.assembly!r} at {task.sequence[v.op].name!r}, {d.stats.mass_kg:.3g} kg, "
        f"{d.stats.unstable_grasps} of {d.stats.grasps} grasps beyond {params.torque_limit:g} "
        f"N m, {len(d)} values left): the assembly is too heavy for one gripper at most grasps; "
        "--torque-limit N_M relaxes the check"
    )


@dataclass(frozen=True)
class _Site:
    """Where Algorithm 2 holds the assembly: a carry frame (no team) or the former
    operation's site, where `team` (every robot of that operation) still holds it."""

    frame: Pose
    where: str
    team: tuple[Holding, ...] = ()


def _search(problem: GraspProblem, config: PlanningConfig, progress) -> GraspPlan:
    """The grasp plan of `config.planner`, its state reported as the "grasp search" phase
    (best regrasps so far, the combination being tried) even while nothing improves."""
    best: list[int] = []
    phase = Phase(LOG, "grasp search", note=SEARCH_NAMES.get(config.planner, config.planner))

    def state(text: str) -> None:
        phase.update(note=(f"best {best[-1]} regrasps, " if best else "no plan yet, ") + text)

    def improved(regrasps: int, seconds: float) -> None:
        best.append(regrasps)
        phase.update(note=f"best {regrasps} regrasps")
        if progress is not None:
            progress(regrasps, seconds)

    try:
        if config.planner == "naive":
            return naive(problem, time_limit=config.time_limit_s, progress=improved, on_state=state)
        if config.planner == "exact":
            return exact(
                problem,
                time_limit=config.time_limit_s,
                seed=config.seed,
                progress=improved,
                on_state=state,
            )
        return anytime(
            problem,
            time_limit=config.time_limit_s,
            patience=config.patience_s,
            seed=config.seed,
            local_search=config.local_search,
            progress=improved,
            on_state=state,
        )
    finally:
        phase.end(f"best {best[-1]} regrasps" if best else "no plan")


def plan_handoff(
    task: Task,
    checker,
    csp: GraspCSP,
    assignment,
    lid: int,
    team: tuple[Holding, ...],
    *,
    params: DomainParams = DEFAULT_PARAMS,
    cache: DomainCache,
    seed: int = 0,
    max_steps: int = 3,
    handoff_gap: HandoffGap | None = None,
) -> tuple[RegraspPlan, tuple[HandoffStep, ...], Pose]:
    """Algorithm 2 for link `lid`, which `assignment` leaves a regrasp, at the first hand-off
    site where it succeeds (module docstring); `team`: the former operation's values.
    Returns the chain's plan, its steps and the site's frame; HandoffError naming every
    site tried and why it failed when there is none."""
    if handoff_gap is None:
        handoff_gap = HandoffGap.for_checker(task, checker)
    link = csp.links[lid]
    former, latter, assembly = link.sources[0][0].op, link.target.op, link.target.assembly
    initial, goal = regrasp_endpoints(csp, assignment, lid)
    limit = params.torque_limit
    former_pose = task.sequence[former].world_T_goal
    carry = {lab: label_torque(task, assembly, lab, former_pose) for lab in sorted(initial)}
    carriers = [lab for lab, torque in carry.items() if torque <= limit]
    tried: list[str] = []
    unstable = False
    sites = []
    if carriers:
        frames = handoff_frames(task, former, latter, assembly, [*sorted(initial), goal])
        frames = [f for f in frames if f != former_pose]  # there the team is still holding
        sites += [_Site(f, f"carry frame {i}") for i, f in enumerate(frames)]
    else:
        unstable = True
        tried.append(
            f"no grasp of {task.sequence[former].name!r} can carry it away alone "
            f"({min(carry.values()):.2f} to {max(carry.values()):.2f} N m > {limit:g} N m)"
        )
    sites.append(_Site(former_pose, "the former operation's site", tuple(team)))
    checks = 0
    for site in sites:
        goal_torque = label_torque(task, assembly, goal, site.frame)
        if goal_torque > limit:
            unstable = True
            tried.append(f"{site.where}: the taker's grasp carries {goal_torque:.2f} N m")
            continue
        if site.team:
            starts = {h.label for h in site.team} & initial
        else:
            starts = {
                lab for lab in carriers if label_torque(task, assembly, lab, site.frame) <= limit
            }
        if not starts:
            unstable = True
            tried.append(f"{site.where}: no carrier's grasp is stable there")
            continue
        domain = shuffled({None: cache.handoff(task, assembly, site.frame, checker, params)}, seed)[
            None
        ]
        if handoff_gap.gap > 0:
            handoff_gap.prepare()
        rp, steps = _regrasp_at(site, domain, starts, goal, checker, handoff_gap, max_steps)
        checks += rp.collision_checks
        if rp.solved:
            return dataclasses.replace(rp, collision_checks=checks), steps, site.frame
        n_goal = sum(lab == goal for lab in domain.labels)
        pool = [h.label for h in site.team] if site.team else domain.labels
        n_start = sum(lab in starts for lab in pool)
        tried.append(f"{site.where}: {n_start} givers/{n_goal} takers of {len(domain)}")
    mass, _ = assembly_mass_com(task, assembly)
    hint = "--base-samples N samples more configurations"
    if unstable:
        hint = f"--torque-limit N_M relaxes the stability check (now {limit:g} N m); " + hint
    raise HandoffError(
        f"no hand-off chain (up to {max_steps} intermediate hand-offs) regrasps {assembly!r} "
        f"({mass:.2f} kg) from {sorted(initial)} to {goal}: {'; '.join(tried)}; {hint}"
    )


def _regrasp_at(
    site: _Site, domain: Domain, starts, goal, checker, handoff_gap: HandoffGap, max_steps
):
    """Algorithm 2 over the domain at one site; the configurations of the team (if any) with
    labels in `starts` are the first givers, and a first taker must clear the whole team. Two
    domain values are compatible when they neither touch nor come within the hand-off gap
    (asked only for the giver-taker pairs the search considers, after the contact query)."""
    n = len(domain)
    labels = list(domain.labels) + [h.label for h in site.team]
    configs = np.vstack([domain.configs, *[h.config[None] for h in site.team]])
    extra = 0
    q_initial, q_goal = endpoint_values(domain.labels, () if site.team else starts, goal)
    if site.team:
        q_initial = [q for q in range(n, len(labels)) if labels[q] in starts]

    def collides(a: int, b: int) -> bool:
        nonlocal extra
        if max(a, b) >= n:  # a team member gives: the other value must clear the whole team
            extra += len(site.team) - 1
            other = configs[min(a, b)]
            return any(checker.robots_collide(h.config, other) for h in site.team)
        qa, qb = configs[a], configs[b]
        return checker.robots_collide(qa, qb) or handoff_gap.too_close(qa, qb)

    rp = plan_regrasp(q_initial, q_goal, labels, collides, max_steps=max_steps, q_any=range(n))
    rp = dataclasses.replace(rp, collision_checks=rp.collision_checks + extra)
    steps = tuple(
        HandoffStep(
            Holding(labels[h.giver], configs[h.giver]), Holding(labels[h.taker], configs[h.taker])
        )
        for h in rp.handoffs
    )
    return rp, steps


def domain_size_report(domain_sizes: Mapping[Variable, int], task: Task) -> dict[str, int]:
    return {
        f"{task.sequence[v.op].name}/{v.assembly}": int(n) for v, n in sorted(domain_sizes.items())
    }
