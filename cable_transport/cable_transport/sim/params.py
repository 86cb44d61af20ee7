"""Per-team constant arrays used by the simulator's hot path (built once per Team object).

The cache is keyed by ``id(team)`` and holds a weak reference to the team, so it never keeps a
team alive and never returns arrays of a different team; it contains only derived constants
(no simulation state).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..model import Team

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SimParams:
    """Stacked constants of a team. Shapes: m UAVs, G ground end-effectors."""

    m: int
    G: int
    gravity: float
    mass_L: float
    J_L: Array  # (3,3) inertia about the CoM, load axes
    com_L: Array  # (3,) CoM in the load frame (from O_L)
    b_L: Array  # (m,3) attachment points, load frame
    rho: Array  # (m,) cable lengths
    mu: Array  # (m,) UAV masses
    J_B: Array  # (m,3) UAV diagonal inertia
    thrust_min: Array  # (m,)
    thrust_max: Array  # (m,)
    torque_max: Array  # (m,3)
    tau: Array  # (m,) motor time constants (0 = no lag)
    kp_att: Array  # (3,)
    kd_att: Array  # (3,)
    M_g: Array  # (G,6,6) imposed end-effector inertia
    D_g: Array  # (G,6) imposed damping
    grasp_L: Array  # (G,3)
    dt_max: float = math.inf  # [s] stability bound of the onboard attitude loop (attitude_dt_max)


def _attitude_map(dt: float, kp: float, kd: float, tau: float) -> Array:
    """One physics step of the linearised onboard attitude loop about one body axis (the
    closed-loop transition matrix). Paper 1, eq. (28) near hover: ``zeta = J (kp e - kd w)``,
    so per unit inertia ``thetadd = u`` with ``u = -kp theta - kd w`` computed at the step
    start and held (zero-order hold) over the step, as onboard.commands does; with a motor lag
    tau > 0 the applied torque is a state, ``tau_a' = (u - tau_a) / tau``. The step is the
    simulator's RK4 on this linear system (exact when tau = 0: a double integrator)."""
    if tau > 0.0:
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
        B = np.array([0.0, 0.0, 1.0 / tau])
        K = np.array([kp, kd, 0.0])
    else:
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([0.0, 1.0])
        K = np.array([kp, kd])
    hA = dt * A
    I = np.eye(A.shape[0])
    hA2 = hA @ hA
    hA3 = hA2 @ hA
    Phi = I + hA + hA2 / 2.0 + hA3 / 6.0 + hA3 @ hA / 24.0
    Gam = dt * (I + hA / 2.0 + hA2 / 6.0 + hA3 / 24.0) @ B
    return Phi - np.outer(Gam, K)


def attitude_growth(dt: float, kp: float, kd: float, tau: float = 0.0) -> float:
    """Spectral radius of :func:`_attitude_map`: the per-step growth of a small attitude error
    (< 1: the sampled loop is stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(_attitude_map(dt, kp, kd, tau)))))


def attitude_dt_max(kp: Array, kd: Array, tau: float = 0.0, ceiling: float = 0.05) -> float:
    """Largest physics step [s] for which the sampled onboard attitude loop is stable on every
    axis (the supremum of the stable interval starting at dt = 0), capped at ``ceiling``.

    Without motor lag this is closed form: the closed-loop map of the sampled double
    integrator has characteristic polynomial ``z^2 - (2 - kd dt - kp dt^2/2) z + (1 - kd dt +
    kp dt^2/2)`` and Jury's conditions give ``dt < min(2 / kd, 2 kd / kp)`` (default gains
    kp = 1600, kd = 80: 0.025 s; growth 1.56 per step at 0.03 s). With a lag the bound is
    found numerically (scan, then bisection on the spectral radius = 1)."""
    best = ceiling
    for p_, d_ in zip(np.asarray(kp, float), np.asarray(kd, float)):
        if tau <= 0.0:
            best = min(best, 2.0 / d_, 2.0 * d_ / p_)
            continue
        lo, hi = 0.0, None
        for dt in np.geomspace(1e-6, ceiling, 200):
            if attitude_growth(dt, p_, d_, tau) >= 1.0:
                hi = dt
                break
            lo = dt
        if hi is None:
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if attitude_growth(mid, p_, d_, tau) < 1.0 else (lo, mid)
        best = min(best, lo)
    return float(best)


_CACHE: dict[int, tuple[weakref.ref, SimParams]] = {}


def sim_params(team: Team) -> SimParams:
    """Constants of ``team`` (memoised per object)."""
    key = id(team)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is team:
        return hit[1]
    u = team.uavs
    G = len(team.ground)
    P = SimParams(
        m=team.m,
        G=G,
        gravity=float(team.gravity),
        mass_L=float(team.payload.mass),
        J_L=np.array(team.payload.inertia_com_L, dtype=float),
        com_L=np.array(team.payload.com_L, dtype=float),
        b_L=np.array(team.payload.attachments_L, dtype=float),
        rho=np.array(team.cable_lengths, dtype=float),
        mu=np.array([x.mass for x in u]),
        J_B=np.array([x.inertia_diag for x in u], dtype=float),
        thrust_min=np.array([x.thrust_min for x in u]),
        thrust_max=np.array([x.thrust_max for x in u]),
        torque_max=np.array([x.torque_max for x in u], dtype=float),
        tau=np.array([x.motor_time_constant for x in u]),
        kp_att=np.array(team.gains.kp_att, dtype=float),
        kd_att=np.array(team.gains.kd_att, dtype=float),
        M_g=np.array([g.inertia for g in team.ground], dtype=float).reshape(G, 6, 6),
        D_g=np.array([g.damping for g in team.ground], dtype=float).reshape(G, 6),
        grasp_L=np.array([g.grasp_L for g in team.ground], dtype=float).reshape(G, 3),
        dt_max=min(attitude_dt_max(team.gains.kp_att, team.gains.kd_att, float(x.motor_time_constant))
                   for x in u),
    )
    # drop dead entries so the dict cannot grow without bound over many teams
    for k in [k for k, (r, _) in _CACHE.items() if r() is None]:
        del _CACHE[k]
    _CACHE[key] = (weakref.ref(team), P)
    return P
