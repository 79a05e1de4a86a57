"""The exact planner: the fewest regrasps with a proof, by logic-based Benders decomposition.

1. Every operation on its own (complete search, no labels fixed): the plan with every link a
   regrasp, the first incumbent; an operation without one makes the task infeasible.
2. Master (`exact_master.Master`, CP-SAT): one label per variable, a satisfied indicator per
   link, fewest regrasps subject to the cuts so far. Its optimum is a lower bound.
3. Subproblems (`realise.Realiser`): for each operation, do collision-free values exist for the
   labels the master's satisfied links rely on? If every operation says yes, those values are a
   plan with the master's regrasps: optimal. Otherwise each unrealisable operation gives
   irreducible conflicts (no-good cuts), with every other unrealisable pair of labels of a
   conflicting pair of variables with few enough labels (`Realiser.pair_table`); its pins
   are repaired greedily into a new incumbent, and the loop goes back to 2.

The lower bound never decreases (cuts only remove labellings no plan realises); the planner
stops when it meets the incumbent (Stop.COMPLETE, `optimal`), at the time limit (the best plan
and the best bound so far) or on Ctrl-C. `bounds` profiles (seconds, lower bound, best) after
every master solve; `profile` the (seconds, regrasps) of every new incumbent, as the others.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from assembly_cell.planners.grasp.csp import DeadlineExceeded, GraspPlan, GraspProblem, Stop
from assembly_cell.planners.grasp.exact_master import Master
from assembly_cell.planners.grasp.realise import Realiser
from assembly_cell.scenarios.errors import InfeasibleError

REPAIR_SHARE = 0.1
"""Repairing a master labelling into an incumbent is skipped while its searches are more than
this share of all subproblem searches (a count, so runs repeat): incumbents serve the profile,
never the proof."""


@dataclass(frozen=True)
class ExactPlan(GraspPlan):
    """A GraspPlan with the proof: the best lower bound on regrasps, whether the plan meets it,
    the bound profile [(seconds, lower bound, best regrasps)], master solves and cuts."""

    lower_bound: int | None = None
    optimal: bool = False
    bounds: tuple[tuple[float, int, int], ...] = ()
    iterations: int = 0
    cuts: int = 0
    subproblem_searches: int = 0
    master_s: float = 0.0
    subproblem_s: float = 0.0


def exact(
    problem: GraspProblem,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    incumbent: Sequence[int] | None = None,
    workers: int = 1,
    progress: Callable[[int, float], None] | None = None,
    on_state: Callable[[str], None] | None = None,
) -> ExactPlan:
    """The minimum-regrasp plan of `problem` with its proof, or the best plan and bound found
    within `time_limit` seconds. `incumbent`: a collision-free assignment to start from (e.g.
    the anytime planner's); `workers`: CP-SAT threads; `progress(regrasps, seconds)` at every
    new best plan; `on_state(text)` before and after every master solve and subproblem round
    (the lower bound, the iteration, the cuts so far), so a caller sees the proof advance while
    the best plan stays the same."""
    csp = problem.csp
    start = time.monotonic()
    deadline = None if time_limit is None else start + time_limit
    checks0 = problem.collision_checks
    realiser = Realiser(problem)
    state = {
        "best": None,
        "lb": 0,
        "profile": [],
        "bounds": [],
        "it": 0,
        "master": None,
        "repairs": 0,
        "master_s": 0.0,
        "sub_s": 0.0,
    }

    def now() -> float:
        return time.monotonic() - start

    def offer(assignment: Sequence[int]) -> None:
        r = csp.regrasps(assignment)
        if state["best"] is None or r < csp.regrasps(state["best"]):
            state["best"] = tuple(int(v) for v in assignment)
            state["profile"].append((now(), r))
            if progress is not None:
                progress(r, now())

    def tell(doing: str) -> None:
        if on_state is not None:
            cuts = 0 if state["master"] is None else state["master"].cuts
            on_state(f"lower bound {state['lb']}, iteration {state['it']}, {cuts} cuts, {doing}")

    def record() -> None:
        best = csp.regrasps(state["best"])
        point = (now(), state["lb"], best)
        if not state["bounds"] or state["bounds"][-1][1:] != point[1:]:
            state["bounds"].append(point)

    def finish(stop: Stop, message: str = "") -> ExactPlan:
        best = state["best"]
        transfers = frozenset() if best is None else csp.satisfied_links(best)
        regrasps = None if best is None else len(csp.links) - len(transfers)
        profile = tuple(state["profile"])
        master = state["master"]
        return ExactPlan(
            planner="exact",
            stop=stop,
            assignment=best,
            imposed=transfers,
            transfers=transfers,
            regrasps=regrasps,
            first_solution_s=profile[0][0] if profile else None,
            best_solution_s=profile[-1][0] if profile else None,
            elapsed_s=now(),
            profile=profile,
            collision_checks=problem.collision_checks - checks0,
            message=message,
            lower_bound=None if best is None else state["lb"],
            optimal=best is not None and regrasps == state["lb"],
            bounds=tuple(state["bounds"]),
            iterations=state["it"],
            cuts=0 if master is None else master.cuts,
            subproblem_searches=realiser.searches,
            master_s=state["master_s"],
            subproblem_s=state["sub_s"],
        )

    try:
        base = [0] * len(csp.variables)
        for g in csp.groups:
            values = realiser.realise(g, {}, deadline)
            if values is None:
                names = ", ".join(str(csp.variables[k]) for k in g)
                return finish(
                    Stop.INFEASIBLE,
                    f"operation {csp.variables[g[0]].op} ({names}) has no collision-free "
                    "assignment; enlarge its domains (more grasps or base samples) or move "
                    "the operation pose",
                )
            for k, v in values.items():
                base[k] = v
        offer(base)
        if incumbent is not None and not problem.violations(incumbent):
            offer(incumbent)
        record()
        tell("building the master")
        master = state["master"] = Master(csp, seed=seed, workers=workers)
        while csp.regrasps(state["best"]) > state["lb"]:
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                raise DeadlineExceeded
            hint = [int(csp.codes[k][v]) for k, v in enumerate(state["best"])]
            tell("solving the master")
            t = time.monotonic()
            solution, bound = master.solve(remaining, hint)
            state["master_s"] += time.monotonic() - t
            state["it"] += 1
            state["lb"] = max(state["lb"], bound)
            if solution is None:
                raise DeadlineExceeded
            repair = state["repairs"] <= REPAIR_SHARE * realiser.searches
            tell(f"checking {len(csp.groups)} operations")
            before = realiser.searches
            t = time.monotonic()
            assignment, realised = _realise_all(realiser, master, solution, deadline, repair)
            state["sub_s"] += time.monotonic() - t
            if repair:
                state["repairs"] += realiser.searches - before
            if assignment is not None:
                offer(assignment)
            record()
            if not solution.optimal:
                raise DeadlineExceeded
            if realised:
                break
    except DeadlineExceeded:
        if state["best"] is None:
            return finish(Stop.TIME_LIMIT, "time limit reached before the first plan")
        record()
        if csp.regrasps(state["best"]) > state["lb"]:
            return finish(Stop.TIME_LIMIT, "time limit reached before the proof")
    except KeyboardInterrupt:
        return finish(Stop.INTERRUPTED, "interrupted before the proof")
    except InfeasibleError as exc:
        return finish(Stop.INFEASIBLE, str(exc))
    return finish(Stop.COMPLETE)


def _realise_all(realiser: Realiser, master: Master, solution, deadline, repair: bool):
    """(a collision-free assignment or None, whether it realises every pin of `solution`):
    each operation realised with its pins, or cut (and, with `repair`, repaired)."""
    csp = realiser.problem.csp
    pins = master.pins(solution)
    assignment: list[int] | None = [0] * len(csp.variables)
    realised = True
    for gi, g in enumerate(csp.groups):
        mine = pins.get(gi, {})
        values = realiser.realise(g, mine, deadline)
        if values is None:
            realised = False
            for core in realiser.conflicts(g, mine, deadline):
                master.forbid(core.items())
                pair = tuple(core)
                if (
                    len(pair) == 2
                    and realiser.tabled(*pair)
                    and realiser.realise(pair, core, deadline) is None
                ):
                    for cut in realiser.pair_table(*pair, deadline):
                        master.forbid(cut)
            if repair and assignment is not None:
                values, _ = realiser.repair(g, mine, deadline)
            else:
                assignment = None
        if assignment is not None:
            for k, v in values.items():
                assignment[k] = v
    return assignment, realised
