"""Compiled (numba, ``cache=True``) RK4 engine: the state derivative with the per-stage tension
LCP (mirror of dynamics.evaluate) and the RK4 step with SO(3) re-orthonormalisation (mirror of
integrator.rk4). Building blocks (LCP, mass matrix, cable state) are in kernel_cables.py; the
engine adapter that calls ``_rk4`` is kernel.Engine. See kernel_cables.py for the numba
cache caveat across modules.
"""

from __future__ import annotations

import math

import numpy as np

from .kernel_cables import _cable_state, _cross, _grasp_T, _lcp, _mass_matrix, _mv3, _spd_solve_mat, njit


# ---------------------------------------------------------------------------------------------
# evaluation (mirror of dynamics.evaluate)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _evaluate(y, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias):
    m = mu.shape[0]
    G = Mg.shape[0]
    g, mL = K[0], K[1]
    wind = K[2:5]
    dlu, dqu, dlp, dqp, wb, zb = K[8], K[9], K[10], K[11], K[12], K[13]
    p = y[0:3]
    R = y[3:12].copy().reshape(3, 3)
    v = y[12:15]
    w = y[15:18]
    oa = 18
    oR = oa + 3 * m
    ov = oR + 9 * m
    ow = ov + 3 * m
    ot = ow + 3 * m
    oq = ot + m
    dy = np.empty_like(y)
    # --- UAV free accelerations
    acc = np.empty((m, 3))
    fthr = np.empty(m)
    ftq = np.empty((m, 3))
    for i in range(m):
        lag = tau[i] > 0.0
        fthr[i] = y[ot + i] if lag else thr_cmd[i]
        for k in range(3):
            ftq[i, k] = y[oq + 3 * i + k] if lag else tq_cmd[i, k]
        rv0 = y[ov + 3 * i] - wind[0]
        rv1 = y[ov + 3 * i + 1] - wind[1]
        rv2 = y[ov + 3 * i + 2] - wind[2]
        dd = dlu + dqu * math.sqrt(rv0 * rv0 + rv1 * rv1 + rv2 * rv2)
        b = oR + 9 * i
        acc[i, 0] = (fthr[i] * y[b + 2] - dd * rv0) / mu[i]
        acc[i, 1] = (fthr[i] * y[b + 5] - dd * rv1) / mu[i]
        acc[i, 2] = (fthr[i] * y[b + 8] - dd * rv2) / mu[i] - g
    # --- payload
    M, c, Ic = _mass_matrix(R, mL, JL, comL, Mg, gL)
    wxc = _cross(w[0], w[1], w[2], c[0], c[1], c[2])
    wwc = _cross(w[0], w[1], w[2], wxc[0], wxc[1], wxc[2])
    rv0, rv1, rv2 = v[0] + wxc[0] - wind[0], v[1] + wxc[1] - wind[1], v[2] + wxc[2] - wind[2]
    dd = dlp + dqp * math.sqrt(rv0 * rv0 + rv1 * rv1 + rv2 * rv2)
    F = np.empty(3)
    F[0] = K[5] - dd * rv0
    F[1] = K[6] - dd * rv1
    F[2] = K[7] - dd * rv2 - mL * g
    Icw = _mv3(Ic, w)
    f = np.empty(6)
    t1 = _cross(c[0], c[1], c[2], F[0], F[1], F[2])
    t2 = _cross(w[0], w[1], w[2], Icw[0], Icw[1], Icw[2])
    t3 = _cross(c[0], c[1], c[2], wwc[0], wwc[1], wwc[2])
    for k in range(3):
        f[k] = F[k] - mL * wwc[k]
        f[3 + k] = t1[k] - t2[k] - mL * t3[k]
    Ts = np.zeros((G, 6, 6))
    bg = np.zeros((G, 6))
    for gi in range(G):
        r = R @ gL[gi]
        T = _grasp_T(r)
        Ts[gi] = T
        xd = np.empty(6)
        xd[:3] = v
        xd[3:] = w
        vg = T @ xd
        wr = _cross(w[0], w[1], w[2], r[0], r[1], r[2])
        kap = np.zeros(6)
        kk = _cross(w[0], w[1], w[2], wr[0], wr[1], wr[2])
        kap[0], kap[1], kap[2] = kk
        bg[gi] = ug[gi] - Dg[gi] * vg - Mg[gi] @ kap
        f += T.T @ bg[gi]
    # --- taut cables
    S = np.empty(m, dtype=np.int64)
    ks = 0
    for i in range(m):
        if taut[i]:
            S[ks] = i
            ks += 1
    t_out = np.zeros(m)
    act_out = np.zeros(m, dtype=np.bool_)
    rhs = np.empty((6, ks + 1))
    rhs[:, 0] = f
    J = np.empty((ks, 6))
    n = np.empty((ks, 3))
    bvec = np.empty(ks)
    for s in range(ks):
        i = S[s]
        bw = _mv3(R, bL[i])
        l0 = y[oa + 3 * i] - p[0] - bw[0]
        l1 = y[oa + 3 * i + 1] - p[1] - bw[1]
        l2 = y[oa + 3 * i + 2] - p[2] - bw[2]
        d = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        n0, n1, n2 = l0 / d, l1 / d, l2 / d
        wxb = _cross(w[0], w[1], w[2], bw[0], bw[1], bw[2])
        ld0 = y[ov + 3 * i] - v[0] - wxb[0]
        ld1 = y[ov + 3 * i + 1] - v[1] - wxb[1]
        ld2 = y[ov + 3 * i + 2] - v[2] - wxb[2]
        bxn = _cross(bw[0], bw[1], bw[2], n0, n1, n2)
        J[s, 0], J[s, 1], J[s, 2] = n0, n1, n2
        J[s, 3], J[s, 4], J[s, 5] = bxn
        n[s, 0], n[s, 1], n[s, 2] = n0, n1, n2
        for k in range(6):
            rhs[k, s + 1] = J[s, k]
        wwb = _cross(w[0], w[1], w[2], wxb[0], wxb[1], wxb[2])
        phid = n0 * ld0 + n1 * ld1 + n2 * ld2
        q = (ld0 * ld0 + ld1 * ld1 + ld2 * ld2 - phid * phid) / d
        qc = n0 * wwb[0] + n1 * wwb[1] + n2 * wwb[2]
        bvec[s] = (n0 * acc[i, 0] + n1 * acc[i, 1] + n2 * acc[i, 2] - qc + q
                   + 2.0 * zb * wb * phid + wb * wb * (d - rho[i]) + bias[i])
    X = _spd_solve_mat(M, rhs)
    xdd = X[:, 0].copy()
    iters = 0
    if ks > 0:
        MiJt = X[:, 1:].copy()
        A = np.empty((ks, ks))
        for r in range(ks):
            for c2 in range(r, ks):
                acc_ = 0.0
                for k in range(6):
                    acc_ += J[r, k] * MiJt[k, c2]
                A[r, c2] = acc_
                A[c2, r] = acc_
            A[r, r] += 1.0 / mu[S[r]]
            jx = 0.0
            for k in range(6):
                jx += J[r, k] * xdd[k]
            bvec[r] -= jx
        act = np.empty(ks, dtype=np.bool_)
        for s in range(ks):
            act[s] = warm[S[s]]
        tS, iters = _lcp(A, bvec, act)
        for k in range(6):
            for r in range(ks):
                xdd[k] += MiJt[k, r] * tS[r]
        for s in range(ks):
            i = S[s]
            t_out[i] = tS[s]
            act_out[i] = act[s]
            for k in range(3):
                acc[i, k] -= n[s, k] * tS[s] / mu[i]
    # --- derivative
    dy[0:3] = v
    dR = np.empty((3, 3))
    for j in range(3):  # [w]x R, column by column
        cc = _cross(w[0], w[1], w[2], R[0, j], R[1, j], R[2, j])
        dR[0, j], dR[1, j], dR[2, j] = cc
    dy[3:12] = dR.ravel()
    dy[12:18] = xdd
    for i in range(m):
        b = oR + 9 * i
        w0, w1, w2 = y[ow + 3 * i], y[ow + 3 * i + 1], y[ow + 3 * i + 2]
        for r in range(3):
            c0, c1, c2 = y[b + 3 * r], y[b + 3 * r + 1], y[b + 3 * r + 2]
            # row r of RB [w]x = (row r of RB) x w ... (r^T [w]x)_j = (w x e_j).r
            dy[b + 3 * r] = c1 * w2 - c2 * w1
            dy[b + 3 * r + 1] = c2 * w0 - c0 * w2
            dy[b + 3 * r + 2] = c0 * w1 - c1 * w0
        for k in range(3):
            dy[oa + 3 * i + k] = y[ov + 3 * i + k]
            dy[ov + 3 * i + k] = acc[i, k]
        J0, J1, J2 = JB[i, 0], JB[i, 1], JB[i, 2]
        gy = _cross(w0, w1, w2, J0 * w0, J1 * w1, J2 * w2)
        dy[ow + 3 * i] = (ftq[i, 0] - gy[0]) / J0
        dy[ow + 3 * i + 1] = (ftq[i, 1] - gy[1]) / J1
        dy[ow + 3 * i + 2] = (ftq[i, 2] - gy[2]) / J2
        it = 1.0 / tau[i] if tau[i] > 0.0 else 0.0
        dy[ot + i] = (thr_cmd[i] - y[ot + i]) * it
        for k in range(3):
            dy[oq + 3 * i + k] = (tq_cmd[i, k] - y[oq + 3 * i + k]) * it
    hg = np.zeros((G, 6))
    for gi in range(G):
        hg[gi] = bg[gi] - Mg[gi] @ (Ts[gi] @ xdd)
    return dy, t_out, hg, act_out, iters



