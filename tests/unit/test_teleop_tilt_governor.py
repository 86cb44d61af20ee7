"""Issue 14, "infeasible pilot": full stick (0.35 rad/s of pitch) into the teleop's tilt limit.

Found in the fault suite's over-tilt trial (tests/faults/test_infeasible.py, scenario B through
the graph, lockstep): the tilt governor simulated the whole jerk-limited stop grid step by grid
step (rotations on SO(3)) at EVERY grid point near the limit, which at full stick cost ~28 ms
per 10 ms grid step on this machine. teleop_node fell behind sim time: its 50 Hz timer fired
5 times in the second from 8 to 9 s of one run (/teleop/diagnostics 'tick'), the references it
published were 0.26 s apart, each later call covered more grid points and cost more. The
controllers extrapolate a late reference at constant rate (second order) and brake it after
reference_timeout_s, so the payload was flown up to 13.2 deg, past the team's wrench-feasible
window (~13.5 deg); the distributor answered INFEASIBLE_CLOSEST, 3 cables went slack and the
team did not come back at the 12 deg hold. The reference itself never passed 12.03 deg.

The closed loop below reproduces that in the core: the teleop filter is stepped as teleop_node
steps it (a 50 Hz timer on sim time, dt = now - last), but its reference reaches the
controllers only when the call is done: at sim time ``t + work * COST_S * RTF`` (``work``: the
grid-step evaluations of the call, counted; COST_S and RTF as measured), and the timer's next
period after that. The controllers use it as controller_node's ReferenceTracker does
(extrapolated to the tick, braked after reference_timeout_s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cable_transport import sim
from cable_transport.control.task_space import PayloadReference, PayloadStateEstimate
from cable_transport.control.tick import controller_tick, initial_controller_state
from cable_transport.control.uav import UavState
from cable_transport.kinematics import InternalMotionMode
from cable_transport.model import default_team
from cable_transport.teleop import filter as tf

TILT_MAX = 0.21        # [rad] teleop.yaml's tilt_max_rad (12 deg)
FULL_STICK = 0.35      # [rad/s] teleop default v_max of pitch = joy.v_scale at full stick
PERIOD = 0.02          # [s] teleop_node rate_hz 50 (scenario B)
TICK = 0.01            # [s] control period (100 Hz)
TIMEOUT = 0.5          # [s] controllers' reference_timeout_s
# cost model of one call, in evaluations of the tracker (_axis_step) or of a grid rotation
# (_rotation_at) or of the governor's bound: 30 us each (this VM under nice 19: _axis_step
# 17 us, a grid rotation with its renormalisation ~60 us); lockstep RTF 1.36 (the run's)
COST_S = 30e-6
RTF = 1.36


def _script(t: float, rate: float) -> float:
    """tests/faults/data/over_tilt_session.yaml: idle 1.5 s, pitch 5 s, hold 1 s, back 1.5 s."""
    if 1.5 <= t < 6.5:
        return rate
    if 7.5 <= t < 9.0:
        return -rate
    return 0.0


class _Counter:
    def __init__(self, monkeypatch):
        self.n = 0
        for name in ("_axis_step", "_rotation_at", "stop_tilt_bound"):
            if hasattr(tf, name):
                fn = getattr(tf, name)
                monkeypatch.setattr(tf, name, self._wrap(fn))

    def _wrap(self, fn):
        def counted(*a, **k):
            self.n += 1
            return fn(*a, **k)
        return counted


def _ref(st: tf.FilterState) -> PayloadReference:
    return PayloadReference(p_W=np.array(st.p_W), R_WL=np.array(st.R_WL), v_W=np.array(st.v[:3]),
                            omega_W=np.array(st.v[3:]), a_W=np.array(st.a[:3]), omegadot_W=np.array(st.a[3:]))


def _consumer(ref: PayloadReference, stamp: float, t: float) -> PayloadReference:
    """controller_node ReferenceTracker.at: extrapolated (second order) while fresh, braked after."""
    from controller_node.conversions import held_reference

    return held_reference(ref, t - stamp, TIMEOUT)


def timed_loop(monkeypatch, rate: float = FULL_STICK, seconds: float = 11.0):
    """Per tick (t, payload error [m], taut cables, reference age [s], reference tilt [rad])."""
    team = default_team()
    cfg = sim.SimConfig(dt=1e-3)
    s, ctrl, m = sim.initial_state(team), initial_controller_state(team), team.m
    fp = tf.FilterParams(tilt_max=TILT_MAX)
    st = tf.initial_state(0.0, team.initial.p_W, team.initial.R_WL)
    count = _Counter(monkeypatch)
    pending, latest = [(0.0, _ref(st), 0.0)], None
    next_fire, t_meas, rows = PERIOD, np.array(s.tension), []
    for k in range(int(round(seconds / TICK))):
        t = k * TICK
        if t >= next_fire - 1e-9:  # teleop_node's timer callback
            count.n = 0
            cmd = tf.VelocityCommand([0, 0, 0, 0, _script(t, rate), 0], tf.Frame.WORLD, True, t)
            st = tf.step(fp, st, cmd, t - st.t)
            done = t + count.n * COST_S * RTF
            pending.append((done, _ref(st), t))
            next_fire = PERIOD * math.ceil(max(done, t + PERIOD - 1e-9) / PERIOD - 1e-9)
        while pending and pending[0][0] <= t + 1e-12:
            latest = pending.pop(0)
        ref = _consumer(latest[1], latest[2], t)
        est = PayloadStateEstimate(p_W=s.p_W, R_WL=s.R_WL, v_W=s.v_W, omega_W=s.omega_W)
        uavs = [UavState(s.a_W[i], s.v_uav_W[i], s.R_WB[i], s.omega_B[i]) for i in range(m)]
        ctrl, out = controller_tick(team, ctrl, est, uavs, ref, InternalMotionMode.RIGID_WITH_PAYLOAD,
                                    0.0, TICK, tension_meas=t_meas)
        u = sim.UavInputs(mode=np.zeros(m, dtype=int), thrust=np.array(out.thrust), R_d=out.R_d,
                          omega_d_B=out.omega_d_B, torque_B=np.zeros((m, 3)))
        s, info = sim.advance(team, cfg, s, u, 10)
        t_meas = np.array(info.tension)
        rows.append((s.t, float(np.linalg.norm(s.p_W - ref.p_W)), int(np.sum(info.taut)), t - latest[2],
                     tf.tilt(latest[1].R_WL)))
    return rows


def test_full_stick_into_the_tilt_limit_keeps_the_cables(monkeypatch):
    rows = timed_loop(monkeypatch)
    t = np.array([r[0] for r in rows])
    err = np.array([r[1] for r in rows])
    taut = np.array([r[2] for r in rows])
    age = np.array([r[3] for r in rows])
    tilt = np.array([r[4] for r in rows])
    assert tilt.max() <= TILT_MAX + 1e-6
    # the teleop kept up: every reference in use is at most one timer period (+ a tick) old
    assert age.max() <= PERIOD + TICK + 1e-9, (age.max(), t[np.argmax(age)])
    assert taut.min() == default_team().m, (taut.min(), t[np.argmin(taut)])  # no cable went slack
    assert err.max() < 5e-3, err.max()


def test_governor_work_per_call_is_bounded(monkeypatch):
    """O(1) per grid point: at most 12 tracker steps, 2 rotations and one bound per grid point
    (+1 rotation per call), whatever the rates. The simulated stop took 200-300 per grid point."""
    fp = tf.FilterParams(tilt_max=TILT_MAX)
    st = tf.initial_state(0.0, np.zeros(3), np.eye(3))
    count = _Counter(monkeypatch)
    worst = 0
    for k in range(1, int(round(11.0 / PERIOD))):
        t = k * PERIOD
        cmd = tf.VelocityCommand([0, 0, 0, 0.5 * _script(t, FULL_STICK), _script(t, FULL_STICK), 0.3],
                                 tf.Frame.WORLD, True, t)
        count.n = 0
        st = tf.step(fp, st, cmd, PERIOD)
        worst = max(worst, count.n)
        assert tf.tilt(st.R_WL) <= TILT_MAX + 2e-3  # yaw is left out of the bound (as before)
    assert 0 < worst <= 2 * (6 + 2 + 2 + 1) + 1, worst


def _discrete_areas(v, a, A, J, h):
    """(P, N) of the filter's grid stop from (v, a), step by step (exact per-step areas)."""
    P = N = 0.0
    for _ in range(1_000_000):
        if v == 0.0 and a == 0.0:
            break
        _, v2, a2, j = tf._axis_step(0.0, v, a, 0.0, A, J, h)
        d = v * h + 0.5 * a * h * h + j * h ** 3 / 6.0
        P, N = P + max(d, 0.0), N + max(-d, 0.0)
        v, a = v2, a2
    return P, N


