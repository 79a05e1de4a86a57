"""Parking on a real stairs-2 cell: the own spot, another free one, waiting; the way out."""

from dataclasses import replace

import numpy as np

from assembly_cell.planners.motion.planning import wrap_angle
from assembly_cell.planners.scheduling.parking import Parking, part_axes
from assembly_cell.planners.scheduling.scheduler import Scheduler
from assembly_cell.planners.scheduling.state import CellState
from assembly_cell.scenarios.poses import Pose, rpy_to_quat


def same_config(a, b, tol=1e-6) -> bool:
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[2] = float(wrap_angle(d[2]))
    return bool(np.max(np.abs(d)) < tol)


def test_park_falls_back_to_another_spot_then_to_waiting(planned):
    task, session, _, _, _ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    parking, spots = scheduler.parking, scheduler.spots
    state = scheduler.initial_state()
    assert state.spot_of == {r: r for r in range(task.robots)}
    out = spots[0].copy()
    out[:2] *= 0.7  # robot 0 drives in from its spot; robot 1 takes that spot
    parking.plan_move(state, 0, out, "0 out")
    parking.plan_move(state, 1, spots[0], "1 to spot 0")
    state.spot_of[1] = 0
    assert parking.free_spots(state, 0)[0] == 1  # robot 1's spot is free now, nearest first
    parking.park(state, 0, "0 parks")
    assert state.spot_of[0] == 1 and not state.stranded
    assert same_config(state.q[0], spots[1])
    # no spot left within reach: robot 2 waits where it is
    no_spots = replace(scheduler.p, park_spots=0)
    nowhere = Parking(scheduler.cascade, scheduler.nearby, spots, no_spots)
    here = state.q[2].copy()
    nowhere.park(state, 2, "2 parks", exclude=("variable", "x", ()))
    assert state.stranded == {2: ("2 parks", ("variable", "x", ()))}
    assert np.array_equal(state.q[2], here) and state.waits == ["2 parks"]
    assert 2 not in state.spot_of


def test_a_waiting_robot_is_parked_when_a_move_needs_its_place(planned):
    task, session, _, _, _ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    parking, spots = scheduler.parking, scheduler.spots
    state = scheduler.initial_state()
    inside = spots[1].copy()
    inside[:2] *= 0.7
    parking.plan_move(state, 1, inside, "1 in")
    state.stranded[1] = ("1 parks", None)  # robot 1 waits there, where robot 0 goes next
    parking.plan_move(state, 0, inside, "0 to robot 1's place")
    assert not state.stranded and state.spot_of[1] == 1
    assert same_config(state.q[1], spots[1]) and same_config(state.q[0], inside)
    assert [s.name for s in state.steps] == ["1 in", "1 parks", "0 to robot 1's place"]


def test_way_out_drives_straight_away_from_a_neighbour(planned):
    task, session, *_ = planned
    scheduler = Scheduler(task, session.checker, seed=0)
    configs = np.array(scheduler.spots, dtype=float)
    configs[0, :3] = (0.0, 0.0, 0.0)
    configs[1, :3] = (0.0, 0.395, 0.0)  # side by side, 0.386 m wide over the wheels: 9 mm apart
    state = CellState.initial(task, configs)
    roomy = scheduler.nearby.roomy
    assert not roomy(state, 0, configs[0])
    path = scheduler.parking.way_out(
        state, 0, configs[0], Pose(configs[1, :3] * [1, 1, 0]), lambda g: roomy(state, 0, g)
    )
    assert path is not None and len(path) >= 2
    np.testing.assert_array_equal(path[:, 2:], np.tile(configs[0, 2:], (len(path), 1)))
    step = path[-1, :2] - path[0, :2]
    assert step[1] < 0 and abs(step[0]) < 1e-9  # straight away from robot 1 (-y, a part axis)
    assert roomy(state, 0, path[-1])
    assert not any(session.checker.robots_collide(p, configs[1]) for p in path)


def test_part_axes_include_a_horizontal_z_axis():
    """A bracket standing on its edge (rolled 90 degrees about x: its y axis up, its z axis
    along world -y) slides out of its corner along world x or y; the z axis was once left out,
    so a bracket held in the simple-chair's inner corner found no straight way in."""
    axes = part_axes(Pose((0.3, 0.2, 0.1), rpy_to_quat(np.pi / 2, 0.0, 0.0)))
    assert len(axes) == 2
    np.testing.assert_allclose(axes[0], (1.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(axes[1], (0.0, -1.0), atol=1e-12)
    tilted = part_axes(Pose((0.0, 0.0, 0.0), rpy_to_quat(0.0, np.radians(45.0), 0.0)))
    # pitched 45 degrees: x and z are 45 degrees from horizontal and still count, with y
    assert len(tilted) == 3 and all(abs(np.linalg.norm(a) - 1.0) < 1e-12 for a in tilted)
