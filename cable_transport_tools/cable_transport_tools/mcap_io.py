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
                 log_time_order: bool = True) -> Iterator[tuple[str, int, int, Any]]:
    """Yield ``(topic, log_time_ns, publish_time_ns, msg)`` in log-time order: what
    :func:`read_messages` yields, with the MCAP record's publish time (ct_record: the
    publisher's source timestamp [ns, system clock]).

    ``log_time_order=False``: in the order of the file instead (ct_record writes in the order
    it received; cheaper: the reader's merge by log time was a third of ct_report's reading
    of the make-demo run)."""
    if isinstance(topics, str):
        topics = [topics]
    topic_list = list(topics) if topics is not None else None
    if not log_time_order:
        yield from _records_in_file_order(path, topic_list)
        return
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=topic_list, log_time_order=True):
            yield channel.topic, message.log_time, message.publish_time, decoded


_CHUNK_HEAD = struct.Struct('<BQQQQI')      # opcode, length, start, end, uncompressed size, crc
_RECORD_HEAD = struct.Struct('<BQ')         # opcode, length
_MESSAGE_HEAD = struct.Struct('<HIQQ')      # channel id, sequence, log time, publish time
_MESSAGE_OP = 0x05


def _records_in_file_order(path: PathLike, topics: list[str] | None
                           ) -> Iterator[tuple[str, int, int, Any]]:
    """:func:`read_records` in file order through the summary's chunk index: chunks that
    hold none of the wanted channels are not read, and message records are split with one
    ``struct`` call each (the ``mcap`` reader parses every record of every chunk into objects).
    A file without a chunk index goes through the ``mcap`` reader."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
        if summary is None or not summary.chunk_indexes:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _s, channel, message, decoded in reader.iter_decoded_messages(
                    topics=topics, log_time_order=False):
                yield channel.topic, message.log_time, message.publish_time, decoded
            return
        factory = DecoderFactory()
        wanted: dict[int, tuple[str, Any]] = {}
        for cid, ch in summary.channels.items():
            if topics is None or ch.topic in topics:
                dec = factory.decoder_for(ch.message_encoding, summary.schemas.get(ch.schema_id))
                if dec is None:
                    raise McapError(f'no decoder for topic {ch.topic} ({ch.message_encoding})')
                wanted[cid] = (ch.topic, dec)
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            if not any(cid in wanted for cid in ci.message_index_offsets):
                continue
            stream.seek(ci.chunk_start_offset)
            raw = stream.read(ci.chunk_length)
            op, _ln, _t0, _t1, size, _crc = _CHUNK_HEAD.unpack_from(raw, 0)
            pos = _CHUNK_HEAD.size
            (clen,) = struct.unpack_from('<I', raw, pos)
            compression = raw[pos + 4:pos + 4 + clen].decode()
            pos += 4 + clen
            (dlen,) = struct.unpack_from('<Q', raw, pos)
            data = raw[pos + 8:pos + 8 + dlen]
            if op != 0x06 or len(data) != dlen:
                raise McapError(f'bad chunk record at offset {ci.chunk_start_offset}')
            buf = _decompress(compression, data, size)
            pos, end = 0, len(buf)
            while pos < end:
                rop, rlen = _RECORD_HEAD.unpack_from(buf, pos)
                body = pos + 9
                if rop == _MESSAGE_OP:
                    cid, _seq, log_ns, pub_ns = _MESSAGE_HEAD.unpack_from(buf, body)
                    hit = wanted.get(cid)
                    if hit is not None:
                        yield hit[0], log_ns, pub_ns, hit[1](buf[body + 22:body + rlen])
                pos = body + rlen


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        import lz4.frame

        return lz4.frame.decompress(data)
    raise McapError(f'unsupported chunk compression {compression!r}')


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