LIMITS = [(0.5, 2.0, 0.01), (0.5, 2.0, 0.02), (0.5, 2.0, 0.05), (1.0, 10.0, 0.01), (0.3, 0.5, 0.01),
          (2.0, 1.0, 0.005), (0.5, 50.0, 0.02), (0.5, 2.0, 0.001), (0.1, 100.0, 0.05), (5.0, 0.1, 0.05)]


@pytest.mark.parametrize("A, J, h", LIMITS)
def test_stop_areas_cover_the_grid_stop(A, J, h):
    from cable_transport.teleop.tilt import continuous_stop_areas, stop_areas

    rng = np.random.default_rng(14)
    worst = 0.0
    for n in range(300):
        v = rng.uniform(-1.0, 1.0) * (1e-3 if n % 7 == 0 else 1.0)
        a = 0.0 if n % 3 == 0 else (rng.choice([-A, A]) if n % 5 == 0 else rng.uniform(-A, A))
        P, N = _discrete_areas(v, a, A, J, h)
        Pb, Nb = stop_areas(v, a, A, J, h)
        Pc, Nc = continuous_stop_areas(v, a, A, J)
        margin = h * (abs(v) + a * a / (2 * J)) + A * h * h + J * h ** 3
        assert P <= Pb + 1e-12 and N <= Nb + 1e-12, (v, a, P, Pb, N, Nb)
        worst = max(worst, (P - Pc) / margin, (N - Nc) / margin)
        if v <= 0.0 and v + tf.brake_gain(a, J, h) <= 0.0:
            assert Pb == 0.0  # a pilot held at the limit can always turn back
    assert worst < 0.8, worst  # the margin over-covers the grid's deviation


