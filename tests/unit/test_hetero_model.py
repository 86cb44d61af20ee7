"""Paper 2 (Lippi & Marino 2018) team config and constrained model, Sec. II and the appendix.

(a) a bad team file names the field; (b) A_c and b_c of Lemma 2 (eq. (20)) against central
finite differences of the constraints (19) along smooth trajectories of every body; (c) the
Udwadia-Kalaba wrenches (21)-(28) three ways: the Lagrange-multiplier (KKT) form, the printed
form with the symmetric square root M^{1/2}, and zero power h^T v on consistent states; plus the
consistency of (24), (25), (28) with h_c, h_g and the object's equation (10).

All random draws use fixed seeds (numpy Generator, never the global RNG).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from cable_transport.errors import ConfigError
from cable_transport.geometry import skew, so3_exp
from cable_transport.hetero import model as hm
from cable_transport.hetero.team import hetero_team_from_dict, load_hetero_team, sec4_team, sec4_team_path

BASE = yaml.safe_load(sec4_team_path().read_text())


# ---------------------------------------------------------------------------------------------
# (a) config
# ---------------------------------------------------------------------------------------------
def _edited(edit):
    d = copy.deepcopy(BASE)
    edit(d)
    return d


def _set(d, path, value):
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value


@pytest.mark.parametrize("edit,field", [
    (lambda d: d["object"].pop("mass"), "object.mass"),
    (lambda d: _set(d, ("object", "mass"), -5.0), "object.mass"),
    (lambda d: _set(d, ("uavs", 1, "cable_length"), -1.0), "uavs[1].cable_length"),
    (lambda d: _set(d, ("uavs", 0, "colour"), "red"), "uavs[0].colour"),
    (lambda d: _set(d, ("ground_robots", 1, "grip"), 1.0), "ground_robots[1].grip"),
    (lambda d: _set(d, ("payload",), {}), "payload"),
    (lambda d: _set(d, ("object", "density"), 1.0), "object.density"),
    (lambda d: _set(d, ("ground_robots", 0, "R"), [[1, 0, 0], [0, 1, 0], [0, 0, 2]]), "ground_robots[0].R"),
    (lambda d: _set(d, ("ground_robots", 0, "R"), [[1, 0, 0], [0, 1, 0], [0, 0, -1]]), "ground_robots[0].R"),
    (lambda d: _set(d, ("tension_bounds", "t_min"), [2.0, 2.0]), "tension_bounds.t_min"),
    (lambda d: _set(d, ("tension_bounds", "t_max"), [60.0, 60.0, 60.0, 60.0]), "tension_bounds.t_max"),
    (lambda d: _set(d, ("uavs", 2, "r"), [0.1, 0.2]), "uavs[2].r"),
    (lambda d: _set(d, ("ground_robots", 1, "inertia"), [1, 1, 1, 1, 1, -1]), "ground_robots[1].inertia"),
    (lambda d: _set(d, ("uavs",), []), "uavs"),
])
def test_bad_config_names_the_field(edit, field):
    with pytest.raises(ConfigError) as exc:
        hetero_team_from_dict(_edited(edit))
    assert exc.value.field == field, str(exc.value)


def test_sec4_team_values():
    team = sec4_team()
    assert (team.n_a, team.n_g) == (3, 2)
    assert team.obj.mass == 5.0
    np.testing.assert_allclose(np.diag(team.obj.inertia_o), [0.25, 0.25, 0.5])
    np.testing.assert_allclose(team.cable_lengths, 1.0)
    a = -2 * np.pi * np.arange(3) / 3  # r^o_{a,i} = 0.3 [cos a_i, sin a_i, 0], Sec. IV
    np.testing.assert_allclose(team.r_a_o, 0.3 * np.c_[np.cos(a), np.sin(a), 0 * a], atol=1e-12)
    a = np.pi * (3 - 2 * np.arange(1, 3)) / 2
    np.testing.assert_allclose(team.r_g_o, 0.45 * np.c_[np.cos(a), np.sin(a), 0 * a], atol=1e-12)


def test_load_missing_file_and_invalid_yaml(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as exc:
        load_hetero_team(missing)
    assert exc.value.field == str(missing) and "not found" in exc.value.message
    bad = tmp_path / "bad.yaml"
    bad.write_text("object: {mass: 5.0\nuavs: [")
    with pytest.raises(ConfigError) as exc:
        load_hetero_team(bad)
    assert exc.value.field == str(bad) and "invalid YAML" in exc.value.message
    notmap = tmp_path / "list.yaml"
    notmap.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError) as exc:
        load_hetero_team(notmap)
    assert exc.value.field == "<root>"


# ---------------------------------------------------------------------------------------------
# helpers: teams, smooth trajectories, consistent states
# ---------------------------------------------------------------------------------------------
def _tilted_team():
    """The Sec. IV team with non-identity grasp orientations R^o_{g,i} and unequal bodies, so that
    no frame mix-up can hide behind identities."""
    d = copy.deepcopy(BASE)
    d["ground_robots"][0]["rpy_deg"] = [10.0, -20.0, 30.0]
    d["ground_robots"][1]["rpy_deg"] = [0.0, 45.0, 90.0]
    d["ground_robots"][1]["inertia"] = [2, 1.5, 1, 0.3, 0.2, 0.1]
    d["uavs"][1]["mass"] = 1.4
    d["uavs"][2]["inertia"] = [0.009, 0.006, 0.013]
    d["object"]["inertia"] = [0.2, 0.3, 0.45]
    return hetero_team_from_dict(d)


TEAMS = {"sec4": sec4_team(), "tilted": _tilted_team()}


class _Body:
    """p(t) = p0 + p1 t + p2 t^2 + p3 t^3 [m], R(t) = exp(S(a t + b t^2)) R0 (world-frame rotation
    vector). At t = 0: pdot = p1, pddot = 2 p2, omega = a (left Jacobian J_l(0) = I) and
    omegadot = 2 b (d/dt J_l at 0 is S(a)/2, and S(a) a = 0)."""

    def __init__(self, rng, p_nominal, R0=None, omega=None):
        self.p = [p_nominal + 0.2 * rng.normal(size=3)] + [rng.normal(size=3) for _ in range(3)]
        self.R0 = so3_exp(rng.normal(size=3)) if R0 is None else R0
        self.a = rng.normal(size=3) if omega is None else omega
        self.b = rng.normal(size=3)

    def pos(self, t):
        return sum(c * t ** k for k, c in enumerate(self.p))

    def rot(self, t):
        return so3_exp(self.a * t + self.b * t * t) @ self.R0

    def v0(self):
        return np.r_[self.p[1], self.a]

    def vdot0(self):
        return np.r_[2 * self.p[2], 2 * self.b]


class _Trajectory:
    """Independent smooth trajectories of every body, around the Sec. IV formation. Ground
    orientation options: ``"free"`` (R_g unrelated to R_o), ``"zero"`` (R_g(0) = R_o(0) R^o_g,
    own angular velocity: rotational residual 0 at t = 0, its rate not), ``"second"`` (also
    omega_g(0) = omega_o(0): residual and rate 0 at t = 0, omegadot differs)."""

    def __init__(self, team, seed, ground="free"):
        rng = np.random.default_rng(seed)
        self.team = team
        self.obj = _Body(rng, np.array([0.0, 0.0, 1.0]))
        c = np.array([[0.0, 0.0, 1.0]] * team.n_a)
        self.uavs = [_Body(rng, np.array([0.0, 0.0, 1.0]) - self.obj.R0 @ r + team.cable_lengths[i] * c[i])
                     for i, r in enumerate(team.r_a_o)]
        self.ground = []
        for j, g in enumerate(team.ground):
            R0 = None if ground == "free" else self.obj.R0 @ g.R_og
            om = self.obj.a.copy() if ground == "second" else None
            self.ground.append(_Body(rng, np.array([0.0, 0.0, 1.0]) - self.obj.R0 @ g.r_g_o, R0, om))

    def bodies(self):
        return self.uavs + self.ground + [self.obj]

    def state(self, t):
        U, G, O = self.uavs, self.ground, self.obj
        return hm.HeteroState(
            p_a=np.array([b.pos(t) for b in U]), R_a=np.array([b.rot(t) for b in U]),
            v_a=np.array([b.v0() for b in U]),  # velocities are those at t = 0 (used only there)
            p_g=np.array([b.pos(t) for b in G]).reshape(-1, 3), R_g=np.array([b.rot(t) for b in G]).reshape(-1, 3, 3),
            v_g=np.array([b.v0() for b in G]).reshape(-1, 6),
            p_o=O.pos(t), R_o=O.rot(t), v_o=O.v0())

    def vdot0(self):
        return np.concatenate([b.vdot0() for b in self.bodies()])


def _fd2(f, h):
    """Fourth-order central second derivative at 0: truncation -h^4/90 f^(6), rounding
    ~ (64/12) eps |f| / h^2."""
    return (-f(2 * h) + 16 * f(h) - 30 * f(0.0) + 16 * f(-h) - f(-2 * h)) / (12 * h * h)


def _fd1(f, h):
    """Fourth-order central first derivative at 0: truncation h^4/30 f^(5), rounding
    ~ (3/2) eps |f| / h."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def test_trajectory_angular_velocity_is_consistent():
    """The helper's omega(0) = a and omegadot(0) = 2 b against differences of R(t) itself:
    S(omega) = Rdot R^T; omega(t) is recovered at +-h and differenced again."""
    body = _Body(np.random.default_rng(1), np.zeros(3))

    def omega(t, h=1e-4):
        Rd = (body.rot(t + h) - body.rot(t - h)) / (2 * h)
        S = Rd @ body.rot(t).T
        return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])

    np.testing.assert_allclose(omega(0.0), body.a, atol=1e-7)
    np.testing.assert_allclose((omega(1e-3) - omega(-1e-3)) / 2e-3, 2 * body.b, atol=1e-5)


