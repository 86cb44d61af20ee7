"""SimNode: the multibody simulator as a ROS 2 node; owns /clock (docs/GRAPH_CONTRACT.md).

Lockstep: publish /clock, /sim/state_true, /sim/state for tick k, then advance one control
period when a command with tick == k arrived from every UAV (event driven from the command
callback), or when a steady-clock timer finds lockstep_timeout_s passed (counted). Real time:
a steady-clock timer at the control rate advances with the latest commands. Logic lives in
lockstep.py (gate, command hold), startup.py (when tick 0 goes out), publishing.py (what a
tick publishes), conversions.py, markers.py, params.py (incl. the thrust-loss fault),
diagnostics.py, inputs.py (the command callbacks), trace.py (CT_SIM_TRACE); the process
(signals, clean stop) in runner.py.
"""
from __future__ import annotations

import time
from functools import partial
from typing import Any

from cable_transport_ros.fastio import fast_subscription
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.task import Future

from cable_transport_msgs.msg import GroundCommand, UavCommand

from . import conversions as conv
from .diagnostics import RtfMeter, publish_sim_diagnostics
from .inputs import CommandInputs
from .lockstep import CommandTable, LatencyTracker, LockstepGate, RealtimeStats
from .params import declare_parameters
from .physics import Physics
from .publishing import TickPublishers
from .qos import QOS_COMMAND
from .startup import START_LATE, STARTUP_CHECK_S, WAIT, StartupCheck
from .trace import Trace

TIMER_SLACK_S = 1e-3     # [s, wall] a timeout timer firing this early still counts


