"""ct_regress RUN.mcap: open-loop regression of the controllers against a recorded run.

Freshly started controllers (``controller_container``, with the run's parameters and any
``-p NAME:=VALUE`` override) get the recorded ``/sim/state`` of every tick, preceded by the
``/payload/reference`` and ``/internal_motion`` messages recorded before it, as raw CDR; the
UAV commands they answer with are compared, tick by tick and UAV by UAV, with what the
simulator applied in the run (``/sim/applied_commands``; only commands that were fresh for
their tick). Nothing closes the loop: the recorded states come next whatever the commands.

    ct_regress runs/x.mcap                       # unchanged controllers: reproduced?
    ct_regress runs/x.mcap -p "k2:=[100.0, 100.0, 100.0]" --duration 5

Exit status: 0 every compared command within tolerance, 1 some differ (the report says
where), 2 bad input or the controllers did not answer. For lockstep recordings: in a
real-time run the commands depend on timing (the report says so).

References: each controller that follows ``/payload/reference`` (the task-space controller
and the anchor-reference node) gets, before state k, exactly the references it had followed at
tick k in the run, as its recorded output says (``reference_stamp`` of ``/task_space/command``
and ``/anchor_references``; stamp 0 = none yet): in a run a reference can reach the recorder
before a state and a controller after it, or one controller before the other. Each gets them
on a topic of its own (remapped in the replayed container). Recordings made before that field
existed are fed in the recorder's order. ``/internal_motion`` is fed in the recorder's order.

Tolerance: 1e-3 N of thrust and 1e-3 deg of attitude setpoint (a replay of an unchanged
graph measured 0 N and 0 deg).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

from .mcap_io import READ_ERRORS, RecordingError, check_recording, damaged, read_metadata

CONTROLLER_EXES = ('task_space_controller', 'tension_distributor', 'anchor_reference',
                   'uav_controller', 'controller_container')
CONNECT_TIMEOUT_S = 90.0   # [s, wall] container start-up (the distributor warms its solver up)
ANSWER_TIMEOUT_S = 2.0     # [s, wall] per tick
# the nodes that follow /payload/reference, with the recorded topic that says which one they followed
REFERENCE_CONSUMERS = {'task_space_controller': '/task_space/command',
                       'anchor_reference': '/anchor_references'}


def _reference_topic(consumer: str) -> str:
    """The replay's own reference topic for one consumer (remapped to it in the container)."""
    return f'/ct_regress/{consumer}/payload_reference'


@dataclass
class RegressReport:
    ticks: int = 0                    # states replayed
    compared: int = 0                 # commands compared (fresh in the recording)
    not_fresh: int = 0                # recorded commands left out (stale/hover in the run)
    missing: int = 0                  # commands the replayed controllers did not send
    max_thrust_N: float = 0.0
    max_attitude_deg: float = 0.0
    median_thrust_N: float = 0.0
    over_tolerance: int = 0
    first_over: Optional[dict[str, Any]] = None   # tick, uav, differences
    tolerance: dict[str, float] = field(default_factory=dict)
    mode: str = ''
    overrides: dict[str, str] = field(default_factory=dict)
    first_tick: int = 0               # first replayed state
    references_as_recorded: bool = False  # the recording names the reference each tick followed
    reference_not_recorded: int = 0   # ticks whose followed reference is not in the recording
    reference_mismatch: int = 0       # ticks the replayed controllers followed another reference

    @property
    def ok(self) -> bool:
        return self.compared > 0 and self.over_tolerance == 0 and self.missing == 0

    def describe(self) -> str:
        lines = [f'{self.ticks} ticks replayed, {self.compared} commands compared '
                 f'({self.not_fresh} not fresh in the recording, {self.missing} not answered)',
                 f'max |thrust difference| {self.max_thrust_N:.3g} N (median '
                 f'{self.median_thrust_N:.3g} N), max attitude-setpoint difference '
                 f'{self.max_attitude_deg:.3g} deg; tolerance {self.tolerance["thrust_N"]:g} N, '
                 f'{self.tolerance["attitude_deg"]:g} deg']
        if self.overrides:
            lines.append('overrides: ' + ', '.join(f'{k}:={v}' for k, v in self.overrides.items()))
        if self.first_tick > 0:
            lines.append(f'the replay starts at tick {self.first_tick}: where the recording (or its '
                         'anchor-reference node) starts; if the controllers ran before that, their '
                         'state then is unknown and the commands may differ for that reason')
        if not self.references_as_recorded:
            lines.append('the recording does not say which reference each tick followed (made before '
                         'reference_stamp existed): references fed in the recorder\'s order')
        if self.reference_not_recorded:
            lines.append(f'{self.reference_not_recorded} ticks followed a reference the recorder did not get')
        if self.reference_mismatch:
            lines.append(f'{self.reference_mismatch} ticks: a replayed controller followed another reference '
                         'than in the run (the replay\'s delivery order; its commands may differ for that reason)')
        if self.mode and self.mode != 'lockstep':
            lines.append(f'the recording is a {self.mode} run: its commands depended on timing')
        lines.append('REPRODUCED' if self.ok else
                     f'DIFFERS: {self.over_tolerance} commands beyond tolerance, first {self.first_over}'
                     if self.compared else 'NOTHING COMPARED')
        return '\n'.join(lines)


