"""ct_record: record every topic (or a chosen list) to a rosbag2-compatible MCAP file.

Subscriptions are generic (``raw=True``: the CDR bytes are written as received, nothing is
deserialized). Schemas are the full ``ros2msg`` definitions (:mod:`.schemas`), channels are
``cdr`` with rosbag2's ``offered_qos_profiles`` channel metadata, the header profile is
``ros2``: ``ros2 bag``, Foxglove, ``mcap-ros2-support`` and ``rosbags`` read the files.

Times: ``log_time`` = reception time [ns, system clock] from the middleware,
``publish_time`` = the publisher's source timestamp [ns] (what rosbag2 Jazzy writes as its
send time), ``sequence`` = the publication sequence number (mod 2^32).

Crash safety: a timer finishes the current chunk and flushes the file every
``flush_period_s`` (0.2 s), so a SIGKILL loses at most the messages of the last period
(``ct_repair`` makes the truncated file valid again). SIGINT/SIGTERM finish the file
(summary section, footer).

Usage (plain options are shorthands for the ROS parameters)::

    ct_record -o runs/hover.mcap                      # every topic
    ct_record -o out.mcap /sim/state /tensions        # only these
    ct_record -o out.mcap -x /sim/markers --metadata-file scenario.yaml
    ct_record --ros-args -p output:=out.mcap -p "exclude:=['/sim/markers']"
"""
from __future__ import annotations

import argparse
import fnmatch
import datetime as _dt
import importlib
import json
import os
import signal
import socket
import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import yaml
from mcap.writer import CompressionType, Writer

from . import schemas
from .mcap_io import RUN_RECORD, encode_metadata

PROFILE = 'ros2'
LIBRARY = 'cable_transport_tools/ct_record'
_COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}


# ------------------------------------------------------------------------------- metadata
def load_metadata(metadata_json: str = '', metadata_file: str = '') -> dict[str, dict[str, Any]]:
    """Run metadata records from a YAML/JSON file and/or a JSON string (the string wins).

    Top-level keys whose value is a mapping become records of that name (``scenario``,
    ``parameters``, ...); other top-level values go into the ``run`` record.

    Raises:
        ValueError: the file or string is not a mapping / not valid YAML or JSON.
    """
    records: dict[str, dict[str, Any]] = {}
    sources: list[tuple[str, Any]] = []
    if metadata_file:
        with open(metadata_file, encoding='utf-8') as f:
            sources.append((metadata_file, yaml.safe_load(f)))
    if metadata_json:
        try:
            sources.append(('metadata_json', json.loads(metadata_json)))
        except ValueError as err:
            raise ValueError(f'metadata_json is not valid JSON: {err}') from None
    for origin, doc in sources:
        if doc is None:
            continue
        if not isinstance(doc, dict):
            raise ValueError(f'{origin}: run metadata must be a mapping, got {type(doc).__name__}')
        for key, value in doc.items():
            if isinstance(value, dict):
                records.setdefault(str(key), {}).update({str(k): v for k, v in value.items()})
            else:
                records.setdefault(RUN_RECORD, {})[str(key)] = value
    return records


