"""QoS of the controllers' control-path subscriptions (docs/GRAPH_CONTRACT.md, "QoS").

Every per-tick input of a controller (``/sim/state``, ``/payload/reference``,
``/task_space/command``, ``/tensions``, ``/uav{i}/anchor_reference``) is RELIABLE, KEEP_LAST,
VOLATILE with the depth of the node's read-only ``queue_depth`` parameter.

Its default, :data:`LOCKSTEP_QUEUE_DEPTH`, is sized for a flood: in lockstep exactly one
valid message per tick is in flight on each of these topics, and a node that reads its queue
late (CPU-starved) must still find it there. A KEEP_LAST reader keeps the newest ``depth``
samples of all publishers together, so another publisher's garbage at 10x the control rate
(the fault suite's flood, 1 kHz at 100 Hz) evicts the valid sample once the node has not read
for depth / 1.1 kHz: 9 ms at the old depth 10, while a probe node on the flooded /sim/state of
a B run (load 14) went up to 87.5 ms without running and then drained 63 samples at once. Rejected messages cost only a counter
(``cable_transport_ros.validate``), but an evicted valid one costs the tick (a lockstep timeout).
A queue holds samples only while the node is behind: the cost of the depth is the memory of
the samples actually queued, not ``depth`` preallocated ones (a SystemState reader of 8 UAVs:
120-128 KB of RSS at depth 10 and 1000 alike, 2.3 MB with 1000 samples of 1572 bytes queued).

Real-time runs keep ``queue_depth:=1`` (ct_demo sets it): a consumer that is behind works on
the newest sample instead of a backlog of stale ones.
"""
from __future__ import annotations

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP_QUEUE_DEPTH = 1000  # [samples] 1.1 kHz of flood + ticks for 0.9 s of starvation
QUEUE_DEPTH_RANGE = (1, 1000)
QUEUE_DEPTH_DESCRIPTION = ('history depth of the control-path subscriptions (default sized for a '
                           '10x flood in lockstep; 1 = newest only, what ct_demo uses in real time)')


def control_subscription_qos(node: Node) -> QoSProfile:
    """QoS of ``node``'s control-path subscriptions: RELIABLE, KEEP_LAST ``queue_depth``
    (read-only parameter, declared here if the node has not declared it; default
    :data:`LOCKSTEP_QUEUE_DEPTH`), VOLATILE."""
    if not node.has_parameter('queue_depth'):
        lo, hi = QUEUE_DEPTH_RANGE
        node.declare_parameter('queue_depth', LOCKSTEP_QUEUE_DEPTH, ParameterDescriptor(
            name='queue_depth', read_only=True, description=QUEUE_DEPTH_DESCRIPTION,
            integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)]))
    depth = int(node.get_parameter('queue_depth').value)
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=depth, durability=DurabilityPolicy.VOLATILE)