class SimNode(CommandInputs, Node):
    def __init__(self, **node_kwargs) -> None:
        super().__init__('sim_node', **node_kwargs)
        c = self.c = declare_parameters(self)
        self.team, m = c.team, c.team.m
        self.phys = Physics(c)
        G = len(self.team.ground)
        self.table = CommandTable(self.phys.hover_rows, self._safe_row, self._param('command_timeout_s'))
        # hetero scenarios: ground robot j is lockstep slot m + j
        self.gate = LockstepGate(m + (G if c.ground_lockstep else 0), self._param('lockstep_timeout_s'))
        self.rt = RealtimeStats(c.control_period_s)
        self.rt_latency = LatencyTracker(m)  # real-time mode: commands lag the clock
        self.tick = 0
        self.rejected = {r: 0 for r in conv.REJECT_REASONS}
        self.finished = Future()  # done when duration_s is reached or stop() was called
        self.stopped_by = ''      # why stop() was called ('' = not stopped)
        self.rtf = RtfMeter()
        self.pubs = TickPublishers(self, self.team, c.control_period_s)
        self.last_cmd: list[UavCommand | None] = [None] * m  # last valid message per UAV
        self._t_state_pub = time.monotonic()  # [s, wall] /sim/state of the open tick went out
        cmd_qos = QoSProfile(depth=int(self._param('queue_depth')), history=QOS_COMMAND.history,
                             reliability=QOS_COMMAND.reliability, durability=QOS_COMMAND.durability)
        for i in range(m):
            fast_subscription(self, UavCommand, f'/uav{i}/command', partial(self._on_command, i),
                              cmd_qos, self._on_undecodable)
        for j in range(G):
            self.create_subscription(GroundCommand, f'/ground{j}/command', self._on_ground, cmd_qos)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        period = c.control_period_s if c.mode == 'realtime' else self.gate.timeout_s
        self.timer = self.create_timer(period, self._on_timer, clock=steady, autostart=False)
        G_lock = G if c.ground_lockstep else 0
        self.startup_check = StartupCheck(
            self, c.mode == 'lockstep', [f'/uav{i}/command' for i in range(m)]
            + [f'/ground{j}/command' for j in range(G_lock)], c.startup_subscribers, time.monotonic())
        self.startup = self.create_timer(STARTUP_CHECK_S, self._on_startup, clock=steady)
        self.held = bool(self.get_parameter('hold').value)
        self.extra_publishers = 0  # diagnostics periods with more than one publisher on a command topic
        self._advance_on_release: float | None = None  # latency of a tick completed while held
        self.add_post_set_parameters_callback(self._on_params)
        self.trace = Trace.from_env()  # CT_SIM_TRACE: timing of every tick (trace.py)
        self.get_logger().info(f'{m} UAVs, {G} ground robots, mode {c.mode}, '
                               f'{c.steps_per_tick} physics steps per tick')
        if c.thrust_loss_uav >= 0:
            lo, hi = c.thrust_loss_window_s
            self.get_logger().info(f'fault: UAV {c.thrust_loss_uav} has no thrust in [{lo:g}, {hi:g}) s')
        if c.mode == 'lockstep':
            self.get_logger().info(
                f'lockstep: tick 0 goes out once /sim/state has a subscriber, /uav0..{m - 1}'
                f'/command have publishers and the graph has not changed for 1 s, at most '
                f'{self._param("startup_timeout_s"):g} s from now; then every tick waits for the '
                'commands of all UAVs')

    @property
    def state(self) -> Any:
        return self.phys.state

    @property
    def ground_wrench(self) -> Any:
        return self.phys.ground_wrench

    def _param(self, name: str) -> float:
        return float(self.get_parameter(name).value)

    def _safe_row(self, i: int) -> conv.UavRow:
        return self.phys.failsafe_row(i)  # position hold (physics.py)

    def stop(self, why: str) -> None:
        """End the run now (a signal, runner.py): no further tick; the spin returns."""
        if self.finished.done():
            return
        self.stopped_by = why
        self.timer.cancel()
        self.startup.cancel()
        self.get_logger().info(f'{why}: stopping at tick {self.tick}')
        self.publish_diagnostics(final=True)
        self.finished.set_result(True)

    # ------------------------------------------------------------------ clock protocol
    def _on_startup(self) -> None:
        verdict = self.startup_check.poll(time.monotonic(), self._param('startup_timeout_s'))
        if verdict == WAIT:
            return
        self.startup.cancel()
        if verdict == START_LATE:
            self.get_logger().warning(
                f'startup_timeout_s passed without {", ".join(self.startup_check.not_connected())}: '
                f'starting anyway; each tick without all commands waits lockstep_timeout_s '
                f'({self.gate.timeout_s:g} s wall), then advances with the last (or hover) '
                'commands (start the controllers, or run the graph with ct_demo)')
        self.rtf.mark(time.monotonic(), self.state.t)
        self._publish_tick()
        self.timer.reset()

    def _on_timer(self) -> None:
        now = time.monotonic()
        if self.c.mode == 'realtime':
            self.rt.fired(now)
            tick = self.tick
            if self.trace:
                self.trace.start()
            self._advance(latency_s=self.rt_latency.take())
            self.rt.work_done(time.monotonic() - now)
            if self.trace:
                self.trace.fired(now, tick)
        elif self.held:
            return  # hold: the open tick waits, uncounted (released in _on_params)
        elif self.gate.expired(now + TIMER_SLACK_S):
            self.gate.count_timeout()
            m = self.team.m
            missing = ', '.join(f'UAV {i}' if i < m else f'ground robot {i - m}' for i in self.gate.missing())
            self.get_logger().warning(
                f'tick {self.tick}: no command from {missing} within lockstep_timeout_s '
                f'({self.gate.timeout_s:g} s wall); advancing with the last (or hover) commands '
                f'({self.gate.timeouts} timeouts so far)', throttle_duration_sec=5.0)
            self._advance()

    def _on_params(self, params) -> None:
        for p in params:
            if p.name == 'command_timeout_s':
                self.table.command_timeout_s = float(p.value)
            elif p.name == 'hold':
                self._set_hold(bool(p.value))
            elif p.name == 'lockstep_timeout_s':
                self.gate.timeout_s = float(p.value)
                if self.c.mode == 'lockstep':
                    self.timer.timer_period_ns = int(p.value * 1e9)

    def _set_hold(self, held: bool) -> None:
        if held == self.held:
            return
        self.held = held
        self.get_logger().info(f'hold {"on: no tick advances" if held else "released"} at tick {self.tick}')
        if held or self.c.mode != 'lockstep':
            return
        if self._advance_on_release is not None:
            latency, self._advance_on_release = self._advance_on_release, None
            self._advance(latency_s=latency)
        elif self.gate.tick is not None:  # the open tick's timeout starts again from now
            self.gate.opened_at = time.monotonic()
            self.timer.reset()

    def _complete(self, latency_s: float) -> None:
        """Every command of the open tick arrived: advance, or after the hold."""
        if self.held and self.c.mode == 'lockstep':
            self._advance_on_release = latency_s
            return
        self._advance(latency_s=latency_s)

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
        t_phys = time.monotonic()
        self.phys.advance(rows)
        if self.trace:
            self.trace.physics(time.monotonic() - t_phys)
        self.tick += 1
        self._publish_tick(applied)

    def _publish_tick(self, applied: Any = None) -> None:
        """Publish the new tick (publishing.py), diagnostics once per sim second and at the
        end; then open the lockstep gate for it."""
        s, k = self.state, self.tick
        t_sent = self.pubs.publish(s, self.phys.measured(), self.phys.cables(), k, self.phys.grasp_wrench,
                                   applied, self._param('clock_period_s'), self._param('marker_rate_hz'))
        duration = self._param('duration_s')
        done = duration > 0 and s.t >= duration - 1e-9
        if k % self.pubs.ticks_per_s == 0 or done:
            self.publish_diagnostics(final=done)
        if done:
            self.timer.cancel()
            self.get_logger().info(f'duration {duration} s reached at tick {k}')
            self.finished.set_result(True)
            return
        self._t_state_pub = t_sent
        self.rt_latency.published(k, t_sent)
        if self.trace:
            self.trace.published(t_sent, k)
        self.gate.open(k, self._t_state_pub)
        if self.c.mode == 'lockstep':
            self.timer.reset()

    def publish_diagnostics(self, final: bool = False) -> None:
        publish_sim_diagnostics(self, final)
