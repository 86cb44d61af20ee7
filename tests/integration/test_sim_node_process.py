"""sim_node as its own process (console entry point): duration exit 0 with a final
diagnostics, clean SIGINT exit, non-zero exit on a bad parameter."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.integration

from helpers import REPO_ROOT, private_context, spin_until  # noqa: E402

SIM = str(Path(sys.prefix) / 'bin' / 'sim_node')
PARAMS = str(REPO_ROOT / 'ros_ws' / 'config' / 'sim.yaml')


def _listen(ctx):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node

    from sim_node.diagnostics import diagnostics_values
    from sim_node.qos import QOS_DIAGNOSTICS

    node = Node('sim_process_listener', context=ctx)
    got: list[dict] = []
    node.create_subscription(DiagnosticArray, '/sim/diagnostics',
                             lambda m: got.append(diagnostics_values(m)), QOS_DIAGNOSTICS)
    return node, got


def test_duration_reached_publishes_final_diagnostics_and_exits_0(ros_process):
    with private_context() as ctx:
        node, got = _listen(ctx)
        proc = ros_process([SIM, '--ros-args', '--params-file', PARAMS, '-p', 'duration_s:=0.2',
                            '-p', 'lockstep_timeout_s:=0.02', '-p', 'startup_timeout_s:=3.0'])
        try:
            assert spin_until(node, lambda: any(d.get('final') == 'True' for d in got)
                              or proc.poll() is not None, timeout=60.0), proc.describe()
            assert proc.wait(timeout=30) == 0, proc.describe()
            final = [d for d in got if d.get('final') == 'True']
            assert final, proc.describe()
            assert final[-1]['tick'] == '20' and float(final[-1]['sim_time_s']) == pytest.approx(0.2)
            assert int(final[-1]['lockstep_timeouts']) == 20   # nobody sent commands
            # alone, it says what it waits for (it used to wait 10 s, then 0.5 s per tick, silently)
            err = proc.stderr()
            assert 'tick 0 goes out once /sim/state has a subscriber' in err, err
            assert 'startup_timeout_s passed without a /sim/state subscriber, a /uav0/command ' \
                   'publisher' in err, err
            assert 'tick 0: no command from UAV 0, UAV 1, UAV 2, UAV 3, UAV 4, UAV 5, UAV 6, UAV 7 ' \
                   'within lockstep_timeout_s' in err, err
        finally:
            node.destroy_node()


def test_sigint_exits_cleanly(ros_process):
    with private_context() as ctx:
        node, got = _listen(ctx)
        proc = ros_process([SIM, '--ros-args', '-p', 'mode:=realtime'])
        try:
            assert spin_until(node, lambda: len(got) > 0, timeout=60.0), proc.describe()
            assert proc.stop() == 0, proc.describe()
        finally:
            node.destroy_node()


def test_bad_parameter_exits_non_zero_naming_it(ros_process):
    proc = ros_process([SIM, '--ros-args', '-p', 'physics_rate_hz:=1050.0'])
    try:
        rc = proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(proc.describe())
    assert rc == 2, proc.describe()
    assert 'physics_rate_hz' in proc.stderr()


def test_tick_0_waits_for_the_startup_subscribers(ros_process):
    """ct_demo makes tick 0 wait for the recorder (-p startup_subscribers:=[/sim/state_true]):
    a run's recording once began at tick 117, the recorder's discovery behind the simulator.
    Here, in real time (which otherwise starts at once), a late subscriber still gets tick 0."""
    import time

    from rclpy.node import Node

    from cable_transport_msgs.msg import SystemState
    from sim_node.qos import QOS_STATE

    proc = ros_process([SIM, '--ros-args', '-p', 'mode:=realtime', '-p', 'duration_s:=0.3',
                        '-p', 'startup_timeout_s:=60.0', '-p', 'startup_subscribers:=[/sim/state_true]'])
    time.sleep(2.0)   # without the parameter the 0.3 s run would be over by now
    assert proc.poll() is None, proc.describe()
    with private_context() as ctx:
        node = Node('late_recorder', context=ctx)
        ticks: list[int] = []
        node.create_subscription(SystemState, '/sim/state_true', lambda m: ticks.append(m.tick), QOS_STATE)
        try:
            assert spin_until(node, lambda: proc.poll() is not None and len(ticks) >= 30, 60.0), proc.describe()
        finally:
            node.destroy_node()
    assert ticks[0] == 0 and ticks == sorted(ticks), ticks[:5]
    assert proc.wait(timeout=10) == 0, proc.describe()
