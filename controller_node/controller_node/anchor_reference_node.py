"""anchor_reference: /tensions k (+ latest reference, internal motion) -> /uav{i}/anchor_reference k.

Paper 1, Prop. 1 (8)-(11) and Remark 5: the formation N_d (unit cable directions) is state of
this node, integrated every tick over the stamp difference to the previous tick with the
selected internal motion ((30) rigid with the payload, (29) shrink/bloom with rate alpha, or
fixed in the world). The anchors a = p_d + R_d b + rho n_d and their derivatives follow from the
desired payload motion (reference extrapolated to the tick's stamp). Each AnchorReference
carries n_d,i and the distributed tension t_d,i, and the UAV's measured state, cable direction
and tension of the same tick: /tensions k is joined with /sim/state k (TickJoin), so each UAV
controller needs exactly one message per tick (one SystemState decode here instead of m).

Initial formation (``initial_formation``): ``measured`` = cable directions of the first
/sim/state seen, ``team`` = team.initial.n_W.
Planned formation (``formation_source:=planned``, paper 2): the cable directions are
``n_i = R_d c^o_i(phi)`` of eq. (34) with phi, phidot, phiddot of the plan at the tick's stamp:
from ``plan_file`` when given (exact, whatever plan_follower's timing), else the latest
/formation/planned (plan_follower) extrapolated to the stamp (second order, like the
reference); until the first one arrives the formation is held rigid with the payload.
The applied alpha follows the commanded one at most ``alpha_rate_max`` [rad/s^2] (a ramp, with
its derivative fed into (29)'s second derivative), so a shrink/bloom button press moves the
anchors with continuous velocity instead of a velocity step; it is 0 outside SHRINK_BLOOM.
Mode/alpha: parameters ``internal_motion_mode``/``alpha`` and the latched /internal_motion
topic; the latest change wins. A late reference is extrapolated for up to 0.1 s
(conversions.REFERENCE_COAST_S), then braked to rest and held; older than
``reference_timeout_s`` it counts as stale; none yet (a start, or a
restart mid-run): the first measured payload pose moving with its measured twist, then braked
the same way (``initial_formation:=team``: the team's initial pose at rest).
"""
from __future__ import annotations

from typing import Any, Optional

import numpy as np
from cable_transport.control.task_space import PayloadReference
from cable_transport.kinematics import (FormationState, InternalMotionMode, anchor_kinematics,
                                        formation_step, internal_motion)
from cable_transport_msgs.msg import AnchorReference, AnchorReferenceArray, InternalMotion
from cable_transport_msgs.msg import PayloadReference as PayloadReferenceMsg
from cable_transport_msgs.msg import PlannedFormation, SystemState, TaskSpaceCommand, TensionVector
from cable_transport.hetero.execute import load_plan_file
from cable_transport.planning.formation import directions_world
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node

from cable_transport_ros.fastio import fast_publisher, fast_subscription
from cable_transport_ros.qos import control_subscription_qos
from cable_transport_ros.validate import (quaternion_problem, reference_problem, state_problem, task_space_problem,
                                          tensions_problem)

from . import conversions as cv
from .params import ANCHOR_FIXED_SPECS, CONTROL_RATE_SPEC, anchor_reference_specs, anchor_settable_specs
from .common import (QOS_CONTROL, QOS_LATCHED, TOPIC_ANCHOR_ARRAY,
                     TOPIC_INTERNAL_MOTION, TOPIC_PLANNED_FORMATION, TOPIC_REFERENCE, TOPIC_STATE,
                     TOPIC_TASK_SPACE, TOPIC_TENSIONS,
                     NodeHealth, ReferenceTracker, TickJoin, declare_params,
                     diagnostics_spec, load_team_param, node_help, on_set_validator, run_node,
                     topic_anchor_reference)

COMMANDS_KEPT = 64  # task-space commands kept for their tick's join (older ones are dropped)
MAX_DT = 0.1  # [s] longest integration step of the formation (a gap in ticks is not integrated blindly)


ALPHA_MIN, ALPHA_MAX = next(s.range for s in anchor_settable_specs() if s.name == 'alpha')  # [rad/s]


