"""The publisher-count alarm (cable_transport_ros.publishers): two distinct publishing nodes
are crowded (ERROR); one node name behind two endpoints (a restart whose predecessor's
discovery lease has not run out) is only doubled. Real rclpy nodes, a private context."""
from __future__ import annotations

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.node

from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Empty  # noqa: E402

from cable_transport_ros.publishers import publisher_check  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402

TOPIC = '/uav3/command_check'


def test_distinct_nodes_are_crowded_and_one_name_twice_is_doubled() -> None:
    with private_context() as ctx:
        watcher = Node('watcher', context=ctx)
        first = Node('uav_controller', namespace='uav3', context=ctx)
        ghost = Node('uav_controller', namespace='uav3', context=ctx)  # same name: a restart
        other = Node('impostor', context=ctx)
        nodes = [watcher, first, ghost, other]
        try:
            first.create_publisher(Empty, TOPIC, 10)
            assert spin_until(watcher, lambda: watcher.count_publishers(TOPIC) == 1, 10.0)
            assert publisher_check(watcher, [TOPIC]) == ([], [])
            ghost.create_publisher(Empty, TOPIC, 10)
            assert spin_until(watcher, lambda: watcher.count_publishers(TOPIC) == 2, 10.0)
            assert publisher_check(watcher, [TOPIC]) == ([], [f'{TOPIC} (/uav3/uav_controller x 2)'])
            other.create_publisher(Empty, TOPIC, 10)
            assert spin_until(watcher, lambda: watcher.count_publishers(TOPIC) == 3, 10.0)
            assert publisher_check(watcher, [TOPIC, '/nobody']) == ([f'{TOPIC} (2)'], [])
        finally:
            for n in nodes:
                n.destroy_node()
