"""Fault injector: a second node on the graph's domain that publishes malformed messages.

Run as a process next to a graph (``run_scenario(..., extra_processes=[("inject", argv)])``):

    python tests/faults/_inject.py --topics /sim/state,/tensions --mode tick --seed 1

``--mode tick``: on every tick k (from /sim/applied_commands), one malformed message per topic, carrying tick k
(so that a node whose bookkeeping trusts a message before validating it is tricked into taking
it for tick k's). ``--mode flood``: the same at ``--flood-hz`` from a wall timer (10x the
control rate by default), ticks taken from the newest state seen, from the first one on (before
it, stamp 0 / tick 0 would make some variants well-formed messages of tick 0). Each message cycles through
the classes of :data:`CLASSES` that apply to its type. At exit (SIGINT) a JSON line
``{"sent": {topic: n}}`` goes to stdout (the test reads it from the log).
"""
from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from typing import Any, Callable

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cable_transport_msgs.msg import (AnchorReference, InternalMotion, PayloadReference,
                                      SystemState, TaskSpaceCommand, TensionVector, UavCommand,
                                      UavCommandArray)
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Joy

NAN, INF = math.nan, math.inf
M = 8  # UAVs of the default team (scenario B)
INJECTED = 12345.0  # cable_residual of an injected state

# the classes of malformed input the suite injects (issue 14, class 1)
CLASSES = ('nan', 'inf', 'zero_quaternion', 'wrong_size', 'empty_arrays', 'unknown_id',
           'unknown_enum', 'stamp_future', 'stamp_past', 'negative_value', 'huge_value',
           'wrong_frame', 'tick_future')

QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                 durability=DurabilityPolicy.VOLATILE)
# the strongest offer matches every subscriber: reliable for the best-effort and reliable
# ones, transient local for the latched /internal_motion (a volatile offer reached nobody)
QOS_LATCHED = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _stamp(msg: Any, t: float, frame: str = 'world') -> None:
    msg.header.stamp.sec = int(math.floor(t))
    msg.header.stamp.nanosec = int((t - math.floor(t)) * 1e9)
    msg.header.frame_id = frame


def _quat(q: Any, x: float, y: float, z: float, w: float) -> None:
    q.x, q.y, q.z, q.w = x, y, z, w


def _body(b: Any, z: float = 1.0) -> None:
    b.pose.position.z = z
    _quat(b.pose.orientation, 0.0, 0.0, 0.0, 1.0)


def _state(kind: str, tick: int, t: float) -> SystemState | None:
    from cable_transport_msgs.msg import BodyState

    s = SystemState()
    s.tick, s.source = tick, SystemState.MEASURED
    _stamp(s, t)
    _body(s.payload)
    s.uavs = [BodyState() for _ in range(M)]
    for i, u in enumerate(s.uavs):
        _body(u, 2.0)
        u.pose.position.x = math.cos(i)
        u.pose.position.y = math.sin(i)
    s.cable_tension = [2.0] * M
    s.cable_taut = [True] * M
    s.cable_residual = [INJECTED] * M  # how the injector knows its own states
    if kind == 'nan':
        s.payload.pose.position.x = NAN
    elif kind == 'inf':
        s.uavs[3].twist.linear.y = INF
    elif kind == 'zero_quaternion':
        _quat(s.payload.pose.orientation, 0.0, 0.0, 0.0, 0.0)
    elif kind == 'wrong_size':
        s.uavs = s.uavs[:3]
    elif kind == 'empty_arrays':
        s.uavs, s.cable_tension, s.cable_taut, s.cable_residual = [], [], [], []
    elif kind == 'unknown_enum':
        s.source = 7
    elif kind == 'stamp_future':
        _stamp(s, t + 1e6)
    elif kind == 'stamp_past':
        _stamp(s, max(0.0, t - 1e6))
        s.header.stamp.sec = 0
    elif kind == 'negative_value':
        s.cable_tension = [-5.0] * M
    elif kind == 'huge_value':
        s.cable_tension = [1e12] * M
    elif kind == 'wrong_frame':
        _stamp(s, t, 'map')
    elif kind == 'tick_future':
        s.tick = tick + 1000
    elif kind != 'valid':
        return None
    return s


