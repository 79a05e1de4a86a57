"""Rigid poses as (position, unit quaternion wxyz), MuJoCo's convention, in pure numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from assembly_cell.scenarios.errors import InputError


def _frozen(values, shape: tuple[int, ...], what: str) -> np.ndarray:
    arr = np.array(values, dtype=float).reshape(-1)
    size = math.prod(shape)
    if arr.shape != (size,):
        raise InputError(f"{what} must have {size} numbers, got {arr.size}")
    if not all(map(math.isfinite, arr.tolist())):
        raise InputError(f"{what} must be finite, got {arr.tolist()}")
    arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


# A quaternion already unit to within rounding is kept as is, so that normalising is idempotent
# (Pose(p.pos, p.quat) == p bit for bit, which exact file round trips rely on).
_UNIT_TOL = 4 * np.finfo(float).eps


def _floats(v) -> list:
    """The numbers of v as Python floats (the same values; faster scalar arithmetic)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


def quat_normalize(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-12:
        raise InputError(f"quaternion {np.asarray(q).tolist()} has norm zero")
    if abs(n - 1.0) > _UNIT_TOL:
        q = q / n
    return q if q[0] >= 0 else -q


def _unit(q: np.ndarray) -> np.ndarray:
    """quat_normalize of a finite float array of shape (4,), read-only: the same arithmetic
    (np.linalg.norm of a vector is the square root of its dot with itself)."""
    n = math.sqrt(q.dot(q))
    if not math.isfinite(n) or n < 1e-12:
        raise InputError(f"quaternion {q.tolist()} has norm zero")
    if abs(n - 1.0) > _UNIT_TOL:
        q = q / n
    if q[0] < 0:
        q = -q
    q.setflags(write=False)
    return q


def quat_mul(a, b) -> np.ndarray:
    aw, ax, ay, az = _floats(a)
    bw, bx, by, bz = _floats(b)
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quat_conj(q) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]], dtype=float)


def quat_to_mat(q) -> np.ndarray:
    w, x, y, z = _floats(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def mat_to_quat(m) -> np.ndarray:
    m = np.asarray(m, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    return quat_normalize(q)


def rpy_to_quat(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Fixed-axis XYZ angles (radians): rotate about x, then y, then z of the fixed frame."""
    qx = np.array([np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0])
    qy = np.array([np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0])
    qz = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    return quat_normalize(quat_mul(qz, quat_mul(qy, qx)))


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def quat_angle(a, b) -> float:
    """The rotation angle (radians) between two orientations."""
    d = abs(float(np.dot(quat_normalize(a), quat_normalize(b))))
    return 2.0 * float(np.arccos(min(1.0, d)))


@dataclass(frozen=True)
class Pose:
    """A rigid transform `parent_T_child`: position (m) and unit quaternion wxyz."""

    pos: np.ndarray
    quat: np.ndarray

    def __init__(self, pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)):
        object.__setattr__(self, "pos", _frozen(pos, (3,), "position"))
        object.__setattr__(self, "quat", _unit(_frozen(quat, (4,), "quaternion")))

    @staticmethod
    def identity() -> Pose:
        return Pose()

    @staticmethod
    def from_matrix(m) -> Pose:
        m = np.asarray(m, dtype=float)
        return Pose(m[:3, 3], mat_to_quat(m[:3, :3]))

    @property
    def rotation(self) -> np.ndarray:
        return quat_to_mat(self.quat)

    def matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.pos
        return m

    def __matmul__(self, other: Pose) -> Pose:
        return _computed(self.pos + self.rotation @ other.pos, quat_mul(self.quat, other.quat))

    def inverse(self) -> Pose:
        qc = quat_conj(self.quat)
        return _computed(-(quat_to_mat(qc) @ self.pos), qc)

    def apply(self, point) -> np.ndarray:
        return self.pos + self.rotation @ np.asarray(point, dtype=float)

    def distance(self, other: Pose) -> tuple[float, float]:
        """(position error in m, rotation error in rad) between two poses."""
        return float(np.linalg.norm(self.pos - other.pos)), quat_angle(self.quat, other.quat)

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, Pose)
            and np.array_equal(self.pos, other.pos)
            and np.array_equal(self.quat, other.quat)
        )

    def __hash__(self) -> int:
        return hash((self.pos.tobytes(), self.quat.tobytes()))

    def __repr__(self) -> str:
        return f"Pose(pos={self.pos.tolist()}, quat={self.quat.tolist()})"


def _computed(pos: np.ndarray, quat: np.ndarray) -> Pose:
    """Pose(pos, quat) for fresh float arrays of shape (3,) and (4,) (a product or an inverse):
    the same values bit for bit, without __init__'s copies; anything not finite takes
    __init__'s path to its error."""
    if not all(map(math.isfinite, pos.tolist() + quat.tolist())):
        return Pose(pos, quat)
    pos.setflags(write=False)
    pose = object.__new__(Pose)
    object.__setattr__(pose, "pos", pos)
    object.__setattr__(pose, "quat", _unit(quat))
    return pose
