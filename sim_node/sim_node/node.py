"""SimNode: the multibody simulator as a ROS 2 node; owns /clock (docs/GRAPH_CONTRACT.md).

Lockstep: publish /clock, /sim/state_true, /sim/state for tick k, then advance one control
period when a command with tick == k arrived from every UAV (event driven from the command
callback), or when a steady-clock timer finds lockstep_timeout_s passed (counted). Real time:
a steady-clock timer at the control rate advances with the latest commands. Logic lives in
lockstep.py (gate, command hold), conversions.py, markers.py, params.py, diagnostics.py.
"""
from __future__ import annotations

import sys
import time
from functools import partial
from typing import Any

import numpy as np
import rclpy
from cable_transport_ros.cdr import fast_class
from cable_transport_ros.cli import answer_help
from cable_transport_ros.executor import LeanExecutor
from cable_transport_ros.fastio import fast_publisher, fast_subscription
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.task import Future

from cable_transport.errors import ConfigError
from cable_transport.sim import advance, hover_inputs, initial_state, measure
from cable_transport_msgs.msg import GroundCommand, SystemState, UavCommand, UavCommandArray
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock as ClockMsg
from visualization_msgs.msg import MarkerArray

from . import conversions as conv
from .diagnostics import RtfMeter, build_diagnostics, sim_values
from .lockstep import CommandTable, LatencyTracker, LockstepGate, RealtimeStats
from .markers import build_markers
from .params import HELP_EXAMPLE, HELP_NOTES, HELP_SUMMARY, declare_parameters, help_docs
from .qos import QOS_CLOCK, QOS_COMMAND, QOS_DIAGNOSTICS, QOS_MARKERS, QOS_STATE

STARTUP_CHECK_S = 0.05   # [s, wall] period of the "is the loop closed yet" check
STARTUP_SETTLE_S = 0.5   # [s, wall] after the startup_subscribers appeared, before tick 0
FLUSH_S = 0.25           # [s, wall] spin after the end so the final messages go out
TIMER_SLACK_S = 1e-3     # [s, wall] a timeout timer firing this early still counts


