"""A node started (or restarted by ct_demo's supervisor) in the middle of a run rejoins without
a jump (issue 14, SIGKILL + restart), in-process with a private rclpy Context.

- task_space_controller / anchor_reference: the first /sim/state arrives before the first
  payload reference (after a restart the reference's publisher is matched later); meanwhile
  the reference moves with the measured payload (pose and twist) for reference_timeout_s and
  then brakes like a stale one: a payload moving at 0.3 m/s is not pulled back to the pose of
  the first state;
- teleop_node: its initial pose comes from a /sim/state that passes the controllers' checks
  (a malformed state with a fine payload pose, e.g. injected by the fault suite's flood, is
  rejected and counted, not flown to).
"""
from __future__ import annotations

from typing import Any, Callable, Iterator

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from cable_transport.model import default_team  # noqa: E402
from cable_transport_msgs.msg import (AnchorReference, PayloadReference, SystemState,  # noqa: E402
                                      TaskSpaceCommand, TensionVector)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from cable_transport_ros.cdr import fast_class  # noqa: E402
from cable_transport_ros.fastio import fast_publisher  # noqa: E402
from controller_node import conversions as cv  # noqa: E402
from controller_node.anchor_reference_node import AnchorReferenceNode  # noqa: E402
from controller_node.common import QOS_CONTROL  # noqa: E402
from controller_node.task_space_node import TaskSpaceControllerNode  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402

pytestmark = pytest.mark.node

TEAM = default_team()
RATE = 100.0
V = np.array([0.3, 0.0, 0.0])  # [m/s] the payload's velocity when the node (re)starts
TIMEOUT = 0.5                   # [s] reference_timeout_s (the default)


def moving_state(tick: int) -> Any:
    """The default team translating rigidly at V, at tick ``tick`` (t = tick / RATE)."""
    t = tick / RATE
    shift = V * t
    msg = fast_class(SystemState)(header=cv.Header(frame_id='world', stamp=cv.s_to_stamp(t)), tick=tick,
                                  source=SystemState.MEASURED)
    msg.payload = cv.body_to_msg(TEAM.initial.p_W + shift, TEAM.initial.R_WL)
    msg.payload.twist.linear.x = float(V[0])
    msg.uavs = [cv.body_to_msg(a + shift, np.eye(3)) for a in TEAM.initial_anchors_W()]
    for u in msg.uavs:
        u.twist.linear.x = float(V[0])
    msg.cable_tension = [3.0] * TEAM.m
    msg.cable_taut = [True] * TEAM.m
    msg.cable_residual = [0.0] * TEAM.m
    return msg


class Graph:
    def __init__(self, ctx: Any) -> None:
        self.ctx = ctx
        self.ex = SingleThreadedExecutor(context=ctx)
        self.node = rclpy.create_node('rejoin_test', context=ctx)
        self.ex.add_node(self.node)
        self.nodes = [self.node]

    def add(self, node: Any) -> Any:
        self.ex.add_node(node)
        self.nodes.append(node)
        return node

    def listen(self, topic: str, cls: type) -> list:
        box: list = []
        self.node.create_subscription(cls, topic, box.append, QOS_CONTROL)
        return box

    def pub(self, topic: str, cls: type) -> Any:
        return fast_publisher(self.node, cls, topic, QOS_CONTROL)

    def until(self, pred: Callable[[], bool], timeout: float = 10.0) -> bool:
        return spin_until(self.ex, pred, timeout)

    def close(self) -> None:
        for n in self.nodes:
            self.ex.remove_node(n)
            n.destroy_node()
        self.ex.shutdown()


@pytest.fixture
def g() -> Iterator[Graph]:
    with private_context() as ctx:
        graph = Graph(ctx)
        try:
            yield graph
        finally:
            graph.close()


def _connected(g: Graph, pubs: list, topics_in: list[str]) -> None:
    assert g.until(lambda: all(p.get_subscription_count() > 0 for p in pubs)
                   and all(g.node.count_publishers(t) > 0 for t in topics_in)), 'graph did not connect'
    g.until(lambda: False, 0.2)  # the other side sees the match too (bounded spin)


def test_task_space_started_mid_motion_follows_the_measured_twist_until_a_reference(g: Graph):
    g.add(TaskSpaceControllerNode(context=g.ctx, parameter_overrides=[
        Parameter('control_rate_hz', value=RATE), Parameter('reference_timeout_s', value=TIMEOUT)]))
    out = g.listen('/task_space/command', TaskSpaceCommand)
    ps = g.pub('/sim/state', SystemState)
    _connected(g, [ps], ['/task_space/command'])
    k0 = 400  # restarted at 4 s, the payload moving at 0.3 m/s
    ticks = [k0, k0 + 10, k0 + 30, k0 + 50 + 60, k0 + 50 + 200]
    for k in ticks:
        ps.publish(moving_state(k))
    assert g.until(lambda: len(out) >= len(ticks))
    err = {c.tick: (np.array(c.pose_error[:3]), np.array(c.twist_error[:3])) for c in out}
    for k in ticks[:3]:  # within reference_timeout_s: the reference moves with the payload
        assert np.allclose(err[k][0], 0.0, atol=1e-9) and np.allclose(err[k][1], 0.0, atol=1e-9), (k, err[k])
    # then it brakes at 0.5 m/s^2 (like a stale reference): 0.6 s into the braking ...
    tau = 0.6
    assert err[ticks[3]][1][0] == pytest.approx(-0.5 * tau, abs=1e-9)  # v_d - v = (0.3 - 0.3) - 0.3
    assert err[ticks[3]][0][0] == pytest.approx(-0.5 * 0.5 * tau * tau, abs=1e-9)
    # ... and holds where it stopped (0.3^2 / (2 * 0.5) = 9 cm past the end of the coasting)
    t_end = (ticks[4] - k0) / RATE
    assert err[ticks[4]][0][0] == pytest.approx(TIMEOUT * 0.3 + 0.09 - 0.3 * t_end, abs=1e-9)


