"""sim_node conversions (core SimState/UavInputs <-> messages) and markers."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('cable_transport_msgs.msg')

from cable_transport.geometry import rpy_to_rot, so3_exp  # noqa: E402
from cable_transport.model import default_team  # noqa: E402
from cable_transport.sim import SimState, UavInputs  # noqa: E402
from cable_transport_msgs.msg import GroundCommand, SystemState, UavCommand  # noqa: E402
from geometry_msgs.msg import Quaternion  # noqa: E402
from visualization_msgs.msg import Marker  # noqa: E402

from sim_node import conversions as conv  # noqa: E402
from sim_node.markers import BLUE, GREEN, GREY, RED, build_markers, tension_color  # noqa: E402


def _random_rot(rng):
    return so3_exp(rng.normal(size=3))


def _random_state(rng, m=8):
    return SimState(
        t=12.345678901, p_W=rng.normal(size=3), R_WL=_random_rot(rng), v_W=rng.normal(size=3),
        omega_W=rng.normal(size=3), a_W=rng.normal(size=(m, 3)),
        R_WB=np.array([_random_rot(rng) for _ in range(m)]), v_uav_W=rng.normal(size=(m, 3)),
        omega_B=rng.normal(size=(m, 3)), thrust_actual=np.full(m, 15.0),
        torque_actual=np.zeros((m, 3)), taut=np.array([True] * (m - 1) + [False]))


def test_quaternion_order_is_ros_xyzw():
    R = rpy_to_rot([0.0, 0.0, math.pi / 2])  # 90 deg about z
    q = conv.rot_to_msg(R)
    assert (q.x, q.y, q.z) == pytest.approx((0.0, 0.0, math.sqrt(0.5)))
    assert q.w == pytest.approx(math.sqrt(0.5))
    assert conv.quat_from_msg(q) == pytest.approx([math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])


def test_rotation_roundtrip_through_messages():
    rng = np.random.default_rng(1)
    for _ in range(50):
        R = _random_rot(rng)
        assert np.allclose(conv.rot_from_msg(conv.rot_to_msg(R)), R, atol=1e-12)


def test_stamp_roundtrip_and_rounding():
    st = conv.stamp_from_seconds(12.345678901)
    assert (st.sec, st.nanosec) == (12, 345678901)
    assert conv.seconds_from_stamp(st) == pytest.approx(12.345678901, abs=1e-9)
    assert conv.stamp_from_seconds(0.9999999999).sec == 1


def test_system_state_message_carries_every_body_and_cable():
    rng = np.random.default_rng(2)
    team = default_team()
    s = _random_state(rng)
    tension = np.linspace(-1e-9, 7.0, 8)  # tiny negative -> clipped to 0
    residual = rng.normal(size=8) * 1e-6
    msg = conv.system_state_msg(team, s, tension, s.taut, residual, tick=42,
                                source=SystemState.MEASURED)
    assert msg.tick == 42 and msg.source == SystemState.MEASURED
    assert msg.header.frame_id == 'world'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345678901)
    assert len(msg.uavs) == 8 and msg.ground == []
    a = conv.system_state_arrays(msg)
    assert np.allclose(a['p_W'], s.p_W) and np.allclose(a['R_WL'], s.R_WL, atol=1e-12)
    assert np.allclose(a['v_W'], s.v_W) and np.allclose(a['omega_W'], s.omega_W)
    assert np.allclose(a['a_W'], s.a_W) and np.allclose(a['R_WB'], s.R_WB, atol=1e-12)
    assert np.allclose(a['v_uav_W'], s.v_uav_W)
    # UAV angular velocity: core body frame -> message world frame
    omega_W = np.einsum('ijk,ik->ij', s.R_WB, s.omega_B)
    assert np.allclose(a['omega_uav_W'], omega_W)
    assert a['tension'][0] == 0.0 and np.allclose(a['tension'][1:], tension[1:])
    assert a['taut'].tolist() == s.taut.tolist()
    assert np.allclose(a['residual'], residual)


def test_ground_end_effectors_follow_the_rigid_grasp():
    from cable_transport.model import GroundRobot, Team

    base = default_team()
    robot = GroundRobot(inertia=np.ones(6), grasp_L=np.array([0.3, 0.0, 0.0]))
    team = Team(payload=base.payload, uavs=base.uavs, cable_lengths=base.cable_lengths,
                bounds=base.bounds, gains=base.gains, initial=base.initial, ground=(robot,))
    s = _random_state(np.random.default_rng(3))
    m = len(s.a_W)
    msg = conv.system_state_msg(team, s, np.zeros(m), [True] * m, np.zeros(m), tick=1, source=0)
    (g,) = msg.ground
    assert np.allclose(conv.rot_from_msg(g.pose.orientation), s.R_WL, atol=1e-12)
    r = s.R_WL @ robot.grasp_L
    assert np.allclose(conv.vec_from_msg(g.pose.position), s.p_W + r)
    assert np.allclose(conv.vec_from_msg(g.twist.linear), s.v_W + np.cross(s.omega_W, r))


def _command(**kw):
    cmd = UavCommand(tick=3, uav_id=2, mode=UavCommand.ATTITUDE, thrust=14.0,
                     attitude=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))
    cmd.header.frame_id = 'world'
    cmd.header.stamp.nanosec = 30_000_000  # tick 3 at 100 Hz
    for k, v in kw.items():
        setattr(cmd, k, v)
    return cmd


def test_frame_range_and_tick_stamp_checked_before_the_command_counts():
    """Issue 14: every class of malformed command is rejected by the validation itself, so
    the lockstep join never sees it (a command that passes is the only one that counts)."""
    ok = _command()
    assert conv.command_is_valid(ok, 8, 2, tick_now=3, period_s=0.01) == (True, '')
    wrong_frame = _command()
    wrong_frame.header.frame_id = 'map'
    assert conv.command_is_valid(wrong_frame, 8) == (False, conv.REJECT_FRAME)
    for thrust in (-1e-9, -50.0, 1e5, 1e12):
        assert conv.command_is_valid(_command(thrust=thrust), 8) == (False, conv.REJECT_RANGE)
    assert conv.command_is_valid(_command(thrust=0.0), 8) == (True, '')
    # a tick the simulator has not published yet, and a stamp that is not its tick's
    assert conv.command_is_valid(_command(tick=4), 8, tick_now=3) == (False, conv.REJECT_FUTURE_TICK)
    assert conv.command_is_valid(_command(tick=2), 8, tick_now=3, period_s=0.01) == \
        (False, conv.REJECT_TICK_STAMP)  # stamp 0.03 s is tick 3's
    far = _command()
    far.header.stamp.sec = 1_000_000
    assert conv.command_is_valid(far, 8, tick_now=3, period_s=0.01) == (False, conv.REJECT_TICK_STAMP)
    # half a period of rounding is tolerated
    near = _command()
    near.header.stamp.nanosec = 34_000_000
    assert conv.command_is_valid(near, 8, tick_now=3, period_s=0.01) == (True, '')


@pytest.mark.parametrize('field, value', [('thrust', math.nan), ('thrust', math.inf),
                                          ('thrust', -math.inf)])
def test_nonfinite_thrust_rejected(field, value):
    assert conv.command_is_valid(_command(**{field: value}), 8) == (False, conv.REJECT_NONFINITE)


def test_nonfinite_vectors_and_quaternion_rejected():
    for attr in ('attitude', 'angular_velocity', 'torque'):
        cmd = _command()
        obj = getattr(cmd, attr)
        obj.x = math.nan
        assert conv.command_is_valid(cmd, 8) == (False, conv.REJECT_NONFINITE), attr


def test_unknown_id_mode_and_zero_quaternion_rejected():
    assert conv.command_is_valid(_command(uav_id=8), 8) == (False, conv.REJECT_UNKNOWN_ID)
    assert conv.command_is_valid(_command(uav_id=7), 8) == (True, '')
    assert conv.command_is_valid(_command(uav_id=7), 8, topic_id=7) == (True, '')
    assert conv.command_is_valid(_command(uav_id=6), 8, topic_id=7) == (False,
                                                                   conv.REJECT_TOPIC_MISMATCH)
    assert conv.command_is_valid(_command(uav_id=9), 8, topic_id=7) == (False,
                                                                   conv.REJECT_UNKNOWN_ID)
    assert conv.command_is_valid(_command(mode=5), 8) == (False, conv.REJECT_UNKNOWN_MODE)
    zero_q = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    assert conv.command_is_valid(_command(attitude=zero_q), 8) == (False,
                                                                  conv.REJECT_BAD_QUATERNION)
    # a TORQUE command ignores its attitude
    assert conv.command_is_valid(_command(attitude=zero_q, mode=UavCommand.TORQUE), 8) == (True, '')
    assert conv.row_from_command(_command(attitude=zero_q, mode=UavCommand.TORQUE)).R_d.tolist() \
        == np.eye(3).tolist()


def test_command_row_roundtrip_and_unnormalised_quaternion():
    rng = np.random.default_rng(4)
    row = conv.UavRow(mode=conv.MODE_ATTITUDE, thrust=13.5, R_d=_random_rot(rng),
                      omega_d_B=rng.normal(size=3), torque_B=rng.normal(size=3))
    cmd = conv.command_from_row(row, uav_id=5, tick=9, t=0.09)
    assert (cmd.uav_id, cmd.tick, cmd.mode) == (5, 9, 0)
    back = conv.row_from_command(cmd)
    assert back.thrust == row.thrust and np.allclose(back.R_d, row.R_d, atol=1e-12)
    assert np.allclose(back.omega_d_B, row.omega_d_B) and np.allclose(back.torque_B, row.torque_B)
    cmd.attitude = Quaternion(x=0.0, y=0.0, z=2.0, w=2.0)  # not unit: normalised
    assert np.allclose(conv.row_from_command(cmd).R_d, rpy_to_rot([0, 0, math.pi / 2]))


def test_rows_stack_into_core_inputs_and_back():
    rng = np.random.default_rng(5)
    m = 4
    inputs = UavInputs(mode=np.array([0, 1, 0, 1]), thrust=rng.uniform(5, 20, m),
                       R_d=np.array([_random_rot(rng) for _ in range(m)]),
                       omega_d_B=rng.normal(size=(m, 3)), torque_B=rng.normal(size=(m, 3)))
    rows = conv.rows_from_inputs(inputs)
    back = conv.stack_rows(rows)
    for name in ('mode', 'thrust', 'R_d', 'omega_d_B', 'torque_B'):
        assert np.array_equal(getattr(back, name), getattr(inputs, name)), name
    assert back.mode.dtype.kind == 'i'


def test_ground_command_validation():
    cmd = GroundCommand(robot_id=0)
    cmd.wrench.force.x = 2.0
    cmd.wrench.torque.z = -1.0
    w, reason = conv.ground_wrench_from_command(cmd, 1)
    assert reason == '' and w.tolist() == [2.0, 0, 0, 0, 0, -1.0]
    assert conv.ground_wrench_from_command(cmd, 0) == (None, conv.REJECT_UNKNOWN_ID)
    cmd.wrench.force.y = math.nan
    assert conv.ground_wrench_from_command(cmd, 1) == (None, conv.REJECT_NONFINITE)


# ------------------------------------------------------------------------------- markers
def test_tension_colours():
    assert tension_color(5.0, False, 0.5, 10.0) == GREY
    assert tension_color(0.5, True, 0.5, 10.0) == pytest.approx(BLUE)
    assert tension_color(5.25, True, 0.5, 10.0) == pytest.approx(GREEN)
    assert tension_color(10.0, True, 0.5, 10.0) == pytest.approx(RED)
    assert tension_color(50.0, True, 0.5, 10.0) == pytest.approx(RED)     # clipped
    near_max = tension_color(9.5, True, 0.5, 10.0)
    assert near_max[0] > 0.8 and near_max[1] < 0.3


def test_markers_draw_payload_uavs_and_cables():
    team = default_team()
    s = _random_state(np.random.default_rng(6))
    tension = np.full(8, 5.0)
    arr = build_markers(team, s, tension, s.taut, conv.stamp_from_seconds(1.0))
    by_ns = {}
    for mk in arr.markers:
        assert mk.header.frame_id == 'world'
        by_ns.setdefault(mk.ns, []).append(mk)
    assert [mk.type for mk in by_ns['payload']] == [Marker.CUBE]
    assert len(by_ns['uavs']) == 8 and all(mk.type == Marker.SPHERE for mk in by_ns['uavs'])
    cables = by_ns['cables']
    assert len(cables) == 8 and all(mk.type == Marker.LINE_LIST for mk in cables)
    assert len({(mk.ns, mk.id) for mk in arr.markers}) == len(arr.markers)  # unique ids
    b_W = s.p_W + team.payload.attachments_L @ s.R_WL.T
    for i, mk in enumerate(cables):
        assert np.allclose(conv.vec_from_msg(mk.points[0]), b_W[i])
        assert np.allclose(conv.vec_from_msg(mk.points[1]), s.a_W[i])
    assert (cables[7].color.r, cables[7].color.g, cables[7].color.b) == pytest.approx(GREY[:3])
    box = by_ns['payload'][0]
    assert (box.scale.x, box.scale.y, box.scale.z) == pytest.approx((0.6, 0.6, 0.2))
