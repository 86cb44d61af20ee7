"""Compiled (numba, ``cache=True``) building blocks of the simulator kernel: small vector helpers,
hand-rolled SPD solves, the tension/impulse LCP, the payload mass matrix, and the cables after
the step (cable state, compliance, post-step impulse/projection, residual).

Mirror of the numpy reference cables.py (and dynamics.payload_terms for the mass matrix);
used by kernel_rk4.py (RK4 engine) and kernel.py (engine adapter, onboard attitude loop).
Also home of the numba import guard: ``AVAILABLE`` is False when numba is not importable,
and ``njit`` is then a no-op decorator.

Note (numba caching): a cached kernel that calls a function of ANOTHER module is not
recompiled when only that other module changes. After editing this file, delete the stale
caches (``rm sim/__pycache__/kernel*.nbi sim/__pycache__/kernel*.nbc``) before trusting the
kernel-vs-reference tests.
"""

from __future__ import annotations

import math

import numpy as np

try:  # pragma: no cover - depends on the environment
    from numba import njit

    AVAILABLE = True
except ImportError:  # pragma: no cover
    AVAILABLE = False

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        def deco(f):
            return f

        return deco if not (args and callable(args[0])) else args[0]


# ---------------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _mv3(R, x):
    return (R[0, 0] * x[0] + R[0, 1] * x[1] + R[0, 2] * x[2],
            R[1, 0] * x[0] + R[1, 1] * x[1] + R[1, 2] * x[2],
            R[2, 0] * x[0] + R[2, 1] * x[1] + R[2, 2] * x[2])


@njit(cache=True)
def _skew(v):
    """[v]x (3,3) of a 3-vector."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@njit(cache=True)
def _grasp_T(r):
    """Twist map of a welded grasp at r_g (world): v_g = T_g xdot, T_g = [[I, -[r_g]x], [0, I]]."""
    T = np.eye(6)
    T[0, 4], T[0, 5] = r[2], -r[1]
    T[1, 3], T[1, 5] = -r[2], r[0]
    T[2, 3], T[2, 4] = r[1], -r[0]
    return T


@njit(cache=True)
def _chol(A):
    """Lower Cholesky factor of A (n,n) and whether A is SPD to round-off."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            return L, False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return L, True


@njit(cache=True)
def _chol_solve_col(L, X, c):
    """Overwrite column c of X with L^-T L^-1 X[:, c]."""
    n = L.shape[0]
    for i in range(n):
        s = X[i, c]
        for k in range(i):
            s -= L[i, k] * X[k, c]
        X[i, c] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = X[i, c]
        for k in range(i + 1, n):
            s -= L[k, i] * X[k, c]
        X[i, c] = s / L[i, i]


@njit(cache=True)
def _spd_solve(A, B):
    """Solve A x = B for SPD A (n,n) by Cholesky (no LAPACK call overhead); B (n,)."""
    L, ok = _chol(A)
    if not ok:
        return np.linalg.solve(A, B)  # not SPD to round-off: general solver
    X = B.copy().reshape(B.shape[0], 1)
    _chol_solve_col(L, X, 0)
    return X[:, 0]


@njit(cache=True)
def _spd_solve_mat(A, B):
    """Solve A X = B (n,k) for SPD A: one factorisation for all k columns (same arithmetic
    per column as :func:`_spd_solve`)."""
    L, ok = _chol(A)
    if not ok:
        return np.linalg.solve(A, B)
    X = B.copy()
    for c in range(B.shape[1]):
        _chol_solve_col(L, X, c)
    return X


@njit(cache=True)
def _lcp(A, b, act):
    """x >= 0, A x - b >= 0, complementarity; A SPD (k,k); act warm start (modified)."""
    k = b.shape[0]
    x = np.zeros(k)
    if k == 0:
        return x, 0
    bmax = 0.0
    for i in range(k):
        bmax = max(bmax, abs(b[i]))
    eps = 1e-12 * (1.0 + bmax)
    limit = 4 * k + 10
    it = 0
    for it in range(1, limit + 1):
        na = 0
        for i in range(k):
            if act[i]:
                na += 1
        idx = np.empty(na, dtype=np.int64)
        j = 0
        for i in range(k):
            x[i] = 0.0
            if act[i]:
                idx[j] = i
                j += 1
        if na > 0:
            As = np.empty((na, na))
            bs = np.empty(na)
            for r in range(na):
                bs[r] = b[idx[r]]
                for c in range(na):
                    As[r, c] = A[idx[r], idx[c]]
            xs = _spd_solve(As, bs)
            for r in range(na):
                x[idx[r]] = xs[r]
        nbad = 0
        first = -1
        bad = np.zeros(k, dtype=np.bool_)
        for i in range(k):
            if act[i]:
                if x[i] < -eps:
                    bad[i] = True
            else:
                w = -b[i]
                for c in range(k):
                    w += A[i, c] * x[c]
                if w < -eps:
                    bad[i] = True
            if bad[i]:
                nbad += 1
                if first < 0:
                    first = i
        if nbad == 0:
            break
        if it <= k:
            for i in range(k):
                if bad[i]:
                    act[i] = not act[i]
        else:
            act[first] = not act[first]
    for i in range(k):
        if x[i] < 0.0:
            x[i] = 0.0
    return x, it

