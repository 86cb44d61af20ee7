"""teleop_node in-process (private rclpy Context): Joy/Twist -> reference in the commanded
direction within limits, bad messages rejected and counted, initial pose from /sim/state,
internal-motion selection, diagnostics, sim-time timer; conversions; joy_player timing."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.node

from builtin_interfaces.msg import Time  # noqa: E402
from cable_transport_msgs.msg import InternalMotion, PayloadReference, SystemState  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Twist  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Joy  # noqa: E402

from cable_transport.errors import ConfigError  # noqa: E402
from cable_transport.geometry import rpy_to_rot  # noqa: E402
from cable_transport.teleop.filter import initial_state  # noqa: E402
from helpers import REPO_ROOT, private_context, spin_until  # noqa: E402
from teleop_node import conversions as conv  # noqa: E402
from teleop_node.joy_player import JoyPlayer  # noqa: E402
from teleop_node.joy_script import script_from_dict  # noqa: E402
from teleop_node.qos import QOS_CONTROL, QOS_LATCHED, QOS_SENSOR  # noqa: E402
from teleop_node.teleop_node import TeleopNode  # noqa: E402

V_MAX = [0.4, 0.4, 0.4, 0.3, 0.3, 0.3]
A_MAX = [0.8, 0.8, 0.8, 0.8, 0.8, 0.8]


class Pilot(Node):
    def __init__(self, ctx):
        super().__init__('teleop_test_pilot', context=ctx)
        self.joy = self.create_publisher(Joy, '/joy', QOS_CONTROL)
        self.twist = self.create_publisher(Twist, '/teleop/cmd_vel', QOS_CONTROL)
        self.state = self.create_publisher(SystemState, '/sim/state', QOS_CONTROL)
        self.clock = self.create_publisher(Clock, '/clock', QOS_CONTROL)
        self.refs: list[PayloadReference] = []
        self.im: list[InternalMotion] = []
        self.diag: list[DiagnosticArray] = []
        self.create_subscription(PayloadReference, '/payload/reference', self.refs.append, QOS_CONTROL)
        self.create_subscription(InternalMotion, '/internal_motion', self.im.append, QOS_LATCHED)
        self.create_subscription(DiagnosticArray, '/teleop/diagnostics', self.diag.append, QOS_SENSOR)

    def send_joy(self, axes=None, buttons=None, n_axes=8, n_buttons=11):
        msg = Joy()
        a = [0.0] * n_axes
        b = [0] * n_buttons
        for k, v in (axes or {}).items():
            a[k] = v
        for k in (buttons or []):
            b[k] = 1
        msg.axes = a
        msg.buttons = b
        self.joy.publish(msg)


@pytest.fixture
def graph():
    """(ctx, executor, make_teleop(**overrides), pilot)."""
    with private_context() as ctx:
        ex = SingleThreadedExecutor(context=ctx)
        pilot = Pilot(ctx)
        ex.add_node(pilot)
        nodes = []

        def make(**overrides):
            params = {'initial_pose_from_state': False, 'initial_position': [1.0, 2.0, 3.0],
                      'v_max': V_MAX, 'a_max': A_MAX, 'watchdog_timeout_s': 0.3}
            params.update(overrides)
            node = TeleopNode(context=ctx, parameter_overrides=[
                Parameter(k, value=v) for k, v in params.items()])
            ex.add_node(node)
            nodes.append(node)
            return node

        try:
            yield ctx, ex, make, pilot
        finally:
            for n in nodes + [pilot]:
                ex.remove_node(n)
                n.destroy_node()
            ex.shutdown()


def _pos(ref):
    p = ref.pose.position
    return np.array([p.x, p.y, p.z])


def _lin(ref):
    return np.array([ref.twist.linear.x, ref.twist.linear.y, ref.twist.linear.z])


def _check_limits(refs):
    for r in refs:
        v = np.array([r.twist.linear.x, r.twist.linear.y, r.twist.linear.z,
                      r.twist.angular.x, r.twist.angular.y, r.twist.angular.z])
        a = np.array([r.accel.linear.x, r.accel.linear.y, r.accel.linear.z,
                      r.accel.angular.x, r.accel.angular.y, r.accel.angular.z])
        assert np.all(np.isfinite(v)) and np.all(np.isfinite(a))
        assert np.all(np.abs(v) <= np.array(V_MAX) + 1e-9)
        assert np.all(np.abs(a) <= np.array(A_MAX) + 1e-9)
        q = r.pose.orientation
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, abs_tol=1e-9)


def test_joy_moves_reference_in_commanded_direction_within_limits(graph):
    _, ex, make, pilot = graph
    node = make()
    assert spin_until(ex, lambda: len(pilot.refs) >= 3, 10.0)
    assert np.allclose(_pos(pilot.refs[0]), [1.0, 2.0, 3.0])
    n0 = len(pilot.refs)

    # left stick up (+x) and right stick down (-z), dead-man held
    def pushing():
        pilot.send_joy({1: 1.0, 4: -1.0}, [4])
        return len(pilot.refs) > n0 and _pos(pilot.refs[-1])[0] > 1.3

    assert spin_until(ex, pushing, 15.0)
    refs = pilot.refs[n0:]
    _check_limits(refs)
    d = _pos(refs[-1]) - np.array([1.0, 2.0, 3.0])
    assert d[0] > 0.3 and d[2] < -0.3 and abs(d[1]) < 1e-9
    assert _lin(refs[-1])[0] > 0.0 and _lin(refs[-1])[2] < 0.0
    assert node.accepted['joy'] > 0 and node.rejected['joy'] == 0
    ticks = [r.tick for r in refs]   # wall clock here: the stamp in control periods
    assert ticks == sorted(ticks)

    # release the dead-man: the reference decelerates and holds
    def released():
        pilot.send_joy({1: 1.0}, [])
        return np.linalg.norm(_lin(pilot.refs[-1])) == 0.0

    assert spin_until(ex, released, 15.0)
    _check_limits(pilot.refs)


def test_bad_joy_and_twist_rejected_and_counted(graph):
    _, ex, make, pilot = graph
    node = make()
    assert spin_until(ex, lambda: len(pilot.refs) >= 2, 10.0)
    pilot.send_joy({1: float('nan')}, [4])
    pilot.send_joy({1: 1.0}, [4], n_axes=6)
    pilot.send_joy({1: 3.0}, [4])
    pilot.send_joy({1: 1.0}, [2], n_buttons=4)
    bad = Twist()
    bad.linear.x = float('inf')
    pilot.twist.publish(bad)
    assert spin_until(ex, lambda: node.rejected['joy'] == 4 and node.rejected['cmd_vel'] == 1, 10.0)
    n = len(pilot.refs)
    assert spin_until(ex, lambda: len(pilot.refs) >= n + 20, 10.0)
    # nothing bad got through: the reference never moved
    for r in pilot.refs:
        assert np.allclose(_pos(r), [1.0, 2.0, 3.0]) and np.all(_lin(r) == 0.0)
    assert node.accepted == {'joy': 0, 'cmd_vel': 0}
    assert spin_until(ex, lambda: any(
        {kv.key: kv.value for kv in d.status[0].values}.get('rejected_joy') == '4'
        for d in pilot.diag), 5.0)


def test_twist_input_in_payload_frame_and_watchdog(graph):
    _, ex, make, pilot = graph
    node = make(cmd_vel_frame='payload', initial_rpy=[0.0, 0.0, math.pi / 2])
    assert spin_until(ex, lambda: len(pilot.refs) >= 2, 10.0)
    cmd = Twist()
    cmd.linear.x = 0.2  # payload x = world y after the 90 deg yaw

    def moving():
        pilot.twist.publish(cmd)
        return pilot.refs[-1].twist.linear.y > 0.199

    assert spin_until(ex, moving, 15.0)
    assert abs(pilot.refs[-1].twist.linear.x) < 1e-9
    # stop sending: the watchdog (0.3 s) trips and the reference comes to a hold
    assert spin_until(ex, lambda: node._state.status.watchdog_tripped
                      and node._state.status.holding, 10.0)
    _check_limits(pilot.refs)


def test_initial_pose_from_sim_state(graph):
    _, ex, make, pilot = graph
    node = make(initial_pose_from_state=True)
    assert not spin_until(ex, lambda: len(pilot.refs) > 0, 0.5)  # waits for a state
    # a state that passes the controllers' checks (teleop takes no pose from a malformed one)
    from dataclasses import replace

    from cable_transport import sim
    from cable_transport.model import default_team
    from sim_node.conversions import system_state_bytes

    team = default_team()
    s0 = replace(sim.initial_state(team), p_W=np.array([0.5, -0.5, 1.5]),
                 R_WL=rpy_to_rot(np.array([0.1, 0.2, 0.3])))
    st = system_state_bytes(team, s0, np.zeros(team.m), [True] * team.m, np.zeros(team.m), 0,
                            SystemState.MEASURED)  # serialized, as sim_node publishes it

    def got():
        pilot.state.publish(st)
        return len(pilot.refs) > 0

    assert spin_until(ex, got, 10.0)
    assert np.allclose(_pos(pilot.refs[0]), [0.5, -0.5, 1.5])
    _, R = conv.pose_to_core(pilot.refs[0].pose)
    assert np.allclose(R, rpy_to_rot(np.array([0.1, 0.2, 0.3])), atol=1e-12)
    # wall clock here, a state stamped 0 s: the node warns that it needs use_sim_time:=true
    assert node.clock_mismatch


def test_internal_motion_buttons_publish_on_change(graph):
    _, ex, make, pilot = graph
    make()
    assert spin_until(ex, lambda: len(pilot.im) >= 1, 10.0)
    assert pilot.im[-1].mode == InternalMotion.RIGID_WITH_PAYLOAD
    pilot.send_joy({}, [2])  # X: shrink
    assert spin_until(ex, lambda: pilot.im[-1].mode == InternalMotion.SHRINK_BLOOM, 5.0)
    assert pilot.im[-1].alpha == pytest.approx(0.1)
    pilot.send_joy({}, [])
    pilot.send_joy({}, [3])  # Y: bloom
    assert spin_until(ex, lambda: pilot.im[-1].alpha == pytest.approx(-0.1), 5.0)
    pilot.send_joy({}, [])
    pilot.send_joy({}, [7])  # Start: fixed world
    assert spin_until(ex, lambda: pilot.im[-1].mode == InternalMotion.FIXED_WORLD, 5.0)


def test_timer_follows_sim_clock(graph):
    _, ex, make, pilot = graph
    make(use_sim_time=True, rate_hz=100.0, control_rate_hz=200.0)
    assert not spin_until(ex, lambda: len(pilot.refs) > 0, 0.3)  # no /clock: no output
    t = [5.0]

    def advance():
        t[0] += 0.005 * (1 + len(pilot.refs) % 2)   # /clock at the sim's 200 Hz ticks, or not
        c = Clock()
        c.clock = conv.seconds_to_time(t[0])
        pilot.clock.publish(c)
        return len(pilot.refs) >= 20

    assert spin_until(ex, advance, 20.0)
    stamps = [r.header.stamp.sec + r.header.stamp.nanosec * 1e-9 for r in pilot.refs]
    assert all(s >= 5.0 for s in stamps) and stamps == sorted(stamps)
    assert stamps[-1] <= t[0] + 1e-9
    # issue 13: tick = the simulator tick the reference was computed for (t_k = k / 200 Hz),
    # not the teleop timer's own count (a user pairing by tick was off by a metre)
    assert [r.tick for r in pilot.refs] == [round(s * 200.0) for s in stamps]
    assert pilot.refs[0].tick >= 1000


def _core_reference(ref):
    from cable_transport.control.task_space import PayloadReference as Core
    from cable_transport.geometry import quat_to_rot

    q = ref.pose.orientation
    tw, ac = ref.twist, ref.accel
    return Core(p_W=_pos(ref), R_WL=quat_to_rot(np.array([q.w, q.x, q.y, q.z])),
                v_W=_lin(ref), omega_W=np.array([tw.angular.x, tw.angular.y, tw.angular.z]),
                a_W=np.array([ac.linear.x, ac.linear.y, ac.linear.z]),
                omegadot_W=np.array([ac.angular.x, ac.angular.y, ac.angular.z]))


@pytest.mark.parametrize('gap_s', [0.05, 0.3])
def test_after_a_gap_the_reference_resumes_from_where_the_controllers_hold_it(graph, gap_s):
    """Issue 14: short of CPU in the malformed-input trials, teleop_node published nothing for
    0.2 s of sim time; the controllers braked its last reference from 0.1 s on, then its next
    reference was where the filter had got meanwhile, a jump they chased (7-8 mm). After a gap
    longer than the controllers' coast it now resumes from their held reference (and counts
    it); a shorter one is an ordinary step."""
    from cable_transport.control.reference_hold import held_reference

    _, ex, make, pilot = graph
    node = make(use_sim_time=True, rate_hz=50.0, control_rate_hz=100.0)
    t = [2.0]

    def tick(dt=0.02):
        t[0] += dt
        c = Clock()
        c.clock = conv.seconds_to_time(t[0])
        pilot.clock.publish(c)

    seen = [-1]

    def moving():   # +x at full stick, dead-man held; the clock waits for the node (no gaps)
        pilot.send_joy({1: 1.0}, [4])
        if len(pilot.refs) > seen[0]:
            seen[0] = len(pilot.refs)
            tick()
        return len(pilot.refs) > 10 and _lin(pilot.refs[-1])[0] > 0.2

    assert spin_until(ex, moving, 20.0)
    spin_until(ex, lambda: False, 0.1)
    assert node.resumed == 0
    last, n = pilot.refs[-1], len(pilot.refs)
    t_last = last.header.stamp.sec + last.header.stamp.nanosec * 1e-9
    t[0] = t_last
    tick(gap_s)   # the node's timer wakes once, gap_s after its last reference
    assert spin_until(ex, lambda: len(pilot.refs) > n, 5.0)
    nxt = pilot.refs[n]
    age = nxt.header.stamp.sec + nxt.header.stamp.nanosec * 1e-9 - t_last
    assert age == pytest.approx(gap_s, abs=1e-6)
    held = held_reference(_core_reference(last), age, 0.5)
    if gap_s > 0.1:
        assert node.resumed == 1
        assert np.allclose(_pos(nxt), held.p_W, atol=1e-9) and np.allclose(_lin(nxt), held.v_W, atol=1e-9)
    else:  # within the coast the controllers extrapolate, the filter steps on: no resume
        assert node.resumed == 0
        assert np.linalg.norm(_pos(nxt) - held.p_W) < 2e-3


def test_bad_parameter_raises_config_error_naming_it():
    with private_context() as ctx:
        with pytest.raises(ConfigError, match='a_max'):
            TeleopNode(context=ctx, parameter_overrides=[
                Parameter('a_max', value=[0.5, 0.5, -1.0, 0.5, 0.5, 0.5])])
        with pytest.raises(ConfigError, match='cmd_vel_frame'):
            TeleopNode(context=ctx, parameter_overrides=[Parameter('cmd_vel_frame', value='body')])


def test_every_parameter_has_a_description():
    with private_context() as ctx:
        node = TeleopNode(context=ctx)
        try:
            names = node._parameters.keys()
            for name in names:
                if name == 'use_sim_time':
                    continue
                d = node.describe_parameter(name)
                assert d.description, name
            assert node.describe_parameter('rate_hz').floating_point_range
            assert node.describe_parameter('v_max').floating_point_range
        finally:
            node.destroy_node()


# ---------------------------------------------------------------------------- conversions

def test_reference_conversion_roundtrip():
    R = rpy_to_rot(np.array([0.3, -0.2, 2.0]))
    s = initial_state(1.25, np.array([1.0, 2.0, 3.0]), R)
    msg = conv.reference_to_msg(s, conv.seconds_to_time(1.25), 'world')
    assert msg.header.stamp.sec == 1 and msg.header.stamp.nanosec == 250_000_000
    p, R2 = conv.pose_to_core(msg.pose)
    assert np.allclose(p, [1, 2, 3]) and np.allclose(R2, R, atol=1e-12)
    # ROS (x, y, z, w) order: identity is w = 1 in the last slot
    pid = conv.core_to_pose(np.zeros(3), np.eye(3))
    assert pid.orientation.w == pytest.approx(1.0) and pid.orientation.x == 0.0
    with pytest.raises(ValueError):
        conv.quat_ros_to_core(0.0, 0.0, 0.0, 0.0)
    t = conv.seconds_to_time(2.9999999999)
    assert isinstance(t, Time) and t.nanosec < 1_000_000_000


def test_twist_conversion_rejects_non_finite():
    tw = Twist()
    tw.angular.z = 0.5
    v, reason = conv.twist_to_velocity(tw)
    assert reason is None and np.allclose(v, [0, 0, 0, 0, 0, 0.5])
    tw.linear.y = float('nan')
    v, reason = conv.twist_to_velocity(tw)
    assert v is None and 'non-finite' in reason


# ---------------------------------------------------------------------------- joy_player

def test_joy_script_parsing_and_errors():
    sc = script_from_dict({'amplitudes': {'a': 0.5}, 'default_buttons': ['lb'],
                           'segments': [{'duration': 1.0, 'axes': {'ly': 'a'}},
                                        {'duration': 0.5, 'axes': {'lx': '-a'}, 'buttons': ['rb']},
                                        {'duration': 0.5, 'release_defaults': True}]})
    assert sc.total == 2.0
    s0, s1, s2 = sc.sample(0.2), sc.sample(1.2), sc.sample(1.7)
    assert s0.axes[1] == 0.5 and s0.buttons[4] == 1 and s0.axes[2] == 1.0  # trigger at rest
    assert s1.axes[0] == -0.5 and s1.buttons[5] == 1 and s1.buttons[4] == 1
    assert s2.buttons[4] == 0 and sc.sample(2.0) is None
    for bad, field in [({'segments': []}, 'segments'),
                       ({'segments': [{'duration': -1}]}, 'segments[0].duration'),
                       ({'segments': [{'duration': 1, 'axes': {'zz': 0.1}}]}, 'segments[0].axes.zz'),
                       ({'segments': [{'duration': 1, 'axes': {'lx': 1.5}}]}, 'segments[0].axes.lx'),
                       ({'segments': [{'duration': 1, 'axes': {'lx': 'nope'}}]}, 'segments[0].axes.lx')]:
        with pytest.raises(ConfigError, match=field.replace('[', r'\[').replace(']', r'\]')):
            script_from_dict(bad)


def test_pilot_session_script_is_valid_and_about_two_minutes():
    from teleop_node.joy_script import load_script
    sc = load_script(str(REPO_ROOT / 'ros_ws' / 'config' / 'pilot_session.yaml'))
    assert 100.0 <= sc.total <= 130.0
    assert all(s.buttons[4] == 1 for s in sc.segments[:-1])  # dead-man held until the end
    assert sc.segments[-1].buttons[4] == 0


def test_joy_player_follows_sim_time(graph, tmp_path: Path):
    ctx, ex, _, pilot = graph
    script = tmp_path / 's.yaml'
    script.write_text('default_buttons: [lb]\nsegments:\n'
                      '  - {duration: 0.5, axes: {ly: 0.5}}\n'
                      '  - {duration: 0.5, axes: {ly: -0.5}}\n')
    player = JoyPlayer(context=ctx, parameter_overrides=[
        Parameter('script', value=str(script)), Parameter('use_sim_time', value=True),
        Parameter('rate_hz', value=100.0), Parameter('on_end', value='exit')])
    ex.add_node(player)
    got: list[tuple[float, float, int]] = []
    pilot.create_subscription(Joy, '/joy', lambda m: got.append(
        (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.axes[1], m.buttons[4])), QOS_CONTROL)
    t = [10.0]

    def advance():
        t[0] += 0.01
        c = Clock()
        c.clock = conv.seconds_to_time(t[0])
        pilot.clock.publish(c)
        return player.done.done()

    try:
        assert spin_until(ex, advance, 30.0)
        assert spin_until(ex, lambda: got and got[-1][2] == 0, 5.0)
        t0 = got[0][0]
        for stamp, ly, lb in got[:-1]:
            if stamp - t0 < 0.49:
                assert ly == 0.5 and lb == 1
            elif 0.51 < stamp - t0 < 0.99:
                assert ly == -0.5
        assert got[-1][1] == 0.0 and got[-1][2] == 0  # neutral, dead-man released at the end
        assert 0.95 <= got[-1][0] - t0 <= 1.1  # timing in sim time
    finally:
        ex.remove_node(player)
        player.destroy_node()


# ---------------------------------------------------------------------------- keyboard logic

def test_keyboard_key_state_momentary_hold_and_taps():
    from teleop_node.keyboard import KeyState, apply_key, joy_values
    kw = dict(level=0.8, step=0.25, hold_s=0.5, tap_s=0.1)
    s = apply_key(KeyState(), ' ', 0.0, **kw)
    s = apply_key(s, 'w', 0.0, **kw)
    s, axes, buttons = joy_values(s, 0.1)
    assert axes[1] == 0.8 and buttons[4] == 1 and buttons[5] == 0 and axes[2] == 1.0
    s, axes, _ = joy_values(s, 0.6)  # momentary: released after hold_s
    assert axes[1] == 0.0
    s = apply_key(s, 'j', 1.0, **kw)  # roll key: RB + left stick
    s, axes, buttons = joy_values(s, 1.1)
    assert buttons[5] == 1 and axes[0] == 0.8
    s = apply_key(s, '2', 2.0, **kw)  # tap X
    s, _, buttons = joy_values(s, 2.05)
    assert buttons[2] == 1
    s, _, buttons = joy_values(s, 2.2)
    assert buttons[2] == 0
    s = apply_key(s, 'h', 3.0, **kw)  # hold mode: increments stay
    for _ in range(5):
        s = apply_key(s, 'r', 3.0, **kw)
    s, axes, _ = joy_values(s, 100.0)
    assert axes[4] == 1.0  # clipped at full stick
    s = apply_key(s, 'x', 100.0, **kw)
    s, axes, _ = joy_values(s, 100.0)
    assert axes[4] == 0.0
    assert apply_key(s, '\x03', 0.0, **kw).quit
