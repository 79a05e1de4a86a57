"""Checking a saved grasp plan against its task: reach, collisions, stability and every
holder swap replayed, so that a plan file from anywhere can be trusted before execution."""

from __future__ import annotations

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.domains import DEFAULT_PARAMS
from assembly_cell.planners.grasp.handoff_gap import HandoffGap
from assembly_cell.planners.grasp.holders import holders_can_hold
from assembly_cell.planners.grasp.plan_file import HandoffStep, Holding, Plan
from assembly_cell.planners.grasp.swaps import swap_problems
from assembly_cell.scenarios.grasps import task_grasps
from assembly_cell.scenarios.task import Task


def verify_plan(
    plan: Plan,
    task: Task,
    checker,
    tolerance_m: float = 1e-3,
    tolerance_rad: float = 1e-3,
    handoff_gap: HandoffGap | None = None,
) -> list[str]:
    """Fresh checks of a plan: every configuration reaches its grasp and no two robots of an
    operation or a hand-off collide, nor the first taker of a hand-off at an operation's site
    and that operation's robots, nor two takers at one operation's site; the holders of an
    input with several can hold it together (`holders_can_hold`); a hand-off's giver and
    taker (both hand-off values: not an operation's robot giving where it stands) keep the
    hand-off gap. Returns the problems found ([] for a valid plan)."""
    if handoff_gap is None:
        handoff_gap = HandoffGap.for_checker(task, checker)
    problems = []

    def check_reach(what: str, world_T_part, h: Holding) -> None:
        grasp = task_grasps(task, h.label.part)[h.label.grasp]
        want = world_T_part(h.label.part) @ grasp.part_T_tcp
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
    limit = plan.torque_limit_n_m or DEFAULT_PARAMS.torque_limit
    for (k, a), n in plan.holder_counts().items():
        if n < 2:
            continue
        hs = [plan.values[Variable(k, a, h)] for h in range(n)]
        pose = task.sequence[k].world_T_goal
        labels = [h.label for h in hs]
        if not holders_can_hold(task, a, labels, pose, [h.config for h in hs], limit):
            problems.append(
                f"the {n} holders of {a!r} at {task.sequence[k].name!r} ({labels}) cannot hold "
                f"it together within {limit:g} N m"
            )
    swaps: dict[int, list[HandoffStep]] = {}
    for link in plan.links:
        if link.handoffs and link.swap:
            swaps.setdefault(link.former, []).extend(link.handoffs)
    for former, steps in swaps.items():
        problems += swap_problems(task, checker, by_op.get(former, []), former, steps, limit)
    for members in by_op.values():
        for x, (va, ha) in enumerate(members):
            for vb, hb in members[x + 1 :]:
                if checker.robots_collide(ha.config, hb.config):
                    problems.append(f"robots at {va} and {vb} collide")
    for link in plan.links:
        at_site = link.world_T_handoff == task.sequence[link.former].world_T_goal
        for s, step in enumerate(() if link.former in swaps else link.handoffs):
            giver, taker = step.giver.config, step.taker.config
            if checker.robots_collide(giver, taker):
                problems.append(f"hand-off {s} of {link.assembly!r}: giver and taker collide")
            elif not (at_site and s == 0) and handoff_gap.too_close(giver, taker):
                problems.append(
                    f"hand-off {s} of {link.assembly!r}: giver and taker "
                    f"{handoff_gap.distance(giver, taker) * 1000:.1f} mm apart, closer than "
                    f"the hand-off gap of {handoff_gap.gap * 1000:g} mm"
                )
        if link.handoffs and at_site and link.former not in swaps:
            taker = link.handoffs[0].taker
            for va, ha in by_op.get(link.former, []):
                if checker.robots_collide(ha.config, taker.config):
                    problems.append(
                        f"hand-off 0 of {link.assembly!r} at the operation site: the taker "
                        f"collides with the robot at {va}"
                    )
    return problems
