"""Benchmark of message (de)serialization: rclpy.serialization vs the project's CDR codec.

For cable_transport_msgs SystemState (8 UAV BodyStates, cable_tension/cable_taut/
cable_residual of length 8, no ground robots), AnchorReference, AnchorReferenceArray
(8 references), UavCommand, TaskSpaceCommand (24 cable directions) and TensionVector
(8 cables): time per call of
- ``rclpy_deserialize_us``: ``rclpy.serialization.deserialize_message(bytes, Type)``,
- ``rclpy_serialize_us``: ``rclpy.serialization.serialize_message(msg)``,
- ``fast_decode_us``: ``cable_transport_ros.cdr.codec_for(Type).decode(bytes)``,
- ``fast_encode_us``: ``codec_for(Type).encode(obj)`` of the fast object (what ``decode``
  returns, the kind a node builds with ``fast_class``),
- ``fast_encode_rclpy_msg_us``: the same ``encode`` given the rclpy message (duck typing),
and for SystemState also the cost of building the message field by field (header, payload
and 8 UAV BodyStates with nested Pose/Twist/Accel, as sim_node.conversions does) with the
generated classes (``rclpy_construct_us``) vs with ``fast_class(Type)`` (``fast_construct_us``).
Each figure: median and p99 of ``--reps`` single calls timed with ``time.perf_counter`` after
``--warmup`` untimed calls. The generated classes check their fields only when
ROS_PYTHON_CHECK_FIELDS=1 (read when they are imported; ``make test`` sets it, ``make bench``
and ``make demo`` do not): the value
seen is recorded in ``machine.ros_python_check_fields`` (null = unset).

Writes ``bench/results/codec.json``::

    {"SystemState": {"bytes": N, "rclpy_deserialize_us": {"median", "p99"},
                     "rclpy_serialize_us": {..}, "fast_decode_us": {..}, "fast_encode_us": {..},
                     "fast_encode_rclpy_msg_us": {..}, "decode_speedup": median ratio,
                     "encode_speedup": median ratio, "rclpy_construct_us": {..},
                     "fast_construct_us": {..}, "construct_speedup": median ratio},
     "AnchorReference": {...}, ..., "reps": N, "warmup": N,
     "machine": {"cpus", "python", "rmw", "ros_python_check_fields", "load_avg_start", ...}}

Run from the repository root: ``.venv/bin/python bench/bench_codec.py [--reps N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "codec.json"
# the ROS packages of this repository, when not installed into the venv
for _pkg in ("cable_transport", "cable_transport_ros"):
    if str(ROOT / _pkg) not in sys.path:
        sys.path.insert(0, str(ROOT / _pkg))
os.environ.setdefault("AMENT_PREFIX_PATH", str(ROOT / ".venv"))

M = 8  # UAVs / cables
SEQ_LEN = {"cable_direction": 3 * M, "ground": 0}  # every other sequence: M entries
TYPE_NAMES = ("SystemState", "AnchorReference", "AnchorReferenceArray", "UavCommand",
              "TaskSpaceCommand", "TensionVector")


def _stats(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e6
    return {"median": round(float(np.median(a)), 3), "p99": round(float(np.percentile(a, 99)), 3)}


def _time_calls(fn: Callable[[], Any], reps: int, warmup: int) -> dict[str, float]:
    for _ in range(warmup):
        fn()
    pc = time.perf_counter
    out = [0.0] * reps
    for i in range(reps):
        t0 = pc()
        fn()
        out[i] = pc() - t0
    return _stats(out)


# ------------------------------------------------------------------------------- sample messages
def _fill(cls: type, rng: random.Random) -> Any:
    """An rclpy message of ``cls`` with every field set (sequence lengths from SEQ_LEN)."""
    from cable_transport_ros.cdr import _parse, _ros_class

    msg = cls()
    for name, typ in cls.get_fields_and_field_types().items():
        kind, base, n = _parse(typ)
        count = 1 if kind == "one" else n if kind == "array" else SEQ_LEN.get(name, M)
        if base == "double" or base == "float":
            vals: Any = [rng.uniform(-2.0, 2.0) for _ in range(count)]
        elif base == "boolean":
            vals = [rng.random() < 0.8 for _ in range(count)]
        elif base == "string":
            vals = ["world" if name == "frame_id" else "fast"] * count
        elif base.startswith(("int", "uint")):
            vals = [rng.randint(0, 200) for _ in range(count)]
        else:
            vals = [_fill(_ros_class(base), rng) for _ in range(count)]
        if kind == "one":
            setattr(msg, name, vals[0])
        elif kind == "array" and base in ("double", "float"):
            setattr(msg, name, np.array(vals))
        else:
            setattr(msg, name, vals)
    return msg


def _classes(fast: bool) -> SimpleNamespace:
    from builtin_interfaces.msg import Time
    from cable_transport_msgs.msg import BodyState, SystemState
    from geometry_msgs.msg import Accel, Point, Pose, Quaternion, Twist, Vector3
    from std_msgs.msg import Header

    from cable_transport_ros.cdr import fast_class

    classes = dict(Time=Time, Header=Header, SystemState=SystemState, BodyState=BodyState,
                   Pose=Pose, Twist=Twist, Accel=Accel, Point=Point, Quaternion=Quaternion,
                   Vector3=Vector3)
    if fast:
        classes = {k: fast_class(v) for k, v in classes.items()}
    return SimpleNamespace(**classes)


def _construct_inputs(rng: random.Random) -> dict[str, Any]:
    """Plain Python floats for the construction benchmark (no numpy conversion timed)."""
    def body() -> tuple:
        return tuple(tuple(rng.uniform(-2.0, 2.0) for _ in range(k)) for k in (3, 4, 3, 3, 3, 3))

    return {"payload": body(), "uavs": [body() for _ in range(M)],
            "tension": [rng.uniform(0.5, 10.0) for _ in range(M)],
            "taut": [True] * M, "residual": [-rng.uniform(0.0, 1e-3) for _ in range(M)]}


def build_system_state(C: SimpleNamespace, d: dict[str, Any], tick: int) -> Any:
    """SystemState with M UAVs, field by field (the layout of sim_node.conversions)."""

    def body(b: tuple) -> Any:
        p, q, v, w, a, al = b
        s = C.BodyState()
        s.pose = C.Pose(position=C.Point(x=p[0], y=p[1], z=p[2]),
                        orientation=C.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        s.twist = C.Twist(linear=C.Vector3(x=v[0], y=v[1], z=v[2]),
                          angular=C.Vector3(x=w[0], y=w[1], z=w[2]))
        s.accel = C.Accel(linear=C.Vector3(x=a[0], y=a[1], z=a[2]),
                          angular=C.Vector3(x=al[0], y=al[1], z=al[2]))
        return s

    msg = C.SystemState()
    msg.header = C.Header(stamp=C.Time(sec=tick // 100, nanosec=(tick % 100) * 10_000_000),
                          frame_id="world")
    msg.tick = tick
    msg.source = 0
    msg.payload = body(d["payload"])
    msg.uavs = [body(b) for b in d["uavs"]]
    msg.ground = []
    msg.cable_tension = list(d["tension"])
    msg.cable_taut = list(d["taut"])
    msg.cable_residual = list(d["residual"])
    return msg


# ------------------------------------------------------------------------------- benchmark
def bench_type(cls: type, reps: int, warmup: int, rng: random.Random) -> dict[str, Any]:
    from rclpy.serialization import deserialize_message, serialize_message

    from cable_transport_ros.cdr import codec_for

    msg = _fill(cls, rng)
    data = serialize_message(msg)
    codec = codec_for(cls)
    fast_obj = codec.decode(data)
    ours = codec.encode(fast_obj)
    # sanity: each side reads the other's bytes to an equal message
    ok = fast_obj == msg and deserialize_message(ours, cls) == msg and codec.decode(ours) == msg
    if not ok:
        raise RuntimeError(f"{cls.__name__}: codec and rclpy disagree")
    out: dict[str, Any] = {"bytes": len(ours), "rclpy_bytes": len(data)}
    out["rclpy_deserialize_us"] = _time_calls(lambda: deserialize_message(data, cls), reps, warmup)
    out["rclpy_serialize_us"] = _time_calls(lambda: serialize_message(msg), reps, warmup)
    out["fast_decode_us"] = _time_calls(lambda: codec.decode(data), reps, warmup)
    out["fast_encode_us"] = _time_calls(lambda: codec.encode(fast_obj), reps, warmup)
    out["fast_encode_rclpy_msg_us"] = _time_calls(lambda: codec.encode(msg), reps, warmup)
    out["decode_speedup"] = round(out["rclpy_deserialize_us"]["median"]
                                  / out["fast_decode_us"]["median"], 1)
    out["encode_speedup"] = round(out["rclpy_serialize_us"]["median"]
                                  / out["fast_encode_us"]["median"], 1)
    return out


def bench_construct(reps: int, warmup: int, rng: random.Random) -> dict[str, Any]:
    from rclpy.serialization import deserialize_message

    from cable_transport_ros.cdr import codec_for

    d = _construct_inputs(rng)
    C_ros, C_fast = _classes(False), _classes(True)
    a, b = build_system_state(C_ros, d, 7), build_system_state(C_fast, d, 7)
    codec = codec_for(type(a))
    if deserialize_message(codec.encode(b), type(a)) != a:
        raise RuntimeError("SystemState built from fast classes differs from the rclpy one")
    out: dict[str, Any] = {
        "rclpy_construct_us": _time_calls(lambda: build_system_state(C_ros, d, 7), reps, warmup),
        "fast_construct_us": _time_calls(lambda: build_system_state(C_fast, d, 7), reps, warmup),
    }
    out["construct_speedup"] = round(out["rclpy_construct_us"]["median"]
                                     / out["fast_construct_us"]["median"], 1)
    return out


def _table(result: dict[str, Any]) -> str:
    cols = [("rclpy_deserialize_us", "rclpy deser"), ("fast_decode_us", "fast decode"),
            ("rclpy_serialize_us", "rclpy ser"), ("fast_encode_us", "fast encode"),
            ("fast_encode_rclpy_msg_us", "fast enc(rclpy)")]
    lines = [f"{'type':22s} {'bytes':>5s} " + " ".join(f"{h:>17s}" for _, h in cols),
             f"{'':22s} {'':5s} " + " ".join(f"{'med / p99 us':>17s}" for _ in cols)]
    for name in TYPE_NAMES:
        r = result[name]
        cells = [f"{r[k]['median']:7.1f} /{r[k]['p99']:7.1f}" for k, _ in cols]
        lines.append(f"{name:22s} {r['bytes']:5d} " + " ".join(f"{c:>17s}" for c in cells))
    s = result["SystemState"]
    lines.append(f"SystemState (8 UAVs) construction field by field: generated classes "
                 f"{s['rclpy_construct_us']['median']:.1f} / {s['rclpy_construct_us']['p99']:.1f} us,"
                 f" fast_class {s['fast_construct_us']['median']:.1f} / "
                 f"{s['fast_construct_us']['p99']:.1f} us (median / p99)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5000, help="timed calls per figure")
    ap.add_argument("--warmup", type=int, default=500, help="untimed calls before timing")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv if argv is not None else [])

    import cable_transport_msgs.msg as msgs
    from rclpy.utilities import get_rmw_implementation_identifier

    rng = random.Random(20240601)
    result: dict[str, Any] = {}
    machine = {"cpus": os.cpu_count(), "python": platform.python_version(),
               "platform": platform.platform(), "rmw": get_rmw_implementation_identifier(),
               "ros_python_check_fields": os.environ.get("ROS_PYTHON_CHECK_FIELDS"),
               "load_avg_start": round(os.getloadavg()[0], 2)}
    if machine["ros_python_check_fields"] is not None:
        print(f"   note: ROS_PYTHON_CHECK_FIELDS={machine['ros_python_check_fields']} "
              "(the generated classes check their fields when it is 1)", flush=True)
    for name in TYPE_NAMES:
        result[name] = bench_type(getattr(msgs, name), args.reps, args.warmup, rng)
    result["SystemState"].update(bench_construct(args.reps, args.warmup, rng))
    result["reps"] = args.reps
    result["warmup"] = args.warmup
    machine["load_avg_end"] = round(os.getloadavg()[0], 2)
    result["machine"] = machine
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(_table(result))
    print(f"   wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
