"""The run report of DESIGN section 6, assembled from a planning (and execution) result."""

from __future__ import annotations

from planners.grasp_planning import PlanningResult, domain_size_report
from scenarios.task import Task


def planning_report(task: Task, result: PlanningResult, *, robots: int, total_s: float) -> dict:
    """Every fixed key but `execution` (which only `run` and `execute` write)."""
    gp = result.grasp_plan
    plan = result.plan
    per_regrasp = [rp.elapsed_s for rp in result.regrasp_plans]
    return {
        "task": task.name,
        "planner": plan.planner,
        "seed": plan.seed,
        "robots": robots,
        "operations": len(task.sequence),
        "variables": len(plan.values),
        "transfers_total": len(plan.links),
        "transfers_solved": len(plan.links) - plan.regrasps,
        "regrasps": plan.regrasps,
        "handoffs": plan.handoffs,
        "domain_sizes": domain_size_report(result.domain_sizes, task),
        "timings": {
            "domains_s": result.domains_s,
            "first_solution_s": gp.first_solution_s,
            "best_solution_s": gp.best_solution_s,
            "algorithm1_s": gp.elapsed_s,
            "regrasp_s": result.regrasp_s,
            "planning_s": result.planning_s,
            "motion_s": None,
            "execution_s": None,
            "total_s": total_s,
        },
        "profile": [[float(t), int(r)] for t, r in gp.profile],
        "collision_checks": result.collision_checks,
        "stop": gp.stop.value,
        "imposed_links": sorted(int(i) for i in gp.imposed),
        "regrasp_times_s": per_regrasp,
        "video": None,
    }
