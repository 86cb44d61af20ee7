"""Compiled (numba, ``cache=True``) whole physics steps: the onboard attitude loop, one
:func:`integrator.step` (RK4 + slack-to-taut crossing search + post-step impulse/projection)
and the n-step loop of :func:`integrator.advance`, all on the flat state (dynamics.unpack
layout) so that ``advance`` crosses the Python/numba boundary once per call instead of ~5
times per physics step.

Mirror of integrator.step / onboard.commands line by line (same operations in the same
order, so the per-step kernel path and this fused path agree bit for bit; the numpy
reference agrees to round-off, tests/unit/test_sim_kernel.py). See kernel_cables.py for the
numba cache caveat across modules.
"""

from __future__ import annotations

import math

import numpy as np

from .kernel_cables import _cross, _min_taut_phid, _post_step, _rates, _residual, njit
from .kernel_rk4 import _rk4

MAX_EVENTS_PER_STEP = 8  # = integrator.MAX_EVENTS_PER_STEP
START_CONTACT_TIME = 1e-9  # = integrator.START_CONTACT_TIME


# ---------------------------------------------------------------------------------------------
# onboard attitude loop (mirror of control.uav.attitude_control_batch)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _log(E):
    c = 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    th = math.acos(c)
    v0 = 0.5 * (E[2, 1] - E[1, 2])
    v1 = 0.5 * (E[0, 2] - E[2, 0])
    v2 = 0.5 * (E[1, 0] - E[0, 1])
    if th < 1e-6:
        s = 1.0 + th * th / 6.0
        return v0 * s, v1 * s, v2 * s, False
    if th > math.pi - 1e-4:
        return 0.0, 0.0, 0.0, True  # caller falls back to the numpy log
    s = th / math.sin(th)
    return v0 * s, v1 * s, v2 * s, False


@njit(cache=True)
def _attitude(JB, kp, kd, RB, wB, Rd, wd, tqmax, mode, tq_in, thr_in, tmin, tmax):
    """Saturated (thrust (m,), torque_B (m,3)) and a per-UAV flag: rotation error near pi
    (the caller must use the reference log for that step)."""
    m = JB.shape[0]
    out = tq_in.copy()
    thr = np.empty(m)
    for i in range(m):
        thr[i] = min(tmax[i], max(tmin[i], thr_in[i]))
    fallback = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        if mode[i] != 0:
            continue
        E = RB[i].T @ Rd[i]
        e0, e1, e2, fb = _log(E)
        if fb:
            fallback[i] = True
            continue
        ew = wB[i] - E @ wd[i]
        w0, w1, w2 = wB[i, 0], wB[i, 1], wB[i, 2]
        gy = _cross(w0, w1, w2, JB[i, 0] * w0, JB[i, 1] * w1, JB[i, 2] * w2)
        er = (e0, e1, e2)
        for k in range(3):
            out[i, k] = JB[i, k] * (kp[k] * er[k] - kd[k] * ew[k]) + gy[k]
    for i in range(m):
        for k in range(3):
            out[i, k] = min(tqmax[i, k], max(-tqmax[i, k], out[i, k]))
    return thr, out, fallback


# ---------------------------------------------------------------------------------------------
# one physics step (mirror of integrator.step after the commands)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _crossing_fraction(phi0, b, phi1):
    """Mirror of integrator.crossing_fraction."""
    if phi0 >= 0.0:
        if b >= 0.0 or phi0 > 0.0:
            return 0.0
    c = phi1 - phi0 - b
    disc = max(b * b - 4.0 * c * phi0, 0.0)
    sq = disc ** 0.5
    if b + sq > 0.0:
        s = -2.0 * phi0 / (b + sq)
    elif c != 0.0:
        s = (-b + sq) / (2.0 * c)
    else:
        s = 1.0
    return min(1.0, max(0.0, s))


