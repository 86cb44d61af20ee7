"""Teleop filter and Joy mapping (pure core): limits, continuity, settling, safety, frames, SO(3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cable_transport.errors import ConfigError
from cable_transport.geometry import rpy_to_rot, so3_exp
from cable_transport.teleop.filter import (
    FilterParams, Frame, VelocityCommand, brake_gain, initial_state, select_jerk, step,
)
from cable_transport.teleop.mapping import (
    InternalMotionMode, JoyMapping, apply_deadband, initial_joy_state, map_joy, validate_joy,
)

TOL = 1e-9
DT = 0.01
PROP = settings(derandomize=True, max_examples=25, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


def _cmd(v, t, frame=Frame.WORLD, deadman=True):
    return VelocityCommand(np.asarray(v, float), frame, deadman, t)


def _run(params, s, commands, dt=DT, hold_ticks=1):
    """Apply each command for hold_ticks ticks (stamped fresh); return list of states."""
    out = []
    for v in commands:
        for _ in range(hold_ticks):
            s = step(params, s, _cmd(v, s.t), dt)
            out.append(s)
    return out


def _check_limits(params, states, prev):
    V, A, J = (np.asarray(x) for x in (params.v_max, params.a_max, params.j_max))
    a_prev = prev.a
    for s in states:
        assert np.all(np.abs(s.v) <= V + TOL), (s.v, V)
        assert np.all(np.abs(s.a) <= A + TOL), (s.a, A)
        # acceleration continuity: |delta a| <= J dt per tick
        assert np.all(np.abs(s.a - a_prev) <= J * (s.t - prev.t) + TOL)
        a_prev, prev = s.a, s


# ---------------------------------------------------------------- scalar tracker properties

def test_brake_gain_continuous_and_odd():
    J, dt = 2.0, 0.01
    xs = np.linspace(-0.6, 0.6, 2001)
    g = np.array([brake_gain(x, J, dt) for x in xs])
    assert np.all(np.diff(g) >= -1e-15)  # increasing
    assert np.max(np.abs(np.diff(g))) < 1e-3  # no jumps
    assert np.allclose(g, -g[::-1])
    # approaches the continuous a^2/(2J) from above, within a dt-order term
    cont = xs * np.abs(xs) / (2 * J)
    assert np.all(np.abs(g) >= np.abs(cont) - 1e-15)
    assert np.max(np.abs(g - cont)) <= 0.6 * dt / 2 + 1e-12


@PROP
@given(v=st.floats(-1, 1), a=st.floats(-0.5, 0.5), vc=st.floats(-1, 1),
       J=st.floats(0.5, 20), dt=st.sampled_from([0.001, 0.01, 0.02]))
def test_select_jerk_within_limits(v, a, vc, J, dt):
    A = 0.5
    j = select_jerk(v, a, vc, A, J, dt)
    assert abs(j) <= J + 1e-9
    assert abs(a + j * dt) <= A + 1e-9


# ------------------------------------------------------------------- filter: random sticks

@PROP
@given(seq=st.lists(st.lists(st.floats(-1.5, 1.5), min_size=6, max_size=6), min_size=5, max_size=25),
       hold=st.integers(1, 40), payload_frame=st.booleans())
def test_limits_never_exceeded_on_random_sticks(seq, hold, payload_frame):
    params = FilterParams(v_max=(0.5, 0.4, 0.3, 0.3, 0.3, 0.5), a_max=(0.5, 0.3, 0.4, 0.6, 0.6, 0.5),
                          j_max=(2.0, 1.0, 3.0, 2.0, 4.0, 1.5))
    s0 = initial_state(0.0, np.zeros(3), rpy_to_rot(np.array([0.2, -0.1, 0.5])))
    frame = Frame.PAYLOAD if payload_frame else Frame.WORLD
    s, states = s0, []
    for v in seq:
        for _ in range(hold):
            s = step(params, s, _cmd(np.asarray(v) * np.asarray(params.v_max), s.t, frame), DT)
            states.append(s)
    _check_limits(params, states, s0)
    for s in states:
        assert abs(np.linalg.det(s.R_WL) - 1.0) < 1e-12
        assert np.allclose(s.R_WL.T @ s.R_WL, np.eye(3), atol=1e-12)


@PROP
@given(target=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
       dt=st.sampled_from([0.002, 0.01, 0.02]))
def test_step_settles_without_overshoot(target, dt):
    params = FilterParams()
    vc = np.asarray(target) * np.asarray(params.v_max) * 0.99  # within limits: no scaling
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    n = int(math.ceil(4.0 / dt))  # V/A + A/J + margin = 1 + 0.25 ... << 4 s
    vs = []
    for _ in range(n):
        s = step(params, s, _cmd(vc, s.t), dt)
        vs.append(s.v.copy())
    vs = np.array(vs)
    for i in range(6):
        if vc[i] >= 0:
            assert np.all(vs[:, i] <= vc[i] + TOL) and np.all(vs[:, i] >= -TOL)
        else:
            assert np.all(vs[:, i] >= vc[i] - TOL) and np.all(vs[:, i] <= TOL)
    assert np.allclose(s.v, vc, atol=1e-9)
    assert np.allclose(s.a, 0.0, atol=1e-9)


def test_step_back_and_forth_no_overshoot_in_position_sense():
    params = FilterParams()
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    states = _run(params, s, [[0.5, 0, 0, 0, 0, 0]] * 200 + [[-0.5, 0, 0, 0, 0, 0]] * 300 + [[0] * 6] * 300)
    _check_limits(params, states, s)
    assert states[-1].status.holding
    assert np.all(states[-1].v == 0) and np.all(states[-1].a == 0)


@PROP
@given(dts=st.lists(st.floats(0.0005, 0.05), min_size=20, max_size=60))
def test_output_independent_of_call_pattern(dts):
    """Irregular calls (jittery timers, sim-time jumps) sample the same trajectory."""
    params = FilterParams()
    s0 = initial_state(0.0, np.zeros(3), rpy_to_rot(np.array([0.1, 0.0, 0.3])))
    T = sum(dts)
    cmd = _cmd([0.5, -0.3, 0.2, 0.2, -0.1, 0.5], 0.0, Frame.PAYLOAD)
    cmd = VelocityCommand(cmd.velocity, cmd.frame, True, 0.0)
    params = FilterParams(watchdog_timeout=1e6)
    a = s0
    states = []
    for dt in dts:
        a = step(params, a, cmd, dt)
        states.append(a)
    b = step(params, s0, cmd, T)
    assert abs(a.t - b.t) < 1e-12
    assert np.allclose(a.p_W, b.p_W, atol=1e-9) and np.allclose(a.v, b.v, atol=1e-9)
    assert np.allclose(a.a, b.a, atol=1e-9) and np.allclose(a.R_WL, b.R_WL, atol=1e-9)
    _check_limits(params, states, s0)


def test_zero_or_bad_dt_returns_state_unchanged():
    params = FilterParams()
    s = initial_state(1.0, np.zeros(3), np.eye(3))
    for dt in (0.0, -0.1, float("nan"), float("inf")):
        assert step(params, s, _cmd([0.1] * 6, 1.0), dt) is s


# ---------------------------------------------------------------------------- safety

def _moving_state(params, v=(0.5, 0.0, 0.2, 0.0, 0.0, 0.3)):
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    for _ in range(300):
        s = step(params, s, _cmd(v, s.t), DT)
    return s


def test_deadman_release_decelerates_smoothly_to_hold():
    params = FilterParams()
    s = _moving_state(params)
    assert np.linalg.norm(s.v) > 0.3 and s.status.deadman_ok
    s_rel, states = s, []
    for _ in range(300):
        s = step(params, s, _cmd([0.5, 0, 0.2, 0, 0, 0.3], s.t, deadman=False), DT)
        states.append(s)
    _check_limits(params, states, s_rel)
    assert not states[0].status.deadman_ok
    assert states[-1].status.holding
    # monotone deceleration, no reversal
    vx = np.array([x.v[0] for x in states])
    assert np.all(np.diff(vx) <= TOL) and np.all(vx >= -TOL)
    p_hold = states[-1].p_W.copy()
    for _ in range(50):
        s = step(params, s, _cmd([0.5, 0, 0, 0, 0, 0], s.t, deadman=False), DT)
    assert np.array_equal(s.p_W, p_hold)


def test_watchdog_trips_after_timeout_and_stops():
    params = FilterParams(watchdog_timeout=0.3)
    s = _moving_state(params)
    last = _cmd([0.5, 0, 0.2, 0, 0, 0.3], s.t)  # the last command ever received
    states = []
    for _ in range(400):
        s = step(params, s, last, DT)
        states.append(s)
    tripped = [x.status.watchdog_tripped for x in states]
    k = tripped.index(True)
    assert abs(states[k].t - last.stamp - 0.3) <= DT + 1e-9
    assert not any(tripped[:k]) and all(tripped[k:])
    assert np.allclose(states[k - 1].v, [0.5, 0, 0.2, 0, 0, 0.3])  # cruising until the trip
    assert states[-1].status.holding
    _check_limits(params, states, states[0])
    # no command at all: tripped from the start, nothing moves
    s0 = initial_state(0.0, np.ones(3), np.eye(3))
    s1 = step(params, s0, None, DT)
    assert s1.status.watchdog_tripped and np.array_equal(s1.p_W, s0.p_W)


def test_saturation_scales_uniformly_and_flags():
    params = FilterParams(v_max=(0.5, 0.5, 0.5, 0.3, 0.3, 0.3))
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    for _ in range(400):
        s = step(params, s, _cmd([2.0, 1.0, 0.0, 0.0, 0.0, 0.0], s.t), DT)
    assert s.status.saturated
    assert np.allclose(s.v[:3], [0.5, 0.25, 0.0], atol=1e-9)  # direction preserved


# ---------------------------------------------------------------------------- frames, SO(3)

def test_payload_frame_command_is_rotated_by_R_WL():
    params = FilterParams()
    R = rpy_to_rot(np.array([0.0, 0.0, math.pi / 2]))  # payload x points along world y
    s = initial_state(0.0, np.zeros(3), R)
    for _ in range(300):
        s = step(params, s, _cmd([0.3, 0, 0, 0.1, 0, 0], s.t, Frame.PAYLOAD), DT)
    assert np.allclose(s.v[:3], [0.0, 0.3, 0.0], atol=1e-9)
    # the angular command about payload x is about the rotating payload x axis
    assert np.allclose(s.v[3:], s.R_WL @ np.array([0.1, 0.0, 0.0]), atol=2e-3)
    assert s.p_W[1] > 0.5 and abs(s.p_W[0]) < 1e-9
    # world-frame command is not rotated
    s = initial_state(0.0, np.zeros(3), R)
    for _ in range(300):
        s = step(params, s, _cmd([0.3, 0, 0, 0, 0, 0], s.t, Frame.WORLD), DT)
    assert np.allclose(s.v[:3], [0.3, 0.0, 0.0], atol=1e-9)


def test_orientation_integrated_on_so3_matches_exponential():
    params = FilterParams()
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    w = np.array([0.2, -0.1, 0.3])
    for _ in range(300):  # reach constant omega
        s = step(params, s, _cmd(np.r_[0, 0, 0, w], s.t), DT)
    assert np.allclose(s.v[3:], w, atol=1e-12)
    R0 = s.R_WL.copy()
    for _ in range(100):
        s = step(params, s, _cmd(np.r_[0, 0, 0, w], s.t), DT)
    assert np.allclose(s.R_WL, so3_exp(w * 1.0) @ R0, atol=1e-10)


def test_rotation_stays_orthonormal_over_long_run():
    params = FilterParams(v_max=(0.5, 0.5, 0.5, 1.0, 1.0, 1.0), a_max=2.0, j_max=10.0)
    rng = np.random.default_rng(7)
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    for k in range(10000):  # 100 s
        if k % 100 == 0:
            v = rng.uniform(-1, 1, 6)
        s = step(params, s, _cmd(v, s.t, Frame.PAYLOAD if k % 300 < 150 else Frame.WORLD), DT)
    assert abs(np.linalg.det(s.R_WL) - 1.0) < 1e-12
    assert np.allclose(s.R_WL.T @ s.R_WL, np.eye(3), atol=1e-12)


# ------------------------------------------------------------------------------ workspace

@settings(derandomize=True, max_examples=15, deadline=None)
@given(seq=st.lists(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), min_size=3, max_size=8),
       hold=st.integers(10, 60))
def test_workspace_box_never_left(seq, hold):
    lo, hi = np.array([-0.4, -0.3, 0.5]), np.array([0.4, 0.3, 1.2])
    params = FilterParams(v_max=(0.6, 0.6, 0.5, 0.3, 0.3, 0.3), a_max=(0.8, 0.5, 0.5, 0.5, 0.5, 0.5),
                          j_max=(3.0, 2.0, 1.0, 2.0, 2.0, 2.0),
                          workspace_min=tuple(lo), workspace_max=tuple(hi))
    s0 = initial_state(0.0, np.array([0.0, 0.0, 1.0]), np.eye(3))
    s, states = s0, []
    for v in seq:
        for _ in range(hold):
            s = step(params, s, _cmd(np.r_[np.asarray(v) * 0.6, 0, 0, 0], s.t), DT)
            states.append(s)
    _check_limits(params, states, s0)
    P = np.array([x.p_W for x in states])
    assert np.all(P >= lo - 1e-9) and np.all(P <= hi + 1e-9)


def test_workspace_stop_at_wall_and_slide_along():
    params = FilterParams(workspace_min=(-1.0, -1.0, 0.0), workspace_max=(0.5, 1.0, 2.0))
    s = initial_state(0.0, np.array([0.0, 0.0, 1.0]), np.eye(3))
    states = _run(params, s, [[0.5, 0.2, 0, 0, 0, 0]] * 350)
    _check_limits(params, states, s)
    assert max(x.p_W[0] for x in states) <= 0.5 + 1e-9
    assert states[-1].p_W[0] > 0.5 - 5e-3  # stops at the wall, not far before it
    assert states[-1].status.at_workspace_limit
    assert abs(states[-1].v[0]) < 1e-12 and states[-1].v[1] > 0.19  # slides along y


def test_workspace_outside_start_allows_inward_only():
    params = FilterParams(workspace_min=(-1.0, -1.0, 0.0), workspace_max=(0.5, 1.0, 2.0))
    s = initial_state(0.0, np.array([1.0, 0.0, 1.0]), np.eye(3))
    out = _run(params, s, [[0.3, 0, 0, 0, 0, 0]] * 100)
    assert max(x.p_W[0] for x in out) <= 1.0 + 1e-9
    back = _run(params, out[-1], [[-0.3, 0, 0, 0, 0, 0]] * 300)
    assert back[-1].p_W[0] < 0.5


# ---------------------------------------------------------------------------- validation

@pytest.mark.parametrize("kwargs,field", [
    ({"v_max": (0.5, 0.5, -0.1, 0.3, 0.3, 0.3)}, "v_max"),
    ({"a_max": float("nan")}, "a_max"),
    ({"j_max": (1.0, 2.0)}, "j_max"),
    ({"watchdog_timeout": 0.0}, "watchdog_timeout"),
    ({"workspace_min": (0, 0, 0)}, "workspace_max"),
    ({"workspace_min": (0, 0, 0), "workspace_max": (1, -1, 1)}, "workspace_max"),
    ({"grid_dt": float("inf")}, "grid_dt"),
])
def test_params_validation_names_field(kwargs, field):
    with pytest.raises(ConfigError) as exc:
        FilterParams(**kwargs)
    assert field in str(exc.value) and exc.value.field == field


def test_mapping_validation_names_field():
    with pytest.raises(ConfigError, match="axis_z"):
        JoyMapping(axis_z=8)
    with pytest.raises(ConfigError, match="deadband"):
        JoyMapping(deadband=1.0)
    with pytest.raises(ConfigError, match="sign_roll"):
        JoyMapping(sign_roll=0.5)


# ------------------------------------------------------------------------------- joy mapping

def _joy(**kw):
    axes = [0.0] * 8
    buttons = [0] * 11
    for k, v in kw.items():
        if k.startswith("a"):
            axes[int(k[1:])] = v
        else:
            buttons[int(k[1:])] = v
    return axes, buttons


@pytest.mark.parametrize("axes,buttons,needle", [
    ([0.0] * 7, [0] * 11, "axes"),
    ([0.0] * 8, [0] * 12, "buttons"),
    ([0.0] * 7 + [float("nan")], [0] * 11, "not finite"),
    ([float("inf")] + [0.0] * 7, [0] * 11, "not finite"),
    ([1.2] + [0.0] * 7, [0] * 11, "out of range"),
    ([0.0] * 8, [2] + [0] * 10, "button 0"),
])
def test_bad_joy_rejected(axes, buttons, needle):
    reason = validate_joy(JoyMapping(), axes, buttons)
    assert reason is not None and needle in reason


def test_good_joy_accepted_with_tolerance():
    assert validate_joy(JoyMapping(), [1.005, -1.0] + [0.0] * 6, [1] + [0] * 10) is None


def test_deadband_rescaled_continuous():
    d = 0.1
    assert apply_deadband(0.05, d) == 0.0 and apply_deadband(-0.1, d) == 0.0
    assert apply_deadband(1.0, d) == 1.0 and apply_deadband(-1.0, d) == -1.0
    assert apply_deadband(0.1 + 1e-9, d) < 1e-8  # continuous at the band edge
    assert math.isclose(apply_deadband(0.55, d), 0.5)
    assert apply_deadband(1.004, d) == 1.0  # tolerance overshoot clipped


def test_default_map_translation_and_rotation_mode():
    m = JoyMapping()
    js = initial_joy_state(m)
    c, js = map_joy(m, js, *_joy(a1=1.0, a0=0.55, a4=-1.0, a3=1.0, b4=1))
    assert c.deadman
    assert np.allclose(c.velocity, [0.5, 0.25, -0.5, 0.0, 0.0, 0.5])
    c, js = map_joy(m, js, *_joy(a1=1.0, a0=1.0, b5=1))  # rotation mode: left stick -> roll/pitch
    assert np.allclose(c.velocity, [0.0, 0.0, 0.0, -0.35, 0.35, 0.0])
    assert not c.deadman


def test_frame_toggle_is_edge_triggered():
    m = JoyMapping()
    js = initial_joy_state(m)
    c, js = map_joy(m, js, *_joy(b6=1))
    assert c.frame == Frame.PAYLOAD
    c, js = map_joy(m, js, *_joy(b6=1))  # still held: no second toggle
    assert c.frame == Frame.PAYLOAD
    c, js = map_joy(m, js, *_joy())
    c, js = map_joy(m, js, *_joy(b6=1))
    assert c.frame == Frame.WORLD


def test_internal_motion_selection():
    m = JoyMapping(alpha_default=0.1, alpha_step=0.05, alpha_max=0.2)
    js = initial_joy_state(m)
    c, js = map_joy(m, js, *_joy())
    assert c.mode == InternalMotionMode.RIGID_WITH_PAYLOAD and not c.internal_motion_changed
    c, js = map_joy(m, js, *_joy(b2=1))  # X: shrink
    assert c.mode == InternalMotionMode.SHRINK_BLOOM and c.alpha == 0.1 and c.internal_motion_changed
    c, js = map_joy(m, js, *_joy(a7=1.0))  # d-pad up: |alpha| += step, sign kept
    assert math.isclose(c.alpha, 0.15)
    c, js = map_joy(m, js, *_joy(a7=1.0))  # held: no repeat
    assert math.isclose(c.alpha, 0.15) and not c.internal_motion_changed
    c, js = map_joy(m, js, *_joy())
    c, js = map_joy(m, js, *_joy(a7=1.0))  # clamped at alpha_max
    assert math.isclose(c.alpha, 0.2)
    c, js = map_joy(m, js, *_joy(b3=1))  # Y: bloom
    assert c.mode == InternalMotionMode.SHRINK_BLOOM and math.isclose(c.alpha, -0.2)
    c, js = map_joy(m, js, *_joy(b1=1))  # B: stop
    assert c.mode == InternalMotionMode.SHRINK_BLOOM and c.alpha == 0.0
    c, js = map_joy(m, js, *_joy(b7=1))  # Start: fixed in world
    assert c.mode == InternalMotionMode.FIXED_WORLD
    c, js = map_joy(m, js, *_joy(b0=1))  # A: rigid with payload
    assert c.mode == InternalMotionMode.RIGID_WITH_PAYLOAD and c.alpha == 0.0


def test_joy_to_filter_end_to_end_moves_in_commanded_direction():
    m = JoyMapping()
    params = FilterParams()
    js = initial_joy_state(m)
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    for _ in range(200):
        c, js = map_joy(m, js, *_joy(a1=1.0, b4=1))
        s = step(params, s, VelocityCommand(c.velocity, c.frame, c.deadman, s.t), DT)
    assert s.p_W[0] > 0.3 and abs(s.p_W[1]) < 1e-12 and abs(s.p_W[2]) < 1e-12


def test_settling_time_is_time_optimal_within_a_tick():
    params = FilterParams()  # V=0.5, A=0.5, J=2 on x: t* = V/A + A/J = 1.25 s
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    states = _run(params, s, [[0.5, 0, 0, 0, 0, 0]] * 200)
    k = next(i for i, x in enumerate(states) if abs(x.v[0] - 0.5) < 1e-9 and abs(x.a[0]) < 1e-9)
    assert abs(states[k].t - 1.25) <= DT + 1e-9
    assert max(abs(x.a[0]) for x in states) == pytest.approx(0.5, abs=1e-9)  # reaches A


# --------------------------------------------------------------------------------------------
# tilt limit (issue 14, fault class 6: a pilot beyond the wrench-feasible tilt window)
# --------------------------------------------------------------------------------------------
def _run_tilt(params, rates, seconds, dt=0.02, st=None):
    import numpy as np
    from cable_transport.teleop.filter import VelocityCommand, initial_state, step, tilt

    st = st or initial_state(0.0, np.zeros(3), np.eye(3))
    t0 = st.t
    worst, limited = 0.0, False
    for k in range(int(round(seconds / dt))):
        t = t0 + (k + 1) * dt
        cmd = VelocityCommand(velocity=(0.0, 0.0, 0.0, *rates(t)), frame=0, deadman=True, stamp=t)
        st = step(params, st, cmd, dt)
        worst = max(worst, tilt(st.R_WL))
        limited = limited or st.status.at_tilt_limit
    return st, worst, limited


def test_tilt_limit_holds_a_pilot_who_asks_for_more():
    from cable_transport.teleop.filter import FilterParams, tilt

    p = FilterParams(tilt_max=0.2)
    # full pitch rate for 5 s would be 1.75 rad
    st, worst, limited = _run_tilt(p, lambda t: (0.0, 0.35, 0.0), 5.0)
    assert limited and worst <= 0.2 + 1e-6, worst
    assert tilt(st.R_WL) > 0.19  # held at the limit, not short of it
    # then roll, pitch and yaw together: the braking keeps it within 2 mrad of the limit
    st_c, worst_c, _ = _run_tilt(p, lambda t: (0.35, 0.35, 0.3), 4.0, st=st)
    assert worst_c <= 0.2 + 2e-3, worst_c
    # commanded back toward level: allowed
    st2, _, _ = _run_tilt(p, lambda t: (0.0, -0.35, 0.0), 0.9, st=st)
    assert tilt(st2.R_WL) < tilt(st.R_WL) - 0.1
    # without the limit the same command goes far beyond it
    _, free_worst, free_limited = _run_tilt(FilterParams(), lambda t: (0.0, 0.35, 0.0), 5.0)
    assert not free_limited and free_worst > 1.5


def test_tilt_limit_validated():
    import pytest

    from cable_transport.errors import ConfigError
    from cable_transport.teleop.filter import FilterParams

    for bad in (0.0, -0.1, 1.6, float("nan")):
        with pytest.raises(ConfigError, match="tilt_max"):
            FilterParams(tilt_max=bad)


def test_resume_state_is_the_given_motion_and_continues_it():
    """resume_state (teleop_node after a gap): exactly the given pose, twist and acceleration
    at t, continued at constant acceleration through its first grid segment, then the filter
    as usual: with the dead-man released it brakes to rest within its limits."""
    from cable_transport.teleop.filter import resume_state

    params = FilterParams(grid_dt=0.01)
    R = rpy_to_rot(np.array([0.05, -0.02, 0.3]))
    v = np.array([0.2, -0.1, 0.05, 0.0, 0.0, 0.1])
    a = np.array([-0.3, 0.1, 0.0, 0.0, 0.0, -0.2])
    s = resume_state(4.0, [1.0, 2.0, 3.0], R, v, a, params.grid_dt)
    assert s.t == 4.0 and np.allclose(s.p_W, [1.0, 2.0, 3.0]) and np.allclose(s.R_WL, R)
    assert np.allclose(s.v, v) and np.allclose(s.a, a)
    dt = 0.006   # inside the first segment: constant acceleration, the pilot not yet heard
    s1 = step(params, s, VelocityCommand(np.zeros(6), Frame.WORLD, True, 4.0), dt)
    assert np.allclose(s1.p_W, np.array([1.0, 2.0, 3.0]) + v[:3] * dt + 0.5 * a[:3] * dt * dt, atol=1e-12)
    assert np.allclose(s1.v, v + a * dt, atol=1e-12)
    assert np.allclose(s1.R_WL, so3_exp(v[3:] * dt + 0.5 * a[3:] * dt * dt) @ R, atol=1e-9)
    t, st = 4.0 + dt, s1
    while t < 10.0:
        st = step(params, st, VelocityCommand(np.zeros(6), Frame.WORLD, False, t), 0.02)
        t += 0.02
        assert np.all(np.abs(st.a) <= np.array(params.a_max) + 1e-9)
    assert np.allclose(st.v, 0.0) and np.allclose(st.a, 0.0)
    with pytest.raises(ConfigError, match="v"):
        resume_state(4.0, [0.0, 0.0, 1.0], np.eye(3), [math.nan] * 6, np.zeros(6), 0.01)
    with pytest.raises(ConfigError, match="a"):
        resume_state(4.0, [0.0, 0.0, 1.0], np.eye(3), np.zeros(6), [0.0] * 5, 0.01)
