"""Pose math: group properties, rpy conventions against hand-written matrices, round trips."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.poses import (
    Pose,
    axis_angle_quat,
    mat_to_quat,
    quat_angle,
    quat_conj,
    quat_mul,
    quat_normalize,
    quat_to_mat,
    rpy_to_quat,
)

finite = st.floats(-10, 10, allow_nan=False)
quats = st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.1
)
poses = st.builds(Pose, st.lists(finite, min_size=3, max_size=3), quats)
SETTINGS = settings(max_examples=200, derandomize=True, deadline=None)


def close(a: Pose, b: Pose, tol=1e-9) -> bool:
    dp, da = a.distance(b)
    return dp < tol and da < 1e-6


@SETTINGS
@given(poses, poses, poses)
def test_compose_is_associative(a, b, c):
    assert close((a @ b) @ c, a @ (b @ c))


@SETTINGS
@given(poses)
def test_inverse_composes_to_identity(a):
    assert close(a @ a.inverse(), Pose.identity())
    assert close(a.inverse() @ a, Pose.identity())


@SETTINGS
@given(poses, poses)
def test_compose_matches_matrix_product(a, b):
    np.testing.assert_allclose((a @ b).matrix(), a.matrix() @ b.matrix(), atol=1e-12)


@SETTINGS
@given(poses, st.lists(finite, min_size=3, max_size=3))
def test_apply_matches_matrix(a, p):
    np.testing.assert_allclose(a.apply(p), (a.matrix() @ np.r_[p, 1.0])[:3], atol=1e-12)


@SETTINGS
@given(quats)
def test_rotation_is_orthonormal(q):
    r = quat_to_mat(quat_normalize(q))
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


@SETTINGS
@given(quats)
def test_mat_to_quat_round_trip(q):
    q = quat_normalize(q)
    assert quat_angle(mat_to_quat(quat_to_mat(q)), q) < 1e-7


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, -1, 1)])
def test_mat_to_quat_half_turns(axis):
    """Rotations by pi take the branches of mat_to_quat where the trace is -1."""
    q = axis_angle_quat(axis, math.pi)
    assert quat_angle(mat_to_quat(quat_to_mat(q)), q) < 1e-7


@SETTINGS
@given(quats)
def test_normalise_is_idempotent_bit_for_bit(q):
    p = Pose((0.1, 0.2, 0.3), q)
    again = Pose(p.pos.tolist(), p.quat.tolist())
    assert again == p
    assert np.array_equal(quat_normalize(p.quat), p.quat)


def test_rpy_single_axes_match_hand_matrices():
    c, s = math.cos(0.3), math.sin(0.3)
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(quat_to_mat(rpy_to_quat(0.3, 0, 0)), rx, atol=1e-12)
    np.testing.assert_allclose(quat_to_mat(rpy_to_quat(0, 0.3, 0)), ry, atol=1e-12)
    np.testing.assert_allclose(quat_to_mat(rpy_to_quat(0, 0, 0.3)), rz, atol=1e-12)


def test_rpy_is_fixed_xyz():
    """Fixed axes x, then y, then z: R = Rz(y) Ry(p) Rx(r); (90, 0, 90) deg maps x to y, y to z."""
    r = quat_to_mat(rpy_to_quat(math.pi / 2, 0, math.pi / 2))
    np.testing.assert_allclose(r, [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    r = quat_to_mat(rpy_to_quat(0.2, -0.4, 1.1))
    rz = quat_to_mat(rpy_to_quat(0, 0, 1.1))
    ry = quat_to_mat(rpy_to_quat(0, -0.4, 0))
    rx = quat_to_mat(rpy_to_quat(0.2, 0, 0))
    np.testing.assert_allclose(r, rz @ ry @ rx, atol=1e-12)


def test_hand_composition():
    """Translate 1 m along x, turn 90 deg about z, then 1 m along the new x: ends at (1, 1, 0)."""
    a = Pose((1, 0, 0), rpy_to_quat(0, 0, math.pi / 2))
    b = Pose((1, 0, 0))
    np.testing.assert_allclose((a @ b).pos, [1, 1, 0], atol=1e-12)
    np.testing.assert_allclose(a.inverse().pos, [0, 1, 0], atol=1e-12)


def test_quaternion_sign_is_canonical():
    assert Pose((0, 0, 0), (-1, 0, 0, 0)).quat.tolist() == [1.0, 0.0, 0.0, 0.0]


def test_distance():
    a = Pose((0, 0, 0))
    b = Pose((0.3, 0.4, 0), rpy_to_quat(0, 0, 0.5))
    d, ang = a.distance(b)
    assert d == pytest.approx(0.5)
    assert ang == pytest.approx(0.5)


@pytest.mark.parametrize(
    "pos, quat",
    [((0, 0, math.nan), (1, 0, 0, 0)), ((0, 0), (1, 0, 0, 0)), ((0, 0, 0), (0, 0, 0, 0))],
)
def test_bad_poses_raise_input_error(pos, quat):
    with pytest.raises(InputError):
        Pose(pos, quat)


def test_pose_is_read_only():
    p = Pose((1, 2, 3))
    with pytest.raises(ValueError):
        p.pos[0] = 5.0


def test_products_and_inverses_are_the_checked_constructor_bit_for_bit():
    """Pose products and inverses skip __init__'s copies: the same numbers as building the
    Pose from the same position and quaternion, read-only; the sign convention (w >= 0) kept."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        a = Pose(rng.normal(size=3), rng.normal(size=4))
        b = Pose(rng.normal(size=3), rng.normal(size=4))
        ab = a @ b
        want = Pose(a.pos + a.rotation @ b.pos, quat_mul(a.quat, b.quat))
        assert ab.pos.tobytes() == want.pos.tobytes()
        assert ab.quat.tobytes() == want.quat.tobytes()
        assert ab.quat[0] >= 0 and not ab.pos.flags.writeable and not ab.quat.flags.writeable
        inv = a.inverse()
        qc = quat_conj(a.quat)
        want = Pose(-(quat_to_mat(qc) @ a.pos), qc)
        assert inv == want and hash(inv) == hash(want)
