"""YouBot forward and inverse kinematics and base placement, mirroring models/youbot/youbot.xml.

Pure numpy/math at run time. Frames: `world`, `base` (base_link, 0.0815 m above the floor),
`arm_base` (arm_link_0, the frame the arm IK works in) and `tcp` (site `tcp`: z = approach,
y = finger closing direction). A robot configuration q is the 8-vector (x, y, yaw, q1..q5); the
arm configuration q_arm is (q1..q5) in the URDF joint convention.

The arm chain, in the vertical plane that joint 1 turns: with theta1 = 170 deg - q1 (rotation about
+z), pitches b2 = q2 - 65 deg, b3 = q3 + 146 deg, b4 = q4 - 102.5 deg (about +y, summing to the
approach pitch phi) and roll theta5 = 167.5 deg - q5, arm_base_T_tcp is
Trans(0.024, 0, 0.096) Rz(theta1) Trans(0.033, 0, 0.019) Ry(b2) Trans(0, 0, 0.155) Ry(b3)
Trans(0, 0, 0.135) Ry(b4) Trans(-0.002, 0, 0.130) Rz(theta5) Trans(0, 0, 0.0564).
"""

from __future__ import annotations

import math

import numpy as np

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import Pose


def _frozen(values) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


URDF_LOWER = _frozen([0.0, 0.0, -5.1836, 0.0, 0.0])
URDF_UPPER = _frozen([5.8992, 2.7053, 0.0, 3.5779, 5.8469])
HARDWARE_LOWER = _frozen([0.0101, 0.0101, -5.0266, 0.0221, 0.1106])
HARDWARE_UPPER = _frozen([5.8401, 2.6180, -0.0157, 3.4292, 5.6416])
JOINT_VELOCITY_LIMIT = math.pi / 2
FINGER_TRAVEL = 0.0115  # per finger; 0 = closed
FINGER_OPENING_MAX = 2 * FINGER_TRAVEL

BASE_HEIGHT = 0.0815  # base_link above the floor
ARM_MOUNT = _frozen([0.143, 0.0, 0.046])  # base_link -> arm_link_0
JOINT1_OFFSET = _frozen([0.024, 0.0, 0.096])  # arm_link_0 -> arm_link_1 (joint-1 axis)
SHOULDER_FORWARD = 0.033  # arm_link_1 -> arm_link_2, along the arm plane
SHOULDER_UP = 0.019
UPPER_ARM = 0.155  # joint 2 -> joint 3
FOREARM = 0.135  # joint 3 -> joint 4
WRIST_OFFSET = -0.002  # arm_link_4 -> arm_link_5, in-plane offset perpendicular to the wrist
WRIST_LENGTH = 0.130  # arm_link_4 -> arm_link_5 along the wrist
TCP_OFFSET = 0.0564  # arm_link_5 -> tcp along z: midway along the finger pads (0.0339..0.0789)
TOOL_LENGTH = WRIST_LENGTH + TCP_OFFSET  # joint 4 -> tcp along the approach (0.1864)
JOINT1_FORWARD = float(ARM_MOUNT[0] + JOINT1_OFFSET[0])  # joint-1 axis ahead of the base centre
JOINT1_HEIGHT = BASE_HEIGHT + float(ARM_MOUNT[2] + JOINT1_OFFSET[2])  # arm_link_1 above the floor

# URDF fixed rotations: q1 = Q1_ZERO - theta1, q2 = b2 + Q2_ZERO, ...
Q1_ZERO = math.radians(170.0)
Q2_ZERO = math.radians(65.0)
Q3_ZERO = math.radians(-146.0)
Q4_ZERO = math.radians(102.5)
Q5_ZERO = math.radians(167.5)

CANDLE = _frozen([2.9496, 1.1345, -2.5482, 1.7890, 2.9234])  # arm straight up (docs/models.md)
HOME = _frozen([2.9671, 0.2, -4.2, 3.2, 2.9234])  # the `home` keyframe's arm (folded back)

PLANE_TOL = 1e-9  # approach / position out of the arm plane beyond this: unreachable
_LIMIT_SLACK = 1e-10  # joint values this far outside the hardware limits are clipped in
_TWO_PI = 2.0 * math.pi
_LIMITS = tuple(zip(HARDWARE_LOWER.tolist(), HARDWARE_UPPER.tolist(), strict=True))
_J1 = tuple(JOINT1_OFFSET.tolist())
_EYE3 = np.eye(3)


