"""UAV outer loop (27, corrected) and SO(3) attitude loop on the quadrotor model (20)-(21)."""

from __future__ import annotations

import numpy as np
import pytest

from cable_transport.control.uav import (AnchorSetpoint, UavState, attitude_control, position_control,
                                         thrust_torque_control)
from cable_transport.dynamics import uav_acceleration
from cable_transport.geometry import skew, so3_exp, orthonormalize
from cable_transport.model import Gains, Uav

G = 9.81
UAV = Uav(mass=1.0, inertia_diag=np.array([0.01, 0.01, 0.018]), thrust_max=40.0, torque_max=np.array([2.0, 2.0, 1.0]))
GAINS = Gains()


def test_hover_thrust_and_attitude_with_cable_force():
    n = np.array([0.4, -0.3, 0.8])
    n /= np.linalg.norm(n)
    t = 6.0
    F = UAV.mass * G * np.array([0, 0, 1.0]) + n * t
    a = np.array([1.0, 2.0, 3.0])
    sp = AnchorSetpoint(a, np.zeros(3), np.zeros(3), n, t, yaw=0.7)
    cmd0 = position_control(UAV, GAINS, UavState(a, np.zeros(3), np.eye(3), np.zeros(3)), sp, G)
    np.testing.assert_allclose(cmd0.R_d[:, 2], F / np.linalg.norm(F), atol=1e-12)
    np.testing.assert_allclose(cmd0.R_d.T @ cmd0.R_d, np.eye(3), atol=1e-12)
    assert np.linalg.det(cmd0.R_d) > 0
    # heading (Lee et al.): b1_d is b1_c = [cos yaw, sin yaw, 0] projected on the plane
    # orthogonal to b3_d, so b2_d is orthogonal to b1_c
    b1c = np.array([np.cos(0.7), np.sin(0.7), 0.0])
    assert abs(cmd0.R_d[:, 1] @ b1c) < 1e-12 and cmd0.R_d[:, 0] @ b1c > 0
    # at the hover equilibrium (attitude = R_d) the thrust is |m g e3 + n t|
    cmd = position_control(UAV, GAINS, UavState(a, np.zeros(3), cmd0.R_d, np.zeros(3)), sp, G)
    np.testing.assert_allclose(cmd.thrust, np.linalg.norm(F), rtol=1e-12)
    acc, _ = uav_acceleration(UAV, cmd.R_d, np.zeros(3), cmd.thrust, np.zeros(3), n, t, G)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)


def test_attitude_loop_large_angle_and_saturation():
    R_d = so3_exp(np.array([0.0, 0.0, 0.3]))
    R = so3_exp(np.array([2.5, 0.0, 0.0])) @ R_d  # 2.5 rad away
    tq = attitude_control(UAV, GAINS, R, np.zeros(3), R_d, np.zeros(3))
    assert np.all(np.abs(tq) <= UAV.torque_max + 1e-15)
    # points toward R_d: the body-frame error axis is -x of the error rotation
    assert tq @ (R.T @ np.array([-1.0, 0, 0])) > 0