# ---------------------------------------------------------------------------------------------
# (b) A_c, b_c of Lemma 2 against finite differences of (19)
# ---------------------------------------------------------------------------------------------
# Step and tolerance: the residual rows are smooth in t with O(1..100) derivatives for these O(1)
# random coefficients. The 4th-order stencils' truncation error scales as h^4 and their rounding
# error as eps |f| / h^2 (second derivative) or eps |f| / h (first). Measured max |FD - analytic|
# over both teams and all seeds (second derivative of the position rows, where |A vdot - b| <= 18;
# first derivative of the position rows; rotational rows first / second derivative):
#   h = 1e-2: 8.0e-7, 3.5e-7, 7.0e-8, 1.0e-7
#   h = 4e-3: 2.1e-8, 8.9e-9, 1.8e-9, 2.6e-9
#   h = 2e-3: 1.3e-9, 5.5e-10, 1.1e-10, 1.8e-10   <- used
#   h = 1e-3: 7.3e-10, 3.5e-11, 7.0e-12, 1.9e-10  (second derivative: rounding takes over)
# i.e. the error falls as h^4 (x16 per halving) down to the rounding floor: the analytic values
# are the limit. Tolerance 2e-8 absolute (~15x the h = 2e-3 figures) plus 1e-9 relative.
FD_ATOL = 2e-8
H_FD = 2e-3