def _check_vector(values, length: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be {length} numbers, got {values!r}") from exc
    if arr.shape != (length,):
        raise InputError(f"{what} must be {length} numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def _check_transform(pose, what: str) -> np.ndarray:
    """A Pose or a 4x4 homogeneous matrix, validated, as a fresh 4x4 array."""
    if isinstance(pose, Pose):
        return pose.matrix()
    try:
        m = np.array(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be a Pose or a 4x4 matrix, got {pose!r}") from exc
    if m.shape != (4, 4):
        raise InputError(f"{what} must be a Pose or a 4x4 matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise InputError(f"{what} must be finite, got {m.tolist()}")
    rot = m[:3, :3]
    gram_error = np.abs(rot.T @ rot - _EYE3).max()
    (a, b, c), (d, e, f), (g, h, i) = rot.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if gram_error > 1e-6 or det < 0 or m[3].tolist() != [0.0, 0.0, 0.0, 1.0]:
        raise InputError(f"{what} is not a rigid transform (rotation not orthonormal)")
    return m


def _check_rng(rng) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise InputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def _check_count(n, what: str) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InputError(f"{what} must be a positive integer, got {n!r}")
    return int(n)


def _plane_fk(q_arm) -> tuple[float, float, float, float, float]:
    """(theta1, u, w, phi, theta5): joint-1 angle, TCP (u, w) in the arm plane, pitch, roll."""
    q1, q2, q3, q4, q5 = q_arm
    b2 = q2 - Q2_ZERO
    b23 = b2 + q3 - Q3_ZERO
    phi = b23 + q4 - Q4_ZERO
    sp, cp = math.sin(phi), math.cos(phi)
    u = (
        SHOULDER_FORWARD
        + UPPER_ARM * math.sin(b2)
        + FOREARM * math.sin(b23)
        + WRIST_OFFSET * cp
        + TOOL_LENGTH * sp
    )
    w = (
        SHOULDER_UP
        + UPPER_ARM * math.cos(b2)
        + FOREARM * math.cos(b23)
        - WRIST_OFFSET * sp
        + TOOL_LENGTH * cp
    )
    return Q1_ZERO - q1, u, w, phi, Q5_ZERO - q5


def _transform(yaw: float, u: float, w: float, phi: float, theta5: float, origin) -> np.ndarray:
    """Rz(yaw) Ry(phi) Rz(theta5) with the TCP at origin + Rz(yaw) (u, 0, w)."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(phi), math.sin(phi)
    c5, s5 = math.cos(theta5), math.sin(theta5)
    m0 = (cp * c5, -cp * s5, sp)
    m1 = (s5, c5, 0.0)
    return np.array(
        [
            [cy * m0[0] - sy * m1[0], cy * m0[1] - sy * m1[1], cy * m0[2], origin[0] + cy * u],
            [sy * m0[0] + cy * m1[0], sy * m0[1] + cy * m1[1], sy * m0[2], origin[1] + sy * u],
            [-sp * c5, sp * s5, cp, origin[2] + w],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def arm_base_T_tcp_matrix(q_arm) -> np.ndarray:
    """TCP pose in the arm base frame (arm_link_0) as a 4x4 matrix, for arm joints q1..q5."""
    q_arm = _check_vector(q_arm, 5, "arm configuration")
    theta1, u, w, phi, theta5 = _plane_fk(q_arm)
    return _transform(theta1, u, w, phi, theta5, JOINT1_OFFSET)


def arm_base_T_tcp(q_arm) -> Pose:
    """TCP pose in the arm base frame (arm_link_0), for arm joints q1..q5."""
    return Pose.from_matrix(arm_base_T_tcp_matrix(q_arm))


def world_T_arm_base_matrix(base) -> np.ndarray:
    """arm_link_0 in the world for a base pose (x, y, yaw) of a robot attached at the origin."""
    x, y, yaw = _check_vector(base, 3, "base pose (x, y, yaw)")
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [c, -s, 0.0, x + c * ARM_MOUNT[0]],
            [s, c, 0.0, y + s * ARM_MOUNT[0]],
            [0.0, 0.0, 1.0, BASE_HEIGHT + ARM_MOUNT[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def world_T_tcp_matrix(q) -> np.ndarray:
    """TCP pose in the world as a 4x4 matrix for a robot configuration (x, y, yaw, q1..q5)."""
    q = _check_vector(q, 8, "robot configuration")
    x, y, yaw = q[:3]
    theta1, u, w, phi, theta5 = _plane_fk(q[3:])
    c, s = math.cos(yaw), math.sin(yaw)
    origin = (x + c * JOINT1_FORWARD, y + s * JOINT1_FORWARD, JOINT1_HEIGHT)
    return _transform(yaw + theta1, u, w, phi, theta5, origin)


def world_T_tcp(q) -> Pose:
    """TCP pose in the world for a robot configuration (x, y, yaw, q1..q5)."""
    return Pose.from_matrix(world_T_tcp_matrix(q))


def world_T_tcp_batch(qs) -> np.ndarray:
    """TCP poses (N, 4, 4) in the world for N robot configurations (N, 8), vectorised."""
    try:
        qs = np.asarray(qs, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"configurations must be an (N, 8) array, got {qs!r}") from exc
    if qs.ndim != 2 or qs.shape[1] != 8:
        raise InputError(f"configurations must be an (N, 8) array, got shape {qs.shape}")
    if not np.all(np.isfinite(qs)):
        raise InputError("configurations must be finite (NaN or inf found)")
    x, y, yaw, q1, q2, q3, q4, q5 = qs.T
    b2 = q2 - Q2_ZERO
    b23 = b2 + q3 - Q3_ZERO
    phi = b23 + q4 - Q4_ZERO
    sp, cp = np.sin(phi), np.cos(phi)
    u = (
        SHOULDER_FORWARD
        + UPPER_ARM * np.sin(b2)
        + FOREARM * np.sin(b23)
        + WRIST_OFFSET * cp
        + TOOL_LENGTH * sp
    )
    w = (
        SHOULDER_UP
        + UPPER_ARM * np.cos(b2)
        + FOREARM * np.cos(b23)
        - WRIST_OFFSET * sp
        + TOOL_LENGTH * cp
    )
    heading = yaw + Q1_ZERO - q1
    ch, sh = np.cos(heading), np.sin(heading)
    theta5 = Q5_ZERO - q5
    c5, s5 = np.cos(theta5), np.sin(theta5)
    out = np.zeros((qs.shape[0], 4, 4))
    out[:, 0, 0] = ch * cp * c5 - sh * s5
    out[:, 0, 1] = -ch * cp * s5 - sh * c5
    out[:, 0, 2] = ch * sp
    out[:, 1, 0] = sh * cp * c5 + ch * s5
    out[:, 1, 1] = -sh * cp * s5 + ch * c5
    out[:, 1, 2] = sh * sp
    out[:, 2, 0] = -sp * c5
    out[:, 2, 1] = sp * s5
    out[:, 2, 2] = cp
    out[:, 0, 3] = x + np.cos(yaw) * JOINT1_FORWARD + ch * u
    out[:, 1, 3] = y + np.sin(yaw) * JOINT1_FORWARD + sh * u
    out[:, 2, 3] = JOINT1_HEIGHT + w
    out[:, 3, 3] = 1.0
    return out


def in_hardware_limits(q_arm) -> bool:
    """Whether arm joints q1..q5 lie within the (planning) hardware limits."""
    q_arm = _check_vector(q_arm, 5, "arm configuration")
    return bool(np.all(q_arm >= HARDWARE_LOWER) and np.all(q_arm <= HARDWARE_UPPER))


def _wrap_into(value: float, lower: float, upper: float) -> float | None:
    """The value + 2 pi k inside [lower, upper] (clipped in within _LIMIT_SLACK), or None.

    Every hardware range is narrower than 2 pi, so at most one k fits.
    """
    k = math.ceil((lower - _LIMIT_SLACK - value) / _TWO_PI)
    if k > math.floor((upper + _LIMIT_SLACK - value) / _TWO_PI):
        return None
    return min(max(value + k * _TWO_PI, lower), upper)


def _wrap_into_batch(values: np.ndarray, lower: float, upper: float):
    """_wrap_into over an array, the same arithmetic: (wrapped values, whether each fits)."""
    k = np.ceil((lower - _LIMIT_SLACK - values) / _TWO_PI)
    fits = k <= np.floor((upper + _LIMIT_SLACK - values) / _TWO_PI)
    return np.clip(values + k * _TWO_PI, lower, upper), fits


def _plane_angle(px: float, py: float, ax: float, ay: float) -> float | None:
    """Heading of the arm plane holding the TCP (px, py from joint 1) and approach a, or None."""
    rh = math.hypot(px, py)
    ah = math.hypot(ax, ay)
    if rh > 1e-7 or (rh >= ah and rh > 0.0):
        theta = math.atan2(py, px)
    elif ah > 0.0:
        theta = math.atan2(ay, ax)
    else:
        theta = 0.0  # TCP on the joint-1 axis, vertical approach: any plane; take straight ahead
    c, s = math.cos(theta), math.sin(theta)
    if abs(-s * px + c * py) > PLANE_TOL or abs(-s * ax + c * ay) > PLANE_TOL:
        return None
    return theta


def _arm_ik_matrix(m: np.ndarray) -> list[np.ndarray]:
    """Every arm solution for one pose in the arm base frame: joint-1 branch facing the target
    then over the top, elbow up then down (dropped where it coincides with elbow up)."""
    (r00, _, ax, x), (r10, _, ay, y), (r20, _, az, z), _ = m.tolist()
    px, py, pz = x - _J1[0], y - _J1[1], z - _J1[2]
    theta = _plane_angle(px, py, ax, ay)
    if theta is None:
        return []
    l1, l2 = UPPER_ARM, FOREARM
    found: list[np.ndarray] = []
    for theta1 in (theta, theta + math.pi):
        q1 = _wrap_into(Q1_ZERO - theta1, *_LIMITS[0])
        if q1 is None:
            continue
        c1, s1 = math.cos(theta1), math.sin(theta1)
        u = c1 * px + s1 * py
        phi = math.atan2(c1 * ax + s1 * ay, az)
        sp, cp = math.sin(phi), math.cos(phi)
        theta5 = math.atan2(-s1 * r00 + c1 * r10, cp * (c1 * r00 + s1 * r10) - sp * r20)
        q5 = _wrap_into(Q5_ZERO - theta5, *_LIMITS[4])
        if q5 is None:
            continue
        wx = u - (WRIST_OFFSET * cp + TOOL_LENGTH * sp) - SHOULDER_FORWARD
        wz = pz - (-WRIST_OFFSET * sp + TOOL_LENGTH * cp) - SHOULDER_UP
        cos3 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if abs(cos3) > 1.0 + 1e-12:
            continue
        cos3 = min(1.0, max(-1.0, cos3))
        branch: list[np.ndarray] = []
        for elbow in (1.0, -1.0):
            b3 = elbow * math.acos(cos3)
            b2 = math.atan2(wx, wz) - math.atan2(l2 * math.sin(b3), l1 + l2 * math.cos(b3))
            q2 = _wrap_into(b2 + Q2_ZERO, *_LIMITS[1])
            q3 = _wrap_into(b3 + Q3_ZERO, *_LIMITS[2])
            q4 = _wrap_into(phi - b2 - b3 + Q4_ZERO, *_LIMITS[3])
            if q2 is None or q3 is None or q4 is None:
                continue
            q = np.array([q1, q2, q3, q4, q5])
            if branch and np.abs(q - branch[0]).max() <= 1e-9:
                continue  # elbow straight: both elbows are the same solution
            branch.append(q)
        found += branch
    return found


def _arm_ik_batch(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """_arm_ik_matrix for N poses (N, 4, 4) at once, with the same arithmetic in numpy.

    Returns the solutions (M, 5) and, for each, the index of its pose: pose by pose, every
    pose's solutions in the order _arm_ik_matrix lists them.
    """
    r00, r10, r20 = m[:, 0, 0], m[:, 1, 0], m[:, 2, 0]
    ax, ay, az = m[:, 0, 2], m[:, 1, 2], m[:, 2, 2]
    px, py, pz = m[:, 0, 3] - _J1[0], m[:, 1, 3] - _J1[1], m[:, 2, 3] - _J1[2]
    rh, ah = np.hypot(px, py), np.hypot(ax, ay)
    by_position = (rh > 1e-7) | ((rh >= ah) & (rh > 0.0))
    theta = np.where(by_position, np.arctan2(py, px), np.where(ah > 0.0, np.arctan2(ay, ax), 0.0))
    c, s = np.cos(theta), np.sin(theta)
    in_plane = (np.abs(-s * px + c * py) <= PLANE_TOL) & (np.abs(-s * ax + c * ay) <= PLANE_TOL)

    # (N, 2): the joint-1 branch facing the target, then over the top
    theta1 = theta[:, None] + np.array([0.0, math.pi])
    q1, ok1 = _wrap_into_batch(Q1_ZERO - theta1, *_LIMITS[0])
    c1, s1 = np.cos(theta1), np.sin(theta1)
    col = np.s_[:, None]
    u = c1 * px[col] + s1 * py[col]
    phi = np.arctan2(c1 * ax[col] + s1 * ay[col], az[col])
    sp, cp = np.sin(phi), np.cos(phi)
    theta5 = np.arctan2(
        -s1 * r00[col] + c1 * r10[col], cp * (c1 * r00[col] + s1 * r10[col]) - sp * r20[col]
    )
    q5, ok5 = _wrap_into_batch(Q5_ZERO - theta5, *_LIMITS[4])
    wx = u - (WRIST_OFFSET * cp + TOOL_LENGTH * sp) - SHOULDER_FORWARD
    wz = pz[col] - (-WRIST_OFFSET * sp + TOOL_LENGTH * cp) - SHOULDER_UP
    l1, l2 = UPPER_ARM, FOREARM
    cos3 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    branch_ok = in_plane[col] & ok1 & ok5 & (np.abs(cos3) <= 1.0 + 1e-12)

    # (N, 2, 2): elbow up, then down
    b3 = np.arccos(np.clip(cos3, -1.0, 1.0))[..., None] * np.array([1.0, -1.0])
    b2 = np.arctan2(wx, wz)[..., None] - np.arctan2(l2 * np.sin(b3), l1 + l2 * np.cos(b3))
    q2, ok2 = _wrap_into_batch(b2 + Q2_ZERO, *_LIMITS[1])
    q3, ok3 = _wrap_into_batch(b3 + Q3_ZERO, *_LIMITS[2])
    q4, ok4 = _wrap_into_batch(phi[..., None] - b2 - b3 + Q4_ZERO, *_LIMITS[3])
    shape = b3.shape
    q = np.stack(
        [np.broadcast_to(q1[..., None], shape), q2, q3, q4, np.broadcast_to(q5[..., None], shape)],
        axis=-1,
    )
    ok = branch_ok[..., None] & ok2 & ok3 & ok4
    same = np.abs(q[:, :, 0] - q[:, :, 1]).max(axis=-1) <= 1e-9
    ok[:, :, 1] &= ~(ok[:, :, 0] & same)
    return q[ok], np.nonzero(ok)[0]


def arm_ik(base_T_tcp) -> list[np.ndarray]:
    """Every arm configuration q1..q5 within the hardware limits that puts the TCP at base_T_tcp.

    `base_T_tcp` is the TCP pose in the arm base frame (arm_link_0), a Pose or a 4x4 matrix.
    Closed form: both joint-1 branches (facing the target and over the top), elbow up and down,
    the 2 pi alternative of every joint that fits its range. An unreachable pose, or one whose
    approach axis or position is off the arm's vertical plane by more than PLANE_TOL, gives [].
    """
    return _arm_ik_matrix(_check_transform(base_T_tcp, "base_T_tcp"))


def arm_ik_batch(base_T_tcps) -> tuple[np.ndarray, np.ndarray]:
    """arm_ik for N poses (N, 4, 4) in the arm base frame, vectorised.

    Returns (solutions (M, 5), pose index (M,)): the solutions of pose i are the rows where the
    index is i, in arm_ik's order. Every pose must be a rigid transform (InputError otherwise).
    """
    try:
        m = np.array(base_T_tcps, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"base_T_tcps must be an (N, 4, 4) array, got {base_T_tcps!r}") from exc
    if m.ndim != 3 or m.shape[1:] != (4, 4):
        raise InputError(f"base_T_tcps must be an (N, 4, 4) array, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise InputError("base_T_tcps must be finite (NaN or inf found)")
    rot = m[:, :3, :3]
    gram_error = np.abs(np.swapaxes(rot, 1, 2) @ rot - _EYE3).max(initial=0.0)
    last_row = np.all(m[:, 3] == np.array([0.0, 0.0, 0.0, 1.0]))
    if gram_error > 1e-6 or np.any(np.linalg.det(rot) < 0) or not last_row:
        raise InputError("base_T_tcps holds a pose that is not a rigid transform")
    solutions, index = _arm_ik_batch(m)
    solutions.setflags(write=False)
    index.setflags(write=False)
    return solutions, index


def _arm_base_T_targets(target: np.ndarray, bases: np.ndarray) -> np.ndarray:
    """The world target (4x4) in the arm base frame of each base pose (N, 3): (N, 4, 4)."""
    c, s = np.cos(bases[:, 2]), np.sin(bases[:, 2])
    dx = target[0, 3] - (bases[:, 0] + c * ARM_MOUNT[0])
    dy = target[1, 3] - (bases[:, 1] + s * ARM_MOUNT[0])
    out = np.empty((len(bases), 4, 4))
    out[:, 0, :3] = c[:, None] * target[0, :3] + s[:, None] * target[1, :3]
    out[:, 1, :3] = c[:, None] * target[1, :3] - s[:, None] * target[0, :3]
    out[:, 2, :3] = target[2, :3]
    out[:, 0, 3] = c * dx + s * dy
    out[:, 1, 3] = c * dy - s * dx
    out[:, 2, 3] = target[2, 3] - (BASE_HEIGHT + ARM_MOUNT[2])
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return out


def ik_for_base(world_T_tcp, base) -> list[np.ndarray]:
    """Every robot configuration (x, y, yaw, q1..q5) reaching world_T_tcp from base (x, y, yaw)."""
    target = _check_transform(world_T_tcp, "world_T_tcp")
    base = _check_vector(base, 3, "base pose (x, y, yaw)")
    arm_base_T_tcp = _arm_base_T_targets(target, base[None])[0]
    return [np.concatenate([base, q]) for q in _arm_ik_matrix(arm_base_T_tcp)]


def _reach_band(w: float, phi: float, sign: float) -> tuple[float, float] | None:
    """Hull of joint-1-to-TCP distances s >= 0 the wrist circle allows (TCP at u = sign * s)."""
    sp, cp = math.sin(phi), math.cos(phi)
    wz = w - (-WRIST_OFFSET * sp + TOOL_LENGTH * cp) - SHOULDER_UP
    reach = UPPER_ARM + FOREARM
    if abs(wz) >= reach:
        return None
    half = math.sqrt(reach * reach - wz * wz)
    centre = WRIST_OFFSET * cp + TOOL_LENGTH * sp + SHOULDER_FORWARD
    lo, hi = sorted((sign * (centre - half), sign * (centre + half)))
    lo = max(lo, 0.0)
    return (lo, hi) if hi > lo else None


_TRIES_PER_PLACEMENT = 4  # candidates per requested placement and variant, one batch IK


def _placement_candidates(target: np.ndarray, tries: int, rng: np.random.Generator):
    """Candidate bases (M, 3) stratified over the reachable band of both placement variants:
    facing the target first, then over the top, each by distance."""
    grasp_xy = target[:2, 3]
    a = target[:3, 2]
    ah = math.hypot(a[0], a[1])
    w = target[2, 3] - JOINT1_HEIGHT
    bases = [np.empty((0, 3))]
    for over_top in (False, True):
        sign = -1.0 if over_top else 1.0
        if ah > PLANE_TOL:
            phi = math.atan2(sign * ah, a[2])
            headings = np.full(tries, math.atan2(a[1], a[0]))
        else:
            phi = math.atan2(0.0, a[2])
            headings = _TWO_PI * (rng.permutation(tries) + rng.random(tries)) / tries
        band = _reach_band(w, phi, sign)
        if band is None:
            continue
        lo, hi = band
        distances = lo + (hi - lo) * (np.arange(tries) + rng.random(tries)) / tries
        ch, sh = np.cos(headings), np.sin(headings)
        yaw = headings + math.pi if over_top else headings
        yaw = yaw - _TWO_PI * np.round(yaw / _TWO_PI)
        bases.append(
            np.stack(
                [
                    grasp_xy[0] - distances * ch - JOINT1_FORWARD * np.cos(yaw),
                    grasp_xy[1] - distances * sh - JOINT1_FORWARD * np.sin(yaw),
                    yaw,
                ],
                axis=1,
            )
        )
    return np.concatenate(bases)


def _candidate_solutions(target: np.ndarray, n: int, rng: np.random.Generator):
    """Up to n (base (3,), configurations (k, 8)) pairs spread over the reachable band.

    One vectorised IK over 4 n stratified candidates per variant; of those that reach (facing
    first, then over the top, each by distance), n evenly spaced ones are kept.
    """
    bases = _placement_candidates(target, _TRIES_PER_PLACEMENT * n, rng)
    configs, index = _arm_ik_batch(_arm_base_T_targets(target, bases))
    return _spread(bases, configs, index, n)


def _spread(bases: np.ndarray, configs: np.ndarray, index: np.ndarray, n: int):
    """Of the candidate bases that reach (configs (M, 5) at bases[index]), n evenly spaced
    ones as (base (3,), configurations (k, 8)) pairs."""
    reached = np.unique(index)
    if len(reached) > n:
        reached = reached[np.round(np.linspace(0, len(reached) - 1, n)).astype(int)]
    full = np.concatenate([bases[index], configs], axis=1)
    return [(bases[i], full[index == i]) for i in reached.tolist()]


def base_placements(world_T_tcp, n: int, rng: np.random.Generator) -> np.ndarray:
    """Up to n base poses (x, y, yaw), shape (m, 3), from which the arm reaches world_T_tcp.

    With a horizontal approach component the joint-1 axis lies on the line through the grasp
    point against that component, at distances stratified across the reachable band; the base
    faces the target, or faces away for the reaching-over-the-top variant. A vertical approach
    samples headings on the circle around the grasp point. Empty when nothing reaches.
    Deterministic for a given rng state.
    """
    target = _check_transform(world_T_tcp, "world_T_tcp")
    n = _check_count(n, "n")
    rng = _check_rng(rng)
    found = _candidate_solutions(target, n, rng)
    out = np.array([base for base, _ in found]).reshape(-1, 3)
    out.setflags(write=False)
    return out


def grasp_configurations(world_T_tcp, n_base: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Robot configurations (x, y, yaw, q1..q5) reaching world_T_tcp: all IK solutions at up to
    n_base sampled base placements (see base_placements), each verified by FK to 1e-9."""
    return list(grasp_configurations_batch([world_T_tcp], n_base, [rng])[0])


def grasp_configurations_batch(world_T_tcps, n_base: int, rngs) -> list[np.ndarray]:
    """grasp_configurations for several targets, target i sampled from rngs[i]: the same
    configurations, as one (k, 8) array per target, from one IK and one FK pass over all."""
    targets = [_check_transform(t, "world_T_tcp") for t in world_T_tcps]
    n_base = _check_count(n_base, "n_base")
    rngs = [_check_rng(r) for r in rngs]
    if len(rngs) != len(targets):
        raise InputError(f"{len(targets)} targets need as many generators, got {len(rngs)}")
    tries = _TRIES_PER_PLACEMENT * n_base
    bases = [_placement_candidates(t, tries, r) for t, r in zip(targets, rngs, strict=True)]
    if not targets:
        return []
    poses = [_arm_base_T_targets(t, b) for t, b in zip(targets, bases, strict=True)]
    configs, index = _arm_ik_batch(np.concatenate(poses))
    starts = np.cumsum([0] + [len(b) for b in bases])
    owner = np.searchsorted(starts, index, side="right") - 1
    found = []
    for g, b in enumerate(bases):
        mine = owner == g
        pairs = _spread(b, configs[mine], index[mine] - starts[g], n_base)
        found.append(np.concatenate([qs for _, qs in pairs]) if pairs else np.empty((0, 8)))
    counts = [len(f) for f in found]
    every = np.concatenate(found)
    error = np.abs(world_T_tcp_batch(every) - np.repeat(np.stack(targets), counts, axis=0))
    good = error.reshape(len(every), 16).max(axis=1) <= 1e-9
    ends = np.cumsum(counts)
    return [every[e - c : e][good[e - c : e]] for c, e in zip(counts, ends, strict=True)]