def _reference(kind: str, tick: int, t: float) -> PayloadReference | None:
    r = PayloadReference()
    r.tick = tick
    _stamp(r, t)
    r.pose.position.z = 1.0
    _quat(r.pose.orientation, 0.0, 0.0, 0.0, 1.0)
    if kind == 'nan':
        r.pose.position.x = NAN
    elif kind == 'inf':
        r.accel.angular.z = INF
    elif kind == 'zero_quaternion':
        _quat(r.pose.orientation, 0.0, 0.0, 0.0, 0.0)
    elif kind == 'stamp_future':
        _stamp(r, t + 1e6)
    elif kind == 'stamp_past':
        _stamp(r, 0.0)
    elif kind == 'wrong_frame':
        _stamp(r, t, 'map')
    elif kind == 'huge_value':  # a reference a thousand km away
        r.pose.position.x = 1e6
    elif kind != 'valid':
        return None
    return r


def _task_space(kind: str, tick: int, t: float) -> TaskSpaceCommand | None:
    c = TaskSpaceCommand()
    c.tick = tick
    _stamp(c, t)
    c.wrench.force.z = 20.0
    _quat(c.payload_orientation, 0.0, 0.0, 0.0, 1.0)
    c.cable_direction = [0.0, 0.0, 1.0] * M
    if kind == 'nan':
        c.wrench.force.x = NAN
    elif kind == 'inf':
        c.pose_error[2] = INF
    elif kind == 'zero_quaternion':
        _quat(c.payload_orientation, 0.0, 0.0, 0.0, 0.0)
    elif kind == 'wrong_size':
        c.cable_direction = [0.0, 0.0, 1.0] * 3
    elif kind == 'empty_arrays':
        c.cable_direction = []
    elif kind == 'stamp_future':
        _stamp(c, t + 1e6)
    elif kind == 'stamp_past':
        _stamp(c, 0.0)
    elif kind == 'wrong_frame':
        _stamp(c, t, 'map')
    elif kind == 'huge_value':
        c.wrench.force.z = 1e12
    elif kind == 'negative_value':  # zero cable directions: not unit vectors
        c.cable_direction = [0.0] * (3 * M)
    elif kind == 'tick_future':
        c.tick = tick + 1000
    elif kind != 'valid':
        return None
    return c


def _tensions(kind: str, tick: int, t: float) -> TensionVector | None:
    v = TensionVector()
    v.tick = tick
    _stamp(v, t)
    v.tension = [2.0] * M
    v.tension_baseline = [2.0] * M
    v.t_min, v.t_max = [0.5] * M, [20.0] * M
    v.solver = 'fast'
    v.cable_direction = [0.0, 0.0, 1.0] * M
    if kind == 'nan':
        v.tension[0] = NAN
    elif kind == 'inf':
        v.wrench_residual = INF
    elif kind == 'wrong_size':
        v.tension = [2.0] * 3
    elif kind == 'empty_arrays':
        v.tension, v.tension_baseline, v.cable_direction = [], [], []
    elif kind == 'unknown_enum':
        v.status = 9
    elif kind == 'stamp_future':
        _stamp(v, t + 1e6)
    elif kind == 'stamp_past':
        _stamp(v, 0.0)
    elif kind == 'negative_value':
        v.tension = [-50.0] * M
    elif kind == 'huge_value':
        v.tension = [1e9] * M
    elif kind == 'wrong_frame':
        _stamp(v, t, 'map')
    elif kind == 'zero_quaternion':  # zero cable directions
        v.cable_direction = [0.0] * (3 * M)
    elif kind == 'tick_future':
        v.tick = tick + 1000
    elif kind != 'valid':
        return None
    return v


