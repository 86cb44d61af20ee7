"""Fast CDR codecs for ROS 2 message types, and light message classes to go with them.

Why: turning a serialized message into rclpy's generated Python objects is where a Python node
graph spends much of its time. Measured here (``bench/bench_codec.py``, median): rclpy
deserializes one ``cable_transport_msgs/SystemState`` with 8 UAVs in about 240 us (430 us with
``ROS_PYTHON_CHECK_FIELDS=1``), because it calls the generated ``__init__`` (keyword checks,
property setters) of every nested message; the codec here decodes the same bytes in about
24 us and encodes them in 7 us (rclpy: 58 us). The bytes on the wire are unchanged:
a node publishes ``codec.encode(msg)`` with ``Publisher.publish(bytes)`` (rclpy then calls
``publish_raw``) and subscribes with ``raw=True``; every other ROS tool sees the standard type.

- :func:`codec_for(MsgClass)` -> :class:`MessageCodec` with ``encode(obj) -> bytes`` and
  ``decode(bytes) -> obj``. It is generated once per type from the type's own field table
  (``get_fields_and_field_types``), as straight-line Python with precompiled ``struct``
  formats, so it follows the message definitions without a hand-written layout.
- :func:`fast_class(MsgClass)` -> a ``__slots__`` class with the same field names, defaults
  and keyword constructor as the generated one (nested fields are fast classes too), and
  ``to_msg()`` to get the rclpy message. ``encode`` accepts either kind (duck typing); a
  sequence of a message made only of doubles (e.g. ``BodyState[]``, 19 doubles each) may
  also be given as an (n, 19) float array, in field order (no per-element objects at all).
- ``decode`` also records whether every floating-point value was finite (``obj.finite()``),
  so nodes can reject NaN/inf without a second pass. It is computed from sums of the values
  (as ``controller_node.conversions.is_finite_msg`` does), so finite values whose sum
  overflows count as non-finite too; it describes the object as decoded, not later edits.
- Bounded strings and sequences are encoded like unbounded ones; their bounds are not
  checked (no type of this project has any).

Wire format: XCDR1 little-endian (encapsulation ``00 01 00 00``), as rmw_fastrtps writes it for
ROS 2 types: primitives aligned to their size relative to the end of the 4-byte header,
strings as uint32 length (with the NUL) + bytes + NUL, sequences as uint32 count + elements
(no alignment padding for an empty sequence), fixed arrays without a count, nested messages
inline. Checked against ``rclpy.serialization`` on randomised messages of every graph type
(``tests/unit/test_cdr.py``): each side decodes the other's bytes to equal messages. Not byte
for byte: ``rclpy.serialization.serialize_message`` returns a buffer of rmw_fastrtps'
*estimated* size (it counts alignment for empty sequences too), so it can end in up to a few
uninitialised bytes, and its alignment padding is uninitialised; ours is exact and zeroed. Not supported (``TypeError`` naming the field): ``wstring``,
``wchar`` and ``char``.
"""
from __future__ import annotations

import importlib
import math
import struct
from typing import Any, Callable

import numpy as np

_ENCAPSULATION = b'\x00\x01\x00\x00'

# rosidl type name -> (struct code, size, numpy dtype or None)
_PRIMITIVES: dict[str, tuple[str, int, Any]] = {
    'boolean': ('?', 1, np.bool_), 'octet': ('c', 1, None), 'byte': ('c', 1, None),
    'uint8': ('B', 1, np.uint8), 'int8': ('b', 1, np.int8),
    'int16': ('h', 2, np.int16), 'uint16': ('H', 2, np.uint16),
    'int32': ('i', 4, np.int32), 'uint32': ('I', 4, np.uint32),
    'int64': ('q', 8, np.int64), 'uint64': ('Q', 8, np.uint64),
    'float': ('f', 4, np.float32), 'double': ('d', 8, np.float64),
}
_FLOAT_CODES = ('f', 'd')
_UNSUPPORTED = ('wstring', 'wchar', 'char')


def _parse(typ: str) -> tuple[str, str, int | None]:
    """'sequence<double, 5>' -> ('seq', 'double', None); 'double[3]' -> ('array', 'double', 3);
    'string<10>' -> ('one', 'string', None); 'pkg/Name' -> ('one', 'pkg/Name', None)."""
    if typ.startswith('sequence<'):
        inner = typ[len('sequence<'):-1].split(',')[0].strip()
        return 'seq', _strip_bound(inner), None
    if typ.endswith(']'):
        base, n = typ[:-1].split('[')
        return 'array', _strip_bound(base), int(n)
    return 'one', _strip_bound(typ), None


