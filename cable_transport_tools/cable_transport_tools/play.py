"""ct_play RUN.mcap: republish a recording into a live graph, like ``ros2 bag play``.

    ct_play runs/x.mcap                                  # every topic, original timing
    ct_play runs/x.mcap --rate 2 --topics '/sim/*' --exclude /sim/markers
    ct_play runs/x.mcap --clock                          # /clock from the recording
    ct_play runs/x.mcap --remap /sim/state:=/replay/state --start 10 --duration 5 --loop
    ct_play runs/x.mcap --rate 0                         # as fast as the subscribers take it

Timing: message i goes out at t0 + (log_time_i - log_time_first) / rate (log times are the
recorder's receive times). ``--rate 0`` publishes back to back and, every 400 messages, waits
until the reliable subscribers' middleware has acknowledged what was sent (acknowledged is
received, not processed: a subscriber whose callbacks are slower than the player loses samples
once its KEEP_LAST queue is full, as with ``ros2 bag play``; rclpy's SingleThreadedExecutor,
one callback per ``spin_once``, is such a subscriber for a whole demo run at depth 1000). The CDR bytes of the file go out as they are (no decode; the message classes
are only needed to create the publishers). QoS per topic comes from the recording's
``offered_qos_profiles`` (reliable / transient local only if every recorded publisher was).
Its writers send FastDDS heartbeats every 5 ms (the graph's profile with that added, unless
the user named a profile in FASTRTPS_DEFAULT_PROFILES_FILE), so acknowledgements come quickly.

``--clock``: the recording's ``/clock`` (the simulator's time) is played even if the topic
patterns leave it out, so ``use_sim_time`` nodes follow the replayed sim time; a recording
without ``/clock`` gets one generated from its log times at ``--clock-rate`` Hz (what
``ros2 bag play --clock`` does).

``--by-stamp``: each message goes out on the first live ``/clock`` after its ``header.stamp``
(re-flying a recorded pilot's /joy into a new run of the scenario, whatever its pace).

On a terminal: space pauses and resumes, ``s`` publishes the next message while paused.
Bad input (missing file, not MCAP, truncated, unknown topic, message type not installed,
bad remap) is one line on stderr and exit status 1.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import select
import statistics
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

from . import dds_profile
from .mcap_io import RecordingError
from .playlist import Playlist, PlayError, Schedule, iter_raw, make_playlist, parse_remaps

# --rate 0: wait for acknowledgements every ACK_EVERY messages; meanwhile the writers keep the
# last RATE0_WRITER_DEPTH (> ACK_EVERY) samples, so none is overwritten before it is acknowledged
# (a writer's history depth is not matched against the readers'). One wait costs 10-20 ms on the
# shared 2 cores whatever it waits for (heartbeat, the reader's response delay, CPU): every 50
# messages, 17.3 s of a 23.6 s --rate 0 of the 118 s make-demo run (91639 messages, 1833 waits)
# went into waiting; every 400 the same run plays in 9.1 s, everything delivered to a
# LeanExecutor subscriber (bench/bench_tools.py).
ACK_EVERY = 400
RATE0_WRITER_DEPTH = 500
ACK_TIMEOUT_S = 2.0
WAIT_SUBSCRIBERS_S = 10.0


@dataclass
class PlayReport:
    """What a playback did."""

    published: dict[str, int] = field(default_factory=dict)   # per published topic
    loops: int = 0
    wall_s: float = 0.0
    log_span_s: float = 0.0         # recording time covered by one pass [s]
    lateness_ms: list[float] = field(default_factory=list)   # publish time - due time

    @property
    def message_count(self) -> int:
        return sum(self.published.values())

    def describe(self) -> str:
        late = (f', publish-time error median {statistics.median(self.lateness_ms):.3f} ms, '
                f'max {max(self.lateness_ms):.3f} ms' if self.lateness_ms else '')
        speed = (self.log_span_s * max(self.loops, 1) / self.wall_s) if self.wall_s > 0 else 0.0
        return (f'played {self.message_count} messages on {len(self.published)} topics in '
                f'{self.wall_s:.2f} s ({speed:.2f} x the recording\'s time){late}')


class _Keys:
    """Space = pause/resume, s = step, on a terminal (cbreak mode, restored at exit)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled and sys.stdin.isatty()
        self._saved: Any = None

    def __enter__(self) -> '_Keys':
        if self.enabled:
            import termios
            import tty

            self._saved = termios.tcgetattr(sys.stdin)
            tty.setcbreak(sys.stdin.fileno())
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._saved is not None:
            import termios

            termios.tcsetattr(sys.stdin, termios.TCSADRAIN, self._saved)

    def read(self, timeout: float) -> str:
        """One key, or '' after ``timeout`` [s] (just sleeps when not on a terminal)."""
        if not self.enabled:
            if timeout > 0:
                time.sleep(timeout)
            return ''
        ready, _, _ = select.select([sys.stdin], [], [], max(0.0, timeout))
        return sys.stdin.read(1) if ready else ''


