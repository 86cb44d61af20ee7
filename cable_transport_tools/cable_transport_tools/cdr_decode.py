"""Fast CDR decoding from the file's embedded ``ros2msg`` schemas (generated code).

The tools' one reading path (:mod:`.mcap_io`) decodes every message from the schema the file
carries. ``mcap-ros2-support`` parses that schema; its own decoder then interprets the parsed
definition field by field for every message (~0.5 ms for a SystemState of 8 UAVs: most of
``ct_report``'s time on a 100k-message run). Here the same parsed definitions
(``mcap_ros2._dynamic``'s parser and its ``msgdefs`` table, so the schema means exactly what
it means there) are compiled once per schema into Python source with the offsets, alignment
and ``struct`` formats spelled out; consecutive fixed-size primitives of one size, also across
nested messages (a Pose is 7 float64), are read by one ``unpack_from``. The result is what
``mcap_ros2``'s decoder returns (same attribute names, lists for arrays, ``bytes`` for
``uint8[]``/``byte[]``, ``bool`` for ``bool``), as the tests check message by message.

CDR (XCDR1, as ROS 2 writes it): a 4-byte encapsulation header, then every primitive aligned
to its size relative to the end of the header; strings are a uint32 length (with the NUL) and
the bytes; sequences a uint32 count and the elements; fixed arrays only the elements.
Big-endian payloads (rare) go through ``mcap_ros2``'s decoder.
"""
from __future__ import annotations

import struct
from typing import Any, Callable, Dict, List, Optional

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.records import Schema
from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef, generate_dynamic
from mcap_ros2.decoder import McapROS2DecodeError

# type -> (struct code, size)
_PRIM = {"bool": ("?", 1), "byte": ("B", 1), "char": ("b", 1), "int8": ("b", 1),
         "uint8": ("B", 1), "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4),
         "uint32": ("I", 4), "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4),
         "float64": ("d", 8)}


def _repr(self: Any) -> str:
    return f"{type(self).__name__}(" + ", ".join(
        f"{f}={getattr(self, f)!r}" for f in self.__slots__) + ")"


def _eq(self: Any, other: Any) -> bool:
    return (type(self) is type(other)
            and all(getattr(self, f) == getattr(other, f) for f in self.__slots__))


def _message_class(msgdef: Any) -> type:
    return type(msgdef.msg_name, (), {
        "__slots__": tuple(f.name for f in msgdef.fields), "__repr__": _repr, "__str__": _repr,
        "__eq__": _eq, "__hash__": None, "_type": str(msgdef.base_type)})


