"""Recording files without a graph: schemas, the MCAP sink, repair of truncated files,
run metadata. Messages are serialized with rclpy (the bytes a raw subscription hands over)
and read back with two independent decoders (mcap-ros2-support, rosbags)."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'integration'))
from _smoke_common import make_state  # noqa: E402

from cable_transport_tools import mcap_io, schemas  # noqa: E402
from cable_transport_tools.recorder import McapSink, load_metadata  # noqa: E402
from cable_transport_tools.repair import repair  # noqa: E402

pytestmark = pytest.mark.node

TYPES = [
    'cable_transport_msgs/msg/SystemState', 'cable_transport_msgs/msg/TensionVector',
    'cable_transport_msgs/msg/AnchorReferenceArray', 'cable_transport_msgs/msg/InternalMotion',
    'cable_transport_msgs/msg/UavCommand', 'cable_transport_msgs/msg/TaskSpaceCommand',
    'std_msgs/msg/String', 'sensor_msgs/msg/Joy', 'geometry_msgs/msg/WrenchStamped',
    'visualization_msgs/msg/MarkerArray', 'diagnostic_msgs/msg/DiagnosticArray',
    'rosgraph_msgs/msg/Clock', 'rcl_interfaces/msg/Log', 'rcl_interfaces/msg/ParameterEvent',
]


def _serialize(msg: object) -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def test_definition_layout_matches_rosbag2() -> None:
    text = schemas.message_definition('cable_transport_msgs/msg/SystemState')
    root = (Path(sys.prefix) / 'share/cable_transport_msgs/msg/SystemState.msg').read_text()
    assert text.startswith(root)
    blocks = text.split('=' * 80 + '\n')
    headers = [b.split('\n', 1)[0] for b in blocks[1:]]
    assert headers == [f'MSG: {t}' for t in [
        'builtin_interfaces/msg/Time', 'cable_transport_msgs/msg/BodyState',
        'geometry_msgs/msg/Accel', 'geometry_msgs/msg/Point', 'geometry_msgs/msg/Pose',
        'geometry_msgs/msg/Quaternion', 'geometry_msgs/msg/Twist', 'geometry_msgs/msg/Vector3',
        'geometry_msgs/msg/Wrench', 'std_msgs/msg/Header']]
    assert all(b.endswith('\n') for b in blocks[:-1])


@pytest.mark.parametrize('type_name', TYPES)
def test_definitions_parse_with_rosbags_and_fallback_agrees(type_name, monkeypatch) -> None:
    from rosbags.typesys import get_types_from_msg

    types = get_types_from_msg(schemas.message_definition(type_name), type_name)
    assert type_name in types
    assert set(schemas.dependencies(type_name)) <= set(types)
    # the .msg-parsing fallback (no type description JSON) finds the same dependencies
    real = schemas._find_interface_file
    monkeypatch.setattr(schemas, '_find_interface_file',
                        lambda t, suffix: None if suffix == '.json' else real(t, suffix))
    assert sorted(schemas.dependencies(type_name)) == sorted(
        t for t in types if t != type_name)


def test_unknown_type_is_a_schema_error() -> None:
    with pytest.raises(schemas.SchemaError, match='no .msg file'):
        schemas.message_definition('no_such_pkg/msg/Nothing')
    with pytest.raises(schemas.SchemaError, match='malformed'):
        schemas.message_definition('justaname')


def _write_states(path: Path, n: int, **sink_kwargs) -> McapSink:
    from std_msgs.msg import String

    sink = McapSink(path, **sink_kwargs)
    sink.add_metadata('scenario', {'name': 'unit', 'team': {'m': 8}})
    ch = sink.add_channel('/sim/state', 'cable_transport_msgs/msg/SystemState')
    ch2 = sink.add_channel('/chatter', 'std_msgs/msg/String')
    state = make_state()
    for k in range(n):
        state.tick = k
        sink.write('/sim/state', ch, _serialize(state), log_time=1_000 + k, publish_time=k)
        sink.write('/chatter', ch2, _serialize(String(data=f'm{k}')), 1_000 + k, k)
        if k % 10 == 9:
            sink.flush()
    return sink


def test_sink_file_decodes_with_both_readers(tmp_path) -> None:
    from rosbags.highlevel import AnyReader

    path = tmp_path / 'a.mcap'
    sink = _write_states(path, 25)
    sink.close()
    sink.close()  # idempotent
    got = list(mcap_io.read_messages(path, '/sim/state'))
    assert [m.tick for _, _, m in got] == list(range(25))
    assert got[3][1] == 1_003
    assert got[-1][2].uavs[7].accel.angular.y == 1e300 / 8
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == '/sim/state']
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
        assert conns[0].msgtype == 'cable_transport_msgs/msg/SystemState'
    assert [m.tick for m in msgs] == list(range(25))
    assert msgs[-1].uavs[2].twist.angular.z == -math.e * 2
    assert mcap_io.summarize(path)['/chatter'].message_count == 25
    assert mcap_io.read_metadata(path) == {'scenario': {'name': 'unit', 'team': {'m': 8}}}


def test_repair_recovers_every_flushed_message_at_any_truncation(tmp_path) -> None:
    full = tmp_path / 'full.mcap'
    sink = _write_states(full, 50)  # flushed (chunk finished) every 10 messages
    sink.flush()
    data_unfinished = full.read_bytes()   # what a SIGKILL now would leave
    sink.close()
    data = full.read_bytes()
    # complete file: everything, marked complete
    rep = repair(full, tmp_path / 'r0.mcap')
    assert rep.was_complete and rep.messages == {'/sim/state': 50, '/chatter': 50}
    # killed before finish(): all 50 flushed messages survive
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data_unfinished)
    rep = repair(cut, tmp_path / 'r1.mcap')
    assert not rep.was_complete and rep.messages['/sim/state'] == 50
    assert mcap_io.read_metadata(tmp_path / 'r1.mcap')['scenario']['team'] == {'m': 8}
    # truncation at arbitrary offsets: a prefix of the ticks, valid output file
    previous = -1
    for frac in (0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95):
        cut.write_bytes(data_unfinished[:int(len(data_unfinished) * frac)])
        out = tmp_path / f'r_{frac}.mcap'
        rep = repair(cut, out)
        ticks = [m.tick for _, _, m in mcap_io.read_messages(out, '/sim/state')]
        assert ticks == list(range(len(ticks)))
        assert len(ticks) % 10 == 0 and len(ticks) >= previous  # whole chunks only
        previous = len(ticks)
    assert previous >= 40
    assert len(data) > len(data_unfinished)


def test_repair_rejects_non_mcap_and_same_file(tmp_path) -> None:
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all')
    with pytest.raises(ValueError, match='not an MCAP'):
        repair(junk, tmp_path / 'out.mcap')
    assert not (tmp_path / 'out.mcap').exists()
    with pytest.raises(ValueError, match='differ'):
        repair(junk, junk)


def test_repair_cli_default_output_and_in_place(tmp_path, capsys) -> None:
    from cable_transport_tools.repair import main

    sink = _write_states(tmp_path / 'live.mcap', 20)
    sink.flush()
    path = tmp_path / 'run.mcap'   # what a SIGKILL would leave
    path.write_bytes((tmp_path / 'live.mcap').read_bytes())
    sink.close()
    assert main([str(path)]) == 0
    assert 'input truncated' in capsys.readouterr().out
    assert mcap_io.summarize(tmp_path / 'run.repaired.mcap')['/sim/state'].message_count == 20
    assert main(['--in-place', str(path)]) == 0
    assert mcap_io.summarize(path)['/chatter'].message_count == 20
    assert main([str(tmp_path / 'missing.mcap')]) == 2


def test_metadata_sources_merge(tmp_path) -> None:
    f = tmp_path / 'm.yaml'
    f.write_text('scenario: {name: a, wind: [1.0, 0.0, 0.0]}\noperator: bob\n')
    got = load_metadata(json.dumps({'scenario': {'name': 'b'}, 'seed': 3}), str(f))
    assert got == {'scenario': {'name': 'b', 'wind': [1.0, 0.0, 0.0]},
                   'run': {'operator': 'bob', 'seed': 3}}
    assert load_metadata() == {}
    with pytest.raises(ValueError, match='mapping'):
        load_metadata('[1, 2]')
    with pytest.raises(ValueError, match='JSON'):
        load_metadata('{nope')


def test_metadata_values_round_trip_losslessly() -> None:
    values = {'s': 'x', 'quoted': '"1"', 'n': 1, 'f': 0.1, 'l': [1, 'a'], 'd': {'k': None}}
    assert mcap_io.decode_metadata(mcap_io.encode_metadata(values)) == values
    assert mcap_io.decode_metadata({'raw': 'plain text'}) == {'raw': 'plain text'}


def test_report_of_a_run_without_controller_output(tmp_path) -> None:
    """A run whose controllers never published (e.g. sim_node crashed at start-up) still gets
    a summary: the figures it cannot compute are None, not a reshape error."""
    from cable_transport_tools.report import report

    path = tmp_path / 'empty.mcap'
    _write_states(path, 5).close()
    s = report(path, figures=False)
    assert s['tension_min_N'] is None and s['max_pos_err_m'] is None
    assert s['latency_ms'] == {'median': None, 'p99': None}
    assert (tmp_path / 'empty.summary.json').is_file()