def _anchor(uav: int) -> Callable[[str, int, float], AnchorReference | None]:
    def make(kind: str, tick: int, t: float) -> AnchorReference | None:
        a = AnchorReference()
        a.tick, a.uav_id = tick, uav
        _stamp(a, t)
        a.position.z = 2.0
        a.cable_direction.z = 1.0
        a.cable_direction_measured.z = 1.0
        a.tension = a.tension_measured = 2.0
        _body(a.uav_state, 2.0)
        if kind == 'nan':
            a.position.x = NAN
        elif kind == 'inf':
            a.acceleration.z = INF
        elif kind == 'zero_quaternion':
            _quat(a.uav_state.pose.orientation, 0.0, 0.0, 0.0, 0.0)
        elif kind == 'unknown_id':
            a.uav_id = 99
        elif kind == 'unknown_enum':
            a.tension_status = 9
        elif kind == 'stamp_future':
            _stamp(a, t + 1e6)
        elif kind == 'stamp_past':
            _stamp(a, 0.0)
        elif kind == 'negative_value':
            a.tension = -50.0
        elif kind == 'huge_value':
            a.tension = 1e9
        elif kind == 'wrong_frame':
            _stamp(a, t, 'map')
        elif kind == 'wrong_size':  # a zero cable direction
            a.cable_direction.z = 0.0
        elif kind == 'tick_future':
            a.tick = tick + 1000
        elif kind != 'valid':
            return None
        return a
    return make


def _command(uav: int) -> Callable[[str, int, float], UavCommand | None]:
    def make(kind: str, tick: int, t: float) -> UavCommand | None:
        c = UavCommand()
        c.tick, c.uav_id, c.mode, c.thrust = tick, uav, UavCommand.ATTITUDE, 5.0
        _stamp(c, t)
        _quat(c.attitude, 0.0, 0.0, 0.0, 1.0)
        if kind == 'nan':
            c.thrust = NAN
        elif kind == 'inf':
            c.torque.x = -INF
        elif kind == 'zero_quaternion':
            _quat(c.attitude, 0.0, 0.0, 0.0, 0.0)
        elif kind == 'unknown_id':
            c.uav_id = 99
        elif kind == 'wrong_size':  # the command of another UAV on this UAV's topic
            c.uav_id = (uav + 1) % M
        elif kind == 'unknown_enum':
            c.mode = 7
        elif kind == 'stamp_future':
            _stamp(c, t + 1e6)
        elif kind == 'stamp_past':
            _stamp(c, 0.0)
        elif kind == 'negative_value':
            c.thrust = -50.0
        elif kind == 'huge_value':
            c.thrust = 1e9
        elif kind == 'wrong_frame':
            _stamp(c, t, 'map')
        elif kind == 'tick_future':
            c.tick = tick + 1000
        elif kind != 'valid':
            return None
        return c
    return make


def _joy(kind: str, tick: int, t: float) -> Joy | None:
    j = Joy()
    _stamp(j, t, '')
    j.axes = [0.0] * 8
    j.buttons = [0] * 11  # the default mapping's pad (teleop.yaml joy.n_buttons)
    if kind == 'nan':
        j.axes[1] = NAN
    elif kind == 'inf':
        j.axes[0] = INF
    elif kind == 'wrong_size':
        j.axes = [0.5]
    elif kind == 'empty_arrays':
        j.axes, j.buttons = [], []
    elif kind == 'huge_value':
        j.axes = [1e9] * 8
    elif kind == 'unknown_enum':  # a button value that is neither 0 nor 1
        j.buttons[4] = 7
    elif kind != 'valid':
        return None
    return j


def _twist(kind: str, tick: int, t: float) -> Twist | None:
    w = Twist()
    if kind == 'nan':
        w.linear.x = NAN
    elif kind == 'inf':
        w.angular.z = INF
    elif kind == 'huge_value':
        w.linear.y = 1e9
    elif kind != 'valid':
        return None
    return w


def _internal_motion(kind: str, tick: int, t: float) -> InternalMotion | None:
    im = InternalMotion()
    _stamp(im, t)
    if kind == 'nan':
        im.alpha = NAN
    elif kind == 'inf':
        im.alpha = INF
    elif kind == 'unknown_enum':
        im.mode = 9
    elif kind == 'huge_value':
        im.alpha = 1e9
    elif kind != 'valid':
        return None
    return im


