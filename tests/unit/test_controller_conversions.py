"""controller_node.conversions: message <-> core round trips, quaternion order, extrapolation.

Needs the generated messages (the project venv); no rclpy node is created.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('cable_transport_msgs.msg')

from cable_transport.control.task_space import PayloadReference, TaskSpaceOutput  # noqa: E402
from cable_transport.control.uav import AnchorSetpoint, ThrustAttitude  # noqa: E402
from cable_transport.geometry import quat_to_rot, rpy_to_rot, so3_exp  # noqa: E402
from cable_transport.model import default_team  # noqa: E402
from cable_transport_msgs.msg import SystemState, UavCommand  # noqa: E402
from geometry_msgs.msg import Quaternion  # noqa: E402

from controller_node import conversions as cv  # noqa: E402

RNG = np.random.default_rng(7)


def _rand_rot(rng: np.random.Generator) -> np.ndarray:
    return so3_exp(rng.normal(size=3))


def _hover_state(team) -> SystemState:
    msg = cv.fast_class(SystemState)(tick=3, source=SystemState.MEASURED)
    msg.header.stamp = cv.s_to_stamp(1.25)
    msg.header.frame_id = 'world'
    msg.payload = cv.body_to_msg(team.initial.p_W, team.initial.R_WL)
    msg.uavs = [cv.body_to_msg(a, np.eye(3)) for a in team.initial_anchors_W()]
    msg.cable_tension = [4.0] * team.m
    return msg


def test_quaternion_order_is_xyzw_in_ros_and_wxyz_in_core():
    # 90 deg about z: core [w, x, y, z] = [c, 0, 0, s]
    c = s = math.sqrt(0.5)
    q = Quaternion(x=0.0, y=0.0, z=s, w=c)
    assert np.allclose(cv.quat_msg_to_wxyz(q), [c, 0.0, 0.0, s])
    R = cv.rot_from_quat_msg(q)
    assert np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    back = cv.wxyz_to_quat_msg([c, 0.0, 0.0, s])
    assert (back.x, back.y, back.z, back.w) == pytest.approx((0.0, 0.0, s, c))


def test_rotation_round_trip_random():
    for _ in range(50):
        R = _rand_rot(RNG)
        assert np.allclose(cv.rot_from_quat_msg(cv.quat_msg_from_rot(R)), R, atol=1e-12)


def test_stamp_round_trip():
    for t in (0.0, 1e-9, 0.5, 12345.678901234):
        assert cv.stamp_to_s(cv.s_to_stamp(t)) == pytest.approx(t, abs=1e-9)


def test_system_state_to_core_states_and_geometry():
    team = default_team()
    msg = _hover_state(team)
    # a UAV spinning about world z: the body rate is R^T omega_W
    R_u = rpy_to_rot([0.1, -0.2, 0.3])
    msg.uavs[2] = cv.body_to_msg(team.initial_anchors_W()[2], R_u, v_W=[1.0, 2.0, 3.0], omega_W=[0.0, 0.0, 2.0])
    ps = cv.payload_state_from_msg(msg)
    assert np.allclose(ps.p_W, team.initial.p_W) and np.allclose(ps.R_WL, team.initial.R_WL)
    us = cv.uav_states_from_msg(msg)
    assert len(us) == team.m
    assert np.allclose(us[2].R_WB, R_u, atol=1e-12)
    assert np.allclose(us[2].omega_B, R_u.T @ [0.0, 0.0, 2.0])
    assert np.allclose(us[2].v_W, [1.0, 2.0, 3.0])
    geo = cv.measured_cable_geometry(team, msg)
    assert np.allclose(geo.n_W, team.initial.n_W, atol=1e-12)
    assert np.allclose(geo.rho, team.cable_lengths)
    with pytest.raises(ValueError):
        msg.uavs = msg.uavs[:-1]
        cv.measured_cable_geometry(team, msg)


def _rand_ref(rng: np.random.Generator) -> PayloadReference:
    return PayloadReference(p_W=rng.normal(size=3), R_WL=_rand_rot(rng), v_W=rng.normal(size=3),
                            omega_W=rng.normal(size=3), a_W=rng.normal(size=3), omegadot_W=rng.normal(size=3))


def test_payload_reference_round_trip():
    ref = _rand_ref(RNG)
    h = cv.Header(frame_id='world', stamp=cv.s_to_stamp(2.0))
    msg = cv.payload_reference_to_msg(ref, h, 17)
    assert msg.tick == 17
    back = cv.payload_reference_from_msg(msg)
    for f in ('p_W', 'R_WL', 'v_W', 'omega_W', 'a_W', 'omegadot_W'):
        assert np.allclose(getattr(back, f), getattr(ref, f), atol=1e-12), f


def test_extrapolation_exact_for_constant_acceleration_and_rate():
    p0, v0, a = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.4]), np.array([0.2, -0.5, 1.5])
    w = np.array([0.2, -0.1, 0.7])
    R0 = rpy_to_rot([0.1, 0.2, 0.3])
    ref = PayloadReference(p_W=p0, R_WL=R0, v_W=v0, omega_W=w, a_W=a, omegadot_W=np.zeros(3))
    for dt in (-0.03, 0.0, 0.01, 0.5, 2.0):
        e = cv.extrapolate_reference(ref, dt)
        assert np.allclose(e.p_W, p0 + v0 * dt + 0.5 * a * dt**2, atol=1e-13)
        assert np.allclose(e.v_W, v0 + a * dt, atol=1e-13)
        assert np.allclose(e.a_W, a)
        assert np.allclose(e.R_WL, so3_exp(w * dt) @ R0, atol=1e-12)  # exact flow of Rdot = [w]x R
    # consistency with integrating the reference in many small steps (constant omegadot, fixed axis)
    wd = np.array([0.0, 0.0, 0.8])
    ref = PayloadReference(p_W=p0, R_WL=R0, v_W=v0, omega_W=np.array([0.0, 0.0, 0.3]), a_W=a, omegadot_W=wd)
    e = cv.extrapolate_reference(ref, 0.4)
    assert np.allclose(e.R_WL, so3_exp(np.array([0.0, 0.0, 0.3 * 0.4 + 0.5 * 0.8 * 0.16])) @ R0, atol=1e-12)
    assert np.allclose(e.omega_W, [0.0, 0.0, 0.3 + 0.8 * 0.4])


def test_hold_reference_zero_twist():
    ref = _rand_ref(RNG)
    h = cv.hold_reference(ref)
    assert np.allclose(h.p_W, ref.p_W) and np.allclose(h.R_WL, ref.R_WL)
    for f in ('v_W', 'omega_W', 'a_W', 'omegadot_W'):
        assert np.all(getattr(h, f) == 0.0)


def test_task_space_command_and_wrench():
    out = TaskSpaceOutput(wrench_W=np.arange(6.0), pose_error=np.arange(6.0) / 10, twist_error=-np.arange(6.0))
    team = default_team()
    R = so3_exp(np.array([0.1, -0.2, 0.3]))
    n_W = team.initial.n_W @ R.T
    msg = cv.task_space_command_msg(out, cv.Header(), 4, R, n_W)
    assert np.allclose(cv.wrench_from_msg(msg.wrench), np.arange(6.0))
    assert np.allclose(msg.pose_error, out.pose_error) and np.allclose(msg.twist_error, out.twist_error)
    # the geometry travels with the wrench: the distributor rebuilds b_W = R b_L and n_W
    geo = cv.geometry_from_task_space_command(team, msg)
    assert np.allclose(geo.n_W, n_W, atol=1e-12)
    assert np.allclose(geo.b_W, team.payload.attachments_L @ R.T, atol=1e-12)


def test_tension_vector_round_trip():
    team = default_team()
    m = team.m
    tn = cv.Tensions(t=RNG.uniform(1, 9, m), baseline=RNG.uniform(-1, 9, m), t_min=team.bounds.t_min,
                     t_max=team.bounds.t_max, status=1, wrench_residual=0.25, solver='fast', solve_time_us=12.5,
                     n_W=team.initial.n_W)
    msg = cv.tension_vector_msg(tn, cv.Header(), 9)
    back = cv.tensions_from_msg(msg)
    assert msg.tick == 9 and back.status == 1 and back.solver == 'fast'
    for f in ('t', 'baseline', 't_min', 't_max', 'n_W'):
        assert np.allclose(getattr(back, f), getattr(tn, f)), f
    assert back.n_W.shape == (m, 3)


def test_anchor_reference_round_trip():
    sp = AnchorSetpoint(a_W=RNG.normal(size=3), v_W=RNG.normal(size=3), acc_W=RNG.normal(size=3),
                        n_W=np.array([0.0, 0.6, 0.8]), tension=4.5, yaw=0.0)
    msg = cv.anchor_setpoint_to_msg(5, sp, 0, cv.Header(), 11)
    assert msg.uav_id == 5 and msg.tick == 11 and msg.tension_status == 0
    back = cv.anchor_setpoint_from_msg(msg)
    for f in ('a_W', 'v_W', 'acc_W', 'n_W'):
        assert np.allclose(getattr(back, f), getattr(sp, f)), f
    assert back.tension == 4.5


def test_uav_command_round_trip_both_modes():
    R = _rand_rot(RNG)
    ta = ThrustAttitude(thrust=15.0, R_d=R, omega_d_B=np.array([0.1, 0.2, 0.3]))
    a = cv.uav_command_from_msg(cv.uav_command_attitude_msg(2, ta, cv.Header(), 1))
    assert a.mode == UavCommand.ATTITUDE and a.uav_id == 2 and a.thrust == 15.0
    assert np.allclose(a.R_d, R, atol=1e-12) and np.allclose(a.omega_d_B, ta.omega_d_B)
    assert np.allclose(quat_to_rot(cv.quat_msg_to_wxyz(cv.uav_command_attitude_msg(2, ta, cv.Header(), 1).attitude)), R)
    t = cv.uav_command_from_msg(cv.uav_command_torque_msg(2, ta, [0.01, -0.02, 0.03], cv.Header(), 1))
    assert t.mode == UavCommand.TORQUE and np.allclose(t.torque_B, [0.01, -0.02, 0.03])


def test_is_finite_msg_detects_nan_and_inf_anywhere():
    team = default_team()
    msg = _hover_state(team)
    assert cv.is_finite_msg(msg)
    bad = _hover_state(team)
    bad.uavs[7].twist.angular.z = float('nan')
    assert not cv.is_finite_msg(bad)
    bad = _hover_state(team)
    bad.cable_tension = [1.0] * 7 + [float('inf')]
    assert not cv.is_finite_msg(bad)
    bad = _hover_state(team)
    bad.payload.pose.orientation.w = float('-inf')
    assert not cv.is_finite_msg(bad)
    cmd = cv.task_space_command_msg(TaskSpaceOutput(np.zeros(6), np.zeros(6), np.zeros(6)), cv.Header(), 0,
                                    np.eye(3), team.initial.n_W)
    assert cv.is_finite_msg(cmd)
    cmd.pose_error[3] = np.nan  # fixed-size float64[6] arrives as a numpy array
    assert not cv.is_finite_msg(cmd)


def test_is_finite_msg_covers_every_body_state_float():
    team = default_team()
    paths = [(a, b) for a in ('pose.position', 'twist.linear', 'twist.angular', 'accel.linear', 'accel.angular')
             for b in 'xyz'] + [('pose.orientation', c) for c in 'xyzw']
    assert len(paths) == 19
    for owner, attr in paths:
        for value in (float('nan'), float('inf')):
            msg = _hover_state(team)
            obj = msg.uavs[4]
            for part in owner.split('.'):
                obj = getattr(obj, part)
            setattr(obj, attr, value)
            assert not cv.is_finite_msg(msg), (owner, attr, value)


def test_braking_reference_stops_at_constant_deceleration():
    """A stale reference brakes to rest (0.5 m/s^2, 0.5 rad/s^2) and is then held: position
    and orientation are the integrals of the braked twist (finite differences agree)."""
    import numpy as np

    from cable_transport.control.task_space import PayloadReference
    from cable_transport.geometry import so3_exp, so3_log

    ref = PayloadReference(p_W=np.array([1.0, 2.0, 3.0]), R_WL=so3_exp(np.array([0.1, -0.2, 0.3])),
                           v_W=np.array([0.3, -0.4, 0.0]), omega_W=np.array([0.0, 0.2, 0.0]),
                           a_W=np.array([0.1, 0.0, 0.0]), omegadot_W=np.zeros(3))
    b0 = cv.braking_reference(ref, 0.0)
    assert np.allclose(b0.v_W, ref.v_W) and np.allclose(b0.p_W, ref.p_W)
    assert np.allclose(np.linalg.norm(b0.a_W), cv.STALE_BRAKE_LINEAR)
    h = 1e-6
    for tau in (0.2, 0.5, 0.9):
        b, b2 = cv.braking_reference(ref, tau), cv.braking_reference(ref, tau + h)
        assert np.allclose((b2.p_W - b.p_W) / h, b.v_W, atol=1e-5)
        assert np.allclose(so3_log(b2.R_WL @ b.R_WL.T) / h, b.omega_W, atol=1e-5)
    end = cv.braking_reference(ref, 5.0)  # 1 s to stop from 0.5 m/s
    assert np.allclose(end.v_W, 0.0) and np.allclose(end.a_W, 0.0) and np.allclose(end.omega_W, 0.0)
    assert np.allclose(end.p_W, ref.p_W + ref.v_W * 0.5)  # v0 T / 2
