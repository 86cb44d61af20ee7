"""Differential kinematics of the payload with moving anchors (paper 1, Sec. III).

Notation (paper 1, eq. (1)-(3)): ``a_i = p + ^W b_i + rho_i n_i`` with ``^W b_i = R_WL ^L b_i``,
stacked as ``chi = xi + N rho`` (2). Payload twist ``xdot = [pdot_W, omega_W]`` (world-frame
angular velocity), ``xddot = [pddot_W, omegadot_W]``. All functions accept any m >= 1 and are
vectorised over cables ((m, 3) arrays); the stacked (3m,) forms of the paper are available
through :func:`N_matrix`, :func:`xi_vector`, :func:`J_R`, :func:`J_K`.

Corrections to the printed paper (confirmed by ``tests/unit/test_kinematics.py`` with finite
differences of (2) along random smooth trajectories):

* Proposition 1, eqs. (9) and (11) as printed omit the centripetal term of ``xi``:
  ``xiddot_i = pddot + omegadot x b_i + omega x (omega x b_i)``. The proof's claim
  "N^T xiddot = N^T J_R xddot" is false for omega != 0. With ``c_i = omega x (omega x b_i)``
  stacked as ``c`` the exact decomposition is ::

      chiddot_R = N (J_R xddot + N^T c) + N Ndot^T (xidot - chidot)             (9, corrected)
      chiddot_K = J_K xddot + (I - N N^T) c + Nddot rho - N Ndot^T (xidot - chidot)  (11, corr.)

  so that ``chiddot_R + chiddot_K = xiddot + Nddot rho``, the second derivative of (2). With the
  printed (9)+(11) the sum misses ``c`` (an O(|omega|^2 |b|) error, visible in the test).
* The proof says "proving (11) and (13)" after the velocity projection; it means (10) and (13).
* The printed ``xidot`` stacks ``-[b_1]x`` in every row; it is ``-[b_i]x`` in row i.
* Lemma 1 (6), (7) hold as printed (per cable: ``n.ndot = 0``, ``rho n.nddot = -rho |ndot|^2
  = ndot.(xidot_i - adot_i)``).
* Eq. (29): ``omega_n = alpha (n x e3)`` gives ``ndot = alpha (e3 - (n.e3) n)``, the tangent
  projection of e3: for alpha > 0 the cable rotates TOWARD e3 (formation shrinks), for
  alpha < 0 away from it (bloom). This matches the contract's meaning, so the paper's sign is
  kept. Its ``nddot`` must differentiate omega_n too (``omegadot_n = alphadot (n x e3) +
  alpha (ndot x e3)``); we use the equivalent closed form
  ``nddot = alphadot (e3 - n_z n) - alpha (ndot_z n + n_z ndot)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from ._vec import cross, cross_rows, exp3, skew3

Array = NDArray[np.float64]

_E3 = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# geometry of the cables, eqs. (1)-(3), (12), (13)
# ---------------------------------------------------------------------------------------------
def brake_to_rest(v0: Array, tau: float, decel: float) -> tuple[Array, Array, Array]:
    """A straight-line stop from velocity ``v0`` (3,) at constant deceleration ``decel`` (> 0):
    ``(displacement, velocity, acceleration)`` ``tau`` [s] into it, at rest (and held) once
    ``|v0| / decel`` has passed. Works for a rotation vector and angular velocity alike (the
    stale payload reference, sim_node's failsafe of a UAV without commands)."""
    v0 = np.asarray(v0, dtype=float)
    speed = float(np.linalg.norm(v0))
    if speed == 0.0:
        return np.zeros(3), np.zeros(3), np.zeros(3)
    T = speed / decel
    tau = max(0.0, float(tau))
    if tau >= T:
        return v0 * (0.5 * T), np.zeros(3), np.zeros(3)
    return v0 * (tau - 0.5 * tau * tau / T), v0 * (1.0 - tau / T), -v0 / T


def attachment_vectors_W(R_WL: Array, b_L: Array) -> Array:
    """``^W b_i = R_WL ^L b_i`` for all cables: b_L (m, 3) -> b_W (m, 3) [m]."""
    return np.asarray(b_L) @ np.asarray(R_WL).T


def cable_geometry(p_W: Array, R_WL: Array, b_L: Array, a_W: Array) -> tuple[Array, Array]:
    """Cable directions and lengths from eq. (1): ``l_i = a_i - p - R b_i = rho_i n_i``.

    Returns ``(n_W (m, 3) unit vectors from B_i to A_i, rho (m,) [m])``. A zero-length cable
    (degenerate) gets ``n = e3`` so the control path never sees NaN.
    """
    l = np.asarray(a_W) - np.asarray(p_W) - attachment_vectors_W(R_WL, b_L)
    rho = np.sqrt(np.einsum("ij,ij->i", l, l))
    safe = rho > 1e-12
    n = np.where(safe[:, None], l / np.where(safe, rho, 1.0)[:, None], _E3)
    return n, rho


def xi_vector(p_W: Array, R_WL: Array, b_L: Array) -> Array:
    """Stacked connection points ``xi = 1 (x) p + [b_1; ...; b_m]`` (3m,) [m], paper 1 (2)."""
    return (np.asarray(p_W) + attachment_vectors_W(R_WL, b_L)).reshape(-1)


def N_matrix(n_W: Array) -> Array:
    """Block-diagonal matrix of cable directions N (3m, m), paper 1 eq. (3)."""
    n = np.asarray(n_W)
    m = n.shape[0]
    N = np.zeros((3 * m, m))
    idx = np.arange(m)
    for k in range(3):
        N[3 * idx + k, idx] = n[:, k]
    return N


def xi_jacobian(b_W: Array) -> Array:
    """``d xi / d x`` (3m, 6): row block i is ``[I_3, -[b_i]x]`` (paper 1, proof of Prop. 1)."""
    b = np.asarray(b_W)
    m = b.shape[0]
    G = np.zeros((m, 3, 6))
    G[:, :, :3] = np.eye(3)
    G[:, 0, 4], G[:, 0, 5] = b[:, 2], -b[:, 1]
    G[:, 1, 3], G[:, 1, 5] = -b[:, 2], b[:, 0]
    G[:, 2, 3], G[:, 2, 4] = b[:, 1], -b[:, 0]
    return G.reshape(3 * m, 6)


def J_R(n_W: Array, b_W: Array) -> Array:
    """Range-space Jacobian (m, 6), paper 1 eq. (12): row i = ``[n_i^T, (b_i x n_i)^T]``.

    Equals the CDPR Jacobian J of (14): ``rhodot_i = J_R,i xdot`` for fixed anchors.
    """
    n = np.asarray(n_W, dtype=float)
    J = np.empty((n.shape[0], 6))
    J[:, :3] = n
    J[:, 3:] = cross_rows(np.asarray(b_W, dtype=float), n)
    return J


def wrench_matrix(n_W: Array, b_W: Array) -> Array:
    """``W = J_R^T`` (6, m): payload wrench ``[force_W; torque_W about O_L] = W t`` (15), (24)."""
    return J_R(n_W, b_W).T


def J_K(n_W: Array, b_W: Array) -> Array:
    """Null-space Jacobian (3m, 6), paper 1 eq. (13): ``(I - N N^T) dxi/dx``."""
    n = np.asarray(n_W)
    m = n.shape[0]
    G = xi_jacobian(b_W).reshape(m, 3, 6)
    P = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
    return np.einsum("mij,mjk->mik", P, G).reshape(3 * m, 6)


# ---------------------------------------------------------------------------------------------
# internal motions: (29), (30), fixed in world
# ---------------------------------------------------------------------------------------------
class InternalMotionMode(IntEnum):
    """Internal-motion behaviours (values match cable_transport_msgs/InternalMotion)."""

    RIGID_WITH_PAYLOAD = 0
    SHRINK_BLOOM = 1
    FIXED_WORLD = 2


def rigid_with_payload(n_W: Array, omega_W: Array, omegadot_W: Array) -> tuple[Array, Array]:
    """Cables fixed in the payload frame, paper 1 eq. (30).

    ``ndot = omega x n``, ``nddot = omegadot x n + omega x ndot``; n_W (m, 3), omega (3,).
    """
    n = np.asarray(n_W, dtype=float)
    SwT = skew3(omega_W).T  # w x v_i = v_i @ [w]x^T for all rows
    ndot = n @ SwT
    nddot = n @ skew3(omegadot_W).T + ndot @ SwT
    return ndot, nddot


def shrink_bloom(n_W: Array, alpha: float, alpha_dot: float = 0.0) -> tuple[Array, Array]:
    """Shrink (alpha > 0) / bloom (alpha < 0) the formation, paper 1 eq. (29).

    ``omega_n = alpha (n x e3)`` gives ``ndot = alpha (e3 - n_z n)``: the cable rotates in the
    vertical plane through n, toward e3 for alpha > 0, at angular rate ``alpha sin(angle to e3)``
    [rad/s]. ``nddot = alphadot (e3 - n_z n) - alpha (ndot_z n + n_z ndot)`` (exact derivative,
    equal to (29)'s ``omegadot_n x n + omega_n x ndot`` with omegadot_n differentiated fully).
    """
    n = np.asarray(n_W)
    nz = n[:, 2:3]
    t = _E3 - nz * n
    ndot = alpha * t
    nddot = alpha_dot * t - alpha * (ndot[:, 2:3] * n + nz * ndot)
    return ndot, nddot


def fixed_world(n_W: Array) -> tuple[Array, Array]:
    """Cable directions constant in the world frame: ``ndot = nddot = 0``."""
    z = np.zeros_like(np.asarray(n_W, dtype=float))
    return z, z.copy()


def internal_motion(
    mode: int, n_W: Array, alpha: float, omega_W: Array, omegadot_W: Array, alpha_dot: float = 0.0
) -> tuple[Array, Array]:
    """Dispatch on :class:`InternalMotionMode`; returns ``(ndot_W, nddot_W)`` each (m, 3)."""
    mode = InternalMotionMode(int(mode))
    if mode == InternalMotionMode.RIGID_WITH_PAYLOAD:
        return rigid_with_payload(n_W, omega_W, omegadot_W)
    if mode == InternalMotionMode.SHRINK_BLOOM:
        return shrink_bloom(n_W, alpha, alpha_dot)
    return fixed_world(n_W)


# ---------------------------------------------------------------------------------------------
# Proposition 1
# ---------------------------------------------------------------------------------------------
def anchor_kinematics(
    p_W: Array,
    R_WL: Array,
    xdot: Array,
    xddot: Array,
    b_L: Array,
    rho: Array,
    n_W: Array,
    ndot_W: Array,
    nddot_W: Array,
) -> tuple[Array, Array, Array]:
    """Anchor positions, velocities, accelerations (each (m, 3)) from paper 1, Prop. 1.

    ``a = xi + N rho`` (2); ``adot = chidot_R + chidot_K`` (8) + (10); ``addot = chiddot_R +
    chiddot_K`` with the corrected (9) + (11) (module docstring), which sum to ::

        addot_i = pddot + omegadot x b_i + omega x (omega x b_i) + rho_i nddot_i

    (the apparent-acceleration terms ``+-N Ndot^T (xidot - chidot)`` cancel in the sum). Inputs:
    xdot = [pdot_W, omega_W] (6,), xddot = [pddot_W, omegadot_W] (6,), rho (m,), n/ndot/nddot
    (m, 3) with unit n and ``n . ndot = 0``. Use :func:`anchor_kinematics_components` for the
    R(N)/K(N) split.
    """
    xdot = np.asarray(xdot, dtype=float)
    xddot = np.asarray(xddot, dtype=float)
    w, wd = xdot[3:], xddot[3:]
    b = attachment_vectors_W(R_WL, b_L)
    r = np.asarray(rho, dtype=float)[:, None]
    SwT = skew3(w).T  # w x v_i = v_i @ [w]x^T for all rows
    wxb = b @ SwT
    a = p_W + b + r * n_W
    adot = xdot[:3] + wxb + r * ndot_W
    addot = xddot[:3] + b @ skew3(wd).T + wxb @ SwT + r * nddot_W
    return a, adot, addot


def anchor_kinematics_components(
    R_WL: Array,
    xdot: Array,
    xddot: Array,
    b_L: Array,
    rho: Array,
    n_W: Array,
    ndot_W: Array,
    nddot_W: Array,
) -> dict[str, Array]:
    """Range/null-space split of Prop. 1 as stacked (3m,) vectors (diagnostics and tests).

    Keys: ``chidot_R`` (8), ``chidot_K`` (10), ``chiddot_R`` (9, corrected), ``chiddot_K``
    (11, corrected), ``chiddot_R_printed`` and ``chiddot_K_printed`` (the paper's (9), (11)
    without the centripetal term, kept to document the discrepancy).
    """
    xdot = np.asarray(xdot, dtype=float)
    xddot = np.asarray(xddot, dtype=float)
    w = xdot[3:]
    b = attachment_vectors_W(R_WL, b_L)
    n = np.asarray(n_W)
    N = N_matrix(n)
    Ndot = N_matrix(ndot_W)
    Nddot = N_matrix(nddot_W)
    r = np.asarray(rho, dtype=float)
    JR, JK = J_R(n, b), J_K(n, b)
    G = xi_jacobian(b)
    xidot = G @ xdot
    chidot = xidot + Ndot @ r
    c = cross(w, cross(w, b)).reshape(-1)
    app = N @ (Ndot.T @ (xidot - chidot))  # apparent acceleration, Remark 3
    P_K = np.eye(3 * len(n)) - N @ N.T
    chidot_R = N @ (JR @ xdot)
    chidot_K = Ndot @ r + JK @ xdot
    R_pr = N @ (JR @ xddot) + app
    K_pr = Nddot @ r + JK @ xddot - app
    return {
        "chidot_R": chidot_R,
        "chidot_K": chidot_K,
        "chiddot_R": R_pr + N @ (N.T @ c),
        "chiddot_K": K_pr + P_K @ c,
        "chiddot_R_printed": R_pr,
        "chiddot_K_printed": K_pr,
    }


# ---------------------------------------------------------------------------------------------
# forward kinematics by integrating N (Remark 5)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FormationState:
    """Formation state of Remark 5: n_W (m, 3) unit cable directions (world frame)."""

    n_W: Array

    def __post_init__(self) -> None:
        n = np.array(self.n_W, dtype=float)
        n.setflags(write=False)
        object.__setattr__(self, "n_W", n)


def _normalize_rows(n: Array) -> Array:
    nn = np.sqrt((n * n).sum(axis=1))
    return n / np.where(nn > 1e-300, nn, 1.0)[:, None]


def _shrink_bloom_flow(n: Array, s: float) -> Array:
    """Exact flow of ``ndot = alpha (e3 - n_z n)`` for ``s = integral of alpha dt``.

    The polar angle theta from e3 obeys ``thetadot = -alpha sin(theta)`` so
    ``tan(theta/2) = tan(theta0/2) exp(-s)``; the azimuth is unchanged.
    """
    nz = np.clip(n[:, 2], -1.0, 1.0)
    h = n.copy()
    h[:, 2] = 0.0
    hn = np.sqrt(np.einsum("ij,ij->i", h, h))
    ok = hn > 1e-15  # exactly vertical cables are fixed points of the flow
    theta0 = np.arctan2(hn, nz)
    theta = 2.0 * np.arctan(np.tan(0.5 * theta0) * math.exp(-s))
    u = h / np.where(ok, hn, 1.0)[:, None]
    out = np.sin(theta)[:, None] * u
    out[:, 2] = np.cos(theta)
    return np.where(ok[:, None], out, n)


def formation_step(
    state: FormationState,
    mode: int,
    alpha: float,
    omega_W: Array,
    omegadot_W: Array,
    dt: float,
    alpha_dot: float = 0.0,
) -> FormationState:
    """Integrate the cable directions N over dt (Remark 5), keeping them unit length.

    RIGID_WITH_PAYLOAD: ``n <- exp([omega_mid dt]x) n`` with ``omega_mid = omega + omegadot
    dt / 2`` (exact for constant omegadot about a fixed axis, 2nd order otherwise);
    SHRINK_BLOOM: the exact flow of (29) with ``alpha_mid = alpha + alphadot dt / 2``;
    FIXED_WORLD: unchanged. The result is re-normalised, so the anchors built from it with
    ``a = p + R b + rho n`` (:func:`anchors_from_formation`) satisfy (2) exactly at every step
    however long the run: no drift of cable lengths is possible by construction.
    """
    mode = InternalMotionMode(int(mode))
    n = np.asarray(state.n_W, dtype=float)
    if mode == InternalMotionMode.RIGID_WITH_PAYLOAD:
        w = np.asarray(omega_W, dtype=float) + 0.5 * dt * np.asarray(omegadot_W, dtype=float)
        n = n @ exp3(w * dt).T  # Rodrigues, same formula as geometry.so3_exp
    elif mode == InternalMotionMode.SHRINK_BLOOM:
        n = _shrink_bloom_flow(n, (alpha + 0.5 * alpha_dot * dt) * dt)
    return FormationState(_normalize_rows(n))


def anchors_from_formation(
    p_W: Array, R_WL: Array, b_L: Array, rho: Array, n_W: Array
) -> Array:
    """Forward kinematics (2): anchors ``a_i = p + R b_i + rho_i n_i`` (m, 3) [m]."""
    return np.asarray(p_W) + attachment_vectors_W(R_WL, b_L) + np.asarray(rho)[:, None] * n_W


__all__ = [
    "attachment_vectors_W", "cable_geometry", "xi_vector", "N_matrix", "xi_jacobian", "J_R",
    "J_K", "wrench_matrix", "InternalMotionMode", "rigid_with_payload", "shrink_bloom",
    "fixed_world", "internal_motion", "anchor_kinematics", "anchor_kinematics_components",
    "FormationState", "formation_step", "anchors_from_formation",
]
