"""Synthetic recorded runs written by another writer (``mcap_ros2.writer``, not our recorder),
so the run tools are tested on files they did not produce.

``write_run`` writes K ticks at ``rate_hz`` of what a lockstep run records: /sim/state_true and
/sim/state (payload at rest at P0, UAVs at fixed anchors), /payload/reference (every other
tick, ``ref_offset_m`` beside the payload), /anchor_references (``anchor_offset_m`` beside the
UAVs), /tensions, /sim/applied_commands, /clock and, with ``markers``, /sim/markers at 10 Hz. ``bad_references`` adds, from "another
publisher", references with a zero quaternion a metre away and references with NaN fields at
the same stamps, and one NaN anchor-reference bundle: what issue 13 found in a real run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from mcap_ros2.writer import Writer

from cable_transport_tools import schemas

M = 8
P0 = (0.0, 0.0, 1.0)
ANCHORS = [(0.8 * (i % 3) - 0.8, 0.5 * (i // 3) - 0.5, 1.9) for i in range(M)]
WALL0_NS = 1_765_000_000_000_000_000   # log times: wall clock [ns]


def _time(t: float) -> dict[str, int]:
    sec = int(t)
    return {'sec': sec, 'nanosec': int(round((t - sec) * 1e9))}


def _header(t: float) -> dict[str, Any]:
    return {'stamp': _time(t), 'frame_id': 'world'}


def _pose(p: tuple[float, float, float], q=(0.0, 0.0, 0.0, 1.0)) -> dict[str, Any]:
    return {'position': dict(zip('xyz', p)), 'orientation': dict(zip('xyzw', q))}


def _reference(t: float, tick: int, p: tuple[float, float, float], q=(0.0, 0.0, 0.0, 1.0),
               vx: float = 0.0) -> dict[str, Any]:
    return {'header': _header(t), 'tick': tick, 'pose': _pose(p, q),
            'twist': {'linear': {'x': vx, 'y': 0.0, 'z': 0.0}}}


def _state(t: float, k: int, source: int) -> dict[str, Any]:
    return {'header': _header(t), 'tick': k, 'payload': {'pose': _pose(P0)},
            'uavs': [{'pose': _pose(a)} for a in ANCHORS], 'ground': [],
            'cable_tension': [5.0] * M, 'cable_taut': [True] * M,
            'cable_residual': [0.0] * M, 'source': source}


def write_run(path: Path, ticks: int = 300, rate_hz: float = 100.0, rtf: float = 2.0,
              ref_offset_m: float = 0.0013, anchor_offset_m: float = 0.001,
              bad_references: bool = False, metadata: dict[str, dict[str, str]] | None = None,
              markers: bool = False, clock: bool = True) -> Path:
    """Write the run (see module docstring); returns ``path``."""
    with open(path, 'wb') as f:
        w = Writer(f, chunk_size=16 * 1024)
        reg = {}
        for name in ('SystemState', 'PayloadReference', 'AnchorReferenceArray', 'TensionVector',
                     'UavCommandArray'):
            full = f'cable_transport_msgs/msg/{name}'
            reg[name] = w.register_msgdef(full, schemas.message_definition(full))
        reg['MarkerArray'] = w.register_msgdef(
            'visualization_msgs/msg/MarkerArray',
            schemas.message_definition('visualization_msgs/msg/MarkerArray'))
        reg['Clock'] = w.register_msgdef('rosgraph_msgs/msg/Clock',
                                         schemas.message_definition('rosgraph_msgs/msg/Clock'))
        for name, values in (metadata or {}).items():
            w._writer.add_metadata(name, values)
        dt = 1.0 / rate_hz
        for k in range(ticks):
            t = k * dt
            ns = WALL0_NS + int(k * dt / rtf * 1e9)

            def put(topic: str, schema: str, msg: dict[str, Any], extra_ns: int = 0) -> None:
                w.write_message(topic, reg[schema], msg, log_time=ns + extra_ns,
                                publish_time=ns + extra_ns)

            put('/sim/state', 'SystemState', _state(t, k, 1))
            put('/sim/state_true', 'SystemState', _state(t, k, 0), 1000)
            if clock:
                put('/clock', 'Clock', {'clock': _time(t)}, 2000)
            if k % 2 == 0:
                p = (P0[0] + ref_offset_m, P0[1], P0[2])
                put('/payload/reference', 'PayloadReference', _reference(t, k, p), 3000)
                if bad_references:
                    far = (P0[0] + 1.0, P0[1], P0[2])
                    put('/payload/reference', 'PayloadReference',
                        _reference(t, k, p, vx=float('nan')), 3500)
                    put('/payload/reference', 'PayloadReference',
                        _reference(t, k, far, q=(0.0, 0.0, 0.0, 0.0)), 3600)
            put('/tensions', 'TensionVector', {
                'header': _header(t), 'tick': k, 'tension': [5.0] * M,
                'tension_baseline': [4.0] * M, 't_min': [0.5] * M, 't_max': [10.0] * M,
                'status': 0, 'solver': 'fast'}, 4000)
            anchors = [{'header': _header(t), 'tick': k, 'uav_id': i,
                        'position': dict(zip('xyz', (a[0] + anchor_offset_m, a[1], a[2])))}
                       for i, a in enumerate(ANCHORS)]
            put('/anchor_references', 'AnchorReferenceArray',
                {'header': _header(t), 'tick': k, 'anchors': anchors}, 5000)
            if bad_references and k == ticks // 2:
                nan_anchors = [dict(a, position={'x': float('nan'), 'y': 0.0, 'z': 0.0})
                               for a in anchors]
                put('/anchor_references', 'AnchorReferenceArray',
                    {'header': _header(t), 'tick': k, 'anchors': nan_anchors}, 5500)
            if markers and k % 10 == 0:   # 10 Hz of sim time, as sim_node's default
                put('/sim/markers', 'MarkerArray', {'markers': [{
                    'header': _header(t), 'ns': 'payload', 'id': 0, 'type': 1, 'action': 0,
                    'pose': _pose(P0), 'scale': {'x': 0.6, 'y': 0.6, 'z': 0.2},
                    'color': {'r': 1.0, 'g': 0.5, 'b': 0.0, 'a': 1.0}}]}, 7000)
            put('/sim/applied_commands', 'UavCommandArray', {
                'header': _header(t), 'tick': k, 'commands': [], 'fresh': [True] * M,
                'latency_s': 0.004}, 6000)
        w.finish()
    return path
