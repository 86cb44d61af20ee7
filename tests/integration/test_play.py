"""ct_play as a process against subscribers in this process (real FastDDS, this session's
domain): replayed states and markers keep the original inter-message timing at rate 1,
--remap/--topics/--clock select and rename, --rate 0 delivers everything, fast. The
recording is written by mcap_ros2.writer, not by our recorder."""
from __future__ import annotations

import statistics
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'node'))

from _run_files import write_run  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402

pytestmark = pytest.mark.integration

PLAY = [sys.executable, '-m', 'cable_transport_tools.play']


class _Box(list):
    """(receive time [s], message) per topic; decoded lazily (raw subscriptions keep this
    process quick, so the times are the middleware's, not our executor's)."""

    def __init__(self, cls: type) -> None:
        super().__init__()
        self.cls = cls

    def add(self, data: bytes, info: dict) -> None:
        self.append((info['received_timestamp'] * 1e-9, data))

    def messages(self) -> list[tuple[float, object]]:
        from rclpy.serialization import deserialize_message

        return [(t, deserialize_message(d, self.cls)) for t, d in self]


def _listen(ctx, topics: dict[str, type]):
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    node = Node('play_listener', context=ctx)
    got = {t: _Box(cls) for t, cls in topics.items()}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    for topic, cls in topics.items():
        node.create_subscription(cls, topic, got[topic].add, qos, raw=True)
    return node, got


def _gaps(times: list[float]) -> list[float]:
    return [b - a for a, b in zip(times, times[1:])]


def test_rate_1_keeps_the_original_timing_remaps_and_plays_the_clock(ros_process, tmp_path) -> None:
    from cable_transport_msgs.msg import SystemState
    from rosgraph_msgs.msg import Clock
    from visualization_msgs.msg import MarkerArray

    ticks = 200   # 2 s of recording: states every 10 ms, markers every 100 ms
    path = write_run(tmp_path / 'run.mcap', ticks=ticks, rtf=1.0, markers=True)
    with private_context() as ctx:
        node, got = _listen(ctx, {'/sim/state': SystemState, '/replay/state_true': SystemState,
                                  '/clock': Clock, '/sim/markers': MarkerArray})
        try:
            proc = ros_process(PLAY + [str(path), '--topics', '/sim/state', '/sim/state_true',
                                       '/sim/markers', '--clock', '--wait-subscribers', '-q',
                                       '--remap', '/sim/state_true:=/replay/state_true'])
            assert spin_until(node, lambda: len(got['/sim/state']) >= ticks and
                              len(got['/replay/state_true']) >= ticks and
                              len(got['/sim/markers']) >= ticks // 10 and
                              len(got['/clock']) >= ticks or proc.poll() is not None,
                              timeout=60.0), proc.describe()
            spin_until(node, lambda: proc.poll() is not None, 10.0)
            assert proc.wait(timeout=10) == 0, proc.describe()
            spin_until(node, lambda: len(got['/clock']) >= ticks, 5.0)   # take what is queued
        finally:
            node.destroy_node()
    states = got['/sim/state'].messages()
    assert [m.tick for _, m in states] == list(range(ticks)), proc.describe()   # all, in order
    assert [m.tick for _, m in got['/replay/state_true'].messages()] == list(range(ticks))
    clocks = [m.clock.sec + 1e-9 * m.clock.nanosec for _, m in got['/clock'].messages()]
    # --clock plays it (at a load average of 9 one /clock of 200 was once lost: the reader
    # side had not matched the writer yet when playback began; volatile QoS keeps no history)
    assert len(clocks) >= ticks - 1 and clocks == sorted(clocks)
    assert not any(m.source != 1 for _, m in states)
    # inter-message timing: original 10 ms / 100 ms gaps, median error <= 2 ms at rate 1
    err = [abs(g - 0.010) for g in _gaps([t for t, _ in states])]
    assert statistics.median(err) <= 2e-3, statistics.median(err)
    marker_err = [abs(g - 0.100) for g in _gaps([t for t, _ in got['/sim/markers']])]
    assert statistics.median(err + marker_err) <= 2e-3, marker_err
    assert statistics.median(marker_err) <= 5e-3, marker_err   # 19 gaps only: noisier alone
    span = states[-1][0] - states[0][0]
    assert span == pytest.approx((ticks - 1) * 0.010, abs=0.1)
    assert 'played' in proc.stderr() and 'publish-time error median' in proc.stderr()


