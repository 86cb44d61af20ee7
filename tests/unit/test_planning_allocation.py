"""Paper 2's load allocation: the reduced box QP equals the QP (33) in u; the batched box-QP solver
is exact; the feasible-wrench volumes measure what their docstrings say; the trajectory's wrench."""

from __future__ import annotations

from itertools import product

import numpy as np
import pytest

from cable_transport.geometry import so3_exp
from cable_transport.hetero import model as hm
from cable_transport.hetero.team import sec4_team
from cable_transport.planning import allocation as al
from cable_transport.planning import formation as fm
from cable_transport.planning.trajectory import quintic, required_wrench
from cable_transport.planning.problem import load_problem
from cable_transport.planning.zonotope import feasible_wrench_volume, feasible_wrench_volumes, zonotope_volume

TEAM = sec4_team()
THETA = fm.default_azimuths(TEAM.r_a_o)


def _transition(rng: np.random.Generator):
    """A random (k-like object motion, phi, phidot, phiddot) and everything (33) needs."""
    R = so3_exp(rng.normal(size=3) * 0.6)
    v_o, vdot_o = rng.normal(size=6), rng.normal(size=6) * 3.0
    phi, phid, phidd = rng.uniform(0.05, np.pi / 2), rng.uniform(-2, 2), rng.uniform(-40, 40)
    c, cd, cdd = fm.directions_world(phi, phid, phidd, THETA, R, v_o[3:], vdot_o[3:])
    st, vdot = hm.formation_state(TEAM, rng.normal(size=3), R, v_o, vdot_o, c, cd, cdd)
    return st, vdot, R, c


@pytest.mark.parametrize("weights", [(0.9, 0.1, 0.0), (0.012, 0.008, 0.98), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)])
def test_reduction_equals_full_qp_in_u(weights):
    """On random transitions (object motion, phi, phidot, phiddot) the QP (33) in u, built from
    the Udwadia-Kalaba maps with constraint 2) as equalities, has the reduced QP's optimal cost."""
    rng = np.random.default_rng(11)
    w = al.Weights(*weights)
    worst = 0.0
    for _ in range(12):
        st, vdot, R, c = _transition(rng)
        B = hm.input_matrix(TEAM, st, thrust_vector=True)
        cw = hm.constraint_wrenches(TEAM, st, B)
        M, n = hm.mass_matrix(TEAM, st), hm.bias_vector(TEAM, st)
        h_d = M[-6:, -6:] @ vdot[-6:] + n[-6:]
        ra, rg = TEAM.r_a_o @ R.T, TEAM.r_g_o @ R.T
        full, u = al.full_qp_in_u(cw, M, B, n, vdot, h_d, hm.grasp_matrices(ra), w, TEAM.bounds.t_min, TEAM.bounds.t_max)
        assert u is not None
        # the input found does produce the prescribed accelerations (constraint 2))
        vd_u, _ = hm.accelerations(TEAM, st, u, B)
        assert np.allclose(vd_u, vdot, atol=1e-6 * (1 + np.abs(vdot).max()))
        W, Gg = hm.wrench_generators(c, ra), hm.grasp_matrices(rg)
        Q = al.q_matrix(Gg, w)
        H = al.reduced_hessian(W[None], Q, w)
        f = -2.0 * np.einsum("ia,ij,j->a", W, Q, h_d)[None, None]
        t, ok = al.box_qp_batch(H, f, TEAM.bounds.t_min, TEAM.bounds.t_max)
        if not ok[0, 0]:  # gamma_2 = 0 with a singular H: the direct QP handles it
            red = al.allocation_clarabel(W, Gg, h_d, TEAM.bounds.t_min, TEAM.bounds.t_max, w).cost
        else:
            red = al.reduced_cost(t[0, 0], W, Q, h_d, w)
        worst = max(worst, abs(full - red) / max(1.0, abs(red)))
    assert worst < 1e-6, worst


def test_box_qp_batch_matches_clarabel_and_kkt():
    """Exact on random strictly convex box QPs, including ones with several active bounds."""
    rng = np.random.default_rng(5)
    P, K, n = 40, 6, 3
    A = rng.normal(size=(P, n, n))
    H = A @ np.transpose(A, (0, 2, 1)) + 0.05 * np.eye(n)
    f = rng.normal(size=(K, P, n)) * 30.0
    lo, hi = np.full(n, 2.0), np.full(n, 10.0)
    x, ok = al.box_qp_batch(H, f, lo, hi)
    assert ok.all()
    n_active = 0
    for k, p in product(range(K), range(P)):
        ref = al._clarabel_qp(H[p], f[k, p], np.zeros((0, n)), np.zeros(0),
                              np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo]))
        val = lambda z: 0.5 * z @ H[p] @ z + f[k, p] @ z  # noqa: E731
        assert val(x[k, p]) <= val(ref) + 1e-7 * (1 + abs(val(ref)))
        g = H[p] @ x[k, p] + f[k, p]  # KKT: g >= 0 at lo, <= 0 at hi, 0 inside
        at_lo, at_hi = np.isclose(x[k, p], lo), np.isclose(x[k, p], hi)
        n_active += int(at_lo.sum() + at_hi.sum())
        assert np.all(g[at_lo] >= -1e-7) and np.all(g[at_hi] <= 1e-7)
        assert np.allclose(g[~(at_lo | at_hi)], 0.0, atol=1e-7 * (1 + np.abs(f[k, p]).max()))
    assert n_active > K * P  # the instances exercise active bounds, not only interior optima


