"""Physics execution of a schedule: position-controlled robots, magnet welds, what happened.

`execute_schedule` resets the world (parts at their initial poses, robots at the schedule's
start, every weld off) and steps MuJoCo through the schedule: a moving robot's actuators track
`path.sample(t)`; a grasp closes the fingers (the real gripper's force, which may centre a free
part along the closing axis) and then switches the gripper-part weld on at the pose the part
has between the closed fingers, so an approach that was off stays off; a fasten switches a goal
joint's part-part weld on once the two parts are within tolerance of their goal relative pose
(the misalignment just before is recorded); a release switches the weld off and opens the
fingers. The arm is only as strong as the real one: the model clamps every arm joint's total
actuator torque (servo, feed-forward and gravity compensation) at the URDF efforts, and the
weight of what a robot holds is fed forward through the holder's own feed-forward actuators
(clamped too), so an overloaded arm sags. While stepping it records robot-robot contacts
(physics steps with any contact between geoms of two different robots), dropped parts (a part
that was picked up, is not in a weld group that some gripper holds, and fell more than `drop_m`
or touched the floor) and each arm joint's peak torque as a fraction of its effort. The first
step that cannot be carried out stops the run with its reason.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import replace

import mujoco
import numpy as np

from assembly_cell.cell.carry_watch import CarryRecord, CarryWatch, carried_group
from assembly_cell.cell.correction import GripperIK, shifted
from assembly_cell.cell.corrective_moves import CorrectiveMoves
from assembly_cell.cell.load_shares import share_wrenches
from assembly_cell.cell.noise import perturb_parts
from assembly_cell.cell.records import ExecutionParams as ExecutionParams
from assembly_cell.cell.records import ExecutionRecord as ExecutionRecord
from assembly_cell.cell.steps import Fasten, Give, Grip, Move, Parallel, Release, Schedule, Step
from assembly_cell.cell.success import weld_groups
from assembly_cell.cell.world import (
    CONFIG_DIM,
    FINGER_OPEN,
    World,
    activate_magnet,
    deactivate_magnet,
    part_pose,
    set_part_pose,
    set_robot_configuration,
)
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.progress import Phase

FrameCallback = Callable[[World], None]
FINAL_SETTLE_S = 0.5
LOG = logging.getLogger("assembly_cell.cell")
"""Simulated time (s) the cell settles after the last step, before the verdict."""


def _leads(m: mujoco.MjModel, robot) -> list[tuple[float, np.ndarray]]:
    """Per-joint command lead (kv + b) / kp (the servo's velocity gain plus the joint's own
    damping, over the position gain): a position servo tracking a ramp lags by exactly that
    time, so commanding the path that far ahead makes the joint follow the path itself rather
    than cut its corners."""
    ids = np.asarray(robot.actuator_ids[:CONFIG_DIM])
    dofs = np.asarray(robot.dof_adr[:CONFIG_DIM])
    kv = -m.actuator_biasprm[ids, 2]
    lead = np.round((kv + m.dof_damping[dofs]) / m.actuator_gainprm[ids, 0], 4)
    return [(float(v), np.flatnonzero(lead == v)) for v in np.unique(lead)]


class StepFailure(Exception):
    """A schedule step that physics could not carry out (internal to this module)."""


class _Runner(CorrectiveMoves):
    def __init__(self, world: World, params: ExecutionParams, frame: FrameCallback | None):
        self.w, self.m, self.d = world, world.model, world.data
        self.p = params
        self.frame = frame
        self.steps = 0
        self.contact_steps = 0
        self.contact_names: set[tuple[str, str]] = set()
        self.contact_steps_by_step: dict[int, int] = {}
        self.current = -1
        self.phase: Phase | None = None  # the "physics" progress phase, told the sim time
        m = self.m
        self.robot_of_geom = np.full(m.ngeom, -1)
        for i, r in enumerate(world.robots):
            self.robot_of_geom[np.asarray(r.geom_ids)] = i
        self.part_of_geom = np.full(m.ngeom, -1)
        for k, p in enumerate(world.parts):
            self.part_of_geom[np.asarray(p.geom_ids)] = k
        self.is_floor = np.zeros(m.ngeom, bool)
        self.is_floor[np.asarray(world.floor_geom_ids, dtype=int)] = True
        self.names = world.part_names
        self.picked = np.zeros(len(world.parts), bool)
        self.dropped: list[str] = []
        self.ref_z = np.zeros(len(world.parts))
        self.part_qadr = np.array([p.qpos_adr for p in world.parts], dtype=int)
        self.joint_of_pair = {}
        for k, (a, b) in enumerate(world.joint_pairs):
            eq = int(world.joint_weld_ids[k])
            self.joint_of_pair[frozenset((self.names[a], self.names[b]))] = eq
        self.max_steps = int(params.max_sim_s / m.opt.timestep)
        self.part_body = np.array([p.body_id for p in world.parts], dtype=int)
        self.mass = m.body_mass[self.part_body].copy()
        self.weight = -m.opt.gravity * self.mass[:, None]
        self.payload: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        self.shared: list[tuple[tuple[int, ...], np.ndarray, np.ndarray, np.ndarray]] = []
        self.gripper = [r.arm_link_5 for r in world.robots]
        self.tcp = np.array([r.tcp_site for r in world.robots], dtype=int)
        self.held = np.zeros(len(world.parts), bool)
        self.d.qfrc_applied[:] = 0.0
        self.arm_dofs = np.array([r.dof_adr[3:CONFIG_DIM] for r in world.robots], dtype=int)
        self.servo_ids = np.array([r.actuator_ids[3:CONFIG_DIM] for r in world.robots], dtype=int)
        self.ff_ids = np.array([r.feedforward_ids for r in world.robots], dtype=int)
        joints = np.array([r.dof_adr[3:CONFIG_DIM] for r in world.robots], dtype=int)
        self.effort = np.abs(m.jnt_actfrcrange[m.dof_jntid[joints], 1])
        self.peak = np.zeros(self.effort.shape)
        self.peak_demand = np.zeros(self.effort.shape)
        self.applied = np.zeros(self.effort.shape)
        self.demand = np.zeros(self.effort.shape)
        self.watch: CarryWatch | None = None
        self.carries: list[CarryRecord] = []
        self.gripped_early: list[Grip] = []
        self.jacp = np.zeros((3, m.nv))
        self.jacr = np.zeros((3, m.nv))
        self.fasten_errors: list[tuple[str, str, float, float]] = []
        self.grasp_errors: list[tuple[int, str, float, float]] = []
        self.planned_grasp: dict[int, tuple[str, Pose]] = {}
        self.corrections: list[tuple[int, str, float]] = []
        self.offset: dict[int, np.ndarray] = {}
        self.aim: dict[int, tuple[str, str]] = {}
        self._last: dict[int, np.ndarray] = {}
        self.steps_list: tuple[Step, ...] = ()
        self.ik = GripperIK(world) if params.correct else None
        self.rng = np.random.default_rng(params.noise_seed)
        self.base_rng = np.random.default_rng([params.noise_seed, 2])
        self.base_sense_rng = np.random.default_rng([params.noise_seed, 3])
        self.base_error: dict[int, np.ndarray] = {}
        self.base_seen: dict[int, np.ndarray] = {}
        self.base_believed: dict[int, np.ndarray] = {}
        self.d.ctrl[self.ff_ids.ravel()] = 0.0
        self.leads = _leads(m, world.robots[0]) if params.feedforward else [(0.0, slice(None))]

    # -- stepping ---------------------------------------------------------------------------

    def advance(self, duration: float, tracks: list[tuple[int, object]] = ()) -> None:
        """Step for `duration` s; each (robot, path) in `tracks` commands path.sample(t)."""
        m, d = self.m, self.d
        dt = m.opt.timestep
        n = max(1, math.ceil(duration / dt - 1e-9))
        acts = [
            (np.asarray(self.w.robots[i].actuator_ids[:CONFIG_DIM]), path, self._commands(path, n))
            for i, path in tracks
        ]
        for k in range(n):
            if self.steps >= self.max_steps:
                raise StepFailure(f"physics time budget of {self.p.max_sim_s:g} s used up")
            t = (k + 1) * dt
            for ids, path, commands in acts:
                if commands is not None:
                    d.ctrl[ids] = commands[k]
                    continue
                for lead, joints in self.leads:
                    d.ctrl[ids[joints]] = path.sample(t + lead)[joints]
            if self.payload or self.shared:
                self._compensate_payload()
            mujoco.mj_step(m, d)
            self.steps += 1
            self._efforts()
            if self.watch is not None:
                self.watch.sample()
            self._contacts()
            if self.steps % self.p.check_every == 0:
                self._check_drops()
                if self.phase is not None:
                    self.phase.update(round(d.time, 1))
            if self.frame is not None and self.steps % self.p.frame_every == 0:
                self.frame(self.w)

    def _commands(self, path, n: int) -> np.ndarray | None:
        """The actuator commands of the next n physics steps (n x 8) for a path given by
        waypoints at times (`times`, `configs`, linear in between, as planners.motion's
        TimedPath): what `path.sample(t + lead)` gives, computed at once; None for any other
        trajectory (sampled step by step)."""
        times, configs = getattr(path, "times", None), getattr(path, "configs", None)
        if times is None or configs is None:
            return None
        times, configs = np.asarray(times, dtype=float), np.asarray(configs, dtype=float)
        if times.ndim != 1 or configs.shape != (times.size, CONFIG_DIM):
            return None
        t = np.arange(1, n + 1) * self.m.opt.timestep
        out = np.empty((n, CONFIG_DIM))
        for lead, joints in self.leads:
            for j in np.arange(CONFIG_DIM)[joints]:
                out[:, j] = np.interp(t + lead, times, configs[:, j])
        return out

    def _update_payload(self) -> None:
        """Who carries what: each weld group held by grippers, its weight shared by its holders.

        The arm controllers feed the weight of what they carry forward (payload gravity
        compensation, as industrial arm controllers do once the payload is known); the model's
        actuator gravity compensation covers only the robots' own links. Both go through the
        joints' actuators, so both count against the efforts.
        """
        w, d = self.w, self.d
        holders: dict[str, list[int]] = {}
        for i in range(len(w.robots)):
            for k, name in enumerate(self.names):
                if d.eq_active[int(w.magnet_ids[i, k])]:
                    holders.setdefault(name, []).append(i)
        welds = [
            (self.names[a], self.names[b])
            for (a, b), eq in zip(w.joint_pairs, w.joint_weld_ids, strict=True)
            if d.eq_active[eq]
        ]
        index = {n: k for k, n in enumerate(self.names)}
        payload, shared = [], []
        for group in weld_groups(self.names, welds):
            robots = sorted({i for n in group for i in holders.get(n, ())})
            members = np.array(sorted(index[n] for n in group), dtype=int)
            mass = self.mass[members]
            weight = self.weight[members].sum(axis=0)
            if len(robots) == 1:
                payload.append((robots[0], self.part_body[members], mass / mass.sum(), weight))
            elif robots:
                shared.append((tuple(robots), self.part_body[members], mass / mass.sum(), weight))
        self.payload = payload
        self.shared = shared
        d.ctrl[self.ff_ids.ravel()] = 0.0
        self.held = self._held_parts()

    def _compensate_payload(self) -> None:
        """Feed-forward commands holding each carried group's weight: J^T f of the holder's
        gripper at the group's centre of mass (a point Jacobian is affine in the point, so the
        sum over the members' centres equals the total weight at their centre of mass), on the
        holder's five arm joints only, clamped by the actuators' control range and, with the
        servo and the links' gravity compensation, by the joints' efforts. A group held by
        several robots is shared by the minimum-norm distribution (cell.load_shares, what the
        grasp planners check): holder i feeds J^T (f_i, m_i) at its TCP forward."""
        d, m = self.d, self.m
        commands = np.zeros(self.ff_ids.shape)
        for i, bodies, fractions, share in self.payload:
            com = fractions @ d.xipos[bodies]
            mujoco.mj_jac(m, d, self.jacp, None, com, self.gripper[i])
            commands[i] += self.jacp[:, self.arm_dofs[i]].T @ share
        for robots, bodies, fractions, weight in self.shared:
            com = fractions @ d.xipos[bodies]
            points = d.site_xpos[self.tcp[list(robots)]]
            forces, moments = share_wrenches(points, com, float(np.linalg.norm(weight)))
            for i, point, f, mo in zip(robots, points, forces, moments, strict=True):
                mujoco.mj_jac(m, d, self.jacp, self.jacr, point, self.gripper[i])
                dofs = self.arm_dofs[i]
                commands[i] += self.jacp[:, dofs].T @ f + self.jacr[:, dofs].T @ mo
        d.ctrl[self.ff_ids.ravel()] = commands.ravel()

    def _efforts(self) -> None:
        """Peak total torque of every arm joint (as applied, and as demanded before the
        joints' clamp) as a fraction of its effort."""
        d = self.d
        applied = np.abs(d.qfrc_actuator[self.arm_dofs]) / self.effort
        demand = d.actuator_force[self.servo_ids] + d.actuator_force[self.ff_ids]
        demand = np.abs(demand + d.qfrc_gravcomp[self.arm_dofs]) / self.effort
        np.maximum(self.peak, applied, out=self.peak)
        np.maximum(self.peak_demand, demand, out=self.peak_demand)
        self.applied, self.demand = applied, demand

    def _contacts(self) -> None:
        d = self.d
        if d.ncon == 0:
            return
        geoms = d.contact.geom[: d.ncon]
        robots = self.robot_of_geom[geoms]
        ra, rb = robots[:, 0], robots[:, 1]
        hit = (ra != rb) & (ra >= 0) & (rb >= 0)
        if hit.any():
            self.contact_steps += 1
            by = self.contact_steps_by_step
            by[self.current] = by.get(self.current, 0) + 1
            if len(self.contact_names) < 20:
                for g1, g2 in geoms[hit]:
                    self.contact_names.add((self.m.geom(int(g1)).name, self.m.geom(int(g2)).name))

    def _held_parts(self) -> np.ndarray:
        """Parts in a weld group that some gripper weld holds."""
        w, d = self.w, self.d
        held = np.zeros(len(w.parts), bool)
        if w.magnet_ids.size:
            held |= d.eq_active[w.magnet_ids].astype(bool).any(axis=0)
        welds = [
            (self.names[a], self.names[b])
            for (a, b), eq in zip(w.joint_pairs, w.joint_weld_ids, strict=True)
            if d.eq_active[eq]
        ]
        if welds and held.any():
            index = {n: k for k, n in enumerate(self.names)}
            for group in weld_groups(self.names, welds):
                members = [index[n] for n in group]
                if held[members].any():
                    held[members] = True
        return held

    def _check_drops(self) -> None:
        if not self.picked.any():
            return
        d = self.d
        z = d.qpos[self.part_qadr + 2]
        held = self.held
        self.ref_z[held] = z[held]
        on_floor = np.zeros(len(self.names), bool)
        if d.ncon:
            geoms = d.contact.geom[: d.ncon]
            pa, pb = self.part_of_geom[geoms[:, 0]], self.part_of_geom[geoms[:, 1]]
            fa, fb = self.is_floor[geoms[:, 0]], self.is_floor[geoms[:, 1]]
            on_floor[pa[(pa >= 0) & fb]] = True
            on_floor[pb[(pb >= 0) & fa]] = True
        fell = self.picked & ~held & ((z < self.ref_z - self.p.drop_m) | on_floor)
        for k in np.flatnonzero(fell):
            if self.names[k] not in self.dropped:
                self.dropped.append(self.names[k])

    # -- steps ------------------------------------------------------------------------------

    def _fingers(self, robot: int, opening: float) -> None:
        self.d.ctrl[self.w.robots[robot].actuator_ids[CONFIG_DIM:]] = opening

    def _index(self, part: str) -> int:
        try:
            return self.names.index(part)
        except ValueError:
            raise StepFailure(f"unknown part {part!r}; parts are {', '.join(self.names)}") from None

    def _robot(self, robot: int) -> None:
        if robot >= len(self.w.robots):
            raise StepFailure(f"unknown robot {robot}; robots are 0..{len(self.w.robots) - 1}")

    def grasp(self, robot: int, part: str, gripper_T_part: Pose | None = None) -> None:
        """Close the fingers for `grip_s`, then weld the part where it is between them; the
        error against the planned grasp (`gripper_T_part`, if given) is recorded."""
        self.grasp_together([(robot, part, gripper_T_part)])

    def grasp_together(self, grips) -> None:
        """`grasp` for several (robot, part, planned grasp) at once: every gripper closes in
        the same `grip_s`, then every weld turns on. Robots that take one assembly together
        must: the first to weld alone would feed the whole weight forward through its own
        arm while the others' fingers still close."""
        for robot, part, _ in grips:
            self._robot(robot)
            self._index(part)
            self._fingers(robot, 0.0)
        self.advance(self.p.grip_s)
        for robot, part, gripper_T_part in grips:
            k = self._index(part)
            self.picked[k] = True
            self.ref_z[k] = self.d.qpos[self.part_qadr[k] + 2]
            eq = activate_magnet(self.w, robot, part)
            if gripper_T_part is not None:
                self.planned_grasp[robot] = (part, gripper_T_part)
                seated = Pose(self.m.eq_data[eq, 3:6], self.m.eq_data[eq, 6:10])
                dp, da = seated.distance(gripper_T_part)
                self.grasp_errors.append((robot, part, float(dp), math.degrees(float(da))))
        self._update_payload()

    def _grips_together(self, step: Grip) -> list[Grip]:
        """The grip and the Grip steps right after it that take the same weld group (the
        same part or parts welded to it) with other robots: the holders of one assembly,
        which close together."""
        welds = [
            (self.names[a], self.names[b])
            for (a, b), eq in zip(self.w.joint_pairs, self.w.joint_weld_ids, strict=True)
            if self.d.eq_active[eq]
        ]
        group = next((g for g in weld_groups(self.names, welds) if step.part in g), {step.part})
        grips = [step]
        for later in self.steps_list[self.current + 1 :]:
            if not isinstance(later, Grip) or later.part not in group:
                break
            if later.robot in {g.robot for g in grips}:
                break
            grips.append(later)
        return grips

    def release(self, robot: int, part: str) -> None:
        self._robot(robot)
        k = self._index(part)
        eq = int(self.w.magnet_ids[robot, k])
        if not self.d.eq_active[eq]:
            raise StepFailure(f"robot {robot} does not hold {part!r}")
        deactivate_magnet(self.w, robot, part)
        self.planned_grasp.pop(robot, None)
        self._fingers(robot, FINGER_OPEN)
        self._update_payload()

    def fasten(self, pairs) -> None:
        failures = []
        for a, b in pairs:
            eq = self.joint_of_pair.get(frozenset((self._names(a), self._names(b))))
            if eq is None:
                raise StepFailure(f"parts {a!r} and {b!r} have no goal joint")
            b1, b2 = int(self.m.eq_obj1id[eq]), int(self.m.eq_obj2id[eq])
            world_T_1 = Pose(self.d.xpos[b1], self.d.xquat[b1])
            world_T_2 = Pose(self.d.xpos[b2], self.d.xquat[b2])
            relpose = Pose(self.m.eq_data[eq, 3:6], self.m.eq_data[eq, 6:10])
            dp, da = (world_T_1.inverse() @ world_T_2).distance(relpose)
            self.fasten_errors.append((a, b, float(dp), math.degrees(float(da))))
            if dp <= self.p.fasten_position_m and math.degrees(da) <= self.p.fasten_angle_deg:
                self.d.eq_active[eq] = 1
                self._update_payload()
            else:
                failures.append(f"{a}-{b} {dp * 1000:.1f} mm {math.degrees(da):.2f} deg off")
        if failures:
            raise StepFailure("joints out of tolerance: " + "; ".join(failures))

    def _kept(self, move: Move) -> Move:
        """A carrying holder's move with the offset its last correction left kept throughout:
        the holders of one assembly must move as one, so none blends its own correction out
        while the others hold on to theirs."""
        start = self.offset.get(move.robot)
        if start is None or move.path.duration <= 0:
            return move
        path = shifted(move.path, start, start)
        return move if path is None else replace(move, path=path)

    def _names(self, part: str) -> str:
        self._index(part)
        return part

    # -- correction from sensed poses ---------------------------------------------------------

    def run(self, step: Step, upcoming: Step | None = None) -> None:
        if isinstance(step, Move):
            self._robot(step.robot)
            step = self._corrected(step, upcoming)
            tracks = [(step.robot, self._tracked(step.robot, step.path))]
            self.advance(step.path.duration + step.settle_s, tracks)
            self._moved((step,))
        elif isinstance(step, Parallel):
            for mv in step.moves:
                self._robot(mv.robot)
            carried = carried_group(self, step.robots)
            holders = carried[0] if carried is not None else ()
            later = sorted(step.moves, key=lambda mv: "(pre-insert)" in mv.name)
            corrected = {
                id(mv): self._kept(mv) if mv.robot in holders else self._corrected(mv, upcoming)
                for mv in later
            }
            moves = [corrected[id(mv)] for mv in step.moves]
            span = max(mv.path.duration + mv.settle_s for mv in moves)
            self.watch = CarryWatch.start(self, moves)
            try:
                self.advance(span, [(mv.robot, self._tracked(mv.robot, mv.path)) for mv in moves])
            finally:
                if self.watch is not None:
                    self.carries.append(self.watch.record(self.current))
                self.watch = None
            self._moved(moves)
        elif isinstance(step, Grip):
            if step in self.gripped_early:
                self.gripped_early.remove(step)
            else:
                grips = self._grips_together(step) if self.steps_list else [step]
                self.gripped_early += grips[1:]
                self.grasp_together([(g.robot, g.part, g.gripper_T_part) for g in grips])
        elif isinstance(step, Release):
            self.release(step.robot, step.part)
            self.advance(self.p.grip_s)
        elif isinstance(step, Fasten):
            mujoco.mj_kinematics(self.m, self.d)
            self.fasten(step.pairs)
            self.advance(self.p.grip_s)
        elif isinstance(step, Give):
            self.grasp(step.taker, step.taker_part, step.gripper_T_part)
            self.release(step.giver, step.giver_part)
            self.advance(self.p.grip_s)
        else:
            raise StepFailure(f"unknown step type {type(step).__name__}")


def reset_world(world: World, initial: np.ndarray) -> None:
    """Parts at their initial poses at rest, robots at `initial` with fingers open, welds off."""
    m, d = world.model, world.data
    mujoco.mj_resetData(m, d)
    if len(initial) != len(world.robots):
        raise InputError(
            f"the schedule starts {len(initial)} robots; the world has {len(world.robots)}"
        )
    for spec in world.part_specs:
        set_part_pose(world, spec.name, spec.world_T_initial)
    for i, q in enumerate(initial):
        set_robot_configuration(world, i, q, FINGER_OPEN)
    d.eq_active[:] = 0
    mujoco.mj_forward(m, d)


def expected_sim_s(schedule: Schedule, params: ExecutionParams) -> float:
    """Simulated seconds (s) a schedule takes: its motions, every grip, the final settle."""
    grips = sum(
        2 if isinstance(s, Give) else 1
        for s in schedule.steps
        if isinstance(s, Grip | Release | Fasten | Give)
    )
    return schedule.motion_duration + grips * params.grip_s + FINAL_SETTLE_S


def _step_name(k: int, step: Step) -> str:
    return f"step {k} ({step.name or type(step).__name__})"


def execute_schedule(
    world: World,
    schedule: Schedule,
    params: ExecutionParams | None = None,
    frame: FrameCallback | None = None,
) -> ExecutionRecord:
    """Run the schedule in physics on `world` (its data is reset first) and say what happened.

    With `params.sleep` MuJoCo's sleeping is on for the run (the world's flags are restored
    after): bodies at rest, such as the parts still lying on the floor, are not simulated until
    something touches or pulls them, which makes a large cell about half again as fast."""
    params = params or ExecutionParams()
    if not isinstance(schedule, Schedule):
        raise InputError(f"execute_schedule needs a Schedule, got {type(schedule).__name__}")
    clock = time.perf_counter()
    flags = world.model.opt.enableflags
    if params.sleep:
        world.model.opt.enableflags = flags | mujoco.mjtEnableBit.mjENBL_SLEEP
    try:
        reset_world(world, schedule.initial)
        if params.part_noise_m > 0 or params.part_noise_deg > 0:
            rng = np.random.default_rng([params.noise_seed, 1])
            perturb_parts(world, rng, params.part_noise_m, params.part_noise_deg)
        runner = _Runner(world, params, frame)
        runner.steps_list = tuple(schedule.steps)
        done, failure = 0, None
        phase = Phase(LOG, "physics", round(expected_sim_s(schedule, params), 1), "sim s")
        runner.phase = phase
        for k, step in enumerate(schedule.steps):
            phase.update(round(world.data.time, 1), note=f"step {k + 1}/{len(schedule.steps)}")
            runner.current = k
            upcoming = schedule.steps[k + 1] if k + 1 < len(schedule.steps) else None
            try:
                runner.run(step, upcoming)
            except StepFailure as exc:
                failure = f"{_step_name(k, step)}: {exc}"
                break
            except mujoco.FatalError as exc:
                failure = f"{_step_name(k, step)}: MuJoCo failed: {exc}"
                break
            done += 1
        if failure is None:
            try:
                runner.advance(FINAL_SETTLE_S)
            except StepFailure as exc:
                failure = f"final settle: {exc}"
        phase.update(round(world.data.time, 1))
        phase.end("failed" if failure else f"{done} steps")
    finally:
        world.model.opt.enableflags = flags
    mujoco.mj_kinematics(world.model, world.data)
    active = tuple(
        (world.part_names[int(a)], world.part_names[int(b)])
        for (a, b), eq in zip(world.joint_pairs, world.joint_weld_ids, strict=True)
        if world.data.eq_active[eq]
    )
    return ExecutionRecord(
        steps_done=done,
        steps_total=len(schedule.steps),
        robot_contacts=runner.contact_steps,
        dropped=tuple(runner.dropped),
        failure=failure,
        world_T_parts={name: part_pose(world, name) for name in world.part_names},
        active_joints=active,
        sim_s=runner.steps * world.model.opt.timestep,
        physics_steps=runner.steps,
        wall_s=time.perf_counter() - clock,
        contact_pairs=tuple(sorted(runner.contact_names)),
        contacts_by_step=dict(runner.contact_steps_by_step),
        fasten_errors=tuple(runner.fasten_errors),
        grasp_errors=tuple(runner.grasp_errors),
        peak_effort=tuple(tuple(float(v) for v in row) for row in runner.peak),
        peak_demand=tuple(tuple(float(v) for v in row) for row in runner.peak_demand),
        corrections=tuple(runner.corrections),
        carries=tuple(runner.carries),
    )
