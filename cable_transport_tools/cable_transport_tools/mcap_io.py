"""Reading recordings back: decoded messages, run metadata, per-topic summary.

Decoding goes through the ``ros2msg`` schemas embedded in the file (parsed by
``mcap-ros2-support``, compiled to decoders by :mod:`.cdr_decode`), not through the installed
Python message classes, so a recording stays readable without the ROS packages that produced
it. Every tool reads messages through :func:`read_records` (or :func:`read_messages`).

Metadata convention (written by ``ct_record``): MCAP metadata records are string -> string
maps; every value is stored JSON-encoded (``json.dumps``), so numbers, lists and nested
maps survive the round trip. :func:`read_metadata` decodes them (a value that is not valid
JSON, e.g. from another writer, is returned as the raw string).

Bad input: :func:`check_recording` turns a missing file, a file that is not MCAP and a
truncated recording into a :class:`RecordingError` with one line to show the user (for a
truncated file: the ``ct_repair`` command). Every tool calls it before reading and catches
:data:`READ_ERRORS` while reading.
"""
from __future__ import annotations

import dataclasses
import json
import os
import struct
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

from mcap.exceptions import McapError
from mcap.reader import make_reader

from .cdr_decode import DecoderFactory

PathLike = str | os.PathLike[str]

# Name of the record ct_record writes about the run itself (start time, host, topics...).
RUN_RECORD = 'run'
MAGIC = b'\x89MCAP0\r\n'
# What reading a damaged file can raise (mcap's own errors, short reads, bad chunks).
READ_ERRORS = (McapError, struct.error, EOFError, ValueError, KeyError)


class RecordingError(Exception):
    """A recording the tools cannot read; ``str(err)`` is the one line to show."""


class TruncatedRecording(RecordingError):
    """The file starts like MCAP but has no footer (recorder killed, disk full)."""


def repaired_path(path: PathLike) -> Path:
    """Where ``ct_repair PATH`` writes by default: ``NAME.repaired.mcap`` next to it."""
    src = Path(path)
    stem = src.name[:-5] if src.name.endswith('.mcap') else src.name
    return src.with_name(stem + '.repaired.mcap')


def repair_hint(path: PathLike) -> str:
    return f'`ct_repair {path}` writes {repaired_path(path)} with every complete message'


def check_recording(path: PathLike) -> Path:
    """``path`` as a Path if it is a complete MCAP file (magic at both ends).

    Raises:
        RecordingError: missing, a directory, empty, or not MCAP.
        TruncatedRecording: MCAP magic at the start but no footer at the end.
    """
    p = Path(path)
    if not p.exists():
        raise RecordingError(f'{p}: no such file')
    if not p.is_file():
        raise RecordingError(f'{p}: not a file')
    size = p.stat().st_size
    with open(p, 'rb') as f:
        head = f.read(len(MAGIC))
        f.seek(max(0, size - len(MAGIC)))
        tail = f.read(len(MAGIC))
    if head != MAGIC:
        what = 'empty' if size == 0 else 'not an MCAP file (no MCAP magic at its start)'
        raise RecordingError(f'{p}: {what}')
    if size < 2 * len(MAGIC) or tail != MAGIC:
        raise TruncatedRecording(
            f'{p}: truncated MCAP file (no footer: the recorder was killed or the disk filled); '
            + repair_hint(p))
    return p


def damaged(path: PathLike, err: BaseException) -> RecordingError:
    """The RecordingError for a complete-looking file that failed while being read."""
    why = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__
    return RecordingError(f'{path}: damaged MCAP file ({why}); ' + repair_hint(path))


def encode_metadata(values: Mapping[str, Any]) -> dict[str, str]:
    """One metadata record's values as MCAP wants them: str -> JSON text."""
    return {str(k): json.dumps(v, sort_keys=True, default=str) for k, v in values.items()}


def decode_metadata(values: Mapping[str, str]) -> dict[str, Any]:
    """Inverse of :func:`encode_metadata`; non-JSON values come back as the raw string."""
    out: dict[str, Any] = {}
    for key, text in values.items():
        try:
            out[key] = json.loads(text)
        except (TypeError, ValueError):
            out[key] = text
    return out


def read_messages(path: PathLike, topics: Iterable[str] | str | None = None,
                  ) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, msg)`` in log-time order.

    ``msg`` is decoded from the embedded schema (:mod:`.cdr_decode`; attribute access
    like the generated classes: ``msg.header.stamp.sec``; arrays are lists).
    ``topics``: only these topics (default: all). The file must be complete (run
    ``ct_repair`` on a truncated one first).
    """
    for topic, log_ns, _pub_ns, msg in read_records(path, topics):
        yield topic, log_ns, msg


def read_records(path: PathLike, topics: Iterable[str] | str | None = None,
                 ) -> Iterator[tuple[str, int, int, Any]]:
    """Yield ``(topic, log_time_ns, publish_time_ns, msg)`` in log-time order: what
    :func:`read_messages` yields, with the MCAP record's publish time (ct_record: the
    publisher's source timestamp [ns, system clock])."""
    if isinstance(topics, str):
        topics = [topics]
    topic_list = list(topics) if topics is not None else None
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=topic_list, log_time_order=True):
            yield channel.topic, message.log_time, message.publish_time, decoded


def read_metadata(path: PathLike) -> dict[str, dict[str, Any]]:
    """All metadata records of a recording: ``{record name: {key: decoded value}}``.

    Records with the same name (unusual) are merged, later ones winning.
    """
    out: dict[str, dict[str, Any]] = {}
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        for record in reader.iter_metadata():
            out.setdefault(record.name, {}).update(decode_metadata(record.metadata))
    return out


@dataclasses.dataclass(frozen=True)
class TopicSummary:
    """What a recording holds on one topic."""

    topic: str
    type_name: str
    message_count: int


def summarize(path: PathLike) -> dict[str, TopicSummary]:
    """Per-topic type and message count from the file's summary section (fast: no
    message is read). Topics are keyed by name."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    if summary is None:
        raise ValueError(f'{Path(path)} has no summary section (truncated? run ct_repair)')
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out: dict[str, TopicSummary] = {}
    for channel_id, channel in summary.channels.items():
        schema = summary.schemas.get(channel.schema_id)
        previous = out.get(channel.topic)
        count = counts.get(channel_id, 0) + (previous.message_count if previous else 0)
        out[channel.topic] = TopicSummary(
            topic=channel.topic, type_name=schema.name if schema else '',
            message_count=count)
    return out
