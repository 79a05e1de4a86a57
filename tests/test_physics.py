"""Physics execution of hand-made schedules: contacts, failing steps, frames, realtime."""

import mujoco
import numpy as np
import pytest

from assembly_cell.cell.noise import DEFAULT_NOISE, perturb_parts
from assembly_cell.cell.physics import (
    ExecutionParams,
    _Runner,
    execute_schedule,
    reset_world,
)
from assembly_cell.cell.steps import Fasten, Grip, Move, Parallel, Release, Schedule
from assembly_cell.cell.world import World, part_pose, robot_configuration
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose


@pytest.fixture(scope="module")
def world():
    return World(builtin_task("stairs-2"))


@pytest.fixture(scope="module")
def parking(world):
    return np.array([robot_configuration(world, i) for i in range(len(world.robots))])


def towards(start, goal):
    return time_parameterize(np.array([start, goal]), base_speed=0.8)


def test_driving_into_another_robot_is_counted(world, parking):
    goal = parking[1].copy()
    target = parking[0].copy()
    target[:2] = goal[:2] + 0.3 * (parking[0, :2] - goal[:2]) / np.linalg.norm(
        parking[0, :2] - goal[:2]
    )
    record = execute_schedule(world, Schedule(parking, (Move(0, towards(parking[0], target)),)))
    assert record.failure is None and record.steps_done == 1
    assert record.robot_contacts > 0
    assert any(
        a.startswith("robot0/")
        and b.startswith("robot1/")
        or a.startswith("robot1/")
        and b.startswith("robot0/")
        for a, b in record.contact_pairs
    )


def test_parallel_moves_track_their_paths_without_contact(world, parking):
    goals = parking.copy()
    goals[:, :2] *= 0.8
    moves = tuple(Move(i, towards(parking[i], goals[i]), settle_s=0.5) for i in range(2))
    record = execute_schedule(world, Schedule(parking, (Parallel(moves),)))
    assert record.robot_contacts == 0 and record.failure is None
    for i in range(2):
        assert np.max(np.abs(robot_configuration(world, i)[:2] - goals[i, :2])) < 0.003
    assert record.sim_s == pytest.approx(max(m.path.duration + 0.5 for m in moves) + 0.5, abs=0.01)


def test_releasing_a_part_not_held_stops_the_run(world, parking):
    steps = (Move(0, towards(parking[0], parking[0] + 0.01)), Release(0, "landing"), Grip(0, "x"))
    record = execute_schedule(world, Schedule(parking, steps))
    assert record.steps_done == 1 and record.steps_total == 3
    assert "step 1" in record.failure and "does not hold 'landing'" in record.failure


def test_fasten_out_of_tolerance_fails_and_welds_nothing(world, parking):
    record = execute_schedule(world, Schedule(parking, (Fasten((("landing", "riser1"),)),)))
    assert record.steps_done == 0
    assert "out of tolerance" in record.failure and "landing-riser1" in record.failure
    assert record.active_joints == ()
    assert len(record.weld_groups) == len(world.parts)


def test_unknown_part_is_a_failed_step_not_a_crash(world, parking):
    record = execute_schedule(world, Schedule(parking, (Fasten((("landing", "nope"),)),)))
    assert record.steps_done == 0 and "unknown part 'nope'" in record.failure


def test_frames_every_n_steps_and_reset(world, parking):
    frames = []
    params = ExecutionParams(frame_every=40)
    record = execute_schedule(world, Schedule(parking, ()), params, frame=frames.append)
    assert record.physics_steps == 200  # the final 0.5 s settle at 2.5 ms
    assert len(frames) == 5 and frames[0] is world
    for spec in world.part_specs:
        dp, _ = part_pose(world, spec.name).distance(spec.world_T_initial)
        assert dp < 0.002  # resting where they started
    reset_world(world, parking)
    with pytest.raises(InputError, match="starts 1 robots"):
        reset_world(world, parking[:1])