def test_closed_loop_tracks_anchor_trajectory_with_cable_force():
    """Quadrotor (20)-(21) with a known cable force n(t) t(t) and the direct-torque mode
    (position_control then attitude_control at 1 kHz) tracks a moving anchor reference."""
    dt, T = 1e-3, 8.0
    def ref(t):
        w = 0.8
        a = np.array([np.sin(w * t), 0.5 * np.cos(w * t), 1.0 + 0.2 * np.sin(2 * w * t)])
        v = np.array([w * np.cos(w * t), -0.5 * w * np.sin(w * t), 0.4 * w * np.cos(2 * w * t)])
        acc = np.array([-w * w * np.sin(w * t), -0.5 * w * w * np.cos(w * t), -0.8 * w * w * np.sin(2 * w * t)])
        return a, v, acc
    def cable(t):
        n = np.array([0.3 * np.sin(0.5 * t), 0.2, 1.0])
        return n / np.linalg.norm(n), 5.0 + np.sin(t)
    a, v, _ = ref(0.0)
    a = a + np.array([0.3, -0.2, 0.2])  # initial error
    R, w = so3_exp(np.array([0.2, -0.1, 0.4])), np.zeros(3)
    errs = []
    for k in range(int(T / dt)):
        t = k * dt
        ad, vd, accd = ref(t)
        n, ten = cable(t)
        thrust, tq = thrust_torque_control(UAV, GAINS, UavState(a, v, R, w), AnchorSetpoint(ad, vd, accd, n, ten, 0.0), G)
        # semi-implicit Euler on (20)-(21) with zero-order-hold inputs
        acc, wd = uav_acceleration(UAV, R, w, thrust, tq, n, ten, G)
        v = v + dt * acc
        a = a + dt * v
        w = w + dt * wd
        R = orthonormalize(R @ so3_exp(w * dt))
        errs.append(np.linalg.norm(a - ad))
    errs = np.array(errs)
    assert errs[0] > 0.3
    assert errs[-2000:].max() < 5e-3, errs[-2000:].max()


def test_single_uav_float_path_equals_the_batch_row():
    from cable_transport.control.uav import TILT_MAX_RAD, position_control_batch

    rng = np.random.default_rng(21)
    for k in range(400):
        uav = Uav(mass=float(rng.uniform(0.5, 2.0)), inertia_diag=np.ones(3) * 0.01,
                  thrust_min=0.0, thrust_max=float(rng.uniform(10.0, 60.0)))
        gains = Gains(k1=rng.uniform(1.0, 20.0, 3), k2=rng.uniform(1.0, 60.0, 3))
        R = so3_exp(rng.normal(size=3))
        st = UavState(a_W=rng.normal(size=3), v_W=rng.normal(size=3), R_WB=R, omega_B=np.zeros(3))
        n = rng.normal(size=3)
        sp = AnchorSetpoint(a_W=rng.normal(size=3), v_W=rng.normal(size=3), acc_W=rng.normal(size=3),
                            n_W=n / np.linalg.norm(n), tension=float(rng.uniform(0.0, 10.0)),
                            yaw=float(rng.uniform(-np.pi, np.pi)))
        if k % 4 == 1:  # F along the heading: the alternative b1 construction
            F_dir = np.array([np.cos(sp.yaw), np.sin(sp.yaw), 0.0])
            sp = AnchorSetpoint(a_W=st.a_W, v_W=st.v_W, acc_W=10.0 * F_dir - np.array([0, 0, 9.81]),
                                n_W=sp.n_W, tension=0.0, yaw=sp.yaw)
        if k % 4 == 2:  # F = 0: b3 = e3
            sp = AnchorSetpoint(a_W=st.a_W, v_W=st.v_W, acc_W=np.array([0.0, 0.0, -9.81]),
                                n_W=sp.n_W, tension=0.0, yaw=sp.yaw)
        out = position_control(uav, gains, st, sp, 9.81)
        thrust, R_d, w_d = position_control_batch(
            np.array([uav.mass]), gains.k1, gains.k2, st.a_W[None], st.v_W[None], st.R_WB[None],
            sp.a_W[None], sp.v_W[None], sp.acc_W[None], sp.n_W[None], np.array([sp.tension]),
            np.array([sp.yaw]), np.array([uav.thrust_min]), np.array([uav.thrust_max]), 9.81,
            tilt_max=TILT_MAX_RAD)  # position_control's default limit (uav.py, "Slack cables")
        assert out.thrust == pytest.approx(float(thrust[0]), rel=1e-12, abs=1e-12)
        assert np.allclose(out.R_d, R_d[0], atol=1e-12)
        assert np.allclose(out.omega_d_B, w_d[0])
        assert np.allclose(out.R_d.T @ out.R_d, np.eye(3), atol=1e-12)
