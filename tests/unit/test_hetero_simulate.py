"""Forward simulation of paper 2's constrained model (16)-(21): the third check of the
Udwadia-Kalaba wrenches (issue 11, Model item 3).

The Sec. IV team starts in the taut formation (34) at phi = 0.5 rad, at rest, under the hover
input (UAVs carry half the object's weight, the ground robots the rest) plus a smooth open-loop
perturbation; RK4 (RKMK4 on SO(3)) at 1 ms for 3 s. Measured with
``.venv/bin/python -m pytest tests/unit/test_hetero_simulate.py -q`` (figures in the tests).
"""

from __future__ import annotations

import numpy as np
import pytest

from cable_transport.errors import ConfigError
from cable_transport.geometry import so3_exp
from cable_transport.hetero import model as hm
from cable_transport.hetero import simulate as hs
from cable_transport.hetero.team import sec4_team

TEAM = sec4_team()


def _packed(st):
    return (np.vstack([st.p_a, st.p_g, st.p_o[None]]), np.concatenate([st.R_a, st.R_g, st.R_o[None]]), st.v)


def _random_state(rng, consistent=True):
    if consistent:
        c = np.array([0.0, 0.0, 1.0]) + 0.5 * rng.normal(size=(3, 3))
        c /= np.linalg.norm(c, axis=1, keepdims=True)
        w = rng.normal(size=(3, 3))
        st, _ = hm.formation_state(TEAM, rng.normal(size=3), so3_exp(rng.normal(size=3)), rng.normal(size=6),
                                   np.zeros(6), c, np.cross(w, c), np.zeros((3, 3)),
                                   R_a=np.array([so3_exp(rng.normal(size=3)) for _ in range(3)]))
        v_a = st.v_a.copy()
        v_a[:, 3:] = rng.normal(size=(3, 3))
        return hm.HeteroState(st.p_a, st.R_a, v_a, st.p_g, st.R_g, st.v_g, st.p_o, st.R_o, st.v_o)
    R = lambda k: np.array([so3_exp(rng.normal(size=3)) for _ in range(k)])  # noqa: E731
    return hm.HeteroState(rng.normal(size=(3, 3)), R(3), rng.normal(size=(3, 6)), rng.normal(size=(2, 3)), R(2),
                          rng.normal(size=(2, 6)), rng.normal(size=3), R(1)[0], rng.normal(size=6))


@pytest.mark.parametrize("thrust_vector", [False, True])
@pytest.mark.parametrize("seed,consistent", [(0, True), (1, True), (2, False), (3, False)])
def test_sim_dynamics_equal_model(thrust_vector, seed, consistent):
    """The simulator's vectorised M, n, A_c, b_c, B are the model's (to rounding), and
    uk_accelerations equals model.accelerations (21)."""
    rng = np.random.default_rng(seed)
    st = _random_state(rng, consistent)
    M, n, A, b, B = hs._Dynamics(TEAM, thrust_vector).matrices(*_packed(st))
    A_m, b_m = hm.constraint_matrices(TEAM, st)
    B_m = hm.input_matrix(TEAM, st, thrust_vector=thrust_vector)
    np.testing.assert_allclose(M, hm.mass_matrix(TEAM, st), rtol=0, atol=1e-15)
    np.testing.assert_allclose(n, hm.bias_vector(TEAM, st), rtol=0, atol=1e-14)
    np.testing.assert_allclose(A, A_m, rtol=0, atol=1e-14)
    np.testing.assert_allclose(b, b_m, rtol=0, atol=1e-13)
    np.testing.assert_allclose(B, B_m, rtol=0, atol=0)
    u = 5.0 * rng.normal(size=B.shape[1])
    vdot, h, _ = hs.uk_accelerations(TEAM, st, u, B_m)
    vdot_m, h_m = hm.accelerations(TEAM, st, u, B_m)
    np.testing.assert_allclose(h, h_m, rtol=0, atol=1e-11 * np.abs(h_m).max())
    np.testing.assert_allclose(vdot, vdot_m, rtol=0, atol=1e-11 * np.abs(vdot_m).max())


