"""The fast CDR codec and rclpy read each other's bytes exactly, for every message type of the
graph and a spread of standard ones (random values, fixed seeds). The bytes are compared through
both decoders, not byte for byte: rclpy's serialize_message returns a buffer of the
rmw's estimated size with uninitialised padding (see cable_transport_ros.cdr)."""
from __future__ import annotations

import math
import random
import zlib

import numpy as np
import pytest

pytest.importorskip('rclpy', reason='needs the ROS venv (make test)')

from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from cable_transport_ros.cdr import FastMessage, _parse, _ros_class, codec_for, fast_class  # noqa: E402

_INT_RANGES = {'int8': (-128, 127), 'uint8': (0, 255), 'int16': (-2**15, 2**15 - 1),
               'uint16': (0, 2**16 - 1), 'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1),
               'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1)}
_NP = {'int8': np.int8, 'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16,
       'int32': np.int32, 'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
       'float': np.float32, 'double': np.float64, 'boolean': np.bool_}


def _value(base: str, rng: random.Random):
    if base in _INT_RANGES:
        lo, hi = _INT_RANGES[base]
        return rng.choice([lo, hi, 0, rng.randint(lo, hi)])
    if base == 'double':
        return rng.choice([0.0, -1.5e300, rng.uniform(-1e3, 1e3), 5e-324])
    if base == 'float':
        return float(np.float32(rng.uniform(-1e3, 1e3)))
    if base == 'boolean':
        return rng.random() < 0.5
    if base in ('octet', 'byte'):
        return bytes([rng.randint(0, 255)])
    if base == 'string':
        return ''.join(rng.choice('abcxyz_/é') for _ in range(rng.randint(0, 9)))
    return _random_msg(_ros_class(base), rng)


def _random_msg(cls: type, rng: random.Random):
    msg = cls()
    for name, typ in cls.get_fields_and_field_types().items():
        kind, base, n = _parse(typ)
        if kind == 'one':
            setattr(msg, name, _value(base, rng))
            continue
        count = n if kind == 'array' else rng.choice([0, 1, 2, 3, 5])
        if '<' in typ and ',' in typ:  # bounded sequence
            count = min(count, int(typ.rsplit(',', 1)[1].rstrip('>').strip()))
        vals = [_value(base, rng) for _ in range(count)]
        if kind == 'array' and base in _NP:
            vals = np.array(vals, dtype=_NP[base])
        setattr(msg, name, vals)
    return msg


def _graph_types() -> list[type]:
    import cable_transport_msgs.msg as m
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CompressedImage, Imu, Joy, JointState
    from std_msgs.msg import ByteMultiArray, Empty, Header, UInt8MultiArray
    from visualization_msgs.msg import MarkerArray

    ours = [getattr(m, n) for n in dir(m) if not n.startswith('_') and hasattr(getattr(m, n), 'get_fields_and_field_types')]
    assert len(ours) == len(list((__import__("pathlib").Path(__file__).resolve().parents[2] / "cable_transport_msgs" / "msg").glob("*.msg")))
    return ours + [Time, Header, Clock, PoseStamped, TwistStamped, WrenchStamped, Joy, Imu,
                   JointState, CompressedImage, DiagnosticArray, MarkerArray, Empty, ByteMultiArray,
                   UInt8MultiArray]


@pytest.mark.parametrize('cls', _graph_types(), ids=lambda c: c.__name__)
def test_encode_equals_rclpy_and_decode_inverts_it(cls: type) -> None:
    codec = codec_for(cls)
    rng = random.Random(zlib.crc32(cls.__name__.encode()))
    for _ in range(40):
        msg = _random_msg(cls, rng)
        wire = serialize_message(msg)
        ours = codec.encode(msg)
        assert len(ours) <= len(wire) <= len(ours) + 8 * 8  # estimate >= exact
        assert deserialize_message(ours, cls) == msg
        obj = codec.decode(wire)
        assert isinstance(obj, FastMessage)
        assert obj == msg
        assert obj.finite() is True
        again = codec.encode(obj)
        assert again == ours  # our padding is zeros: deterministic
        assert obj.to_msg() == msg


def test_default_fast_objects_encode_like_default_messages() -> None:
    for cls in _graph_types():
        ours = codec_for(cls).encode(fast_class(cls)())
        assert deserialize_message(ours, cls) == cls(), cls.__name__
        assert len(ours) <= len(serialize_message(cls())), cls.__name__


def test_finite_flag_sees_nan_and_inf_anywhere() -> None:
    from cable_transport_msgs.msg import BodyState, SystemState

    msg = SystemState(uavs=[BodyState() for _ in range(3)], cable_tension=[1.0, 2.0, 3.0])
    codec = codec_for(SystemState)
    assert codec.decode(serialize_message(msg)).finite() is True
    for setter in (lambda s: setattr(s.uavs[2].twist.angular, 'z', math.nan),
                   lambda s: setattr(s.payload.pose.position, 'x', math.inf),
                   lambda s: setattr(s, 'cable_tension', [1.0, -math.inf, 0.0])):
        bad = SystemState(uavs=[BodyState() for _ in range(3)], cable_tension=[1.0, 2.0, 3.0])
        setter(bad)
        assert codec.decode(serialize_message(bad)).finite() is False


def test_truncated_data_is_a_value_error() -> None:
    from cable_transport_msgs.msg import BodyState, SystemState

    wire = serialize_message(SystemState(uavs=[BodyState() for _ in range(3)]))
    codec = codec_for(SystemState)
    for cut in (3, 20, len(wire) // 2, len(wire) - 9):
        with pytest.raises(ValueError, match='SystemState'):
            codec.decode(wire[:cut])
    # a string whose length runs past the end (even as the last field) is malformed
    from diagnostic_msgs.msg import KeyValue

    kv = serialize_message(KeyValue(key='a', value='bc'))
    with pytest.raises(ValueError, match='KeyValue'):
        codec_for(KeyValue).decode(kv[:-2])


def test_fast_class_constructor_matches_the_generated_one() -> None:
    from cable_transport_msgs.msg import AnchorReference
    from geometry_msgs.msg import Point

    Fast = fast_class(AnchorReference)
    a = Fast(uav_id=3, tension=2.5, position=fast_class(Point)(x=1.0, y=2.0, z=3.0))
    ref = AnchorReference(uav_id=3, tension=2.5, position=Point(x=1.0, y=2.0, z=3.0))
    assert a == ref
    assert deserialize_message(codec_for(AnchorReference).encode(a), AnchorReference) == ref
    b = Fast()
    assert b.uav_state.pose.orientation.w == 1.0  # defaults of the generated class
    with pytest.raises(TypeError):
        Fast(not_a_field=1)


def test_flat_double_sequences_encode_from_arrays() -> None:
    from cable_transport_msgs.msg import BodyState, SystemState

    rng = np.random.default_rng(3)
    rows = rng.normal(size=(4, 19))
    Fast = fast_class(SystemState)
    as_array = codec_for(SystemState).encode(Fast(uavs=rows, tick=7))
    msg = deserialize_message(as_array, SystemState)
    assert msg.tick == 7 and len(msg.uavs) == 4
    for row, b in zip(rows, msg.uavs):
        p, q, tl, ta, al, aa = (b.pose.position, b.pose.orientation, b.twist.linear,
                                b.twist.angular, b.accel.linear, b.accel.angular)
        assert list(row) == [p.x, p.y, p.z, q.x, q.y, q.z, q.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z,
                             al.x, al.y, al.z, aa.x, aa.y, aa.z]
    assert codec_for(SystemState).encode(Fast(uavs=np.zeros((0, 19)))) == \
        codec_for(SystemState).encode(Fast(uavs=[]))
    with pytest.raises(ValueError, match='uavs'):
        codec_for(SystemState).encode(Fast(uavs=np.zeros((2, 18))))
    assert BodyState  # the element type the rows stand for


def test_shapes_and_byte_inputs_are_checked() -> None:
    from cable_transport_msgs.msg import TensionVector
    from sensor_msgs.msg import CompressedImage
    from std_msgs.msg import ByteMultiArray

    Fast = fast_class(TensionVector)
    with pytest.raises(ValueError, match='cable_direction'):  # (3, 3) would send 3 of 9 values
        codec_for(TensionVector).encode(Fast(cable_direction=np.zeros((3, 3))))
    img = fast_class(CompressedImage)(format='png', data=b'\x01\x02\x03')
    assert list(deserialize_message(codec_for(CompressedImage).encode(img), CompressedImage).data) == [1, 2, 3]
    # a byte[] count running past the end of the data is malformed, not a huge list
    wire = bytearray(codec_for(ByteMultiArray).encode(ByteMultiArray(data=[b'a', b'b'])))
    n_at = len(wire) - 4 - 2  # exact length here: the count is just before the 2 bytes
    assert wire[n_at:n_at + 4] == (2).to_bytes(4, 'little')
    wire[n_at:n_at + 4] = (50_000_000).to_bytes(4, 'little')
    with pytest.raises(ValueError, match='ByteMultiArray'):
        codec_for(ByteMultiArray).decode(bytes(wire))