def test_continuous_stop_areas_are_the_fine_grid_limit():
    from cable_transport.teleop.tilt import continuous_stop_areas

    rng = np.random.default_rng(3)
    for _ in range(20):
        v, a = rng.uniform(-0.4, 0.4), rng.uniform(-0.5, 0.5)
        P, N = _discrete_areas(v, a, 0.5, 2.0, 2e-4)
        Pc, Nc = continuous_stop_areas(v, a, 0.5, 2.0)
        assert abs(P - Pc) < 2e-4 and abs(N - Nc) < 2e-4, (v, a, P, Pc, N, Nc)


def _random_rotation(rng, max_tilt):
    from cable_transport.geometry import so3_exp

    yaw = so3_exp(np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)]))
    phi = rng.uniform(0.0, 2 * math.pi)
    return so3_exp(rng.uniform(0.0, max_tilt) * np.array([math.cos(phi), math.sin(phi), 0.0])) @ yaw


@pytest.mark.parametrize("A, J, h", [(0.5, 2.0, 0.01), (0.5, 2.0, 0.02), (1.0, 10.0, 0.01), (0.3, 0.5, 0.05)])
def test_stop_tilt_bound_covers_the_simulated_stop(A, J, h):
    from cable_transport.teleop.tilt import stop_tilt_bound

    rng = np.random.default_rng(16)
    Av, Jv = (A,) * 6, (J,) * 6
    for n in range(40):
        R = _random_rotation(rng, 0.5)
        v, a = np.zeros(6), np.zeros(6)
        axes = (4,) if n % 2 else (3, 4)
        for i in axes:
            v[i], a[i] = rng.uniform(-0.4, 0.4), rng.uniform(-A, A)
        exact = tf.stop_tilt_simulated(R, v, a, Av, Jv, h)
        bound = stop_tilt_bound(R, v, a, Av, Jv, h)
        assert exact <= bound + 1e-12, (n, exact, bound)


def test_stop_tilt_bound_is_tight_for_a_pitch_toward_the_limit():
    """Full stick from level into the limit: the bound exceeds the simulated stop by at most its
    grid margin (h |v|_peak, 3.5 mrad at full stick) plus its geometry (about D^2 sin(tilt) / 2
    for a stop of D rad: < 1 mrad where a 12 deg limit is braked for), so the governor brakes
    that much early; the pilot still pushing then creeps up to within 0.1 mrad of tilt_max
    (never beyond)."""
    from cable_transport.geometry import so3_exp
    from cable_transport.teleop.tilt import stop_tilt_bound

    Av, Jv = (0.5,) * 6, (2.0,) * 6
    for t0 in (0.0, 0.05, 0.1, 0.2):
        R = so3_exp(np.array([0.0, t0, 0.0]))
        for w, dw in ((0.35, 0.0), (0.35, -0.5), (0.2, 0.5), (0.05, 0.0)):
            v, a = np.zeros(6), np.zeros(6)
            v[4], a[4] = w, dw
            exact = tf.stop_tilt_simulated(R, v, a, Av, Jv, 0.01)
            gap = stop_tilt_bound(R, v, a, Av, Jv, 0.01) - exact
            D = exact - t0
            margin = 0.01 * (w + dw * dw / 4.0)  # h |v|_peak
            assert 0.0 <= gap < margin + 0.5 * D * D * math.sin(exact) + 1e-3, (t0, w, dw, gap)
    fp = tf.FilterParams(tilt_max=TILT_MAX)
    st = tf.initial_state(0.0, np.zeros(3), np.eye(3))
    for k in range(1, 151):
        cmd = tf.VelocityCommand([0, 0, 0, 0, FULL_STICK, 0], tf.Frame.WORLD, True, k * PERIOD)
        st = tf.step(fp, st, cmd, PERIOD)
        assert tf.tilt(st.R_WL) <= TILT_MAX + 1e-12
    assert st.status.at_tilt_limit and tf.tilt(st.R_WL) > TILT_MAX - 1e-4
