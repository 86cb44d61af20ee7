"""Issue 14: tick 0 reaches every subscriber of /sim/state, also one sim_node discovers late.

In lockstep a reliable, volatile /sim/state sample written before a reader matched is lost
to that reader: in 2 of 20 ct_demo runs of B (bench/bench_startup.py) tick 0 never reached
the task-space controller, no UAV command of tick 0 came and the tick timed out. Here sim_node
runs as its own process; this test process closes the loop (a driver answers every state with
hover commands) and, 0.3 s after it sees sim_node, adds a second /sim/state subscriber, the
controller whose discovery is behind. sim_node used to publish tick 0 the moment the loop was
closed, so that subscriber's first state was a later tick.
"""
from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.integration

from helpers import REPO_ROOT, private_context, spin_until  # noqa: E402

SIM = str(Path(sys.prefix) / 'bin' / 'sim_node')
PARAMS = str(REPO_ROOT / 'ros_ws' / 'config' / 'sim.yaml')
LATE_S = 0.3   # [s, wall] the late subscriber comes this long after this process saw sim_node


def _driver(ctx):
    from rclpy.node import Node

    from cable_transport.model import default_team
    from cable_transport.sim import hover_inputs, initial_state
    from cable_transport_msgs.msg import SystemState, UavCommand
    from sim_node import conversions as conv
    from sim_node.qos import QOS_CONTROL

    team = default_team()
    rows = conv.rows_from_inputs(hover_inputs(team, initial_state(team)))
    node = Node('late_sub_driver', context=ctx)
    pubs = [node.create_publisher(UavCommand, f'/uav{i}/command', QOS_CONTROL) for i in range(team.m)]
    first: list[int] = []

    def on_state(msg: SystemState) -> None:
        first.append(msg.tick)
        t = conv.seconds_from_stamp(msg.header.stamp)
        for i, pub in enumerate(pubs):
            pub.publish(conv.command_from_row(rows[i], i, msg.tick, t).to_msg())

    node.create_subscription(SystemState, '/sim/state', on_state, QOS_CONTROL)
    return node, first


def test_a_late_sim_state_subscriber_still_gets_tick_0(ros_process):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from cable_transport_msgs.msg import SystemState
    from sim_node.qos import QOS_CONTROL

    with private_context() as ctx:
        driver, driven = _driver(ctx)
        late = Node('late_sub_controller', context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(driver)
        ex.add_node(late)
        proc = ros_process([SIM, '--ros-args', '--params-file', PARAMS, '-p', 'mode:=lockstep',
                            '-p', 'duration_s:=0.5', '-p', 'lockstep_timeout_s:=5.0',
                            '-p', 'startup_timeout_s:=30.0'])
        try:
            assert spin_until(ex, lambda: driver.count_publishers('/sim/state') > 0
                              or proc.poll() is not None, 60.0), proc.describe()
            t_seen = time.monotonic()
            spin_until(ex, lambda: False, LATE_S)
            ticks: list[int] = []
            late.create_subscription(SystemState, '/sim/state', lambda m: ticks.append(m.tick),
                                     QOS_CONTROL)
            lag = time.monotonic() - t_seen
            assert spin_until(ex, lambda: proc.poll() is not None, 60.0), proc.describe()
            assert proc.wait(timeout=10) == 0, proc.describe()
        finally:
            ex.shutdown()
            late.destroy_node()
            driver.destroy_node()
    assert driven[0] == 0, driven[:5]
    assert ticks, proc.describe()
    assert ticks[0] == 0, f'the subscriber added {lag:.2f} s after sim_node appeared began at tick ' \
                          f'{ticks[0]} (driver: tick 0 after {len(driven)} states)'
    assert ticks == list(range(len(ticks))), ticks[:5]
    err = proc.stderr()
    # the start line names whom tick 0 went to: both subscribers, and it took no timeout
    start = re.search(r'tick 0 goes out now: /sim/state -> ([^;]*);', err)
    assert start and {'/late_sub_driver', '/late_sub_controller'} <= set(start.group(1).split(', ')), err
    assert 'no command from' not in err, err


def test_sim_node_alone_says_what_tick_0_waits_for(ros_process):
    """Started by hand before the controllers, sim_node says every few seconds what tick 0
    still waits for (it used to say it once at start and then only at startup_timeout_s)."""
    proc = ros_process([SIM, '--ros-args', '--params-file', PARAMS, '-p', 'mode:=lockstep',
                        '-p', 'duration_s:=0.01', '-p', 'startup_timeout_s:=4.5',
                        '-p', 'lockstep_timeout_s:=0.02'])
    assert proc.wait(timeout=60) == 0, proc.describe()
    err = proc.stderr()
    waits = re.findall(r'tick 0 still waits for (.*)', err)
    assert waits, err
    assert waits[0].startswith('a /sim/state subscriber, a /uav0/command publisher'), waits
