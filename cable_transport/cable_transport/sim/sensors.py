"""Measurement model: Gaussian noise on the simulator state (paper 1, Sec. VI "noise on the
measurements"). Attitude noise is a small random rotation on SO(3) (left-multiplied, world
frame): R_meas = exp([eta]x) R with eta ~ N(0, sigma_attitude^2 I)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..geometry import so3_exp_rows
from .state import SimConfig, SimState


_VECTORS = (("p_W", "sigma_position"), ("a_W", "sigma_position"), ("v_W", "sigma_velocity"),
            ("v_uav_W", "sigma_velocity"), ("omega_W", "sigma_rate"), ("omega_B", "sigma_rate"))
_ROTATIONS = ("R_WL", "R_WB")


def measure(state: SimState, cfg: SimConfig, rng: np.random.Generator) -> SimState:
    """Noisy copy of ``state`` (positions, velocities, attitudes, rates of payload and UAVs).

    sigma_position [m] on p_W and a_W, sigma_velocity [m/s] on v_W and v_uav_W,
    sigma_attitude [rad] rotation-vector noise on R_WL and R_WB, sigma_rate [rad/s] on omega_W
    and omega_B. Motor states, taut flags and tensions are copied unchanged. Deterministic for
    a seeded ``rng``: one draw of standard normals per call, laid out in the order above
    (vectors, then one rotation vector per attitude), also for a sigma of zero; one
    vectorised exponential for all attitudes.
    """
    vecs = [np.asarray(getattr(state, f), dtype=float) for f, _ in _VECTORS]
    rots = [np.asarray(getattr(state, f), dtype=float) for f in _ROTATIONS]
    n_vec = sum(v.size for v in vecs)
    n_rot = sum(r.size // 9 for r in rots)
    z = rng.standard_normal(n_vec + 3 * n_rot)
    out: dict[str, np.ndarray] = {}
    o = 0
    for (field, sigma_name), v in zip(_VECTORS, vecs):
        s = float(getattr(cfg, sigma_name))
        out[field] = v + s * z[o:o + v.size].reshape(v.shape) if s > 0.0 else v.copy()
        o += v.size
    sa = float(cfg.sigma_attitude)
    if sa > 0.0:
        E = so3_exp_rows(sa * z[o:].reshape(-1, 3))
        Rs = E @ np.concatenate([r.reshape(-1, 3, 3) for r in rots])
        k = 0
        for field, r in zip(_ROTATIONS, rots):
            n = r.size // 9
            out[field] = Rs[k:k + n].reshape(r.shape)
            k += n
    else:
        out.update({field: r.copy() for field, r in zip(_ROTATIONS, rots)})
    return replace(state, **out)


__all__ = ["measure"]