class AnchorReferenceNode(Node):
    """Anchor references from the desired payload motion and the formation (module docstring)."""

    def __init__(self, node_name: str = 'anchor_reference', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.team = load_team_param(self)
        self._specs = anchor_settable_specs()
        p = declare_params(self, self._specs + ANCHOR_FIXED_SPECS + [CONTROL_RATE_SPEC, diagnostics_spec()])
        self._rate = float(p['control_rate_hz'])
        self.mode = InternalMotionMode[p['internal_motion_mode'].upper()]
        self.alpha_cmd = float(p['alpha'])  # commanded rate of (29) [rad/s]
        self.alpha = 0.0  # applied rate, ramps toward alpha_cmd [rad/s]
        self._alpha_rate = float(p['alpha_rate_max'])
        self._refs = ReferenceTracker(p['reference_timeout_s'])
        self._pose0: Optional[tuple[float, PayloadReference]] = None  # (stamp, reference before the first)
        self.formation: Optional[FormationState] = None
        self._t_prev: Optional[float] = None
        if p['initial_formation'] == 'team':
            self.formation = FormationState(self.team.initial.n_W)
            self._pose0 = (0.0, PayloadReference(p_W=self.team.initial.p_W, R_WL=self.team.initial.R_WL,
                                                 v_W=np.zeros(3), omega_W=np.zeros(3), a_W=np.zeros(3),
                                                 omegadot_W=np.zeros(3)))
        self.health = NodeHealth(self, p['diagnostics_period_s'], status_fn=self._status)
        self.health.counters.extra['reference_stale_ticks'] = 0
        # ticks whose anchors followed the task-space controller's reference instead of this
        # node's own newest one (see _on_tick)
        self.health.counters.extra['reference_from_task_space'] = 0
        self._commands: dict[int, tuple[float, Any]] = {}  # tick -> (its reference's stamp, the command)
        self.health.watch_publishers(TOPIC_STATE, TOPIC_TENSIONS, TOPIC_REFERENCE)
        self._join = TickJoin(('state', 'tensions'), self._on_tick)
        self.add_on_set_parameters_callback(on_set_validator(self._specs, self._apply))
        self._pubs = [fast_publisher(self, AnchorReference, topic_anchor_reference(i), QOS_CONTROL)
                      for i in range(self.team.m)]
        self._pub_array = (fast_publisher(self, AnchorReferenceArray, TOPIC_ANCHOR_ARRAY, QOS_CONTROL)
                           if p['publish_array'] else None)
        sub_qos = control_subscription_qos(self)
        # before /tensions: had both arrived together, the command (published before the
        # tensions of its tick) is taken first
        fast_subscription(self, TaskSpaceCommand, TOPIC_TASK_SPACE, self._on_command, sub_qos,
                          self.health.reject_undecodable)
        fast_subscription(self, TensionVector, TOPIC_TENSIONS, self._on_tensions, sub_qos,
                          self.health.reject_undecodable)
        fast_subscription(self, PayloadReferenceMsg, TOPIC_REFERENCE, self._on_reference, sub_qos,
                          self.health.reject_undecodable)
        self.create_subscription(InternalMotion, TOPIC_INTERNAL_MOTION, self._on_internal_motion, QOS_LATCHED)
        self._planned: Optional[tuple[float, float, float, float, np.ndarray]] = None  # t, phi, phid, phidd, theta
        self._plan = None
        if p['formation_source'] == 'planned' and p['plan_file']:
            self._plan = load_plan_file(str(p['plan_file']))
        elif p['formation_source'] == 'planned':
            fast_subscription(self, PlannedFormation, TOPIC_PLANNED_FORMATION, self._on_planned, sub_qos,
                              self.health.reject_undecodable)
        fast_subscription(self, SystemState, TOPIC_STATE, self._on_state, sub_qos,
                          self.health.reject_undecodable)

    # -- parameters / mode ----------------------------------------------------------------------
    def _apply(self, changed: dict[str, Any]) -> None:
        if 'internal_motion_mode' in changed:
            self.mode = InternalMotionMode[changed['internal_motion_mode'].upper()]
        if 'alpha' in changed:
            self.alpha_cmd = float(changed['alpha'])
        if 'alpha_rate_max' in changed:
            self._alpha_rate = float(changed['alpha_rate_max'])
        if 'reference_timeout_s' in changed:
            self._refs.watchdog.timeout_s = changed['reference_timeout_s']

    def _on_internal_motion(self, msg: InternalMotion) -> None:
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_INTERNAL_MOTION)
            return
        if msg.mode not in [m.value for m in InternalMotionMode] or not ALPHA_MIN <= msg.alpha <= ALPHA_MAX:
            # an alpha beyond the parameter's range rejects the whole message: its mode must not
            # take over either (alpha 1e9 with mode 0 reset the pilot's selection every tick)
            self.health.reject('invalid', f'{TOPIC_INTERNAL_MOTION} (mode {msg.mode}, alpha {msg.alpha:g})')
            return
        self.mode, self.alpha_cmd = InternalMotionMode(msg.mode), float(msg.alpha)

    # -- inputs ---------------------------------------------------------------------------------
    def _add(self, name: str, tick: int, item: Any) -> None:
        before = self._join.dropped + self._join.stale
        self._join.add(name, tick, item)
        self.health.counters.dropped_stale_ticks += self._join.dropped + self._join.stale - before

    def _on_state(self, msg: SystemState) -> None:
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_STATE)
            return
        problem = state_problem(msg, self.team.m, self._rate)
        if problem is not None:  # before the formation, the stamp and the join see it
            self.health.reject('invalid', f'{TOPIC_STATE} ({problem})')
            return
        geo = cv.measured_cable_geometry(self.team, msg)
        if not np.all(np.isfinite(geo.n_W)):
            self.health.reject('invalid', f'{TOPIC_STATE} (a UAV at its attachment point)')
            return
        if self.formation is None:
            self.formation = FormationState(geo.n_W)
        if self._pose0 is None:  # a start or a restart: moving as measured (task_space_node)
            self._pose0 = (cv.stamp_to_s(msg.header.stamp),
                           cv.reference_moving_with_state(cv.payload_state_from_msg(msg)))
        before = (self.formation, self.alpha, self._t_prev)   # to redo the tick with another reference
        outs = self._prepare(msg, geo)
        if outs is not None:  # with the stamp of the payload reference they followed
            self._add('state', msg.tick, (outs, self._refs.stamp, before, msg, geo))

    def _on_reference(self, msg: PayloadReferenceMsg) -> None:
        problem = reference_problem(msg, self._rate)  # the same test ct_report applies to a recording
        if problem is not None:
            self.health.reject('nonfinite' if problem == 'nonfinite' else 'invalid',
                               f'{TOPIC_REFERENCE} ({problem})')
            return
        if not self._refs.update(cv.payload_reference_from_msg(msg), cv.stamp_to_s(msg.header.stamp)):
            self.health.reject('invalid', f'{TOPIC_REFERENCE} (older than the one in use)')

    def _on_command(self, msg: TaskSpaceCommand) -> None:
        """The reference the task-space controller followed at a tick (its held reference is in
        the command): kept for the join of that tick, decoded only if it is needed there."""
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_TASK_SPACE)
            return
        q = msg.reference_pose.orientation
        problem = task_space_problem(msg, self.team.m, self._rate) or quaternion_problem(q.x, q.y, q.z, q.w)
        if problem is not None:
            self.health.reject('invalid', f'{TOPIC_TASK_SPACE} ({problem})')
            return
        self._commands[int(msg.tick)] = (cv.stamp_to_s(msg.reference_stamp), msg)
        while len(self._commands) > COMMANDS_KEPT:
            del self._commands[min(self._commands)]

    def _on_planned(self, msg: PlannedFormation) -> None:
        if not cv.is_finite_msg(msg) or len(msg.theta) != self.team.m:
            self.health.reject('nonfinite' if not cv.is_finite_msg(msg) else 'invalid',
                               f'{TOPIC_PLANNED_FORMATION} (theta needs {self.team.m} values)')
            return
        self._planned = (cv.stamp_to_s(msg.header.stamp), float(msg.phi), float(msg.phidot), float(msg.phiddot),
                         np.array(msg.theta, dtype=float))

    def _planned_directions(self, t: float, ref: PayloadReference) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """n, ndot, nddot (m, 3) of eq. (34) at t from the latest planned formation."""
        if self._plan is not None:
            f = self._plan.formation(t)
            return directions_world(f.phi, f.phidot, f.phiddot, self._plan.theta, ref.R_WL, ref.omega_W,
                                    ref.omegadot_W)
        t_f, phi, phid, phidd, theta = self._planned
        dt = t - t_f
        return directions_world(phi + phid * dt + 0.5 * phidd * dt * dt, phid + phidd * dt, phidd, theta,
                                ref.R_WL, ref.omega_W, ref.omegadot_W)

    def _on_tensions(self, msg: TensionVector) -> None:
        self.health.counters.received += 1
        m = self.team.m
        if not cv.is_finite_msg(msg):
            self.health.reject('nonfinite', TOPIC_TENSIONS)
            return
        problem = tensions_problem(msg, m, self._rate)
        if problem is not None:
            self.health.reject('invalid', f'{TOPIC_TENSIONS} ({problem})')
            return
        self._add('tensions', msg.tick, msg)

    def _prepare(self, msg: SystemState, geo: cv.CableGeometry,
                 followed: Optional[PayloadReference] = None) -> Optional[list[Any]]:
        """Everything of tick k's anchor references that does not depend on the tensions,
        computed when the state arrives (while the task-space controller and the tension
        distributor work on the same tick): the formation N_d integrated over one control
        period (Remark 5) and Prop. 1's anchor kinematics. None if the stamp went backwards."""
        t = cv.stamp_to_s(msg.header.stamp)
        if self._t_prev is not None and t < self._t_prev:
            self.health.counters.dropped_stale_ticks += 1
            return None
        t0, first = self._pose0  # set with the first state
        if followed is not None:  # the task-space controller's reference of this tick
            ref = followed
        else:
            ref, stale = self._refs.at(t, cv.reference_before_first(first, t - t0, self._refs.watchdog.timeout_s)
                                       if self._refs.ref is None else None)
            self.health.counters.extra['reference_stale_ticks'] += int(stale)
        dt = 0.0 if self._t_prev is None else min(t - self._t_prev, MAX_DT)
        self._t_prev = t
        target = self.alpha_cmd if self.mode == InternalMotionMode.SHRINK_BLOOM else 0.0
        alpha_dot = 0.0
        if self._plan is not None or self._planned is not None:
            n, ndot, nddot = self._planned_directions(t, ref)
            self.formation = FormationState(n)
            return self._anchor_msgs(msg, geo, ref, n, ndot, nddot)
        if dt > 0.0:
            alpha_dot = float(np.clip((target - self.alpha) / dt, -self._alpha_rate, self._alpha_rate))
            self.formation = formation_step(self.formation, self.mode, self.alpha, ref.omega_W, ref.omegadot_W, dt,
                                            alpha_dot)
            self.alpha += alpha_dot * dt
        if self.mode != InternalMotionMode.SHRINK_BLOOM:
            self.alpha = 0.0
        ramping = abs(target - self.alpha) > 1e-12
        n = self.formation.n_W
        ndot, nddot = internal_motion(self.mode, n, self.alpha, ref.omega_W, ref.omegadot_W,
                                      alpha_dot if ramping else 0.0)
        return self._anchor_msgs(msg, geo, ref, n, ndot, nddot)

    def _anchor_msgs(self, msg: SystemState, geo: cv.CableGeometry, ref: PayloadReference, n: np.ndarray,
                     ndot: np.ndarray, nddot: np.ndarray) -> list[Any]:
        """Prop. 1's anchor kinematics for the formation (n, ndot, nddot) -> the m references."""
        m = self.team.m
        a, adot, addot = anchor_kinematics(
            ref.p_W, ref.R_WL, np.concatenate([ref.v_W, ref.omega_W]), np.concatenate([ref.a_W, ref.omegadot_W]),
            self.team.payload.attachments_L, self.team.cable_lengths, n, ndot, nddot)
        t_meas = msg.cable_tension if len(msg.cable_tension) == m else np.zeros(m)
        return [cv.anchor_reference_msg(i, a[i], adot[i], addot[i], n[i], 0.0, 0,
                                        cv.copy_header(msg.header), msg.tick, msg.uavs[i], geo.n_W[i],
                                        float(t_meas[i])) for i in range(m)]

    def _on_tick(self, tick: int, msgs: dict[str, Any]) -> None:
        """Tensions k joined with the prepared references of state k: fill in t_d,i, publish."""
        (outs, reference_stamp_s, before, state, geo), tn = msgs['state'], cv.tensions_from_msg(msgs['tensions'])
        command = self._commands.pop(tick, None)
        latest = self._t_prev == cv.stamp_to_s(state.header.stamp)  # no later state prepared since
        if command is not None and command[0] != (reference_stamp_s or 0.0) and latest:
            # the task-space controller followed another reference than this node's newest
            # (one of them has not matched a restarted teleop node's publisher yet: anchors
            # 2.4 cm off its wrench's reference, slack cables, 150 mm): the anchors follow the
            # wrench's reference, the tick redone from the formation it started from
            self.formation, self.alpha, self._t_prev = before
            redone = self._prepare(state, geo, cv.reference_of_task_space_command(command[1]))
            if redone is not None:
                outs, reference_stamp_s = redone, command[0]
                self.health.counters.extra['reference_from_task_space'] += 1
        status = int(tn.status)
        for out, t_i in zip(outs, tn.t.tolist()):
            out.tension, out.tension_status = t_i, status
        for pub, out in zip(self._pubs, outs):
            pub.publish(out)
        if self._pub_array is not None:
            self._pub_array.publish(cv.AnchorReferenceArray(
                header=cv.copy_header(outs[0].header), tick=tick, anchors=outs,
                reference_stamp=cv.s_to_stamp(reference_stamp_s or 0.0)))
        self.health.counters.published += 1

    def _status(self) -> tuple[int, str]:
        if self.formation is None:
            return DiagnosticStatus.WARN, 'waiting for the first state (initial formation)'
        if self._refs.ref is not None and self._refs.stale_now:
            return DiagnosticStatus.WARN, 'payload reference stale: braked to rest'
        return DiagnosticStatus.OK, f'mode {self.mode.name.lower()}, alpha {self.alpha:g} (command {self.alpha_cmd:g})'


def main(args: Optional[list[str]] = None) -> int:
    if node_help('anchor_reference', __doc__, anchor_reference_specs, args):
        return 0
    return run_node(AnchorReferenceNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
