"""task_space_controller: /sim/state k (+ latest /payload/reference) -> /task_space/command k.

Paper 1, eq. (23) (core: cable_transport.control.task_space.task_space_wrench). The latest
reference is extrapolated (second order) to the state's stamp. The command also carries the
measured payload orientation and cable directions, the geometry J_R of the tension
distributor, so that node needs no /sim/state of its own. Stale behaviour:
- a late reference (sim time, state stamp - reference stamp): extrapolated for up to 0.1 s
  (conversions.REFERENCE_COAST_S), then braked to rest (0.5 m/s^2, 0.5 rad/s^2) and held;
  older than ``reference_timeout_s``: counted in ``reference_stale_ticks``;
- none received yet (a start, or a restart mid-run: /sim/state comes first): the first
  measured pose moving with the measured twist, as if it were a reference stamped then
  (conversions.reference_before_first), so a restarted controller does not pull a moving
  payload back to where it restarted; counted in ``reference_stale_ticks``;
- no state for ``state_timeout_s`` (wall clock): nothing can be computed; the diagnostics go
  WARN and ``timeouts`` counts the episode.
Non-finite messages are rejected (counted, throttled log); nothing is published for them.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Any, Optional

import numpy as np
from cable_transport.control.task_space import PayloadReference, task_space_wrench
from cable_transport_msgs.msg import PayloadReference as PayloadReferenceMsg
from cable_transport_msgs.msg import SystemState, TaskSpaceCommand
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node

from cable_transport_ros.fastio import fast_publisher, fast_subscription
from cable_transport_ros.qos import control_subscription_qos
from cable_transport_ros.cdr import fast_class
from cable_transport_ros.validate import reference_problem, state_problem

from . import conversions as cv
from .gains import effective_gains
from .params import task_space_specs
from .common import (QOS_CONTROL, TOPIC_REFERENCE, TOPIC_STATE, TOPIC_TASK_SPACE,
                     NodeHealth, ParamSpec, ReferenceTracker, WallWatchdog, declare_params,
                     diagnostics_spec, load_team_param, node_help, on_set_validator, run_node)


class TaskSpaceControllerNode(Node):
    """Task-space inverse dynamics (23) as a node (see module docstring)."""

    def __init__(self, node_name: str = 'task_space_controller', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.team = load_team_param(self)
        g = self.team.gains
        self._specs = task_space_specs(self.team)
        p = declare_params(self, self._specs + [diagnostics_spec()])
        self._rate, self._budget = float(p['control_rate_hz']), float(p['latency_budget_s'])
        self._set_gains(replace(g, K1=np.array(p['K1']), K2=np.array(p['K2'])))
        self._refs = ReferenceTracker(p['reference_timeout_s'])
        self._state_wd = WallWatchdog(p['state_timeout_s'])
        self._first_pose: Optional[tuple[float, PayloadReference]] = None  # (stamp, first state)
        self.health = NodeHealth(self, p['diagnostics_period_s'], status_fn=self._status)
        self.health.counters.extra['reference_stale_ticks'] = 0
        self.health.checks.append(self._check_state_timeout)
        self.health.watch_publishers(TOPIC_STATE, TOPIC_REFERENCE)
        self.add_on_set_parameters_callback(on_set_validator(self._specs, self._apply))
        self._pub = fast_publisher(self, TaskSpaceCommand, TOPIC_TASK_SPACE, QOS_CONTROL)
        self._pub_w = (fast_publisher(self, WrenchStamped, '~/wrench', QOS_CONTROL)
                       if p['publish_wrench_stamped'] else None)
        sub_qos = control_subscription_qos(self)
        fast_subscription(self, PayloadReferenceMsg, TOPIC_REFERENCE, self._on_reference, sub_qos,
                          self.health.reject_undecodable)
        fast_subscription(self, SystemState, TOPIC_STATE, self._on_state, sub_qos,
                          self.health.reject_undecodable)

    # -- parameters -----------------------------------------------------------------------------
    def _apply(self, changed: dict[str, Any]) -> None:
        if 'K1' in changed or 'K2' in changed:
            self._set_gains(replace(self._given, K1=np.array(changed.get('K1', self._given.K1)),
                                    K2=np.array(changed.get('K2', self._given.K2))))
        if 'reference_timeout_s' in changed:
            self._refs.watchdog.timeout_s = changed['reference_timeout_s']
        if 'state_timeout_s' in changed:
            self._state_wd.timeout_s = changed['state_timeout_s']

    def _set_gains(self, given: Any) -> None:
        """The given gains (parameters) and the ones in use: scaled for the rate (gains.py)."""
        self._given = given
        self._gains = effective_gains(self, given, self._rate, self._budget, 'task_space')

    # -- inputs ---------------------------------------------------------------------------------
    def _on_reference(self, msg: PayloadReferenceMsg) -> None:
        problem = reference_problem(msg, self._rate)  # the same test ct_report applies to a recording
        if problem is not None:
            self.health.reject('nonfinite' if problem == 'nonfinite' else 'invalid',
                               f'{TOPIC_REFERENCE} ({problem})')
            return
        if not self._refs.update(cv.payload_reference_from_msg(msg), cv.stamp_to_s(msg.header.stamp)):
            self.health.reject('invalid', f'{TOPIC_REFERENCE} (older than the one in use)')

    def _on_state(self, msg: SystemState) -> None:
        self.health.counters.received += 1
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_STATE)
            return
        problem = state_problem(msg, self.team.m, self._rate)
        if problem is not None:
            self.health.reject('invalid', f'{TOPIC_STATE} ({problem})')
            return
        self._state_wd.feed()
        t = cv.stamp_to_s(msg.header.stamp)
        state = cv.payload_state_from_msg(msg)
        if self._first_pose is None:
            self._first_pose = (t, cv.reference_moving_with_state(state))
        t0, first = self._first_pose
        ref, stale = self._refs.at(t, cv.reference_before_first(first, t - t0, self._refs.watchdog.timeout_s)
                                   if self._refs.ref is None else None)
        if stale:
            self.health.counters.extra['reference_stale_ticks'] += 1
            if self._refs.ref is not None:
                self.health.log_throttled('ref', 'payload reference stale: holding its last pose')
        out = task_space_wrench(self.team.payload, self._gains, state, ref, self.team.gravity)
        header = cv.copy_header(msg.header)
        geo = cv.measured_cable_geometry(self.team, msg)
        if not np.all(np.isfinite(geo.n_W)):
            self.health.reject('invalid', f'{TOPIC_STATE} (a UAV at its attachment point: no cable direction)')
            return
        cmd = cv.task_space_command_msg(out, header, msg.tick, state.R_WL, geo.n_W, self._refs.stamp, ref)
        if not cv.is_finite_msg(cmd):
            self.health.reject('invalid', 'computed wrench (non-finite)')
            return
        self._pub.publish(cmd)
        self.health.counters.published += 1
        if self._pub_w is not None:
            self._pub_w.publish(fast_class(WrenchStamped)(header=header, wrench=cmd.wrench))

    # -- health ---------------------------------------------------------------------------------
    def _check_state_timeout(self) -> None:
        if self._state_wd.check():
            self.health.counters.timeouts += 1

    def _status(self) -> tuple[int, str]:
        if self._state_wd.timed_out:
            return DiagnosticStatus.WARN, 'no /sim/state'
        if self._refs.ref is not None and self._refs.stale_now:
            return DiagnosticStatus.WARN, 'payload reference stale: braked to rest'
        return DiagnosticStatus.OK, 'ok'


def main(args: Optional[list[str]] = None) -> int:
    if node_help('task_space_controller', __doc__, task_space_specs, args):
        return 0
    return run_node(TaskSpaceControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