def qos_profiles_yaml(profiles: Sequence[Any]) -> str:
    """Publishers' QoS as rosbag2's ``offered_qos_profiles`` YAML (channel metadata)."""
    def duration(d: Any) -> dict[str, int]:
        ns = d.nanoseconds
        return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}

    items = []
    for q in profiles:
        items.append({
            'history': q.history.name.lower(), 'depth': int(q.depth),
            'reliability': q.reliability.name.lower(), 'durability': q.durability.name.lower(),
            'deadline': duration(q.deadline), 'lifespan': duration(q.lifespan),
            'liveliness': q.liveliness.name.lower(),
            'liveliness_lease_duration': duration(q.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(q.avoid_ros_namespace_conventions),
        })
    return yaml.safe_dump(items, sort_keys=False)


# ------------------------------------------------------------------------------- file sink
class McapSink:
    """A rosbag2-compatible MCAP file being written (no ROS in here).

    Keeps per-topic counters; :meth:`flush` finishes the open chunk and pushes the bytes
    to the OS (survives SIGKILL of this process, not a power cut: no fsync).
    """

    def __init__(self, path: str | os.PathLike[str], chunk_size: int = 256 * 1024,
                 compression: str = 'zstd') -> None:
        if compression not in _COMPRESSION:
            raise ValueError(
                f'compression must be one of {sorted(_COMPRESSION)}, got {compression!r}')
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, 'wb')
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=_COMPRESSION[compression])
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schema_ids: dict[str, int] = {}
        self.channels: dict[str, int] = {}       # topic -> channel id
        self.message_counts: dict[str, int] = {}
        self.byte_counts: dict[str, int] = {}
        self.closed = False

    def add_metadata(self, name: str, values: Mapping[str, Any]) -> None:
        self._writer.add_metadata(name, encode_metadata(values))

    def add_channel(self, topic: str, type_name: str, qos_yaml: str = '') -> int:
        """Register ``topic`` (schema registered once per type); returns the channel id.

        Raises:
            schemas.SchemaError: the type's definition is not installed.
        """
        if topic in self.channels:
            return self.channels[topic]
        schema_id = self._schema_ids.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding='ros2msg', data=schemas.schema_bytes(type_name))
            self._schema_ids[type_name] = schema_id
        metadata = {'offered_qos_profiles': qos_yaml} if qos_yaml else {}
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding='cdr', schema_id=schema_id, metadata=metadata)
        self.channels[topic] = channel_id
        self.message_counts[topic] = 0
        self.byte_counts[topic] = 0
        return channel_id

    def write(self, topic: str, channel_id: int, data: bytes, log_time: int,
              publish_time: int, sequence: int = 0) -> None:
        self._writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                 publish_time=publish_time, sequence=sequence & 0xFFFFFFFF)
        self.message_counts[topic] += 1
        self.byte_counts[topic] += len(data)

    def flush(self) -> None:
        if not self.closed:
            self._writer.flush()

    def close(self) -> None:
        """Finish the file (summary, footer, magic) and close it. Idempotent."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()


# ------------------------------------------------------------------------------- the node
def _message_class(type_name: str) -> Any:
    pkg, kind, name = schemas.split_type_name(type_name)
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def make_recorder_node(**node_kwargs: Any) -> Any:
    """Build the ``recorder`` node (rclpy imported here so the sink stays ROS-free)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rcl_interfaces.msg import ParameterType
    from rclpy.exceptions import ParameterUninitializedException
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                           qos_profile_sensor_data)

    class Recorder(Node):
        """Generic MCAP recorder node (see the module docstring)."""

        def __init__(self) -> None:
            super().__init__('recorder', **node_kwargs)
            ro = dict(read_only=True)
            stamp = _dt.datetime.now().strftime('%Y%m%d_%H%M%S')
            self.declare_parameter('output', f'runs/run_{stamp}.mcap', ParameterDescriptor(
                description='MCAP file to write (parent directories are created)', **ro))
            for name, what in (('topics', 'topics to record (empty: every topic discovered)'),
                               ('exclude', 'topics never to record (fnmatch patterns, e.g. /uav*/command)')):
                self.declare_parameter(name, Parameter.Type.STRING_ARRAY, ParameterDescriptor(
                    description=what, type=ParameterType.PARAMETER_STRING_ARRAY, **ro))
            self.declare_parameter('metadata_json', '', ParameterDescriptor(
                description='run metadata as a JSON object (records by top-level key)', **ro))
            self.declare_parameter('metadata_file', '', ParameterDescriptor(
                description='YAML/JSON file with run metadata (scenario, parameters)', **ro))
            self.declare_parameter('flush_period_s', 0.2, ParameterDescriptor(
                description='finish the chunk and flush the file this often [s] '
                            '(bounds what a SIGKILL loses)',
                floating_point_range=[FloatingPointRange(from_value=0.01, to_value=0.5)], **ro))
            self.declare_parameter('discovery_period_s', 0.25, ParameterDescriptor(
                description='graph poll period for new topics [s]',
                floating_point_range=[FloatingPointRange(from_value=0.05, to_value=10.0)], **ro))
            self.declare_parameter('chunk_size', 256 * 1024, ParameterDescriptor(
                description='maximum uncompressed chunk size [bytes]',
                integer_range=[IntegerRange(from_value=1024, to_value=64 * 1024 * 1024)], **ro))
            self.declare_parameter('compression', 'zstd', ParameterDescriptor(
                description='chunk compression: zstd, lz4 or none', **ro))
            self.declare_parameter('overwrite', False, ParameterDescriptor(
                description='replace an existing output file (default: refuse)', **ro))
            self.declare_parameter('queue_depth', 100, ParameterDescriptor(
                description='KEEP_LAST depth of every recording subscription',
                integer_range=[IntegerRange(from_value=1, to_value=100000)], **ro))

            p = self.get_parameter
            self._wanted = set(self._string_array('topics'))
            self._excluded = set(self._string_array('exclude'))
            self._depth = p('queue_depth').value
            records = load_metadata(p('metadata_json').value, p('metadata_file').value)
            if Path(p('output').value).exists() and not p('overwrite').value:
                raise FileExistsError(f"{p('output').value} exists (overwrite:=true to replace)")
            self.sink = McapSink(p('output').value, chunk_size=p('chunk_size').value,
                                 compression=p('compression').value)
            run = {
                'start_time_ns': time.time_ns(),
                'start_time_iso': _dt.datetime.now(_dt.timezone.utc).isoformat(),
                'host': socket.gethostname(),
                'ros_domain_id': int(os.environ.get('ROS_DOMAIN_ID', '0') or 0),
                'topics': sorted(self._wanted), 'exclude': sorted(self._excluded),
                'output': str(self.sink.path), 'argv': sys.argv,
            }
            run.update(records.pop(RUN_RECORD, {}))
            self.sink.add_metadata(RUN_RECORD, run)
            for name, values in records.items():
                self.sink.add_metadata(name, values)
            self.sink.flush()

            self._subs: dict[str, Any] = {}
            self._skipped: set[str] = set()
            self._diag_pub = self.create_publisher(
                DiagnosticArray, '~/diagnostics', qos_profile_sensor_data)
            self._diag = (DiagnosticArray, DiagnosticStatus, KeyValue)
            self._qos = (QoSProfile, HistoryPolicy, ReliabilityPolicy, DurabilityPolicy)
            self._last_flush = time.monotonic()
            self.create_timer(p('flush_period_s').value, self._flush)
            self.create_timer(p('discovery_period_s').value, self._discover)
            self.create_timer(1.0, self._publish_diagnostics)
            self._seen_publishers: dict[str, set[str]] = {}  # topic -> publishing nodes seen
            self._discover()
            self.get_logger().info(f'recording to {self.sink.path}')

        def _string_array(self, name: str) -> list[str]:
            try:
                return [t for t in (self.get_parameter(name).value or []) if t]
            except ParameterUninitializedException:
                return []

        # -- discovery and QoS matching
        def _discover(self) -> None:
            for topic, types in self.get_topic_names_and_types():
                if topic in self._subs or topic in self._skipped or any(
                        fnmatch.fnmatchcase(topic, pattern) for pattern in self._excluded):
                    continue
                if self._wanted and topic not in self._wanted:
                    continue
                publishers = self.get_publishers_info_by_topic(topic)
                if not publishers:
                    continue  # QoS is chosen from the publishers' offers: wait for one
                self._subscribe(topic, types, [info.qos_profile for info in publishers])

        def _subscription_qos(self, offered: Sequence[Any]) -> Any:
            """Match the offers (as rosbag2 does): reliable only if every publisher is,
            transient local only if every publisher is (then late-joiners get the latched
            samples)."""
            QoSProfile, History, Reliability, Durability = self._qos
            reliable = all(q.reliability == Reliability.RELIABLE for q in offered)
            latched = all(q.durability == Durability.TRANSIENT_LOCAL for q in offered)
            return QoSProfile(
                history=History.KEEP_LAST, depth=self._depth,
                reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
                durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE)

        def _subscribe(self, topic: str, types: Sequence[str], offered: Sequence[Any]) -> None:
            type_name = types[0]
            if len(types) > 1:
                self.get_logger().warning(
                    f'{topic} has several types {types}; recording {type_name}')
            try:
                msg_class = _message_class(type_name)
                channel_id = self.sink.add_channel(topic, type_name, qos_profiles_yaml(offered))
            except (ImportError, AttributeError, schemas.SchemaError) as err:
                self.get_logger().error(f'not recording {topic} [{type_name}]: {err}')
                self._skipped.add(topic)
                return
            write = self.sink.write

            def on_message(data: bytes, info: Mapping[str, Any], _t: str = topic,
                           _c: int = channel_id, _w: Callable[..., None] = write) -> None:
                received = info.get('received_timestamp') or time.time_ns()
                _w(_t, _c, data, received, info.get('source_timestamp') or received,
                   info.get('publication_sequence_number') or 0)

            qos = self._subscription_qos(offered)
            self._subs[topic] = self.create_subscription(
                msg_class, topic, on_message, qos, raw=True)
            self.get_logger().info(
                f'recording {topic} [{type_name}] {qos.reliability.name.lower()}'
                f' {qos.durability.name.lower()}')

        # -- file and diagnostics
        def _flush(self) -> None:
            self.sink.flush()
            self._last_flush = time.monotonic()

        def _note_publishers(self) -> None:
            """Remember every node that published on a recorded topic (the ``end`` record's
            ``publishers``: a report can then say that a topic had a second publisher)."""
            for topic in self._subs:
                seen = self._seen_publishers.setdefault(topic, set())
                for info in self.get_publishers_info_by_topic(topic):
                    if 'UNKNOWN' in info.node_name:  # not discovered yet (or just gone)
                        continue
                    ns = info.node_namespace.rstrip('/')
                    seen.add(f'{ns}/{info.node_name}')

        def _publish_diagnostics(self) -> None:
            self._note_publishers()
            DiagnosticArray, DiagnosticStatus, KeyValue = self._diag
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            total = DiagnosticStatus(level=DiagnosticStatus.OK, name='recorder',
                                     hardware_id=str(self.sink.path), message='recording')
            total.values = [
                KeyValue(key='topics', value=str(len(self._subs))),
                KeyValue(key='messages', value=str(sum(self.sink.message_counts.values()))),
                KeyValue(key='bytes', value=str(sum(self.sink.byte_counts.values()))),
                KeyValue(key='skipped_topics', value=','.join(sorted(self._skipped))),
            ]
            arr.status.append(total)
            for topic in sorted(self.sink.message_counts):
                arr.status.append(DiagnosticStatus(
                    level=DiagnosticStatus.OK, name=f'recorder: {topic}', message='',
                    hardware_id=str(self.sink.path), values=[
                        KeyValue(key='messages', value=str(self.sink.message_counts[topic])),
                        KeyValue(key='bytes', value=str(self.sink.byte_counts[topic]))]))
            self._diag_pub.publish(arr)

        def close(self) -> None:
            """Finish the MCAP file (with an ``end`` metadata record of the counts)."""
            if self.sink.closed:
                return
            for sub in list(self._subs.values()):
                self.destroy_subscription(sub)
            self._subs.clear()
            try:
                self._note_publishers()
            except Exception:  # noqa: BLE001 - the context may be gone after a signal
                pass
            self.sink.add_metadata('end', {
                'end_time_ns': time.time_ns(),
                'message_counts': dict(self.sink.message_counts),
                'byte_counts': dict(self.sink.byte_counts),
                'publishers': {t: sorted(p) for t, p in sorted(self._seen_publishers.items())}})
            self.sink.close()
            counts = self.sink.message_counts
            silent = sorted(t for t, n in counts.items() if n == 0)
            # print, not the logger: after SIGINT the context (and /rosout) is gone
            print(f'[recorder] wrote {sum(counts.values())} messages on '
                  f'{len(counts) - len(silent)} topics to {self.sink.path}'
                  + (f' ({len(silent)} more subscribed, no message: {", ".join(silent)})'
                     if silent else ''), file=sys.stderr, flush=True)

    return Recorder()