def _strip_bound(base: str) -> str:
    return base.split('<')[0] if base.startswith('string<') else base


def _ros_class(name: str) -> type:
    pkg, _, cls = name.partition('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), cls)


# ---------------------------------------------------------------------------------------------
# light message classes
# ---------------------------------------------------------------------------------------------
class FastMessage:
    """Base of the generated light message classes (see :func:`fast_class`)."""

    __slots__ = ('_finite',)
    _ros_class: type = type(None)
    _fields: tuple[str, ...] = ()

    def finite(self) -> bool | None:
        """Whether every float was finite when this object was decoded (None: not decoded)."""
        return getattr(self, '_finite', None)

    @classmethod
    def get_fields_and_field_types(cls) -> dict[str, str]:
        return cls._ros_class.get_fields_and_field_types()

    def to_msg(self) -> Any:
        """The equivalent rclpy message (via the wire format, so it is exact)."""
        from rclpy.serialization import deserialize_message

        return deserialize_message(codec_for(self._ros_class).encode(self), self._ros_class)

    def __eq__(self, other: object) -> bool:
        if not hasattr(other, 'get_fields_and_field_types'):
            return NotImplemented
        for f in self._fields:
            a, b = getattr(self, f), getattr(other, f, None)
            if isinstance(a, (np.ndarray, list, tuple)) or isinstance(b, (np.ndarray, list, tuple)):
                if len(a) != len(b) or not all(x == y for x, y in zip(a, b)):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        inner = ', '.join(f'{f}={getattr(self, f)!r}' for f in self._fields)
        return f'{type(self).__name__}({inner})'


_FAST: dict[type, type] = {}


def _default_expr(name: str, typ: str, proto: Any, env: dict[str, Any]) -> str:
    """Expression for the default of field ``name``: the generated class's own default
    (``proto``, e.g. Quaternion.w = 1.0), copied when mutable."""
    kind, base, _ = _parse(typ)
    value = getattr(proto, name)
    key = f'_d_{name}'
    if kind == 'one' and (base in _PRIMITIVES or base == 'string'):
        env[key] = value
        return key
    if kind == 'one':
        env[key] = fast_class(type(value))
        return f'{key}()'
    if base in _PRIMITIVES and _PRIMITIVES[base][2] is not None:
        env[key] = np.array(value, dtype=_PRIMITIVES[base][2])
        return f'{key}.copy()' if kind == 'array' else f'{key}.tolist()'
    if base in _PRIMITIVES or base == 'string':
        env[key] = list(value)
        return f'list({key})'
    env[f'{key}_n'] = len(value)  # fixed arrays of messages (sequences default to empty)
    cls_key = f'{key}_cls'
    env[cls_key] = fast_class(_ros_class(base))
    return f'[{cls_key}() for _ in range({key}_n)]'


def _ident(name: str) -> str:
    return name.replace('/', '__')


def fast_class(ros_class: type) -> type:
    """The light class for a generated message class (cached): same fields, keyword
    constructor with the same defaults; no per-field type checks."""
    cls = _FAST.get(ros_class)
    if cls is not None:
        return cls
    fields = ros_class.get_fields_and_field_types()
    for name, typ in fields.items():
        if _parse(typ)[1] in _UNSUPPORTED:
            raise TypeError(f'{ros_class.__name__}.{name}: type {typ} is not supported')
    env: dict[str, Any] = {'_np': np}
    proto = ros_class()
    args = ', '.join(f'{f}=None' for f in fields)
    body = [f'    self.{f} = {_default_expr(f, t, proto, env)} if {f} is None else {f}'
            for f, t in fields.items()] or ['    pass']
    src = f'def __init__(self, {args}):\n' + '\n'.join(body) + '\n' if fields else \
        'def __init__(self):\n    pass\n'
    exec(src, env)  # noqa: S102 - generated from the message's own field table
    cls = type(f'Fast{ros_class.__name__}', (FastMessage,),
               {'__slots__': tuple(fields), '__init__': env['__init__'],
                '_ros_class': ros_class, '_fields': tuple(fields),
                '__module__': __name__})
    _FAST[ros_class] = cls
    return cls


# ---------------------------------------------------------------------------------------------
# codec generation
# ---------------------------------------------------------------------------------------------
class _Gen:
    """Generates the encode/decode functions of one message type (and its nested types)."""

    def __init__(self) -> None:
        self.env: dict[str, Any] = {'_np': np, '_struct': struct, '_isfinite': math.isfinite,
                                    '_Z': b'\x00' * 8, '_U32': struct.Struct('<I')}
        self.structs: dict[str, str] = {}
        self.n = 0

    def name(self, prefix: str) -> str:
        self.n += 1
        return f'_{prefix}{self.n}'

    def struct(self, fmt: str) -> str:
        key = self.structs.get(fmt)
        if key is None:
            key = self.structs[fmt] = f'_S{len(self.structs)}'
            self.env[key] = struct.Struct('<' + fmt)
        return key

    def type_ops(self, ros_class: type) -> list[tuple]:
        """Flat op list of a message: ('prim', size, code, path) leaves of nested fixed
        fields, ('string', path), ('seq'|'array', base, n, path), ('msg', class, path) for
        nested messages inside sequences/arrays."""
        ops: list[tuple] = []
        if not ros_class.get_fields_and_field_types():
            return [('pad1', ())]  # std_msgs/Empty: rmw_fastrtps writes one dummy byte
        for fname, typ in ros_class.get_fields_and_field_types().items():
            kind, base, n = _parse(typ)
            if base in _UNSUPPORTED:
                raise TypeError(f'{ros_class.__name__}.{fname}: type {typ} is not supported')
            if kind != 'one':
                ops.append((kind, base, n, (fname,)))
            elif base == 'string':
                ops.append(('string', (fname,)))
            elif base in _PRIMITIVES:
                code, size, _ = _PRIMITIVES[base]
                ops.append(('prim', size, code, (fname,)))
            else:
                for op in self.type_ops(_ros_class(base)):
                    ops.append(op[:-1] + ((fname,) + op[-1],))
        return ops

    @staticmethod
    def runs(ops: list[tuple]) -> list[tuple]:
        """Merge consecutive primitives of one size into ('run', size, codes, [paths])."""
        out: list[tuple] = []
        for op in ops:
            if op[0] == 'prim' and out and out[-1][0] == 'run' and out[-1][1] == op[1]:
                out[-1][2].append(op[2])
                out[-1][3].append(op[3])
            elif op[0] == 'prim':
                out.append(('run', op[1], [op[2]], [op[3]]))
            else:
                out.append(op)
        return out

    # -- encode ---------------------------------------------------------------------------------
    def encoder(self, ros_class: type) -> str:
        fn = f'_enc_{_ident(ros_class.__module__ + "/" + ros_class.__name__).replace(".", "_")}'
        if fn in self.env:
            return fn
        self.env[fn] = None  # recursion guard
        lines = [f'def {fn}(o, b):']
        for op in self.runs(self.type_ops(ros_class)):
            lines += ['    ' + x for x in self.enc_op(op)]
        exec('\n'.join(lines) + '\n', self.env)  # noqa: S102
        return fn

    def align(self, size: int) -> list[str]:
        if size == 1:
            return []
        return [f'_r = (len(b) - 4) & {size - 1}', f'if _r: b += _Z[:{size} - _r]']

    def enc_op(self, op: tuple) -> list[str]:
        kind = op[0]
        if kind == 'pad1':
            return ["b += b'\\x00'"]
        if kind == 'run':
            _, size, codes, paths = op
            values = ', '.join('o.' + '.'.join(p) for p in paths)
            return self.align(size) + [f'b += {self.struct("".join(codes))}.pack({values})']
        if kind == 'string':
            path = 'o.' + '.'.join(op[1])
            return self.align(4) + [f'_s = {path}.encode()',
                                    'b += _U32.pack(len(_s) + 1)', 'b += _s', "b += b'\\x00'"]
        _, base, n, path_t = op
        path = 'o.' + '.'.join(path_t)
        out = [f'_v = {path}']
        if kind == 'seq':
            out += self.align(4) + ['b += _U32.pack(len(_v))']
        elif kind == 'array':
            out += [f'if len(_v) != {n}: raise ValueError("{".".join(path_t)}: needs {n} values, got %d" % len(_v))']
        if base in _PRIMITIVES:
            code, size, dtype = _PRIMITIVES[base]
            if dtype is not None:
                dt = self.name('dt')
                self.env[dt] = np.dtype(dtype).newbyteorder('<')
                out += [f'if isinstance(_v, (bytes, bytearray)): _v = _np.frombuffer(_v, {dt})',
                        f'elif isinstance(_v, _np.ndarray) and _v.ndim != 1: raise ValueError('
                        f'"{".".join(path_t)}: needs a 1-D sequence, got shape %s" % (_v.shape,))',
                        'if len(_v):'] + ['    ' + x for x in self.align(size)] + \
                       [f'    b += _np.asarray(_v, {dt}).tobytes()']
            else:  # octet/byte: a bytes object or a list of 1-byte bytes
                out += ["b += bytes(_v) if isinstance(_v, (bytes, bytearray)) else b''.join(_v)"]
        elif base == 'string':
            out += ['for _e in _v:'] + ['    ' + x for x in self.align(4)] + [
                '    _s = _e.encode()', '    b += _U32.pack(len(_s) + 1)', '    b += _s',
                "    b += b'\\x00'"]
        else:
            cls = _ros_class(base)
            sub = self.encoder(cls)
            k = self.flat_doubles(cls)
            if k:  # e.g. BodyState (19 doubles): an (n, k) float array is accepted too
                out += ['if isinstance(_v, _np.ndarray):',
                        f'    if _v.ndim != 2 or _v.shape[1] != {k}: raise ValueError('
                        f'"{".".join(path_t)}: array must be (n, {k}), got %s" % (_v.shape,))',
                        '    if len(_v):'] + ['        ' + x for x in self.align(8)] + [
                        "        b += _np.ascontiguousarray(_v, '<f8').tobytes()", 'else:',
                        '    for _e in _v:', f'        {sub}(_e, b)']
            else:
                out += ['for _e in _v:', f'    {sub}(_e, b)']
        return out

    def flat_doubles(self, ros_class: type) -> int:
        """Number of doubles if the message is nothing but doubles (nested included), else 0."""
        ops = self.type_ops(ros_class)
        if all(op[0] == 'prim' and op[2] == 'd' for op in ops):
            return len(ops)
        return 0

    # -- decode ---------------------------------------------------------------------------------
    def decoder(self, ros_class: type) -> str:
        """def _dec_X(buf, o) -> (obj, o, finite)"""
        fn = f'_dec_{_ident(ros_class.__module__ + "/" + ros_class.__name__).replace(".", "_")}'
        if fn in self.env:
            return fn
        self.env[fn] = None
        fcls = fast_class(ros_class)
        self.env[f'_C{fn}'] = fcls
        # build the object tree first (nested fast objects), then fill the leaves
        lines = [f'def {fn}(buf, o):', '    fin = True']
        lines += ['    ' + x for x in self.new_tree(ros_class, 'x')]
        for op in self.runs(self.type_ops(ros_class)):
            lines += ['    ' + x for x in self.dec_op(op)]
        lines += ['    x._finite = fin', '    return x, o, fin']
        exec('\n'.join(lines) + '\n', self.env)  # noqa: S102
        return fn

    def new_tree(self, ros_class: type, var: str) -> list[str]:
        """Create ``var`` = empty fast object of ros_class with its nested (non-sequence)
        message fields created too (bypassing __init__)."""
        cname = f'_N_{_ident(ros_class.__module__ + "/" + ros_class.__name__).replace(".", "_")}'
        self.env[cname] = fast_class(ros_class)
        out = [f'{var} = {cname}.__new__({cname})']
        for fname, typ in ros_class.get_fields_and_field_types().items():
            kind, base, _ = _parse(typ)
            if kind == 'one' and base not in _PRIMITIVES and base != 'string':
                sub = self.name('t')
                out += self.new_tree(_ros_class(base), sub)
                out.append(f'{var}.{fname} = {sub}')
        return out

    def dalign(self, size: int) -> list[str]:
        if size == 1:
            return []
        return [f'_r = (o - 4) & {size - 1}', f'if _r: o += {size} - _r']

    def dec_op(self, op: tuple) -> list[str]:
        kind = op[0]
        if kind == 'pad1':
            return ['if o >= len(buf): raise ValueError("no dummy byte of an empty message")',
                    'o += 1']
        if kind == 'run':
            _, size, codes, paths = op
            s = self.struct(''.join(codes))
            out = self.dalign(size) + [f'_t = {s}.unpack_from(buf, o)', f'o += {size * len(codes)}']
            for i, p in enumerate(paths):
                out.append(f'x.{".".join(p)} = _t[{i}]')
            if any(c in _FLOAT_CODES for c in codes):
                fl = [i for i, c in enumerate(codes) if c in _FLOAT_CODES]
                expr = 'sum(_t)' if len(fl) == len(codes) else ' + '.join(f'_t[{i}]' for i in fl)
                out.append(f'if fin and not _isfinite({expr}): fin = False')
            return out
        if kind == 'string':
            return self.dalign(4) + ['_n, = _U32.unpack_from(buf, o)',
                                     'if _n < 1 or o + 4 + _n > len(buf): raise ValueError("string length %d" % _n)',
                                     f'x.{".".join(op[1])} = bytes(buf[o + 4:o + 3 + _n]).decode()',
                                     'o += 4 + _n']
        _, base, n, path_t = op
        target = 'x.' + '.'.join(path_t)
        out: list[str] = []
        if kind == 'seq':
            out += self.dalign(4) + ['_n, = _U32.unpack_from(buf, o)', 'o += 4']
        else:
            out += [f'_n = {n}']
        if base in _PRIMITIVES:
            code, size, dtype = _PRIMITIVES[base]
            if dtype is not None:
                dt = self.name('dt')
                self.env[dt] = np.dtype(dtype).newbyteorder('<')
                out += ['if _n:'] + ['    ' + x for x in self.dalign(size)] + [
                    f'    _a = _np.frombuffer(buf, {dt}, _n, o).astype({dt}.newbyteorder("="))',
                    f'    o += {size} * _n']
                if kind == 'seq' and code == '?':
                    out += ['    _a = _a.tolist()']
                out += ['else:', f'    _a = [] if {kind == "seq"} else _np.zeros(0, {dt})']
                if code in _FLOAT_CODES:
                    out += ['if fin and _n and not _isfinite(float(_a.sum())): fin = False']
                out += [f'{target} = _a']
            else:
                out += ['if o + _n > len(buf): raise ValueError("%d bytes past the end" % _n)',
                        f'{target} = [bytes(buf[o + _i:o + _i + 1]) for _i in range(_n)]',
                        'o += _n']
        elif base == 'string':
            out += ['_l = []', 'for _i in range(_n):'] + ['    ' + x for x in self.dalign(4)] + [
                '    _m, = _U32.unpack_from(buf, o)',
                '    if _m < 1 or o + 4 + _m > len(buf): raise ValueError("string length %d" % _m)',
                '    _l.append(bytes(buf[o + 4:o + 3 + _m]).decode())', '    o += 4 + _m',
                f'{target} = _l']
        else:
            sub = self.decoder(_ros_class(base))
            out += ['_l = []', 'for _i in range(_n):', f'    _e, o, _f = {sub}(buf, o)',
                    '    _l.append(_e)', '    if not _f: fin = False', f'{target} = _l']
        return out


class MessageCodec:
    """encode/decode of one message type (see the module docstring)."""

    def __init__(self, ros_class: type) -> None:
        self.ros_class = ros_class
        self.fast_class = fast_class(ros_class)
        gen = _Gen()
        self._enc: Callable[[Any, bytearray], None] = gen.env[gen.encoder(ros_class)]
        self._dec: Callable[[Any, int], tuple[Any, int, bool]] = gen.env[gen.decoder(ros_class)]

    def encode(self, msg: Any) -> bytes:
        """CDR bytes (with the encapsulation header) of ``msg`` (rclpy or fast object)."""
        b = bytearray(_ENCAPSULATION)
        self._enc(msg, b)
        return bytes(b)

    def decode(self, data: bytes) -> Any:
        """A fast object from CDR bytes; ``obj.finite()`` tells whether all floats were finite.
        Raises ValueError on truncated or malformed data."""
        if len(data) < 4 or data[1] != 1:
            raise ValueError(f'{self.ros_class.__name__}: not little-endian CDR '
                             f'(header {bytes(data[:4])!r})')
        try:
            obj, _end, _fin = self._dec(data, 4)
        except (struct.error, ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f'{self.ros_class.__name__}: malformed CDR ({exc})') from exc
        return obj


_CODECS: dict[type, MessageCodec] = {}


def codec_for(ros_class: type) -> MessageCodec:
    """The (cached) codec of a generated message class."""
    c = _CODECS.get(ros_class)
    if c is None:
        c = _CODECS[ros_class] = MessageCodec(ros_class)
    return c
