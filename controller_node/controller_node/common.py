"""Shared rclpy helpers of the controller nodes (docs/GRAPH_CONTRACT.md).

- QoS constants ``QOS_CONTROL``, ``QOS_LATCHED``, ``QOS_SENSOR``.
- :class:`TickJoin`: joins messages of several inputs by their ``tick``.
- :class:`ParamSpec` / :func:`declare_params`: parameters declared with descriptors.
- :func:`load_team_param`: the read-only ``team_config`` parameter -> Team.
- :class:`StampWatchdog` (data age in sim time) and :class:`WallWatchdog` (absence of input).
- :class:`NodeHealth`: counters, throttled rejection log, ``~/diagnostics`` publisher.
- :func:`run_node`: the ``main()`` of every node (and of the container); ``--help`` lists
  the parameters without starting ROS (:func:`node_help`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional, Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import NameValidationException, ParameterException
from cable_transport_ros.cli import USE_SIM_TIME, ParamDoc, answer_help
from cable_transport_ros.executor import LeanExecutor
from cable_transport_ros.publishers import publisher_check
from cable_transport_ros.qos import LOCKSTEP_QUEUE_DEPTH, QUEUE_DEPTH_DESCRIPTION, QUEUE_DEPTH_RANGE
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cable_transport.model import Team, default_team, load_team

QOS_CONTROL = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                         depth=10, durability=DurabilityPolicy.VOLATILE)


QOS_LATCHED = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                         depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
QOS_SENSOR = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST,
                        depth=5, durability=DurabilityPolicy.VOLATILE)

TOPIC_STATE = '/sim/state'
TOPIC_REFERENCE = '/payload/reference'
TOPIC_INTERNAL_MOTION = '/internal_motion'
TOPIC_TASK_SPACE = '/task_space/command'
TOPIC_TENSIONS = '/tensions'
TOPIC_ANCHOR_ARRAY = '/anchor_references'  # all per-UAV anchor references of a tick (recording)
TOPIC_PLANNED_FORMATION = '/formation/planned'  # paper 2, eq. (34): plan_follower -> anchor_reference


def topic_ground_setpoint(j: int) -> str:
    """The grasp wrench h_g,d ground robot j must exert (tension_distributor in hetero mode)."""
    return f'/ground{j}/wrench_setpoint'


def topic_ground_command(j: int) -> str:
    return f'/ground{j}/command'


def topic_anchor_reference(i: int) -> str:
    return f'/uav{i}/anchor_reference'


def topic_uav_command(i: int) -> str:
    return f'/uav{i}/command'


# ---------------------------------------------------------------------------------------------
# tick join
# ---------------------------------------------------------------------------------------------
class TickJoin:
    """Join the messages of ``inputs`` by tick (lockstep protocol, GRAPH_CONTRACT.md).

    ``add(name, tick, msg)`` stores the latest message of input ``name`` for ``tick``. When every
    input of a tick is present the join fires ``on_complete(tick, {name: msg})`` once; that tick
    and all older ones are then done: pending older ticks are discarded and counted in
    ``dropped`` (each incomplete tick once), later messages for done ticks are counted in
    ``stale`` and ignored. At most ``max_pending`` ticks wait (the oldest is dropped). A
    message with tick 0, or more than ``max_pending`` ticks older than the last completed
    one, after completed ticks means the source restarted: the join resets (``resets``).
    """

    def __init__(self, inputs: Sequence[str], on_complete: Callable[[int, dict[str, Any]], None],
                 max_pending: int = 16) -> None:
        if not inputs or len(set(inputs)) != len(inputs):
            raise ValueError(f'inputs must be distinct and non-empty: {inputs}')
        self.inputs = tuple(inputs)
        self._on_complete = on_complete
        self._max_pending = int(max_pending)
        self._pending: dict[int, dict[str, Any]] = {}
        self.last_done: Optional[int] = None
        self.fired = 0
        self.dropped = 0
        self.stale = 0
        self.resets = 0

    def add(self, name: str, tick: int, msg: Any) -> bool:
        """Store ``msg``; returns True if it completed its tick (the callback ran)."""
        if name not in self.inputs:
            raise KeyError(name)
        tick = int(tick)
        if self.last_done is not None and tick <= self.last_done:
            if (tick == 0 and self.last_done > 0) or self.last_done - tick > self._max_pending:
                self.reset()
                self.resets += 1
            else:
                self.stale += 1
                return False
        slot = self._pending.setdefault(tick, {})
        slot[name] = msg
        if len(slot) == len(self.inputs):
            self.mark_done(tick)
            self.fired += 1
            self._on_complete(tick, slot)
            return True
        while len(self._pending) > self._max_pending:
            del self._pending[min(self._pending)]
            self.dropped += 1
        return False

    def get(self, name: str, tick: int) -> Any:
        """The stored message of ``name`` for a pending ``tick`` (None if absent)."""
        return self._pending.get(int(tick), {}).get(name)

    def mark_done(self, tick: int) -> None:
        """Declare ``tick`` (and older ticks) handled without firing (e.g. a fallback ran)."""
        for k in [k for k in self._pending if k <= tick]:
            if k != tick:
                self.dropped += 1
            del self._pending[k]
        self._pending.pop(tick, None)
        self.last_done = tick if self.last_done is None else max(self.last_done, tick)

    def reset(self) -> None:
        self._pending.clear()
        self.last_done = None


# ---------------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (fixes the type), description, optional numeric range
    (lo, hi) (also checked element-wise for arrays), read_only, allowed string choices."""

    name: str
    default: Any
    description: str
    range: Optional[tuple[float, float]] = None
    read_only: bool = False
    choices: tuple[str, ...] = ()
    length: Optional[int] = None  # required array length (None: any)