# ------------------------------------------------------------------------------- main
def _parameter_args(argv: Sequence[str]) -> list[str]:
    """Translate the plain command-line shorthands into ``--ros-args -p`` overrides."""
    parser = argparse.ArgumentParser(prog='ct_record', description=__doc__.split('\n\n')[0])
    parser.add_argument('topics', nargs='*', help='topics to record (default: all)')
    parser.add_argument('-o', '--output', help='MCAP file to write')
    parser.add_argument('-x', '--exclude', action='append', default=[], help='topic to skip')
    parser.add_argument('--metadata-file', help='YAML/JSON run metadata (scenario, parameters)')
    parser.add_argument('--metadata-json', help='run metadata as a JSON object')
    parser.add_argument('--overwrite', action='store_true', help='replace an existing OUTPUT')
    args = parser.parse_args(argv)
    out: list[str] = []
    if args.output:
        out += ['-p', f'output:={args.output}']
    if args.topics:
        out += ['-p', f'topics:={json.dumps(args.topics)}']
    if args.exclude:
        out += ['-p', f'exclude:={json.dumps(args.exclude)}']
    if args.overwrite:
        out += ['-p', 'overwrite:=true']
    if args.metadata_file:
        out += ['-p', f'metadata_file:={args.metadata_file}']
    if args.metadata_json:
        # yaml-quoted so the parameter parser keeps it a string
        out += ['-p', f'metadata_json:={json.dumps(args.metadata_json)}']
    return out


