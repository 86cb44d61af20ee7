"""The vectorised and the plain-float rotation helpers equal their one-at-a-time numpy
versions (random, seeded)."""
from __future__ import annotations

import numpy as np

from cable_transport.geometry import (quat_to_rot, quat_z_axis, rot_rows_to_quat, rot_to_quat,
                                     rots_to_quats, so3_exp, so3_exp_rows)


def _rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    phis = rng.normal(size=(n, 3)) * rng.choice([1e-10, 1e-3, 1.0, 3.0], size=(n, 1))
    # include the branches of Shepperd's method: near-pi rotations about each axis, identity
    extra = [np.pi * np.eye(3)[j] * (1 - 1e-9) for j in range(3)] + [np.zeros(3)]
    return np.array([so3_exp(p) for p in np.vstack([phis, extra])])


def test_rots_to_quats_matches_rot_to_quat() -> None:
    R = _rotations(np.random.default_rng(11), 400)
    q = rots_to_quats(R)
    for Ri, qi in zip(R, q):
        assert np.allclose(qi, rot_to_quat(Ri), atol=1e-12)
    assert np.all(q[:, 0] >= 0.0) and np.allclose(np.linalg.norm(q, axis=1), 1.0)


def test_float_rotation_helpers_match_numpy() -> None:
    """rot_rows_to_quat = rot_to_quat (every Shepperd branch, w >= 0); quat_z_axis = the third
    column of quat_to_rot, also for a quaternion that is not of unit norm."""
    rng = np.random.default_rng(12)
    for R in _rotations(rng, 400):
        q = rot_rows_to_quat(*R.reshape(-1).tolist())
        assert np.allclose(q, rot_to_quat(R), atol=1e-12) and q[0] >= 0.0
        scaled = np.asarray(q) * rng.uniform(0.5, 2.0)
        assert np.allclose(quat_z_axis(*scaled.tolist()), quat_to_rot(scaled)[:, 2], atol=1e-12)


def test_so3_exp_rows_matches_so3_exp() -> None:
    rng = np.random.default_rng(12)
    phi = rng.normal(size=(300, 3)) * rng.choice([0.0, 1e-9, 1e-4, 1.0, 3.1], size=(300, 1))
    out = so3_exp_rows(phi)
    for p, Ri in zip(phi, out):
        assert np.allclose(Ri, so3_exp(p), atol=1e-14)