def _angle_deg(q1: Any, q2: Any) -> float:
    dot = abs(q1.x * q2.x + q1.y * q2.y + q1.z * q2.z + q1.w * q2.w)
    n = math.sqrt((q1.x ** 2 + q1.y ** 2 + q1.z ** 2 + q1.w ** 2) * (q2.x ** 2 + q2.y ** 2 + q2.z ** 2 + q2.w ** 2))
    return math.degrees(2.0 * math.acos(min(1.0, dot / n))) if n > 0 else 180.0


Input = tuple[str, bytes, Optional[int]]   # (kind, CDR, tick of a state or stamp [ns] of a reference)


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _load(path: Path, duration_s: Optional[float]) -> tuple[list[Input], dict, dict, dict[str, dict[int, int]]]:
    """(inputs in log order, recorded applied commands by tick, metadata, per reference
    consumer: tick -> stamp [ns] of the reference it followed (0: none), empty if not recorded)."""
    from cable_transport_msgs.msg import (AnchorReferenceArray, PayloadReference, SystemState,
                                          TaskSpaceCommand, UavCommandArray)
    from cable_transport_ros.cdr import codec_for
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    state_dec, applied_dec = codec_for(SystemState).decode, codec_for(UavCommandArray).decode
    ref_dec = codec_for(PayloadReference).decode
    followed_dec = {'/task_space/command': codec_for(TaskSpaceCommand).decode,
                    '/anchor_references': codec_for(AnchorReferenceArray).decode}
    followed: dict[str, dict[int, int]] = {topic: {} for topic in followed_dec}
    first_anchor_tick: Optional[int] = None
    inputs: list[Input] = []
    applied: dict[int, Any] = {}
    t0 = None
    with open(path, 'rb') as f:
        for schema, ch, msg in make_reader(f).iter_messages(
                topics=['/sim/state', '/payload/reference', '/internal_motion', '/sim/applied_commands',
                        '/anchor_references', '/task_space/command'], log_time_order=True):
            if ch.topic in followed_dec:
                if b'reference_stamp' not in schema.data:   # recorded before the field existed
                    if ch.topic == '/anchor_references' and first_anchor_tick is None:   # its own layout
                        first_anchor_tick = int(DecoderFactory().decoder_for(ch.message_encoding, schema)(msg.data).tick)
                    continue
                out = followed_dec[ch.topic](msg.data)
                if out.header.frame_id == 'world':   # the first of a tick: the graph's own node
                    followed[ch.topic].setdefault(int(out.tick), _stamp_ns(out.reference_stamp))
                if ch.topic == '/anchor_references' and first_anchor_tick is None:
                    first_anchor_tick = int(out.tick)   # tick in the bundle's header: after it
            elif ch.topic == '/sim/applied_commands':
                a = applied_dec(msg.data)
                applied[int(a.tick)] = a
            elif ch.topic == '/sim/state':
                s = state_dec(msg.data)
                t = s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec
                t0 = t if t0 is None else t0
                if duration_s is not None and t - t0 > duration_s + 1e-9:
                    continue
                inputs.append(('state', msg.data, int(s.tick)))
            elif ch.topic == '/payload/reference':
                inputs.append((ch.topic, msg.data, _stamp_ns(ref_dec(msg.data).header.stamp)))
            else:
                inputs.append((ch.topic, msg.data, None))
    if first_anchor_tick:   # the recorded anchor-reference node's first tick was not 0:
        # it set its formation from that state; so does the replay
        inputs = [x for x in inputs if x[0] != 'state' or x[2] >= first_anchor_tick]
    if not any(kind == 'state' for kind, _, _ in inputs):
        raise RecordingError(f'{path}: no /sim/state to replay')
    if not applied:
        raise RecordingError(f'{path}: no /sim/applied_commands to compare with')
    return inputs, applied, read_metadata(path), {c: followed[topic] for c, topic in REFERENCE_CONSUMERS.items()}


Step = tuple[str, bytes, Optional[int]]   # (publisher: 'state', '/internal_motion' or a consumer, CDR, tick)


