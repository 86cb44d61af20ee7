"""ct_repair: make a truncated MCAP recording (recorder killed, disk full) valid again.

The input is read front to back with the non-seeking stream reader (CRCs not checked, no
summary needed); every complete record is kept: schemas, channels, messages of every
complete chunk (and loose messages), metadata and attachments. Reading stops at the first
incomplete record. The output is a fresh, indexed file with a summary and footer.

    ct_repair runs/crashed.mcap                 # writes runs/crashed.repaired.mcap
    ct_repair runs/crashed.mcap fixed.mcap
    ct_repair --in-place runs/crashed.mcap

Exit status 0 if the file was repaired (or was complete already), 1 if nothing could be
read (not an MCAP file).
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path
from typing import IO, Any

from mcap.records import Attachment, Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .mcap_io import repaired_path

PathLike = str | os.PathLike[str]


@dataclasses.dataclass
class RepairReport:
    """What a repair recovered."""

    input: str
    output: str
    was_complete: bool = False       # the input had its footer (nothing was missing)
    stop_reason: str = ''            # why reading stopped early ('' if it reached the footer)
    bytes_total: int = 0
    bytes_recovered: int = 0         # input bytes up to the end of the last complete record
    schemas: int = 0
    channels: int = 0
    metadata: int = 0
    attachments: int = 0
    messages: dict[str, int] = dataclasses.field(default_factory=dict)   # per topic
    first_log_time_ns: int = 0
    last_log_time_ns: int = 0

    @property
    def message_count(self) -> int:
        return sum(self.messages.values())

    def describe(self) -> str:
        lines = [
            f'{self.input} -> {self.output}',
            ('input was complete (footer present)' if self.was_complete else
             f'input truncated: {self.stop_reason}; recovered {self.bytes_recovered} of '
             f'{self.bytes_total} bytes'),
            f'{self.message_count} messages on {len(self.messages)} topics, '
            f'{self.schemas} schemas, {self.channels} channels, {self.metadata} metadata, '
            f'{self.attachments} attachments',
        ]
        lines += [f'  {topic}: {n}' for topic, n in sorted(self.messages.items())]
        return '\n'.join(lines)


class _CountingReader:
    """File wrapper remembering how far the stream reader got."""

    def __init__(self, f: IO[bytes]) -> None:
        self._f = f
        self.pos = 0

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        self.pos += len(data)
        return data

    def readable(self) -> bool:
        return True


class _Copier:
    """Copies the complete records of one or more MCAP streams into one Writer. Schemas and
    channels are identified by their content, so the same topic recorded in two files (a
    recorder restarted into a new file) becomes one channel; identical metadata records are
    written once."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.started = False
        self._schemas: dict[tuple, int] = {}
        self._channels: dict[tuple, int] = {}
        self._metadata: set[tuple] = set()

    def start(self, profile: str = 'ros2', library: str = '') -> None:
        if not self.started:
            lib = f'{library} (repaired by ct_repair)' if library else 'ct_repair'
            self.writer.start(profile=profile, library=lib)
            self.started = True

    def copy(self, f_in: IO[bytes], report: RepairReport) -> None:
        """Every complete record of ``f_in`` (stops at the first incomplete one, said in
        ``report.stop_reason``)."""
        counting = _CountingReader(f_in)
        reader = StreamReader(counting,  # type: ignore[arg-type]
                              skip_magic=False, validate_crcs=False)
        schema_map: dict[int, int] = {}
        channel_map: dict[int, int] = {}
        channel_topic: dict[int, str] = {}
        pending_channels: dict[int, Channel] = {}
        writer = self.writer

        def register_channel(ch: Channel) -> None:
            sid = schema_map.get(ch.schema_id, 0)
            key = (ch.topic, ch.message_encoding, sid, tuple(sorted(ch.metadata.items())))
            if key not in self._channels:
                self._channels[key] = writer.register_channel(
                    topic=ch.topic, message_encoding=ch.message_encoding, schema_id=sid,
                    metadata=dict(ch.metadata))
            channel_map[ch.id] = self._channels[key]
            channel_topic[ch.id] = ch.topic
            report.messages.setdefault(ch.topic, 0)
            report.channels += 1

        try:
            for record in reader.records:
                report.bytes_recovered = counting.pos
                if isinstance(record, Header):
                    self.start(record.profile, record.library)
                    continue
                self.start()
                if isinstance(record, Schema):
                    if record.id not in schema_map and record.id != 0:
                        key = (record.name, record.encoding, bytes(record.data))
                        if key not in self._schemas:
                            self._schemas[key] = writer.register_schema(
                                name=record.name, encoding=record.encoding, data=record.data)
                        schema_map[record.id] = self._schemas[key]
                        report.schemas += 1
                        for ch_id in [c for c, ch in pending_channels.items()
                                      if ch.schema_id == record.id]:
                            register_channel(pending_channels.pop(ch_id))
                elif isinstance(record, Channel):
                    if record.id in channel_map or record.id in pending_channels:
                        continue
                    if record.schema_id == 0 or record.schema_id in schema_map:
                        register_channel(record)
                    else:
                        pending_channels[record.id] = record  # schema comes later
                elif isinstance(record, Message):
                    if record.channel_id not in channel_map:
                        continue  # channel record lost: the bytes cannot be interpreted
                    writer.add_message(channel_id=channel_map[record.channel_id],
                                       log_time=record.log_time, data=record.data,
                                       publish_time=record.publish_time,
                                       sequence=record.sequence)
                    report.messages[channel_topic[record.channel_id]] += 1
                    report.last_log_time_ns = max(report.last_log_time_ns, record.log_time)
                    if not report.first_log_time_ns or record.log_time < report.first_log_time_ns:
                        report.first_log_time_ns = record.log_time
                elif isinstance(record, Metadata):
                    key = (record.name, tuple(sorted(record.metadata.items())))
                    if key not in self._metadata:
                        self._metadata.add(key)
                        writer.add_metadata(record.name, dict(record.metadata))
                    report.metadata += 1
                elif isinstance(record, Attachment):
                    writer.add_attachment(create_time=record.create_time,
                                          log_time=record.log_time, name=record.name,
                                          media_type=record.media_type, data=record.data)
                    report.attachments += 1
                elif isinstance(record, Footer):
                    report.was_complete = True
                    report.bytes_recovered = report.bytes_total
        except Exception as err:  # noqa: BLE001  (McapError, struct.error, zstd errors...)
            # Anything from here on is the incomplete tail (a truncated chunk can also fail
            # inside the decompressor with its own exception type).
            report.stop_reason = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__


_COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}


def repair(src: PathLike, dst: PathLike, compression: str = 'zstd') -> RepairReport:
    """Copy every complete record of ``src`` into a new valid MCAP file ``dst``.

    Raises:
        ValueError: ``src`` and ``dst`` are the same file, or ``src`` is not an MCAP file
            (bad or missing magic).
    """
    return join([src], dst, compression)[0]


def join(parts: list[PathLike], dst: PathLike, compression: str = 'zstd') -> list[RepairReport]:
    """Every complete record of each of ``parts`` (complete or truncated), in order, into one
    valid MCAP file ``dst`` (e.g. the files of a recorder that was restarted after it died);
    one RepairReport per part.

    Raises:
        ValueError: ``dst`` is one of the parts, or a part is not an MCAP file.
    """
    dst = Path(dst)
    srcs = [Path(p) for p in parts]
    if dst.exists() and any(p.resolve() == dst.resolve() for p in srcs):
        raise ValueError('output must differ from input (use --in-place)')
    reports = []
    with open(dst, 'wb') as f_out:
        copier = _Copier(Writer(f_out, compression=_COMPRESSION[compression]))
        for src in srcs:
            report = RepairReport(input=str(src), output=str(dst), bytes_total=src.stat().st_size)
            with open(src, 'rb') as f_in:
                copier.copy(f_in, report)
            if report.bytes_recovered == 0 and not report.was_complete and not report.message_count:
                if not copier.started or len(srcs) == 1:
                    f_out.close()
                    dst.unlink(missing_ok=True)
                    raise ValueError(f'{src} is not an MCAP file ({report.stop_reason})')
            reports.append(report)
        if not copier.started:
            f_out.close()
            dst.unlink(missing_ok=True)
            raise ValueError(f'{srcs[0]} is not an MCAP file')
        copier.writer.finish()
    return reports


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='ct_repair', description='Recover every complete message of a truncated MCAP '
        'file into a valid one (schemas, channels, metadata kept).')
    parser.add_argument('input', help='truncated (or complete) MCAP file')
    parser.add_argument('output', nargs='?',
                        help='repaired file (default: INPUT with suffix .repaired.mcap)')
    parser.add_argument('--in-place', action='store_true', help='replace INPUT')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default='zstd')
    args = parser.parse_args(argv)
    src = Path(args.input)
    if not src.is_file():
        print(f'ct_repair: {src}: no such file', file=sys.stderr)
        return 2
    if args.in_place and args.output:
        parser.error('--in-place takes no OUTPUT')
    if args.in_place:
        dst = src.with_name(src.name + '.ct_repair.tmp')
    elif args.output:
        dst = Path(args.output)
    else:
        dst = repaired_path(src)
    try:
        report = repair(src, dst, compression=args.compression)
    except ValueError as err:
        print(f'ct_repair: {err}', file=sys.stderr)
        return 1
    if args.in_place:
        os.replace(dst, src)
        report.output = str(src)
    print(report.describe())
    return 0


if __name__ == '__main__':
    sys.exit(main())