@njit(cache=True)
def _polar(R):
    Q = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Q[i, j] = -0.5 * (R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j])
        Q[i, i] += 1.5
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = R[i, 0] * Q[0, j] + R[i, 1] * Q[1, j] + R[i, 2] * Q[2, j]
    return out


@njit(cache=True)
def _rk4(y, h, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias):
    m = mu.shape[0]
    k1, t1, h1, warm, it = _evaluate(y, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
    k2, t2, h2, warm, it = _evaluate(y + 0.5 * h * k1, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
    k3, t3, h3, warm, it = _evaluate(y + 0.5 * h * k2, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
    k4, t4, h4, warm, it = _evaluate(y + h * k3, thr_cmd, tq_cmd, taut, ug, warm, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
    yn = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    yn[3:12] = _polar(yn[3:12].copy().reshape(3, 3)).ravel()
    oR = 18 + 3 * m
    ot = 18 + 18 * m
    oq = ot + m
    for i in range(m):
        b = oR + 9 * i
        yn[b:b + 9] = _polar(yn[b:b + 9].copy().reshape(3, 3)).ravel()
        if tau[i] <= 0.0:
            yn[ot + i] = thr_cmd[i]
            for k in range(3):
                yn[oq + 3 * i + k] = tq_cmd[i, k]
    return (yn, (t1 + 2.0 * t2 + 2.0 * t3 + t4) / 6.0, (h1 + 2.0 * h2 + 2.0 * h3 + h4) / 6.0,
            warm, it, _cable_state(yn, bL, rho)[2])
