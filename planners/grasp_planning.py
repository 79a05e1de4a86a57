"""From a task to a grasp plan: domains, the CSP, a grasp planner, then Algorithm 2.

This is the one place that wires the abstract planners to the cell: the collision constraint
between two variables is the cell's MuJoCo robot-robot query on their configurations, and the
hand-off CSP draws its values from a domain at the task's hand-off location.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from cell.kinematics import world_T_tcp
from planners.anytime import anytime
from planners.csp import GraspCSP, GraspPlan, GraspProblem, Variable
from planners.domains import (
    DEFAULT_PARAMS,
    Domain,
    DomainCache,
    DomainParams,
    handoff_frames,
    shuffled,
)
from planners.naive import naive
from planners.plan import HandoffStep, Holding, LinkState, Plan, task_digest
from planners.regrasp import RegraspPlan, endpoint_values, plan_regrasp, regrasp_endpoints
from scenarios.errors import InfeasibleError, InputError
from scenarios.task import Task

PLANNERS = ("naive", "anytime")


@dataclass(frozen=True)
class PlanningResult:
    """The plan and everything the report says about how it was made."""

    plan: Plan
    grasp_plan: GraspPlan
    regrasp_plans: tuple[RegraspPlan, ...]
    domain_sizes: Mapping[Variable, int]
    domains_s: float
    regrasp_s: float
    planning_s: float
    collision_checks: int


def build_problem(task: Task, domains: Mapping[Variable, Domain], checker) -> GraspProblem:
    """The CSP of the task sequence with MuJoCo collision constraints (memoised, counted)."""
    for v, d in domains.items():
        if len(d) == 0:
            raise InfeasibleError(d.stats.explain(f"operation {task.sequence[v.op].name!r}, {v}"))
    csp = GraspCSP.from_sequence(
        [(op.inputs, op.output) for op in task.sequence],
        task.assembly_parts,
        {v: d.labels for v, d in domains.items()},
    )

    def collides(va: Variable, i: int, vb: Variable, j: int) -> bool:
        return checker.robots_collide(domains[va].configs[i], domains[vb].configs[j])

    return GraspProblem(csp, collides)


def plan_task(
    task: Task,
    checker,
    *,
    planner: str = "anytime",
    seed: int = 0,
    time_limit: float | None = None,
    patience: float | None = 15.0,
    params: DomainParams = DEFAULT_PARAMS,
    cache: DomainCache | None = None,
    progress: Callable[[int, float], None] | None = None,
    max_handoff_steps: int = 3,
    local_search: str = "min-conflicts",
) -> PlanningResult:
    """Plan grasps for every operation, then a hand-off chain for every remaining regrasp."""
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r}; planners are {', '.join(PLANNERS)}")
    cache = cache or DomainCache()
    t0 = time.perf_counter()
    domains = shuffled(cache.domains(task, checker, params), seed)
    domains_s = time.perf_counter() - t0
    problem = build_problem(task, domains, checker)
    if planner == "naive":
        grasp_plan = naive(problem, time_limit=time_limit, progress=progress)
    else:
        grasp_plan = anytime(
            problem,
            time_limit=time_limit,
            patience=patience,
            seed=seed,
            local_search=local_search,
            progress=progress,
        )
    assignment = grasp_plan.require()
    csp = problem.csp
    checks = problem.collision_checks

    t1 = time.perf_counter()
    links, regrasps = [], []
    for lid, link in enumerate(csp.links):
        former = link.sources[0][0].op
        latter, assembly = link.target.op, link.target.assembly
        transfer = lid in grasp_plan.transfers
        steps: tuple[HandoffStep, ...] = ()
        frame = None
        if not transfer:
            rp, steps, frame = _plan_handoff(
                task, checker, csp, assignment, lid, params, cache, seed, max_handoff_steps
            )
            regrasps.append(rp)
            checks += rp.collision_checks
        imposed = lid in grasp_plan.imposed
        links.append(LinkState(former, latter, assembly, imposed, transfer, steps, frame))
    regrasp_s = time.perf_counter() - t1

    values = {
        v: Holding(csp.domains[k][assignment[k]], domains[v].configs[assignment[k]])
        for k, v in enumerate(csp.variables)
    }
    plan = Plan(task.name, task_digest(task), planner, seed, values, tuple(links))
    return PlanningResult(
        plan=plan,
        grasp_plan=grasp_plan,
        regrasp_plans=tuple(regrasps),
        domain_sizes={v: len(d) for v, d in domains.items()},
        domains_s=domains_s,
        regrasp_s=regrasp_s,
        planning_s=grasp_plan.elapsed_s + regrasp_s,
        collision_checks=checks,
    )


def _plan_handoff(task, checker, csp, assignment, lid, params, cache, seed, max_steps):
    """Algorithm 2 at the first hand-off frame where it succeeds (see handoff_frames)."""
    link = csp.links[lid]
    former, latter, assembly = link.sources[0][0].op, link.target.op, link.target.assembly
    initial, goal = regrasp_endpoints(csp, assignment, lid)
    tried = []
    checks = 0
    for frame in handoff_frames(task, former, latter, assembly, [*sorted(initial), goal]):
        domain = cache.handoff(task, assembly, frame, checker, params)
        handoff = shuffled({None: domain}, seed)[None]
        q_initial, q_goal = endpoint_values(handoff.labels, initial, goal)

        def collides(a: int, b: int, handoff=handoff) -> bool:
            return checker.robots_collide(handoff.configs[a], handoff.configs[b])

        rp = plan_regrasp(q_initial, q_goal, handoff.labels, collides, max_steps=max_steps)
        checks += rp.collision_checks
        if rp.solved:
            steps = tuple(
                HandoffStep(
                    Holding(handoff.labels[h.giver], handoff.configs[h.giver]),
                    Holding(handoff.labels[h.taker], handoff.configs[h.taker]),
                )
                for h in rp.handoffs
            )
            return dataclasses.replace(rp, collision_checks=checks), steps, frame
        tried.append(f"{len(q_initial)} givers/{len(q_goal)} takers of {len(handoff)}")
    raise InfeasibleError(
        f"no hand-off chain (up to {max_steps} intermediate hand-offs) regrasps {assembly!r} "
        f"from {sorted(initial)} to {goal} at any of {len(tried)} hand-off frames "
        f"({'; '.join(tried)}); move the hand-off location or raise --base-samples"
    )


def verify_plan(
    plan: Plan, task: Task, checker, tolerance_m: float = 1e-3, tolerance_rad: float = 1e-3
) -> list[str]:
    """Fresh checks of a plan: every configuration reaches its grasp and no two robots of an
    operation or a hand-off collide. Returns the problems found ([] for a valid plan)."""
    problems = []

    def check_reach(what: str, world_T_part, h: Holding) -> None:
        want = world_T_part(h.label.part) @ task.grasps(h.label.part)[h.label.grasp].part_T_tcp
        dp, da = world_T_tcp(h.config).distance(want)
        if dp > tolerance_m or da > tolerance_rad:
            problems.append(f"{what}: TCP is {dp * 1000:.1f} mm from grasp {h.label}")

    for v, h in plan.values.items():
        op = task.sequence[v.op]
        check_reach(str(v), lambda p, op=op: task.world_T_part(op, p), h)
    for link in plan.links:
        for s, step in enumerate(link.handoffs):
            frame = link.world_T_handoff
            if frame is None:
                problems.append(f"hand-offs of {link.assembly!r} have no hand-off pose")
                break
            for role, h in (("giver", step.giver), ("taker", step.taker)):
                check_reach(
                    f"hand-off {s} {role} of {link.assembly!r}",
                    lambda p, frame=frame: frame @ task.goal[p],
                    h,
                )
    by_op: dict[int, list[tuple[Variable, Holding]]] = {}
    for v, h in plan.values.items():
        by_op.setdefault(v.op, []).append((v, h))
    for members in by_op.values():
        for x, (va, ha) in enumerate(members):
            for vb, hb in members[x + 1 :]:
                if checker.robots_collide(ha.config, hb.config):
                    problems.append(f"robots at {va} and {vb} collide")
    for link in plan.links:
        for s, step in enumerate(link.handoffs):
            if checker.robots_collide(step.giver.config, step.taker.config):
                problems.append(f"hand-off {s} of {link.assembly!r}: giver and taker collide")
    return problems


def domain_size_report(domain_sizes: Mapping[Variable, int], task: Task) -> dict[str, int]:
    return {
        f"{task.sequence[v.op].name}/{v.assembly}": int(n) for v, n in sorted(domain_sizes.items())
    }
