"""Constrained model of paper 2 (Lippi & Marino 2018, Sec. II): UAVs on taut cables, ground
end-effectors rigidly grasping the object, and the object, with the Udwadia-Kalaba constraint
wrenches (21)-(28).

Generalised velocity (eq. (17)): ``v = [v_a,1 .. v_a,Na, v_g,1 .. v_g,Ng, v_o]``, every block
``[pdot (3) [m/s; world], omega (3) [rad/s; world]]``, so ``n_v = 6 (N_a + N_g + 1)``.
The model is ``M vdot + n = B u - h`` (17) with the constraint wrenches
``h = [h_c; h_g; -h_o]`` (18) and the ``N_a + 6 N_g`` constraints (19), whose second derivative
is ``A_c vdot = b_c`` (20), derived here (the paper does not print them):

* cable i, ``phi_i = (|d_i|^2 - l_i^2) / 2`` with ``d_i = p_o - R_o r^o_{a,i} - p_{a,i}``
  (= ``-l_i c_{a,i}`` when taut) and ``ddot_i = pdot_o - omega_o x r_{a,i} - pdot_{a,i}``:
  ``d_i^T (pddot_o + S(r_{a,i}) omegadot_o - pddot_{a,i}) = -|ddot_i|^2 + d_i^T S(omega_o)^2 r_{a,i}``
  (the appendix's (36), halved);
* ground i, position: ``pddot_o - pddot_{g,i} + S(r_{g,i}) omegadot_o = S(omega_o)^2 r_{g,i}``;
* ground i, orientation: ``omegadot_{g,i} - omegadot_o = 0``.

Input (eq. (5), (18)): the paper's UAV input is ``u_a,i = [f_a,i, tau_a,i]`` (4) with the thrust
along the body axis ``R_a,i z``. :func:`input_matrix` gives that B, or, with
``thrust_vector=True``, ``u_a,i = [f_W (3), tau (3)]`` with the thrust as a world vector: that
is the flat-output view of Remark 3 (the attitude follows from the thrust direction and the
yaw), which the planner uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..geometry import skew, so3_log
from .team import HeteroTeam

Array = NDArray[np.float64]

E3 = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# grasp matrices and wrench generators
# ---------------------------------------------------------------------------------------------
def grasp_matrix(r_W: Array) -> Array:
    """G(r) of eq. (13): ``[[I, 0], [-S(r), I]]`` (6, 6). Maps a wrench applied at the point
    ``p_o - r`` to the equivalent wrench about the centre of mass ``p_o``."""
    G = np.eye(6)
    G[3:, :3] = -skew(np.asarray(r_W, dtype=float))
    return G


def grasp_matrices(r_W: Array) -> Array:
    """``[G(r_1) ... G(r_k)]`` (6, 6k) of eq. (12) (bar G_a or bar G_g) for r_W (k, 3)."""
    r_W = np.asarray(r_W, dtype=float).reshape(-1, 3)
    return np.hstack([grasp_matrix(r) for r in r_W]) if len(r_W) else np.zeros((6, 0))


def wrench_generators(c_W: Array, r_a_W: Array) -> Array:
    """gamma_i(c_{a,i}) of eq. (14) as columns, (6, N_a): ``[c_i; -S(r_{a,i}) c_i]``.

    c_W (N_a, 3): unit cable directions (attach point -> UAV) [world]; r_a_W (N_a, 3): r_{a,i}
    [m; world]. The wrench about the centre of mass of tensions t is ``W t`` (eq. (14)).
    """
    c_W = np.asarray(c_W, dtype=float).reshape(-1, 3)
    r = np.asarray(r_a_W, dtype=float).reshape(-1, 3)
    return np.vstack([c_W.T, -np.cross(r, c_W).T])


# ---------------------------------------------------------------------------------------------
# state
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HeteroState:
    """Configuration and velocity of every body, world frame.

    p_a (N_a, 3) [m], R_a (N_a, 3, 3), v_a (N_a, 6) [m/s, rad/s]: UAVs (eq. (5));
    p_g (N_g, 3), R_g (N_g, 3, 3), v_g (N_g, 6): ground end-effectors (eq. (1));
    p_o (3,), R_o (3, 3), v_o (6,): the object (eq. (10)).
    """

    p_a: Array
    R_a: Array
    v_a: Array
    p_g: Array
    R_g: Array
    v_g: Array
    p_o: Array
    R_o: Array
    v_o: Array

    def __post_init__(self) -> None:
        for name, shape in (("p_a", (-1, 3)), ("R_a", (-1, 3, 3)), ("v_a", (-1, 6)),
                            ("p_g", (-1, 3)), ("R_g", (-1, 3, 3)), ("v_g", (-1, 6)),
                            ("p_o", (3,)), ("R_o", (3, 3)), ("v_o", (6,))):
            a = np.asarray(getattr(self, name), dtype=float).reshape(shape)
            if not np.all(np.isfinite(a)):
                raise ConfigError(f"state.{name}", "contains NaN or inf")
            object.__setattr__(self, name, a)

    @property
    def v(self) -> Array:
        """Stacked generalised velocity v (n_v,) of eq. (17)."""
        return np.concatenate([self.v_a.ravel(), self.v_g.ravel(), self.v_o])


def check_state(team: HeteroTeam, state: HeteroState) -> None:
    """Raise ConfigError naming the field if the state does not fit the team."""
    if state.p_a.shape[0] != team.n_a or state.R_a.shape[0] != team.n_a or state.v_a.shape[0] != team.n_a:
        raise ConfigError("state.p_a", f"expected {team.n_a} UAVs")
    if state.p_g.shape[0] != team.n_g or state.R_g.shape[0] != team.n_g or state.v_g.shape[0] != team.n_g:
        raise ConfigError("state.p_g", f"expected {team.n_g} ground robots")


def n_velocity(team: HeteroTeam) -> int:
    """n_v = 6 (N_a + N_g + 1)."""
    return 6 * (team.n_a + team.n_g + 1)


def n_constraints(team: HeteroTeam) -> int:
    """Number of constraints (19): N_a + 6 N_g."""
    return team.n_a + 6 * team.n_g


# ---------------------------------------------------------------------------------------------
# the unconstrained model (16)-(18)
# ---------------------------------------------------------------------------------------------
def mass_matrix(team: HeteroTeam, state: HeteroState) -> Array:
    """M = diag{M_a, M_g, M_o} (n_v, n_v) of eqs. (6), (16), (18); rotational inertias in the world
    frame (``R I^B R^T``)."""
    n = n_velocity(team)
    M = np.zeros((n, n))
    for i, u in enumerate(team.uavs):
        k = 6 * i
        M[k:k + 3, k:k + 3] = u.mass * np.eye(3)
        M[k + 3:k + 6, k + 3:k + 6] = state.R_a[i] @ u.inertia_B @ state.R_a[i].T
    for j, g in enumerate(team.ground):
        k = 6 * (team.n_a + j)
        M[k:k + 6, k:k + 6] = g.inertia
    k = n - 6
    M[k:k + 3, k:k + 3] = team.obj.mass * np.eye(3)
    M[k + 3:, k + 3:] = state.R_o @ team.obj.inertia_o @ state.R_o.T
    return M


def bias_vector(team: HeteroTeam, state: HeteroState) -> Array:
    """n = [n_a; 0_{6N_g}; n_o] (n_v,) of eqs. (6), (11), (18): ``[-m g; omega x I omega]`` per
    rigid body (the ground end-effectors' imposed dynamics (1) have no bias)."""
    n = np.zeros(n_velocity(team))
    g = team.g_W
    for i, u in enumerate(team.uavs):
        w = state.v_a[i, 3:]
        I_W = state.R_a[i] @ u.inertia_B @ state.R_a[i].T
        n[6 * i:6 * i + 3] = -u.mass * g
        n[6 * i + 3:6 * i + 6] = np.cross(w, I_W @ w)
    w = state.v_o[3:]
    I_W = state.R_o @ team.obj.inertia_o @ state.R_o.T
    n[-6:-3] = -team.obj.mass * g
    n[-3:] = np.cross(w, I_W @ w)
    return n


def input_matrix(team: HeteroTeam, state: HeteroState, *, thrust_vector: bool = False) -> Array:
    """B of eq. (18) (n_v, n_u), ``u = [u_a,1 .. u_a,Na, u_g,1 .. u_g,Ng]``.

    Paper form: ``B_a,i = [[R_a,i z, 0], [0, I_3]]`` (6, 4), ``u_a,i = [f, tau]``. With
    ``thrust_vector``: ``B_a,i = I_6``, ``u_a,i = [f_W (3), tau (3)]`` (Remark 3).
    Ground: ``I_6`` per robot; object rows zero.
    """
    na_u = 6 if thrust_vector else 4
    nu = na_u * team.n_a + 6 * team.n_g
    B = np.zeros((n_velocity(team), nu))
    for i in range(team.n_a):
        r, c = 6 * i, na_u * i
        if thrust_vector:
            B[r:r + 6, c:c + 6] = np.eye(6)
        else:
            B[r:r + 3, c] = state.R_a[i] @ E3
            B[r + 3:r + 6, c + 1:c + 4] = np.eye(3)
    for j in range(team.n_g):
        r, c = 6 * (team.n_a + j), na_u * team.n_a + 6 * j
        B[r:r + 6, c:c + 6] = np.eye(6)
    return B


# ---------------------------------------------------------------------------------------------
# constraints (19) and their second derivative (20)
# ---------------------------------------------------------------------------------------------
def _r_W(team: HeteroTeam, state: HeteroState) -> tuple[Array, Array]:
    """r_{a,i} (N_a, 3) and r_{g,i} (N_g, 3) in the world frame: ``R_o r^o``."""
    return team.r_a_o @ state.R_o.T, team.r_g_o @ state.R_o.T


def constraint_residual(team: HeteroTeam, state: HeteroState) -> Array:
    """Residual of the constraints (19), zero when they hold, (N_a + 6 N_g,).

    Cable i: ``(|d_i|^2 - l_i^2) / 2`` [m^2]; ground i: ``p_o - p_g,i - R_o r^o_g,i`` [m] and
    ``log(R_g,i (R_o R^o_g,i)^T)`` [rad; world] (the grasp's orientation error as a world-frame
    rotation vector: where it is zero its rate is ``omega_g,i - omega_o``, the row of A_c v in
    (35); the grasp-frame vector ``log(R^o_g^T R_o^T R_g)`` would have rate
    ``R_g^T (omega_g - omega_o)`` instead).
    """
    ra, rg = _r_W(team, state)
    out = np.zeros(n_constraints(team))
    d = state.p_o - ra - state.p_a
    out[:team.n_a] = 0.5 * (np.einsum("ij,ij->i", d, d) - team.cable_lengths ** 2)
    for j, g in enumerate(team.ground):
        k = team.n_a + 6 * j
        out[k:k + 3] = state.p_o - state.p_g[j] - rg[j]
        out[k + 3:k + 6] = so3_log(state.R_g[j] @ (state.R_o @ g.R_og).T)
    return out


def constraint_velocity_residual(team: HeteroTeam, state: HeteroState) -> Array:
    """First derivative of the constraints, eq. (35) (cable rows halved as in
    :func:`constraint_residual`): ``A_c v`` (N_a + 6 N_g,)."""
    A, _ = constraint_matrices(team, state)
    return A @ state.v


def constraint_matrices(team: HeteroTeam, state: HeteroState) -> tuple[Array, Array]:
    """A_c (N_a + 6N_g, n_v) and b_c (N_a + 6N_g,) of Lemma 2, eq. (20): ``A_c vdot = b_c``.

    Rows as derived in the module docstring. Being the Jacobian of scleronomic constraints,
    ``A_c v`` is also their first derivative (35), so the constraint wrenches, which lie in
    ``range(A_c^T)``, do no work.
    """
    na, ng = team.n_a, team.n_g
    nv = n_velocity(team)
    A = np.zeros((n_constraints(team), nv))
    b = np.zeros(n_constraints(team))
    ra, rg = _r_W(team, state)
    po, vo, wo = state.p_o, state.v_o[:3], state.v_o[3:]
    ko = nv - 6
    for i in range(na):
        d = po - ra[i] - state.p_a[i]
        dd = vo - np.cross(wo, ra[i]) - state.v_a[i, :3]
        A[i, 6 * i:6 * i + 3] = -d
        A[i, ko:ko + 3] = d
        A[i, ko + 3:ko + 6] = d @ skew(ra[i])
        b[i] = -dd @ dd + d @ np.cross(wo, np.cross(wo, ra[i]))
    for j in range(ng):
        k, kg = na + 6 * j, 6 * (na + j)
        A[k:k + 3, ko:ko + 3] = np.eye(3)
        A[k:k + 3, kg:kg + 3] = -np.eye(3)
        A[k:k + 3, ko + 3:ko + 6] = skew(rg[j])
        b[k:k + 3] = np.cross(wo, np.cross(wo, rg[j]))
        A[k + 3:k + 6, kg + 3:kg + 6] = np.eye(3)
        A[k + 3:k + 6, ko + 3:ko + 6] = -np.eye(3)
    return A, b


# ---------------------------------------------------------------------------------------------
# Udwadia-Kalaba constraint wrenches (21)-(28)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConstraintWrenches:
    """The affine maps ``x = x0 - X u`` of the constraint wrenches, eqs. (21)-(28).

    theta, Theta: h of (21) (n_v,), (n_v, n_u); theta_c, Theta_c: h_c (22)-(23);
    theta_g, Theta_g: h_g (26)-(27); tension0, Tension: t of (24) (N_a,), (N_a, n_u);
    h_oa0, H_oa: h_{o,a} of (25); h_og0, H_og: h_{o,g} of (28) (6,), (6, n_u).
    """

    theta: Array
    Theta: Array
    theta_c: Array
    Theta_c: Array
    theta_g: Array
    Theta_g: Array
    tension0: Array
    Tension: Array
    h_oa0: Array
    H_oa: Array
    h_og0: Array
    H_og: Array


def cable_directions(team: HeteroTeam, state: HeteroState) -> Array:
    """c_{a,i} (N_a, 3): unit vectors attach point -> UAV (eq. (2)) [world]."""
    ra, _ = _r_W(team, state)
    d = state.p_a - (state.p_o - ra)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def constraint_wrenches(team: HeteroTeam, state: HeteroState, B: Array | None = None) -> ConstraintWrenches:
    """theta - Theta u forms of eqs. (21)-(28) at ``state``.

    (21) reads ``h = -M^{1/2} (A_c M^{-1/2})^+ (b_c - A_c M^{-1} (B u - n))``. With
    ``X = A_c M^{-1/2}``, ``X^+ = X^T (X X^T)^+``, so ``M^{1/2} X^+ = A_c^T (A_c M^{-1} A_c^T)^+``:
    that form (same value, no matrix square root, tested against the printed one) is used.
    B defaults to the paper's input matrix (:func:`input_matrix`).
    """
    check_state(team, state)
    M = mass_matrix(team, state)
    n = bias_vector(team, state)
    if B is None:
        B = input_matrix(team, state)
    A, b = constraint_matrices(team, state)
    Minv = np.linalg.inv(M)
    K = A.T @ np.linalg.pinv(A @ Minv @ A.T)
    theta = -K @ (b + A @ Minv @ n)
    Theta = -K @ A @ Minv @ B
    na6 = 6 * team.n_a
    theta_c, Theta_c = theta[:na6], Theta[:na6]
    theta_g, Theta_g = theta[na6:na6 + 6 * team.n_g], Theta[na6:na6 + 6 * team.n_g]
    c = cable_directions(team, state)
    # t = C_a^T (I kron G_c)^T h_c (24): the force part of each h_c,i projected on c_i
    Sel = np.zeros((team.n_a, na6))
    for i in range(team.n_a):
        Sel[i, 6 * i:6 * i + 3] = c[i]
    ra, rg = _r_W(team, state)
    Ga = grasp_matrices(ra)
    Gc = np.zeros((na6, na6))  # I_Na kron G_c G_c^T keeps the force part of each h_c,i
    for i in range(team.n_a):
        Gc[6 * i:6 * i + 3, 6 * i:6 * i + 3] = np.eye(3)
    Gg = grasp_matrices(rg)
    return ConstraintWrenches(
        theta=theta, Theta=Theta, theta_c=theta_c, Theta_c=Theta_c, theta_g=theta_g, Theta_g=Theta_g,
        tension0=Sel @ theta_c, Tension=Sel @ Theta_c,
        h_oa0=Ga @ Gc @ theta_c, H_oa=Ga @ Gc @ Theta_c,
        h_og0=Gg @ theta_g, H_og=Gg @ Theta_g,
    )


def accelerations(team: HeteroTeam, state: HeteroState, u: Array, B: Array | None = None) -> tuple[Array, Array]:
    """vdot (n_v,) and the constraint wrenches h (n_v,) of ``M vdot + n = B u - h`` with h of (21)."""
    if B is None:
        B = input_matrix(team, state)
    cw = constraint_wrenches(team, state, B)
    h = cw.theta - cw.Theta @ np.asarray(u, dtype=float)
    vdot = np.linalg.solve(mass_matrix(team, state), B @ u - bias_vector(team, state) - h)
    return vdot, h


# ---------------------------------------------------------------------------------------------
# the configuration of a rigid formation around a moving object
# ---------------------------------------------------------------------------------------------
def formation_state(team: HeteroTeam, p_o: Array, R_o: Array, v_o: Array, vdot_o: Array,
                    c_W: Array, cdot_W: Array, cddot_W: Array,
                    R_a: Array | None = None) -> tuple[HeteroState, Array]:
    """The state and the constraint-consistent accelerations vdot of every body, given the
    object's motion and the cable directions with their derivatives.

    p_o (3,), R_o (3, 3), v_o (6,) and vdot_o (6,) of the object [world]; c_W, cdot_W, cddot_W
    (N_a, 3): cable directions and derivatives. UAVs from eq. (2),
    ``p_a = p_o - R_o r^o_a + l c``; ground end-effectors rigidly attached (19):
    ``p_g = p_o - R_o r^o_g``, ``R_g = R_o R^o_g``, ``omega_g = omega_o``. UAV attitudes R_a
    (default identity) and angular rates (zero) do not enter the constraints.
    """
    ra, rg = team.r_a_o @ R_o.T, team.r_g_o @ R_o.T
    l = team.cable_lengths[:, None]
    w, wd, a = v_o[3:], vdot_o[3:], vdot_o[:3]
    p_a = p_o - ra + l * c_W
    pd_a = v_o[:3] - np.cross(w, ra) + l * cdot_W
    pdd_a = a - np.cross(wd, ra) - np.cross(w, np.cross(w, ra)) + l * cddot_W
    p_g = p_o - rg
    pd_g = v_o[:3] - np.cross(w, rg)
    pdd_g = a - np.cross(wd, rg) - np.cross(w, np.cross(w, rg))
    na, ng = team.n_a, team.n_g
    R_a = np.tile(np.eye(3), (na, 1, 1)) if R_a is None else R_a
    state = HeteroState(
        p_a=p_a, R_a=R_a, v_a=np.hstack([pd_a, np.zeros((na, 3))]),
        p_g=p_g, R_g=np.array([R_o @ g.R_og for g in team.ground]).reshape(ng, 3, 3),
        v_g=np.hstack([pd_g, np.tile(w, (ng, 1))]).reshape(ng, 6),
        p_o=p_o, R_o=R_o, v_o=v_o,
    )
    vdot = np.concatenate([np.hstack([pdd_a, np.zeros((na, 3))]).ravel(),
                           np.hstack([pdd_g, np.tile(wd, (ng, 1))]).ravel(), vdot_o])
    return state, vdot


__all__ = [
    "grasp_matrix", "grasp_matrices", "wrench_generators", "HeteroState", "check_state", "n_velocity",
    "n_constraints", "mass_matrix", "bias_vector", "input_matrix", "constraint_residual",
    "constraint_velocity_residual", "constraint_matrices", "ConstraintWrenches", "cable_directions",
    "constraint_wrenches", "accelerations", "formation_state",
]