def _qos_profile(q: Any, min_depth: int = 0) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max(q.depth, min_depth),
        reliability=ReliabilityPolicy.RELIABLE if q.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q.transient_local
                    else DurabilityPolicy.VOLATILE))


def message_classes(playlist: Playlist) -> list[type]:
    """The installed message class of every topic (publishers need one; the bytes are not
    decoded with it).

    Raises:
        PlayError: a type is not installed here.
    """
    from .recorder import _message_class

    out = []
    for t in playlist.topics:
        try:
            out.append(_message_class(t.type_name))
        except (ImportError, AttributeError, ValueError, LookupError):
            raise PlayError(f'{t.topic} has type {t.type_name}, which is not installed here; '
                            f'--exclude {t.topic} plays the rest') from None
    return out


def play(node: Any, playlist: Playlist, *, rate: float = 1.0, loop: bool = False,
         clock_rate_hz: float = 0.0, wait_subscribers: bool = False, keys: bool = False,
         progress: Optional[Any] = None, should_stop: Any = lambda: False) -> PlayReport:
    """Publish ``playlist`` from ``node`` (an rclpy Node whose context is up).

    ``clock_rate_hz`` > 0: also publish /clock from the log times (for recordings without a
    /clock topic). ``progress(report, log_ns)`` is called about once a second.
    """
    from rosgraph_msgs.msg import Clock

    pubs = [node.create_publisher(cls, t.out_topic, _qos_profile(t.qos, RATE0_WRITER_DEPTH if rate == 0 else 0))
            for cls, t in zip(message_classes(playlist), playlist.topics)]
    clock_pub = node.create_publisher(Clock, '/clock', 10) if clock_rate_hz > 0 else None
    report = PlayReport(published={t.out_topic: 0 for t in playlist.topics},
                        log_span_s=(playlist.end_ns - playlist.start_ns) * 1e-9)
    if wait_subscribers:
        deadline = time.monotonic() + WAIT_SUBSCRIBERS_S
        while time.monotonic() < deadline and not all(p.get_subscription_count() for p in pubs):
            time.sleep(0.02)
        time.sleep(0.5)  # let the subscriber side see the match too (volatile: else lost)
    schedule = Schedule(rate, playlist.start_ns)
    reliable = [p for p, t in zip(pubs, playlist.topics) if t.qos.reliable]
    t_begin = time.perf_counter()
    last_progress = t_begin
    clock_next = 0.0
    paused = step = False
    with _Keys(keys) as kb:
        while True:
            schedule.start(time.perf_counter(), playlist.start_ns)
            since_ack = 0
            for k, log_ns, data in iter_raw(playlist):
                due = schedule.due(log_ns)
                while True:  # wait for the due time; keys, /clock and progress meanwhile
                    now = time.perf_counter()
                    if clock_pub is not None and now >= clock_next and not paused:
                        t_log = playlist.start_ns + (now - schedule.wall_origin) * rate * 1e9
                        ns = int(min(t_log, log_ns))
                        clock_pub.publish(Clock(clock=_time_msg(ns)))
                        clock_next = now + 1.0 / clock_rate_hz
                    if progress is not None and now - last_progress >= 1.0:
                        progress(report, log_ns)
                        last_progress = now
                    if should_stop():
                        report.wall_s = time.perf_counter() - t_begin
                        return report
                    if not paused and now >= due:
                        break
                    if paused and step:
                        step = False
                        break
                    wait = 0.05 if paused else due - now
                    if clock_pub is not None:
                        wait = min(wait, max(0.0, clock_next - now))
                    key = kb.read(min(wait, 0.05))
                    if key == ' ':
                        paused = not paused
                        if paused:
                            t_paused = time.perf_counter()
                        else:
                            schedule.shift(time.perf_counter() - t_paused)
                        print('[paused: space resumes, s steps]' if paused else '[playing]',
                              file=sys.stderr, flush=True)
                    elif key == 's' and paused:
                        step = True
                pubs[k].publish(data)
                if rate > 0 and not paused:
                    report.lateness_ms.append((time.perf_counter() - due) * 1e3)
                report.published[playlist.topics[k].out_topic] += 1
                since_ack += 1
                if rate == 0 and since_ack >= ACK_EVERY:
                    _wait_acked(reliable)
                    since_ack = 0
            report.loops += 1
            if not loop or should_stop():
                break
    _wait_acked(reliable)  # the last samples are delivered before the writers go away
    report.wall_s = time.perf_counter() - t_begin
    return report