BATCH_S = 0.02  # [s] wait this long before each wait (see _batching_executor); << 0.5 s


def _batching_executor(base: type) -> type:
    """An executor that lets messages pile up for BATCH_S before each wait.

    Every wake-up re-arms the wait set (one entry per subscription and timer) and costs a
    context switch; a recorder subscribed to every topic of the graph otherwise wakes for
    nearly every single message (with rclpy's own executor that cost about 200 us per message
    at ~30 subscriptions). Latency does not matter to a recorder (receive stamps come from the
    middleware) and the subscriptions keep up to their queue depth meanwhile, so one short
    sleep per wait serves a whole batch: at 100 Hz with ~7 messages per tick, 20 ms gather
    ~14 messages, well inside the default depth.
    """

    class BatchingExecutor(base):  # type: ignore[misc, valid-type]
        def spin_once(self, timeout_sec: Any = None) -> None:
            time.sleep(BATCH_S)
            super().spin_once(timeout_sec)

    return BatchingExecutor


def main(argv: Sequence[str] | None = None) -> int:
    import rclpy
    from cable_transport_ros.executor import LeanExecutor
    from rclpy.executors import ExternalShutdownException
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    extra = _parameter_args(remove_ros_args(argv)[1:])
    args = argv + (['--ros-args'] + extra if extra else [])
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = make_recorder_node()
        executor = _batching_executor(LeanExecutor)()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (FileExistsError, ValueError, OSError) as err:  # bad output path or metadata
        print(f'ct_record: {err}', file=sys.stderr, flush=True)
        status = 1
    finally:
        # A second SIGINT/SIGTERM must not interrupt finishing the file.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
