"""A small cell for the several-holder tests: three YouBots and one beech bar.

The bar (0.70 x 0.02 x 0.08 m, beech of 720 kg/m^3: 0.806 kg) lies on its long edge along x.
Robots 0 and 1 stand at its ends facing each other and grasp it from above 0.28 m either side
of its centre, fingers closing across its 20 mm width. Held at one end, its weight's lever
(0.28 m x 7.91 N = 2.22 N m) is beyond the wrist (1 N m, joint 5) and joint 4 (2 N m): no
single end grasp holds it, two do. Robot 2 stands at its +y side, ready to take over robot
1's place with a grasp at the centre. Every configuration comes from the analytic IK
(cell.kinematics); the carries are planned (and checked by MuJoCo) by planners.motion.carry.
"""

from __future__ import annotations

import math

import numpy as np

from assembly_cell.cell.kinematics import JOINT1_FORWARD, ik_for_base, world_T_tcp_matrix
from assembly_cell.cell.steps import Grip, Move, Parallel
from assembly_cell.planners.motion.carry import plan_carry
from assembly_cell.planners.motion.planning import TimedPath, time_parameterize
from assembly_cell.planners.scheduling.easing import eased
from assembly_cell.scenarios.poses import Pose, rpy_to_quat
from assembly_cell.scenarios.task import Geom, Part

LENGTH, WIDTH, HEIGHT = 0.70, 0.02, 0.08
BEECH_KG_M3 = 720.0
GRASP_X = 0.28
"""The end grasps' distance (m) from the bar's centre."""
REACH = 0.20
"""Horizontal distance (m) of each TCP from its robot's joint-1 axis."""
JOINT1_AHEAD = JOINT1_FORWARD
"""The joint-1 axis's distance (m) ahead of the base centre (0.167 m)."""
GRIP_DEPTH = 0.015
"""The TCP's depth (m) below the bar's top edge."""
ABOVE = 0.05
"""The pre-grasp's height (m) above the grasp."""

BAR = Part(
    "bar",
    BEECH_KG_M3 * LENGTH * WIDTH * HEIGHT,
    (Geom("box", (LENGTH / 2, WIDTH / 2, HEIGHT / 2)),),
    Pose((0.0, 0.0, HEIGHT / 2)),
)
_DOWN = np.array([[-1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -1.0, 0], [0, 0, 0, 1.0]])


def _down(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """A top-down TCP pose at (x, y, z) whose closing axis is world y turned by `yaw`."""
    c, s = math.cos(yaw), math.sin(yaw)
    turn = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
    m = turn @ _DOWN
    m[:3, 3] = (x, y, z)
    return m


def reach(x: float, y: float, z: float, base) -> np.ndarray:
    """The arm configuration from `base` that grasps top-down at (x, y, z) with the fingers
    closing across the bar (either way round: the fingers are symmetric)."""
    for yaw in (0.0, math.pi):
        options = ik_for_base(_down(x, y, z, yaw), base)
        if options:
            return options[0]
    raise AssertionError(f"no top-down grasp at {(x, y, z)} from base {base}")


def bases() -> np.ndarray:
    """Robots 0 and 1 at the bar's ends facing it, robot 2 at its +y side facing it."""
    off = GRASP_X + JOINT1_AHEAD + REACH
    return np.array(
        [[-off, 0.0, 0.0], [off, 0.0, math.pi], [0.0, JOINT1_AHEAD + REACH, -math.pi / 2]]
    )


def grasp_height(bar_z: float = HEIGHT / 2) -> float:
    return bar_z + HEIGHT / 2 - GRIP_DEPTH


def end_grasps(bar_z: float = HEIGHT / 2) -> tuple[np.ndarray, np.ndarray]:
    """Robots 0 and 1 grasping the bar's ends with the bar's centre at height bar_z."""
    b = bases()
    z = grasp_height(bar_z)
    return reach(-GRASP_X, 0.0, z, b[0]), reach(GRASP_X, 0.0, z, b[1])


def centre_grasp(bar_z: float) -> np.ndarray:
    """Robot 2 grasping the bar's centre from its side."""
    return reach(0.0, 0.0, grasp_height(bar_z), bases()[2])


def above(q: np.ndarray) -> np.ndarray:
    """The configuration from q's base with the TCP `ABOVE` higher, nearest q."""
    m = world_T_tcp_matrix(q)
    m[2, 3] += ABOVE
    return min(ik_for_base(m, q[:3]), key=lambda o: np.abs(o[3:] - q[3:]).max())


def line(a: np.ndarray, b: np.ndarray) -> TimedPath:
    """A slow, eased straight joint-space move (arm joints at 0.5 rad/s at most)."""
    return eased(time_parameterize(np.array([a, b]), joint_velocity=0.5), 0.3)


def still(q: np.ndarray) -> TimedPath:
    return TimedPath(np.array([0.0]), np.array([q]))


def approach_and_grip(pre: list[np.ndarray], at: list[np.ndarray], robots: list[int]):
    """Steps: the robots lower their grippers from pre to at together, then each grips."""
    moves = tuple(Move(r, line(p, q)) for r, p, q in zip(robots, pre, at, strict=True))
    return (Parallel(moves, name="approach"), *(Grip(r, "bar") for r in robots))


def hold(configs: dict[int, np.ndarray], seconds: float) -> Parallel:
    """Every listed robot holds still for `seconds`."""
    return Parallel(tuple(Move(r, still(q), settle_s=seconds) for r, q in configs.items()))


LIFT_M = 0.08
"""How high the two end holders lift the bar (m)."""
START = BAR.world_T_initial
LIFTED = Pose(START.pos + [0.0, 0.0, LIFT_M])
AWAY = Pose(LIFTED.pos + [0.2, 0.3, 0.03], rpy_to_quat(0.0, 0.0, math.radians(30)))
"""Where the carry takes the lifted bar: 0.36 m across, 0.03 m up, turned 30 degrees."""


def plan(checker, starts, world_T_from: Pose, world_T_to: Pose, others=()):
    """The two-holder carry of the bar from one pose to another (asserted found)."""
    carry = plan_carry(
        checker,
        starts,
        ["bar"] * len(starts),
        [BAR],
        {"bar": world_T_from},
        [world_T_from, world_T_to],
        others,
    )
    assert carry.found, carry.reason
    return carry


def carried(carry, robots=(0, 1), name: str = "carry") -> Parallel:
    return Parallel(
        tuple(Move(r, p) for r, p in zip(robots, carry.paths(), strict=True)), name=name
    )


def lift_steps(checker, others=()):
    """Robots 0 and 1 lower their grippers onto the bar's ends, grip it together and lift it
    by LIFT_M: (steps, the lift's carry, the robots' starting configurations)."""
    q0, q1 = end_grasps()
    lift = plan(checker, [q0, q1], START, LIFTED, others)
    steps = (
        *approach_and_grip([above(q0), above(q1)], [q0, q1], [0, 1]),
        carried(lift, name="lift"),
    )
    return steps, lift, [above(q0), above(q1)]
