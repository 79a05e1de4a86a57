"""The robots' event sequence: pick, assemble (bring, fasten, release, leave) and hand-off.

Grasps are approached along the TCP z axis from a pre-grasp pose (the grasped part is ignored
on that last segment) and left the same way. A robot bringing an input to an assembly operation
where others already wait comes in along the line between the assemblies' centres or from
above, or, when its place is deep in the structure (its chassis under the assembly), slides in
on a straight base line along the part's axes; when an input finds no way in, the inputs are
brought in another order (the state restored from a snapshot). Released robots retreat and
park (`parking`); one trapped behind another goes after the others have left.
"""

from __future__ import annotations

import numpy as np

from assembly_cell.cell.kinematics import TCP_OFFSET, world_T_tcp
from assembly_cell.cell.steps import Fasten, Give, Grip, Release
from assembly_cell.cell.world import joined_pairs
from assembly_cell.planners.scheduling.allocation import Assemble, Pass, Pick
from assembly_cell.planners.scheduling.carrying import carry_together
from assembly_cell.planners.scheduling.cascade import MoveCascade, toward
from assembly_cell.planners.scheduling.errors import (
    MotionPlanningError,
    exclude_key_handoff,
    exclude_key_variable,
)
from assembly_cell.planners.scheduling.nearby import NearbyPoses
from assembly_cell.planners.scheduling.parking import Parking
from assembly_cell.planners.scheduling.rebalance import same_branch_goal
from assembly_cell.planners.scheduling.state import CellState, HoldingTeam
from assembly_cell.scenarios.grasps import task_grasps
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Task

PRE_AWAY = (1.0, 0.5, 2.0)
"""Pre-insert offsets tried along the line from the placed assemblies' centre, as multiples
(1) of `insert_m`, in order."""
PRE_UP = (1.0, 0.5, 2.0, 3.0)
"""Pre-insert offsets tried straight up, as multiples (1) of `insert_m`, in order. A
pre-insert keeps its held parts `near_clearance_m` from everything standing: a plate that
slides down past an edge with a 1 mm gap, held only `insert_m` above its place, still stands
beside that edge, and the free move arriving there (the servos lagging, the held structure
bent) touches it (stairs-9's riser8 beside tread7); raised by its whole 0.15 m it is clear."""

HOLD_ON_M = 1e-6
"""A holder of a shared assembly stays when its TCP is this close (m) to the one needed."""
HOLD_ON_RAD = 1e-6
"""... and its orientation this close (rad)."""


