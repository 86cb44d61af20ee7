"""Compiled (numba, ``cache=True``) versions of the hot path: onboard attitude loop, RK4 with the
per-stage tension LCP, cable residuals and the post-step impulse/projection.

Same formulation and same state layout as the numpy reference (dynamics.py, cables.py,
integrator.rk4, onboard.py) -- the reference stays the readable specification;
tests/unit/test_sim_kernel.py checks the two agree to round-off. ``AVAILABLE`` is False when
numba is not importable; the simulator then uses the reference.

Layout: kernel_cables.py (numba guard, helpers, LCP, mass matrix, cables after the step),
kernel_rk4.py (state derivative + RK4), kernel_step.py (onboard attitude loop, one whole
step with the crossing search, the n-step loop of advance), this module (the :class:`Engine`
adapter used by integrator.step / integrator.advance).
"""

from __future__ import annotations

import numpy as np

from .kernel_cables import AVAILABLE, _post_step, _rates, _residual
from .kernel_rk4 import _rk4
from .kernel_step import _advance, _attitude


# ---------------------------------------------------------------------------------------------
# engine adapter (same call signatures as integrator._NumpyEngine)
# ---------------------------------------------------------------------------------------------
_K_CACHE: dict = {}


def _consts(P, cfg):
    key = (id(P), id(cfg))
    hit = _K_CACHE.get(key)
    if hit is not None and hit[0] is P and hit[1] is cfg:
        return hit[2]
    K = np.array([P.gravity, P.mass_L, *cfg.wind_W, *cfg.force_payload_W,
                  cfg.drag_linear_uav, cfg.drag_quadratic_uav, cfg.drag_linear_payload,
                  cfg.drag_quadratic_payload, cfg.baumgarte_omega, cfg.baumgarte_zeta])
    if len(_K_CACHE) > 64:
        _K_CACHE.clear()
    _K_CACHE[key] = (P, cfg, K)
    return K


_NO_UG: dict = {}


class Engine:
    """Compiled engine used by integrator.step (see integrator._NumpyEngine)."""

    @staticmethod
    def rk4(P, cfg, y, h, thr_cmd, tq_cmd, taut, u_g, warm, bias=None):
        K = _consts(P, cfg)
        ug = u_g if u_g is not None else _NO_UG.setdefault(P.G, np.zeros((P.G, 6)))
        bias = np.zeros(P.m) if bias is None else np.ascontiguousarray(bias, dtype=float)
        return _rk4(y, h, thr_cmd, tq_cmd, taut, ug, warm, K, P.b_L, P.rho, P.mu, P.J_B,
                    P.tau, P.J_L, P.com_L, P.M_g, P.D_g, P.grasp_L, bias)

    @staticmethod
    def post_step(P, e, projection, projection_tol, slack_tol, y, taut_prev, contact_tol=0.0,
                  settle_velocity=0.0):
        K = np.array([P.gravity, P.mass_L])
        settle = np.broadcast_to(np.asarray(settle_velocity, dtype=float), (P.m,)).copy()
        y, taut, imp, ns, nt, phi = _post_step(y, taut_prev, contact_tol, e, projection, projection_tol,
                                          slack_tol, K, P.b_L, P.rho, P.mu, P.J_L, P.com_L,
                                          P.M_g, P.grasp_L, settle)
        return y, taut, imp, int(ns), int(nt), phi

    @staticmethod
    def rates(P, y):
        return _rates(y, P.b_L, P.rho)

    @staticmethod
    def residual(P, y):
        return _residual(y, P.b_L, P.rho)

    @staticmethod
    def advance(P, cfg, y, taut, warm, n_steps, inputs, u_g):
        """Up to n_steps whole steps in one compiled call (kernel_step._advance); returns its
        tuple (steps done first: fewer than n_steps when the next step needs the reference
        attitude log, rotation error near pi)."""
        K = _consts(P, cfg)
        ug = u_g if u_g is not None else _NO_UG.setdefault(P.G, np.zeros((P.G, 6)))
        f = np.ascontiguousarray
        m = P.m
        return _advance(
            y, taut, warm, int(n_steps), f(inputs.mode, dtype=np.int64).reshape(m),
            f(inputs.thrust, dtype=float).reshape(m), f(inputs.R_d, dtype=float).reshape(m, 3, 3),
            f(inputs.omega_d_B, dtype=float).reshape(m, 3), f(inputs.torque_B, dtype=float).reshape(m, 3),
            ug, float(cfg.dt), float(cfg.restitution), bool(cfg.projection), float(cfg.projection_tol),
            float(cfg.slack_velocity_tol), K, P.b_L, P.rho, P.mu, P.J_B, P.tau, P.J_L, P.com_L,
            P.M_g, P.D_g, P.grasp_L, P.kp_att, P.kd_att, P.torque_max, P.thrust_min, P.thrust_max)

    @staticmethod
    def commands(P, state, inputs):
        f = np.asarray
        tq_in = f(inputs.torque_B, dtype=float).reshape(P.m, 3)
        thr, tq, fb = _attitude(P.J_B, P.kp_att, P.kd_att, f(state.R_WB, dtype=float),
                                f(state.omega_B, dtype=float), f(inputs.R_d, dtype=float),
                                f(inputs.omega_d_B, dtype=float), P.torque_max,
                                f(inputs.mode, dtype=np.int64), tq_in,
                                f(inputs.thrust, dtype=float), P.thrust_min, P.thrust_max)
        if fb.any():  # rotation error near pi: the reference log handles it
            from .onboard import commands as ref

            return ref(P, state, inputs)
        return thr, tq


__all__ = ["AVAILABLE", "Engine"]