def _pos_rows(team):
    """Indices of the cable rows and the ground-position rows of (19)."""
    rows = list(range(team.n_a))
    for j in range(team.n_g):
        rows += list(range(team.n_a + 6 * j, team.n_a + 6 * j + 3))
    return np.array(rows)


def _rot_rows(team):
    return np.array([team.n_a + 6 * j + k for j in range(team.n_g) for k in range(3, 6)], dtype=int)


@pytest.mark.parametrize("team_name", sorted(TEAMS))
@pytest.mark.parametrize("seed", range(8))
def test_Ac_bc_second_derivative_of_constraints(team_name, seed):
    """(20): d^2/dt^2 phi(q(t)) = A_c vdot - b_c for the cable rows and the ground-position rows,
    along arbitrary (not constraint-satisfying) smooth motions of every body: those rows' second
    derivatives are exact identities, not only on the constraint manifold."""
    team = TEAMS[team_name]
    traj = _Trajectory(team, seed)
    rows = _pos_rows(team)
    fd = _fd2(lambda t: hm.constraint_residual(team, traj.state(t))[rows], H_FD)
    A, b = hm.constraint_matrices(team, traj.state(0.0))
    an = (A @ traj.vdot0() - b)[rows]
    np.testing.assert_allclose(fd, an, rtol=1e-9, atol=FD_ATOL)
    # and the first derivative (35) is A_c v for the same rows, anywhere
    fd1 = _fd1(lambda t: hm.constraint_residual(team, traj.state(t))[rows], H_FD)
    np.testing.assert_allclose(fd1, (A @ traj.state(0.0).v)[rows], rtol=1e-9, atol=FD_ATOL)


