"""The vectorised rotation helpers equal their one-at-a-time versions (random, seeded)."""
from __future__ import annotations

import numpy as np

from cable_transport.geometry import rot_to_quat, rots_to_quats, so3_exp, so3_exp_rows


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


def test_so3_exp_rows_matches_so3_exp() -> None:
    rng = np.random.default_rng(12)
    phi = rng.normal(size=(300, 3)) * rng.choice([0.0, 1e-9, 1e-4, 1.0, 3.1], size=(300, 1))
    out = so3_exp_rows(phi)
    for p, Ri in zip(phi, out):
        assert np.allclose(Ri, so3_exp(p), atol=1e-14)
