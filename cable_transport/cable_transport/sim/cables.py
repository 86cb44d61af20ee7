"""Unilateral cables: the tension LCP, the slack-to-taut impulse and the constraint projection.

All three problems share the SPD "cable compliance" matrix of the taut set S,
``A = diag(1/m_i) + J M^-1 J^T`` (J rows ``[n_i^T, (b_i x n_i)^T]`` of J_R, paper 1 eq. (12);
M the payload mass matrix about O_L with the welded ground inertia merged, see dynamics.py):

* tensions (each evaluation): ``t >= 0, A t - b >= 0, t.(A t - b) = 0`` (a cable pulls only
  while it would otherwise stretch);
* impulses (after a step, cables at their length): ``P >= 0, A P - c >= 0, P.(A P - c) = 0``
  with ``c_i = phid_i + e_i max(phid_i, 0)``; for a cable that just reached its length
  e_i = restitution (Newton's law along the cable: phid_after = -e phid_before), for a cable
  that was already taut e_i = 0 (this is the velocity projection);
* position projection: the minimum-mass-norm correction ``dq = -M^-1 J_full^T A^-1 phi``
  (Gauss-Newton on phi = 0), which moves neither the centre of mass nor (to first order)
  the angular momentum.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._vec import cross
from ..geometry import skew
from .layout import unpack
from .params import SimParams

Array = NDArray[np.float64]


def solve_lcp(
    A: Array, b: Array, active0: NDArray[np.bool_] | None = None, max_iter: int | None = None
) -> tuple[Array, NDArray[np.bool_], int]:
    """Solve the LCP ``x >= 0, w = A x - b >= 0, x.w = 0`` for SPD A (k,k) (exact, unique).

    Active-set (principal pivoting) iteration warm-started at ``active0``: block pivots for the
    first k iterations, then Murty's least-index single pivots (finite for P-matrices).
    Returns (x (k,), active (k,) bool, iterations).
    """
    k = b.shape[0]
    act = np.ones(k, dtype=bool) if active0 is None else np.array(active0, dtype=bool)
    eps = 1e-12 * (1.0 + float(np.max(np.abs(b))) if k else 1.0)
    limit = max_iter if max_iter is not None else 4 * k + 10
    x = np.zeros(k)
    for it in range(1, limit + 1):
        x = np.zeros(k)
        idx = np.flatnonzero(act)
        if idx.size:
            x[idx] = np.linalg.solve(A[np.ix_(idx, idx)], b[idx])
        w = A @ x - b
        bad = (act & (x < -eps)) | (~act & (w < -eps))
        if not bad.any():
            np.maximum(x, 0.0, out=x)
            return x, act, it
        if it <= k:
            act ^= bad
        else:
            j = int(np.flatnonzero(bad)[0])
            act[j] = not act[j]
    np.maximum(x, 0.0, out=x)
    return x, act, limit


def cable_state(P: SimParams, p: Array, R: Array, v: Array, w: Array, a: Array, va: Array
                ) -> tuple[Array, Array, Array, Array]:
    """Per cable: unit direction n (m,3) from B_i to A_i, attachment b_W (m,3), residual
    phi = |l| - rho (m,) [m] and elongation rate phid = n.ldot (m,) [m/s]."""
    bW = P.b_L @ R.T
    l = a - p - bW
    d = np.sqrt(np.sum(l * l, axis=1))
    n = l / d[:, None]
    ldot = va - v - cross(np.broadcast_to(w, bW.shape), bW)
    return n, bW, d - P.rho, np.sum(n * ldot, axis=1)


def compliance(P: SimParams, M: Array, n: Array, bW: Array, S: NDArray[np.intp]
               ) -> tuple[Array, Array]:
    """(A (k,k), M^-1 J^T (6,k)) for the cables S."""
    J = np.concatenate([n[S], cross(bW[S], n[S])], axis=1)
    MiJt = np.linalg.solve(M, J.T)
    A = J @ MiJt
    A[np.diag_indices_from(A)] += 1.0 / P.mu[S]
    return A, MiJt


def mass_matrix(P: SimParams, R: Array) -> Array:
    """Payload mass matrix about O_L (6,6) with the welded ground inertia merged."""
    mL = P.mass_L
    c = R @ P.com_L
    Cx = skew(c)
    M = np.zeros((6, 6))
    M[:3, :3] = mL * np.eye(3)
    M[:3, 3:] = -mL * Cx
    M[3:, :3] = mL * Cx
    M[3:, 3:] = R @ P.J_L @ R.T - mL * (Cx @ Cx)
    for g in range(P.G):
        r = R @ P.grasp_L[g]
        T = np.eye(6)
        T[:3, 3:] = -skew(r)
        M += T.T @ P.M_g[g] @ T
    return M


def _rot_exp(phi: Array) -> Array:
    from ..geometry import so3_exp

    return so3_exp(phi)


MAX_PROJECTION_ITERATIONS = 8


def post_step(
    P: SimParams, restitution: float, projection: bool, projection_tol: float,
    slack_velocity_tol: float, y: Array, taut_prev: NDArray[np.bool_], contact_tol: float = 0.0,
    settle_velocity: Array | float = 0.0,
) -> tuple[Array, NDArray[np.bool_], Array, int, int, Array]:
    """Slack/taut transitions, impulses and projections after an integration step (in place).

    Contact: a slack cable with phi >= -contact_tol that is not separating (phid >
    -slack_velocity_tol), or any slack cable longer than its length, has reached its length
    (contact_tol > 0 only at a located crossing time). It joins the set S of cables whose
    constraint is enforced.

    Position projection (``projection``): Gauss-Newton on phi_S = 0 with the minimum-mass-norm
    correction, the active set recomputed after every iteration: a slack cable that the
    correction stretched beyond its length (phi > projection_tol) joins S, as a contact
    (issue 16: a set fixed before the first move left such cables over-long and flagged slack).

    Velocity: the impulse LCP of the module docstring on S. Settling rule (as the "bounce
    velocity" threshold of rigid-body engines): a contact whose approach speed phid_i is below
    ``settle_velocity`` (scalar or (m,) [m/s]; the integrator passes what the free relative
    motion adds to the approach speed in one step, at least g dt) is inelastic (e_i = 0), so a
    cable that comes to rest on its length joins the taut set instead of micro-bouncing.

    Events: a cable that reaches its length is a taut event; a cable that was taut or just
    reached its length and ends separating is a slack event (a bounce is one of each).

    Returns (y, taut (m,), impulse (m,) [N s], slack_events, taut_events, residual (m,) [m]).
    """
    m = P.m
    p, R, v, w, a, RB, va, wB, thr, tq = unpack(y, m)
    n, bW, phi, phid = cable_state(P, p, R, v, w, a, va)
    settle = np.broadcast_to(np.asarray(settle_velocity, dtype=float), (m,))
    v_leave = np.maximum(settle, slack_velocity_tol)
    newly = ~taut_prev & (((phi >= -contact_tol) & (phid > -v_leave)) | (phi > 0.0))
    # a taut cable that got shorter and keeps shortening faster than it settles has gone slack
    leaving = taut_prev & (phi < 0.0) & (phid < -v_leave)
    C = (taut_prev & ~leaving) | newly
    impulse = np.zeros(m)
    M = None
    if projection:
        for it in range(MAX_PROJECTION_ITERATIONS):
            over = ~C & (phi > projection_tol)  # stretched by the last correction: joins S
            if over.any():
                newly |= over & ~taut_prev
                leaving &= ~over
                C |= over
            S = np.flatnonzero(C)
            if S.size == 0 or (np.max(np.abs(phi[S])) <= (projection_tol if it == 0 else 1e-13)
                               and not over.any()):
                break
            M = mass_matrix(P, R)
            A, MiJt = compliance(P, M, n, bW, S)
            lam = np.linalg.solve(A, phi[S])
            dx = MiJt @ lam
            p += dx[:3]
            R[:] = _rot_exp(dx[3:]) @ R
            a[S] -= n[S] * (lam / P.mu[S])[:, None]
            n, bW, phi, phid = cable_state(P, p, R, v, w, a, va)
    S = np.flatnonzero(C)
    if S.size == 0:
        return y, C, impulse, int(leaving.sum()), 0, phi
    e_S = np.where(newly[S] & (phid[S] > settle[S]), restitution, 0.0)
    c = phid[S] + e_S * np.maximum(phid[S], 0.0)
    if np.any(c > 0.0):
        if M is None:
            M = mass_matrix(P, R)
        A, MiJt = compliance(P, M, n, bW, S)
        Pi, _, _ = solve_lcp(A, c, c > 0.0)
        if projection or newly.any():
            dv = MiJt @ Pi
            v += dv[:3]
            w += dv[3:]
            va[S] -= n[S] * (Pi / P.mu[S])[:, None]
            impulse[S] = Pi
            phid[S] = phid[S] - A @ Pi
    taut = C.copy()
    taut[S] = phid[S] > -v_leave[S]
    slack_events = int(((taut_prev | newly) & ~taut).sum())
    taut_events = int(newly.sum())  # cables that reached their length (a jerk)
    return y, taut, impulse, slack_events, taut_events, phi


__all__ = ["solve_lcp", "cable_state", "compliance", "mass_matrix", "post_step", "MAX_PROJECTION_ITERATIONS"]
