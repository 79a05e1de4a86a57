"""Recorded physics states: taken at the run's frames, put back into the world exactly."""

import numpy as np
import pytest

from assembly_cell.cell.physics import ExecutionParams
from assembly_cell.cell.state_record import RecordedStates, StateRecorder, show_state
from assembly_cell.cell.steps import Move, Schedule
from assembly_cell.cell.video import ViewOptions, run_physics
from assembly_cell.cell.world import World, robot_configuration
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError


@pytest.fixture(scope="module")
def world():
    return World(builtin_task("stairs-2"))


def test_a_recorder_alone_takes_hz_states_a_simulated_second(world):
    parking = np.array([robot_configuration(world, i) for i in range(len(world.robots))])
    recorder = StateRecorder(hz=20.0)
    record = run_physics(world, Schedule(parking, ()), None, ViewOptions(recorder=recorder))
    states = recorder.states()
    # the 0.5 s settle at 2.5 ms: 200 steps, a state every round(1 / (20 * 0.0025)) = 20 steps
    assert record.physics_steps == 200
    assert len(states) == 10 and states.qpos.shape == (10, world.model.nq)
    assert np.allclose(states.times, 0.05 * np.arange(1, 11))
    assert np.array_equal(states.qpos[-1], world.data.qpos)
    assert (states.index_at(0.0), states.index_at(0.12), states.index_at(9.0)) == (0, 1, 9)


def test_states_of_a_move_put_back_show_the_robot_where_it_was(world):
    parking = np.array([robot_configuration(world, i) for i in range(len(world.robots))])
    goal = parking[0].copy()
    goal[0] += 0.3  # the base 0.3 m along x
    path = time_parameterize(np.array([parking[0], goal]), base_speed=0.8)
    recorder = StateRecorder(hz=10.0)
    run_physics(
        world,
        Schedule(parking, (Move(0, path),)),
        ExecutionParams(),
        ViewOptions(recorder=recorder),
    )
    states = recorder.states()
    xs = []
    for k in range(len(states)):
        show_state(world, states, k)
        xs.append(robot_configuration(world, 0)[0])
        assert world.data.time == states.times[k]
    assert xs[0] < parking[0][0] + 0.1 and xs[-1] == pytest.approx(goal[0], abs=0.01)
    assert all(b >= a - 1e-4 for a, b in zip(xs, xs[1:], strict=False))  # driving forward


def test_bad_states_and_rates_are_refused(world):
    with pytest.raises(InputError, match="positive"):
        StateRecorder(hz=0)
    with pytest.raises(InputError, match="one qpos row per time"):
        RecordedStates(np.zeros(2), np.zeros((3, 4)))
    empty = StateRecorder().states()
    assert len(empty) == 0
    with pytest.raises(InputError, match="not one of the 0 recorded"):
        show_state(world, empty, 0)
    with pytest.raises(InputError, match="the world has"):
        show_state(world, RecordedStates(np.zeros(1), np.zeros((1, 3))), 0)