def _descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(name=spec.name, read_only=spec.read_only)
    d.description = spec.description + (f" (one of {', '.join(spec.choices)})" if spec.choices else '')
    if spec.range is not None:
        lo, hi = spec.range
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
            if isinstance(spec.default, (list, tuple)):
                d.floating_point_range = []  # rclpy checks ranges on scalars only: see validate
                d.additional_constraints = f'every element in [{lo}, {hi}]'
    if spec.length is not None:
        d.additional_constraints = (d.additional_constraints + '; ' if d.additional_constraints else '') \
            + f'exactly {spec.length} values'
    return d


def validate_param(spec: ParamSpec, value: Any) -> Optional[str]:
    """Reason why ``value`` is not acceptable for ``spec`` (None if it is)."""
    if spec.choices and value not in spec.choices:
        return f'{spec.name} must be one of {spec.choices}, got {value!r}'
    vals = list(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else None
    if spec.length is not None and vals is not None and len(vals) != spec.length:
        return f'{spec.name} needs {spec.length} values, got {len(vals)}'
    nums = vals if vals is not None else ([value] if isinstance(value, (int, float)) and not isinstance(value, bool) else [])
    for v in nums:
        if isinstance(v, float) and not math.isfinite(v):
            return f'{spec.name} must be finite'
        if spec.range is not None and not spec.range[0] <= v <= spec.range[1]:
            return f'{spec.name} = {v} outside [{spec.range[0]}, {spec.range[1]}]'
    return None


def declare_params(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec with its descriptor, validate the initial values (ValueError naming
    the parameter) and return {name: value}. Arrays come back as lists of float."""
    specs = list(specs)
    out: dict[str, Any] = {}
    for s in specs:
        default = [float(x) for x in s.default] if isinstance(s.default, (list, tuple)) else s.default
        p = node.declare_parameter(s.name, default, _descriptor(s))
        value = p.value
        if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
            value = [float(x) for x in value]
        err = validate_param(s, value)
        if err:
            raise ValueError(err)
        out[s.name] = value
    return out


def on_set_validator(specs: Iterable[ParamSpec], apply: Callable[[dict[str, Any]], None]):
    """An on-set-parameters callback: rejects values failing :func:`validate_param`, else calls
    ``apply({name: value})`` for the known parameters that changed."""
    by_name = {s.name: s for s in specs}

    def callback(params: list) -> SetParametersResult:
        changed: dict[str, Any] = {}
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            value = p.value
            if p.type_ == p.Type.DOUBLE_ARRAY:
                value = [float(x) for x in value]
            err = validate_param(spec, value)
            if err:
                return SetParametersResult(successful=False, reason=err)
            changed[p.name] = value
        try:
            if changed:
                apply(changed)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    return callback


TEAM_CONFIG_SPEC = ParamSpec('team_config', '', 'path to a team YAML; empty = packaged default team',
                             read_only=True)


def load_team_param(node: Node) -> Team:
    """Declare the read-only ``team_config`` parameter and load the team it names."""
    path = declare_params(node, [TEAM_CONFIG_SPEC])['team_config']
    return load_team(path) if path else default_team()


def diagnostics_spec() -> ParamSpec:
    return ParamSpec('diagnostics_period_s', 1.0, 'period of ~/diagnostics [s, node clock]',
                     range=(0.01, 60.0), read_only=True)


# ---------------------------------------------------------------------------------------------
# watchdogs
# ---------------------------------------------------------------------------------------------
class StampWatchdog:
    """Age of the last accepted input, measured in message stamps [s, sim time].

    ``feed(t)`` records the stamp of an accepted message; ``stale(now)`` is True when nothing
    was fed or ``now - t > timeout`` (timeout <= 0 disables the check: never stale once fed).
    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = float(timeout_s)
        self.last: Optional[float] = None

    def feed(self, t: float) -> None:
        self.last = t

    def age(self, now: float) -> float:
        return math.inf if self.last is None else now - self.last

    def stale(self, now: float) -> bool:
        if self.last is None:
            return True
        return self.timeout_s > 0.0 and now - self.last > self.timeout_s


class ReferenceTracker:
    """Latest payload reference and its use at a state's stamp (task space, anchor reference).

    ``at(t, fallback)``: the newest reference as conversions.held_reference has it at t:
    extrapolated (second order) for up to REFERENCE_COAST_S, then braked to rest at constant
    deceleration and held, until a new reference arrives; stale (counted by the nodes) once
    older than ``timeout_s`` (0: never stale, extrapolated for ever); before any reference,
    ``fallback`` (e.g. the first measured pose). Returns ``(reference or None, stale)``.
    """

    def __init__(self, timeout_s: float) -> None:
        self.watchdog = StampWatchdog(timeout_s)
        self.ref: Any = None
        self.stale_now = False  # the last at() found the reference stale

    @property
    def stamp(self) -> float | None:
        """[s] stamp of the reference in use (None before the first one)."""
        return self.watchdog.last if self.ref is not None else None

    def update(self, ref: Any, stamp: float) -> bool:
        """Use ``ref`` stamped ``stamp`` [s]; False (nothing changes) if it is older than the
        reference in use (a reordered or replayed message must not move the pilot back)."""
        if self.watchdog.last is not None and stamp < self.watchdog.last:
            return False
        self.ref = ref
        self.watchdog.feed(stamp)
        return True

    def at(self, t: float, fallback: Any = None) -> tuple[Any, bool]:
        from .conversions import held_reference

        wd = self.watchdog
        if self.ref is None:
            self.stale_now = True
            return fallback, True
        self.stale_now = wd.stale(t)
        return held_reference(self.ref, t - wd.last, wd.timeout_s), self.stale_now


class WallWatchdog:
    """Absence of an input in wall (monotonic) time: ``check()`` returns True once per episode
    of more than ``timeout_s`` without ``feed()`` (for counting timeouts); ``timed_out`` holds."""

    def __init__(self, timeout_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.timeout_s = float(timeout_s)
        self._clock = clock
        self._last = clock()
        self.timed_out = False

    def feed(self) -> None:
        self._last = self._clock()
        self.timed_out = False

    def check(self) -> bool:
        if self.timeout_s <= 0.0 or self.timed_out:
            return False
        if self._clock() - self._last > self.timeout_s:
            self.timed_out = True
            return True
        return False


# ---------------------------------------------------------------------------------------------
# health: counters, throttled log, diagnostics
# ---------------------------------------------------------------------------------------------
@dataclass
class Counters:
    received: int = 0
    published: int = 0
    rejected_nonfinite: int = 0
    rejected_invalid: int = 0
    dropped_stale_ticks: int = 0
    timeouts: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


class NodeHealth:
    """Counters plus a ``~/diagnostics`` DiagnosticArray publisher (QOS_SENSOR, timer on the
    node clock). ``reject(kind, what)`` counts and logs at most once per ``throttle_s``."""

    def __init__(self, node: Node, period_s: float = 1.0, throttle_s: float = 5.0,
                 status_fn: Optional[Callable[[], tuple[bytes, str]]] = None) -> None:
        self.node = node
        self.single_publisher: list[str] = []  # topics that must have one publisher (watch_publishers)
        self._crowded: list[str] = []
        self._doubled: list[str] = []
        self.counters = Counters()
        self._throttle_s = throttle_s
        self._last_log: dict[str, float] = {}
        self._status_fn = status_fn
        self._pub = node.create_publisher(DiagnosticArray, '~/diagnostics', QOS_SENSOR)
        self._timer = node.create_timer(period_s, self.publish)
        self.checks: list[Callable[[], None]] = []

    def reject(self, kind: str, what: str) -> None:
        attr = 'rejected_nonfinite' if kind == 'nonfinite' else 'rejected_invalid'
        setattr(self.counters, attr, getattr(self.counters, attr) + 1)
        now = time.monotonic()
        if now - self._last_log.get(kind + what, -math.inf) >= self._throttle_s:
            self._last_log[kind + what] = now
            self.node.get_logger().warning(
                f'rejected {kind} {what} ({getattr(self.counters, attr)} so far)')

    def watch_publishers(self, *topics: str) -> None:
        """Topics that must have exactly one publisher (a command or state stream): at each
        diagnostics period, more than one is an ERROR and counts in ``extra_publishers``. The
        graph cannot tell a second, well-formed publisher's messages from the real ones (no
        DDS Security in the PyPI wheels: README "Security"); it can say that there is one."""
        self.single_publisher.extend(topics)
        self.counters.extra.setdefault('extra_publishers', 0)

    def _check_publishers(self) -> None:
        self._crowded, self._doubled = publisher_check(self.node, self.single_publisher)
        if self._doubled:
            self.log_throttled('doubled', 'two publishers of one node name on ' + ', '.join(self._doubled)
                               + ": a restarted node (the dead one's discovery lease has not run out) "
                               'or another node using its name')
        if self._crowded:
            self.counters.extra['extra_publishers'] += 1
            self.log_throttled('publishers', 'more than one publisher on ' + ', '.join(self._crowded)
                               + ': their messages cannot be told apart (see README "Security")')

    def reject_undecodable(self, why: str) -> None:
        """on_error of fast_subscription: bytes that do not decode count as invalid."""
        self.reject('invalid', why)

    def log_throttled(self, key: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last_log.get(key, -math.inf) >= self._throttle_s:
            self._last_log[key] = now
            self.node.get_logger().warning(text)

    def values(self) -> dict[str, Any]:
        c = self.counters
        out = {'received': c.received, 'published': c.published,
               'rejected_nonfinite': c.rejected_nonfinite, 'rejected_invalid': c.rejected_invalid,
               'dropped_stale_ticks': c.dropped_stale_ticks, 'timeouts': c.timeouts}
        out.update(c.extra)
        return out

    def publish(self) -> None:
        for check in self.checks:
            check()
        self._check_publishers()
        level, message = self._status_fn() if self._status_fn else (DiagnosticStatus.OK, 'ok')
        if self._crowded:
            level, message = DiagnosticStatus.ERROR, 'more than one publisher on ' + ', '.join(self._crowded)
        elif self._doubled and level == DiagnosticStatus.OK:
            level, message = DiagnosticStatus.WARN, 'one node name publishes twice on ' + ', '.join(self._doubled)
        st = DiagnosticStatus(level=level, name=self.node.get_fully_qualified_name(),
                              message=message, hardware_id='cable_transport')
        st.values = [KeyValue(key=k, value=str(v)) for k, v in self.values().items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.node.get_clock().now().to_msg()
        self._pub.publish(arr)


def diagnostics_values(arr: DiagnosticArray) -> dict[str, str]:
    """{key: value} of the first status of a DiagnosticArray (tests, tools)."""
    return {kv.key: kv.value for kv in arr.status[0].values} if arr.status else {}


# ---------------------------------------------------------------------------------------------
# main()
# ---------------------------------------------------------------------------------------------
QUEUE_DEPTH_DOC = ParamDoc('queue_depth', LOCKSTEP_QUEUE_DEPTH, QUEUE_DEPTH_DESCRIPTION, True,
                           f'in [{QUEUE_DEPTH_RANGE[0]}, {QUEUE_DEPTH_RANGE[1]}]')


def param_doc(spec: ParamSpec) -> ParamDoc:
    parts = [f'in [{spec.range[0]:g}, {spec.range[1]:g}]'] if spec.range else []
    parts += [f"one of {', '.join(spec.choices)}"] if spec.choices else []
    parts += [f'{spec.length} values'] if spec.length else []
    return ParamDoc(spec.name, spec.default, spec.description, spec.read_only, ', '.join(parts))


def node_help(prog: str, doc: str, specs: Callable[[Team], list[ParamSpec]],
              args: Optional[list[str]] = None, example: str = '') -> bool:
    """Answer ``--help`` (see :mod:`cable_transport_ros.cli`): the first paragraph of ``doc``
    and every parameter, defaults from the packaged default team. True if it was asked."""
    seen: set[str] = set()
    docs = []
    for s in [TEAM_CONFIG_SPEC, *specs(default_team()), diagnostics_spec()]:
        if s.name not in seen:
            seen.add(s.name)
            docs.append(param_doc(s))
    notes = ['Defaults shown are those of the packaged default team (team_config "").',
             'Diagnostics on ~/diagnostics: received, published, rejected_nonfinite, '
             'rejected_invalid, dropped_stale_ticks, timeouts.']
    return answer_help(prog, doc.split('\n\n')[0], docs + [QUEUE_DEPTH_DOC, USE_SIM_TIME], args,
                       example or f'{prog} --ros-args --params-file ros_ws/config/controllers.yaml',
                       notes)


def run_node(node_factory: Callable[[], Node | Sequence[Node]], args: Optional[list[str]] = None) -> int:
    """init, construct (one node or several), spin one LeanExecutor; Ctrl-C and
    SIGTERM (ExternalShutdownException) end it cleanly; finally destroy and try_shutdown.
    Returns the process exit code: 0, or 2 (config_errors.EXIT_CONFIG, one line on stderr
    naming it, no traceback) for a bad configuration: ROS arguments (a missing or unparsable
    ``--params-file``), a parameter's value, type or range, the team file, or an override of a
    parameter no node of the process declares (rclpy would ignore it: a typo such as
    ``-p uv_id:=0``; rules in cable_transport_ros.param_overrides)."""
    from cable_transport_ros.config_errors import (EXIT_CONFIG, init_or_report, report,
                                                   undeclared_message, undeclared_overrides)

    if not init_or_report('controller_node', args):
        return EXIT_CONFIG
    nodes: list[Node] = []
    executor = LeanExecutor()  # ~260 us less CPU per message than SingleThreadedExecutor
    code = 0
    try:
        try:
            made = node_factory()
            nodes = list(made) if isinstance(made, (list, tuple)) else [made]
            errors = undeclared_overrides(nodes)
            if errors:
                name, message = undeclared_message(errors)
                raise ValueError(f'{name}: {message}')
        except (ValueError, OSError, ParameterException, NameValidationException) as exc:
            # bad parameter (value, type, range, name) or team file: say so, exit 2; an
            # error raised later, on the control path, keeps its traceback
            report('controller_node', exc)
            return EXIT_CONFIG
        for n in nodes:
            executor.add_node(n)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():  # a real failure
            raise
        # a signal shut the context down while nodes were still being built/added: clean exit
    finally:
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
    return code
