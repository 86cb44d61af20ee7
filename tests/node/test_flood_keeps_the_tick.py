"""A flood of malformed messages on a controller's input costs counters, not the tick (issue 14,
fault class 1, flood): the valid message of a tick must still be in the subscription's queue
when a node that fell behind (CPU-starved: here, simply not spinning) reads it, after a burst
of another publisher's garbage of 10x the control rate for 0.3 s.

In-process (private rclpy Context). The burst is published while the node is not spinning,
then the node spins once: with the old depth of 10 the valid state of tick k was evicted by
the newest 10 garbage samples and the node never answered tick k.
"""
from __future__ import annotations

from typing import Any, Iterator

import pytest

rclpy = pytest.importorskip('rclpy')

from cable_transport_msgs.msg import SystemState, TaskSpaceCommand  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from cable_transport_ros.fastio import fast_publisher  # noqa: E402
from cable_transport_ros.qos import LOCKSTEP_QUEUE_DEPTH  # noqa: E402
from controller_node.common import QOS_CONTROL  # noqa: E402
from controller_node.task_space_node import TaskSpaceControllerNode  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402
from test_rejoin_after_restart import RATE, moving_state  # noqa: E402

pytestmark = pytest.mark.node

BURST = 330  # 1.1 kHz (flood + ticks) for 0.3 s


@pytest.fixture
def ctx() -> Iterator[Any]:
    with private_context() as c:
        yield c


def _garbage(k: int) -> Any:
    msg = moving_state(k)
    msg.header.frame_id = 'map'  # malformed: another frame (rejected as 'frame')
    return msg


def test_valid_state_survives_a_burst_of_garbage_while_the_node_is_behind(ctx: Any):
    ex = SingleThreadedExecutor(context=ctx)
    node = TaskSpaceControllerNode(context=ctx, parameter_overrides=[Parameter('control_rate_hz', value=RATE)])
    test = rclpy.create_node('flood_test', context=ctx)
    out: list = []
    test.create_subscription(TaskSpaceCommand, '/task_space/command', out.append, QOS_CONTROL)
    pub = fast_publisher(test, SystemState, '/sim/state', QOS_CONTROL)  # the injector's QoS (depth 10)
    ex.add_node(node)
    ex.add_node(test)
    try:
        assert node.get_parameter('queue_depth').value == LOCKSTEP_QUEUE_DEPTH
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0 and test.count_publishers('/task_space/command') > 0, 10.0)
        spin_until(ex, lambda: False, 0.2)
        pub.publish(moving_state(500))        # the tick's valid state ...
        for j in range(BURST):                # ... then the flood, before the node reads
            pub.publish(_garbage(500))
        assert spin_until(ex, lambda: node.health.counters.rejected_invalid >= BURST and out, 10.0), \
            (node.health.counters.rejected_invalid, len(out))
        assert [c.tick for c in out] == [500]
        assert node.health.counters.rejected_invalid == BURST  # every garbage sample counted, none lost
    finally:
        for n in (node, test):
            ex.remove_node(n)
            n.destroy_node()
        ex.shutdown()
