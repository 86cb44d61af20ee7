"""ct_info RUN.mcap: what a recording holds, like ``ros2 bag info`` (``--json`` for scripts).

A complete file is described from its summary section and metadata index alone (no message
is read): size, duration, start and end, message count, topics with type, count, mean rate and
recorded QoS, the metadata records (``run``, ``params``/``scenario``, ``end``...), and that it is
complete. A truncated file (recorder killed, disk full) is read front to back with the stream
reader instead: what is readable up to the first incomplete record, and the ``ct_repair``
command that makes it a valid file again.

Exit status: 0 complete, 1 truncated (the readable part is still described) or not readable
(one line on stderr: missing, not MCAP).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Optional

from .mcap_io import (READ_ERRORS, PathLike, RecordingError, TruncatedRecording,
                      check_recording, damaged, decode_metadata, repair_hint, repaired_path)


@dataclass
class TopicInfo:
    topic: str
    type: str
    encoding: str
    count: int
    rate_hz: Optional[float]          # mean over the span of the chunks holding the topic
    qos: list[dict[str, Any]] = field(default_factory=list)   # offered_qos_profiles


@dataclass
class RecordingInfo:
    path: str
    size_bytes: int
    complete: bool
    profile: str = ''
    library: str = ''
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None
    message_count: int = 0
    topics: list[TopicInfo] = field(default_factory=list)
    metadata: dict[str, dict[str, Any]] = field(default_factory=dict)
    readable_bytes: Optional[int] = None        # truncated: up to the last complete record
    stop_reason: str = ''                       # truncated: why reading stopped
    repair_command: str = ''                    # truncated: what to run

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d['duration_s'] = self.duration_s
        return d


def _qos(metadata: dict[str, str]) -> list[dict[str, Any]]:
    text = metadata.get('offered_qos_profiles', '')
    if not text:
        return []
    import yaml

    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return [q for q in doc if isinstance(q, dict)] if isinstance(doc, list) else []


def _from_summary(path: Path) -> RecordingInfo:
    from mcap.reader import make_reader

    with open(path, 'rb') as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        if summary is None:
            raise TruncatedRecording(f'{path}: no summary section; ' + repair_hint(path))
        metadata: dict[str, dict[str, Any]] = {}
        for record in reader.iter_metadata():
            metadata.setdefault(record.name, {}).update(decode_metadata(record.metadata))
    stats = summary.statistics
    counts = stats.channel_message_counts if stats else {}
    spans: dict[int, list[int]] = {}
    for chunk in summary.chunk_indexes:
        for channel_id in chunk.message_index_offsets:
            span = spans.setdefault(channel_id, [chunk.message_start_time, chunk.message_end_time])
            span[0] = min(span[0], chunk.message_start_time)
            span[1] = max(span[1], chunk.message_end_time)
    topics = []
    for channel_id, ch in sorted(summary.channels.items(), key=lambda kv: kv[1].topic):
        schema = summary.schemas.get(ch.schema_id)
        n = counts.get(channel_id, 0)
        lo, hi = spans.get(channel_id, (0, 0))
        rate = (n - 1) / ((hi - lo) * 1e-9) if n > 1 and hi > lo else None
        topics.append(TopicInfo(ch.topic, schema.name if schema else '(no schema)',
                                ch.message_encoding, n, rate, _qos(dict(ch.metadata))))
    return RecordingInfo(
        path=str(path), size_bytes=path.stat().st_size, complete=True,
        profile=header.profile, library=header.library,
        start_ns=stats.message_start_time if stats and stats.message_count else None,
        end_ns=stats.message_end_time if stats and stats.message_count else None,
        message_count=stats.message_count if stats else 0, topics=topics, metadata=metadata)


def _from_stream(path: Path) -> RecordingInfo:
    """A truncated file: every complete record up to the first incomplete one."""
    from mcap.records import Channel, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    from .repair import _CountingReader

    info = RecordingInfo(path=str(path), size_bytes=path.stat().st_size, complete=False,
                         repair_command=f'ct_repair {path}  # writes {repaired_path(path)}')
    schemas: dict[int, str] = {}
    channels: dict[int, Channel] = {}
    counts: dict[int, int] = {}
    first: dict[int, int] = {}
    last: dict[int, int] = {}
    with open(path, 'rb') as f:
        counting = _CountingReader(f)
        reader = StreamReader(counting, skip_magic=False, validate_crcs=False)  # type: ignore[arg-type]
        try:
            for record in reader.records:
                info.readable_bytes = counting.pos
                if isinstance(record, Header):
                    info.profile, info.library = record.profile, record.library
                elif isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels.setdefault(record.id, record)
                elif isinstance(record, Message):
                    c = record.channel_id
                    counts[c] = counts.get(c, 0) + 1
                    first.setdefault(c, record.log_time)
                    first[c] = min(first[c], record.log_time)
                    last[c] = max(last.get(c, 0), record.log_time)
                elif isinstance(record, Metadata):
                    info.metadata.setdefault(record.name, {}).update(
                        decode_metadata(record.metadata))
        except Exception as err:  # noqa: BLE001 - the incomplete tail, whatever it raises
            info.stop_reason = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__
    for c, ch in sorted(channels.items(), key=lambda kv: kv[1].topic):
        n = counts.get(c, 0)
        span = (last.get(c, 0) - first.get(c, 0)) * 1e-9
        info.topics.append(TopicInfo(ch.topic, schemas.get(ch.schema_id, '(no schema)'),
                                     ch.message_encoding, n,
                                     (n - 1) / span if n > 1 and span > 0 else None,
                                     _qos(dict(ch.metadata))))
    info.message_count = sum(counts.values())
    if first:
        info.start_ns, info.end_ns = min(first.values()), max(last.values())
    return info


def recording_info(path: PathLike) -> RecordingInfo:
    """Describe a recording (see module docstring).

    Raises:
        RecordingError: missing, not MCAP, or damaged beyond the stream reader.
    """
    p = Path(path)
    try:
        check_recording(p)
    except TruncatedRecording:
        return _from_stream(p)
    try:
        return _from_summary(p)
    except TruncatedRecording:
        return _from_stream(p)
    except READ_ERRORS as err:
        raise damaged(p, err) from None


def _size(n: int) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n:.1f} {unit}' if unit != 'B' else f'{n} B'
        n /= 1024  # type: ignore[assignment]
    return str(n)


def _when(ns: Optional[int]) -> str:
    if ns is None:
        return 'n/a'
    t = _dt.datetime.fromtimestamp(ns * 1e-9, tz=_dt.timezone.utc)
    return f'{t:%b %d %Y %H:%M:%S}.{t.microsecond // 1000:03d} UTC ({ns * 1e-9:.9f})'


def _qos_text(qos: list[dict[str, Any]]) -> str:
    if not qos:
        return ''
    kinds = sorted({f"{q.get('reliability', '?')}/{q.get('durability', '?')}" for q in qos})
    return f" | QoS: {', '.join(kinds)}" + (f' ({len(qos)} publishers)' if len(qos) > 1 else '')


def format_info(info: RecordingInfo) -> str:
    """The human-readable description (ros2 bag info's layout)."""
    w = max([len(t.topic) for t in info.topics] + [1])
    lines = [
        f"Files:             {info.path}",
        f"Bag size:          {_size(info.size_bytes)}",
        f"Storage id:        mcap (profile {info.profile or '?'}, written by {info.library or '?'})",
        f"Duration:          {info.duration_s:.3f} s",
        f"Start:             {_when(info.start_ns)}",
        f"End:               {_when(info.end_ns)}",
        f"Messages:          {info.message_count}",
        f"Complete:          " + ('yes' if info.complete else
                                  f'NO, truncated: {info.readable_bytes or 0} of '
                                  f'{info.size_bytes} bytes readable ({info.stop_reason})'),
        f"Topic information: ({len(info.topics)} topics; rate = mean over the topic's span)",
    ]
    for t in info.topics:
        rate = f'{t.rate_hz:8.1f} Hz' if t.rate_hz else '       - Hz'
        lines.append(f"  {t.topic:<{w}} | {t.type} | Count: {t.count:7d} | {rate} | "
                     f"{t.encoding}{_qos_text(t.qos)}")
    lines.append(f"Metadata:          ({len(info.metadata)} records)")
    for name, values in info.metadata.items():
        lines.append(f'  {name}:')
        for key, value in values.items():
            text = json.dumps(value, sort_keys=True, default=str)
            lines.append(f'    {key}: {text if len(text) <= 100 else text[:97] + "..."}')
    if not info.complete:
        lines += ['', f'To make it a valid file: {info.repair_command}']
    return '\n'.join(lines)


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='ct_info', description=__doc__.split('\n')[0])
    ap.add_argument('mcap', help='recording (.mcap)')
    ap.add_argument('--json', action='store_true', help='print the description as JSON')
    args = ap.parse_args(argv)
    try:
        info = recording_info(args.mcap)
    except RecordingError as err:
        print(f'ct_info: {err}', file=sys.stderr)
        return 1
    try:
        print(json.dumps(info.to_json(), indent=2, default=str) if args.json else format_info(info),
              flush=True)
    except BrokenPipeError:  # `ct_info RUN.mcap | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    if not info.complete:
        print(f'ct_info: {args.mcap}: truncated; {repair_hint(args.mcap)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
