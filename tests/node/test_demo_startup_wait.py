"""ct_demo's wait before it starts sim_node (issue 14): every link of the tick chain has its
publisher and its subscriber and the graph has settled; sim_node is then told to wait for
every /sim/state subscriber there is plus the recorder's.

The graph here is a stand-in node in this process (its own rclpy context, so its own
participant) with the chain's endpoints; ct_demo's progress node is the real one.
"""
from __future__ import annotations

import os
import time

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.node

from helpers import private_context  # noqa: E402


def _scenario():
    from cable_transport_tools.scenario import load_scenario

    return load_scenario('B_pilot')


def test_sim_node_waits_for_a_late_chain_subscriber_and_a_settled_graph():
    from rclpy.node import Node
    from std_msgs.msg import Empty

    from cable_transport_tools.demo import _chain_inputs, _chain_outputs, _Progress

    sc = _scenario()
    outs, ins = _chain_outputs(sc), _chain_inputs(sc)
    assert '/uav7/anchor_reference' in outs and '/uav7/anchor_reference' in ins
    late = '/uav3/anchor_reference'   # uav_controller_3's subscription, discovered late
    progress = _Progress(dict(os.environ))
    try:
        with private_context() as ctx:
            node = Node('chain_stand_in', context=ctx)
            keep = [node.create_publisher(Empty, t, 10) for t in outs]
            keep += [node.create_subscription(Empty, t, lambda _m: None, 10) for t in ins if t != late]
            t0 = time.monotonic()
            missing = progress.wait_for_chain(outs, ins, 0.5, 3.0)
            assert missing == [f'a subscriber of {late}'], missing
            assert time.monotonic() - t0 >= 3.0
            keep.append(node.create_subscription(Empty, late, lambda _m: None, 10))
            t1 = time.monotonic()
            assert progress.wait_for_chain(outs, ins, 0.5, 30.0) == []
            assert time.monotonic() - t1 >= 0.5   # the settle after the last change
            assert progress.count_subscribers('/sim/state') == 1
            node.destroy_node()
    finally:
        progress.close()


def test_sim_node_is_told_the_state_subscriber_count():
    from cable_transport_tools.demo import _with_state_subscribers
    from cable_transport_tools.scenario import node_commands

    argv = dict(node_commands(_scenario()))['sim_node']
    out = _with_state_subscribers(argv, 3)
    entries = [a for a in out if a.startswith('startup_subscribers:=')]
    assert entries == ['startup_subscribers:=["/sim/state_true","/sim/state:3"]'], out
    assert len(out) == len(argv)
    # never lowered below what the scenario asks; added where the scenario has none
    assert _with_state_subscribers(out, 1) == out
    assert _with_state_subscribers(['sim_node'], 2) == [
        'sim_node', '--ros-args', '-p', 'startup_subscribers:=["/sim/state:2"]']