class EventSequence:
    """Plans the moves and grip steps of the allocation's events into a `CellState`."""

    def __init__(self, task: Task, cascade: MoveCascade, nearby: NearbyPoses, parking: Parking):
        self.task = task
        self.cascade = cascade
        self.nearby = nearby
        self.parking = parking
        self.p = cascade.p
        self.pairs = joined_pairs(task.parts, task.goal) if len(task.parts) > 1 else ()

    def run(self, state: CellState, event: Pick | Assemble | Pass) -> None:
        """Plan one event of the allocation."""
        if isinstance(event, Pick):
            self.pick(state, event)
        elif isinstance(event, Assemble):
            self.assemble(state, event)
        else:
            self.handoff(state, event)

    # -- moves of the events ------------------------------------------------------------------

    def straight_tcp_move(self, state, robot, goal, name, *, ignore=(), exclude=None, check=True):
        """Move the TCP in a straight line to goal (base unchanged), checked unless `check`
        is False (the reverse of a checked approach); planned normally when not possible."""
        if not check:
            self.cascade.unchecked_tcp_move(state, robot, goal, name)
        elif not self.cascade.cartesian_move(state, robot, goal, name, ignore):
            goal = toward(state.q[robot], goal)
            self.parking.plan_move(
                state, robot, goal, name, ignore=ignore, exclude=exclude, fine=True
            )

    def approach(self, state, robot, q_goal, part, name, exclude) -> None:
        """Pre-grasp pose (planned), then straight along the TCP z to q_goal ignoring `part`.

        Without a pre-grasp pose the way to q_goal counts `part` like everything else: only
        the last `approach_m` along the TCP z may pass where the part is. (Planned ignoring
        it, grid-2x2's takers drove their palms into the plate they were to take, pushing the
        giver's wrist round by 24 degrees: the grasp seated 41 mm off.)"""
        pre = self.nearby.backed_off(state, robot, q_goal)
        if pre is None:
            self.straight_tcp_move(state, robot, q_goal, f"{name}: approach", exclude=exclude)
            return
        far = self.nearby.base_backed(state, robot, pre)
        if far is not None:
            self.parking.plan_move(state, robot, far, f"{name}: to pre-grasp", exclude=exclude)
            self.parking.plan_move(state, robot, pre, f"{name}: in", exclude=exclude, fine=True)
        else:
            self.parking.plan_move(state, robot, pre, f"{name}: to pre-grasp", exclude=exclude)
        self.straight_tcp_move(
            state, robot, q_goal, f"{name}: approach", ignore=(part,), exclude=exclude
        )

    def retreat(self, state, robot, released: str, name: str, exclude=None) -> None:
        """Back the gripper off the part it let go of (when the arm can, base unchanged); the
        part is where `back_out` later drives away from."""
        state.released_pose[robot] = state.part_poses()[released]
        back = self.nearby.backed_off(state, robot, state.q[robot], ignore=(released,))
        if back is not None:
            self.straight_tcp_move(
                state, robot, back, f"{name}: retreat", ignore=(released,), exclude=exclude
            )

    def retreat_and_park(self, state, robot, released: str, name: str, exclude=None) -> None:
        """Back the gripper off the part it let go of, then park (see `Parking.park`)."""
        self.retreat(state, robot, released, name, exclude)
        self.parking.park(state, robot, f"{name}: park", exclude)

    def leave(self, state: CellState, released, prefix: str, exclude_of) -> None:
        """Robots that let go at an assembly operation retreat, then park. One trapped behind
        another (it can neither tuck its arm nor drive out yet) goes after the others have left;
        if it still cannot, it waits in place like any robot without a way to a spot."""
        for robot, part in released:
            self.retreat(state, robot, part, f"{prefix}: robot {robot}", exclude_of[robot])
        pending = [robot for robot, _ in released]
        while pending:
            free = [
                r
                for r in pending
                if self.parking.back_out(state, r, f"{prefix}: robot {r}: back out")
            ]
            for r in free:
                self.parking.park(state, r, f"{prefix}: robot {r}: park", exclude_of[r])
            pending = [r for r in pending if r not in free]
            if not free:
                break
        for r in pending:
            self.parking.park(state, r, f"{prefix}: robot {r}: park", exclude_of[r])

    def slide_in(self, state: CellState, robot: int, goal: np.ndarray, name, exclude) -> bool:
        """Bring a carrying robot to an operation configuration deep in the structure (its
        chassis under the assembly): to the end of the straight way out of the goal (see
        `Parking.way_out`: out where it is `clearance_m` clear of everything), then straight in
        along it. False (and no move) when the goal is roomy itself or has no straight way
        out."""
        watch = self.cascade.watch()
        if self.nearby.roomy(state, robot, goal):
            return False
        near = world_T_tcp(goal) @ state.held[robot][state.grip[robot]]
        path = self.parking.way_out(
            state, robot, goal, near, lambda g: self.nearby.roomy(state, robot, g)
        )
        if path is None or len(path) < 2:
            return False
        checks = watch.checks()
        self.parking.plan_move(state, robot, path[-1], f"{name} (to the way in)", exclude=exclude)
        inward = path[::-1].copy()
        inward[:, 2] += state.q[robot][2] - inward[0, 2]
        self.cascade.add_move(
            state, robot, inward, f"{name} (slide in)", "slide", watch.elapsed(), checks
        )
        return True

    # -- events -------------------------------------------------------------------------------

    def pick(self, state: CellState, e: Pick) -> None:
        """Approach and grasp the part, then lift it off the floor."""
        op = self.task.sequence[e.op]
        part = e.holding.label.part
        exclude = exclude_key_variable(e.variable, e.holding.config)
        who = f"{op.name}: robot {e.robot}"
        self.approach(state, e.robot, e.holding.config, part, who, exclude)
        grasp = task_grasps(self.task, part)[e.holding.label.grasp]
        gripper_T_part = Pose((0.0, 0.0, TCP_OFFSET)) @ grasp.part_T_tcp.inverse()
        state.steps.append(
            Grip(e.robot, part, f"{op.name}: robot {e.robot} grasps {part}", gripper_T_part)
        )
        state.take(e.robot, part, {part: state.resting[part]})
        name = f"{op.name}: robot {e.robot} lifts {part}"
        watch = self.cascade.watch()
        path = self.nearby.lift_path(state, e.robot, e.holding.config)
        if path is not None:
            self.cascade.add_timed(state, e.robot, path, name, "cartesian", watch)
            return
        lift = self.nearby.lift_pose(state, e.robot, e.holding.config)
        if lift is None:
            raise MotionPlanningError(
                f"no way to lift {part!r} off the floor from {op.name!r}'s configuration",
                f"{op.name}: robot {e.robot} lifts {part}",
                exclude,
            )
        if np.allclose(lift[:3], e.holding.config[:3]):
            self.straight_tcp_move(state, e.robot, lift, name, check=False)
        else:
            self.cascade.scripted_move(state, e.robot, lift, name)

    def assemble(self, state: CellState, e: Assemble) -> None:
        """Bring every input (largest first), fasten, release all but the keeper, leave.

        With `e.team_holds` (a hand-off at the operation's site follows) the team keeps
        holding until the first taker has the output; `handoff` then releases them.

        Each input is planned with those before it standing at their places; when one finds
        no path (an earlier robot's arm reaches over its place, say), its moves and those
        after it are undone and it is brought one place earlier, up to `reorders` times; then
        the first order's failure is raised."""
        op = self.task.sequence[e.op]
        order = sorted(e.members, key=lambda m: -len(self.task.assembly_parts(m.variable.assembly)))
        snap = state.snapshot()
        first = None
        for attempt in range(self.p.reorders + 1):
            try:
                self._bring(state, op, order)
                break
            except MotionPlanningError as exc:
                first = first or exc
                failed = next(
                    (i for i, m in enumerate(order) if f"robot {m.robot} " in exc.move), 0
                )
                if attempt == self.p.reorders or failed == 0:
                    raise first from None
                state.restore(snap)
                order.insert(failed - 1, order.pop(failed))
        self._release_and_leave(state, op, e, order)

    def _bring(self, state: CellState, op, order) -> None:
        """Every member of `order` brings its input to the operation, in that order."""
        placed: list[np.ndarray] = []
        shared = {m.variable.assembly for m in order if m.variable.holder > 0}
        carried = set()
        for m in order:
            name = f"{op.name}: robot {m.robot} brings {m.variable.assembly}"
            exclude = exclude_key_variable(m.variable, m.holding.config)
            parts = self.task.assembly_parts(m.variable.assembly)
            if m.variable.assembly in shared:
                if m.variable.assembly not in carried:
                    holders = [o for o in order if o.variable.assembly == m.variable.assembly]
                    robots = ", ".join(str(o.robot) for o in holders)
                    carry_together(
                        self.task,
                        self.cascade.checker,
                        state,
                        op,
                        m.variable.assembly,
                        [o.robot for o in holders],
                        [o.holding.config for o in holders],
                        f"{op.name}: robots {robots} carry {m.variable.assembly}",
                        self.p.settle_s,
                        exclude,
                    )
                    carried.add(m.variable.assembly)
                self._holds_on(state, m, name)
                placed.extend(self.task.world_T_part(op, p).pos for p in parts)
                continue
            centre = np.mean([self.task.world_T_part(op, p).pos for p in parts], axis=0)
            pre = None
            if placed:
                away = centre - np.mean(placed, axis=0)
                norm = float(np.linalg.norm(away))
                if norm > 1e-6:
                    shifts = [Pose(away / norm * self.p.insert_m * f) for f in PRE_AWAY]
                    shifts += [Pose((0.0, 0.0, self.p.insert_m * f)) for f in PRE_UP]
                    pre = self.nearby.clear_pose(
                        state,
                        m.robot,
                        m.holding.config,
                        [(lambda t, o=o: o @ t) for o in shifts],
                        room=self.p.near_clearance_m,
                    )
            goal = m.holding.config
            if not placed and m.robot in state.held:
                team = [o.holding.config for o in order if o is not m]
                kept = same_branch_goal(
                    self.task,
                    self.cascade.checker,
                    op,
                    m.variable.assembly,
                    state.grip[m.robot],
                    state.q[m.robot],
                    goal,
                    team,
                )
                goal = goal if kept is None else kept
            if pre is not None:
                self.parking.plan_move(state, m.robot, pre, f"{name} (pre-insert)", exclude=exclude)
                self.straight_tcp_move(state, m.robot, goal, f"{name} (insert)", exclude=exclude)
            elif placed and self.slide_in(state, m.robot, goal, name, exclude):
                pass
            elif placed and (raised := self.nearby.raised_pose(state, m.robot, goal)) is not None:
                self.parking.plan_move(state, m.robot, raised, f"{name} (above)", exclude=exclude)
                self.parking.plan_move(
                    state, m.robot, goal, f"{name} (lower)", exclude=exclude, fine=True
                )
            else:
                try:
                    self.parking.plan_move(state, m.robot, goal, name, exclude=exclude)
                except MotionPlanningError:
                    if not (m.robot in state.held and self._in_place(state, m.robot, goal)):
                        raise
            placed.extend(self.task.world_T_part(op, p).pos for p in parts)

    @staticmethod
    def _in_place(state: CellState, robot: int, goal) -> bool:
        """Whether the robot's gripper already is where `goal` (8-vector) puts it: what it
        holds is at its place (a structure taken over where it was built, the next operation
        at the same pose). A giver or the first input's robot there stays when its move to the
        planned configuration (the same TCP at another base, carrying the structure away and
        back) finds no path."""
        dp, da = world_T_tcp(state.q[robot]).distance(world_T_tcp(goal))
        return dp <= HOLD_ON_M and da <= HOLD_ON_RAD

    @staticmethod
    def _holds_on(state: CellState, m, name: str) -> None:
        """A holder of an input that several robots hold stays where it is: its grasp is the
        one it held at the former operation, and the assembly is at this operation's pose
        (where it was built, or carried there by its holders, `carry_together`). A gripper
        elsewhere is refused: the carry did not bring it to the grasp the operation needs."""
        now, goal = world_T_tcp(state.q[m.robot]), world_T_tcp(m.holding.config)
        dp, da = now.distance(goal)
        if dp > HOLD_ON_M or da > HOLD_ON_RAD:
            raise MotionPlanningError(
                f"robot {m.robot} holds {m.variable.assembly!r} with others, {dp * 1000:.1f} mm "
                "from where the operation needs its gripper: its grasp there differs from the "
                "one it holds",
                name,
                None,
            )

    def _release_and_leave(self, state: CellState, op, e: Assemble, order) -> None:
        """Fasten the new joints; the keeper takes the output, the team lets go and leaves
        (or keeps holding, see `assemble`)."""
        groups = [set(self.task.assembly_parts(a)) for a in op.inputs]
        new = tuple(
            (a, b)
            for a, b in self.pairs
            if any(a in g for g in groups)
            and not any(a in g and b in g for g in groups)
            and any(b in g for g in groups)
        )
        state.steps.append(Fasten(new, f"{op.name}: fasten {len(new)} joints"))
        output_poses = state.part_poses()
        output_parts = {p: output_poses[p] for p in self.task.assembly_parts(op.output)}
        grip = state.grip[e.keeper]
        team = tuple(m.robot for m in order if m.robot not in (e.keeper, *e.also_keep))
        state.take(e.keeper, grip, output_parts)
        for robot in e.also_keep:
            state.share(robot, state.grip[robot], output_parts)
        exclude_of = {m.robot: exclude_key_variable(m.variable, m.holding.config) for m in order}
        if team and e.team_holds:
            state.holding_team = HoldingTeam(op.name, team, exclude_of)
            return
        self._team_leaves(state, op.name, team, exclude_of)

    def _team_leaves(self, state: CellState, prefix: str, team, exclude_of) -> None:
        """The team robots let go of the output, retreat and park."""
        released = []
        for robot in team:
            part = state.let_go(robot)
            state.steps.append(Release(robot, part, f"{prefix}: robot {robot} releases {part}"))
            released.append((robot, part))
        self.leave(state, released, prefix, exclude_of)

    def handoff(self, state: CellState, e: Pass) -> None:
        """Giver to the hand-off pose (it stays when that move finds no path but its gripper
        already is there, as at a hand-off where the output was built, the team still holding
        it: stairs-16's stairs8), taker approaches and grasps, the giver lets go and leaves;
        the taker waits aside unless the next operation needs the assembly where it is (and a
        team still holding the output lets go first)."""
        name = f"hand-off {e.step} of {e.assembly}"
        giver_exclude = exclude_key_handoff(e.assembly, e.giver_holding.config)
        taker_exclude = exclude_key_handoff(e.assembly, e.taker_holding.config)
        if e.swap:
            self._swap(state, e, name, giver_exclude, taker_exclude)
            return
        try:
            self.parking.plan_move(
                state,
                e.giver,
                e.giver_holding.config,
                f"{name}: giver robot {e.giver} to the hand-off pose",
                exclude=giver_exclude,
            )
        except MotionPlanningError:
            if not self._in_place(state, e.giver, e.giver_holding.config):
                raise
        given = self._give(state, e, name, taker_exclude, state.take, "robots swap")
        if state.holding_team is not None:
            team = state.holding_team
            state.holding_team = None
            self._team_leaves(state, team.prefix, team.robots, team.exclude_of)
        giver = f"{name}: giver robot {e.giver}"
        self.retreat_and_park(state, e.giver, given, giver, giver_exclude)
        if not self._needed_here(state, e.assembly):
            self.parking.park(
                state, e.taker, f"{name}: taker robot {e.taker} waits aside", taker_exclude
            )

    def _give(self, state: CellState, e: Pass, name: str, taker_exclude, take, what: str):
        """The taker approaches and grasps, the giver lets go (one Give step named `what`):
        `take` is state.take (the taker alone holds the assembly) or state.share (with the
        holders that stay). Returns what the giver held."""
        part = e.taker_holding.label.part
        self.approach(
            state,
            e.taker,
            e.taker_holding.config,
            part,
            f"{name}: taker robot {e.taker}",
            taker_exclude,
        )
        given = state.grip[e.giver]
        poses = state.part_poses()
        parts = {p: poses[p] for p in self.task.assembly_parts(e.assembly)}
        state.let_go(e.giver)
        take(e.taker, part, parts)
        tcp_T_part = world_T_tcp(e.taker_holding.config).inverse() @ parts[part]
        gripper_T_part = Pose((0.0, 0.0, TCP_OFFSET)) @ tcp_T_part
        state.steps.append(Give(e.giver, given, e.taker, part, f"{name}: {what}", gripper_T_part))
        return given

    def _needed_here(self, state: CellState, assembly: str) -> bool:
        """Whether the operation that uses `assembly` next needs it where it is now (a
        hand-off where it was built, the next operation at the same pose): its taker then
        keeps holding it there instead of carrying it aside and back (stairs-16's stairs11
        found no way back)."""
        ref = self.task.assembly_parts(assembly)[0]
        here = state.part_poses()[ref]
        for op in self.task.sequence:
            if assembly in op.inputs and not op.initial:
                dp, da = here.distance(self.task.world_T_part(op, ref))
                return dp <= HOLD_ON_M and da <= HOLD_ON_RAD
        return False

    def _swap(self, state: CellState, e: Pass, name: str, giver_exclude, taker_exclude) -> None:
        """A holder swap step where the assembly is (Algorithm 2 for k holders): the taker
        approaches and grasps while every holder keeps holding, the giver lets go, retreats
        and parks; the taker stays, a holder now. The `leaving` holders let go and leave
        first, one at a time; after the swap's last step, so do the spares that held in
        between (`then_leaving`)."""
        for robot in e.leaving:
            released = state.let_go(robot)
            state.steps.append(Release(robot, released, f"{name}: robot {robot} lets go"))
            self.retreat_and_park(state, robot, released, f"{name}: robot {robot}")
        given = self._give(state, e, name, taker_exclude, state.share, "holders swap")
        giver = f"{name}: giver robot {e.giver}"
        self.retreat_and_park(state, e.giver, given, giver, giver_exclude)
        for robot in e.then_leaving:
            released = state.let_go(robot)
            state.steps.append(Release(robot, released, f"{name}: robot {robot} lets go"))
            self.retreat_and_park(state, robot, released, f"{name}: robot {robot}")
