"""``ct_foxglove [RUN.mcap]``: watch the graph (or a recording) live in Foxglove.

Serves topics over the Foxglove WebSocket protocol (``foxglove-sdk``'s server; a client asks
for the subprotocol ``foxglove.sdk.v1``, as the Foxglove app does) the way ``foxglove_bridge`` does for ROS 2: every channel carries the
raw CDR bytes of the messages (``encoding: cdr``, nothing decoded or re-encoded) and a
``ros2msg`` schema named ``pkg/msg/Type``: the root ``.msg`` text followed, for every message
type it uses, by a line of ``=`` characters, ``MSG: pkg/msg/Dep`` and that ``.msg`` text (what
rosbag2 writes into MCAP: :func:`cable_transport_tools.schemas.message_definition`).

- live (no file): an rclpy node discovers the graph's topics every second and subscribes to
  each new one with raw subscriptions (best effort, volatile: that matches every publisher);
  a message is forwarded only while a client is subscribed to its channel. Log times are the
  receive times [ns, system clock].
- replay (``RUN.mcap``): the file's own channels and embedded schemas, the messages at their
  recorded spacing (``--rate``, ``--loop``), log times as recorded; the server's time follows
  the playback. Playback starts when the first client subscribes (so nothing is missed).

Open it in Foxglove: "Open connection" -> ``ws://HOST:PORT`` (default ``ws://127.0.0.1:8765``),
then import the layout ``docs/foxglove_layout.json`` (3-D panel with ``/sim/markers``, plots of
the payload error and the cable tensions).
"""
from __future__ import annotations

import argparse
import fnmatch
import signal
import sys
import time
from pathlib import Path
from typing import Any, Callable, Sequence

from .mcap_io import READ_ERRORS, RecordingError, damaged
from .schemas import SchemaError, message_definition

DEFAULT_PORT = 8765
DISCOVER_PERIOD_S = 1.0
# Topics every node has that a viewer does not want (ct_play's and ct_record's defaults alike)
DEFAULT_EXCLUDE = ("/parameter_events",)


def _selected(topic: str, topics: Sequence[str], exclude: Sequence[str]) -> bool:
    return ((not topics or any(fnmatch.fnmatchcase(topic, p) for p in topics))
            and not any(fnmatch.fnmatchcase(topic, p) for p in exclude))


def ros2msg_schema(type_name: str) -> Any:
    """The ``foxglove.Schema`` of an installed message type (ros2msg, dependencies appended)."""
    import foxglove

    return foxglove.Schema(name=type_name, encoding="ros2msg",
                           data=message_definition(type_name).encode())


def start_server(host: str, port: int, *, replay: bool = False) -> tuple[Any, Any]:
    """(server, foxglove context): a server of its own context, so channels of other code in
    this process do not reach it."""
    import foxglove
    from foxglove.websocket import Capability

    ctx = foxglove.Context()
    try:
        server = foxglove.start_server(name="cable_transport ct_foxglove", host=host, port=port,
                                       context=ctx, capabilities=[Capability.Time] if replay else [],
                                       supported_encodings=["cdr"])
    except RuntimeError as err:  # FoxgloveError: the port is taken, no such address
        raise OSError(str(err).removeprefix("FoxgloveError: ")) from None
    return server, ctx


class LiveBridge:
    """Graph topics -> Foxglove channels (see module docstring). Build with an rclpy node."""

    def __init__(self, node: Any, fctx: Any, topics: Sequence[str] = (),
                 exclude: Sequence[str] = DEFAULT_EXCLUDE, log: Callable[[str], None] = print) -> None:
        import foxglove
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.node, self.fctx = node, fctx
        self.topics, self.exclude = list(topics), list(exclude)
        self.log = log
        self.channels: dict[str, Any] = {}
        self.skipped: dict[str, str] = {}
        self._foxglove = foxglove
        self._qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                               durability=DurabilityPolicy.VOLATILE)
        self._subs: list[Any] = []
        self.discover()
        node.create_timer(DISCOVER_PERIOD_S, self.discover)

    def discover(self) -> None:
        from .recorder import _message_class

        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.channels or topic in self.skipped:
                continue
            if not _selected(topic, self.topics, self.exclude):
                continue
            type_name = types[0]
            try:
                cls = _message_class(type_name)
                schema = ros2msg_schema(type_name)
            except (ImportError, AttributeError, SchemaError) as err:
                self.skipped[topic] = str(err)
                self.log(f"ct_foxglove: not serving {topic} [{type_name}]: {err}")
                continue
            ch = self._foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                        context=self.fctx)
            self.channels[topic] = ch

            def forward(data: bytes, _ch: Any = ch) -> None:
                if _ch.has_sinks():
                    _ch.log(bytes(data), log_time=time.time_ns())
            self._subs.append(self.node.create_subscription(cls, topic, forward, self._qos, raw=True))
            self.log(f"ct_foxglove: serving {topic} [{type_name}]")