def play_by_stamp(node: Any, playlist: Playlist, *, should_stop: Any = lambda: False,
                  progress: Optional[Any] = None) -> PlayReport:
    """Publish each message on the first live ``/clock`` after its ``header.stamp``
    (re-flying a recorded pilot session into a new run: the recorded /joy goes out at the
    sim times it was stamped with, whatever the new run's pace). First *after*: in a recorded
    run joy_player's Joy stamped t reached teleop_node after teleop's own timer at t had run
    (both wake on the same /clock), so teleop used it from t + one period; with ``>=`` a
    re-flown B run was 5.5 mm ahead of the original from the first pilot input, with ``>`` it
    was identical for 3.3 s (the race then went the other way once: 5.5 mm at the end).
    Topics whose messages do not start with a std_msgs/Header are not played."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from .playlist import header_stamp_ns

    if not any(t.has_header for t in playlist.topics):
        raise PlayError('--by-stamp: no selected topic has a std_msgs/Header first (nothing '
                        'to pace by the live /clock)')
    pubs = [node.create_publisher(cls, t.out_topic, _qos_profile(t.qos))
            for cls, t in zip(message_classes(playlist), playlist.topics)]
    now_ns: list[Optional[int]] = [None]
    node.create_subscription(Clock, '/clock', lambda m: now_ns.__setitem__(
        0, m.clock.sec * 1_000_000_000 + m.clock.nanosec),
        QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    report = PlayReport(published={t.out_topic: 0 for t in playlist.topics if t.has_header},
                        log_span_s=(playlist.end_ns - playlist.start_ns) * 1e-9)
    t_begin = last = time.perf_counter()
    try:
        for k, log_ns, data in iter_raw(playlist):
            if not playlist.topics[k].has_header:
                continue
            stamp = header_stamp_ns(data)
            while now_ns[0] is None or now_ns[0] <= stamp:
                if should_stop():
                    return report
                ex.spin_once(timeout_sec=0.05)
                if progress is not None and time.perf_counter() - last >= 1.0:
                    progress(report, log_ns)
                    last = time.perf_counter()
            pubs[k].publish(data)
            report.published[playlist.topics[k].out_topic] += 1
        _wait_acked([p for p, t in zip(pubs, playlist.topics) if t.qos.reliable])
    finally:
        ex.remove_node(node)
        ex.shutdown()
        report.wall_s = time.perf_counter() - t_begin
    return report


def _time_msg(ns: int) -> Any:
    from builtin_interfaces.msg import Time

    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _wait_acked(pubs: Sequence[Any]) -> None:
    from rclpy.duration import Duration

    for p in pubs:
        if p.get_subscription_count():
            p.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='ct_play', description=__doc__.split('\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('mcap', help='recording (.mcap)')
    ap.add_argument('-r', '--rate', type=float, default=1.0,
                    help='playback speed factor (0 = as fast as the subscribers take it)')
    ap.add_argument('--topics', nargs='+', default=[], metavar='PATTERN',
                    help='play only these topics (fnmatch patterns, e.g. "/sim/*")')
    ap.add_argument('-x', '--exclude', nargs='+', default=[], metavar='PATTERN',
                    help='never play these topics (patterns)')
    ap.add_argument('--remap', nargs='+', default=[], metavar='OLD:=NEW',
                    help='publish topic OLD as NEW')
    ap.add_argument('--clock', action='store_true', help='publish /clock from the recording')
    ap.add_argument('--clock-rate', type=float, default=100.0,
                    help='[Hz] of the generated /clock when the recording has none (100)')
    ap.add_argument('--start', type=float, default=0.0, help='skip the first S seconds')
    ap.add_argument('--duration', type=float, help='play only S seconds')
    ap.add_argument('-l', '--loop', action='store_true', help='play again and again')
    ap.add_argument('--by-stamp', action='store_true',
                    help='publish each message when the live /clock reaches its header stamp '
                         '(re-fly a recorded /joy into a new run; not with --clock/--loop/--rate)')
    ap.add_argument('--wait-subscribers', action='store_true',
                    help=f'wait (at most {WAIT_SUBSCRIBERS_S:g} s) until every played topic has a subscriber')
    ap.add_argument('--delay', type=float, default=0.0, help='wait S seconds before playing')
    ap.add_argument('-q', '--quiet', action='store_true', help='no progress lines')
    return ap


def main(argv: Optional[list[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.rate < 0:
            raise PlayError(f'--rate must be >= 0, got {args.rate}')
        if args.by_stamp and (args.clock or args.loop or args.rate != 1.0):
            raise PlayError('--by-stamp follows the live /clock: not with --clock, --loop or --rate')
        remaps = parse_remaps(args.remap)
        names = make_playlist(args.mcap).topics  # validates the file first
        has_clock = any(t.topic == '/clock' for t in names)
        playlist = make_playlist(args.mcap, args.topics, args.exclude, remaps, args.start,
                                 args.duration, always=['/clock'] if args.clock else [])
        message_classes(playlist)   # every type installed? (before ROS starts)
        return _run(args, playlist, clock_rate_hz=args.clock_rate if args.clock and not has_clock else 0.0)
    except RecordingError as err:
        print(f'ct_play: {err}', file=sys.stderr)
        return 1


# FastDDS writers send their heartbeat every 3 s by default, and readers acknowledge on a
# heartbeat: --rate 0's wait for acknowledgements then took ~1.3 s per 50 messages (6979
# messages of a demo run in 384 s). ct_play's own writers beat every 5 ms instead, in the
# graph's own profile (dds_profile: its participant announcements) unless the user gave one.
WRITER_HEARTBEAT_NS = 5_000_000


def _writer_profile() -> None:
    """Use the graph's profile with WRITER_HEARTBEAT_NS writers for this process, unless the
    user named a FastDDS profile file."""
    dds_profile.use_profile(os.environ, dds_profile.profiles_xml(writer_heartbeat_ns=WRITER_HEARTBEAT_NS))


def _run(args: Any, playlist: Playlist, clock_rate_hz: float) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException

    for topic, why in playlist.skipped.items():
        print(f'ct_play: not playing {topic}: {why}', file=sys.stderr)
    _writer_profile()
    rclpy.init()
    node = rclpy.create_node('ct_play', start_parameter_services=False)
    tty = sys.stderr.isatty()

    def progress(rep: PlayReport, log_ns: int) -> None:
        if args.quiet:
            return
        pos = (log_ns - playlist.start_ns) * 1e-9
        print(f"{chr(13) if tty else ''}  ct_play: {pos:7.1f} / {rep.log_span_s:.1f} s, "
              f"{rep.message_count} messages", end='' if tty else '\n', file=sys.stderr, flush=True)

    try:
        if args.delay > 0:
            time.sleep(args.delay)
        if args.by_stamp:
            rep = play_by_stamp(node, playlist, progress=progress, should_stop=lambda: not rclpy.ok())
        else:
            rep = play(node, playlist, rate=args.rate, loop=args.loop, clock_rate_hz=clock_rate_hz,
                       wait_subscribers=args.wait_subscribers, keys=True, progress=progress,
                       should_stop=lambda: not rclpy.ok())
        if tty and not args.quiet:
            print(file=sys.stderr)
        print(f'ct_play: {rep.describe()}', file=sys.stderr)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PlayError as err:
        print(f'ct_play: {err}', file=sys.stderr)
        return 1
    finally:
        with contextlib.suppress(Exception):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
