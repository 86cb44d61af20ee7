"""Gains derived from the control rate (cable_transport.control.rate_gains, issue 15).

The sampled-loop model against its closed forms, and the reason for it in the core closed loop:
the 8-UAV team carries the payload 0.9 m along +x (0.3 m/s cruise) at 50 Hz with every command
applied one period late (a real-time tick missed by every command); the team's gains, tuned at
100 Hz, lose the cables; the rate-derived ones carry it."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cable_transport import sim
from cable_transport.control.rate_gains import ZETA_MIN, delay_ticks, gains_for_rate, rate_scale, sampled_damping
from cable_transport.control.task_space import PayloadReference, PayloadStateEstimate
from cable_transport.control.tick import controller_tick, initial_controller_state
from cable_transport.control.uav import UavState
from cable_transport.kinematics import InternalMotionMode
from cable_transport.model import default_team


def test_sampled_damping_tends_to_the_continuous_one() -> None:
    for kp, kd in ((144.0, 24.0), (36.0, 6.0), (100.0, 4.0)):
        zeta_c = kd / (2.0 * np.sqrt(kp))
        for d in (0, 1, 3):
            assert sampled_damping(kp, kd, 1e-4, d) == pytest.approx(zeta_c, abs=5e-3)


def test_delay_and_slow_sampling_cost_damping_then_stability() -> None:
    kp, kd = 144.0, 24.0  # the team's UAV loop
    z = [sampled_damping(kp, kd, T, 1) for T in (0.005, 0.01, 0.02, 0.04)]
    assert z[0] > 0.99 and z[1] > 0.99 and 0.3 < z[2] < 0.5 and z[3] < 0.0
    assert sampled_damping(kp, kd, 0.02, 0) > sampled_damping(kp, kd, 0.02, 1)
    with pytest.raises(ValueError):
        sampled_damping(kp, kd, 0.0)


def test_rate_scale_is_the_largest_that_keeps_the_damping() -> None:
    kp, kd, T = 144.0, 24.0, 0.02
    s = rate_scale(kp, kd, T)
    assert 0.6 < s < 0.9
    assert sampled_damping(s * s * kp, s * kd, T) >= ZETA_MIN - 1e-5
    assert sampled_damping((s + 0.01) ** 2 * kp, (s + 0.01) * kd, T) < ZETA_MIN
    assert rate_scale(kp, kd, 0.01) == 1.0
    # an underdamped design (zeta 0.2) is asked to keep 0.2, not 0.7
    s_u = rate_scale(100.0, 4.0, 0.01)
    assert sampled_damping(s_u * s_u * 100.0, s_u * 4.0, 0.01) >= 0.2 - 1e-5


def test_delay_ticks_rounds_the_budget_up() -> None:
    assert delay_ticks(0.0, 100.0) == 0 and delay_ticks(0.01, 100.0) == 1
    assert delay_ticks(0.011, 100.0) == 2 and delay_ticks(0.03, 50.0) == 2
    for bad in ((-0.1, 100.0), (0.01, 0.0), (float("nan"), 50.0)):
        with pytest.raises(ValueError, match="latency_budget_s"):
            delay_ticks(*bad)


def test_gains_for_rate_keeps_100_hz_and_scales_below() -> None:
    g = default_team().gains
    for rate, budget in ((100.0, 0.01), (25.0, 0.0), (50.0, 0.0)):  # lockstep: no delay
        h = gains_for_rate(g, rate, budget)
        for f in ("k1", "k2", "K1", "K2", "kp_att", "kd_att"):
            np.testing.assert_array_equal(getattr(h, f), getattr(g, f))
    h50 = gains_for_rate(g, 50.0, 0.02)
    s = h50.k1 / g.k1
    np.testing.assert_allclose(h50.k2, g.k2 * s * s)
    assert np.all(s < 0.9)
    np.testing.assert_array_equal(h50.kp_att, g.kp_att)
    np.testing.assert_array_equal(h50.K1, g.K1)  # the 6 rad/s payload loop keeps its damping
    h50_30 = gains_for_rate(g, 50.0, 0.03)  # ct_demo's real-time budget: two ticks at 50 Hz
    assert np.all(h50_30.k1 < h50.k1) and np.all(h50_30.K1 < g.K1)
    h100_30 = gains_for_rate(g, 100.0, 0.03)  # three ticks at 100 Hz
    assert np.all(h100_30.k1 < g.k1) and np.all(h100_30.k1 > h50_30.k1)
    for h, rate in ((h50_30, 50.0), (h100_30, 100.0)):
        for kp, kd in zip(h.k2, h.k1):
            assert sampled_damping(kp, kd, 1.0 / rate, delay_ticks(0.03, rate)) >= ZETA_MIN - 1e-5
    with pytest.raises(ValueError, match="control_rate_hz"):
        gains_for_rate(g, float("nan"), 0.0)


def _reference(team, t: float) -> PayloadReference:
    """+x: 1 s cosine ramp to 0.3 m/s, 2 s cruise, 1 s ramp down, from t = 0.5 s."""
    v_max, z3 = 0.3, np.zeros(3)
    u = t - 0.5
    if u <= 0.0:
        x = v = a = 0.0
    elif u < 1.0:
        x, v, a = v_max * (u - np.sin(np.pi * u) / np.pi) / 2, v_max * (1 - np.cos(np.pi * u)) / 2, \
            v_max * np.pi / 2 * np.sin(np.pi * u)
    elif u < 3.0:
        x, v, a = v_max / 2 + v_max * (u - 1.0), v_max, 0.0
    elif u < 4.0:
        w = u - 3.0
        x = 2.5 * v_max + v_max * (w + np.sin(np.pi * w) / np.pi) / 2
        v, a = v_max * (1 + np.cos(np.pi * w)) / 2, -v_max * np.pi / 2 * np.sin(np.pi * w)
    else:
        x, v, a = 3.0 * v_max, 0.0, 0.0
    return PayloadReference(p_W=team.initial.p_W + [x, 0.0, 0.0], R_WL=team.initial.R_WL,
                            v_W=np.array([v, 0.0, 0.0]), omega_W=z3, a_W=np.array([a, 0.0, 0.0]),
                            omegadot_W=z3)


def _transport(gains, rate_hz: float, delay_ticks: int, seconds: float = 5.0) -> float:
    """Max payload position error [mm] (against the reference at the state's time)."""
    team = default_team()
    team = replace(team, gains=gains)
    cfg = sim.SimConfig(dt=1e-3)
    s, ctrl, m = sim.initial_state(team), initial_controller_state(team), team.m
    T, steps = 1.0 / rate_hz, int(round(1.0 / (rate_hz * 1e-3)))
    late = [sim.hover_inputs(team, s)] * delay_ticks
    worst = 0.0
    for _ in range(int(round(seconds * rate_hz))):
        payload = PayloadStateEstimate(p_W=s.p_W, R_WL=s.R_WL, v_W=s.v_W, omega_W=s.omega_W)
        uavs = [UavState(s.a_W[i], s.v_uav_W[i], s.R_WB[i], s.omega_B[i]) for i in range(m)]
        ctrl, out = controller_tick(team, ctrl, payload, uavs, _reference(team, s.t),
                                    InternalMotionMode.RIGID_WITH_PAYLOAD, 0.0, T,
                                    tension_meas=None if s.tension is None else np.asarray(s.tension))
        late.append(sim.UavInputs(mode=np.zeros(m, dtype=int), thrust=np.array(out.thrust), R_d=out.R_d,
                                  omega_d_B=out.omega_d_B, torque_B=np.zeros((m, 3))))
        s, _ = sim.advance(team, cfg, s, late.pop(0), steps)
        worst = max(worst, float(np.linalg.norm(s.p_W - _reference(team, s.t).p_W)))
        if worst > 0.1:  # lost: no need to watch it fall
            break
    return 1e3 * worst


def test_rate_gains_carry_the_payload_with_late_commands_at_50_hz() -> None:
    g = default_team().gains
    derived = gains_for_rate(g, 50.0, 0.02)  # commands up to a period late
    assert _transport(g, 50.0, 1) > 100.0                  # tuned at 100 Hz: cables lost
    late = _transport(derived, 50.0, 1)
    on_time_nominal, on_time = _transport(g, 50.0, 0), _transport(derived, 50.0, 0)
    assert late < 8.0, late
    assert on_time < on_time_nominal + 0.5, (on_time, on_time_nominal)  # costs little on time
