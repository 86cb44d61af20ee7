"""Physics tests of the multibody simulator (issue 4): conservation laws, equilibrium, cable
slack/taut transitions, RK4 order, rigid grasp, configuration errors.

Each test runs on the compiled kernel when numba is importable and on the numpy reference
otherwise (``SIM_KERNEL=off`` forces the reference); test_sim_kernel.py checks they agree.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from cable_transport.errors import ConfigError
from cable_transport.model import GroundRobot, Payload, Team, Uav, default_team
from cable_transport import sim
from cable_transport.sim import cables as simcables
from cable_transport.sim.params import sim_params

KERNEL = os.environ.get("SIM_KERNEL", "auto")


def cfg_(**kw) -> sim.SimConfig:
    kw.setdefault("use_kernel", KERNEL)
    return sim.SimConfig(**kw)


def run(team, cfg, state, inputs, n, ground=None, every=None):
    """n steps; returns final state and list of StepInfo (every step, or every `every`)."""
    infos, states = [], []
    for k in range(n):
        state, info = sim.step(team, cfg, state, inputs, ground)
        if every is None or k % every == 0:
            infos.append(info)
            states.append(state)
    return state, infos, states


def spinning_state(team, rate=2.0, seed=0, scale=0.3):
    """Default formation in rigid rotation about the vertical through the payload CoM plus a
    random perturbation, projected onto the cable constraints."""
    rng = np.random.default_rng(seed)
    s = sim.initial_state(team)
    c = s.p_W + s.R_WL @ team.payload.com_L
    w = np.array([0.0, 0.0, rate])
    v = np.cross(w, s.p_W - c) + scale * rng.standard_normal(3)
    va = np.cross(w, s.a_W - c) + scale * rng.standard_normal((team.m, 3))
    wB = np.einsum("mji,j->mi", s.R_WB, w) + scale * rng.standard_normal((team.m, 3))
    s = dataclasses.replace(s, v_W=v, omega_W=w + 0.2 * scale * rng.standard_normal(3),
                            v_uav_W=va, omega_B=wB)
    return sim.constrain_velocities(team, s)


def zero_inputs(m):
    return sim.UavInputs.torque_mode(np.zeros(m), np.zeros((m, 3)))


def phidot(team, s):
    P = sim_params(team)
    return simcables.cable_state(P, s.p_W, s.R_WL, s.v_W, s.omega_W, s.a_W, s.v_uav_W)[3]


# ---------------------------------------------------------------------------------------------
def radial_spin_team() -> Team:
    """Default team, gravity off, cables horizontal and radial: a relative equilibrium when
    spinning about the vertical (centrifugal loading keeps every cable taut)."""
    base = dataclasses.replace(default_team(), gravity=0.0)
    b = base.payload.attachments_L
    n = np.c_[b[:, :2], np.zeros(len(b))]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return dataclasses.replace(base, initial=dataclasses.replace(base.initial, n_W=n))


@pytest.mark.parametrize("kw", [{}, {"projection": False, "baumgarte_omega": 40.0}])
def test_conservation_gravity_off_zero_inputs(kw):
    team = radial_spin_team()
    cfg = cfg_(**kw)
    s0 = spinning_state(team, rate=3.0)
    assert np.max(np.abs(phidot(team, s0))) < 1e-12
    E0 = sim.total_energy(team, s0)
    P0, L0 = sim.momentum(team, s0)
    s, infos, states = run(team, cfg, s0, zero_inputs(team.m), 1000)
    assert all(i.taut.all() for i in infos), "the test needs taut cables throughout"
    assert min(i.tension.min() for i in infos) > 1.0
    assert max(np.abs(i.residual).max() for i in infos) < 1e-9
    assert sum(i.taut_events + i.slack_events for i in infos) == 0
    E = np.array([sim.total_energy(team, x) for x in states])
    # the motion is not trivial: cable forces redistribute a lot of kinetic energy
    ke_uav = [0.5 * np.sum(x.v_uav_W ** 2) for x in states]
    assert np.ptp(ke_uav) > 2e-3 * E0  # (a missing centripetal term in phi_dd fails below)
    assert np.max(np.abs(E - E0)) < 2e-9 * E0
    P, L = sim.momentum(team, s)
    np.testing.assert_allclose(P, P0, atol=1e-10 * (1 + np.abs(P0).max()))
    np.testing.assert_allclose(L, L0, atol=1e-10 * (1 + np.abs(L0).max()))


def test_energy_changes_by_input_work():
    team = default_team()
    cfg = cfg_()
    s0 = sim.initial_state(team)
    hov = sim.hover_inputs(team, s0)
    m = team.m
    torque = 0.004 * np.sin(np.arange(3 * m)).reshape(m, 3)
    u = sim.UavInputs.torque_mode(1.06 * hov.thrust, torque)
    E0 = sim.total_energy(team, s0)

    def power(s):
        f = s.thrust_actual[:, None] * s.R_WB[:, :, 2]
        return float(np.sum(f * s.v_uav_W) + np.sum(s.torque_actual * s.omega_B))

    # the motor states of s0 are the hover ones: start the power integral from the commanded
    s = dataclasses.replace(s0, thrust_actual=u.thrust.copy(), torque_actual=torque.copy())
    pw = [power(s)]
    n = 600
    for _ in range(n):
        s, info = sim.step(team, cfg, s, u)
        assert info.taut.all()
        pw.append(power(s))
    pw = np.array(pw)
    h = cfg.dt
    work = h / 3.0 * (pw[0] + pw[-1] + 4 * pw[1:-1:2].sum() + 2 * pw[2:-1:2].sum())  # Simpson
    dE = sim.total_energy(team, s) - E0
    assert abs(work) > 1.0  # the inputs do real work
    assert abs(dE - work) < 1e-6 * abs(work)


@pytest.mark.parametrize("variant", ["default", "com_offset_tilted"])
def test_hanging_equilibrium(variant):
    team = default_team()
    if variant != "default":
        pl = team.payload
        team = dataclasses.replace(
            team,
            payload=Payload(mass=pl.mass, inertia_com_L=pl.inertia_com_L,
                            com_L=np.array([0.04, -0.03, -0.02]), attachments_L=pl.attachments_L),
        )
    cfg = cfg_()
    s0 = sim.initial_state(team)
    u = sim.hover_inputs(team, s0)
    n_W = (s0.a_W - s0.p_W - team.payload.attachments_L @ s0.R_WL.T)
    n_W /= np.linalg.norm(n_W, axis=1, keepdims=True)
    t_static = sim.static_tensions(team, s0.p_W, s0.R_WL, n_W)
    assert t_static.min() > 0.5
    # the static solution satisfies (24) with the CoM offset
    b_W = team.payload.attachments_L @ s0.R_WL.T
    W = np.vstack([n_W.T, np.cross(b_W, n_W).T])
    c = s0.R_WL @ team.payload.com_L
    fg = np.array([0, 0, team.payload.mass * team.gravity])
    np.testing.assert_allclose(W @ t_static, np.concatenate([fg, np.cross(c, fg)]), atol=1e-10)
    s, infos, _ = run(team, cfg, s0, u, 2000, every=100)
    for i in infos:
        np.testing.assert_allclose(i.tension, t_static, rtol=1e-8)
    np.testing.assert_allclose(s.p_W, s0.p_W, atol=1e-9)
    np.testing.assert_allclose(s.R_WL, s0.R_WL, atol=1e-9)
    np.testing.assert_allclose(s.a_W, s0.a_W, atol=1e-9)
    np.testing.assert_allclose(s.R_WB, s0.R_WB, atol=1e-9)
    assert np.abs(s.v_uav_W).max() < 1e-9 and np.abs(s.v_W).max() < 1e-9


def test_wrong_com_handling_would_move():
    """Guard for the test above: hover inputs computed for a CoM at O_L do not hold a payload
    whose CoM is offset (so the equilibrium test can fail)."""
    team0 = default_team()
    pl = team0.payload
    team = dataclasses.replace(team0, payload=Payload(
        mass=pl.mass, inertia_com_L=pl.inertia_com_L, com_L=np.array([0.04, -0.03, -0.02]),
        attachments_L=pl.attachments_L))
    s0 = sim.initial_state(team0)
    u = sim.hover_inputs(team0, s0)
    s, _, _ = run(team, cfg_(), s0, u, 200)
    assert np.abs(s.omega_W).max() > 1e-3


# ---------------------------------------------------------------------------------------------
def one_uav_team(b=(0.0, 0.0, 0.0), gravity=0.0) -> Team:
    base = default_team()
    return Team(
        payload=Payload(mass=2.0, inertia_com_L=np.array([0.05, 0.06, 0.07]),
                        com_L=np.zeros(3), attachments_L=np.array([b])),
        uavs=(Uav(mass=1.0, inertia_diag=np.array([0.01, 0.01, 0.02])),),
        cable_lengths=np.array([1.0]),
        bounds=dataclasses.replace(base.bounds, t_min=np.array([0.5]), t_max=np.array([10.0])),
        gains=base.gains,
        initial=dataclasses.replace(base.initial, n_W=np.array([[0.0, 0.0, 1.0]])),
        task_axes=(2,),
        gravity=gravity,
    )


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_slack_to_taut_jerk_collinear(e):
    team = one_uav_team()
    cfg = cfg_(restitution=e)
    s0 = sim.initial_state(team)
    n = np.array([0.6, 0.0, 0.8])
    s0 = dataclasses.replace(
        s0, a_W=(s0.p_W + 0.95 * n)[None], v_W=np.array([-0.3, 0.0, -0.4]) + np.array([0, 0.2, 0]),
        v_uav_W=(0.7 * n + np.array([0, 0.2, 0]))[None], taut=np.array([False]), tension=np.zeros(1))
    rel0 = float(n @ (s0.v_uav_W[0] - s0.v_W))  # 1.2 m/s stretching
    P0, L0 = sim.momentum(team, s0)
    s = s0
    for k in range(200):
        prev = s
        s, info = sim.step(team, cfg, s, zero_inputs(1))
        if info.taut_events:
            break
    else:
        pytest.fail("cable never became taut")
    assert np.isclose(np.linalg.norm(prev.a_W[0] - prev.p_W) , 1.0, atol=2e-3)
    assert info.impulse[0] > 0.0
    rel1 = float(n @ (s.v_uav_W[0] - s.v_W))
    assert rel1 == pytest.approx(-e * rel0, abs=1e-9)
    P1, L1 = sim.momentum(team, s)
    np.testing.assert_allclose(P1, P0, atol=1e-12)
    np.testing.assert_allclose(L1, L0, atol=1e-9)
    # perpendicular velocities untouched by a jerk along the cable
    assert s.v_uav_W[0, 1] == pytest.approx(0.2, abs=1e-12)
    # the jerk happens at the located crossing time inside the step; after it the cable
    # shortens at -e * rel0 for the rest of the step
    assert -cfg.dt * abs(rel1) - 1e-9 <= info.residual[0] <= 1e-9
    if e == 0.0:
        assert abs(info.residual[0]) < 1e-9
    assert bool(info.taut[0]) == (e == 0.0)
    # energy: lost fraction (1 - e^2) of the relative kinetic energy along the cable
    mu_red = 1.0 * 2.0 / 3.0
    dE = sim.total_energy(team, s) - sim.total_energy(team, s0)
    assert dE == pytest.approx(-0.5 * mu_red * (1 - e * e) * rel0 ** 2, abs=1e-9)


def test_slack_to_taut_jerk_offset_attachment():
    team = one_uav_team(b=(0.2, -0.1, 0.1))
    cfg = cfg_()
    s0 = sim.initial_state(team)
    rng = np.random.default_rng(3)
    s0 = dataclasses.replace(
        s0, a_W=s0.a_W - np.array([[0.1, 0.05, 0.05]]), v_W=0.2 * rng.standard_normal(3),
        omega_W=0.5 * rng.standard_normal(3), v_uav_W=np.array([[0.3, 0.1, 1.0]]),
        taut=np.array([False]), tension=np.zeros(1))
    P0, L0 = sim.momentum(team, s0)
    E0 = sim.total_energy(team, s0)
    s = s0
    events = 0
    for _ in range(400):
        s, info = sim.step(team, cfg, s, zero_inputs(1))
        events += info.taut_events
    assert events >= 1
    P1, L1 = sim.momentum(team, s)
    np.testing.assert_allclose(P1, P0, atol=1e-12)
    np.testing.assert_allclose(L1, L0, atol=1e-7)
    assert sim.total_energy(team, s) < E0  # inelastic
    assert np.all(np.isfinite(s.p_W))


# ---------------------------------------------------------------------------------------------
def test_rk4_fourth_order():
    team = default_team()
    s0 = sim.initial_state(team)
    hov = sim.hover_inputs(team, s0)
    m = team.m
    u = sim.UavInputs.torque_mode(hov.thrust * (1.0 + 0.05 * np.cos(np.arange(m))),
                                  0.01 * np.sin(np.arange(3 * m)).reshape(m, 3))
    T = 0.48

    def final(dt):
        s, infos, _ = run(team, cfg_(dt=dt), s0, u, int(round(T / dt)), every=1)
        assert all(i.taut.all() and i.tension.min() > 0.3 for i in infos)
        return np.concatenate([s.p_W, s.a_W.ravel(), s.v_uav_W.ravel(), s.R_WL.ravel()])

    ref = final(T / 1536)
    errs = [np.abs(final(T / k) - ref).max() for k in (24, 48, 96)]
    assert errs[0] > 1e-8  # far above round-off
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 11.0 < r1 < 22.0 and 11.0 < r2 < 22.0, (errs, r1, r2)


# ---------------------------------------------------------------------------------------------
def test_rigid_grasp_fixed_and_grasp_wrench_consistent():
    base = default_team()
    Mg = np.diag([4.0, 5.0, 6.0, 0.5, 0.6, 0.7])
    Mg[0, 4] = Mg[4, 0] = 0.2
    gr = GroundRobot(inertia=Mg, grasp_L=np.array([0.3, -0.1, -0.1]),
                     damping=np.array([2.0, 2.0, 2.0, 0.3, 0.3, 0.3]))
    team = dataclasses.replace(base, ground=(gr,))
    cfg = cfg_()
    s = sim.initial_state(team)
    u = sim.hover_inputs(team, s)
    P = sim_params(team)
    h = cfg.dt

    def vg(x):
        r = x.R_WL @ gr.grasp_L
        return np.concatenate([x.v_W + np.cross(x.omega_W, r), x.omega_W])

    max_fix, max_dyn, scale = 0.0, 0.0, 0.0
    for k in range(600):
        ug = np.array([[3.0 * np.sin(4 * k * h), 2.0, 1.5 * np.cos(3 * k * h), 0.2, -0.1, 0.3 * np.sin(5 * k * h)]])
        s1, info = sim.step(team, cfg, s, u, ug)
        # the end-effector pose: grasp point welded to the payload
        max_fix = max(max_fix, np.abs(info.grasp_W[0] - (s1.p_W + s1.R_WL @ gr.grasp_L)).max())
        # the imposed dynamics (paper 2, eq. (1)): M_g vdot_g = u_g - D v_g - h_g
        # (ug constant over the step -> midpoint rule, error O(dt^2))
        lhs = Mg @ (vg(s1) - vg(s)) / h
        rhs = ug[0] - P.D_g[0] * 0.5 * (vg(s1) + vg(s)) - info.grasp_wrench[0]
        max_dyn = max(max_dyn, np.abs(lhs - rhs).max())
        scale = max(scale, np.abs(info.grasp_wrench[0]).max())
        s = s1
    assert max_fix < 1e-6
    assert scale > 1.0  # the grasp carries real load
    assert max_dyn < 2e-3 * scale
    assert np.linalg.norm(s.p_W - team.initial.p_W) > 0.02  # it moved


# ---------------------------------------------------------------------------------------------
def test_slack_detection_no_nan():
    team = default_team()
    cfg = cfg_()
    s = sim.initial_state(team)
    u = sim.hover_inputs(team, s)
    thrust = u.thrust.copy()
    thrust[[0, 5]] = 0.0  # two UAVs descend (the others still carry the payload)
    u = dataclasses.replace(u, thrust=thrust)
    slack_seen = np.zeros(team.m, dtype=bool)
    for k in range(1000):
        was_slack = ~s.taut
        s, info = sim.step(team, cfg, s, u)
        assert np.all(np.isfinite(info.tension)) and np.all(np.isfinite(s.a_W))
        assert np.all(info.tension >= 0.0)
        slack = ~info.taut
        # reported tension = delivered force: 0 for a cable slack over the whole step
        assert np.all(info.tension[slack & was_slack & (info.impulse == 0.0)] == 0.0)
        slack_seen |= slack
        if k == 100:
            assert not info.taut[0] and not info.taut[5]
            assert info.residual[0] < -1e-3
    assert slack_seen[0] and slack_seen[5]
    assert np.all(np.isfinite(s.p_W)) and np.all(np.isfinite(s.R_WB))


def test_all_thrust_cut_free_fall():
    team = default_team()
    s = sim.initial_state(team)
    u = sim.hover_inputs(team, s)
    u = dataclasses.replace(u, thrust=np.zeros(team.m))
    s, info = sim.advance(team, cfg_(), s, u, 200)
    assert np.all(info.tension < 1e-6)
    np.testing.assert_allclose(s.v_W, [0, 0, -team.gravity * 0.2], atol=1e-6)


# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "d, field",
    [({"dt": -1e-3}, "dt"), ({"dt": "x"}, "dt"), ({"restitution": 1.5}, "restitution"),
     ({"wind_W": [1, 2]}, "wind_W"), ({"sigma_attitude": -0.1}, "sigma_attitude"),
     ({"projection": "yes"}, "projection"), ({"drag_linear_uav": float("nan")}, "drag_linear_uav"),
     ({"bogus": 1}, "bogus"), ({"use_kernel": "maybe"}, "use_kernel")],
)
def test_bad_config_rejected(d, field):
    with pytest.raises(ConfigError) as err:
        sim.sim_config_from_dict(d)
    assert field in str(err.value)
    assert err.value.field == field


def test_good_config_roundtrip():
    c = sim.sim_config_from_dict({"dt": 0.002, "restitution": 0.3, "wind_W": [1, 0, 0]})
    assert c.dt == 0.002 and c.restitution == 0.3 and c.wind_W[0] == 1.0
    assert sim.sim_config_from_dict(None).dt == sim.SimConfig().dt