def makers() -> dict[str, tuple[type, Callable[[str, int, float], Any], QoSProfile]]:
    out: dict[str, tuple[type, Callable[[str, int, float], Any], QoSProfile]] = {
        '/joy': (Joy, _joy, QOS),
        '/teleop/cmd_vel': (Twist, _twist, QOS),
        '/payload/reference': (PayloadReference, _reference, QOS),
        '/internal_motion': (InternalMotion, _internal_motion, QOS_LATCHED),
        '/sim/state': (SystemState, _state, QOS),
        '/task_space/command': (TaskSpaceCommand, _task_space, QOS),
        '/tensions': (TensionVector, _tensions, QOS),
    }
    for i in range(M):
        out[f'/uav{i}/anchor_reference'] = (AnchorReference, _anchor(i), QOS)
        out[f'/uav{i}/command'] = (UavCommand, _command(i), QOS)
    return out


class Injector(Node):
    def __init__(self, topics: list[str], mode: str, flood_hz: float, seed: int,
                 kinds: list[str] | None = None, rate_hz: float = 100.0) -> None:
        super().__init__(f'fault_injector_{seed}')
        table = makers()
        unknown = [t for t in topics if t not in table]
        if unknown:
            raise SystemExit(f'_inject: unknown topic(s) {unknown}; known: {sorted(table)}')
        self.targets = []
        for topic in topics:
            typ, make, qos = table[topic]
            variants = [k for k in (kinds or CLASSES) if make(k, 0, 1.0) is not None]
            if not variants:
                raise SystemExit(f'_inject: none of {kinds} applies to {topic}')
            self.targets.append((topic, self.create_publisher(typ, topic, qos), make, variants))
        self.sent = {t: 0 for t in topics}
        self.by_class: dict[str, int] = {}
        self.tick, self.t, self.n = 0, 0.0, seed
        # the tick from /sim/applied_commands (tick k-1 goes out with state k), not /sim/state:
        # sim_node's start waits for 2 /sim/state subscribers and would count this one
        self.rate_hz = rate_hz
        self.create_subscription(UavCommandArray, '/sim/applied_commands', self._on_applied, QOS)
        if mode == 'flood':
            self.create_timer(1.0 / flood_hz, self._inject)
        self.mode = mode

    def _on_applied(self, msg: UavCommandArray) -> None:
        tick = int(msg.tick) + 1
        if tick <= self.tick:
            return
        self.tick, self.t = tick, tick / self.rate_hz
        if self.mode == 'tick':
            self._inject()

    def _inject(self) -> None:
        if self.tick == 0:
            # no tick seen yet (the flood's timer runs from the start): at t = 0 a 'stamp_past'
            # message (stamp 0, tick 0) is a well-formed message of tick 0, not garbage; in the
            # /sim/state flood the controllers took one as their first state before sim_node's
            # tick 0 (the formation from its UAV positions: 4 cables slack from tick 4, 550 mm)
            return
        self.n += 1
        for j, (topic, pub, make, variants) in enumerate(self.targets):
            kind = variants[(self.n + j) % len(variants)]
            pub.publish(make(kind, self.tick, self.t))
            self.sent[topic] += 1
            self.by_class[kind] = self.by_class.get(kind, 0) + 1


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('--topics', required=True, help='comma-separated topics')
    ap.add_argument('--mode', choices=('tick', 'flood'), default='tick')
    ap.add_argument('--flood-hz', type=float, default=1000.0)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--rate-hz', type=float, default=100.0, help="the simulator's tick rate [Hz]")
    ap.add_argument('--kinds', default='', help="comma-separated classes (default: all); 'valid' "
                    'publishes well-formed messages: a second publisher, not garbage')
    a = ap.parse_args()
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = Injector([t for t in a.topics.split(',') if t], a.mode, a.flood_hz, a.seed,
                    [k for k in a.kinds.split(',') if k] or None, a.rate_hz)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    ex = rclpy.executors.SingleThreadedExecutor()
    ex.add_node(node)
    while not stop:
        ex.spin_once(timeout_sec=0.1)
    print(json.dumps({'sent': node.sent, 'by_class': node.by_class}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