class SimNode(Node):
    def __init__(self, **node_kwargs) -> None:
        super().__init__('sim_node', **node_kwargs)
        c = self.c = declare_parameters(self)
        self.team, m = c.team, c.team.m
        self.rng = np.random.default_rng(c.seed)
        self.state = initial_state(self.team)
        hover = hover_inputs(self.team, self.state)
        self.hover_rows = conv.rows_from_inputs(hover)
        self.safe_thrust = [float(hover.thrust[i] * hover.R_d[i][2, 2]) for i in range(m)]
        G = len(self.team.ground)
        self.ground_wrench = np.zeros((G, 6)) if G else None
        # Load the compiled physics kernel now (numba's on-disk cache: ~1 s the first time),
        # not inside the first ticks: in real-time mode that stall counted as missed ticks.
        # Twice: advance returns read-only arrays, another specialisation of the kernel (57 ms
        # in the second tick before). The results are discarded (advance is pure); measure()
        # uses its own generator.
        warm, _ = advance(self.team, c.sim, self.state, hover, c.steps_per_tick, self.ground_wrench)
        advance(self.team, c.sim, warm, hover, c.steps_per_tick, self.ground_wrench)
        measure(warm, c.sim, np.random.default_rng(0))
        self.table = CommandTable(self.hover_rows, self._safe_row, self._param('command_timeout_s'))
        # hetero scenarios: ground robot j is lockstep slot m + j
        self.gate = LockstepGate(m + (G if c.ground_lockstep else 0), self._param('lockstep_timeout_s'))
        self.grasp_wrench = np.zeros((G, 6))  # h_g of the last tick [N, N m; world]
        self.rt = RealtimeStats(c.control_period_s)
        self.rt_latency = LatencyTracker(m)  # real-time mode: commands lag the clock
        self.tick = 0
        self.tension = np.zeros(m) if self.state.tension is None else np.array(self.state.tension)
        self.taut, self.residual = np.array(self.state.taut, dtype=bool), np.zeros(m)
        self.rejected = {r: 0 for r in conv.REJECT_REASONS}
        self.slack_events = self.taut_events = 0
        self.finished = Future()  # done when duration_s is reached
        self.rtf = RtfMeter()
        self.pub_clock = fast_publisher(self, ClockMsg, '/clock', QOS_CLOCK)
        self.pub_true = fast_publisher(self, SystemState, '/sim/state_true', QOS_STATE)
        self.pub_meas = fast_publisher(self, SystemState, '/sim/state', QOS_STATE)
        self.pub_markers = fast_publisher(self, MarkerArray, '/sim/markers', QOS_MARKERS)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/sim/diagnostics', QOS_DIAGNOSTICS)
        self.pub_applied = fast_publisher(self, UavCommandArray, '/sim/applied_commands', QOS_STATE)
        self.last_cmd: list[UavCommand | None] = [None] * m  # last valid message per UAV
        self._t_state_pub = time.monotonic()  # [s, wall] /sim/state of the open tick went out
        self._t_clock = -float('inf')  # [s, sim] last /clock published
        cmd_qos = QoSProfile(depth=int(self._param('queue_depth')), history=QOS_COMMAND.history,
                             reliability=QOS_COMMAND.reliability, durability=QOS_COMMAND.durability)
        for i in range(m):
            fast_subscription(self, UavCommand, f'/uav{i}/command', partial(self._on_command, i),
                              cmd_qos, self._on_undecodable)
        for j in range(G):
            self.create_subscription(GroundCommand, f'/ground{j}/command', self._on_ground,
                                     cmd_qos)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        period = c.control_period_s if c.mode == 'realtime' else self.gate.timeout_s
        self.timer = self.create_timer(period, self._on_timer, clock=steady, autostart=False)
        self._t_created = time.monotonic()
        self._ready_since: float | None = None
        self.startup = self.create_timer(STARTUP_CHECK_S, self._on_startup, clock=steady)
        self.add_post_set_parameters_callback(self._on_params)
        self.get_logger().info(f'{m} UAVs, {G} ground robots, mode {c.mode}, '
                               f'{c.steps_per_tick} physics steps per tick')
        if c.mode == 'lockstep':
            self.get_logger().info(
                f'lockstep: tick 0 goes out once /sim/state has a subscriber and /uav0..{m - 1}'
                f'/command have publishers, at most {self._param("startup_timeout_s"):g} s from '
                'now; then every tick waits for the commands of all UAVs')

    def _param(self, name: str) -> float:
        return float(self.get_parameter(name).value)

    def _safe_row(self, i: int) -> conv.UavRow:
        return conv.level_row(self.safe_thrust[i], self.state.R_WB[i])

    # ------------------------------------------------------------------ clock protocol
    def _command_topics(self) -> list[str]:
        G = len(self.team.ground) if self.c.ground_lockstep else 0
        return [f'/uav{i}/command' for i in range(self.team.m)] + [f'/ground{j}/command' for j in range(G)]

    def _loop_closed(self) -> bool:
        return self.count_subscribers('/sim/state') > 0 and all(
            self.count_publishers(t) > 0 for t in self._command_topics())

    def _observers(self) -> list[str]:
        """startup_subscribers (``TOPIC`` or ``TOPIC:N``) still without their subscribers."""
        out = []
        for entry in self.c.startup_subscribers:
            topic, _, n = entry.partition(':')
            if self.count_subscribers(topic) < int(n or 1):
                out.append(f'{n} x {topic}' if n else topic)
        return out

    def _not_connected(self) -> list[str]:
        out = [] if self.count_subscribers('/sim/state') > 0 else ['a /sim/state subscriber']
        out += [f'a {t} subscriber' for t in self._observers()]
        return out + [f'a {t} publisher' for t in self._command_topics() if self.count_publishers(t) == 0]

    def _ready(self) -> bool:
        return (self.c.mode != 'lockstep' or self._loop_closed()) and not self._observers()

    def _on_startup(self) -> None:
        now = time.monotonic()
        if not self._ready():
            self._ready_since = None
            if now - self._t_created < self._param('startup_timeout_s'):
                return
        elif self.c.startup_subscribers:
            # the subscriber side matches our writer a little after we see it: a tick sent
            # before that is lost to it (volatile), as a late-starting recorder lost tick 0
            self._ready_since = self._ready_since or now
            if now - self._ready_since < STARTUP_SETTLE_S:
                return
        self.startup.cancel()
        if not self._ready():
            self.get_logger().warning(
                f'startup_timeout_s passed without {", ".join(self._not_connected())}: starting '
                f'anyway; each tick without all commands waits lockstep_timeout_s '
                f'({self.gate.timeout_s:g} s wall), then advances with the last (or hover) '
                'commands (start the controllers, or run the graph with ct_demo)')
        self.rtf.mark(time.monotonic(), self.state.t)
        self._publish_tick()
        self.timer.reset()

    def _on_timer(self) -> None:
        now = time.monotonic()
        if self.c.mode == 'realtime':
            self.rt.fired(now)
            self._advance(latency_s=self.rt_latency.take())
            self.rt.work_done(time.monotonic() - now)
        elif self.gate.expired(now + TIMER_SLACK_S):
            self.gate.count_timeout()
            self.get_logger().warning(
                f'tick {self.tick}: no command from {self._missing_names()} within '
                f'lockstep_timeout_s ({self.gate.timeout_s:g} s wall); advancing with the last '
                f'(or hover) commands ({self.gate.timeouts} timeouts so far)',
                throttle_duration_sec=5.0)
            self._advance()

    def _missing_names(self) -> str:
        m = self.team.m
        return ', '.join(f'UAV {i}' if i < m else f'ground robot {i - m}' for i in self.gate.missing())

    def _on_params(self, params) -> None:
        for p in params:
            if p.name == 'command_timeout_s':
                self.table.command_timeout_s = float(p.value)
            elif p.name == 'lockstep_timeout_s':
                self.gate.timeout_s = float(p.value)
                if self.c.mode == 'lockstep':
                    self.timer.timer_period_ns = int(p.value * 1e9)

    def _on_command(self, topic_id: int, msg: UavCommand) -> None:
        ok, reason = conv.command_is_valid(msg, self.team.m, topic_id, self.tick, self.c.control_period_s)
        if not ok:
            self.rejected[reason] += 1
            self.get_logger().warn(f'rejected UavCommand (uav_id {msg.uav_id}, tick {msg.tick}): '
                                   f'{reason}', throttle_duration_sec=1.0)
            return
        self.table.accept(msg.uav_id, conv.row_from_command(msg), self.state.t)
        self.last_cmd[msg.uav_id] = msg
        if self.c.mode == 'lockstep':
            if self.gate.arrive(msg.uav_id, msg.tick):
                self._advance(latency_s=time.monotonic() - self._t_state_pub)
        else:
            self.rt_latency.arrived(msg.tick, msg.uav_id, time.monotonic())

    def _on_undecodable(self, why: str) -> None:
        self.rejected[conv.REJECT_MALFORMED] += 1
        self.get_logger().warn(f'rejected undecodable UavCommand: {why}', throttle_duration_sec=1.0)

    def _on_ground(self, msg: GroundCommand) -> None:
        w, reason = conv.ground_wrench_from_command(msg, len(self.team.ground))
        if w is None:
            self.rejected[reason] += 1
            self.get_logger().warn(f'rejected GroundCommand: {reason}', throttle_duration_sec=1.0)
            return
        self.ground_wrench[msg.robot_id] = w
        if self.c.mode == 'lockstep' and self.c.ground_lockstep \
                and self.gate.arrive(self.team.m + msg.robot_id, msg.tick):
            self._advance(latency_s=time.monotonic() - self._t_state_pub)

    def _advance(self, latency_s: float = -1.0) -> None:
        """Apply the commands of the open tick for one control period; ``latency_s`` [s, wall]:
        state -> last command of the tick (-1 after a timeout); in real-time mode, of the newest
        tick whose commands all arrived since the last advance (-1 if none)."""
        if self.finished.done():
            return
        self.gate.close()
        rows = self.table.rows(self.state.t)
        applied = conv.applied_commands_msg(rows, self.last_cmd, self.table.stale(), self.tick,
                                            self.state.t, latency_s)
        inputs = conv.stack_rows(rows)
        self.state, info = advance(self.team, self.c.sim_at(self.state.t), self.state, inputs,
                                   self.c.steps_per_tick, self.ground_wrench)
        self.tension, self.taut, self.residual = info.tension, info.taut, info.residual
        if self.team.ground:
            self.grasp_wrench = np.asarray(info.grasp_wrench, dtype=float).reshape(-1, 6)
        self.slack_events += int(info.slack_events)
        self.taut_events += int(info.taut_events)
        self.tick += 1
        self._publish_tick(applied)

    def _publish_tick(self, applied: Any = None) -> None:
        """/sim/state of the new tick first (the controllers' critical path), then what only
        the recorder and the tools read: the commands applied in the last tick, the true state,
        /clock, markers, diagnostics."""
        s, k = self.state, self.tick
        args = (self.tension, self.taut, self.residual, k)
        noisy = measure(s, self.c.sim, self.rng)
        self.pub_meas.publish(conv.system_state_bytes(self.team, noisy, *args, SystemState.MEASURED,
                                                      ground_wrench=self.grasp_wrench))
        t_sent = time.monotonic()  # the loop starts here: what follows counts in it
        if applied is not None:
            self.pub_applied.publish(applied)
        self.pub_true.publish(conv.system_state_bytes(self.team, s, *args, SystemState.TRUE,
                                                      ground_wrench=self.grasp_wrench))
        stamp = conv.stamp_from_seconds(s.t)
        if s.t >= self._t_clock + self._param('clock_period_s') - 1e-9:
            self.pub_clock.publish(fast_class(ClockMsg)(clock=conv.fast_stamp_from_seconds(s.t)))
            self._t_clock = s.t
        ticks_per_s = max(1, round(1.0 / self.c.control_period_s))
        marker_hz = self._param('marker_rate_hz')
        if marker_hz > 0 and k % max(1, round(ticks_per_s / marker_hz)) == 0:
            self.pub_markers.publish(build_markers(self.team, s, self.tension, self.taut, stamp))
        duration = self._param('duration_s')
        done = duration > 0 and s.t >= duration - 1e-9
        if k % ticks_per_s == 0 or done:
            self.publish_diagnostics(final=done)
        if done:
            self.timer.cancel()
            self.get_logger().info(f'duration {duration} s reached at tick {k}')
            self.finished.set_result(True)
            return
        self._t_state_pub = t_sent
        self.rt_latency.published(k, t_sent)
        self.gate.open(k, self._t_state_pub)
        if self.c.mode == 'lockstep':
            self.timer.reset()

    def publish_diagnostics(self, final: bool = False) -> None:
        values = sim_values(tick=self.tick, t=self.state.t, mode=self.c.mode,
                            rtf=self.rtf.mark(time.monotonic(), self.state.t), gate=self.gate,
                            rt=self.rt, table=self.table, rejected=self.rejected,
                            slack_events=self.slack_events, taut_events=self.taut_events)
        self.pub_diag.publish(build_diagnostics(conv.stamp_from_seconds(self.state.t), values,
                                                self.table.stale(), final))


def main(args: list[str] | None = None) -> int:
    if answer_help('sim_node', HELP_SUMMARY, help_docs(), args, HELP_EXAMPLE, HELP_NOTES):
        return 0
    rclpy.init(args=args)
    node, rc = None, 0
    try:
        node = SimNode()
        executor = LeanExecutor()
        executor.add_node(node)
        executor.spin_until_future_complete(node.finished)
        deadline = time.monotonic() + FLUSH_S  # let DDS deliver the final state/diagnostics
        while rclpy.ok() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=deadline - time.monotonic())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as err:
        print(f'sim_node: configuration error: {err}', file=sys.stderr)
        rc = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