@njit(cache=True)
def _mass_matrix(R, mL, JL, comL, Mg, gL):
    """Payload mass matrix about O_L with the ground inertia merged; also c and Ic."""
    c = np.array(_mv3(R, comL))
    Ic = np.empty((3, 3))
    RJ = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            RJ[i, j] = R[i, 0] * JL[0, j] + R[i, 1] * JL[1, j] + R[i, 2] * JL[2, j]
    for i in range(3):
        for j in range(3):
            Ic[i, j] = RJ[i, 0] * R[j, 0] + RJ[i, 1] * R[j, 1] + RJ[i, 2] * R[j, 2]
    M = np.zeros((6, 6))
    Cx = _skew(c)
    CC = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            CC[i, j] = Cx[i, 0] * Cx[0, j] + Cx[i, 1] * Cx[1, j] + Cx[i, 2] * Cx[2, j]
    for i in range(3):
        M[i, i] = mL
        for j in range(3):
            M[i, 3 + j] = -mL * Cx[i, j]
            M[3 + i, j] = mL * Cx[i, j]
            M[3 + i, 3 + j] = Ic[i, j] - mL * CC[i, j]
    G = Mg.shape[0]
    for g in range(G):
        T = _grasp_T(R @ gL[g])
        M += T.T @ Mg[g] @ T
    return M, c, Ic


# ---------------------------------------------------------------------------------------------
# cables after the step (mirror of cables.post_step)
MAX_PROJECTION_ITERATIONS = 8  # = cables.MAX_PROJECTION_ITERATIONS

# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _cable_state(y, bL, rho):
    m = rho.shape[0]
    R = y[3:12].copy().reshape(3, 3)
    oa, ov = 18, 18 + 12 * m
    n = np.empty((m, 3))
    bW = np.empty((m, 3))
    phi = np.empty(m)
    phid = np.empty(m)
    w = y[15:18]
    for i in range(m):
        b0, b1, b2 = _mv3(R, bL[i])
        bw = np.array([b0, b1, b2])
        l = y[oa + 3 * i:oa + 3 * i + 3] - y[0:3] - bw
        d = math.sqrt(l[0] ** 2 + l[1] ** 2 + l[2] ** 2)
        wxb = _cross(w[0], w[1], w[2], bw[0], bw[1], bw[2])
        s = 0.0
        for k in range(3):
            n[i, k] = l[k] / d
            bW[i, k] = bw[k]
            s += n[i, k] * (y[ov + 3 * i + k] - y[12 + k] - wxb[k])
        phi[i] = d - rho[i]
        phid[i] = s
    return n, bW, phi, phid


@njit(cache=True)
def _compliance(M, n, bW, S, mu):
    k = S.shape[0]
    J = np.empty((k, 6))
    for s in range(k):
        i = S[s]
        J[s, 0], J[s, 1], J[s, 2] = n[i, 0], n[i, 1], n[i, 2]
        J[s, 3], J[s, 4], J[s, 5] = _cross(bW[i, 0], bW[i, 1], bW[i, 2], n[i, 0], n[i, 1], n[i, 2])
    MiJt = _spd_solve_mat(M, J.T.copy())
    A = J @ MiJt
    for s in range(k):
        A[s, s] += 1.0 / mu[S[s]]
    return A, MiJt


@njit(cache=True)
def _exp(phi):
    th = math.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    Kx = _skew(phi)
    if th < 1e-8:
        return np.eye(3) + Kx + 0.5 * (Kx @ Kx)
    return np.eye(3) + (math.sin(th) / th) * Kx + ((1.0 - math.cos(th)) / (th * th)) * (Kx @ Kx)


