"""Several holders in physics: a transfer by two holders, a carry by two robots and a holder
swap, judged on the measured pose errors and joint torques (the arms as strong as the real
YouBot's, the bar at its real mass; tests/carry_cell.py describes the cell)."""

import numpy as np
import pytest
from carry_cell import (
    AWAY,
    BAR,
    LIFT_M,
    LIFTED,
    START,
    above,
    bases,
    carried,
    centre_grasp,
    end_grasps,
    hold,
    lift_steps,
    line,
    plan,
)

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.load_shares import share_wrenches
from assembly_cell.cell.physics import ExecutionParams, execute_schedule
from assembly_cell.cell.statics import ArmStatics
from assembly_cell.cell.steps import Grip, Move, Parallel, Release, Schedule
from assembly_cell.cell.world import (
    World,
    active_magnets,
    parking_configurations,
    part_pose,
    robot_configuration,
)

HOLD_S = 3.0


@pytest.fixture(scope="module")
def world():
    return World([BAR], robots=3)


@pytest.fixture(scope="module")
def checker(world):
    return CollisionChecker(world)


def run(world, initial, steps):
    """Execute; the bar's pose at every frame (about 30 per simulated second) with its time."""
    frames = []

    def frame(w):
        frames.append((w.data.time, part_pose(w, "bar")))

    record = execute_schedule(world, Schedule(np.asarray(initial), tuple(steps)), frame=frame)
    return record, frames


def drift(frames, since: float, until: float, reference) -> tuple[float, float]:
    """The bar's largest distance (m) and angle (deg) from `reference` between two times."""
    errors = [pose.distance(reference) for t, pose in frames if since <= t <= until]
    assert errors
    return max(e[0] for e in errors), float(np.degrees(max(e[1] for e in errors)))


def lifted_at(steps) -> float:
    """The simulated time (s) the lift steps end: the approach and the lift with their
    settles, and one grip time (the two holders close together)."""
    moves = [s for s in steps if isinstance(s, Parallel)]
    spans = sum(max(m.path.duration + m.settle_s for m in s.moves) for s in moves)
    return spans + ExecutionParams().grip_s


def test_one_end_grasp_cannot_lift_the_bar(world):
    """The contrast: robot 0 alone lifts the bar 0.05 m by its end. The planners' wrist check
    refuses (2.22 N m of lever against 1 N m), the arm statics too (joint 4 at 1.11 of its
    2 N m), and in physics joint 4 saturates and the bar sags: it ends more than 1 cm below
    where the arm's path would put it, tilted by degrees."""
    q0, _ = end_grasps()
    _, moments = share_wrenches([[-0.28, 0.0, 0.065]], [0.0, 0.0, 0.04], BAR.mass * 9.81)
    assert np.linalg.norm(moments[0]) == pytest.approx(BAR.mass * 9.81 * 0.28, rel=1e-9)
    assert np.linalg.norm(moments[0]) == pytest.approx(2.215, abs=1e-3)
    assert ArmStatics().load(above(q0), BAR.mass, [0.0, 0.0, 0.09])[3] > 1.05
    park = parking_configurations(3)
    steps = (Move(0, line(above(q0), q0)), Grip(0, "bar"), Move(0, line(q0, above(q0)), settle_s=2))
    record, _ = run(world, [above(q0), park[1], park[2]], steps)
    assert record.failure is None
    assert np.array(record.peak_effort)[0, 3] == pytest.approx(1.0, abs=1e-6)
    assert np.array(record.peak_demand)[0, 3] > 1.5
    bar = record.world_T_parts["bar"]
    assert bar.pos[2] < START.pos[2] + 0.05 - 0.01
    assert np.degrees(bar.distance(START)[1]) > 2.0