def _anchor_inputs(k: int) -> tuple[Any, Any]:
    st = moving_state(k)
    tv = fast_class(TensionVector)(header=cv.Header(frame_id='world', stamp=cv.s_to_stamp(k / RATE)), tick=k)
    tv.tension = [3.0] * TEAM.m
    tv.tension_baseline = [3.0] * TEAM.m
    tv.t_min, tv.t_max = [0.5] * TEAM.m, [10.0] * TEAM.m
    tv.solver = 'fast'
    n = cv.measured_cable_geometry(TEAM, st).n_W
    tv.cable_direction = [float(x) for x in n.reshape(-1)]
    return st, tv


def test_anchor_reference_started_mid_motion_moves_the_anchors_with_the_payload(g: Graph):
    g.add(AnchorReferenceNode(context=g.ctx, parameter_overrides=[
        Parameter('control_rate_hz', value=RATE), Parameter('reference_timeout_s', value=TIMEOUT)]))
    out = g.listen('/uav3/anchor_reference', AnchorReference)
    ps, pt = g.pub('/sim/state', SystemState), g.pub('/tensions', TensionVector)
    _connected(g, [ps, pt], ['/uav3/anchor_reference'])
    k0 = 400
    for k in (k0, k0 + 20):
        st, tv = _anchor_inputs(k)
        ps.publish(st)
        pt.publish(tv)
    assert g.until(lambda: len(out) >= 2)
    a_meas = {k: np.array(TEAM.initial_anchors_W()[3]) + V * k / RATE for k in (k0, k0 + 20)}
    for ref in out:
        p = np.array([ref.position.x, ref.position.y, ref.position.z])
        v = np.array([ref.velocity.x, ref.velocity.y, ref.velocity.z])
        assert np.allclose(p, a_meas[ref.tick], atol=1e-9), ref.tick  # where the UAV is
        assert np.allclose(v, V, atol=1e-9), ref.tick                 # and going with it


# ------------------------------------------------------------------------------------------- teleop
def _teleop_state(kind: str, k: int) -> SystemState:
    """A /sim/state of 2 UAVs at tick k: 'valid', or malformed with a fine payload pose."""
    st = SystemState()
    st.header.frame_id = 'world'
    st.header.stamp.sec, st.header.stamp.nanosec = k // 100, (k % 100) * 10_000_000
    st.tick = k
    st.source = SystemState.MEASURED
    st.payload.pose.position.x, st.payload.pose.position.z = (0.0, 1.0) if kind != 'valid' else (0.4, 0.6)
    st.payload.pose.orientation.w = 1.0
    st.uavs = [type(st.payload)() for _ in range(2)]
    for u in st.uavs:
        u.pose.orientation.w = 1.0
    st.cable_tension = [2.0, 2.0]
    st.cable_taut = [True, True]
    if kind == 'wrong_size':
        st.uavs = st.uavs[:1]
    elif kind == 'empty_arrays':
        st.uavs, st.cable_tension, st.cable_taut = [], [], []
    elif kind == 'unknown_enum':
        st.source = 7
    elif kind == 'stamp_future':
        st.header.stamp.sec += 1_000_000
    elif kind == 'tick_future':
        st.tick = k + 1000
    elif kind == 'negative_value':
        st.cable_tension = [-5.0, 2.0]
    elif kind == 'wrong_frame':
        st.header.frame_id = 'map'
    elif kind == 'nan_uav':
        st.uavs[1].twist.linear.y = float('nan')
    return st


MALFORMED = ['wrong_size', 'empty_arrays', 'unknown_enum', 'stamp_future', 'tick_future', 'negative_value',
             'wrong_frame', 'nan_uav']


def test_teleop_takes_its_initial_pose_from_a_valid_state_only(g: Graph):
    from teleop_node.teleop_node import TeleopNode

    node = g.add(TeleopNode(context=g.ctx, parameter_overrides=[
        Parameter('initial_pose_from_state', value=True), Parameter('control_rate_hz', value=RATE)]))
    refs = g.listen('/payload/reference', PayloadReference)
    ps = g.node.create_publisher(SystemState, '/sim/state', QOS_CONTROL)
    assert g.until(lambda: ps.get_subscription_count() > 0)
    g.until(lambda: False, 0.2)
    for j, kind in enumerate(MALFORMED):
        ps.publish(_teleop_state(kind, 300 + j))
    assert g.until(lambda: node.rejected['state'] == len(MALFORMED)), node.rejected
    assert not refs  # none of them started the reference
    assert g.until(lambda: (ps.publish(_teleop_state('valid', 400)), bool(refs))[1])
    p = refs[0].pose.position
    assert (p.x, p.y, p.z) == pytest.approx((0.4, 0.0, 0.6))