def feed_plan(inputs: Sequence[Input], followed: dict[str, dict[int, int]]) -> tuple[list[Step], int]:
    """The replay's publications in order, and the number of ticks whose followed reference is
    not in the recording. Before state k every consumer gets the references up to the one it
    followed at tick k (none while it followed none; the older ones if the recorder missed
    it); where the recording does not say (no output of that consumer for tick k), the
    references the recorder had before state k."""
    refs = [(stamp, data) for kind, data, stamp in inputs if kind == '/payload/reference']
    sent = {c: 0 for c in followed}            # references already given to each consumer
    seen = 0                                   # references recorded so far (log order)
    steps: list[Step] = []
    not_recorded = 0
    for kind, data, key in inputs:
        if kind == '/payload/reference':
            seen += 1
            continue
        if kind != 'state':
            steps.append((kind, data, None))
            continue
        for c, by_tick in followed.items():
            used = by_tick.get(key) if by_tick else None
            upto = seen if used is None else sent[c]
            if used:                            # up to and including the one with that stamp
                later = [j for j in range(sent[c], len(refs)) if refs[j][0] == used]
                if later:
                    upto = later[0] + 1
                elif not any(refs[j][0] == used for j in range(sent[c])):
                    not_recorded += 1   # the nearest: every older one
                    upto = max([j + 1 for j in range(sent[c], len(refs)) if refs[j][0] < used], default=upto)
            for j in range(sent[c], max(upto, sent[c])):
                steps.append((c, refs[j][1], None))
            sent[c] = max(upto, sent[c])
        steps.append(('state', data, key))
    return steps, not_recorded


def _container_argv(meta: dict, overrides: dict[str, str]) -> list[str]:
    from .procs import executable, ros_args
    from .scenario import config_dir

    params: dict[str, Any] = {}
    for exe in CONTROLLER_EXES:
        params.update((meta.get('params') or {}).get(exe) or {})
    line = ((meta.get('run') or {}).get('command_lines') or {}).get('task_space_controller', '')
    team = re.search(r'team_config:=(\S+)', line or '')
    if team:
        params['team_config'] = team.group(1)
    remaps = {f'{c}:/payload/reference': _reference_topic(c) for c in REFERENCE_CONSUMERS}
    argv = [executable('controller_container'),
            *ros_args(params, [config_dir() / 'controllers.yaml'], remaps=remaps)]
    for k, v in overrides.items():
        argv += ['-p', f'{k}:={v}']
    return argv


