"""The compiled CDR decoder (cdr_decode) returns what mcap-ros2-support's own decoder returns,
message by message: on a recording another writer made (every type a run records there) and on
messages built to hit the corner cases (empty and fixed arrays, strings, bytes, bools, odd
alignments after a string, big-endian payloads, empty messages); a cut payload is an error, not
a wrong value."""
from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory as ReferenceFactory
from mcap_ros2.decoder import McapROS2DecodeError
from mcap_ros2.writer import Writer

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _run_files import write_run  # noqa: E402

from cable_transport_tools import schemas  # noqa: E402
from cable_transport_tools.cdr_decode import DecoderFactory, compile_decoder  # noqa: E402

pytestmark = pytest.mark.node


def _plain(v):
    """Comparable form: class name and fields, Python types kept (bool is not int), NaN == NaN."""
    if hasattr(type(v), '__slots__') and hasattr(type(v), '_type'):
        return (type(v).__name__, {k: _plain(getattr(v, k)) for k in type(v).__slots__})
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, float) and math.isnan(v):
        return 'nan'
    return (type(v).__name__, v)


def _same_as_reference(path: Path) -> dict[str, int]:
    ref, fast = ReferenceFactory(), DecoderFactory()
    seen: dict[str, int] = {}
    with open(path, 'rb') as f:
        for schema, ch, m in make_reader(f).iter_messages():
            a = ref.decoder_for(ch.message_encoding, schema)(m.data)
            b = fast.decoder_for(ch.message_encoding, schema)(m.data)
            assert _plain(a) == _plain(b), ch.topic
            assert type(b)._type == type(a)._type
            seen[schema.name] = seen.get(schema.name, 0) + 1
    return seen


def test_a_recorded_run_decodes_as_the_reference(tmp_path) -> None:
    path = write_run(tmp_path / 'run.mcap', ticks=30, bad_references=True, markers=True)
    seen = _same_as_reference(path)
    assert set(seen) == {'cable_transport_msgs/msg/SystemState', 'cable_transport_msgs/msg/PayloadReference',
                         'cable_transport_msgs/msg/AnchorReferenceArray',
                         'cable_transport_msgs/msg/TensionVector', 'cable_transport_msgs/msg/UavCommandArray',
                         'visualization_msgs/msg/MarkerArray', 'rosgraph_msgs/msg/Clock'}


def test_corner_cases_decode_as_the_reference(tmp_path) -> None:
    path = tmp_path / 'corner.mcap'
    with open(path, 'wb') as f:
        w = Writer(f)

        def reg(t: str):
            return w.register_msgdef(t, schemas.message_definition(t))
        joy, log, img, diag, empty, marker = (reg(t) for t in (
            'sensor_msgs/msg/Joy', 'rcl_interfaces/msg/Log', 'sensor_msgs/msg/Image',
            'diagnostic_msgs/msg/DiagnosticArray', 'std_msgs/msg/Empty', 'visualization_msgs/msg/Marker'))
        for k in range(3):
            hdr = {'stamp': {'sec': k, 'nanosec': 7 * k}, 'frame_id': 'x' * k}  # odd string lengths
            w.write_message('/joy', joy, {'header': hdr, 'axes': [0.5, -1.0][:k], 'buttons': [1, 0, 3][:k]})
            w.write_message('/rosout', log, {'stamp': hdr['stamp'], 'level': 20 + k, 'name': 'n' * k,
                                             'msg': 'é' * k, 'file': 'f.py', 'function': 'g', 'line': 12 + k})
            w.write_message('/img', img, {'header': hdr, 'height': 1, 'width': k, 'encoding': 'mono8',
                                          'is_bigendian': k, 'step': k, 'data': bytes(range(k))})
            w.write_message('/diag', diag, {'header': hdr, 'status': [
                {'level': 1, 'name': 'a' * j, 'message': 'ok', 'hardware_id': '',
                 'values': [{'key': 'k', 'value': str(j)}] * j} for j in range(k)]})
            w.write_message('/empty', empty, {})
            w.write_message('/marker', marker, {
                'header': hdr, 'ns': 'n' * k, 'id': -k, 'type': 4, 'action': 0,
                'pose': {'orientation': {'w': 1.0}}, 'scale': {'x': 0.1},
                'color': {'r': 0.25, 'a': 1.0}, 'lifetime': {'sec': k}, 'frame_locked': bool(k % 2),
                'points': [{'x': float(j)} for j in range(k)],
                'colors': [{'g': 0.5}] * k, 'texture_resource': '', 'texture': {},
                'uv_coordinates': [], 'text': 't' * k, 'mesh_resource': '',
                'mesh_file': {'filename': '', 'data': b'\x00' * k}, 'mesh_use_embedded_materials': True})
        w.finish()
    seen = _same_as_reference(path)
    assert all(n == 3 for n in seen.values()) and len(seen) == 6