@pytest.mark.parametrize("team_name", sorted(TEAMS))
@pytest.mark.parametrize("seed", range(8))
def test_Ac_rotational_rows_velocity_level(team_name, seed):
    """(35), third line: where the grasp orientation holds (R_g = R_o R^o_g at t = 0) but the
    angular velocities differ, d/dt of the rotational residual equals A_c v = omega_g - omega_o
    (world frame). Before the fix this residual was the grasp-frame rotation vector
    log(R^o_g^T R_o^T R_g), whose rate is R_g^T (omega_g - omega_o): not A_c v."""
    team = TEAMS[team_name]
    traj = _Trajectory(team, 100 + seed, ground="zero")
    rows = _rot_rows(team)
    assert np.abs(hm.constraint_residual(team, traj.state(0.0))[rows]).max() < 1e-12
    fd1 = _fd1(lambda t: hm.constraint_residual(team, traj.state(t))[rows], H_FD)
    v_rows = hm.constraint_velocity_residual(team, traj.state(0.0))[rows]
    assert np.abs(v_rows).max() > 0.1  # a real test: the rates differ
    np.testing.assert_allclose(fd1, v_rows, rtol=1e-9, atol=FD_ATOL)


@pytest.mark.parametrize("team_name", sorted(TEAMS))
@pytest.mark.parametrize("seed", range(4))
def test_Ac_rotational_rows_acceleration_level(team_name, seed):
    """(36), third line, where the orientation constraint and its rate hold at t = 0:
    d^2/dt^2 of the rotational residual = omegadot_g - omegadot_o = A_c vdot - b_c."""
    team = TEAMS[team_name]
    traj = _Trajectory(team, 200 + seed, ground="second")
    rows = _rot_rows(team)
    st = traj.state(0.0)
    assert np.abs(hm.constraint_velocity_residual(team, st)[rows]).max() < 1e-12
    fd = _fd2(lambda t: hm.constraint_residual(team, traj.state(t))[rows], H_FD)
    A, b = hm.constraint_matrices(team, st)
    np.testing.assert_allclose(fd, (A @ traj.vdot0() - b)[rows], rtol=1e-9, atol=FD_ATOL)


def test_fd_error_falls_as_h4():
    """The FD error of the second derivative shrinks ~16x when h halves (4e-3 -> 2e-3): it is
    truncation error of a correct derivative, not a loose tolerance hiding a wrong b_c."""
    team = TEAMS["tilted"]
    traj = _Trajectory(team, 3)
    rows = _pos_rows(team)
    A, b = hm.constraint_matrices(team, traj.state(0.0))
    an = (A @ traj.vdot0() - b)[rows]
    err = [np.abs(_fd2(lambda t: hm.constraint_residual(team, traj.state(t))[rows], h) - an).max()
           for h in (8e-3, 4e-3)]
    assert 8.0 < err[0] / err[1] < 32.0, err


def test_formation_state_is_consistent():
    """formation_state's state satisfies (19) and (35), and its vdot satisfies (20)."""
    team = TEAMS["tilted"]
    for seed in range(5):
        st, vdot = _consistent(team, np.random.default_rng(300 + seed))
        A, b = hm.constraint_matrices(team, st)
        assert np.abs(hm.constraint_residual(team, st)).max() < 1e-12
        assert np.abs(A @ st.v).max() < 1e-12
        np.testing.assert_allclose(A @ vdot, b, atol=1e-11)


# ---------------------------------------------------------------------------------------------
# (c) Udwadia-Kalaba wrenches (21)-(28)
# ---------------------------------------------------------------------------------------------
def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _consistent(team, rng, random_attitudes=True):
    """A random state satisfying (19) and (35) (taut cables, rigid grasps), from formation_state:
    cables within ~50 deg of the vertical, cdot orthogonal to c, cddot with c.cddot = -|cdot|^2."""
    c = _unit(np.array([0.0, 0.0, 1.0]) + 0.6 * rng.normal(size=(team.n_a, 3)))
    w = rng.normal(size=(team.n_a, 3))
    cdot = np.cross(w, c)                      # c rotating with angular velocity w
    wd = rng.normal(size=(team.n_a, 3))
    cddot = np.cross(wd, c) + np.cross(w, cdot)
    R_a = np.array([so3_exp(0.3 * rng.normal(size=3)) for _ in range(team.n_a)]) if random_attitudes else None
    st, vdot = hm.formation_state(team, rng.normal(size=3), so3_exp(rng.normal(size=3)),
                                  rng.normal(size=6), rng.normal(size=6), c, cdot, cddot, R_a=R_a)
    # the UAVs' angular rates do not enter (19): give them some, so that n_a is not trivial
    v_a = st.v_a.copy()
    v_a[:, 3:] = rng.normal(size=(team.n_a, 3))
    return hm.HeteroState(st.p_a, st.R_a, v_a, st.p_g, st.R_g, st.v_g, st.p_o, st.R_o, st.v_o), vdot


