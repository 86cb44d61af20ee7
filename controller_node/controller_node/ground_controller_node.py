"""ground_controller: /ground{j}/wrench_setpoint k + /sim/state k -> /ground{j}/command k.

Paper 2, eq. (1): the end-effector's imposed dynamics ``M_g vdot_g = u_g - D_g v_g - h_g``;
to exert the grasp wrench h_g,d (tension_distributor in hetero mode) while following the
object, the robot commands ``u_g = h_g,d + M_g vdot_g,d + D_g v_g`` (:mod:`.hetero`), with
vdot_g,d the grasp point's acceleration of the object's commanded motion (the payload reference
extrapolated to the tick's stamp plus the task-space law's (23) feedback on the measured object
state of /sim/state k: the acceleration the object is asked to have) and v_g the
end-effector's measured twist of /sim/state k. The setpoint and the state are joined by tick (one command per tick; sim_node
with ``ground_lockstep`` waits for it).

Input validation: non-finite messages, a setpoint for another robot, a state without this
robot are rejected and counted. Stale setpoint: when a state tick k arrives and the newest
setpoint is older than ``setpoint_timeout_s`` (sim time), the robot yields: h_g,d = 0 (it only
follows the object, compliantly) and the command for k goes out at once (``yield_ticks``).
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np
from cable_transport.control.task_space import PayloadReference
from cable_transport.hetero.execute import commanded_acceleration, grasp_accelerations
from cable_transport_msgs.msg import GroundCommand, PayloadReference as PayloadReferenceMsg, SystemState
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from cable_transport_ros.fastio import fast_publisher, fast_subscription
from cable_transport_ros.qos import control_subscription_qos
from cable_transport_ros.validate import reference_problem

from . import conversions as cv
from .common import (QOS_CONTROL, TOPIC_REFERENCE, TOPIC_STATE, NodeHealth, ParamSpec,
                     ReferenceTracker, TickJoin, WallWatchdog, declare_params, diagnostics_spec,
                     load_team_param, node_help, run_node, topic_ground_command, topic_ground_setpoint)
from .hetero import ground_command, ground_input, wrench_of


def ground_controller_specs(team: Any = None) -> list[ParamSpec]:
    """The node's own parameters; also its ``--help``."""
    n = len(team.ground) if team is not None else 1
    return [
        ParamSpec('robot_id', 0, 'index of the ground robot', range=(0, max(0, n - 1)), read_only=True),
        ParamSpec('setpoint_timeout_s', 0.1, 'setpoint older than this [s, sim time] -> yield (h_g,d = 0)',
                  range=(0.0, 1e6)),
        ParamSpec('reference_timeout_s', 0.5, 'reference older than this [s, sim time] -> hold the last pose',
                  range=(0.0, 1e6)),
        ParamSpec('state_timeout_s', 1.0, 'no state for this long [s, wall] -> WARN + timeout count (0 = off)',
                  range=(0.0, 1e6)),
    ]


