"""uav_controller in-process: a slack cable (tension_measured = 0 in the anchor reference) gets no
cable feed-forward, in the float path (attitude mode) and through position_control (torque
mode); the outer loop is tilt-limited (core uav.py, "Slack cables"; issue 16)."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

sys.path.insert(0, __file__.rsplit('/', 1)[0])
from test_controller_nodes import FAST, G, T_STATIC, TEAM, _anchor_ref, h  # noqa: E402,F401

from cable_transport.control.uav import TILT_MAX_RAD  # noqa: E402
from cable_transport.geometry import quat_to_rot  # noqa: E402
from cable_transport_msgs.msg import AnchorReference, UavCommand  # noqa: E402
from controller_node import conversions as cv  # noqa: E402
from controller_node.uav_controller_node import UavControllerNode  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

pytestmark = pytest.mark.node


@pytest.mark.parametrize('mode', ['attitude', 'torque'])
def test_slack_cable_gets_no_feedforward_and_tilt_is_limited(h, mode):  # noqa: F811
    i = 5
    node = UavControllerNode(context=h.ctx, parameter_overrides=FAST + [
        Parameter('uav_id', value=i), Parameter('vehicle_mode', value=mode)])
    h.add(node)
    out = h.listen(f'/uav{i}/command', UavCommand)
    pa = h.pub(f'/uav{i}/anchor_reference', AnchorReference)
    h.connected([f'/uav{i}/anchor_reference'], [f'/uav{i}/command'])
    m_g = TEAM.uavs[i].mass * G
    taut = _anchor_ref(i, 0, 0.0)                   # hover, cable carrying T_STATIC
    slack = _anchor_ref(i, 1, 0.01)
    slack.tension_measured = 0.0                    # same setpoint, the cable carries nothing
    far = _anchor_ref(i, 2, 0.02)
    far.position = cv.point_msg(TEAM.initial_anchors_W()[i] + np.array([2.0, 0.0, 0.0]))
    for msg in (taut, slack, far):
        pa.publish(msg)
    assert h.until(lambda: len(out) >= 3)
    hover = np.linalg.norm(m_g * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i])
    assert out[0].thrust == pytest.approx(hover, rel=1e-9)
    # UAV i hovers tilted along its cable (T_STATIC along n): without the feed-forward the
    # thrust is the projection of m g e3 on that body axis
    b3 = (m_g * np.array([0, 0, 1.0]) + TEAM.initial.n_W[i] * T_STATIC[i]) / hover
    assert out[1].thrust == pytest.approx(m_g * b3[2], rel=1e-9)
    if mode == 'attitude':  # 2 m sideways: 45 deg, not the unlimited atan(288 / 9.81) = 88 deg
        q = out[2].attitude
        R = quat_to_rot(np.array([q.w, q.x, q.y, q.z]))
        assert math.acos(R[2, 2]) == pytest.approx(TILT_MAX_RAD, abs=1e-9)