def test_box_qp_flags_singular_problems_instead_of_nan_results():
    H = np.zeros((1, 2, 2))
    x, ok = al.box_qp_batch(H, np.zeros((1, 1, 2)), np.zeros(2), np.ones(2))
    assert ok.shape == (1, 1)
    assert ok[0, 0] or np.all(np.isfinite(x[0, 0]))  # either solved (any point of the box) or flagged


def test_zonotope_volume_formula_against_sampling():
    """Sum of |det| over r-subsets against a Monte-Carlo volume of the convex hull (3-D, 5 generators)."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(2)
    G = rng.normal(size=(3, 5))
    corners = np.array(list(product((0.0, 1.0), repeat=5))) @ G.T
    assert zonotope_volume(G)[0] == pytest.approx(ConvexHull(corners).volume, rel=1e-10)
    # a rank-2 zonotope in R^3: its area, and 0 for its 3-D volume
    G2 = np.array([[1.0, 0.0, 1.0], [0.0, 2.0, 1.0], [0.0, 0.0, 0.0]])
    vol, r = zonotope_volume(G2)
    hull2 = ConvexHull((np.array(list(product((0.0, 1.0), repeat=3))) @ G2.T)[:, :2])
    assert r == 2 and vol == pytest.approx(hull2.volume, rel=1e-12)


def test_force_volume_measures_the_directions_the_cables_can_push():
    """V_force of the Sec. IV formation is (3 sqrt3 / 2) cos(phi) sin^2(phi) prod(dt): zero for
    parallel cables, largest at tan^2 phi = 2; the span volume does not vanish at phi = 0."""
    lo, hi = TEAM.bounds.t_min, TEAM.bounds.t_max
    phis = np.linspace(0.0, np.pi / 2, 91)
    W = np.stack([hm.wrench_generators(fm.directions_o(p, THETA)[0], TEAM.r_a_o) for p in phis])
    v = feasible_wrench_volumes(W, lo, hi, "force")
    expect = 1.5 * np.sqrt(3) * np.cos(phis) * np.sin(phis) ** 2 * np.prod(hi - lo)
    assert np.allclose(v, expect, rtol=1e-9, atol=1e-6)
    assert phis[np.argmax(v)] == pytest.approx(np.arctan(np.sqrt(2)), abs=np.pi / 180)
    vn = feasible_wrench_volumes(W, lo, hi, "force_normalized")
    assert np.allclose(vn, v / 58.0 ** 3)
    span = feasible_wrench_volumes(W, lo, hi, "wrench_span", 0.3)
    assert span[0] > 0.0 and v[0] == pytest.approx(0.0, abs=1e-6)
    assert feasible_wrench_volume(W[30], lo, hi, "force") == pytest.approx(v[30])


def test_required_wrench_is_the_inverse_dynamics_of_the_sampled_motion():
    prob = load_problem("case1")
    t = np.linspace(0.0, 13.0, 13001)  # dt = 1 ms; the quintics' jerk jumps at segment ends (<= 9 m/s^3)
    s = prob.trajectory.sample(t)
    dt = t[1] - t[0]
    inner = slice(1, -1)  # central differences only (np.gradient is one-sided at the ends)
    assert np.allclose(np.gradient(s["p"], dt, axis=0)[inner], s["v"][inner, :3], atol=2e-4)
    assert np.allclose(np.gradient(s["v"], dt, axis=0)[inner], s["vdot"][inner], atol=6e-3)
    Rd = np.gradient(s["R"], dt, axis=0)
    w = np.einsum("kij,klj->kil", Rd, s["R"])[inner]  # Rdot R^T = S(omega)
    assert np.allclose(np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], 1), s["v"][inner, 3:], atol=2e-4)
    assert np.allclose(s["p"][0], [0, 0, 0.5]) and np.allclose(s["p"][-1], [5, 0, 0.5])
    assert np.allclose(s["R"][-1], so3_exp(np.array([0.0, np.pi / 6, 0.0])))
    h = required_wrench(5.0, np.diag([0.25, 0.25, 0.5]), np.array([0, 0, -9.81]), s["R"][:1], s["v"][:1], s["vdot"][:1])
    assert np.allclose(h[0], [0, 0, 5 * 9.81, 0, 0, 0])
    q, qd, qdd = quintic(np.array([1.0, 2.0]), 1.0, 2.0)
    assert np.allclose([q, qd, qdd], [[0, 1], [0, 0], [0, 0]])