class GroundControllerNode(Node):
    """One ground robot's end-effector command (see module docstring)."""

    def __init__(self, node_name: str = 'ground_controller', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.team = load_team_param(self)
        if not self.team.ground:
            raise ValueError('the team has no ground robots (team_config)')
        p = declare_params(self, ground_controller_specs(self.team) + [diagnostics_spec()])
        self.j = int(p['robot_id'])
        self._timeout = float(p['setpoint_timeout_s'])
        self._refs = ReferenceTracker(p['reference_timeout_s'])
        self._state_wd = WallWatchdog(p['state_timeout_s'])
        self._sp: Optional[tuple[float, np.ndarray]] = None  # stamp, h_g,d of the newest setpoint
        self._pose0: Optional[tuple[float, PayloadReference]] = None  # (stamp, first state)
        self.health = NodeHealth(self, p['diagnostics_period_s'], status_fn=self._status)
        self.health.counters.extra['yield_ticks'] = 0
        self.health.checks.append(lambda: self._state_wd.check() and self._count_timeout())
        self._join = TickJoin(('state', 'setpoint'), self._on_tick)
        self._pub = fast_publisher(self, GroundCommand, topic_ground_command(self.j), QOS_CONTROL)
        q = control_subscription_qos(self)
        fast_subscription(self, GroundCommand, topic_ground_setpoint(self.j), self._on_setpoint, q,
                          self.health.reject_undecodable)
        fast_subscription(self, SystemState, TOPIC_STATE, self._on_state, q, self.health.reject_undecodable)
        fast_subscription(self, PayloadReferenceMsg, TOPIC_REFERENCE, self._on_reference, q,
                          self.health.reject_undecodable)

    def _count_timeout(self) -> None:
        self.health.counters.timeouts += 1

    def _add(self, name: str, tick: int, item: Any) -> None:
        before = self._join.dropped + self._join.stale
        self._join.add(name, tick, item)
        self.health.counters.dropped_stale_ticks += self._join.dropped + self._join.stale - before

    def _on_setpoint(self, msg: GroundCommand) -> None:
        self.health.counters.received += 1
        if not cv.is_finite_msg(msg) or msg.robot_id != self.j:
            self.health.reject('nonfinite' if not cv.is_finite_msg(msg) else 'invalid',
                               f'{topic_ground_setpoint(self.j)} (robot_id {msg.robot_id})')
            return
        h = wrench_of(msg)
        self._sp = (cv.stamp_to_s(msg.header.stamp), h)
        self._add('setpoint', msg.tick, h)

    def _on_reference(self, msg: PayloadReferenceMsg) -> None:
        problem = reference_problem(msg)
        if problem is not None:
            self.health.reject('nonfinite' if problem == 'nonfinite' else 'invalid', f'{TOPIC_REFERENCE} ({problem})')
            return
        self._refs.update(cv.payload_reference_from_msg(msg), cv.stamp_to_s(msg.header.stamp))

    def _on_state(self, msg: SystemState) -> None:
        self.health.counters.received += 1
        if not cv.is_finite_msg(msg) or len(msg.ground) != len(self.team.ground):
            self.health.reject('nonfinite' if not cv.is_finite_msg(msg) else 'invalid',
                               f'{TOPIC_STATE} ({len(msg.ground)} ground robots)')
            return
        self._state_wd.feed()
        if self._pose0 is None:  # before any reference: moving as measured (task_space_node)
            self._pose0 = (cv.stamp_to_s(msg.header.stamp),
                           cv.reference_moving_with_state(cv.payload_state_from_msg(msg)))
        t = cv.stamp_to_s(msg.header.stamp)
        if self._sp is None or t - self._sp[0] > self._timeout + 1e-9:
            self.health.counters.extra['yield_ticks'] += 1
            self._publish(msg, np.zeros(6))
            return
        self._add('state', msg.tick, msg)

    def _on_tick(self, tick: int, msgs: dict[str, Any]) -> None:
        self._publish(msgs['state'], msgs['setpoint'])

    def _publish(self, state: SystemState, h_d: np.ndarray) -> None:
        t = cv.stamp_to_s(state.header.stamp)
        t0, first = self._pose0
        ref, _ = self._refs.at(t, cv.reference_before_first(first, t - t0, self._refs.watchdog.timeout_s)
                               if self._refs.ref is None else None)
        est = cv.payload_state_from_msg(state)
        acc_c, wdot_c = commanded_acceleration(self.team, ref, est.p_W, est.R_WL, est.v_W, est.omega_W)
        acc = grasp_accelerations(self.team, est.R_WL, est.omega_W, acc_c, wdot_c)[self.j]
        b = cv.body_from_msg(state.ground[self.j])
        u = ground_input(self.team, self.j, h_d, acc, np.concatenate([b.v_W, b.omega_W]))
        self._pub.publish(ground_command(self.j, u, cv.copy_header(state.header), state.tick))
        self.health.counters.published += 1

    def _status(self) -> tuple[int, str]:
        if self._state_wd.timed_out:
            return DiagnosticStatus.WARN, f'no {TOPIC_STATE}'
        if self._sp is None:
            return DiagnosticStatus.WARN, 'no wrench setpoint yet: yielding'
        return DiagnosticStatus.OK, 'ok'


def main(args: Optional[list[str]] = None) -> int:
    if node_help('ground_controller', __doc__, ground_controller_specs, args):
        return 0
    return run_node(GroundControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