def _random_input(team, rng, thrust_vector):
    n_u = (6 if thrust_vector else 4) * team.n_a + 6 * team.n_g
    u = 5.0 * rng.normal(size=n_u)
    if not thrust_vector:  # f_a,i >= 0 and of the order of a hover thrust
        u[0:4 * team.n_a:4] = 10.0 + 5.0 * np.abs(rng.normal(size=team.n_a))
    return u


def _sym_sqrt(M):
    """Symmetric square root M^{1/2} and its inverse from eigh (M is SPD)."""
    lam, Q = np.linalg.eigh(M)
    return (Q * np.sqrt(lam)) @ Q.T, (Q / np.sqrt(lam)) @ Q.T


CASES = [(name, tv, seed) for name in sorted(TEAMS) for tv in (False, True) for seed in range(6)]


@pytest.mark.parametrize("team_name,thrust_vector,seed", CASES)
def test_uk_three_ways(team_name, thrust_vector, seed):
    """h of (21) (as theta - Theta u) and vdot of `accelerations` equal (i) the Lagrange-multiplier
    solution of [[M, A^T], [A, 0]] [vdot; lam] = [B u - n; b], h = A^T lam, and (ii) the printed
    form -M^{1/2} (A_c M^{-1/2})^+ (b_c - A_c M^{-1} (B u - n)); (iii) h^T v = 0 on consistent
    states. Measured max relative differences over all cases: 3.2e-15 (i), 3.7e-15 (ii);
    |h^T v| / (|h| |v|) <= 4.8e-17; |A vdot - b| <= 2e-13. Tolerances: 1e-12 relative to max |h|
    (resp. |vdot|), 1e-14 for the power, 1e-11 for A vdot = b."""
    team = TEAMS[team_name]
    rng = np.random.default_rng(1000 + seed)
    st, _ = _consistent(team, rng)
    B = hm.input_matrix(team, st, thrust_vector=thrust_vector)
    u = _random_input(team, rng, thrust_vector)
    M, n = hm.mass_matrix(team, st), hm.bias_vector(team, st)
    A, b = hm.constraint_matrices(team, st)
    assert np.linalg.matrix_rank(A) == hm.n_constraints(team)

    cw = hm.constraint_wrenches(team, st, B)
    h = cw.theta - cw.Theta @ u
    vdot, h2 = hm.accelerations(team, st, u, B)
    np.testing.assert_allclose(h2, h, rtol=0, atol=1e-12 * np.abs(h).max())

    # (i) KKT / Lagrange multipliers
    nc = A.shape[0]
    K = np.block([[M, A.T], [A, np.zeros((nc, nc))]])
    sol = np.linalg.solve(K, np.r_[B @ u - n, b])
    vdot_kkt, lam = sol[:M.shape[0]], sol[M.shape[0]:]
    np.testing.assert_allclose(h, A.T @ lam, rtol=0, atol=1e-12 * np.abs(h).max())
    np.testing.assert_allclose(vdot, vdot_kkt, rtol=0, atol=1e-12 * np.abs(vdot).max())
    np.testing.assert_allclose(A @ vdot, b, rtol=0, atol=1e-11)

    # (ii) the printed (21) with M^{1/2}
    Mh, Mih = _sym_sqrt(M)
    h_printed = -Mh @ np.linalg.pinv(A @ Mih) @ (b - A @ np.linalg.inv(M) @ (B @ u - n))
    np.testing.assert_allclose(h, h_printed, rtol=0, atol=1e-12 * np.abs(h).max())
    # and (23), (27): theta and Theta blocks of the printed form
    P = -Mh @ np.linalg.pinv(A @ Mih)
    theta_p = P @ (b + A @ np.linalg.solve(M, n))
    Theta_p = P @ A @ np.linalg.solve(M, B)
    na6, ng6 = 6 * team.n_a, 6 * team.n_g
    np.testing.assert_allclose(cw.theta_c, theta_p[:na6], atol=1e-12 * np.abs(theta_p).max())
    np.testing.assert_allclose(cw.Theta_c, Theta_p[:na6], atol=1e-12 * np.abs(Theta_p).max())
    np.testing.assert_allclose(cw.theta_g, theta_p[na6:na6 + ng6], atol=1e-12 * np.abs(theta_p).max())
    np.testing.assert_allclose(cw.Theta_g, Theta_p[na6:na6 + ng6], atol=1e-12 * np.abs(Theta_p).max())

    # (iii) constraint wrenches do no work on consistent states: h^T v = lam^T A v = 0
    v = st.v
    assert abs(h @ v) <= 1e-14 * np.linalg.norm(h) * np.linalg.norm(v)


