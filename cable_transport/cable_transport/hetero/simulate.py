"""Forward simulation of paper 2's constrained model (Lippi & Marino 2018, eqs. (16)-(21)).

The state is, per body (the N_a UAVs, the N_g ground end-effectors, the object, in the order of
v in (17)): the position p [m; world], the rotation R (world <- body) and the velocity block
``[pdot (3) [m/s]; omega (3) [rad/s]]`` (world frame). Every RK stage solves
``M vdot + n = B u - h`` (17) with the Udwadia-Kalaba constraint wrenches h of (21), from M, n,
B (18) and A_c, b_c (Lemma 2, eq. (20)) as :mod:`.model` defines them (a vectorised evaluation
of the same formulas, tested equal to the model's; ``use_model_accelerations=True`` calls
:func:`.model.accelerations` itself).

Integrator: classical RK4 with a fixed step (default 1 ms) for positions, velocities and the
input work; rotations by the Runge-Kutta-Munthe-Kaas form of the same RK4 (4th order on SO(3)):
each stage's rotation is ``R_k = exp(S(Theta_k)) R_n`` with a world-frame increment Theta_k built
from the stages' ``dexp^{-1}_Theta(omega) = omega - Theta x omega / 2 + Theta x (Theta x omega) / 12``
(the left-trivialised dexp inverse, truncated after the Theta^2 term as 4th order requires), and
``R_{n+1} = exp(S(h/6 (K_1 + 2 K_2 + 2 K_3 + K_4))) R_n``, via
:func:`cable_transport.geometry.so3_exp_rows`: rotations stay on SO(3) to rounding, no
re-orthonormalisation.

Nothing stabilises the constraints (no Baumgarte terms): the UK accelerations keep
``d/dt (A_c v) = A_c vdot - b_c = 0`` exactly in continuous time, so the drift of (19) and of
``A_c v`` that the record reports is the integrator's (and rounding's) alone.

Energy: ``E = 1/2 v^T M v - sum_{UAVs, object} m g^T p`` [J]. The ground end-effectors' imposed
dynamics (1) have no gravity term, so they carry kinetic energy only. Since the constraint
wrenches do no work (``h^T v = lam^T A_c v = 0``), ``E(t) - E(0) = W_in(t) = int (B u)^T v dt``.
W_in is integrated along with the state by the same RK4; ``SimRecord.energy_balance`` is
``E - E(0) - W_in``.

Measured (Sec. IV team, phi = 0.5, 3 s at 1 ms, :func:`run_sec4_hover`): max |residual| 1.2e-14,
max |A_c v| 2.9e-14, max |E - E0 - W_in| 4.5e-13 J for W_in up to 7.3 J; the errors fall as dt^4
(tests/unit/test_hetero_simulate.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..geometry import so3_exp, so3_exp_rows
from . import model as hm
from .model import HeteroState
from .team import HeteroTeam, sec4_team

Array = NDArray[np.float64]

InputFn = Callable[[float, HeteroState], Array]
"""u(t [s], state) -> u (n_u,), the stacked input of (18) (paper form or thrust-vector form)."""


# ---------------------------------------------------------------------------------------------
# record
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimRecord:
    """What a run recorded at the K + 1 instants t_k = k dt (k = 0 .. K).

    t (K+1,) [s]; p (K+1, N_b, 3) [m] and R (K+1, N_b, 3, 3) per body (UAVs, ground
    end-effectors, object: N_b = N_a + N_g + 1); v (K+1, n_v) (17) [m/s, rad/s];
    residual (K+1, N_a + 6 N_g): :func:`.model.constraint_residual` of (19) (cable rows
    ``(|d|^2 - l^2)/2`` [m^2], ground rows [m] and [rad]); velocity_residual (K+1, N_a + 6 N_g):
    ``A_c v`` (35) [m^2/s, m/s, rad/s]; tension (K+1, N_a) [N]: t of (24) with u(t_k, x_k);
    energy (K+1,) [J]; work_in (K+1,) [J], ``int_0^t (B u)^T v``; final: the state at t_K.
    """

    t: Array
    p: Array
    R: Array
    v: Array
    residual: Array
    velocity_residual: Array
    tension: Array
    energy: Array
    work_in: Array
    final: HeteroState

    @property
    def residual_max(self) -> Array:
        """max_i |constraint_residual_i| per instant (K+1,)."""
        return np.abs(self.residual).max(axis=1)

    @property
    def velocity_residual_max(self) -> Array:
        """max_i |(A_c v)_i| per instant (K+1,)."""
        return np.abs(self.velocity_residual).max(axis=1)

    @property
    def energy_balance(self) -> Array:
        """E(t) - E(0) - W_in(t) [J] (K+1,): zero for the exact solution."""
        return self.energy - self.energy[0] - self.work_in

    @property
    def p_o(self) -> Array:
        """Object position (K+1, 3) [m; world]."""
        return self.p[:, -1]

    @property
    def R_o(self) -> Array:
        """Object rotation (K+1, 3, 3)."""
        return self.R[:, -1]


# ---------------------------------------------------------------------------------------------
# energy and the right-hand side
# ---------------------------------------------------------------------------------------------
def mechanical_energy(team: HeteroTeam, state: HeteroState) -> float:
    """E = 1/2 v^T M v - sum m g^T p over the UAVs and the object [J] (M of (18), g world;
    the ground end-effectors' dynamics (1) have no gravity, so no potential energy)."""
    v = state.v
    kinetic = 0.5 * v @ hm.mass_matrix(team, state) @ v
    g = team.g_W
    m_a = np.array([u.mass for u in team.uavs])
    potential = -float(m_a @ (state.p_a @ g)) - team.obj.mass * float(g @ state.p_o)
    return float(kinetic + potential)


def uk_accelerations(team: HeteroTeam, state: HeteroState, u: Array, B: Array) -> tuple[Array, Array, Array]:
    """vdot, h (n_v,) of (17) with h of (21), and A_c, from :mod:`.model`'s M, n, A_c, b_c and
    one linear solve: with A_c of full row rank, ``h = A_c^T lam``,
    ``lam = (A_c M^{-1} A_c^T)^{-1} (A_c M^{-1} (B u - n) - b_c)``, which is (21) (see
    :func:`.model.constraint_wrenches`); ``vdot = M^{-1} (B u - n - h)``."""
    A, b = hm.constraint_matrices(team, state)
    return _uk_solve(hm.mass_matrix(team, state), hm.bias_vector(team, state), A, b, B @ u)


def _uk_solve(M: Array, n: Array, A: Array, b: Array, Bu: Array) -> tuple[Array, Array, Array]:
    X = np.linalg.solve(M, np.column_stack([A.T, Bu - n]))  # [M^-1 A^T, M^-1 (B u - n)]
    MiAt, a_free = X[:, :-1], X[:, -1]
    lam = np.linalg.solve(A @ MiAt, A @ a_free - b)
    return a_free - MiAt @ lam, A.T @ lam, A


_I1, _I2 = [1, 2, 0], [2, 0, 1]


def _cross(a: Array, b: Array) -> Array:
    """Row-wise a x b for (..., 3) arrays (np.cross costs ~25 us a call, this ~4 us)."""
    return a[..., _I1] * b[..., _I2] - a[..., _I2] * b[..., _I1]


class _Dynamics:
    """The simulation's evaluation of M, n (18), A_c, b_c (20) and B: the same formulas as
    :mod:`.model` (mass_matrix, bias_vector, constraint_matrices, input_matrix), vectorised over
    the bodies, ~5x faster; equal to the model's to rounding (tested). Team constants are read
    once at construction; nothing changes afterwards."""

    def __init__(self, team: HeteroTeam, thrust_vector: bool) -> None:
        self.na, self.ng = na, ng = team.n_a, team.n_g
        self.nv, self.nc = hm.n_velocity(team), hm.n_constraints(team)
        self.m_a = np.array([u.mass for u in team.uavs])
        self.I_a = np.array([u.inertia_B for u in team.uavs])
        self.r_a, self.r_g = team.r_a_o, team.r_g_o
        self.m_o, self.I_o, self.g = team.obj.mass, team.obj.inertia_o, team.g_W
        self.tv = thrust_vector
        self.M0 = np.zeros((self.nv, self.nv))
        for i in range(na):
            self.M0[6 * i:6 * i + 3, 6 * i:6 * i + 3] = self.m_a[i] * np.eye(3)
        for j, gr in enumerate(team.ground):
            k = 6 * (na + j)
            self.M0[k:k + 6, k:k + 6] = gr.inertia
        self.M0[-6:-3, -6:-3] = self.m_o * np.eye(3)
        ko = self.nv - 6
        A0 = np.zeros((self.nc, self.nv))  # the constant rows: ground position and orientation
        for j in range(ng):
            k, kg = na + 6 * j, 6 * (na + j)
            A0[k:k + 3, ko:ko + 3] = np.eye(3)
            A0[k:k + 3, kg:kg + 3] = -np.eye(3)
            A0[k + 3:k + 6, kg + 3:kg + 6] = np.eye(3)
            A0[k + 3:k + 6, ko + 3:ko + 6] = -np.eye(3)
        self.A0 = A0
        nua = 6 if thrust_vector else 4
        self.B0 = np.zeros((self.nv, nua * na + 6 * ng))
        for i in range(na):
            if thrust_vector:
                self.B0[6 * i:6 * i + 6, 6 * i:6 * i + 6] = np.eye(6)
            else:
                self.B0[6 * i + 3:6 * i + 6, 4 * i + 1:4 * i + 4] = np.eye(3)
        for j in range(ng):
            self.B0[6 * (na + j):6 * (na + j) + 6, nua * na + 6 * j:nua * na + 6 * j + 6] = np.eye(6)

    def matrices(self, P: Array, R: Array, v: Array) -> tuple[Array, Array, Array, Array, Array]:
        """M, n, A_c, b_c, B at the packed state (positions P (N_b, 3), rotations R (N_b, 3, 3),
        v (n_v,))."""
        na, ng, nv = self.na, self.ng, self.nv
        w = v.reshape(-1, 6)
        R_a, R_o = R[:na], R[-1]
        I_aW = np.einsum("kij,kjl,kml->kim", R_a, self.I_a, R_a)
        I_oW = R_o @ self.I_o @ R_o.T
        M = self.M0.copy()
        for i in range(na):
            M[6 * i + 3:6 * i + 6, 6 * i + 3:6 * i + 6] = I_aW[i]
        M[-3:, -3:] = I_oW
        n = np.zeros(nv)
        nn = n.reshape(-1, 6)
        nn[:na, :3] = -self.m_a[:, None] * self.g
        nn[:na, 3:] = _cross(w[:na, 3:], np.einsum("kij,kj->ki", I_aW, w[:na, 3:]))
        wo = w[-1, 3:]
        nn[-1, :3] = -self.m_o * self.g
        nn[-1, 3:] = _cross(wo, I_oW @ wo)
        ra, rg = self.r_a @ R_o.T, self.r_g @ R_o.T
        po, vo, ko = P[-1], w[-1, :3], nv - 6
        d = po - ra - P[:na]
        dd = vo - _cross(wo, ra) - w[:na, :3]
        A = self.A0.copy()
        b = np.zeros(self.nc)
        idx = np.arange(na)
        for c in range(3):
            A[idx, 6 * idx + c] = -d[:, c]
        A[:na, ko:ko + 3] = d
        A[:na, ko + 3:] = _cross(d, ra)  # d^T S(r) = -(S(r) d)^T = (d x r)^T
        b[:na] = -np.einsum("ij,ij->i", dd, dd) + np.einsum("ij,ij->i", d, _cross(wo, _cross(wo, ra)))
        wwrg = _cross(wo, _cross(wo, rg))
        for j in range(ng):
            k = na + 6 * j
            A[k:k + 3, ko + 3:] = np.array([[0.0, -rg[j, 2], rg[j, 1]], [rg[j, 2], 0.0, -rg[j, 0]],
                                            [-rg[j, 1], rg[j, 0], 0.0]])
            b[k:k + 3] = wwrg[j]
        B = self.B0
        if not self.tv:
            B = B.copy()
            z = R_a[:, :, 2]  # R_a,i z
            for i in range(na):
                B[6 * i:6 * i + 3, 4 * i] = z[i]
        return M, n, A, b, B


def _split(team: HeteroTeam, P: Array, R: Array, v: Array) -> HeteroState:
    na, ng = team.n_a, team.n_g
    return HeteroState(p_a=P[:na], R_a=R[:na], v_a=v[:6 * na].reshape(na, 6),
                       p_g=P[na:na + ng], R_g=R[na:na + ng], v_g=v[6 * na:6 * (na + ng)].reshape(ng, 6),
                       p_o=P[-1], R_o=R[-1], v_o=v[-6:])


def _dexpinv(theta: Array, omega: Array) -> Array:
    """Rows of dexp^{-1}_theta(omega), truncated after theta^2 (enough for 4th order)."""
    c = _cross(theta, omega)
    return omega - 0.5 * c + _cross(theta, c) / 12.0


# ---------------------------------------------------------------------------------------------
# the integrator
# ---------------------------------------------------------------------------------------------
def simulate(team: HeteroTeam, state0: HeteroState, u_fn: InputFn, duration: float, dt: float = 1e-3, *,
             thrust_vector: bool = False, use_model_accelerations: bool = False) -> SimRecord:
    """Integrate (16)-(21) from ``state0`` for ``duration`` [s] with RK4 / RKMK4, step ``dt`` [s].

    u_fn(t, state) gives the input (n_u,) for B = :func:`.model.input_matrix` (``thrust_vector``
    selects its form). By default M, n, A_c, b_c, B come from a vectorised copy of
    :mod:`.model`'s formulas (equal to rounding, tested; ~5x faster) and h from one solve
    (:func:`uk_accelerations`); ``use_model_accelerations`` calls :func:`.model.accelerations`
    (the pseudo-inverse form of (21)) at every stage instead: the same trajectory to rounding,
    ~5x slower. Pure function: no state kept between calls, no random numbers.
    """
    hm.check_state(team, state0)
    if not (dt > 0.0 and np.isfinite(dt)):
        raise ConfigError("dt", f"must be > 0, got {dt}")
    steps = int(round(duration / dt))
    if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ConfigError("duration", f"must be a positive multiple of dt = {dt}, got {duration}")
    na, nb = team.n_a, team.n_a + team.n_g + 1

    dyn = _Dynamics(team, thrust_vector)

    def rhs(t: float, P: Array, R: Array, v: Array):
        st = _split(team, P, R, v)
        u = np.asarray(u_fn(t, st), dtype=float)
        if use_model_accelerations:
            B = hm.input_matrix(team, st, thrust_vector=thrust_vector)
            vdot, h = hm.accelerations(team, st, u, B)
            A = None
        else:
            M, n, A, b, B = dyn.matrices(P, R, v)
            vdot, h, A = _uk_solve(M, n, A, b, B @ u)
        w = v.reshape(nb, 6)
        return w[:, :3], w[:, 3:], vdot, float((B @ u) @ v), st, h, A

    def record(k: int, st: HeteroState, h: Array, A: Array | None, W: float) -> None:
        if A is None:
            A, _ = hm.constraint_matrices(team, st)
        res[k] = hm.constraint_residual(team, st)
        vres[k] = A @ st.v
        c = hm.cable_directions(team, st)
        tension[k] = np.einsum("ij,ij->i", h[:6 * na].reshape(na, 6)[:, :3], c)  # h_c,i = [t_i c_i; 0]
        energy[k] = mechanical_energy(team, st)
        work[k] = W
        Ps[k], Rs[k], vs[k] = P, R, v

    P = np.vstack([state0.p_a, state0.p_g, state0.p_o[None]])
    R = np.concatenate([state0.R_a, state0.R_g, state0.R_o[None]])
    v = state0.v.copy()
    W = 0.0
    nc = hm.n_constraints(team)
    Ps, Rs, vs = np.zeros((steps + 1, nb, 3)), np.zeros((steps + 1, nb, 3, 3)), np.zeros((steps + 1, v.size))
    res, vres, tension = np.zeros((steps + 1, nc)), np.zeros((steps + 1, nc)), np.zeros((steps + 1, na))
    energy, work = np.zeros(steps + 1), np.zeros(steps + 1)
    h2 = 0.5 * dt
    for k in range(steps):
        t = k * dt
        pd1, w1, a1, e1, st, h, A = rhs(t, P, R, v)
        record(k, st, h, A, W)
        K1 = w1
        th = h2 * K1
        pd2, w2, a2, e2, *_ = rhs(t + h2, P + h2 * pd1, so3_exp_rows(th) @ R, v + h2 * a1)
        K2 = _dexpinv(th, w2)
        th = h2 * K2
        pd3, w3, a3, e3, *_ = rhs(t + h2, P + h2 * pd2, so3_exp_rows(th) @ R, v + h2 * a2)
        K3 = _dexpinv(th, w3)
        th = dt * K3
        pd4, w4, a4, e4, *_ = rhs(t + dt, P + dt * pd3, so3_exp_rows(th) @ R, v + dt * a3)
        K4 = _dexpinv(th, w4)
        s = dt / 6.0
        P = P + s * (pd1 + 2.0 * pd2 + 2.0 * pd3 + pd4)
        v = v + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        W = W + s * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
        R = so3_exp_rows(s * (K1 + 2.0 * K2 + 2.0 * K3 + K4)) @ R
    *_, st, h, A = rhs(steps * dt, P, R, v)
    record(steps, st, h, A, W)
    return SimRecord(t=np.arange(steps + 1) * dt, p=Ps, R=Rs, v=vs, residual=res, velocity_residual=vres,
                     tension=tension, energy=energy, work_in=work, final=st)


# ---------------------------------------------------------------------------------------------
# the Sec. IV team in a taut formation, hovering
# ---------------------------------------------------------------------------------------------
def formation_directions(team: HeteroTeam, phi: float, R_o: Array | None = None) -> Array:
    """Cable directions c_{a,i} (N_a, 3) [world] of eq. (34):
    ``c^o_i = [-cos(th_i) sin(phi), -sin(th_i) sin(phi), cos(phi)]``, th_i = -2 pi (i-1)/N_a
    (= -2 pi (i-1)/3 for Sec. IV), rotated by R_o (default identity)."""
    th = -2.0 * np.pi * np.arange(team.n_a) / team.n_a
    c_o = np.column_stack([-np.cos(th) * np.sin(phi), -np.sin(th) * np.sin(phi), np.full(team.n_a, np.cos(phi))])
    return c_o if R_o is None else c_o @ np.asarray(R_o).T


def _align_z(n: Array) -> Array:
    """The rotation closest to I with R z = n (unit), from the axis z x n."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = np.linalg.norm(axis), float(z @ n)
    return np.eye(3) if s < 1e-15 else so3_exp(axis / s * np.arctan2(s, c))


@dataclass(frozen=True)
class HoverInput:
    """The static-equilibrium input of a taut formation at rest, plus a smooth perturbation.

    tension (N_a,) [N] and ground_wrench (N_g, 6) [N, N m]: the equilibrium t of (24) and h_g of
    (26); thrust_W (N_a, 3) [N; world]: ``m_a g_up + t_i c_i`` (3), which the UAV attitudes R_a
    point their z axes along; u0 (n_u,): the equilibrium input (f or f_W, tau = 0; u_g = h_g by
    (1)); amplitude: perturbation scale (0 = pure hover). Call as u(t, state).
    """

    tension: Array
    ground_wrench: Array
    thrust_W: Array
    R_a: Array
    u0: Array
    thrust_vector: bool
    amplitude: float

    def __call__(self, t: float, state: HeteroState) -> Array:
        """u0 plus, per UAV, +-2% thrust and 1e-4 N m torques; per ground robot, 0.5 / 0.3 /
        0.2 N forces and 0.02 N m torques; sines of 0.3-0.9 Hz that vanish at t = 0 (so the
        input is smooth and the start is an equilibrium). Open loop: state is not used."""
        a = self.amplitude
        if a == 0.0:
            return self.u0.copy()
        u = self.u0.copy()
        na, nua = len(self.tension), (6 if self.thrust_vector else 4)
        s = [np.sin(2.0 * np.pi * f * t) for f in (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)]
        for i in range(na):
            k = nua * i
            scale = 1.0 + 0.02 * a * s[(4 + i) % 7]
            if self.thrust_vector:
                u[k:k + 3] = self.thrust_W[i] * scale
            else:
                u[k] *= scale
            u[k + nua - 3:k + nua] += 1e-4 * a * np.array([s[(2 + i) % 7], s[i % 7], s[(1 + i) % 7]])
        for j in range(len(self.ground_wrench)):
            k = nua * na + 6 * j
            u[k:k + 6] += a * np.array([0.5 * s[(1 + j) % 7], 0.3 * s[(3 + j) % 7], 0.2 * s[(6 - j) % 7],
                                        0.02 * s[j % 7], 0.02 * s[(2 + j) % 7], 0.02 * s[(5 + j) % 7]])
        return u


def hover_input(team: HeteroTeam, state: HeteroState, *, uav_share: float = 0.5, amplitude: float = 1.0,
                thrust_vector: bool = False) -> HoverInput:
    """Equilibrium input of a taut formation at rest (velocities zero), with perturbation.

    The UAVs carry ``uav_share`` of the object's weight: t = least squares of
    ``sum gamma_i t_i = uav_share [m_o g_up; 0]`` (14) (exact for a symmetric formation such as
    (34), where the tensions are equal); the ground robots the rest, minimum-norm split
    ``h_g = G_g^+ (w_o - W t)`` (12). Each UAV's thrust is ``m_a g_up + t_i c_i`` (3);
    ``R_a`` aligns body z with it (paper form of B, (5)). At these inputs the UK accelerations
    (21) vanish (tested).
    """
    if not 0.0 <= uav_share <= 1.0:
        raise ConfigError("uav_share", f"must be in [0, 1], got {uav_share}")
    g_up = -team.g_W
    c = hm.cable_directions(team, state)
    ra, rg = team.r_a_o @ state.R_o.T, team.r_g_o @ state.R_o.T
    W = hm.wrench_generators(c, ra)
    w_o = np.r_[team.obj.mass * g_up, 0.0, 0.0, 0.0]  # wrench that holds the object at rest
    t = np.linalg.lstsq(W, uav_share * w_o, rcond=None)[0]
    rest = w_o - W @ t
    if team.n_g:
        h_g = (np.linalg.pinv(hm.grasp_matrices(rg)) @ rest).reshape(team.n_g, 6)
    else:
        h_g = np.zeros((0, 6))
    m_a = np.array([u.mass for u in team.uavs])
    F = m_a[:, None] * g_up + t[:, None] * c
    R_a = np.array([_align_z(f / np.linalg.norm(f)) for f in F])
    nua = 6 if thrust_vector else 4
    u0 = np.zeros(nua * team.n_a + 6 * team.n_g)
    for i in range(team.n_a):
        if thrust_vector:
            u0[6 * i:6 * i + 3] = F[i]
        else:
            u0[4 * i] = np.linalg.norm(F[i])
    u0[nua * team.n_a:] = h_g.ravel()
    return HoverInput(tension=t, ground_wrench=h_g, thrust_W=F, R_a=R_a, u0=u0, thrust_vector=thrust_vector,
                      amplitude=float(amplitude))


def formation_at_rest(team: HeteroTeam, phi: float, p_o: Array = (0.0, 0.0, 1.0), R_o: Array | None = None,
                      R_a: Array | None = None) -> HeteroState:
    """Taut formation (34) at angle phi [rad] around the object at (p_o, R_o), every body at rest;
    UAVs at ``p_o - R_o r^o_a + l c`` (2), ground end-effectors rigidly attached (19)."""
    R_o = np.eye(3) if R_o is None else np.asarray(R_o, dtype=float)
    c = formation_directions(team, phi, R_o)
    z3, z6 = np.zeros((team.n_a, 3)), np.zeros(6)
    state, _ = hm.formation_state(team, np.asarray(p_o, dtype=float), R_o, z6, z6, c, z3, z3, R_a=R_a)
    return state


def run_sec4_hover(duration: float = 3.0, dt: float = 1e-3, *, phi: float = 0.5, uav_share: float = 0.5,
                   amplitude: float = 1.0, thrust_vector: bool = False,
                   team: HeteroTeam | None = None) -> tuple[SimRecord, HoverInput]:
    """The Sec. IV team (3 UAVs, 2 ground robots, the cylinder) from the taut formation (34) at
    ``phi`` [rad], at rest, under :func:`hover_input` (UAVs carry ``uav_share`` of the object's
    weight, the ground robots the rest, plus the smooth perturbation scaled by ``amplitude``).
    Returns the record and the input used."""
    team = sec4_team() if team is None else team
    probe = formation_at_rest(team, phi)
    hover = hover_input(team, probe, uav_share=uav_share, amplitude=amplitude, thrust_vector=thrust_vector)
    state0 = formation_at_rest(team, phi, R_a=hover.R_a)
    return simulate(team, state0, hover, duration, dt, thrust_vector=thrust_vector), hover


def summary(rec: SimRecord) -> dict[str, float]:
    """The figures a run is judged by: max constraint residual and |A_c v| over the run, the
    final ones, max |E - E0 - W_in| [J] and its size relative to max |W_in| and to the kinetic
    scale, the tension range [N], and how far the object moved [m]."""
    eb = np.abs(rec.energy_balance)
    return {
        "duration_s": float(rec.t[-1]),
        "residual_max": float(rec.residual_max.max()),
        "residual_final": float(rec.residual_max[-1]),
        "velocity_residual_max": float(rec.velocity_residual_max.max()),
        "energy_balance_max_J": float(eb.max()),
        "work_in_max_abs_J": float(np.abs(rec.work_in).max()),
        "energy_change_max_abs_J": float(np.abs(rec.energy - rec.energy[0]).max()),
        "tension_min_N": float(rec.tension.min()),
        "tension_max_N": float(rec.tension.max()),
        "object_displacement_m": float(np.linalg.norm(rec.p_o[-1] - rec.p_o[0])),
        "rotation_orthogonality_error": float(np.abs(np.einsum("kbij,kbil->kbjl", rec.R, rec.R) - np.eye(3)).max()),
    }


__all__ = ["InputFn", "SimRecord", "mechanical_energy", "uk_accelerations", "simulate", "formation_directions",
           "HoverInput", "hover_input", "formation_at_rest", "run_sec4_hover", "summary"]