def test_formation_and_hover_equilibrium():
    """(34) formation at rest satisfies (19); the hover input is an equilibrium of (21):
    equal tensions t = m_o g / (2 * 3 cos phi) (half the weight on the cables), each ground robot
    a vertical m_o g / 4, and vdot = 0."""
    phi = 0.5
    st = hs.formation_at_rest(TEAM, phi)
    th = -2 * np.pi * np.arange(3) / 3
    np.testing.assert_allclose(hm.cable_directions(TEAM, st),
                               np.c_[-np.cos(th) * np.sin(phi), -np.sin(th) * np.sin(phi), np.full(3, np.cos(phi))],
                               atol=1e-15)
    assert np.abs(hm.constraint_residual(TEAM, st)).max() < 1e-15
    for tv in (False, True):
        hov = hs.hover_input(TEAM, st, uav_share=0.5, amplitude=0.0, thrust_vector=tv)
        np.testing.assert_allclose(hov.tension, 5.0 * 9.81 / (6 * np.cos(phi)), rtol=1e-12)
        np.testing.assert_allclose(hov.ground_wrench, [[0, 0, 5.0 * 9.81 / 4, 0, 0, 0]] * 2, atol=1e-12)
        s0 = hs.formation_at_rest(TEAM, phi, R_a=hov.R_a)
        B = hm.input_matrix(TEAM, s0, thrust_vector=tv)
        vdot, h = hm.accelerations(TEAM, s0, hov(0.0, s0), B)
        assert np.abs(vdot).max() < 1e-12
        cw = hm.constraint_wrenches(TEAM, s0, B)
        np.testing.assert_allclose(cw.tension0 - cw.Tension @ hov(0.0, s0), hov.tension, rtol=1e-12)
    rec, _ = hs.run_sec4_hover(0.05, amplitude=0.0)
    assert np.abs(rec.v).max() < 1e-12 and np.abs(rec.p - rec.p[0]).max() < 1e-14


# Measured on this machine (3 s at 1 ms, paper form of B, 2026-12-16), all at rounding level since
# RK4's truncation error there is ~1e-14 (see the convergence test: x16 per halving of dt):
#   max |constraint_residual| 1.2e-14, max |A_c v| 2.9e-14, max |E - E0 - W_in| 4.5e-13 J
#   (W_in reaches 7.3 J), tensions 8.9..9.6 N, object moved 0.25 m, |R^T R - I| <= 2.2e-14;
#   wall time 7-8 s with the machine shared. Bounds ~10x above.
@pytest.fixture(scope="module")
def hover_run():
    rec, hov = hs.run_sec4_hover(3.0, 1e-3, phi=0.5)
    return rec, hov


def test_sec4_hover_constraint_drift_and_energy_balance(hover_run):
    rec, hov = hover_run
    s = hs.summary(rec)
    assert rec.t[-1] == pytest.approx(3.0) and len(rec.t) == 3001
    # the run is not trivial: the system moved and the inputs did work
    assert s["object_displacement_m"] > 0.1 and s["work_in_max_abs_J"] > 3.0
    assert s["residual_max"] < 1.5e-13, s
    assert s["velocity_residual_max"] < 3e-13, s
    assert s["energy_balance_max_J"] < 5e-12, s
    assert s["rotation_orthogonality_error"] < 2e-13, s
    # the cables stayed taut (t >= t_min = 2 N), so the bilateral constraint (19) stayed valid
    assert s["tension_min_N"] > TEAM.bounds.t_min.min()
    # the recorded tensions are (24) at the recorded states
    k = 1234
    st = hm.HeteroState(rec.p[k, :3], rec.R[k, :3], rec.v[k, :18].reshape(3, 6), rec.p[k, 3:5], rec.R[k, 3:5],
                        rec.v[k, 18:30].reshape(2, 6), rec.p[k, 5], rec.R[k, 5], rec.v[k, 30:])
    cw = hm.constraint_wrenches(TEAM, st)
    np.testing.assert_allclose(rec.tension[k], cw.tension0 - cw.Tension @ hov(rec.t[k], st), rtol=1e-10)
    assert rec.energy[k] == pytest.approx(hs.mechanical_energy(TEAM, st), abs=1e-12)


