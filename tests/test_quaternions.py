"""The skills' quaternion maths are MuJoCo's (mju_*): checked against mink's SO3 and rotation matrices."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mink.lie import SO3

from skills.dmp_orientation import quat_conjugate, quat_from_rotvec, quat_multiply, quat_to_rotvec


def _random_quats(n: int, seed: int = 0) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _matrix(q: np.ndarray) -> np.ndarray:
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


def test_product_and_conjugate_are_rotation_composition_and_inverse() -> None:
    a, b = _random_quats(50, 1), _random_quats(50, 2)
    ab = quat_multiply(a, b)
    for i in range(50):
        np.testing.assert_allclose(_matrix(ab[i]), _matrix(a[i]) @ _matrix(b[i]), atol=1e-12)
        np.testing.assert_allclose(ab[i], SO3(wxyz=a[i]).multiply(SO3(wxyz=b[i])).wxyz, atol=1e-15)
        np.testing.assert_allclose(_matrix(quat_conjugate(a[i])), _matrix(a[i]).T, atol=1e-12)
    np.testing.assert_allclose(
        quat_multiply(a, quat_conjugate(a)), np.tile([1.0, 0, 0, 0], (50, 1)), atol=1e-15
    )


def test_rotation_vectors_are_so3_log_and_exp_on_the_shortest_arc() -> None:
    q = _random_quats(200, 3)
    r = quat_to_rotvec(q)
    assert np.all(np.linalg.norm(r, axis=1) <= np.pi + 1e-12)
    for i in range(200):
        np.testing.assert_allclose(r[i], SO3(wxyz=q[i]).log(), atol=1e-12)
        np.testing.assert_allclose(quat_to_rotvec(-q[i]), r[i], atol=1e-12)  # q and -q: one rotation
        back = quat_from_rotvec(r[i])
        np.testing.assert_allclose(back * np.sign(back[0] * q[i, 0]), q[i], atol=1e-12)
        np.testing.assert_allclose(back, SO3.exp(r[i]).wxyz, atol=1e-15)


@pytest.mark.parametrize("shape", [(4,), (3, 4), (2, 5, 4)])
def test_shapes_broadcast_over_leading_axes(shape: tuple[int, ...]) -> None:
    q = _random_quats(int(np.prod(shape[:-1])), 4).reshape(shape)
    one = _random_quats(1, 5)[0]
    assert quat_multiply(q, one).shape == shape and quat_multiply(one, q).shape == shape
    assert quat_conjugate(q).shape == shape
    assert quat_to_rotvec(q).shape == (*shape[:-1], 3)
    assert quat_from_rotvec(quat_to_rotvec(q)).shape == shape
    strided = np.repeat(q, 2, axis=-1)[..., ::2]  # a non-contiguous view is copied, not refused
    np.testing.assert_allclose(quat_conjugate(strided), quat_conjugate(q), atol=0)


def test_the_identity_and_tiny_rotations() -> None:
    np.testing.assert_array_equal(quat_from_rotvec(np.zeros(3)), [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(quat_to_rotvec(np.array([1.0, 0.0, 0.0, 0.0])), np.zeros(3))
    r = np.array([1e-9, -2e-9, 3e-9])
    np.testing.assert_allclose(quat_to_rotvec(quat_from_rotvec(r)), r, rtol=1e-6, atol=1e-20)
