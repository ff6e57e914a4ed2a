"""run.mcap in 3-D: poses with z and a full quaternion turning +x onto the heading."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from troop.record.mcap.messages import orientations


def rotated_x(q: np.ndarray) -> np.ndarray:
    """(K, 4) quaternions (x, y, z, w) -> (K, 3) the images of +x under them."""
    x, y, z, w = q.T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)


def test_orientations_by_hand():
    """+x: identity; +y: 90 deg about z; +z: -90 deg about y; -x: 180 deg about z."""
    headings = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, 0, 0]])
    q = np.stack(orientations(headings), axis=-1)
    h = math.sqrt(0.5)
    np.testing.assert_allclose(
        q, [[0, 0, 0, 1], [0, 0, h, h], [0, -h, 0, h], [0, 0, 1, 0]], atol=1e-15
    )


def test_the_plane_keeps_its_yaw():
    yaw = np.array([0.0, 1.0, -2.5])
    q = np.stack(orientations(yaw), axis=-1)
    np.testing.assert_array_equal(q[:, :2], 0.0)
    np.testing.assert_array_equal(q[:, 2], np.sin(0.5 * yaw))
    np.testing.assert_array_equal(q[:, 3], np.cos(0.5 * yaw))


vectors = arrays(np.float64, (5, 3), elements=st.floats(-1, 1, allow_nan=False))


@settings(max_examples=200, deadline=None)
@given(vectors)
@example(np.array([[-1.0, 1.24e-160, 1.24e-160], *[[1.24e-160] * 3] * 4]))  # squares subnormal
@example(np.array([[-1.0, 3e-170, 0.0], [1.0, 3e-170, 3e-170], [1.0, 0.0, 0.0], *[[0.0] * 3] * 2]))
def test_a_logged_heading_turns_x_onto_itself(raw):
    """Any unit heading: the quaternion is a unit one and turns +x onto the heading."""
    norms = np.linalg.norm(raw, axis=1, keepdims=True)
    headings = np.where(norms > 1e-3, raw / np.maximum(norms, 1e-300), [[0.0, 0.0, 1.0]])
    q = np.stack(orientations(headings), axis=-1)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(rotated_x(q), headings, atol=1e-9)
