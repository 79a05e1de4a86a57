"""A holder sent to the other branch of its arm between two operations at the same place keeps
its branch (planners.scheduling.rebalance): stairs-9's plans sent the structure's holder from
one side of the staircase to the other, which no move keeping the structure still can do."""

import math

import numpy as np

from assembly_cell.cell.kinematics import ik_for_base, world_T_tcp
from assembly_cell.planners.grasp.csp import Variable
from assembly_cell.planners.grasp.holders import arm_statics, world_com
from assembly_cell.planners.scheduling.cascade import still_tcp_waypoints
from assembly_cell.planners.scheduling.rebalance import same_branch_goal


def _flipped(start):
    """A configuration with start's TCP pose on another branch (base half round, the arm over
    the top), its base on start's heading line."""
    tcp = world_T_tcp(start)
    for r in np.linspace(-0.6, 0.6, 61):
        heading = np.array([math.cos(start[2]), math.sin(start[2])])
        base = np.r_[start[:2] + r * heading, start[2] + math.pi]
        for q in ik_for_base(tcp, base):
            if still_tcp_waypoints(start, q) is None:
                return q
    return None


def test_a_holder_on_the_other_branch_keeps_its_own(planned):
    task, session, plan, *_ = planned
    op = task.operations[1]  # step2: stairs1, riser2 and tread2, at step1's place
    start = plan.values[Variable(op=3, assembly="landing")].config  # the holder at step1
    team = [plan.values[Variable(op=6, assembly=a)].config for a in ("riser2", "tread2")]
    goal = _flipped(start)
    assert goal is not None
    np.testing.assert_allclose(world_T_tcp(goal).pos, world_T_tcp(start).pos, atol=1e-9)
    q = same_branch_goal(task, session.checker, op, "stairs1", "landing", start, goal, team)
    assert q is not None
    dp, da = world_T_tcp(q).distance(world_T_tcp(start))
    assert dp < 1e-9 and da < 1e-9
    assert still_tcp_waypoints(start, q) is not None
    assert not any(session.checker.robots_collide(q, other) for other in team)
    mass, com = world_com(task, "stairs1", op.world_T_goal)
    assert float(np.max(arm_statics().load(q, mass, com))) <= 0.95


def test_a_goal_on_the_same_branch_or_elsewhere_is_left_alone(planned):
    task, session, plan, *_ = planned
    op = task.operations[1]
    start = plan.values[Variable(op=3, assembly="landing")].config
    moved = start.copy()
    moved[7] += 0.2  # joint 5 turned: the TCP turns too
    for goal in (start, moved):
        kept = same_branch_goal(task, session.checker, op, "stairs1", "landing", start, goal, [])
        assert kept is None