# Measured (3 s, amplitude 1): dt = 2e-2 / 1e-2 / 5e-3 give max residual 2.2e-9 / 1.35e-10 /
# 8.3e-12 and max |E - E0 - W_in| 5.0e-8 / 3.1e-9 / 2.0e-10 J (paper form), 2.6e-9 / 1.6e-10 /
# 9.9e-12 and 6.1e-8 / 3.9e-9 / 2.4e-10 J (thrust-vector form): ratios 15.9-16.4 = 2^4.
@pytest.mark.parametrize("thrust_vector", [False, True])
def test_fourth_order_convergence(thrust_vector):
    """The drift and the energy-balance error are RK4's truncation error: x16 per halving of dt."""
    figs = []
    for dt in (2e-2, 1e-2):
        rec, _ = hs.run_sec4_hover(3.0, dt, thrust_vector=thrust_vector)
        figs.append((rec.residual_max.max(), np.abs(rec.energy_balance).max()))
    for coarse, fine in zip(*figs):
        assert 12.0 < coarse / fine < 21.0, figs


def _spinning_start():
    """The formation (34) rotating rigidly with the object (omega_o = [0.4, -0.3, 1.0] rad/s,
    cdot = omega_o x c) and tumbling UAVs, under the unperturbed hover input (UAV torques 0):
    exercises the rotation integration of every body."""
    w_o = np.array([0.4, -0.3, 1.0])
    c = hs.formation_directions(TEAM, 0.5)
    z3 = np.zeros((3, 3))
    probe = hs.formation_at_rest(TEAM, 0.5)
    hov = hs.hover_input(TEAM, probe, amplitude=0.0)
    st, _ = hm.formation_state(TEAM, np.array([0.0, 0.0, 1.0]), np.eye(3), np.r_[0.1, 0.0, 0.0, w_o], np.zeros(6),
                               c, np.cross(w_o, c), z3, R_a=hov.R_a)
    v_a = st.v_a.copy()
    v_a[:, 3:] = [[0.5, 0.0, 2.0], [0.0, -0.7, 1.0], [0.3, 0.3, -1.5]]
    return hm.HeteroState(st.p_a, st.R_a, v_a, st.p_g, st.R_g, st.v_g, st.p_o, st.R_o, st.v_o), hov


# Measured (1 s): dt = 2e-2 / 1e-2 / 5e-3: max residual 6.5e-7 / 4.0e-8 / 2.5e-9, max
# |E - E0 - W_in| 5.9e-6 / 3.9e-7 / 2.5e-8 J, drift of the torque-free UAVs' angular momentum
# R I R^T omega 1.7e-10 / 1.1e-11 / 6.7e-13 N m s: ratios 15.5-16.2. The object's rotation enters
# the cable rows through R_o r^o, the UAVs' through their momentum: both are 4th order.
def test_spinning_formation_fourth_order():
    st, hov = _spinning_start()
    assert np.abs(hm.constraint_velocity_residual(TEAM, st)).max() < 1e-14
    I_a = np.array([u.inertia_B for u in TEAM.uavs])
    figs = []
    for dt in (1e-2, 5e-3):
        rec = hs.simulate(TEAM, st, hov, 1.0, dt)
        R_a, w_a = rec.R[:, :3], rec.v[:, :18].reshape(-1, 3, 6)[:, :, 3:]
        L = np.einsum("kbij,bjl,kbml,kbm->kbi", R_a, I_a, R_a, w_a)
        figs.append((rec.residual_max.max(), np.abs(rec.energy_balance).max(), np.abs(L - L[0]).max()))
    for coarse, fine in zip(*figs):
        assert 12.0 < coarse / fine < 21.0, figs
    assert figs[1][0] < 2.5e-8 and figs[1][1] < 2.5e-7 and figs[1][2] < 7e-12, figs


def test_model_path_gives_the_same_trajectory():
    """use_model_accelerations (model.accelerations at every stage) vs the vectorised default."""
    st, hov = _spinning_start()
    a = hs.simulate(TEAM, st, hov, 0.03, 1e-3)
    b = hs.simulate(TEAM, st, hov, 0.03, 1e-3, use_model_accelerations=True)
    for x, y in ((a.p, b.p), (a.R, b.R), (a.v, b.v), (a.tension, b.tension), (a.energy, b.energy)):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-11)


def test_bad_arguments():
    st = hs.formation_at_rest(TEAM, 0.5)
    hov = hs.hover_input(TEAM, st)
    with pytest.raises(ConfigError, match="dt"):
        hs.simulate(TEAM, st, hov, 1.0, 0.0)
    with pytest.raises(ConfigError, match="duration"):
        hs.simulate(TEAM, st, hov, 1.0005, 1e-3)
    with pytest.raises(ConfigError, match="uav_share"):
        hs.hover_input(TEAM, st, uav_share=1.5)