def test_two_holders_lift_the_bar_and_hold_it_still(world, checker):
    """A transfer by two holders: both grip together, the bar leaves the floor by LIFT_M and is
    held for 3 s. Measured: during the lift the bar within 0.22 mm of where holder 0's path
    puts it (bound 0.5 mm) and every joint's demand at most 0.70 of its effort (bound 0.8:
    nothing near the clamp); over the hold the bar 0.25 mm below its planned lifted pose
    (bound 0.6 mm) and still (drift below 1e-10 m, bound 0.01 mm). The holders' joint loads in
    the hold against the planner's static loads (minimum-norm shares): joints 2 and 3 0.04
    and 0.03 higher, joint 4 0.13 (0.27 N m of its 2 N m) higher, the internal pitch moment
    the two position-servoed arms lock into the bar; bound 0.15."""
    park = parking_configurations(3)[2]
    steps, lift, initial = lift_steps(checker, [park])
    ends = lift.sample_configs[:, -1]
    steps = (*steps, hold({0: ends[0], 1: ends[1]}, HOLD_S))
    record, frames = run(world, [*initial, park], steps)
    assert record.failure is None and record.dropped == () and record.robot_contacts == 0
    assert sorted(active_magnets(world)) == [(0, "bar"), (1, "bar")]
    lifted, held = record.carries
    assert (lifted.robots, held.robots) == ((0, 1), (0, 1))
    assert lifted.pose_error_m < 0.5e-3 and lifted.pose_error_deg < 0.05
    assert max(max(row) for row in lifted.peak_demand) < 0.8
    end = lifted_at(steps[:-1])
    dp, _ = drift(frames, end, end + HOLD_S, LIFTED)
    still, _ = drift(frames, end, end + HOLD_S, part_pose(world, "bar"))
    assert dp < 0.6e-3
    assert still < 0.01e-3
    assert part_pose(world, "bar").pos[2] - START.pos[2] == pytest.approx(LIFT_M, abs=0.6e-3)
    np.testing.assert_allclose(np.array(held.peak_effort), lift.loads[:, -1], atol=0.15)


def test_two_robots_carry_the_bar_across_the_cell(world, checker):
    """A carry by two robots: the lifted bar goes 0.36 m across, 0.03 m up and turns 30
    degrees in 5.4 s, the bases riding along. Measured: pose error against holder 0's path
    0.18 mm and 0.011 deg (bounds 0.5 mm, 0.05 deg), the final pose 0.26 mm from the planned
    one (bound 0.5 mm), every arm joint's peak torque at most 0.53 of its effort, joint 3
    (bound 0.7): the internal forces of the carry leave every arm well within its strength."""
    park = parking_configurations(3)[2]
    steps, lift, initial = lift_steps(checker, [park])
    carry = plan(checker, lift.sample_configs[:, -1], LIFTED, AWAY, [park])
    record, _ = run(world, [*initial, park], (*steps, carried(carry)))
    assert record.failure is None and record.dropped == () and record.robot_contacts == 0
    across = record.carries[-1]
    assert across.robots == (0, 1) and across.duration_s == pytest.approx(
        carry.duration + 0.3, abs=2.5e-3
    )
    assert across.pose_error_m < 0.5e-3 and across.pose_error_deg < 0.05
    assert across.peak < 0.7 and max(max(row) for row in across.peak_demand) < 0.7
    dp, da = record.world_T_parts["bar"].distance(AWAY)
    assert dp < 0.5e-3 and np.degrees(da) < 0.05
    for i in range(2):
        moved = robot_configuration(world, i)[:2] - bases()[i, :2]
        assert np.linalg.norm(moved) == pytest.approx(
            np.linalg.norm(carry.sample_configs[i, -1, :2] - bases()[i, :2]), abs=2e-3
        )


def test_a_third_robot_takes_over_one_holders_place(world, checker):
    """A holder swap: with the bar lifted by robots 0 and 1, robot 2 grasps its centre, robot 1
    lets go and backs away; robot 0 holds on all the while. The bar is never free: no drop,
    and from the lift's end to the run's end it stays within 0.6 mm and 0.05 deg of its
    lifted pose (measured 0.35 mm, 0.011 deg); robots 0 and 2 hold it at the end; every arm
    joint's demand over the whole run at most 0.70 of its effort (bound 0.8, the peak is the
    lift's); no robot touches another."""
    q2 = centre_grasp(LIFTED.pos[2])
    steps, lift, initial = lift_steps(checker, [above(q2)])
    e0, e1 = lift.sample_configs[:, -1]
    assert not checker.configuration_collisions(q2, {"bar": LIFTED}, grasped="bar")["assembly"]
    assert not checker.robots_collide(q2, e0) and not checker.robots_collide(q2, e1)
    swap = (
        hold({0: e0, 1: e1}, 0.5),
        Move(2, line(above(q2), q2), name="robot 2 comes down"),
        Grip(2, "bar"),
        Release(1, "bar"),
        Move(1, line(e1, above(e1)), name="robot 1 backs away"),
        hold({0: e0, 2: q2}, 2.0),
    )
    record, frames = run(world, [*initial, above(q2)], (*steps, *swap))
    assert record.failure is None and record.dropped == () and record.robot_contacts == 0
    assert sorted(active_magnets(world)) == [(0, "bar"), (2, "bar")]
    dp, da = drift(frames, lifted_at(steps), record.sim_s, LIFTED)
    assert dp < 0.6e-3 and da < 0.05
    assert np.array(record.peak_demand).max() < 0.8
    assert record.carries[-1].robots == (0, 2)
