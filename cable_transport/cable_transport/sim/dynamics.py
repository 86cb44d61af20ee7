"""Constrained multibody dynamics: the numpy reference evaluation of the state derivative.

Generalised velocities: payload twist xdot = [v_W (of O_L), omega_W] (paper 1, Sec. III), UAV
translational velocities adot_i (world), UAV body rates omega_B,i.

* Payload about O_L with CoM offset c = R_WL ^L c_L (paper 1, eqs. (15)-(19)):
  ``[[m_L I, -m_L [c]x], [m_L [c]x, H]] xddot = [F - m_L w x (w x c); tau_O - w x I_c w
  - m_L c x (w x (w x c))]`` with ``H = I_c + m_L [c]x [c]x^T`` and ``I_c = R J_L R^T``;
  F, tau_O (about O_L) collect gravity at the CoM, drag, disturbances and cable forces.
* Ground end-effectors (paper 2, eq. (1)) ``M_g vdot_g = u_g - D_g v_g - h_g`` are welded to the
  payload at r_g = R ^L g: ``v_g = T_g xdot``, ``T_g = [[I, -[r_g]x], [0, I]]``, so their
  imposed inertia is merged, ``M = M_L + sum T_g^T M_g T_g``, and the grasp wrench
  ``h_g = u_g - D_g v_g - M_g (T_g xddot + [w x (w x r_g); 0])`` is recovered afterwards
  (Udwadia-Kalaba with the grasp as an ideal constraint gives the same h_g).
* UAVs (paper 1, eqs. (20)-(21)): ``m_i addot_i = -m_i g e3 + f_i R_i e3 - n_i t_i + drag``,
  ``J_i omegadot_i = -omega_i x J_i omega_i + zeta_i``.
* Taut cables: phi_i = |l_i| - rho_i = 0, l_i = a_i - p - R b_i, n_i = l_i/|l_i|. With
  ``J_i = [n_i^T, (b_i x n_i)^T]`` (a row of J_R, eq. (12)), ``phi_dd = n.addot_free - t/m_i
  - J_i M^-1 (f_free + J^T t) - n.(w x (w x b_i)) + |ldot_perp|^2/|l|``; imposing the Baumgarte-stabilised
  ``phi_dd = -2 zeta w phi_d - w^2 phi`` gives ``A t = b`` with
  ``A = diag(1/m_i) + J M^-1 J^T`` (SPD) and the unilateral condition is the LCP
  ``t >= 0, A t - b >= 0, t.(A t - b) = 0`` solved by :func:`cables.solve_lcp`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._vec import cross  # noqa: F401 - row-wise a x b of (k, 3) arrays; kept as dynamics.cross
from ..geometry import skew  # noqa: F401 - kept importable as dynamics.skew
from .cables import solve_lcp
from .layout import pack, state_size, unpack  # noqa: F401 - the flat state, kept as dynamics.*
from .params import SimParams
from .state import SimConfig

Array = NDArray[np.float64]
E3 = np.array([0.0, 0.0, 1.0])


def _drag(v_rel: Array, c_lin: float, c_quad: float) -> Array:
    if c_lin == 0.0 and c_quad == 0.0:
        return np.zeros_like(v_rel)
    speed = np.sqrt(np.sum(v_rel * v_rel, axis=-1, keepdims=True))
    return -(c_lin + c_quad * speed) * v_rel


# ---------------------------------------------------------------------------------------------
# payload (+ welded ground end-effectors)
# ---------------------------------------------------------------------------------------------
def payload_terms(
    P: SimParams, cfg: SimConfig, R: Array, v: Array, w: Array, u_g: Array | None
) -> tuple[Array, Array, Array, Array]:
    """Mass matrix M (6,6) about O_L (ground inertia merged), right-hand side f (6,) without
    cable forces, and the ground terms (T_g (G,6,6), b_g (G,6)) with
    ``h_g = b_g - M_g T_g xddot`` (b_g = u_g - D_g v_g - M_g kappa_g)."""
    mL = P.mass_L
    c = R @ P.com_L
    Ic = R @ P.J_L @ R.T
    Cx = skew(c)
    M = np.empty((6, 6))
    M[:3, :3] = mL * np.eye(3)
    M[:3, 3:] = -mL * Cx
    M[3:, :3] = mL * Cx
    M[3:, 3:] = Ic - mL * (Cx @ Cx)
    wxc = np.cross(w, c)
    wwc = np.cross(w, wxc)
    F = -mL * P.gravity * E3 + cfg.force_payload_W
    F = F + _drag(v + wxc - cfg.wind_W, cfg.drag_linear_payload, cfg.drag_quadratic_payload)
    f = np.empty(6)
    f[:3] = F - mL * wwc
    f[3:] = np.cross(c, F) - np.cross(w, Ic @ w) - mL * np.cross(c, wwc)
    G = P.G
    if G == 0:
        return M, f, np.zeros((0, 6, 6)), np.zeros((0, 6))
    r = P.grasp_L @ R.T  # (G,3)
    T = np.zeros((G, 6, 6))
    T[:, :3, :3] = np.eye(3)
    T[:, 3:, 3:] = np.eye(3)
    T[:, 0, 4], T[:, 0, 5] = r[:, 2], -r[:, 1]  # -[r]x
    T[:, 1, 3], T[:, 1, 5] = -r[:, 2], r[:, 0]
    T[:, 2, 3], T[:, 2, 4] = r[:, 1], -r[:, 0]
    xdot = np.concatenate([v, w])
    vg = T @ xdot  # (G,6)
    kappa = np.zeros((G, 6))
    kappa[:, :3] = cross(np.broadcast_to(w, r.shape), cross(np.broadcast_to(w, r.shape), r))
    ug = np.zeros((G, 6)) if u_g is None else np.asarray(u_g, dtype=float).reshape(G, 6)
    bg = ug - P.D_g * vg - np.einsum("gij,gj->gi", P.M_g, kappa)
    TtM = np.transpose(T, (0, 2, 1)) @ P.M_g
    M = M + np.sum(TtM @ T, axis=0)
    f = f + np.einsum("gji,gj->i", T, bg)
    return M, f, T, bg


# ---------------------------------------------------------------------------------------------
# evaluation
# ---------------------------------------------------------------------------------------------
def evaluate(
    P: SimParams,
    cfg: SimConfig,
    y: Array,
    thr_cmd: Array,
    tq_cmd: Array,
    taut: NDArray[np.bool_],
    u_g: Array | None,
    warm: NDArray[np.bool_],
    bias: Array | None = None,
) -> tuple[Array, Array, Array, NDArray[np.bool_], int]:
    """State derivative dy (like y), tensions t (m,) [N], grasp wrenches h_g (G,6), active set
    (m,) and LCP iterations at the state y, for saturated commands and the taut set.

    bias (m,) [m/s^2] (None = 0) is added to the right-hand side b of the taut cables: the
    elongation acceleration a cable may reach before its tension engages (integrator.
    contact_bias: a taut cable that still shortens slowly is caught only once its free motion
    has brought it back to zero speed)."""
    m = P.m
    p, R, v, w, a, RB, va, wB, thr, tq = unpack(y, m)
    lag = P.tau > 0.0
    f_thr = np.where(lag, thr, thr_cmd)
    f_tq = np.where(lag[:, None], tq, tq_cmd)

    # UAV free accelerations (eq. (20) without the cable)
    F_u = f_thr[:, None] * RB[:, :, 2]
    F_u[:, 2] -= P.mu * P.gravity
    F_u += _drag(va - cfg.wind_W, cfg.drag_linear_uav, cfg.drag_quadratic_uav)
    acc = F_u / P.mu[:, None]

    M, f, T, bg = payload_terms(P, cfg, R, v, w, u_g)
    t = np.zeros(m)
    active = np.zeros(m, dtype=bool)
    iters = 0
    S = np.flatnonzero(taut)
    if S.size:
        bW = P.b_L[S] @ R.T
        l = a[S] - p - bW
        d = np.sqrt(np.sum(l * l, axis=1))
        n = l / d[:, None]
        wS = np.broadcast_to(w, bW.shape)
        wxb = cross(wS, bW)
        ldot = va[S] - v - wxb
        q_c = np.sum(n * cross(wS, wxb), axis=1)  # n.(w x (w x b)): centripetal of B_i
        J = np.concatenate([n, cross(bW, n)], axis=1)  # (k,6) rows of J_R (12)
        X = np.linalg.solve(M, np.concatenate([f[:, None], J.T], axis=1))
        xdd_free, MiJt = X[:, 0], X[:, 1:]
        A = J @ MiJt
        A[np.diag_indices_from(A)] += 1.0 / P.mu[S]
        phid = np.sum(n * ldot, axis=1)
        q = (np.sum(ldot * ldot, axis=1) - phid * phid) / d
        wb, zb = cfg.baumgarte_omega, cfg.baumgarte_zeta
        b = np.sum(n * acc[S], axis=1) - J @ xdd_free - q_c + q + 2.0 * zb * wb * phid + wb * wb * (d - P.rho[S])
        if bias is not None:
            b = b + bias[S]
        tS, actS, iters = solve_lcp(A, b, warm[S])
        t[S] = tS
        active[S] = actS
        xdd = xdd_free + MiJt @ tS
        acc[S] -= n * (tS / P.mu[S])[:, None]
    else:
        xdd = np.linalg.solve(M, f)

    dy = np.empty_like(y)
    dp, dR, dv, dw, da, dRB, dva, dwB, dthr, dtq = unpack(dy, m)
    dp[:] = v
    dR[:] = skew(w) @ R
    dv[:] = xdd[:3]
    dw[:] = xdd[3:]
    da[:] = va
    # RB_dot = RB [wB]x : column j of RB [w]x is RB (w x e_j)
    dRB[:, :, 0] = RB[:, :, 1] * wB[:, 2:3] - RB[:, :, 2] * wB[:, 1:2]
    dRB[:, :, 1] = RB[:, :, 2] * wB[:, 0:1] - RB[:, :, 0] * wB[:, 2:3]
    dRB[:, :, 2] = RB[:, :, 0] * wB[:, 1:2] - RB[:, :, 1] * wB[:, 0:1]
    dva[:] = acc
    dwB[:] = (f_tq - cross(wB, P.J_B * wB)) / P.J_B
    inv_tau = np.where(lag, 1.0 / np.where(lag, P.tau, 1.0), 0.0)
    dthr[:] = (thr_cmd - thr) * inv_tau
    dtq[:] = (tq_cmd - tq) * inv_tau[:, None]
    hg = bg - np.einsum("gij,gj->gi", P.M_g, T @ xdd) if P.G else np.zeros((0, 6))
    return dy, t, hg, active, iters


__all__ = ["evaluate", "payload_terms", "pack", "unpack", "state_size", "cross"]
