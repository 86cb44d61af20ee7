"""What sim_node publishes for one tick, in order: /sim/state (the controllers' critical path)
first, then what only the recorder and the tools read: /sim/applied_commands of the last tick,
/sim/state_true, /clock (every clock_period_s), /sim/markers (marker_rate_hz)."""
from __future__ import annotations

import time
from typing import Any

import numpy as np
from cable_transport_ros.cdr import fast_class
from cable_transport_ros.fastio import fast_publisher
from rclpy.node import Node

from cable_transport.model import Team
from cable_transport_msgs.msg import SystemState, UavCommandArray
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock as ClockMsg
from visualization_msgs.msg import MarkerArray

from . import conversions as conv
from .markers import build_markers
from .qos import QOS_CLOCK, QOS_DIAGNOSTICS, QOS_MARKERS, QOS_STATE


class TickPublishers:
    """The publishers of sim_node and the /clock and marker schedules."""

    def __init__(self, node: Node, team: Team, control_period_s: float) -> None:
        self.team = team
        self.ticks_per_s = max(1, round(1.0 / control_period_s))
        self.clock = fast_publisher(node, ClockMsg, '/clock', QOS_CLOCK)
        self.true = fast_publisher(node, SystemState, '/sim/state_true', QOS_STATE)
        self.meas = fast_publisher(node, SystemState, '/sim/state', QOS_STATE)
        self.markers = fast_publisher(node, MarkerArray, '/sim/markers', QOS_MARKERS)
        self.diag = node.create_publisher(DiagnosticArray, '/sim/diagnostics', QOS_DIAGNOSTICS)
        self.applied = fast_publisher(node, UavCommandArray, '/sim/applied_commands', QOS_STATE)
        self._t_clock = -float('inf')  # [s, sim] last /clock published

    def publish(self, state: Any, noisy: Any, cables: tuple, tick: int, grasp_wrench: np.ndarray,
                applied: Any, clock_period_s: float, marker_rate_hz: float) -> float:
        """Publish tick ``tick`` (cables: tension, taut, residual); returns the wall time
        [s, monotonic] right after /sim/state went out (the control loop starts there)."""
        team, args = self.team, (*cables, tick)
        self.meas.publish(conv.system_state_bytes(team, noisy, *args, SystemState.MEASURED,
                                                  ground_wrench=grasp_wrench))
        t_sent = time.monotonic()
        if applied is not None:
            self.applied.publish(applied)
        self.true.publish(conv.system_state_bytes(team, state, *args, SystemState.TRUE,
                                                  ground_wrench=grasp_wrench))
        if state.t >= self._t_clock + clock_period_s - 1e-9:
            self.clock.publish(fast_class(ClockMsg)(clock=conv.fast_stamp_from_seconds(state.t)))
            self._t_clock = state.t
        if marker_rate_hz > 0 and tick % max(1, round(self.ticks_per_s / marker_rate_hz)) == 0:
            self.markers.publish(build_markers(team, state, cables[0], cables[1],
                                               conv.stamp_from_seconds(state.t)))
        return t_sent
