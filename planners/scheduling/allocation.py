"""Robot allocation: which physical robot realises every variable and hand-off of a plan.

The task sequence is walked in execution order (docs/design.md). A free robot takes every
initial grasp and every hand-off taker's role (the free robot parked nearest the configuration);
the robot holding o x^a carries it on as o' x^(a_out) when the link is a transfer (one robot along
a chain of transfers), or gives it away at the hand-off location when it is a regrasp (the giver
is the robot of o whose grasp label the first hand-off's giver has). After an assembly operation
every robot but the one carrying the output is free again. The last operation's output stays
held (by the robot holding the largest input) so the finished assembly does not fall.

Several holders (docs/holders.md): an input with k holder variables is brought by k members,
each the robot that held that grasp at the former operation; an output that leaves with
several links is kept by the members holding the transferred grasps (`Assemble.also_keep`),
and a holder swap is a `Pass` with `swap` at the former's site while the others hold on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from assembly_cell.cell.world import parking_configurations
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.plan_file import Holding, LinkState, Plan
from assembly_cell.scenarios.errors import InfeasibleError, PlanFileError
from assembly_cell.scenarios.task import Task


@dataclass(frozen=True)
class Pick:
    """Initial-grasp operation `op`: `robot` takes the part with `holding`."""

    op: int
    robot: int
    variable: Variable
    holding: Holding


@dataclass(frozen=True)
class Member:
    """One input of an assembly operation and the robot bringing it."""

    variable: Variable
    robot: int
    holding: Holding


@dataclass(frozen=True)
class Assemble:
    """Assembly operation `op`: every member brings its input; `keeper` keeps the output.

    With `team_holds` the output is handed off where it was built (Algorithm 2 chose the
    operation's site: the keeper alone may not carry it), and every member keeps holding until
    the first taker has it."""

    op: int
    members: tuple[Member, ...]
    keeper: int
    team_holds: bool = False
    also_keep: tuple[int, ...] = ()
    """Members that keep holding the output besides the keeper: its other holders (an output
    held by several robots, docs/holders.md) and the givers of a holder swap that follows."""


@dataclass(frozen=True)
class Pass:
    """Hand-off `step` of link `link`: giver gives `assembly` to taker at the hand-off pose."""

    link: int
    step: int
    assembly: str
    giver: int
    taker: int
    giver_holding: Holding
    taker_holding: Holding
    swap: bool = False
    """A step of a holder swap: at the former operation's site, while the assembly's other
    holders keep holding it, the `leaving` robots let go and leave, one at a time, then the
    taker grasps and the giver lets go."""
    leaving: tuple[int, ...] = ()
    then_leaving: tuple[int, ...] = ()
    """After the swap's last step: the robots that held in between (spares) let go and leave."""


Event = Pick | Assemble | Pass


@dataclass(frozen=True)
class Allocation:
    """The events in execution order, each variable's robot, the most robots busy at once."""

    events: tuple[Event, ...]
    robot_of: Mapping[Variable, int]
    max_busy: int
    robots: int


class _Pool:
    """Free and busy robots; a free robot waits at its parking spot."""

    def __init__(self, parking: np.ndarray):
        self.parking = parking
        self.free = list(range(len(parking)))
        self.max_busy = 0

    def take(self, config: np.ndarray, why: str) -> int:
        if not self.free:
            raise InfeasibleError(
                f"no free robot for {why}: all {len(self.parking)} robots are busy; raise --robots"
            )
        dist = [float(np.hypot(*(self.parking[r, :2] - config[:2]))) for r in self.free]
        robot = self.free.pop(int(np.argmin(dist)))
        self.max_busy = max(self.max_busy, len(self.parking) - len(self.free))
        return robot

    def give_back(self, robot: int) -> None:
        self.free.append(robot)
        self.free.sort()


def _keeper(task: Task, plan: Plan, k: int, members: list[Member], link: LinkState | None) -> int:
    op = task.sequence[k]
    if link is None:
        sizes = [len(task.assembly_parts(m.variable.assembly)) for m in members]
        return members[int(np.argmax(sizes))].robot
    if link.transfer:
        wanted = plan.values[Variable(link.latter, op.output)].label
        why = f"transfer of {op.output!r} to {task.sequence[link.latter].name!r} grasps {wanted}"
    else:
        if not link.handoffs:
            raise PlanFileError(f"the regrasp of {op.output!r} has no hand-off steps")
        wanted = link.handoffs[0].giver.label
        why = f"the first hand-off of {op.output!r} gives with {wanted}"
    for m in members:
        if m.holding.label == wanted:
            return m.robot
    held = ", ".join(str(m.holding.label) for m in members)
    raise PlanFileError(f"{why}, which no input of {op.name!r} holds ({held})")


def allocate(task: Task, plan: Plan, parking: np.ndarray | None = None) -> Allocation:
    """Give every variable and hand-off of `plan` a robot of the task's team.

    An input with several holders (docs/holders.md) is brought by all of them: each holder
    carries its grasp on from the former operation, where a member of its team held it (the
    grids: the structure stays where it is built and the robots holding it stay). Holder swaps
    are `Pass` events with `swap`. A part picked by several robots, and a holder that would
    have to join a held assembly without a swap, are not scheduled yet (refused here)."""
    picked = sorted(v.op for v in plan.values if v.holder > 0 and task.sequence[v.op].initial)
    if picked:
        raise InfeasibleError(
            f"the plan picks {task.sequence[picked[0]].output!r} with several robots at "
            f"{task.sequence[picked[0]].name!r}; a pick by several holders is not scheduled "
            "yet, so the plan can be made (`plan`) but not executed"
        )
    robots = task.robots
    if parking is None:
        parking = parking_configurations(robots, task.cell_size)
    parking = np.asarray(parking, dtype=float)
    pool = _Pool(parking)
    links_of: dict[int, list[tuple[int, LinkState]]] = {}
    for i, link in enumerate(plan.links):
        links_of.setdefault(link.former, []).append((i, link))
    holder: dict[str, list[tuple[int, Holding]]] = {}
    robot_of: dict[Variable, int] = {}
    events: list[Event] = []
    for k, op in enumerate(task.sequence):
        own = sorted(links_of.get(k, []), key=lambda il: il[1].holder)
        lid, link = own[0] if len(own) == 1 and not own[0][1].swap else (None, None)
        team: list[int] = []
        team_holds = False
        if op.initial:
            v = Variable(k, op.output)
            h = plan.values[v]
            robot = pool.take(h.config, f"initial grasp {op.name!r}")
            events.append(Pick(k, robot, v, h))
            robot_of[v] = robot
            holder[op.output] = [(robot, h)]
            if link is not None and link.transfer:
                wanted = plan.values[Variable(link.latter, op.output)].label
                if wanted != h.label:
                    raise PlanFileError(
                        f"{op.name!r} grasps {h.label} but transfers to "
                        f"{task.sequence[link.latter].name!r} with {wanted}"
                    )
        else:
            members = []
            for a in op.inputs:
                if a not in holder:
                    raise PlanFileError(f"{op.name!r} needs {a!r}, which nobody holds")
                members += _bringers(plan, k, op.name, a, holder.pop(a))
            for m in members:
                robot_of[m.variable] = m.robot
            if own and link is None:
                events += _kept_by_several(task, plan, k, members, own, pool, holder)
                continue
            keeper = _keeper(task, plan, k, members, link)
            kept = next(m for m in members if m.robot == keeper)
            also = _holders_too(task, k, members, keeper) if link is None else ()
            team_holds = (
                link is not None
                and not link.transfer
                and bool(link.handoffs)
                and link.world_T_handoff == op.world_T_goal
                and np.array_equal(link.handoffs[0].giver.config, kept.holding.config)
            )
            events.append(Assemble(k, tuple(members), keeper, team_holds, also))
            team = [m.robot for m in members if m.robot != keeper and m.robot not in also]
            if not team_holds:
                for robot in team:
                    pool.give_back(robot)
            holder[op.output] = [(keeper, kept.holding)]
        if link is not None and not link.transfer:
            if not link.handoffs:
                raise PlanFileError(f"the regrasp of {op.output!r} has no hand-off steps")
            for s, step in enumerate(link.handoffs):
                [(giver, held)] = holder.pop(op.output)
                if held.label != step.giver.label:
                    raise PlanFileError(
                        f"hand-off {s} of {op.output!r}: the giver holds {held.label}, "
                        f"the plan gives with {step.giver.label}"
                    )
                taker = pool.take(step.taker.config, f"hand-off {s} of {op.output!r}")
                events.append(Pass(lid, s, op.output, giver, taker, step.giver, step.taker))
                if s == 0 and team_holds:
                    for robot in team:
                        pool.give_back(robot)
                pool.give_back(giver)
                holder[op.output] = [(taker, step.taker)]
    return Allocation(tuple(events), robot_of, pool.max_busy, robots)


def _bringers(plan: Plan, k: int, name: str, a: str, incoming) -> list[Member]:
    """The members bringing input `a` to operation k: one per holder variable, each the robot
    that holds that variable's grasp (a holder carries its grasp on from the former)."""
    members = []
    holders = []
    while Variable(k, a, len(holders)) in plan.values:
        holders.append(Variable(k, a, len(holders)))
    for v in holders:
        h = plan.values[v]
        found = [(r, held) for r, held in incoming if held.label == h.label]
        if not found:
            if len(incoming) == 1 and len(holders) == 1:
                raise PlanFileError(
                    f"{name!r}: the robot bringing {a!r} holds {incoming[0][1].label}, "
                    f"the plan has {h.label}"
                )
            raise InfeasibleError(
                f"{name!r}: holder {v.holder} of {a!r} grasps {h.label}, which none of its "
                f"robots holds ({', '.join(str(held.label) for _, held in incoming)}); a robot "
                "joining a held assembly is not scheduled yet"
            )
        members.append(Member(v, found[0][0], h))
    if len(members) < len(incoming):
        raise InfeasibleError(
            f"{name!r}: {len(incoming)} robots hold {a!r} but {len(members)} bring it; "
            "holders leaving a held assembly between operations are not scheduled yet"
        )
    return members


def _holders_too(task: Task, k: int, members: list[Member], keeper: int) -> tuple[int, ...]:
    """At the last operation (no link), the other holders of the keeper's input keep holding
    the finished assembly with it: the input needed them, the larger output does too."""
    kept = next(m for m in members if m.robot == keeper).variable.assembly
    return tuple(m.robot for m in members if m.variable.assembly == kept and m.robot != keeper)


def _kept_by_several(task, plan, k, members, own, pool, holder) -> list[Event]:
    """Assembly operation k whose output leaves with several links, one per holder of the
    latter (a transfer keeps a member's grasp; a holder swap at this site, Algorithm 2 for k
    holders, passes a member's grasp to a free robot while the others hold on): the assemble
    event and the swap's passes. The members that keep no grasp let go and leave."""
    op = task.sequence[k]
    keepers: list[tuple[int, Holding]] = []
    passes: list[tuple[int, LinkState]] = []
    for lid, link in own:
        if link.transfer:
            wanted = plan.values[Variable(link.latter, op.output, link.holder)].label
            why = f"holder {link.holder}'s transfer of {op.output!r} grasps {wanted}"
        elif link.swap and link.handoffs:
            wanted = link.handoffs[0].giver.label
            why = f"the holder swap of {op.output!r} gives with {wanted}"
            passes.append((lid, link))
            for step in link.handoffs:
                for label in (step.giver.label, *(h.label for h in step.leaving)):
                    held = [m for m in members if m.holding.label == label]
                    if held and all(r != held[0].robot for r, _ in keepers):
                        keepers.append((held[0].robot, held[0].holding))
        else:
            raise InfeasibleError(
                f"{op.name!r}: the regrasp of {op.output!r} for holder {link.holder} is "
                "neither a transfer nor a holder swap; such a regrasp is not scheduled yet"
            )
        found = [m for m in members if m.holding.label == wanted]
        if not found:
            held = ", ".join(str(m.holding.label) for m in members)
            raise PlanFileError(f"{why}, which no input of {op.name!r} holds ({held})")
        if all(r != found[0].robot for r, _ in keepers):
            keepers.append((found[0].robot, found[0].holding))
    robots = [r for r, _ in keepers]
    events: list[Event] = [Assemble(k, tuple(members), robots[0], False, tuple(robots[1:]))]
    for m in members:
        if m.robot not in robots:
            pool.give_back(m.robot)
    holding = list(keepers)
    for lid, link in passes:
        for s, step in enumerate(link.handoffs):
            at = next(
                (i for i, (_, held) in enumerate(holding) if held.label == step.giver.label), None
            )
            if at is None:
                raise PlanFileError(
                    f"swap step {s} of {op.output!r} gives with {step.giver.label}, "
                    "which no holder holds"
                )
            giver = holding[at][0]
            leaving = []
            for h in step.leaving:
                gone = [i for i, (_, held) in enumerate(holding) if held.label == h.label]
                if gone:
                    leaving.append(holding.pop(gone[0])[0])
            at = next(i for i, (r, _) in enumerate(holding) if r == giver)
            for robot in leaving:
                pool.give_back(robot)
            taker = pool.take(step.taker.config, f"swap step {s} of {op.output!r}")
            events.append(
                Pass(lid, s, op.output, giver, taker, step.giver, step.taker, True, tuple(leaving))
            )
            pool.give_back(giver)
            holding[at] = (taker, step.taker)
    if passes:
        latter = {link.latter for _, link in own}.pop()
        wanted = {plan.values[Variable(latter, op.output, link.holder)].label for _, link in own}
        spares = tuple(r for r, held in holding if held.label not in wanted)
        holding = [(r, held) for r, held in holding if held.label in wanted]
        for robot in spares:
            pool.give_back(robot)
        events[-1] = replace(events[-1], then_leaving=spares)
    holder[op.output] = holding
    return events


def busy_profile(allocation: Allocation) -> list[int]:
    """Robots busy (holding something) after every event, for checks and tests."""
    holding: set[int] = set()
    waiting: set[int] = set()
    out = []
    for e in allocation.events:
        if isinstance(e, Pick):
            holding.add(e.robot)
        elif isinstance(e, Assemble):
            team = {m.robot for m in e.members} - {e.keeper, *e.also_keep}
            if e.team_holds:
                waiting = team
            else:
                holding.difference_update(team)
        else:
            holding.add(e.taker)
            out.append(len(holding))
            holding.difference_update(waiting)
            waiting = set()
            holding.discard(e.giver)
        out.append(len(holding))
    return out