@pytest.mark.parametrize("team_name,thrust_vector,seed", CASES)
def test_uk_tensions_and_object_wrenches(team_name, thrust_vector, seed):
    """(24): t = tension0 - Tension u is the tension of h_c (h_c,i = [t_i c_i; 0], eq. (6));
    (25) + (28): h_oa + h_og = M_o vdot_o + n_o, the object's equation (10), with the UK vdot;
    h_oa = sum gamma_i t_i, eq. (14); and the ground rows of (16): M_g vdot_g = u_g - h_g."""
    team = TEAMS[team_name]
    rng = np.random.default_rng(2000 + seed)
    st, _ = _consistent(team, rng)
    B = hm.input_matrix(team, st, thrust_vector=thrust_vector)
    u = _random_input(team, rng, thrust_vector)
    cw = hm.constraint_wrenches(team, st, B)
    vdot, h = hm.accelerations(team, st, u, B)
    scale = np.abs(h).max()

    t = cw.tension0 - cw.Tension @ u
    h_c = (cw.theta_c - cw.Theta_c @ u).reshape(team.n_a, 6)
    c = hm.cable_directions(team, st)
    np.testing.assert_allclose(h_c[:, 3:], 0.0, atol=1e-12 * scale)                   # no torque
    np.testing.assert_allclose(h_c[:, :3], t[:, None] * c, atol=1e-11 * scale)        # along c_i
    np.testing.assert_allclose(t, np.einsum("ij,ij->i", h_c[:, :3], c), atol=1e-12 * scale)

    h_oa = cw.h_oa0 - cw.H_oa @ u
    h_og = cw.h_og0 - cw.H_og @ u
    M, n = hm.mass_matrix(team, st), hm.bias_vector(team, st)
    obj_eq = M[-6:, -6:] @ vdot[-6:] + n[-6:]
    np.testing.assert_allclose(h_oa + h_og, obj_eq, atol=1e-10 * scale)
    np.testing.assert_allclose(h_oa + h_og, -h[-6:], atol=1e-11 * scale)            # h = [h_c; h_g; -h_o]
    W = hm.wrench_generators(c, team.r_a_o @ st.R_o.T)
    np.testing.assert_allclose(h_oa, W @ t, atol=1e-11 * scale)

    na6 = 6 * team.n_a
    nu_a = (6 if thrust_vector else 4) * team.n_a
    h_g = cw.theta_g - cw.Theta_g @ u
    for j in range(team.n_g):
        k = na6 + 6 * j
        np.testing.assert_allclose(team.ground[j].inertia @ vdot[k:k + 6],
                                   u[nu_a + 6 * j:nu_a + 6 * j + 6] - h_g[6 * j:6 * j + 6], atol=1e-10 * scale)


def test_input_matrix_forms_agree():
    """B u of the paper form (f along R_a z, (5)) equals the thrust-vector form with
    f_W = f R_a z: the two inputs describe the same forces."""
    team = TEAMS["tilted"]
    rng = np.random.default_rng(7)
    st, _ = _consistent(team, rng)
    u = _random_input(team, rng, False)
    uv = []
    for i in range(team.n_a):
        f, tau = u[4 * i], u[4 * i + 1:4 * i + 4]
        uv += list(f * st.R_a[i] @ hm.E3) + list(tau)
    uv = np.r_[uv, u[4 * team.n_a:]]
    np.testing.assert_allclose(hm.input_matrix(team, st) @ u,
                               hm.input_matrix(team, st, thrust_vector=True) @ uv, atol=1e-12)


def test_grasp_matrix_and_generators():
    """(13), (14): G(r) [f; tau] is the wrench about p_o of f applied at p_o - r;
    gamma_i = [c_i; -S(r_i) c_i]."""
    rng = np.random.default_rng(8)
    r, f, tau = rng.normal(size=(3, 3))
    np.testing.assert_allclose(hm.grasp_matrix(r) @ np.r_[f, tau], np.r_[f, np.cross(-r, f) + tau], atol=1e-14)
    c = _unit(rng.normal(size=(3, 3)))
    rr = rng.normal(size=(3, 3))
    W = hm.wrench_generators(c, rr)
    for i in range(3):
        np.testing.assert_allclose(W[:, i], np.r_[c[i], -skew(rr[i]) @ c[i]], atol=1e-14)
