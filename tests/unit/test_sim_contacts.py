"""Cables that go slack and come back (issue 16): slack-to-taut transitions that settle, reported
tension = delivered force (impulses included), no overstretch after any step, consistent event
counters, on both engines (numpy reference and compiled kernel).

Figures of the issue (before the fix) are reproduced by the helpers below; each test asserts
the property that was violated. Fixed seeds, tolerances stated.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cable_transport import sim
from cable_transport.model import Payload, Team, Uav, default_team
from cable_transport.sim import kernel
from cable_transport.sim.params import sim_params

ENGINES = ["off"] + (["on"] if kernel.AVAILABLE else [])
G = 9.81


# ---------------------------------------------------------------------------------------------
# a pendulum: one UAV hovering (thrust (m_uav + m_L) g, body torque 0) with the payload hanging
# 1 m below it on one cable
# ---------------------------------------------------------------------------------------------
def pendulum_team() -> Team:
    base = default_team()
    return Team(
        payload=Payload(mass=2.0, inertia_com_L=np.array([0.05, 0.06, 0.07]), com_L=np.zeros(3),
                        attachments_L=np.zeros((1, 3))),
        uavs=(Uav(mass=1.0, inertia_diag=np.array([0.01, 0.01, 0.02]), thrust_max=40.0),),
        cable_lengths=np.array([1.0]),
        bounds=dataclasses.replace(base.bounds, t_min=np.array([0.5]), t_max=np.array([30.0])),
        gains=base.gains,
        initial=dataclasses.replace(base.initial, n_W=np.array([[0.0, 0.0, 1.0]])),
        task_axes=(2,),
        gravity=G,
    )


def pendulum_state(team: Team, drop: float = 0.0) -> sim.SimState:
    """At rest, cable vertical, flagged slack; the payload `drop` [m] above its hanging point."""
    s = sim.initial_state(team)
    a = s.p_W + np.array([0.0, 0.0, 1.0 - drop])
    return dataclasses.replace(s, a_W=a[None], R_WB=np.eye(3)[None], taut=np.array([False]),
                               tension=np.zeros(1))


def pendulum_inputs(team: Team) -> sim.UavInputs:
    return sim.UavInputs.torque_mode(np.array([(1.0 + 2.0) * G]), np.zeros((1, 3)))


def run_steps(team, cfg, s, u, n):
    """n single steps; per-step arrays of (tension, impulse, taut, residual) and event sums."""
    T, I, K, Phi = [], [], [], []
    ns = nt = 0
    for _ in range(n):
        s, info = sim.step(team, cfg, s, u)
        T.append(info.tension); I.append(info.impulse); K.append(info.taut); Phi.append(info.residual)
        ns += info.slack_events
        nt += info.taut_events
    return s, np.array(T), np.array(I), np.array(K), np.array(Phi), ns, nt


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("e", [0.2, 0.5])
@pytest.mark.parametrize("drop", [0.0, 0.005])
def test_pendulum_contact_settles_and_reports_its_load(engine, e, drop):
    """Finding 1: a cable at rest (or after a 5 mm drop) with e > 0 jerked every step, was never
    flagged taut and reported 0 N. Now: a few bounces at most, then taut, tension m_L g."""
    team = pendulum_team()
    cfg = sim.SimConfig(dt=1e-3, restitution=e, use_kernel=engine)
    s, T, I, K, Phi, ns, nt = run_steps(team, cfg, pendulum_state(team, drop), pendulum_inputs(team), 500)
    n_imp = int(np.sum(I[:, 0] > 1e-9))
    # bounces from v0 = sqrt(2 g drop) = 0.31 m/s decay as e^k down to g dt: <= 8 for e = 0.5
    assert n_imp <= 10, n_imp
    assert K[-300:, 0].all()                      # resting on its cable: taut
    np.testing.assert_allclose(T[-300:, 0], 2.0 * G, rtol=1e-6)
    np.testing.assert_allclose(T[:, 0], 2.0 * G, rtol=1e-6) if drop == 0.0 else None
    assert np.abs(Phi[:, 0]).max() < 1e-9 if drop == 0.0 else Phi[:, 0].max() < 1e-9
    assert abs(nt - ns) <= 1                      # ends taut: one more taut than slack event


@pytest.mark.parametrize("engine", ENGINES)
def test_pendulum_impulses_do_not_grow_with_1_over_dt(engine):
    team = pendulum_team()
    counts = []
    for dt in (1e-3, 2.5e-4):
        cfg = sim.SimConfig(dt=dt, restitution=0.5, use_kernel=engine)
        _, T, I, K, _, _, _ = run_steps(team, cfg, pendulum_state(team), pendulum_inputs(team),
                                        int(round(0.1 / dt)))
        counts.append(int(np.sum(I[:, 0] > 1e-9)))
        assert K[-1, 0]
    assert max(counts) <= 2, counts


# ---------------------------------------------------------------------------------------------
# reported tension = delivered force, measured independently from each UAV's momentum change
# ---------------------------------------------------------------------------------------------
def cable_force_from_momentum(team: Team, s0: sim.SimState, s1: sim.SimState, dt: float) -> np.ndarray:
    """Mean cable force [N] on each UAV over one step, from m_i dv_i = (f_i R_i e3 - m_i g e3
    - n_i t_i) dt (paper 1, eq. (20); no drag): the thrust direction and the cable direction
    are averaged over the step (error O(dt) of their rates)."""
    mu = np.array([u.mass for u in team.uavs])
    z = 0.5 * (s0.R_WB[:, :, 2] + s1.R_WB[:, :, 2])
    # the thrust command is held over the step (no motor lag): s1.thrust_actual
    f = s1.thrust_actual[:, None] * z - mu[:, None] * G * np.array([0, 0, 1.0])
    P = sim_params(team)

    def n_of(s):
        l = s.a_W - s.p_W - P.b_L @ s.R_WL.T
        return l / np.linalg.norm(l, axis=1, keepdims=True)

    n = n_of(s0) + n_of(s1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    F = f - mu[:, None] * (s1.v_uav_W - s0.v_uav_W) / dt
    return np.sum(F * n, axis=1)


def thrust_loss_run(engine: str, e: float, seconds: float = 2.0, cut: float = 0.2):
    """8-UAV team, closed loop at 100 Hz (controller_tick), UAV 0's thrust cut to 0 for
    `cut` [s] from t = 0.3 s. Returns per-step (t, tension, impulse, taut, delivered,
    residual, slack events, taut events)."""
    from cable_transport.control.task_space import PayloadReference, PayloadStateEstimate
    from cable_transport.control.tick import controller_tick, initial_controller_state
    from cable_transport.control.uav import UavState
    from cable_transport.kinematics import InternalMotionMode

    team = default_team()
    cfg = sim.SimConfig(dt=1e-3, restitution=e, use_kernel=engine)
    s, ctrl, m = sim.initial_state(team), initial_controller_state(team), team.m
    z3 = np.zeros(3)
    ref = PayloadReference(p_W=team.initial.p_W, R_WL=team.initial.R_WL, v_W=z3, omega_W=z3,
                           a_W=z3, omegadot_W=z3)
    rows = []
    for k in range(int(round(seconds / 0.01))):
        payload = PayloadStateEstimate(p_W=s.p_W, R_WL=s.R_WL, v_W=s.v_W, omega_W=s.omega_W)
        uavs = [UavState(s.a_W[i], s.v_uav_W[i], s.R_WB[i], s.omega_B[i]) for i in range(m)]
        ctrl, out = controller_tick(team, ctrl, payload, uavs, ref,
                                    InternalMotionMode.RIGID_WITH_PAYLOAD, 0.0, 0.01)
        thrust = np.array(out.thrust)
        if 0.3 <= k * 0.01 < 0.3 + cut - 1e-9:
            thrust[0] = 0.0
        u = sim.UavInputs(mode=np.zeros(m, dtype=int), thrust=thrust, R_d=out.R_d,
                          omega_d_B=out.omega_d_B, torque_B=np.zeros((m, 3)))
        for _ in range(10):
            s1, info = sim.step(team, cfg, s, u)
            rows.append((s1.t, info.tension, info.impulse, info.taut,
                         cable_force_from_momentum(team, s, s1, cfg.dt), info.residual,
                         info.slack_events, info.taut_events))
            s = s1
    return team, s, rows


@pytest.mark.parametrize("engine", ENGINES[-1:])
@pytest.mark.parametrize("e", [0.0, 0.3])
def test_thrust_loss_reports_delivered_force_every_step(engine, e):
    """Finding 1 (team): after 0.2 s of lost thrust, e = 0.3 left every cable flagged slack at
    0 N while carrying 4.6-5.5 N through impulses; at e = 0 impulses remained and 38-68 % of
    the cable force was missing from the reported tension. Measured before the fix with this
    run: 8182 taut / 8 slack events (e = 0.3), reported - delivered up to 600 N.

    (This loop does not feed the measured tensions back to controller_tick, so UAV 0's outer
    loop keeps bouncing on its cable: a stress case the simulator has to report truthfully; the
    other cables carry the payload. With them fed back the team settles:
    tests/unit/test_uav_slack_recovery.py.)"""
    team, s, rows = thrust_loss_run(engine, e)
    t = np.array([r[0] for r in rows])
    T = np.array([r[1] for r in rows])
    imp = np.array([r[2] for r in rows])
    taut = np.array([r[3] for r in rows])
    F = np.array([r[4] for r in rows])
    late = t > 1.5
    # reported = delivered in every step (momentum estimate; its own error is ~1 mN)
    np.testing.assert_allclose(T, F, atol=0.01)
    # the other cables stay taut and carry their load, without impulses
    assert taut[late][:, 1:].mean() > 0.8  # before the fix: 0.0 at e = 0.3
    assert np.all(T[late][:, [1, 3, 4, 5, 6, 7]].mean(axis=0) > 4.0)
    assert np.sum(imp[late] > 1e-6) / late.sum() < 0.2
    # the cable of the UAV that lost thrust went slack and came back
    assert not taut[(t > 0.35) & (t < 0.5), 0].any()
    ns = sum(r[6] for r in rows)
    nt = sum(r[7] for r in rows)
    assert 0 < nt < 200 and nt - ns == int(taut[-1].sum()) - team.m
    assert np.max(np.array([r[5] for r in rows])) < 1e-9
    assert np.linalg.norm(s.p_W - team.initial.p_W) < 0.05


@pytest.mark.parametrize("engine", ENGINES[-1:])
def test_short_thrust_loss_settles_back_to_hover(engine):
    """0.1 s of lost thrust, e = 0.3: the team recovers, and then every cable is taut and
    reports its hover tension (before the fix, from 1.5 s on: every cable flagged slack,
    0 N reported, jerked every step)."""
    team, s, rows = thrust_loss_run(engine, 0.3, seconds=2.0, cut=0.1)
    t = np.array([r[0] for r in rows])
    T = np.array([r[1] for r in rows])
    imp = np.array([r[2] for r in rows])
    taut = np.array([r[3] for r in rows])
    F = np.array([r[4] for r in rows])
    late = t > 1.5
    np.testing.assert_allclose(T, F, atol=0.01)
    assert taut[late].all()
    assert np.sum(imp[late] > 1e-6) == 0
    t_static = sim.static_tensions(team, team.initial.p_W, team.initial.R_WL, team.initial.n_W)
    np.testing.assert_allclose(T[-1], t_static, atol=0.05)
    assert np.linalg.norm(s.p_W - team.initial.p_W) < 1e-3


@pytest.mark.parametrize("engine", ENGINES)
def test_team_dropped_on_its_cables_settles(engine):
    """8 cables, all slack, the payload 5 mm above its hanging pose, open-loop hover inputs,
    e = 0.3: the simultaneous contacts settle (before the fix, after 1 s: every cable flagged
    slack and jerked every step, 8 impulses per step, 0 N reported, 7512 taut events and 0
    slack events)."""
    team = default_team()
    s0 = sim.initial_state(team)
    u = sim.hover_inputs(team, s0)
    s = dataclasses.replace(s0, p_W=s0.p_W + np.array([0.0, 0.0, 0.005]),
                            taut=np.zeros(team.m, dtype=bool), tension=np.zeros(team.m))
    cfg = sim.SimConfig(restitution=0.3, use_kernel=engine)
    s, T, I, K, Phi, ns, nt = run_steps(team, cfg, s, u, 400)
    assert nt < 100 and nt - ns == int(K[-1].sum())
    assert K[-200:].all()
    assert np.sum(I[-200:] > 1e-6) == 0
    t_static = sim.static_tensions(team, s0.p_W, s0.R_WL, team.initial.n_W)
    np.testing.assert_allclose(T[-1], t_static, atol=0.02)
    assert Phi.max() < 1e-9


# ---------------------------------------------------------------------------------------------
# violent inputs: no overstretch, events consistent
# ---------------------------------------------------------------------------------------------
def violent_run(engine: str, e: float, n_steps: int, seed: int = 7):
    """Default team, random thrust in [0, thrust_max] and random body torques in
    [-torque_max, torque_max] (mode 1), redrawn every 20 steps."""
    team = default_team()
    cfg = sim.SimConfig(dt=1e-3, restitution=e, use_kernel=engine)
    rng = np.random.default_rng(seed)
    s = sim.initial_state(team)
    m = team.m
    tmax = np.array([u.thrust_max for u in team.uavs])
    qmax = np.array([u.torque_max for u in team.uavs])
    phi_max = -np.inf
    n_over = 0
    ns = nt = 0
    taut0 = int(np.sum(s.taut))
    stats = {"force_err": 0.0, "impulse_without_contact": 0}
    for k in range(n_steps // 20):
        u = sim.UavInputs.torque_mode(rng.uniform(0.0, 1.0, m) * tmax,
                                      rng.uniform(-1.0, 1.0, (m, 3)) * qmax)
        for _ in range(20):
            s1, info = sim.advance(team, cfg, s, u, 1)
            phi_max = max(phi_max, float(info.residual.max()))
            n_over += int(info.residual.max() > 1e-9)
            ns += info.slack_events
            nt += info.taut_events
            F = cable_force_from_momentum(team, s, s1, cfg.dt)
            stats["force_err"] = max(stats["force_err"], float(np.abs(info.tension - F).max()))
            if info.taut_events == 0 and info.impulse.max() > 1e-4:
                stats["impulse_without_contact"] += 1
            s = s1
        assert np.all(np.isfinite(s.p_W))
    return s, phi_max, n_over, ns, nt, taut0, stats


@pytest.mark.parametrize("e", [0.0, 0.5])
def test_violent_inputs_never_overstretch(e):
    """Finding 3: overshoot up to 3.9 mm (e = 0.5) / 1.2 mm (e = 0); 1,175 of 5,000 steps ended
    with a cable more than 1e-9 m too long."""
    engine = ENGINES[-1]
    s, phi_max, n_over, ns, nt, taut0, stats = violent_run(engine, e, 5000)
    assert n_over == 0 and phi_max <= 1e-9, (n_over, phi_max)
    # reported = delivered (momentum estimate; UAVs spin at up to ~50 rad/s: its own error
    # is a few 10 mN), and impulses only where a cable reached its length
    assert stats["force_err"] < 0.15, stats
    assert stats["impulse_without_contact"] == 0, stats
    # every slack->taut transition counted as a taut event, every taut->slack as a slack event
    assert nt - ns == int(np.sum(s.taut)) - taut0


def test_violent_inputs_engines_agree():
    """The two engines take the same path through the events (short run, both engines)."""
    if len(ENGINES) < 2:
        pytest.skip("numba not available")
    a = violent_run("off", 0.5, 300)
    b = violent_run("on", 0.5, 300)
    np.testing.assert_allclose(a[0].p_W, b[0].p_W, atol=1e-8)
    np.testing.assert_allclose(a[0].a_W, b[0].a_W, atol=1e-8)
    assert a[3:6] == b[3:6]


@pytest.mark.parametrize("engine", ENGINES)
def test_bounce_counts_as_taut_and_slack_event(engine):
    """Finding 6: with e = 1 a bounce counted as a taut event but not as a slack event
    (331 taut vs 12 slack events)."""
    team = pendulum_team()
    cfg = sim.SimConfig(dt=1e-3, restitution=1.0, use_kernel=engine)
    s0 = pendulum_state(team, drop=0.02)
    s, T, I, K, Phi, ns, nt = run_steps(team, cfg, s0, pendulum_inputs(team), 600)
    assert nt >= 2
    assert nt - ns == int(K[-1, 0]) - int(s0.taut[0])