def test_payload_feedforward_from_one_jacobian_equals_the_sum_over_parts(world, parking):
    """A robot holding a welded pair: its feed-forward commands from the group's centre of mass
    equal the sum of each part's weight through its own point Jacobian (the Jacobian is affine
    in the point); no force is applied outside the actuators, and what the actuators apply
    stays within the URDF efforts (9.5, 9.5, 6, 2, 1 N m)."""
    m, d = world.model, world.data
    reset_world(world, parking)
    runner = _Runner(world, ExecutionParams(), None)
    runner.grasp(0, "landing")
    runner.grasp(0, "riser1")  # both welded to robot 0's gripper: one group of two
    mujoco.mj_forward(m, d)
    runner._compensate_payload()
    arm = np.asarray(world.robots[0].dof_adr[3:8])
    got = d.ctrl[np.asarray(world.robots[0].feedforward_ids)].copy()
    want = np.zeros(5)
    jac = np.zeros((3, m.nv))
    for name in ("landing", "riser1"):
        body = world.part(name).body_id
        mujoco.mj_jac(m, d, jac, None, d.xipos[body], world.robots[0].arm_link_5)
        weight = -m.opt.gravity * m.body_mass[body]
        want += jac[:, arm].T @ weight
    assert np.linalg.norm(want) > 1e-3  # the parts lie metres away: a real lever
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d.qfrc_applied, 0.0, atol=0.0)
    mujoco.mj_forward(m, d)
    effort = np.array([9.5, 9.5, 6.0, 2.0, 1.0])
    assert np.all(np.abs(d.qfrc_actuator[arm]) <= effort + 1e-9)
    assert np.abs(d.qfrc_actuator[arm]).max() > 0.0
    reset_world(world, parking)


def test_the_arm_holds_itself_within_its_efforts(world, parking):
    """Standing still at parking, the gravity compensation of the links goes through the
    actuators: the joints' applied torque is what the arm's weight needs, within the efforts."""
    record = execute_schedule(world, Schedule(parking, ()))
    peaks = np.array(record.peak_effort)
    assert peaks.shape == (len(world.robots), 5)
    assert np.all(peaks <= 1.0 + 1e-9) and peaks.max() > 0.05
    for i in range(len(world.robots)):
        assert np.abs(robot_configuration(world, i)[3:] - parking[i, 3:]).max() < 0.002


def test_part_noise_moves_parts_on_the_floor_by_the_stated_spread(world, parking):
    """perturb_parts: x, y and yaw only (parts stay as high as they lay), reproducible by seed."""
    reset_world(world, parking)
    perturb_parts(world, np.random.default_rng(5), 0.003, 2.0)
    moved = {s.name: part_pose(world, s.name) for s in world.part_specs}
    reset_world(world, parking)
    perturb_parts(world, np.random.default_rng(5), 0.003, 2.0)
    shifts, turns = [], []
    for spec in world.part_specs:
        now = part_pose(world, spec.name)
        dp, da = now.distance(moved[spec.name])
        assert dp == 0.0 and da < 1e-6
        assert now.pos[2] == pytest.approx(spec.world_T_initial.pos[2], abs=1e-12)
        d, a = now.distance(spec.world_T_initial)
        shifts.append(d)
        turns.append(np.degrees(a))
    assert 0.0 < max(shifts) < 0.015 and 0.0 < max(turns) < 8.0
    reset_world(world, parking)


def test_noise_levels_must_not_be_negative():
    with pytest.raises(InputError, match="part_noise_m"):
        ExecutionParams(part_noise_m=-0.001)
    with pytest.raises(InputError, match="sensor_noise_deg"):
        ExecutionParams(sensor_noise_deg=float("nan"))
    with pytest.raises(InputError, match="base_noise_m"):
        ExecutionParams(base_noise_m=-0.002)
    assert DEFAULT_NOISE == {
        "part_noise_m": 0.003,
        "part_noise_deg": 2.0,
        "sensor_noise_m": 0.0005,
        "sensor_noise_deg": 0.3,
        "base_noise_m": 0.002,
        "base_noise_deg": 0.2,
    }


def test_the_arm_makes_up_for_the_sensed_base_error(world, parking):
    """A base driven 0.2 m stops off by its tracking error (2 mm, 0.2 degrees): with the
    sensing noise off, the compensating arm puts the gripper where the noiseless run has it
    (measured: 0.0 mm, the 5-joint arm leaving 0.24 to 0.38 degrees of turn it cannot take
    back), and without compensation the gripper stays 1.2 to 2.8 mm off."""
    goal = parking[0].copy()
    goal[:2] += 0.2 * np.array([np.cos(goal[2]), np.sin(goal[2])])
    schedule = Schedule(parking, (Move(0, towards(parking[0], goal), settle_s=0.5),))
    gripper = world.robots[0].arm_link_5

    def run(params):
        execute_schedule(world, schedule, params)
        return Pose(world.data.xpos[gripper].copy(), world.data.xquat[gripper].copy())

    reference = run(ExecutionParams())
    for seed in range(3):
        noisy = {"base_noise_m": 0.002, "base_noise_deg": 0.2, "noise_seed": seed}
        dp, da = run(ExecutionParams(**noisy)).distance(reference)
        assert dp < 1e-4 and np.degrees(da) < 0.5
        dp, _ = run(ExecutionParams(compensate_base=False, **noisy)).distance(reference)
        assert dp > 0.001
    reset_world(world, parking)
