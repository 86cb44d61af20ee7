"""Gains derived from the control rate (issue 15): the sampled loops keep their damping.

The outer loops are PD laws on double integrators: the UAV position loop (27),
``e_ddot + k1 e_dot + k2 e = 0``, and the task-space loop (23), ``K1``/``K2`` per payload axis.
They run at the control rate ``1/T`` with the command held over a period (zero-order hold),
and in real time a command that misses its tick is applied one period later. Discretised
exactly, one axis with a delay of ``d`` periods is ::

    x_{k+1} = A x_k - B K x_{k-d},   A = [[1, T], [0, 1]],  B = [T^2/2, T]^T,  K = [kp, kd]

whose poles ``z`` map to ``s = ln(z) / T``; its damping is ``min(-Re s / |s|)`` over the poles
that outlast a tick (``|z| >= 0.5``; the delay line adds fast poles near the origin whose
angle says nothing about ringing), negative if a pole is outside the unit circle. The team's default UAV gains (k1 = 24 1/s, k2 = 144 1/s^2, a
critically damped 12 rad/s) were tuned at 100 Hz: there the delayed loop keeps a damping of
1.0, at 50 Hz 0.43 and at 25 Hz it is unstable. Measured in the core closed loop (the 8-UAV
team carrying the payload 0.9 m along x at up to 0.3 m/s, ``tests/unit/test_rate_gains.py``):
at 50 Hz with every command one period late the payload left the reference by more than
100 mm (cables lost, the run cut there); with the derived gains (UAV loop scaled to 0.76) the
error stayed at 1.15 mm. With commands on time: 0.53 mm (team's gains) against 0.63 mm
(derived); at 100 Hz, commands late: 0.64 mm with the team's gains, which are kept there.

:func:`gains_for_rate` keeps each loop's bandwidth unless its delayed discrete damping falls
below ``zeta_min``; then it scales the pair as ``(s kd, s^2 kp)`` (the same continuous damping
ratio, a bandwidth ``s`` times lower) with the largest ``s`` that meets it (bisection). The
attitude gains are left alone: that loop runs onboard (sim_node's physics rate), not at the
control rate. The delay comes from the deployment as a latency budget [s] (:func:`delay_ticks`): in lockstep
it is 0 (a tick waits for its commands) and the team's gains stand at 25 Hz and up. In real
time sim_node advances the physics over the period that just ended with the commands computed
from its start, so a command within its period has no delay; one that misses the timer is
applied a period later, and under load many do (the trace of issue 15: up to 2,800 of 8,000
at 100 Hz, latency p99 20-60 ms). ct_demo's real-time runs give the controllers a budget of
30 ms (``scenario.REALTIME_LATENCY_BUDGET_S``).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..model import Gains

ZETA_MIN = 0.7  # [-] damping the sampled, delayed loops keep
SLOW_POLE = 0.5  # [-] poles with |z| below this die within a tick: not counted in the damping


def delay_ticks(latency_budget_s: float, control_rate_hz: float) -> int:
    """Whole periods a command may arrive late: ``ceil(latency_budget_s * control_rate_hz)``."""
    b, r = float(latency_budget_s), float(control_rate_hz)
    if not (math.isfinite(b) and b >= 0.0 and math.isfinite(r) and r > 0.0):
        raise ValueError(f"need latency_budget_s >= 0 and control_rate_hz > 0, got {latency_budget_s!r}, "
                         f"{control_rate_hz!r}")
    return int(math.ceil(b * r - 1e-9))


def sampled_damping(kp: float, kd: float, period_s: float, delay_ticks: int = 1) -> float:
    """Damping [-] of ``e_ddot + kd e_dot + kp e = 0`` sampled at ``period_s`` [s] with the
    command held and ``delay_ticks`` periods late (module docstring); < 0: unstable."""
    T, d = float(period_s), int(delay_ticks)
    if not (T > 0.0 and d >= 0 and kp > 0.0 and kd >= 0.0):
        raise ValueError(f"need period_s > 0, delay_ticks >= 0, kp > 0, kd >= 0; got {T}, {d}, {kp}, {kd}")
    A = np.array([[1.0, T], [0.0, 1.0]])
    BK = np.array([[T * T / 2.0], [T]]) @ np.array([[kp, kd]])
    n = 2 * (d + 1)
    F = np.zeros((n, n))  # state [x_k, x_{k-1}, ..., x_{k-d}], x = [e, e_dot]
    F[:2, :2] = A
    F[:2, 2 * d:2 * d + 2] -= BK
    for j in range(d):
        F[2 + 2 * j:4 + 2 * j, 2 * j:2 * j + 2] = np.eye(2)
    z = np.linalg.eigvals(F)
    if np.any(np.abs(z) >= 1.0):
        return -1.0
    z = z[np.abs(z) >= SLOW_POLE]
    if z.size == 0:
        return 1.0
    s = np.log(z.astype(complex)) / T
    return float(np.min(-s.real / np.abs(s)))


def rate_scale(kp: float, kd: float, period_s: float, delay_ticks: int = 1,
               zeta_min: float = ZETA_MIN) -> float:
    """Largest ``s`` in (0, 1] such that ``(s^2 kp, s kd)`` keeps a sampled damping of at
    least ``min(zeta_min, continuous damping)`` (an underdamped design is not asked for more
    than it has); 1.0 when the gains already do."""
    zeta_c = kd / (2.0 * math.sqrt(kp))
    target = min(zeta_min, zeta_c) - 1e-6
    if sampled_damping(kp, kd, period_s, delay_ticks) >= target:
        return 1.0
    lo, hi = 0.0, 1.0  # damping -> zeta_c as s -> 0 (the continuous loop)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if sampled_damping(mid * mid * kp, mid * kd, period_s, delay_ticks) >= target:
            lo = mid
        else:
            hi = mid
    return lo


def _scaled(kp: np.ndarray, kd: np.ndarray, period_s: float, delay_ticks: int,
            zeta_min: float) -> tuple[np.ndarray, np.ndarray]:
    s = np.array([rate_scale(p, d, period_s, delay_ticks, zeta_min) for p, d in zip(kp, kd)])
    return kp * s * s, kd * s


def gains_for_rate(gains: Gains, control_rate_hz: float, latency_budget_s: float,
                   zeta_min: float = ZETA_MIN) -> Gains:
    """``gains`` with the outer loops (k1/k2 of (27), K1/K2 of (23)) scaled for sampling at
    ``control_rate_hz`` [Hz] with commands up to ``latency_budget_s`` [s] late (module
    docstring); per axis, attitude gains unchanged."""
    d = delay_ticks(latency_budget_s, control_rate_hz)
    T = 1.0 / float(control_rate_hz)
    k2, k1 = _scaled(np.asarray(gains.k2, float), np.asarray(gains.k1, float), T, d, zeta_min)
    K2, K1 = _scaled(np.asarray(gains.K2, float), np.asarray(gains.K1, float), T, d, zeta_min)
    return replace(gains, k1=k1, k2=k2, K1=K1, K2=K2)
