"""The graph's input validation (cable_transport_ros.validate, sim_node's command check): every
class of malformed message the fault suite injects is rejected by the check itself, i.e. before
any tick bookkeeping can see it (issue 14), and the well-formed message of the same tick passes."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from cable_transport_ros import validate as v

_spec = importlib.util.spec_from_file_location(
    'fault_inject', Path(__file__).resolve().parents[1] / 'faults' / '_inject.py')
inject = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(inject)

RATE = 100.0
TICK, T = 250, 2.5  # t_k = k / rate
M = inject.M


def _finite(msg) -> bool:
    from controller_node.conversions import is_finite_msg

    return is_finite_msg(msg)


def _problem(topic: str, msg):
    if not _finite(msg):
        return 'nonfinite'
    if topic == '/sim/state':
        return v.state_problem(msg, M, RATE)
    if topic == '/payload/reference':
        return v.reference_problem(msg, RATE)
    if topic == '/task_space/command':
        return v.task_space_problem(msg, M, RATE)
    if topic == '/tensions':
        return v.tensions_problem(msg, M, RATE)
    if topic.endswith('/anchor_reference'):
        return v.anchor_problem(msg, int(topic[4]), RATE)
    if topic == '/teleop/cmd_vel':  # teleop_node's check
        from teleop_node.conversions import twist_to_velocity

        return twist_to_velocity(msg)[1]
    if topic == '/joy':  # teleop_node's check
        from cable_transport.teleop.mapping import JoyMapping, validate_joy

        return validate_joy(JoyMapping(), list(msg.axes), list(msg.buttons))
    if topic.endswith('/command'):
        from sim_node.conversions import command_is_valid

        ok, why = command_is_valid(msg, M, int(topic[4]), tick_now=TICK, period_s=1.0 / RATE)
        return None if ok else why
    raise KeyError(topic)


CHECKED = ['/joy', '/teleop/cmd_vel', '/sim/state', '/payload/reference', '/task_space/command', '/tensions',
           '/uav3/anchor_reference', '/uav3/command', '/uav5/command']


@pytest.mark.parametrize('topic', CHECKED)
def test_every_injected_class_is_rejected_and_the_valid_message_passes(topic):
    _typ, make, _qos = inject.makers()[topic]
    classes = [k for k in inject.CLASSES if make(k, TICK, T) is not None]
    assert len(classes) >= {'/joy': 5, '/teleop/cmd_vel': 3}.get(topic, 7), classes
    for kind in classes:
        assert _problem(topic, make(kind, TICK, T)) is not None, (topic, kind)
    assert _problem(topic, make('valid', TICK, T)) is None


def test_header_problem_tick_and_stamp():
    from std_msgs.msg import Header

    h = Header(frame_id='world')
    h.stamp.sec, h.stamp.nanosec = 2, 500_000_000
    assert v.header_problem(h, 250, 100.0) is None
    assert v.header_problem(h, 250, 0.0) is None           # rate unknown: not checked
    assert v.header_problem(h, 251, 100.0) == 'tick_stamp'
    assert v.header_problem(h, 125, 50.0) is None
    h.frame_id = 'map'
    assert v.header_problem(h, 250, 100.0) == 'frame'


def test_reference_range_limits():
    make = inject.makers()['/payload/reference'][1]
    ok = make('valid', TICK, T)
    ok.pose.position.x = 0.99 * v.POSITION_LIMIT_M / math.sqrt(1.0 + 1e-4)
    ok.pose.position.z = 0.0
    assert v.reference_problem(ok, RATE) is None
    ok.twist.linear.x = 1.01 * v.RATE_LIMIT
    assert v.reference_problem(ok, RATE) == 'range'


def test_tensions_outside_their_own_bounds_when_optimal():
    make = inject.makers()['/tensions'][1]
    msg = make('valid', TICK, T)
    msg.tension[2] = 25.0  # t_max 20
    assert v.tensions_problem(msg, M, RATE) == 'range'
    msg.status = 1  # INFEASIBLE_CLOSEST may leave its bounds' interior but not [0, limit]
    assert v.tensions_problem(msg, M, RATE) is None
