"""Measurement model: Gaussian noise on the simulator state (paper 1, Sec. VI "noise on the
measurements"). Attitude noise is a small random rotation on SO(3) (left-multiplied, world
frame): R_meas = exp([eta]x) R with eta ~ N(0, sigma_attitude^2 I)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..geometry import so3_exp_rows
from .state import SimConfig, SimState


def _rot_noise(R: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    if sigma == 0.0:
        return np.array(R)
    Rs = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    return (so3_exp_rows(sigma * rng.standard_normal((Rs.shape[0], 3))) @ Rs).reshape(np.shape(R))


def measure(state: SimState, cfg: SimConfig, rng: np.random.Generator) -> SimState:
    """Noisy copy of ``state`` (positions, velocities, attitudes, rates of payload and UAVs).

    sigma_position [m] on p_W and a_W, sigma_velocity [m/s] on v_W and v_uav_W,
    sigma_attitude [rad] rotation-vector noise on R_WL and R_WB, sigma_rate [rad/s] on omega_W
    and omega_B. Motor states, taut flags and tensions are copied unchanged. Deterministic for
    a seeded ``rng``; draws in a fixed order.
    """
    sp, sv, sa, sr = cfg.sigma_position, cfg.sigma_velocity, cfg.sigma_attitude, cfg.sigma_rate

    def n(x: np.ndarray, s: float) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return x + s * rng.standard_normal(x.shape) if s > 0.0 else np.array(x)

    return replace(
        state,
        p_W=n(state.p_W, sp), a_W=n(state.a_W, sp),
        v_W=n(state.v_W, sv), v_uav_W=n(state.v_uav_W, sv),
        R_WL=_rot_noise(state.R_WL, sa, rng), R_WB=_rot_noise(state.R_WB, sa, rng),
        omega_W=n(state.omega_W, sr), omega_B=n(state.omega_B, sr),
    )


__all__ = ["measure"]
