"""How several holders share one assembly's weight: the minimum-norm distribution.

k holders grasp the assembly at TCP points p_1..p_k (world frame, m); each applies a force f_i
(N) and a moment m_i (N m) at its TCP. Together they balance the weight W = m g (downwards, at
the centre of mass c):

    sum_i f_i = W (up),    sum_i (m_i + (p_i - c) x f_i) = 0.

Of the wrenches that balance it, the one of minimum weighted norm

    sum_i |f_i|^2 + |m_i|^2 / L^2,    L = LOAD_SHARE_LENGTH = M_max / F_max,

is the least-effort distribution for a gripper that holds at most M_max = 1 N m (the wrist's
effort limit) and F_max = 0.5 kg x g (the arm's rated payload): no internal squeeze. One
holder gets the whole weight and its moment about the TCP; a uniform bar held at both ends
gives each end half the weight and no moment. The grasp planners decide stability with these
shares (planners.grasp.holders) and physics feeds the same shares forward through each
holder's arm (cell.physics), so planning and execution load the arms alike.
"""

from __future__ import annotations

import numpy as np

from assembly_cell.scenarios.geometry import GRAVITY
from assembly_cell.scenarios.grasps import GRIPPER_TORQUE_LIMIT

RATED_PAYLOAD_KG = 0.5
"""The YouBot arm's rated payload (kg, KUKA's data sheet)."""
LOAD_SHARE_LENGTH = GRIPPER_TORQUE_LIMIT / (RATED_PAYLOAD_KG * GRAVITY)
"""L (m) of the load-share norm: the gripper's moment capacity over its force capacity."""


def share_wrenches(
    points: np.ndarray, com, weight: float, length: float = LOAD_SHARE_LENGTH
) -> tuple[np.ndarray, np.ndarray]:
    """The minimum-norm shares (forces (k, 3) N, moments (k, 3) N m at the points) of a weight
    `weight` (N) at `com` held at TCP points (k, 3), all in the world frame (m)."""
    forces, moments = shares_batch(np.asarray(points, dtype=float)[None], com, weight, length)
    return forces[0], moments[0]


def shares_batch(points: np.ndarray, com: np.ndarray, weight: float, length: float):
    """Minimum-norm shares for N sets of k TCP points: points (N, k, 3), com (N, 3) or (3,).

    Solves A y = b with y_i = (f_i, m_i / L), A_i = [[I, 0], [[r_i]x, L I]], r_i = p_i - c,
    b = (W up, 0) by y = A^T (A A^T)^-1 b (A A^T is 6 x 6 and invertible for L > 0).
    Returns forces (N, k, 3) and moments (N, k, 3)."""
    points = np.asarray(points, dtype=float)
    n, k, _ = points.shape
    r = points - np.broadcast_to(np.asarray(com, dtype=float), (n, 3))[:, None, :]
    cross = np.zeros((n, k, 3, 3))
    cross[..., 0, 1], cross[..., 0, 2] = -r[..., 2], r[..., 1]
    cross[..., 1, 0], cross[..., 1, 2] = r[..., 2], -r[..., 0]
    cross[..., 2, 0], cross[..., 2, 1] = -r[..., 1], r[..., 0]
    eye = np.eye(3)
    a = np.zeros((n, k, 6, 6))
    a[..., :3, :3] = eye
    a[..., 3:, :3] = cross
    a[..., 3:, 3:] = length * eye
    aat = np.einsum("nkij,nklj->nil", a, a)
    b = np.zeros((n, 6))
    b[:, 2] = weight
    lam = np.linalg.solve(aat, b[..., None])[..., 0]
    y = np.einsum("nkji,nj->nki", a, lam)
    return y[..., :3], y[..., 3:] * length