def serve_live(host: str = "127.0.0.1", port: int = DEFAULT_PORT, topics: Sequence[str] = (),
               exclude: Sequence[str] = DEFAULT_EXCLUDE, duration_s: float | None = None) -> int:
    """Serve the live graph until Ctrl-C (or ``duration_s`` [s, wall]); returns the exit code."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    server, fctx = start_server(host, port)
    print(f"ct_foxglove: serving the live graph on ws://{host}:{server.port}", flush=True)
    rclpy.init()
    node = rclpy.create_node("ct_foxglove", start_parameter_services=False)
    try:
        LiveBridge(node, fctx, topics, exclude, log=lambda s: print(s, flush=True))
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        end = None if duration_s is None else time.monotonic() + duration_s
        while end is None or time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        server.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def file_channels(path: Path, topics: Sequence[str], exclude: Sequence[str], fctx: Any
                  ) -> dict[int, Any]:
    """MCAP channel id -> Foxglove channel with the file's own schema and encoding."""
    import foxglove
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None:
        raise damaged(path, ValueError("no summary section"))
    names = sorted({c.topic for c in summary.channels.values()})
    for pattern in topics:
        if not any(fnmatch.fnmatchcase(t, pattern) for t in names):
            raise RecordingError(f"no topic of {path} matches {pattern!r} (`ct_info {path}` lists them)")
    out: dict[int, Any] = {}
    by_topic: dict[str, Any] = {}
    for cid, c in sorted(summary.channels.items()):
        if not _selected(c.topic, topics, exclude):
            continue
        if c.topic not in by_topic:  # one Foxglove channel per topic
            s = summary.schemas.get(c.schema_id)
            schema = foxglove.Schema(name=s.name, encoding=s.encoding, data=bytes(s.data)) if s else None
            by_topic[c.topic] = foxglove.Channel(c.topic, schema=schema,
                                                 message_encoding=c.message_encoding, context=fctx)
        out[cid] = by_topic[c.topic]
    return out


def serve_file(path: str | Path, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
               topics: Sequence[str] = (), exclude: Sequence[str] = DEFAULT_EXCLUDE,
               rate: float = 1.0, loop: bool = False, wait: bool = True,
               quiet: bool = False) -> int:
    """Replay a recording to Foxglove clients (see module docstring); returns the exit code.

    Raises:
        RecordingError: not a complete recording, a topic pattern matching nothing, bad rate.
    """
    from mcap.reader import make_reader

    from .mcap_io import check_recording

    if not rate > 0:
        raise RecordingError(f"--rate must be > 0, got {rate}")
    p = check_recording(path)
    server, fctx = start_server(host, port, replay=True)
    try:
        try:
            chans = file_channels(p, topics, exclude, fctx)
        except READ_ERRORS as err:
            raise damaged(p, err) from None
        print(f"ct_foxglove: serving {p} on ws://{host}:{server.port} "
              f"({len({c.topic() for c in chans.values()})} topics)"
              + ("; playback starts when a client subscribes" if wait else ""), flush=True)
        while wait and not any(c.has_sinks() for c in chans.values()):
            time.sleep(0.05)
        passes = 0
        while True:
            sent = 0
            with open(p, "rb") as f:
                t0, first = time.monotonic(), None
                for _s, channel, message in make_reader(f).iter_messages(log_time_order=True):
                    ch = chans.get(channel.id)
                    if ch is None:
                        continue
                    first = message.log_time if first is None else first
                    delay = t0 + (message.log_time - first) * 1e-9 / rate - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    ch.log(message.data, log_time=message.log_time)
                    server.broadcast_time(message.log_time)
                    sent += 1
            passes += 1
            if not quiet:
                print(f"ct_foxglove: pass {passes}: {sent} messages", flush=True)
            if not loop:
                break
    except KeyboardInterrupt:
        pass
    except READ_ERRORS as err:
        raise damaged(p, err) from None
    finally:
        server.stop()
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ct_foxglove", description=__doc__.split("\n")[0].strip("`"))
    ap.add_argument("mcap", nargs="?", help="replay this recording instead of the live graph")
    ap.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: every interface)")
    ap.add_argument("--port", type=int, default=DEFAULT_PORT, help="0: any free port (printed)")
    ap.add_argument("--topics", nargs="+", default=[], metavar="GLOB", help="only these topics")
    ap.add_argument("--exclude", nargs="+", default=list(DEFAULT_EXCLUDE), metavar="GLOB")
    ap.add_argument("--rate", type=float, default=1.0, help="replay: speed factor")
    ap.add_argument("--loop", action="store_true", help="replay: start again at the end")
    ap.add_argument("--no-wait", action="store_true",
                    help="replay: start at once, not when the first client subscribes")
    args = ap.parse_args(argv)
    if argv is None:  # the console script: SIGTERM stops it like Ctrl-C (server closed)
        signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        if args.mcap is None:
            return serve_live(args.host, args.port, args.topics, args.exclude)
        return serve_file(args.mcap, args.host, args.port, args.topics, args.exclude,
                          rate=args.rate, loop=args.loop, wait=not args.no_wait)
    except RecordingError as err:
        print(f"ct_foxglove: {err}", file=sys.stderr)
        return 1
    except OSError as err:  # the port is taken, no such interface
        print(f"ct_foxglove: cannot serve on {args.host}:{args.port}: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
