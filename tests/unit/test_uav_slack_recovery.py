"""Issue 16: after one UAV loses its thrust for 0.2 s, the team recovers and settles.

Core closed loop (no ROS): controller_tick at 100 Hz on the true state -> the simulator at
1 kHz (onboard attitude loops), UAV ``i``'s thrust cut to 0 for 0.2 s from t = 0.3 s, payload
reference = hover. The measured tensions fed back to the controller are the simulator's
StepInfo.tension of the previous tick (what sim_node publishes in /sim/state).

Before the fix (ungated feed-forward ``n t_d``, no tilt limit) the team never settled: a
slack cable's UAV climbed into its cable and snapped it taut at ~1 m/s, knocking other cables
slack, and the outer loop tilted UAVs past 80 deg (uav.py, "Slack cables"). Measured with this
loop, 4 s, last second: payload error 43 mm (UAV 0) / 45 mm (UAV 4), 380 / 787 slack UAV-ticks
in the last 2 s. Each half of the fix alone is not enough (tested below).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cable_transport import sim
from cable_transport.control.task_space import PayloadReference, PayloadStateEstimate
from cable_transport.control.tick import controller_tick, initial_controller_state
from cable_transport.control.uav import (FF_ENGAGE_TENSION_N, TILT_MAX_RAD, AnchorSetpoint, UavState,
                                         feedforward_tension, position_control, position_control_batch)
from cable_transport.kinematics import InternalMotionMode
from cable_transport.model import default_team

CUT_START_S, CUT_S = 0.3, 0.2     # thrust of one UAV cut on [0.3, 0.5) s [s, sim]
ERROR_BOUND_M = 5e-3              # payload position error bound after the recovery [m]
RECOVERY_MAX_S = 1.0              # from thrust restored to the error under the bound for good [s]
SETTLED_M = 1e-3                  # error in the last second: no sustained oscillation [m]


def thrust_loss_loop(uav: int, *, gate: bool = True, tilt: bool = True, seconds: float = 3.0,
                     restitution: float = 0.0):
    """Per tick (t [s], payload position error [m], taut flags (m,), impulse per cable (m,) [N s])."""
    team = default_team()
    cfg = sim.SimConfig(dt=1e-3, restitution=restitution)
    s, ctrl, m = sim.initial_state(team), initial_controller_state(team), team.m
    z3 = np.zeros(3)
    ref = PayloadReference(p_W=team.initial.p_W, R_WL=team.initial.R_WL, v_W=z3, omega_W=z3,
                           a_W=z3, omegadot_W=z3)
    t_meas = np.array(s.tension)
    rows = []
    for k in range(int(round(seconds / 0.01))):
        est = PayloadStateEstimate(p_W=s.p_W, R_WL=s.R_WL, v_W=s.v_W, omega_W=s.omega_W)
        uavs = [UavState(s.a_W[i], s.v_uav_W[i], s.R_WB[i], s.omega_B[i]) for i in range(m)]
        ctrl, out = controller_tick(team, ctrl, est, uavs, ref, InternalMotionMode.RIGID_WITH_PAYLOAD,
                                    0.0, 0.01, tension_meas=t_meas if gate else None,
                                    tilt_max=TILT_MAX_RAD if tilt else None)
        thrust = np.array(out.thrust)
        if CUT_START_S <= k * 0.01 < CUT_START_S + CUT_S - 1e-9:
            thrust[uav] = 0.0
        u = sim.UavInputs(mode=np.zeros(m, dtype=int), thrust=thrust, R_d=out.R_d,
                          omega_d_B=out.omega_d_B, torque_B=np.zeros((m, 3)))
        s, info = sim.advance(team, cfg, s, u, 10)
        t_meas = np.array(info.tension)
        rows.append((s.t, float(np.linalg.norm(s.p_W - team.initial.p_W)), np.array(info.taut),
                     np.array(info.impulse)))
    t = np.array([r[0] for r in rows])
    return t, np.array([r[1] for r in rows]), np.array([r[2] for r in rows]), np.array([r[3] for r in rows])


def recovery_time(t, err, bound, t_restore):
    """Time from t_restore [s] until err stays under bound for the rest of the run [s]."""
    over = np.nonzero(err > bound)[0]
    return 0.0 if len(over) == 0 else float(t[over[-1]] - t_restore)


@pytest.mark.parametrize("uav", [0, 4])   # a near-vertical cable (0) and an inclined one (4)
@pytest.mark.parametrize("restitution", [0.0, 0.3])
def test_team_recovers_from_a_short_thrust_loss(uav, restitution):
    t, err, taut, imp = thrust_loss_loop(uav, restitution=restitution)
    assert not taut[(t > CUT_START_S + 0.05) & (t < CUT_START_S + CUT_S), uav].any()  # it did go slack
    assert err.max() > 0.01                                                            # and was felt
    rec = recovery_time(t, err, ERROR_BOUND_M, CUT_START_S + CUT_S)
    assert rec < RECOVERY_MAX_S, rec          # measured 0.62 s (UAV 0), 0.79 s (UAV 4)
    last = t > t[-1] - 1.0
    assert err[last].max() < SETTLED_M, err[last].max()
    assert taut[last].all() and not (imp[last] > 1e-9).any()    # every cable taut, no jerks


@pytest.mark.parametrize("gate, tilt, uav", [(False, False, 0), (False, True, 0), (True, False, 4)])
def test_without_either_half_of_the_fix_the_team_does_not_settle(gate, tilt, uav):
    """The failure the fix removes (module docstring): still oscillating after 3 s."""
    t, err, taut, _ = thrust_loss_loop(uav, gate=gate, tilt=tilt)
    last = t > t[-1] - 1.0
    assert err[last].max() > ERROR_BOUND_M


def test_feedforward_gate_and_tilt_limit_definitions():
    assert feedforward_tension(4.0, 0.0) == 0.0
    assert feedforward_tension(4.0, FF_ENGAGE_TENSION_N / 2) == pytest.approx(2.0)
    assert feedforward_tension(4.0, 12.0) == 4.0 and feedforward_tension(4.0) == 4.0
    np.testing.assert_allclose(feedforward_tension(np.array([4.0, 4.0]), np.array([-1.0, 0.05])), [0.0, 2.0])
    team = default_team()
    uav, gains = team.uavs[0], team.gains
    st = UavState(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3))
    # 1 m sideways error: the unlimited law tilts atan(144 / 9.81) = 86 deg; limited: 45 deg
    sp = AnchorSetpoint(np.array([1.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.0)
    for lim, want in ((None, math.atan2(144.0, 9.81)), (TILT_MAX_RAD, TILT_MAX_RAD)):
        cmd = position_control(uav, gains, st, sp, 9.81, tilt_max=lim)
        assert math.acos(cmd.R_d[2, 2]) == pytest.approx(want, abs=1e-9)
    # asked to fall faster than g: level, thrust_min
    down = AnchorSetpoint(np.array([0.3, 0.0, -1.0]), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.0)
    cmd = position_control(uav, gains, st, down, 9.81)
    assert cmd.thrust == uav.thrust_min and np.allclose(cmd.R_d[:, 2], [0.0, 0.0, 1.0])
    # a slack cable (measured 0 N) gets no feed-forward; a taut one the full t_d
    sp_t = AnchorSetpoint(np.zeros(3), np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]), 5.0)
    for t_meas, want in ((0.0, uav.mass * 9.81), (4.0, uav.mass * 9.81 + 5.0), (None, uav.mass * 9.81 + 5.0)):
        sp_m = AnchorSetpoint(sp_t.a_W, sp_t.v_W, sp_t.acc_W, sp_t.n_W, 5.0, tension_measured=t_meas)
        assert position_control(uav, gains, st, sp_m, 9.81).thrust == pytest.approx(want, rel=1e-12)


def test_float_path_equals_batch_with_gate_and_limit():
    rng = np.random.default_rng(3)
    team = default_team()
    uav, gains = team.uavs[0], team.gains
    from cable_transport.geometry import so3_exp
    for k in range(300):
        R = so3_exp(rng.normal(size=3))
        st = UavState(a_W=rng.normal(size=3), v_W=rng.normal(size=3), R_WB=R, omega_B=np.zeros(3))
        n = rng.normal(size=3)
        tm = float(rng.choice([0.0, 0.05, 3.0]))
        sp = AnchorSetpoint(a_W=0.1 * rng.normal(size=3), v_W=rng.normal(size=3), acc_W=rng.normal(size=3),
                            n_W=n / np.linalg.norm(n), tension=float(rng.uniform(0.0, 10.0)),
                            yaw=float(rng.uniform(-np.pi, np.pi)), tension_measured=tm)
        out = position_control(uav, gains, st, sp, 9.81)
        thrust, R_d, _ = position_control_batch(
            np.array([uav.mass]), gains.k1, gains.k2, st.a_W[None], st.v_W[None], st.R_WB[None],
            sp.a_W[None], sp.v_W[None], sp.acc_W[None], sp.n_W[None], np.array([sp.tension]),
            np.array([sp.yaw]), np.array([uav.thrust_min]), np.array([uav.thrust_max]), 9.81,
            tension_meas=np.array([tm]), tilt_max=TILT_MAX_RAD)
        assert out.thrust == pytest.approx(float(thrust[0]), rel=1e-12, abs=1e-12)
        assert np.allclose(out.R_d, R_d[0], atol=1e-12)
        assert math.acos(min(1.0, out.R_d[2, 2])) <= TILT_MAX_RAD + 1e-12