def regress(path: str | os.PathLike[str], *, overrides: Optional[dict[str, str]] = None,
            duration_s: Optional[float] = None, thrust_tol_N: float = 1e-3,
            attitude_tol_deg: float = 1e-3, log_dir: Optional[Path] = None) -> RegressReport:
    """Replay ``path`` into fresh controllers and compare (see module docstring). Uses this
    process's ROS_DOMAIN_ID: run it where no other graph runs.

    Raises:
        RecordingError: bad file, nothing to replay, or the controllers did not start.
    """
    import rclpy
    from cable_transport_msgs.msg import AnchorReferenceArray, TaskSpaceCommand, UavCommand
    from cable_transport_ros.cdr import codec_for
    from controller_node.common import QOS_CONTROL, QOS_LATCHED
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from .procs import NodeProcesses

    p = check_recording(path)
    try:
        inputs, applied, meta, followed = _load(p, duration_s)
    except READ_ERRORS as err:
        raise damaged(p, err) from None
    overrides = dict(overrides or {})
    rep = RegressReport(tolerance={'thrust_N': thrust_tol_N, 'attitude_deg': attitude_tol_deg},
                        mode=str((meta.get('run') or {}).get('mode') or ''), overrides=overrides,
                        references_as_recorded=all(followed.values()))
    steps, rep.reference_not_recorded = feed_plan(inputs, followed)
    m = len(next(iter(applied.values())).commands)
    rep.first_tick = next(tick for kind, _, tick in inputs if kind == 'state')
    log_dir = log_dir or Path(tempfile.mkdtemp(prefix='ct_regress_'))
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    with NodeProcesses(dict(os.environ), log_dir) as procs:
        try:
            node = rclpy.create_node('ct_regress', context=ctx, start_parameter_services=False)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            from cable_transport_msgs.msg import InternalMotion, PayloadReference, SystemState

            pubs = {'state': node.create_publisher(SystemState, '/sim/state', QOS_CONTROL),
                    '/internal_motion': node.create_publisher(InternalMotion, '/internal_motion', QOS_LATCHED),
                    **{c: node.create_publisher(PayloadReference, _reference_topic(c), QOS_CONTROL)
                       for c in REFERENCE_CONSUMERS}}
            got: dict[int, dict[int, Any]] = {}
            dec = codec_for(UavCommand).decode

            def on_cmd(data: bytes) -> None:
                c = dec(data)
                got.setdefault(int(c.tick), {})[int(c.uav_id)] = c

            for i in range(m):
                node.create_subscription(UavCommand, f'/uav{i}/command', on_cmd, QOS_CONTROL, raw=True)
            replayed: dict[str, dict[int, int]] = {c: {} for c in REFERENCE_CONSUMERS}

            def on_followed(c: str, decode: Any) -> Any:   # which reference the replay's tick followed
                def callback(data: bytes) -> None:
                    out = decode(data)
                    replayed[c][int(out.tick)] = _stamp_ns(out.reference_stamp)
                return callback

            for c, topic in REFERENCE_CONSUMERS.items():
                cls = TaskSpaceCommand if topic == '/task_space/command' else AnchorReferenceArray
                node.create_subscription(cls, topic, on_followed(c, codec_for(cls).decode), QOS_CONTROL, raw=True)
            procs.start('controller_container', _container_argv(meta, overrides))

            def spin(pred: Any, timeout: float) -> bool:
                end = time.monotonic() + timeout
                while not pred() and time.monotonic() < end:
                    if procs.exited():
                        raise RecordingError('controller_container exited: '
                                             + procs.log_tail('controller_container', 5))
                    ex.spin_once(timeout_sec=min(0.01, max(0.0, end - time.monotonic())))
                return pred()

            ready = lambda: (node.count_subscribers('/sim/state') >= 2 and  # noqa: E731
                             all(node.count_subscribers(_reference_topic(c)) for c in REFERENCE_CONSUMERS) and
                             all(node.count_publishers(f'/uav{i}/command') for i in range(m)))
            if not spin(ready, CONNECT_TIMEOUT_S):
                raise RecordingError('the controllers did not connect within '
                                     f'{CONNECT_TIMEOUT_S:g} s (logs in {log_dir})')
            spin(lambda: False, 0.3)  # let the other side see the matches too
            thrust_d: list[float] = []
            for kind, data, tick in steps:
                pubs[kind].publish(data)
                if kind != 'state':
                    # delivered before the state that follows (the controllers are idle, every
                    # command of the tick before is in); had both arrived together, a node takes
                    # its reference subscription's first (created first); checked below
                    spin(lambda: False, 0.002)
                    continue
                rep.ticks += 1
                spin(lambda: len(got.get(tick, {})) >= m, ANSWER_TIMEOUT_S)
                answers, recorded = got.pop(tick, {}), applied.get(tick)
                for i in range(m):
                    if recorded is None or not recorded.fresh[i]:
                        rep.not_fresh += 1
                        continue
                    if i not in answers:
                        rep.missing += 1
                        continue
                    a, r = answers[i], recorded.commands[i]
                    dt, da = abs(a.thrust - r.thrust), _angle_deg(a.attitude, r.attitude)
                    rep.compared += 1
                    thrust_d.append(dt)
                    rep.max_thrust_N, rep.max_attitude_deg = max(rep.max_thrust_N, dt), max(rep.max_attitude_deg, da)
                    if dt > thrust_tol_N or da > attitude_tol_deg:
                        rep.over_tolerance += 1
                        rep.first_over = rep.first_over or {'tick': tick, 'uav': i, 'thrust_N': dt,
                                                            'attitude_deg': da}
            rep.median_thrust_N = statistics.median(thrust_d) if thrust_d else 0.0
            spin(lambda: False, 0.2)  # the last bundles
            rep.reference_mismatch = sum(
                1 for c, by_tick in followed.items() for tick, stamp in by_tick.items()
                if tick in replayed[c] and replayed[c][tick] != stamp)
        finally:
            ctx.try_shutdown()
    return rep


def _overrides(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        name, sep, value = item.partition(':=')
        if not sep or not re.match(r'^[A-Za-z_][\w.]*$', name):
            raise RecordingError(f'bad override {item!r}: want NAME:=VALUE, e.g. "k1:=[10.0, 10.0, 10.0]"')
        out[name] = value
    return out


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='ct_regress', description=__doc__.split('\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('mcap', help='recorded lockstep run (.mcap)')
    ap.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                    help='parameter override for every controller node')
    ap.add_argument('--duration', type=float, help='replay only the first S seconds of sim time')
    ap.add_argument('--thrust-tol', type=float, default=1e-3, help='[N] (1e-3)')
    ap.add_argument('--attitude-tol', type=float, default=1e-3, help='[deg] (1e-3)')
    ap.add_argument('--json', action='store_true', help='the report as JSON')
    args = ap.parse_args(argv)
    try:
        rep = regress(args.mcap, overrides=_overrides(args.param), duration_s=args.duration,
                      thrust_tol_N=args.thrust_tol, attitude_tol_deg=args.attitude_tol)
    except RecordingError as err:
        print(f'ct_regress: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    print(json.dumps({**asdict(rep), 'ok': rep.ok}, indent=2) if args.json else rep.describe())
    return 0 if rep.ok else 1


if __name__ == '__main__':
    sys.exit(main())
