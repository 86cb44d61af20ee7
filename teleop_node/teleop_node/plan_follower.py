"""plan_follower: a paper-2 plan (``ct_plan``'s ``.plan.json``) as the graph's reference.

Publishes, on a timer of the node clock (run with ``use_sim_time:=true`` next to sim_node),
``/payload/reference`` (the plan's object trajectory: pose, twist, acceleration) and
``/formation/planned`` (PlannedFormation: phi, phidot, phiddot of (34) and the cable azimuths)
at ``rate_hz``; both stamped with the sim time they are for and ``tick`` = round(stamp *
``control_rate_hz``), like teleop_node. Core: :class:`cable_transport.hetero.execute.PlanFollower`
(phi is a C2 spline through the plan's samples; after the plan's end the last pose is held).
A plan file that does not load is one line naming the field and exit 2.
"""

from __future__ import annotations

from typing import Optional

from cable_transport_msgs.msg import PayloadReference, PlannedFormation
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from cable_transport.errors import ConfigError
from cable_transport.hetero.execute import PlanFollower, load_plan_file
from cable_transport_ros.cli import ParamDoc, answer_help
from cable_transport_ros.fastio import fast_publisher
from cable_transport_ros.cdr import fast_class
from teleop_node import conversions as conv
from teleop_node.qos import QOS_REFERENCE
from teleop_node.runner import run

PARAMS = [
    ParamDoc('plan_file', '', 'path of the .plan.json written by ct_plan (required)', True),
    ParamDoc('rate_hz', 50.0, 'publication rate of the reference and the formation [Hz, node clock]', True),
    ParamDoc('control_rate_hz', 100.0, "the simulator's control rate [Hz]: tick = round(stamp * rate)", True),
    ParamDoc('frame_id', 'world', 'frame of the reference', True),
]


def formation_to_msg(f: PlanFollower, t: float, stamp, frame_id: str, tick: int):
    """PlannedFormation (light object) of the follower at t [s]."""
    s = f.formation(t)
    msg = fast_class(PlannedFormation)()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.tick = int(tick)
    msg.phi, msg.phidot, msg.phiddot = s.phi, s.phidot, s.phiddot
    msg.theta = [float(x) for x in f.theta]
    return msg


def reference_to_msg(f: PlanFollower, t: float, stamp, frame_id: str, tick: int):
    """PayloadReference (light object) of the plan's object trajectory at t [s]."""
    r = f.reference(t)
    msg = fast_class(PayloadReference)()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.tick = int(tick)
    msg.pose = conv.core_to_pose(r.p_W, r.R_WL)
    for vec, val in ((msg.twist.linear, r.v_W), (msg.twist.angular, r.omega_W),
                     (msg.accel.linear, r.a_W), (msg.accel.angular, r.omegadot_W)):
        vec.x, vec.y, vec.z = (float(v) for v in val)
    return msg


class PlanFollowerNode(Node):
    """See the module docstring."""

    def __init__(self, *, context=None, namespace: str = '', parameter_overrides=None) -> None:
        super().__init__('plan_follower', context=context, namespace=namespace,
                         parameter_overrides=parameter_overrides or [])
        for p in PARAMS:
            self.declare_parameter(p.name, p.default, ParameterDescriptor(description=p.description,
                                                                          read_only=p.read_only))
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        self.follower = load_plan_file(str(get('plan_file')))
        rate = float(get('rate_hz'))
        if not rate > 0.0:
            raise ConfigError('rate_hz', f'must be > 0, got {rate}')
        self.control_rate_hz = float(get('control_rate_hz'))
        self.frame_id = str(get('frame_id'))
        self._ref_pub = fast_publisher(self, PayloadReference, '/payload/reference', QOS_REFERENCE)
        self._form_pub = fast_publisher(self, PlannedFormation, '/formation/planned', QOS_REFERENCE)
        self._last_t: Optional[float] = None
        self.create_timer(1.0 / rate, self._on_tick)
        self.get_logger().info(f'following a {self.follower.duration:g} s plan at {rate:g} Hz')

    def _on_tick(self) -> None:
        t = self.get_clock().now().nanoseconds * 1e-9
        if self._last_t is not None and t <= self._last_t:
            return  # the clock did not advance
        self._last_t = t
        stamp = conv.seconds_to_time(t)
        tick = conv.sim_tick(t, self.control_rate_hz)
        self._ref_pub.publish(reference_to_msg(self.follower, t, stamp, self.frame_id, tick))
        self._form_pub.publish(formation_to_msg(self.follower, t, stamp, self.frame_id, tick))


def main(args: Optional[list[str]] = None) -> int:
    if answer_help('plan_follower', __doc__.split('\n\n')[0] + ' ' + __doc__.split('\n\n')[1], PARAMS, args):
        return 0
    return run(lambda: PlanFollowerNode(), 'plan_follower', args)


if __name__ == '__main__':
    raise SystemExit(main())
