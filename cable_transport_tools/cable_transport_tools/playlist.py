"""What ``ct_play`` plays and when: topic selection, remaps, QoS from the recording, the time
window and the schedule. No ROS in here (the publishing side is :mod:`.play`).

Messages are never decoded: the CDR bytes of the file go out as they are (rosbag2's
``ros2 bag play`` does the same).
"""
from __future__ import annotations

import fnmatch
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Optional, Sequence

import yaml

from .mcap_io import PathLike, RecordingError

_CONSTANT = re.compile(r'^\S+\s+[A-Za-z_]\w*\s*=')
_TOPIC = re.compile(r'^/?[A-Za-z_~{][A-Za-z0-9_/{}~]*$')


class PlayError(RecordingError):
    """Bad ``ct_play`` input (unknown topic, bad remap, ...); ``str(err)`` is the line to show."""


@dataclass(frozen=True)
class PlayQos:
    """The publisher QoS of one topic, from the recorded ``offered_qos_profiles``."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10
    from_recording: bool = False


@dataclass(frozen=True)
class PlayTopic:
    topic: str            # as recorded
    out_topic: str        # as published (after --remap)
    type_name: str        # pkg/msg/Type (the schema name)
    count: int
    qos: PlayQos
    channel_ids: tuple[int, ...]
    has_header: bool = False   # first field std_msgs/Header: the stamp can be read raw


@dataclass
class Playlist:
    path: Path
    topics: list[PlayTopic]
    start_ns: int          # log time where playback starts (first message + --start)
    end_ns: int            # log time where it stops (inclusive)
    first_ns: int          # first message of the file
    last_ns: int           # last message of the file
    skipped: dict[str, str] = field(default_factory=dict)   # topic -> why not played

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """``['/a:=/b', ...]`` -> ``{'/a': '/b'}``.

    Raises:
        PlayError: an item is not ``OLD:=NEW`` with two topic names.
    """
    out: dict[str, str] = {}
    for item in items:
        old, sep, new = item.partition(':=')
        if not sep or not _TOPIC.match(old) or not _TOPIC.match(new):
            raise PlayError(f'bad remap {item!r}: want OLD:=NEW, e.g. /sim/state:=/replay/state')
        out['/' + old.lstrip('/')] = '/' + new.lstrip('/')
    return out


def qos_from_offers(offered_yaml: str) -> PlayQos:
    """The publisher QoS for the recorded offers, as rosbag2 chooses it: reliable only if
    every recorded publisher was, transient local only if every one was; depth the largest
    offered KEEP_LAST depth (10 when none is known). No offers: reliable, volatile, 10."""
    try:
        offers = yaml.safe_load(offered_yaml) if offered_yaml else None
    except yaml.YAMLError:
        offers = None
    offers = [o for o in offers if isinstance(o, dict)] if isinstance(offers, list) else []
    if not offers:
        return PlayQos()
    depths = [int(o.get('depth') or 0) for o in offers if o.get('history') == 'keep_last']
    return PlayQos(reliable=all(o.get('reliability') == 'reliable' for o in offers),
                   transient_local=all(o.get('durability') == 'transient_local' for o in offers),
                   depth=max([d for d in depths if d > 0] or [10]), from_recording=True)


def _matches(topic: str, patterns: Iterable[str]) -> bool:
    return any(fnmatch.fnmatchcase(topic, p) for p in patterns)


def make_playlist(path: PathLike, topics: Sequence[str] = (), exclude: Sequence[str] = (),
                  remaps: Optional[Mapping[str, str]] = None, start_s: float = 0.0,
                  duration_s: Optional[float] = None, always: Sequence[str] = ()) -> Playlist:
    """Which topics of the recording to play, how, and over which window (log time).

    ``topics``/``exclude``: fnmatch patterns on the recorded names (``/uav*/command``);
    every ``topics`` pattern must match a topic. ``always``: topics played whatever the
    patterns say (``/clock`` with ``--clock``). ``start_s``/``duration_s``: offsets from the
    first message [s of log time].

    Raises:
        PlayError: a pattern matches no topic, a bad window.
        RecordingError: the file is not a complete, readable recording.
    """
    from mcap.reader import make_reader

    from .mcap_io import READ_ERRORS, check_recording, damaged

    p = check_recording(path)
    try:
        with open(p, 'rb') as f:
            summary = make_reader(f).get_summary()
    except READ_ERRORS as err:
        raise damaged(p, err) from None
    if summary is None or summary.statistics is None:
        raise damaged(p, ValueError('no summary statistics'))
    names = sorted({ch.topic for ch in summary.channels.values()})
    for pattern in topics:
        if not any(fnmatch.fnmatchcase(t, pattern) for t in names):
            shown = ', '.join(names[:12]) + (', ...' if len(names) > 12 else '')
            raise PlayError(f'no topic of {p} matches {pattern!r} (it has {shown}; `ct_info {p}` lists them)')
    if start_s < 0 or (duration_s is not None and duration_s <= 0):
        raise PlayError(f'--start must be >= 0 and --duration > 0 [s], got {start_s} and {duration_s}')
    remaps = dict(remaps or {})
    for old in remaps:
        if old not in names:
            raise PlayError(f'remap of {old}: the recording has no such topic')
    counts = summary.statistics.channel_message_counts
    by_topic: dict[str, list[Any]] = {}
    for ch in summary.channels.values():
        by_topic.setdefault(ch.topic, []).append(ch)
    chosen, skipped = [], {}
    for topic in names:
        wanted = (not topics or _matches(topic, topics)) and not _matches(topic, exclude)
        if not (wanted or topic in always):
            continue
        chans = by_topic[topic]
        schema = summary.schemas.get(chans[0].schema_id)
        if schema is None or chans[0].message_encoding != 'cdr':
            skipped[topic] = 'no ros2msg schema / not CDR'
            continue
        chosen.append(PlayTopic(
            topic=topic, out_topic=remaps.get(topic, topic), type_name=schema.name,
            count=sum(counts.get(c.id, 0) for c in chans),
            qos=qos_from_offers(chans[0].metadata.get('offered_qos_profiles', '')),
            channel_ids=tuple(c.id for c in chans), has_header=_leading_header(schema.data)))
    first, last = summary.statistics.message_start_time, summary.statistics.message_end_time
    start = first + int(start_s * 1e9)
    end = last if duration_s is None else min(last, start + int(duration_s * 1e9))
    if start > last:
        raise PlayError(f'--start {start_s} s is past the end of the recording '
                        f'({(last - first) * 1e-9:.3f} s long)')
    return Playlist(path=p, topics=chosen, start_ns=start, end_ns=end, first_ns=first,
                    last_ns=last, skipped=skipped)


def _leading_header(schema_data: bytes) -> bool:
    """Is the first field of this ``ros2msg`` definition a ``std_msgs/Header``? (Constants,
    ``TYPE NAME=VALUE``, are not fields.)"""
    for line in schema_data.decode('utf-8', 'replace').splitlines():
        line = line.split('#', 1)[0].strip()
        if line and not _CONSTANT.match(line):
            return line.split()[0] in ('std_msgs/Header', 'std_msgs/msg/Header', 'Header')
    return False


def header_stamp_ns(data: bytes) -> int:
    """``header.stamp`` [ns] of a CDR message whose first field is a std_msgs/Header (read
    from the bytes: sec int32 and nanosec uint32 right after the 4-byte encapsulation)."""
    order = '<' if data[1] & 1 else '>'
    sec, nsec = struct.unpack_from(order + 'iI', data, 4)
    return sec * 1_000_000_000 + nsec


def iter_raw(playlist: Playlist) -> Iterator[tuple[int, int, bytes]]:
    """``(topic index in playlist.topics, log_time_ns, CDR bytes)`` in log-time order over the
    playlist's window; nothing is decoded."""
    from mcap.reader import make_reader

    index = {cid: k for k, t in enumerate(playlist.topics) for cid in t.channel_ids}
    with open(playlist.path, 'rb') as f:
        reader = make_reader(f)
        for _schema, channel, message in reader.iter_messages(
                topics=[t.topic for t in playlist.topics], start_time=playlist.start_ns,
                end_time=playlist.end_ns + 1, log_time_order=True):
            k = index.get(channel.id)
            if k is not None:
                yield k, message.log_time, message.data


class Schedule:
    """When to publish a message recorded at ``log_ns``: the original spacing divided by
    ``rate`` (0: as soon as possible), from the moment :meth:`start` was called. Pausing
    shifts the origin, so the spacing after a pause is the original one again."""

    def __init__(self, rate: float, log_origin_ns: int) -> None:
        if rate < 0:
            raise PlayError(f'--rate must be >= 0, got {rate}')
        self.rate = rate
        self.log_origin_ns = log_origin_ns
        self.wall_origin = 0.0

    def start(self, wall_now: float, log_origin_ns: Optional[int] = None) -> None:
        self.wall_origin = wall_now
        if log_origin_ns is not None:
            self.log_origin_ns = log_origin_ns

    def due(self, log_ns: int) -> float:
        """Wall time [s, same clock as start()] at which to publish ``log_ns``."""
        if self.rate == 0:
            return self.wall_origin
        return self.wall_origin + (log_ns - self.log_origin_ns) * 1e-9 / self.rate

    def shift(self, seconds: float) -> None:
        self.wall_origin += seconds