@njit(cache=True)
def _post_step(y, taut_prev, contact_tol, e, projection, projection_tol, slack_tol,
               K, bL, rho, mu, JL, comL, Mg, gL, settle):
    """Mirror of cables.post_step (settle (m,) [m/s]: settling speed of each contact)."""
    m = mu.shape[0]
    mL = K[1]
    oa, ov = 18, 18 + 12 * m
    n, bW, phi, phid = _cable_state(y, bL, rho)
    newly = np.zeros(m, dtype=np.bool_)
    leaving = np.zeros(m, dtype=np.bool_)
    C = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        vl = max(settle[i], slack_tol)
        newly[i] = (not taut_prev[i]) and ((phi[i] >= -contact_tol and phid[i] > -vl)
                                           or phi[i] > 0.0)
        leaving[i] = taut_prev[i] and phi[i] < 0.0 and phid[i] < -vl
        C[i] = (taut_prev[i] and not leaving[i]) or newly[i]
    have_M = False
    M = np.zeros((6, 6))
    if projection:
        for it in range(MAX_PROJECTION_ITERATIONS):
            any_over = False
            for i in range(m):
                if (not C[i]) and phi[i] > projection_tol:  # stretched by the last correction
                    any_over = True
                    if not taut_prev[i]:
                        newly[i] = True
                    leaving[i] = False
                    C[i] = True
            ks = 0
            pmax = 0.0
            for i in range(m):
                if C[i]:
                    ks += 1
                    pmax = max(pmax, abs(phi[i]))
            if ks == 0 or (pmax <= (projection_tol if it == 0 else 1e-13) and not any_over):
                break
            S = np.empty(ks, dtype=np.int64)
            j = 0
            for i in range(m):
                if C[i]:
                    S[j] = i
                    j += 1
            R = y[3:12].copy().reshape(3, 3)
            M, c_, Ic_ = _mass_matrix(R, mL, JL, comL, Mg, gL)
            have_M = True
            A, MiJt = _compliance(M, n, bW, S, mu)
            ph = np.empty(ks)
            for s in range(ks):
                ph[s] = phi[S[s]]
            lam = _spd_solve(A, ph)
            dx = MiJt @ lam
            y[0:3] += dx[:3]
            y[3:12] = (_exp(dx[3:].copy()) @ R).ravel()
            for s in range(ks):
                i = S[s]
                for k in range(3):
                    y[oa + 3 * i + k] -= n[i, k] * lam[s] / mu[i]
            n, bW, phi, phid = _cable_state(y, bL, rho)
    ks = 0
    for i in range(m):
        if C[i]:
            ks += 1
    impulse = np.zeros(m)
    if ks == 0:
        n_leave = 0
        for i in range(m):
            if leaving[i]:
                n_leave += 1
        return y, C, impulse, n_leave, 0, phi
    S = np.empty(ks, dtype=np.int64)
    j = 0
    for i in range(m):
        if C[i]:
            S[j] = i
            j += 1
    cvec = np.empty(ks)
    anypos = False
    act = np.empty(ks, dtype=np.bool_)
    any_new = False
    for s in range(ks):
        i = S[s]
        ee = e if (newly[i] and phid[i] > settle[i]) else 0.0
        cvec[s] = phid[i] + ee * max(phid[i], 0.0)
        act[s] = cvec[s] > 0.0
        if cvec[s] > 0.0:
            anypos = True
        if newly[i]:
            any_new = True
    if anypos and (projection or any_new):
        if not have_M:
            R = y[3:12].copy().reshape(3, 3)
            M, c_, Ic_ = _mass_matrix(R, mL, JL, comL, Mg, gL)
        A, MiJt = _compliance(M, n, bW, S, mu)
        Pi, it = _lcp(A, cvec, act)
        dv = MiJt @ Pi
        y[12:18] += dv
        AP = A @ Pi
        for s in range(ks):
            i = S[s]
            impulse[i] = Pi[s]
            phid[i] -= AP[s]
            for k in range(3):
                y[ov + 3 * i + k] -= n[i, k] * Pi[s] / mu[i]
    taut = C.copy()
    n_slack = 0
    n_new = 0
    for s in range(ks):
        i = S[s]
        taut[i] = phid[i] > -max(settle[i], slack_tol)
    for i in range(m):
        if (taut_prev[i] or newly[i]) and not taut[i]:
            n_slack += 1
        if newly[i]:
            n_new += 1
    return y, taut, impulse, n_slack, n_new, phi


@njit(cache=True)
def _min_taut_phid(y, taut, bL, rho):
    """min over the taut cables of phid [m/s] (+inf if none), without temporaries: the cheap
    test of whether any taut cable still shortens (kernel_step._step then computes the
    contact bias from :func:`_rates`)."""
    m = rho.shape[0]
    R = y[3:12]
    oa, ov = 18, 18 + 12 * m
    best = math.inf
    for i in range(m):
        if not taut[i]:
            continue
        b0 = R[0] * bL[i, 0] + R[1] * bL[i, 1] + R[2] * bL[i, 2]
        b1 = R[3] * bL[i, 0] + R[4] * bL[i, 1] + R[5] * bL[i, 2]
        b2 = R[6] * bL[i, 0] + R[7] * bL[i, 1] + R[8] * bL[i, 2]
        l0 = y[oa + 3 * i] - y[0] - b0
        l1 = y[oa + 3 * i + 1] - y[1] - b1
        l2 = y[oa + 3 * i + 2] - y[2] - b2
        d = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        w0, w1, w2 = _cross(y[15], y[16], y[17], b0, b1, b2)
        s = (l0 * (y[ov + 3 * i] - y[12] - w0) + l1 * (y[ov + 3 * i + 1] - y[13] - w1)
             + l2 * (y[ov + 3 * i + 2] - y[14] - w2)) / d
        best = min(best, s)
    return best


@njit(cache=True)
def _rates(y, bL, rho):
    """(phi (m,), phid (m,)) of the cables (mirror of integrator._rates)."""
    n, bW, phi, phid = _cable_state(y, bL, rho)
    return phi, phid


@njit(cache=True)
def _residual(y, bL, rho):
    return _cable_state(y, bL, rho)[2]