@njit(cache=True)
def _step(y, taut, warm, thr_cmd, tq_cmd, ug, dt, e, projection, projection_tol, slack_tol,
          K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL):
    """One step of length dt with the commands held (mirror of integrator._step_with).
    Returns (y_new, taut, delivered tension (m,) [N], mean grasp wrench (G,6), impulse (m,),
    residual (m,), slack events, taut events, LCP iterations of the last evaluation)."""
    m = mu.shape[0]
    G = Mg.shape[0]
    Kp = K[0:2].copy()  # post-step constants [gravity, mass_L] (kernel.Engine.post_step)
    grav = K[0]
    h_left = dt
    t_acc = np.zeros(m)
    hg_acc = np.zeros((G, 6))
    impulse = np.zeros(m)
    n_slack = 0
    n_taut = 0
    iters = 0
    phi_end = np.zeros(m)
    taut = taut.copy()
    warm = warm.copy()
    settle = np.empty(m)
    bias = np.zeros(m)
    for event in range(MAX_EVENTS_PER_STEP + 1):
        # contact bias (integrator.contact_bias): exactly 0 unless a taut cable shortens faster
        # than slack_tol; the cheap test has a margin of half of it over round-off
        have_rates = False
        phi0 = np.empty(0)
        phid0 = np.empty(0)
        if _min_taut_phid(y, taut, bL, rho) < -0.5 * slack_tol:
            phi0, phid0 = _rates(y, bL, rho)
            have_rates = True
            for i in range(m):
                bias[i] = min(phid0[i] + slack_tol, 0.0) / h_left if taut[i] else 0.0
        else:
            for i in range(m):
                bias[i] = 0.0
        y1, tm, hm, warm1, iters, phi1 = _rk4(y, h_left, thr_cmd, tq_cmd, taut, ug, warm, K, bL,
                                              rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
        h_used = h_left
        any_new = False
        for i in range(m):
            settle[i] = grav * dt
            if (not taut[i]) and phi1[i] >= 0.0:
                any_new = True
        if any_new:
            if not have_rates:
                phi0, phid0 = _rates(y, bL, rho)
            phi1b, phid1 = _rates(y1, bL, rho)
            for i in range(m):
                settle[i] = dt * max(grav, (phid1[i] - phid0[i]) / h_left)
        if event < MAX_EVENTS_PER_STEP and any_new:
            j = 0
            best = math.inf
            for i in range(m):
                if (not taut[i]) and phi1[i] >= 0.0:
                    sc = _crossing_fraction(phi0[i], phid0[i] * h_left, phi1[i])
                else:
                    sc = 2.0
                if sc < best:  # first minimum, like np.argmin
                    best = sc
                    j = i
            sj = best
            if sj * h_left <= START_CONTACT_TIME:
                # contact at the segment start: apply it, then integrate the segment again
                y, taut_new, imp, ns, nt, phi_end = _post_step(y.copy(), taut, 1e-6, e, projection,
                                                               projection_tol, slack_tol, Kp, bL,
                                                               rho, mu, JL, comL, Mg, gL, settle)
                for i in range(m):
                    impulse[i] += imp[i]
                    warm[i] = (warm[i] or taut_new[i]) and taut_new[i]
                n_slack += ns
                n_taut += nt
                taut = taut_new
                continue
            # one refinement of the crossing time of cable j
            ya, tma, hma, wa, ia, pha = _rk4(y, sj * h_left, thr_cmd, tq_cmd, taut, ug, warm,
                                             K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL, bias)
            pa = pha[j]
            if abs(pa) > 1e-12:
                b = phid0[j] * h_left
                c = (pa - phi0[j] - b * sj) / (sj * sj)
                s2 = _crossing_fraction(phi0[j], b, phi0[j] + b + c)
                if s2 * h_left > START_CONTACT_TIME:
                    ya, tma, hma, wa, ia, pha = _rk4(y, s2 * h_left, thr_cmd, tq_cmd, taut,
                                                     ug, warm, K, bL, rho, mu, JB, tau, JL,
                                                     comL, Mg, Dg, gL, bias)
                    sj = s2
            if sj < 1.0 - 1e-9:
                y1, tm, hm, warm1, iters, phi1 = ya, tma, hma, wa, ia, pha
                h_used = sj * h_left
        for i in range(m):
            t_acc[i] += tm[i] * h_used
        for g in range(G):
            for k in range(6):
                hg_acc[g, k] += hm[g, k] * h_used
        contact_tol = 1e-6 if h_used < h_left else 0.0
        y, taut_new, imp, ns, nt, phi_end = _post_step(y1, taut, contact_tol, e, projection,
                                                       projection_tol, slack_tol, Kp, bL, rho, mu,
                                                       JL, comL, Mg, gL, settle)
        for i in range(m):
            impulse[i] += imp[i]
        n_slack += ns
        n_taut += nt
        taut = taut_new
        for i in range(m):
            warm1[i] = warm1[i] and taut[i]
        warm = warm1
        h_left -= h_used
        if h_left <= 1e-12:
            break
    t_mean = np.zeros(m)
    for i in range(m):
        t_mean[i] = (t_acc[i] + impulse[i]) / dt
    for g in range(G):
        for k in range(6):
            hg_acc[g, k] = hg_acc[g, k] / dt
    return y, taut, t_mean, hg_acc, impulse, phi_end, n_slack, n_taut, iters


# ---------------------------------------------------------------------------------------------
# n steps with constant inputs (mirror of integrator.advance)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _advance(y0, taut0, warm0, n_steps, mode, thr_in, Rd, wd, tq_in, ug, dt, e, projection,
             projection_tol, slack_tol, K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL,
             kp, kd, tqmax, tmin, tmax):
    """Up to n_steps steps (onboard commands recomputed every step from the current state).
    Stops early, before a step whose attitude error is near pi (the caller runs that step with
    the reference log). Returns (steps done, y, taut, mean tension, grasp wrench, impulse,
    residual, slack events (sum), taut events (sum), LCP iterations) -- per-step outputs
    are those of the last step done."""
    m = mu.shape[0]
    G = Mg.shape[0]
    oR = 18 + 3 * m
    ow = oR + 12 * m  # [p, R, v, w, a 3m, RB 9m, va 3m, wB 3m, ...]
    y = y0.copy()
    taut = taut0.copy()
    warm = warm0.copy()
    t_mean = np.zeros(m)
    hg = np.zeros((G, 6))
    impulse = np.zeros(m)
    phi = _residual(y, bL, rho)
    n_slack = 0
    n_taut = 0
    iters = 0
    done = 0
    for _ in range(n_steps):
        RB = y[oR:oR + 9 * m].copy().reshape(m, 3, 3)
        wB = y[ow:ow + 3 * m].copy().reshape(m, 3)
        thr_cmd, tq_cmd, fb = _attitude(JB, kp, kd, RB, wB, Rd, wd, tqmax, mode, tq_in, thr_in,
                                        tmin, tmax)
        if fb.any():
            break
        y, taut, t_mean, hg, impulse, phi, ns, nt, iters = _step(
            y, taut, warm, thr_cmd, tq_cmd, ug, dt, e, projection, projection_tol, slack_tol,
            K, bL, rho, mu, JB, tau, JL, comL, Mg, Dg, gL)
        n_slack += ns
        n_taut += nt
        for i in range(m):
            warm[i] = taut[i] and t_mean[i] > 0.0
        done += 1
    return done, y, taut, t_mean, hg, impulse, phi, n_slack, n_taut, iters
