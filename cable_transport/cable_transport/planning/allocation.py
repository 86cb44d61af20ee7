"""The load allocation behind the stage cost of paper 2: the QP (33) in u, and its exact reduction.

Stage cost (29)-(30):
``l = gamma_1 |h_{o,a} - h_o|^2 + gamma_2 |[h_c; h_g]|^2 + gamma_3 V(D)^{-1}``.

**The reduction.** At step k the object's motion is prescribed and the state (phi, phidot) plus
the next state fix every body's acceleration (constraint 2) of (33)). With the UAV thrust a free
vector (the flat-output reading of Remark 3: the attitude follows the thrust; with a *fixed*
attitude the translational equation (3) would pin t_i and the QP would have no freedom), the set
of constraint wrenches that u can produce under constraint 2) is exactly
``{(t, h_g) : W t + G_g h_g = h_{o,d}}`` -- every tension vector and every grasp wrench that
balance the object, whatever phidot and phiddot are (the UAVs' thrusts and the ground inputs
absorb the accelerations: ``u_a,i = m_i (pddot_a,i - g) + t_i c_i``,
``u_g = M_g vdot_g + h_g``). Since ``h_{o,a} - h_o = -h_{o,g} = -G_g h_g`` and
``|h_c|^2 = |t|^2``, (33) becomes

``min_{t, h_g} gamma_1 |G_g h_g|^2 + gamma_2 (|t|^2 + |h_g|^2)``
``s.t. W t + G_g h_g = h_{o,d},  t_min <= t <= t_max``,

and, eliminating h_g (G_g has full row rank as soon as N_g >= 1: G(r) is invertible), with
``w = h_{o,d} - W t`` and ``h_g = G_g^T (G_g G_g^T)^{-1} w``:

``min_t gamma_2 |t|^2 + w^T Q w,   Q = gamma_1 I + gamma_2 (G_g G_g^T)^{-1}``,  over the box.

So l depends on (k, phi) only, never on phidot or phiddot: that is what makes the planner fast.
Everything is also equivariant under the object's rotation (``W = diag(R_o, R_o) W^o``, same for
G_g), so the Hessian depends on phi only and the linear term on h^o_{o,d}(k) only. The test
``test_planning_allocation`` checks the reduction against the full QP in u built from the
Udwadia-Kalaba maps (:func:`full_qp_in_u`) on random (k, phi, phidot, phiddot).

With N_g = 0 or bounds on the ground inputs, h_g cannot be eliminated in closed form and
:func:`allocation_clarabel` solves the QP in (t, h_g) directly.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import clarabel
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

Array = NDArray[np.float64]

_OK = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)


@dataclass(frozen=True)
class Weights:
    """gamma_1, gamma_2, gamma_3 of eq. (29) (>= 0, gamma_1 + gamma_2 > 0)."""

    g1: float
    g2: float
    g3: float


def q_matrix(Gg: Array, w: Weights) -> Array:
    """Q = gamma_1 I + gamma_2 (G_g G_g^T)^{-1} (6, 6) of the reduced cost; Gg (6, 6 N_g), N_g >= 1."""
    return w.g1 * np.eye(6) + w.g2 * np.linalg.inv(Gg @ Gg.T)


def reduced_hessian(W: Array, Q: Array, w: Weights) -> Array:
    """H = 2 (gamma_2 I + W^T Q W) of ``1/2 t^T H t + f^T t``; W (P, 6, N_a) -> (P, N_a, N_a)."""
    na = W.shape[-1]
    return 2.0 * (w.g2 * np.eye(na) + np.einsum("pia,pib->pab", Q @ W, W))


def reduced_linear(W: Array, Q: Array, h: Array) -> Array:
    """f = -2 W^T Q h: W (P, 6, N_a), h (K, 6) -> (K, P, N_a)."""
    QW = Q @ W  # (P, 6, N_a)
    return -2.0 * np.einsum("pia,ki->kpa", QW, h, optimize=True)


def box_qp_batch(H: Array, f: Array, lo: Array, hi: Array) -> tuple[Array, Array]:
    """Exact minimisers of ``1/2 x^T H_p x + f_kp^T x`` over ``lo <= x <= hi`` for many small
    problems sharing P Hessians.

    H (P, n, n) positive definite, f (K, P, n), lo/hi (n,) -> x (K, P, n), ok (K, P).
    Active-set enumeration: for each pattern (every x_i free, at lo or at hi; fewest active
    first) the equality-constrained minimiser is computed for the problems still open and
    accepted where it satisfies every KKT condition (primal bounds, multiplier signs) to 1e-9
    relative. A strictly convex problem has exactly one KKT point, so the result is exact; a
    problem left open (H not positive definite) has ``ok`` False and x NaN.
    """
    K, P, n = f.shape
    x = np.full((K, P, n), np.nan)
    ok = np.zeros((K, P), dtype=bool)
    patterns = sorted(product((0, -1, 1), repeat=n), key=lambda p: sum(v != 0 for v in p))
    Hscale = np.abs(H).max(axis=(1, 2)) * max(1.0, float(np.abs(hi).max()))
    scale = 1e-9 * (1.0 + np.abs(f).max(axis=2) + Hscale[None, :])
    for pat in patterns:
        kk, pp = np.nonzero(~ok)
        if kk.size == 0:
            break
        pat = np.array(pat)
        F = np.flatnonzero(pat == 0)
        B = np.flatnonzero(pat != 0)
        xb = np.where(pat[B] < 0, lo[B], hi[B])
        xt = np.empty((kk.size, n))
        xt[:, B] = xb
        Hs = H[pp]
        if F.size:
            HFF = H[:, F[:, None], F[None, :]]
            Kinv = np.linalg.pinv(HFF) if np.any(np.linalg.det(HFF) <= 0.0) else np.linalg.inv(HFF)
            rhs = f[kk, pp][:, F] + (Hs[:, F][:, :, B] @ xb if B.size else 0.0)
            xt[:, F] = -np.einsum("nij,nj->ni", Kinv[pp], rhs)
        s = scale[kk, pp][:, None]
        good = np.all((xt >= lo - s) & (xt <= hi + s), axis=1)
        if B.size:
            g = np.einsum("nij,nj->ni", Hs[:, B], xt) + f[kk, pp][:, B]
            gb = g * np.where(pat[B] < 0, 1.0, -1.0)  # >= 0 at a lower, <= 0 at an upper bound
            good &= np.all(gb >= -s, axis=1)
        x[kk[good], pp[good]] = np.clip(xt[good], lo, hi)
        ok[kk[good], pp[good]] = True
    return x, ok


def _clarabel_qp(P: Array, q: Array, Aeq: Array, beq: Array, G: Array, hvec: Array) -> Array | None:
    """min 1/2 x'Px + q'x s.t. Aeq x = beq, G x <= h; None when infeasible or not solved."""
    A = np.vstack([Aeq, G])
    b = np.concatenate([beq, hvec])
    cones = ([clarabel.ZeroConeT(Aeq.shape[0])] if Aeq.shape[0] else []) + (
        [clarabel.NonnegativeConeT(G.shape[0])] if G.shape[0] else [])
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
    s.max_iter = 200
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(P)), q, sp.csc_matrix(A), b, cones, s).solve()
    x = np.asarray(sol.x, dtype=float)
    if sol.status in _OK and np.all(np.isfinite(x)):
        return x
    return None


@dataclass(frozen=True)
class Allocation:
    """A solved allocation: ``ok`` False means infeasible (then t, h_g are NaN, cost inf).

    t (N_a,) [N]; h_g (6 N_g,) [N, N m]; cost: the first two terms of (29) [N^2].
    """

    ok: bool
    t: Array
    h_g: Array
    cost: float


def allocation_clarabel(W: Array, Gg: Array, h_d: Array, t_lo: Array, t_hi: Array, w: Weights,
                        hg_lo: Array | None = None, hg_hi: Array | None = None) -> Allocation:
    """The QP in (t, h_g) of the module docstring, solved directly (any N_g, optional h_g box).

    W (6, N_a), Gg (6, 6 N_g), h_d (6,), bounds (N_a,) and optionally (6 N_g,).
    """
    na, ngg = W.shape[1], Gg.shape[1]
    P = np.zeros((na + ngg, na + ngg))
    P[:na, :na] = 2.0 * w.g2 * np.eye(na)
    P[na:, na:] = 2.0 * (w.g1 * Gg.T @ Gg + w.g2 * np.eye(ngg))
    q = np.zeros(na + ngg)
    Aeq = np.hstack([W, Gg])
    I = np.eye(na + ngg)
    G = [I[:na], -I[:na]]
    hv = [t_hi, -t_lo]
    if hg_lo is not None:
        G += [I[na:], -I[na:]]
        hv += [hg_hi, -hg_lo]
    x = _clarabel_qp(P, q, Aeq, h_d, np.vstack(G), np.concatenate(hv))
    if x is None or np.abs(Aeq @ x - h_d).max() > 1e-6 * (1.0 + np.abs(h_d).max()):
        return Allocation(False, np.full(na, np.nan), np.full(ngg, np.nan), float("inf"))
    t, hg = np.clip(x[:na], t_lo, t_hi), x[na:]
    return Allocation(True, t, hg, float(0.5 * x @ P @ x))


def reduced_cost(t: Array, W: Array, Q: Array, h_d: Array, w: Weights) -> float:
    """gamma_2 |t|^2 + (h_d - W t)^T Q (h_d - W t): the first two terms of (29) at the optimal h_g."""
    r = h_d - W @ t
    return float(w.g2 * t @ t + r @ Q @ r)


def ground_wrenches(W: Array, Gg: Array, h_d: Array, t: Array) -> Array:
    """h_g = G_g^T (G_g G_g^T)^{-1} (h_d - W t) (6 N_g,): the minimum-norm grasp wrenches."""
    return Gg.T @ np.linalg.solve(Gg @ Gg.T, h_d - W @ t)


def full_qp_in_u(cw, M: Array, B: Array, n: Array, vdot: Array, h_d: Array, Ga: Array, w: Weights,
                 t_lo: Array, t_hi: Array) -> tuple[float, Array | None]:
    """The QP (33) in u, as printed: the reference the reduction is tested against.

    cw: the :class:`~cable_transport.hetero.model.ConstraintWrenches` of the state; M, B, n:
    eqs. (17)-(18); vdot (n_v,): the accelerations the transition prescribes (constraint 2));
    h_d (6,): h_{o,d}; Ga (6, 6 N_a): bar G_a. Minimises
    ``gamma_1 |bar G_a (theta_c - Theta_c u) - h_d|^2 + gamma_2 |[theta_c; theta_g] - [Theta_c; Theta_g] u|^2``
    subject to ``M^{-1} (B u - n - (theta - Theta u)) = vdot`` (redundant rows removed by SVD)
    and the tension bounds of (24). Returns (cost without the gamma_3 term, u or None).
    """
    Minv = np.linalg.inv(M)
    E = Minv @ (B + cw.Theta)
    e = vdot + Minv @ (n + cw.theta)
    U, s, Vt = np.linalg.svd(E, full_matrices=False)
    r = int(np.sum(s > 1e-10 * s[0]))
    Aeq, beq = (U[:, :r].T @ E), (U[:, :r].T @ e)
    Ca = Ga @ cw.Theta_c
    ca = Ga @ cw.theta_c - h_d
    Th = np.vstack([cw.Theta_c, cw.Theta_g])
    th = np.concatenate([cw.theta_c, cw.theta_g])
    P = 2.0 * (w.g1 * Ca.T @ Ca + w.g2 * Th.T @ Th)
    q = -2.0 * (w.g1 * Ca.T @ ca + w.g2 * Th.T @ th)
    # t = tension0 - Tension u within [t_lo, t_hi]
    G = np.vstack([-cw.Tension, cw.Tension])
    hv = np.concatenate([t_hi - cw.tension0, cw.tension0 - t_lo])
    nu = B.shape[1]
    x = _clarabel_qp(P + 1e-12 * np.eye(nu), q, Aeq, beq, G, hv)
    if x is None:
        return float("inf"), None
    cost = w.g1 * float(np.sum((ca - Ca @ x) ** 2)) + w.g2 * float(np.sum((th - Th @ x) ** 2))
    return cost, x
