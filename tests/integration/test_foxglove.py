"""ct_foxglove with a real WebSocket client (the ``websockets`` package): it connects with the
Foxglove subprotocol, reads the advertised channels (CDR, ros2msg schemas with their
dependencies appended as foxglove_bridge sends them), subscribes and decodes the CDR payloads
with the advertised schema (mcap-ros2-support's decoder: no installed message class) back to
what was published: live, from a real rclpy publisher on this session's domain, and as a
replay of a recording another writer made."""
from __future__ import annotations

import json
import re
import struct
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('foxglove')
websockets_sync = pytest.importorskip('websockets.sync.client')
pytestmark = pytest.mark.integration

from mcap.records import Schema  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from cable_transport_msgs.msg import TensionVector  # noqa: E402
from cable_transport_tools.schemas import SEPARATOR  # noqa: E402
from helpers import private_context  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'node'))
from _run_files import WALL0_NS, write_run  # noqa: E402

SUBPROTOCOL = 'foxglove.sdk.v1'
EXE = str(Path(sys.executable).parent / 'ct_foxglove')


def _port(proc, timeout: float = 30.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = re.search(r'ws://127\.0\.0\.1:(\d+)', proc.stdout())
        if m:
            return int(m.group(1))
        assert proc.poll() is None, proc.stdout() + proc.stderr()
        time.sleep(0.1)
    raise AssertionError('no port printed: ' + proc.stdout() + proc.stderr())


def _channel(ws, topic: str, timeout: float) -> dict:
    """Read JSON operations until ``topic`` is advertised; its channel."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
        if isinstance(msg, str):
            op = json.loads(msg)
            if op['op'] == 'advertise':
                for ch in op['channels']:
                    if ch['topic'] == topic:
                        return ch
    raise AssertionError(f'{topic} not advertised')


def _messages(ws, sub_id: int, n: int, timeout: float) -> list[tuple[int, bytes]]:
    """``n`` binary MessageData frames (opcode 1) of subscription ``sub_id``:
    (log time [ns], CDR payload)."""
    out: list[tuple[int, bytes]] = []
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        frame = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
        if isinstance(frame, bytes) and frame[0] == 0x01:
            sid, ts = struct.unpack_from('<IQ', frame, 1)
            if sid == sub_id:
                out.append((ts, frame[13:]))
    assert len(out) >= n, f'{len(out)} of {n} messages'
    return out


def _decoder(ch: dict):
    assert ch['encoding'] == 'cdr' and ch['schemaEncoding'] == 'ros2msg'
    schema = Schema(id=1, name=ch['schemaName'], encoding='ros2msg', data=ch['schema'].encode())
    return DecoderFactory().decoder_for('cdr', schema)


def _subscribe(ws, ch: dict, sub_id: int) -> None:
    ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': sub_id, 'channelId': ch['id']}]}))


def test_live_graph_topic_reaches_a_websocket_client(ros_process) -> None:
    with private_context() as ctx:
        import rclpy

        node = rclpy.create_node('fg_test_pub', context=ctx)
        pub = node.create_publisher(TensionVector, '/tensions', 10)
        tick = [0]

        def publish() -> None:
            m = TensionVector()
            m.header.frame_id = 'world'
            m.tick = tick[0]
            m.tension = [1.5 + i + 0.001 * tick[0] for i in range(4)]
            m.t_min, m.t_max = [0.5] * 4, [10.0] * 4
            m.solver = 'fast'
            pub.publish(m)
            tick[0] += 1
        node.create_timer(0.02, publish)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spinner = threading.Thread(target=ex.spin, daemon=True)
        spinner.start()
        try:
            proc = ros_process([EXE, '--port', '0', '--topics', '/tensions'])
            port = _port(proc)
            with websockets_sync.connect(f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL],
                                         open_timeout=20) as ws:
                info = json.loads(ws.recv(timeout=10))
                assert info['op'] == 'serverInfo' and 'cdr' in info['supportedEncodings']
                ch = _channel(ws, '/tensions', 30.0)
                assert ch['schemaName'] == 'cable_transport_msgs/msg/TensionVector'
                # the dependencies in the ros2msg convention (rosbag2 / foxglove_bridge)
                assert f'\n{SEPARATOR}\nMSG: std_msgs/msg/Header\n' in ch['schema']
                assert f'\n{SEPARATOR}\nMSG: builtin_interfaces/msg/Time\n' in ch['schema']
                _subscribe(ws, ch, 3)
                got = _messages(ws, 3, 5, 30.0)
        finally:
            ex.shutdown()
            spinner.join(timeout=5)
            node.destroy_node()
    decode = _decoder(ch)
    now = time.time_ns()
    ticks = []
    for ts, payload in got:
        m = decode(payload)
        ticks.append(m.tick)
        assert m.solver == 'fast' and m.header.frame_id == 'world'
        assert m.tension == pytest.approx([1.5 + i + 0.001 * m.tick for i in range(4)])
        assert list(m.t_max) == [10.0] * 4
        assert now - 60e9 < ts <= now  # receive time, system clock
    assert ticks == sorted(ticks) and len(set(ticks)) == len(ticks)
    assert proc.poll() is None  # still serving


def test_replay_of_a_recording_with_its_own_schemas(ros_process, tmp_path) -> None:
    run = write_run(tmp_path / 'run.mcap', ticks=300, rtf=1.0, markers=True)
    proc = ros_process([EXE, str(run), '--port', '0', '--topics', '/sim/markers', '/tensions'])
    port = _port(proc)
    with websockets_sync.connect(f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL],
                                 open_timeout=20) as ws:
        info = json.loads(ws.recv(timeout=10))
        assert 'time' in info['capabilities']
        markers = _channel(ws, '/sim/markers', 10.0)
        assert markers['schemaName'] == 'visualization_msgs/msg/MarkerArray'
        assert f'\n{SEPARATOR}\nMSG: visualization_msgs/msg/Marker\n' in markers['schema']
        _subscribe(ws, markers, 9)   # playback starts with the first subscription
        got = _messages(ws, 9, 30, 20.0)   # every marker message of the file (10 Hz for 3 s)
    decode = _decoder(markers)
    for k, (ts, payload) in enumerate(got):
        m = decode(payload)
        assert m.markers[0].ns == 'payload' and m.markers[0].scale.x == pytest.approx(0.6)
        assert m.markers[0].header.stamp.sec + 1e-9 * m.markers[0].header.stamp.nanosec == \
            pytest.approx(0.1 * k, abs=1e-9)
        assert ts == WALL0_NS + int(10 * k * 0.01 * 1e9) + 7000   # the recorded log time
    assert (got[-1][0] - got[0][0]) * 1e-9 == pytest.approx(2.9)
    assert proc.wait(timeout=20) == 0  # one pass, then it exits
    assert 'pass 1:' in proc.stdout()


def test_a_taken_port_is_one_line(tmp_path, capsys) -> None:
    import socket

    from cable_transport_tools.foxglove_view import main

    run = write_run(tmp_path / 'run.mcap', ticks=10)
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        assert main([str(run), '--port', str(s.getsockname()[1])]) == 1
    err = capsys.readouterr().err
    assert err.startswith('ct_foxglove: cannot serve on 127.0.0.1:') and 'in use' in err, err
    assert err.count('\n') == 1, err


@pytest.mark.parametrize('argv, expect', [
    (['{d}/nope.mcap'], 'no such file'),
    (['{run}', '--topics', '/nope'], "matches '/nope'"),
    (['{run}', '--rate', '0'], '--rate must be > 0'),
])
def test_bad_input_is_one_line(tmp_path, argv, expect, capsys) -> None:
    from cable_transport_tools.foxglove_view import main

    run = write_run(tmp_path / 'run.mcap', ticks=10)
    assert main([a.format(d=tmp_path, run=run) for a in argv] + ['--port', '0']) == 1
    err = capsys.readouterr().err
    assert err.startswith('ct_foxglove: ') and expect in err and err.count('\n') == 1, err