def test_rate_0_delivers_everything_faster_than_real_time(ros_process, tmp_path) -> None:
    from cable_transport_msgs.msg import SystemState

    ticks = 500   # 5 s of recording (rtf 1)
    path = write_run(tmp_path / 'run.mcap', ticks=ticks, rtf=1.0)
    with private_context() as ctx:
        node, got = _listen(ctx, {'/sim/state': SystemState})
        try:
            proc = ros_process(PLAY + [str(path), '--rate', '0', '--topics', '/sim/state',
                                       '--wait-subscribers', '-q'])
            assert spin_until(node, lambda: len(got['/sim/state']) >= ticks or proc.poll() is not None,
                              timeout=60.0), proc.describe()
            spin_until(node, lambda: proc.poll() is not None, 10.0)
            assert proc.wait(timeout=10) == 0, proc.describe()
            spin_until(node, lambda: len(got['/sim/state']) >= ticks, 10.0)  # take what is queued
        finally:
            node.destroy_node()
    states = got['/sim/state'].messages()
    assert [m.tick for _, m in states] == list(range(ticks)), proc.describe()
    assert states[-1][0] - states[0][0] < 2.5     # the recording spans 5 s


def test_loop_and_a_generated_clock_until_interrupted(ros_process, tmp_path) -> None:
    """A recording without /clock: --clock generates one from the log times (as ros2 bag play
    does); --loop plays it again until Ctrl-C, which ends the player cleanly."""
    from cable_transport_msgs.msg import SystemState
    from rosgraph_msgs.msg import Clock

    from _run_files import WALL0_NS

    ticks = 50   # 0.5 s of recording
    path = write_run(tmp_path / 'run.mcap', ticks=ticks, rtf=1.0, clock=False)
    with private_context() as ctx:
        node, got = _listen(ctx, {'/sim/state': SystemState, '/clock': Clock})
        try:
            proc = ros_process(PLAY + [str(path), '--topics', '/sim/state', '--clock', '--loop',
                                       '--clock-rate', '50', '--wait-subscribers', '-q'])
            assert spin_until(node, lambda: len(got['/sim/state']) >= 2 * ticks + 5
                              or proc.poll() is not None, timeout=60.0), proc.describe()
            assert proc.stop() == 0, proc.describe()
        finally:
            node.destroy_node()
    ticks_seen = [m.tick for _, m in got['/sim/state'].messages()]
    assert ticks_seen[:2 * ticks] == list(range(ticks)) * 2
    clocks = [m.clock.sec + 1e-9 * m.clock.nanosec for _, m in got['/clock'].messages()]
    assert len(clocks) >= 20   # ~50 Hz over > 1 s
    first, last = WALL0_NS * 1e-9, WALL0_NS * 1e-9 + (ticks - 1) * 0.01
    assert all(first - 1e-6 <= c <= last + 1e-6 for c in clocks)   # the recording's log times
    assert 'Traceback' not in proc.stderr()


def test_by_stamp_follows_the_live_clock(ros_process, tmp_path) -> None:
    """Re-fly: --by-stamp sends each message on the first live /clock after its header stamp,
    at the new run's pace (here a clock this test advances by hand, stopping in between)."""
    from cable_transport_msgs.msg import SystemState
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from cable_transport_tools.play import _time_msg

    path = write_run(tmp_path / 'run.mcap', ticks=50)   # stamps 0.00 .. 0.49 s
    with private_context() as ctx:
        node, got = _listen(ctx, {'/sim/state': SystemState})
        clock = node.create_publisher(Clock, '/clock', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE))
        try:
            proc = ros_process(PLAY + [str(path), '--topics', '/sim/state', '--by-stamp', '-q'])
            assert spin_until(node, lambda: clock.get_subscription_count() > 0 and
                              node.count_publishers('/sim/state') > 0, 30.0), proc.describe()
            spin_until(node, lambda: False, 0.5)
            # each message goes out on the first clock *after* its stamp
            for t, expected in ((0.0, 0), (0.105, 11), (0.2, 20), (0.5, 50)):
                clock.publish(Clock(clock=_time_msg(int(t * 1e9))))
                assert spin_until(node, lambda: len(got['/sim/state']) >= expected, 10.0), proc.describe()
                spin_until(node, lambda: False, 0.3)           # and no more than that
                assert len(got['/sim/state']) == expected, (t, len(got['/sim/state']))
            assert proc.wait(timeout=10) == 0, proc.describe()   # all played: it ends
        finally:
            node.destroy_node()
    assert [m.tick for _, m in got['/sim/state'].messages()] == list(range(50))
