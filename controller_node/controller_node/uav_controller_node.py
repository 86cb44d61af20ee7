"""uav_controller: /uav{i}/anchor_reference k -> /uav{i}/command k.

Paper 1, eqs. (27)-(28) (core: cable_transport.control.uav). ``state_source``:
- ``setpoint`` (default): the UAV's measured state of tick k comes inside its anchor reference
  (anchor_reference copies it from /sim/state k): one delivery per tick, no SystemState decode;
- ``system_state``: the node joins its anchor reference k with /sim/state k itself (a vehicle
  whose own state does not pass through the ground station).
``vehicle_mode``:
- ``attitude``: the outer loop (27) runs here; the command carries thrust + R_d + omega_d and
  the vehicle's onboard loop (28) tracks the attitude (the simulator runs it at 1 kHz);
- ``torque``: (28) also runs here, at the control rate; the command carries thrust + torque.
Slack cables (core uav.py, "Slack cables"): the cable feed-forward n t_d is gated by the
anchor reference's ``tension_measured`` (none while the cable is slack) and the outer loop is
tilt-limited to uav.TILT_MAX_RAD, in both paths (the float path and position_control).

Stale setpoint (``system_state`` only): when a state tick k arrives and the newest anchor reference is older than
``setpoint_timeout_s`` (sim time; before the first one: that long after the first state), the
UAV hovers in place: position latched when the episode starts, zero velocity/acceleration,
feed-forward of the measured cable tension along the measured cable direction, yaw latched.
A command for tick k is then published at once (counted in ``hover_ticks``) and a late anchor
reference for k is ignored. The first fresh setpoint ends the episode. With ``setpoint`` the
node has no state without a setpoint and publishes nothing; the vehicle's own command timeout
takes over (the simulator holds the last command ``command_timeout_s``, then holds position).
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Optional

import numpy as np
from cable_transport.control.uav import (TILT_MAX_RAD, AnchorSetpoint, UavState, attitude_control,
                                         position_control, position_control_floats)
from cable_transport.geometry import quat_z_axis, rot_rows_to_quat, rot_to_rpy
from cable_transport_msgs.msg import AnchorReference, SystemState, UavCommand
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from cable_transport_ros.fastio import fast_publisher, fast_subscription
from cable_transport_ros.qos import control_subscription_qos
from cable_transport_ros.validate import anchor_problem, state_problem

from . import conversions as cv
from .gains import LATENCY_BUDGET_SPEC, effective_gains
from .params import (CONTROL_RATE_SPEC, UAV_STATE_SOURCE_SPEC, uav_controller_specs, uav_id_spec,
                     uav_settable_specs)
from .common import (QOS_CONTROL, TOPIC_STATE, NodeHealth, ParamSpec, TickJoin,
                     WallWatchdog, declare_params, diagnostics_spec, load_team_param,
                     node_help, on_set_validator, run_node, topic_anchor_reference, topic_uav_command)


class UavControllerNode(Node):
    """Joint-space controller of one UAV (see module docstring)."""

    def __init__(self, node_name: str = 'uav_controller', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.team = load_team_param(self)
        self.uav_id = int(declare_params(self, [uav_id_spec(self.team)])['uav_id'])
        self.uav = self.team.uavs[self.uav_id]
        g = self.team.gains
        self._specs = uav_settable_specs(self.team)
        p = declare_params(self, self._specs + [diagnostics_spec(), UAV_STATE_SOURCE_SPEC, CONTROL_RATE_SPEC,
                                                LATENCY_BUDGET_SPEC])
        self._rate = float(p['control_rate_hz'])
        self._budget = float(p['latency_budget_s'])
        self._from_setpoint = p['state_source'] == 'setpoint'
        self._mode = p['vehicle_mode']
        self._set_gains(replace(g, **{k: np.array(p[k]) for k in ('k1', 'k2', 'kp_att', 'kd_att')}))
        self._timeout = float(p['setpoint_timeout_s'])
        self._state_wd = WallWatchdog(p['state_timeout_s'])
        self._sp_stamp: Optional[float] = None
        self._t_first: Optional[float] = None
        self._hover: Optional[AnchorSetpoint] = None
        self.health = NodeHealth(self, p['diagnostics_period_s'], status_fn=self._status)
        self.health.counters.extra['hover_ticks'] = 0
        self.health.watch_publishers(topic_anchor_reference(self.uav_id),
                                     *([] if p['state_source'] == 'setpoint' else [TOPIC_STATE]))
        self.health.checks.append(lambda: self._state_wd.check() and self._count_timeout())
        self._join = TickJoin(('state', 'setpoint'), self._on_tick)
        self.add_on_set_parameters_callback(on_set_validator(self._specs, self._apply))
        self._pub = fast_publisher(self, UavCommand, topic_uav_command(self.uav_id), QOS_CONTROL)
        sub_qos = control_subscription_qos(self)
        fast_subscription(self, AnchorReference, topic_anchor_reference(self.uav_id), self._on_setpoint,
                          sub_qos, self.health.reject_undecodable)
        if not self._from_setpoint:
            fast_subscription(self, SystemState, TOPIC_STATE, self._on_state, sub_qos,
                              self.health.reject_undecodable)

    def _apply(self, changed: dict[str, Any]) -> None:
        self._mode = changed.get('vehicle_mode', self._mode)
        self._timeout = float(changed.get('setpoint_timeout_s', self._timeout))
        self._state_wd.timeout_s = changed.get('state_timeout_s', self._state_wd.timeout_s)
        gains = {k: np.array(v) for k, v in changed.items() if k in ('k1', 'k2', 'kp_att', 'kd_att')}
        if gains:
            self._set_gains(replace(self._given, **gains))

    def _set_gains(self, given: Any) -> None:
        """The given gains (parameters) and the ones in use: scaled for the rate (gains.py)."""
        self._given = given
        self._gains = effective_gains(self, given, self._rate, self._budget, 'uav')
        self._k12 = (self._gains.k1.tolist(), self._gains.k2.tolist())  # the float path's copy

    def _count_timeout(self) -> None:
        self.health.counters.timeouts += 1

    # -- inputs ---------------------------------------------------------------------------------
    def _add(self, name: str, msg: Any) -> bool:
        before = self._join.dropped + self._join.stale
        fired = self._join.add(name, msg.tick, msg)
        self.health.counters.dropped_stale_ticks += self._join.dropped + self._join.stale - before
        return fired

    def _on_setpoint(self, msg: AnchorReference) -> None:
        self.health.counters.received += 1
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', topic_anchor_reference(self.uav_id))
            return
        problem = anchor_problem(msg, self.uav_id, self._rate)
        if problem is not None:  # before the stamp, the join or a command see it
            self.health.reject('invalid', f'{topic_anchor_reference(self.uav_id)} ({problem})')
            return
        self._sp_stamp = cv.stamp_to_s(msg.header.stamp)
        if self._from_setpoint:
            self._state_wd.feed()
            if self._mode == 'attitude':
                self._command_floats(msg)
                return
            self._command(cv.uav_state_from_body(msg.uav_state), _setpoint(msg), cv.copy_header(msg.header),
                          msg.tick)
            return
        self._add('setpoint', msg)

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
        self._t_first = t if self._t_first is None else self._t_first
        if self._add('state', msg):
            return
        last = self._sp_stamp if self._sp_stamp is not None else self._t_first
        if t - last > self._timeout:
            self._join.mark_done(msg.tick)
            self._command(cv.uav_state_from_body(msg.uavs[self.uav_id]), self._hover_setpoint(msg),
                          cv.copy_header(msg.header), msg.tick)
            self.health.counters.extra['hover_ticks'] += 1
            self.health.log_throttled('hover', f'anchor reference stale ({t - last:.3f} s): hovering in place')

    # -- commands -------------------------------------------------------------------------------
    def _hover_setpoint(self, state: SystemState) -> AnchorSetpoint:
        if self._hover is None:
            i = self.uav_id
            us = cv.uav_state_from_body(state.uavs[i])
            geo = cv.measured_cable_geometry(self.team, state)
            t_i = float(state.cable_tension[i]) if len(state.cable_tension) == self.team.m else 0.0
            n_i = geo.n_W[i] if np.all(np.isfinite(geo.n_W[i])) else np.array([0.0, 0.0, 1.0])
            self._hover = AnchorSetpoint(a_W=us.a_W, v_W=np.zeros(3), acc_W=np.zeros(3), n_W=n_i,
                                         tension=max(t_i, 0.0), yaw=float(rot_to_rpy(us.R_WB)[2]))
        return self._hover

    def _on_tick(self, tick: int, msgs: dict[str, Any]) -> None:
        self._hover = None
        state = msgs['state']
        self._command(cv.uav_state_from_body(state.uavs[self.uav_id]), _setpoint(msgs['setpoint']),
                      cv.copy_header(state.header), tick)

    def _command(self, us: UavState, sp: AnchorSetpoint, header: Any, tick: int) -> None:
        cmd = position_control(self.uav, self._gains, us, sp, self.team.gravity)
        if self._mode == 'torque':
            torque = attitude_control(self.uav, self._gains, us.R_WB, us.omega_B, cmd.R_d, cmd.omega_d_B)
            out = cv.uav_command_torque_msg(self.uav_id, cmd, torque, header, tick)
        else:
            out = cv.uav_command_attitude_msg(self.uav_id, cmd, header, tick)
        if not cv.is_finite_msg(out):
            self.health.reject('invalid', 'computed command (non-finite)')
            return
        self._pub.publish(out)
        self.health.counters.published += 1

    def _command_floats(self, msg: AnchorReference) -> None:
        """:meth:`_command` in attitude mode from an anchor reference carrying the UAV's state,
        on plain floats (the same arithmetic as position_control, tested equal): no rotation
        matrix, no numpy; attitude mode needs only the body z axis of the measured attitude."""
        b = msg.uav_state
        p, q, v = b.pose.position, b.pose.orientation, b.twist.linear
        sp_p, sp_v, sp_a, n = msg.position, msg.velocity, msg.acceleration, msg.cable_direction
        uav = self.uav
        thrust, R = position_control_floats(
            uav.mass, *self._k12, (p.x, p.y, p.z), (v.x, v.y, v.z), quat_z_axis(q.w, q.x, q.y, q.z),
            (sp_p.x, sp_p.y, sp_p.z), (sp_v.x, sp_v.y, sp_v.z), (sp_a.x, sp_a.y, sp_a.z),
            (n.x, n.y, n.z), msg.tension, 0.0, self.team.gravity, uav.thrust_min, uav.thrust_max,
            tension_meas=msg.tension_measured, tilt_max=TILT_MAX_RAD)
        q_d = rot_rows_to_quat(*R)
        if not (math.isfinite(thrust) and all(map(math.isfinite, q_d))):
            self.health.reject('invalid', 'computed command (non-finite)')
            return
        self._pub.publish(cv.uav_command_attitude_floats(self.uav_id, thrust, q_d, msg.header, msg.tick))
        self.health.counters.published += 1

    def _status(self) -> tuple[int, str]:
        if self._state_wd.timed_out:
            return DiagnosticStatus.WARN, 'no anchor reference' if self._from_setpoint else 'no /sim/state'
        if self._hover is not None:
            return DiagnosticStatus.WARN, 'anchor reference stale: hovering in place'
        return DiagnosticStatus.OK, f'{self._mode} mode'


def _setpoint(msg: AnchorReference) -> AnchorSetpoint:
    """The core setpoint of an anchor reference, with its measured tension (feed-forward gate)."""
    return replace(cv.anchor_setpoint_from_msg(msg), tension_measured=float(msg.tension_measured))


def main(args: Optional[list[str]] = None) -> int:
    if node_help('uav_controller', __doc__, uav_controller_specs, args,
                 'uav_controller --ros-args -r __ns:=/uav0 -p uav_id:=0'):
        return 0
    return run_node(UavControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