class _Gen:
    """Generates one module of decoder functions for one schema."""

    def __init__(self, msgdefs: Dict[str, Any]) -> None:
        self.msgdefs = msgdefs
        self.lines: List[str] = []
        self.ns: Dict[str, Any] = {"_ROS2Error": McapROS2DecodeError}
        self.funcs: Dict[str, str] = {}
        self.nvar = 0

    def _var(self, stem: str) -> str:
        self.nvar += 1
        return f"{stem}{self.nvar}"

    def _const(self, value: Any, stem: str) -> str:
        name = self._var("_" + stem)
        self.ns[name] = value
        return name

    def _nested(self, ftype: Any) -> Any:
        d = self.msgdefs.get(f"{ftype.pkg_name}/{ftype.type}")
        if d is None:
            raise McapROS2DecodeError(f'message definition not found for type "{ftype.type}"')
        return d

    def function(self, key: str, msgdef: Any) -> str:
        """Name of the function decoding ``msgdef`` at offset o: ``f(buf, o) -> (msg, o)``."""
        if key in self.funcs:
            return self.funcs[key]
        name = self._var("_decode_")
        self.funcs[key] = name
        body: List[str] = []
        ops: List[tuple] = []
        self._ops(msgdef, "m", ops, body_new=body)
        code = [f"def {name}(buf, o):"]
        code += ["    " + line for line in body]
        code += ["    " + line for line in self._emit(ops)]
        code.append("    return m, o")
        self.lines += code + [""]
        return name

    def _ops(self, msgdef: Any, var: str, ops: List[tuple], body_new: List[str]) -> None:
        """Flatten msgdef into ops; non-array nested messages are inlined."""
        cls = self._const(_message_class(msgdef), "C")
        ops.append(("new", var, cls))
        if not msgdef.fields:
            ops.append(("scalar", var, None, "uint8"))  # structure_needs_at_least_one_member
        for f in msgdef.fields:
            t = f.type
            if t.is_primitive_type():
                if t.is_array:
                    ops.append(("parray", var, f.name, t.type,
                                t.array_size if t.is_fixed_size_array() else None))
                elif t.type in ("string", "wstring"):
                    ops.append(("string", var, f.name, t.type))
                else:
                    ops.append(("scalar", var, f.name, t.type))
            else:
                nested = self._nested(t)
                if t.is_array:
                    ops.append(("marray", var, f.name, nested,
                                t.array_size if t.is_fixed_size_array() else None))
                else:
                    child = self._var("m")
                    ops.append(("attach", var, f.name, child))
                    self._ops(nested, child, ops, body_new)

    def _emit(self, ops: List[tuple]) -> List[str]:
        out: List[str] = []
        attach: List[tuple] = []
        i = 0
        while i < len(ops):
            op = ops[i]
            kind = op[0]
            if kind == "new":
                out.append(f"{op[1]} = {op[2]}()")
            elif kind == "attach":
                attach.append(op)
            elif kind == "scalar":
                size = _PRIM[op[3]][1]
                group = [op]
                news: List[tuple] = []
                j = i + 1
                while j < len(ops):  # same-size scalars, across nested messages
                    k = ops[j][0]
                    if k == "scalar" and _PRIM[ops[j][3]][1] == size:
                        group.append(ops[j])
                    elif k in ("new", "attach"):
                        news.append(ops[j])
                    else:
                        break
                    j += 1
                for n in news:  # objects first (they use no bytes)
                    if n[0] == "new":
                        out.append(f"{n[1]} = {n[2]}()")
                    else:
                        attach.append(n)
                fmt = "<" + "".join(_PRIM[g[3]][0] for g in group)
                st = self._const(struct.Struct(fmt).unpack_from, "S")
                if size > 1:
                    out.append(f"o += -(o - 4) % {size}")
                targets = [f"{g[1]}.{g[2]}" if g[2] else "_" for g in group]
                out.append(f"{', '.join(targets)}, = {st}(buf, o)")
                out.append(f"o += {size * len(group)}")
                i = j
                continue
            elif kind == "string":
                out += self._string(f"{op[1]}.{op[2]}")
            elif kind == "parray":
                out += self._parray(f"{op[1]}.{op[2]}", op[3], op[4])
            elif kind == "marray":
                fn = self.function(str(op[3].base_type), op[3])
                tgt = f"{op[1]}.{op[2]}"
                n = self._var("n")
                out += self._count(n, op[4])
                x = self._var("x")
                out += [f"{tgt} = []", f"for _ in range({n}):",
                        f"    {x}, o = {fn}(buf, o)", f"    {tgt}.append({x})"]
            i += 1
        out += [f"{a[1]}.{a[2]} = {a[3]}" for a in attach]
        return out

    def _count(self, n: str, fixed: Optional[int]) -> List[str]:
        if fixed is not None:
            return [f"{n} = {fixed}"]
        u32 = self._const(struct.Struct("<I").unpack_from, "U")
        return ["o += -(o - 4) % 4", f"{n}, = {u32}(buf, o)", "o += 4"]

    def _string(self, tgt: str) -> List[str]:
        u32 = self._const(struct.Struct("<I").unpack_from, "U")
        n = self._var("n")
        return ["o += -(o - 4) % 4", f"{n}, = {u32}(buf, o)", "o += 4",
                f"{tgt} = buf[o:o + {n} - 1].decode('utf-8') if {n} > 1 else ''", f"o += {n}"]

    def _parray(self, tgt: str, typ: str, fixed: Optional[int]) -> List[str]:
        n = self._var("n")
        out = self._count(n, fixed)
        if typ in ("string", "wstring"):
            s = self._var("s")
            out += [f"{tgt} = []", f"for _ in range({n}):"]
            out += ["    " + line for line in self._string(s)]
            out.append(f"    {tgt}.append({s})")
            return out
        code, size = _PRIM[typ]
        if typ in ("uint8", "byte"):
            return out + [f"{tgt} = buf[o:o + {n}]", f"o += {n}"]
        if typ == "bool":
            return out + [f"{tgt} = [b != 0 for b in buf[o:o + {n}]]", f"o += {n}"]
        align = [f"if {n}:", f"    o += -(o - 4) % {size}"] if size > 1 else []
        return out + align + [f"{tgt} = list(_unpack('<%d{code}' % {n}, buf, o))",
                              f"o += {size} * {n}"]

    def compile(self) -> Dict[str, Any]:
        self.ns["_unpack"] = struct.unpack_from
        exec(compile("\n".join(self.lines), "<cdr_decode>", "exec"), self.ns)  # noqa: S102
        return self.ns


def compile_decoder(schema_name: str, schema_text: str) -> Callable[[bytes], Any]:
    """``decode(cdr_bytes) -> message`` for ``schema_name`` from its concatenated ros2msg text.

    Raises:
        McapROS2DecodeError: the text does not define ``schema_name`` or a type it uses.
    """
    msgdefs: Dict[str, Any] = {"builtin_interfaces/Time": TimeDefinition,
                               "builtin_interfaces/Duration": TimeDefinition}

    def collect(full: str, short: str, msgdef: Any) -> None:
        msgdefs[full] = msgdef
        msgdefs[short] = msgdef

    _for_each_msgdef(schema_name, schema_text, collect)
    if schema_name not in msgdefs:
        raise McapROS2DecodeError(f'schema parsing failed for "{schema_name}"')
    gen = _Gen(msgdefs)
    root = gen.function(schema_name, msgdefs[schema_name])
    fn = gen.compile()[root]
    slow: List[Callable[[bytes], Any]] = []

    def decode(data: bytes) -> Any:
        if len(data) < 4:
            raise McapROS2DecodeError(f"invalid CDR data size {len(data)}")
        if not data[1] & 1:  # big endian: the reference decoder
            if not slow:
                slow.append(generate_dynamic(schema_name, schema_text)[schema_name])
            return slow[0](data)
        try:
            return fn(data, 4)[0]
        except (struct.error, UnicodeDecodeError) as err:
            raise McapROS2DecodeError(f"{schema_name}: bad CDR payload ({err})") from None
    return decode


class DecoderFactory(McapDecoderFactory):
    """An ``mcap`` decoder factory for CDR with ros2msg schemas (compiled decoders)."""

    def __init__(self) -> None:
        self._decoders: Dict[int, Callable[[bytes], Any]] = {}

    def decoder_for(self, message_encoding: str, schema: Optional[Schema]
                    ) -> Optional[Callable[[bytes], Any]]:
        if message_encoding != "cdr" or schema is None or schema.encoding != "ros2msg":
            return None
        dec = self._decoders.get(schema.id)
        if dec is None:
            dec = compile_decoder(schema.name, schema.data.decode())
            self._decoders[schema.id] = dec
        return dec