def test_big_endian_and_cut_payloads() -> None:
    text = schemas.message_definition('builtin_interfaces/msg/Time')
    dec = compile_decoder('builtin_interfaces/msg/Time', text)
    le = b'\x00\x01\x00\x00' + struct.pack('<iI', -3, 9)
    be = b'\x00\x00\x00\x00' + struct.pack('>iI', -3, 9)
    ref = ReferenceFactory().decoder_for('cdr', Schema(id=1, name='builtin_interfaces/msg/Time',
                                                       encoding='ros2msg', data=text.encode()))
    assert _plain(dec(le)) == _plain(ref(le)) and _plain(dec(be)) == _plain(ref(be))
    assert (dec(le).sec, dec(le).nanosec) == (ref(le).sec, 9)
    with pytest.raises(McapROS2DecodeError):
        dec(le[:9])
    with pytest.raises(McapROS2DecodeError):
        compile_decoder('pkg/msg/Nope', 'foo_msgs/Bar b\n')  # a type the text does not define


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none', 'unindexed'])
def test_file_order_reading_is_the_mcap_readers(tmp_path, compression) -> None:
    """mcap_io.read_records(..., log_time_order=False) reads chunks itself (skipping those
    without a wanted channel): the same messages in the same order as the mcap reader."""
    import io

    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    from cable_transport_tools.mcap_io import read_records

    path = tmp_path / f'{compression}.mcap'
    kind = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}.get(compression, CompressionType.NONE)
    with open(path, 'wb') as f:
        w = Writer(f if compression != 'unindexed' else io.BytesIO(), chunk_size=2048, compression=kind)
        if compression == 'unindexed':  # no chunks, no chunk index: the mcap reader's path
            w._writer = McapWriter(f, use_chunking=False)
            w._writer.start(profile='ros2', library='test')
        state = w.register_msgdef('rosgraph_msgs/msg/Clock', schemas.message_definition('rosgraph_msgs/msg/Clock'))
        joy = w.register_msgdef('sensor_msgs/msg/Joy', schemas.message_definition('sensor_msgs/msg/Joy'))
        for k in range(400):
            w.write_message('/clock', state, {'clock': {'sec': k, 'nanosec': 3}}, log_time=10 * k, publish_time=k)
            if k % 3 == 0:
                w.write_message('/joy', joy, {'header': {'frame_id': 'j' * (k % 5)}, 'axes': [0.1] * (k % 4)},
                                log_time=10 * k + 5, publish_time=k)
        w.finish()
    with open(path, 'rb') as f:
        ref = [(ch.topic, m.log_time, m.publish_time, _plain(d)) for _s, ch, m, d in make_reader(
            f, decoder_factories=[ReferenceFactory()]).iter_decoded_messages(
                topics=['/joy'], log_time_order=False)]
    got = [(t, lt, pt, _plain(d)) for t, lt, pt, d in read_records(path, ['/joy'], log_time_order=False)]
    assert len(ref) == 134 and got == ref
    both = list(read_records(path, None, log_time_order=False))
    assert len(both) == 534 and sorted(x[1] for x in both) == [x[1] for x in read_records(path)]
