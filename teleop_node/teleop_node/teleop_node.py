"""teleop_node: joystick / Twist velocity commands -> filtered payload reference.

Paper 1, Sec. VI-B: the pilot's velocity commands are "filtered to provide the signals
x_nu,d, xdot_d, xddot_d". The filter is :mod:`cable_transport.teleop.filter` (pure); this node
only converts messages and runs it on a timer of the node clock (sim time with use_sim_time).

Subscribes ``/joy`` (sensor_msgs/Joy), ``/teleop/cmd_vel`` (geometry_msgs/Twist, no dead-man:
the publisher is trusted, the watchdog still applies) and ``/sim/state`` (only until the first
valid state, checked like the controllers check it, gives the initial reference pose). Publishes ``/payload/reference`` at ``rate_hz``,
``/internal_motion`` on change and at 1 Hz, ``/teleop/diagnostics`` at 1 Hz.
``PayloadReference.tick`` is the simulator tick the reference was computed for:
round(stamp * ``control_rate_hz``), i.e. k with t_k = stamp on the simulator's /clock
(docs/GRAPH_CONTRACT.md, "Pairing topics"). Run it with ``-p use_sim_time:=true`` next to
sim_node: on the wall clock its stamps are not sim time, and it says so when the first
/sim/state shows the difference.
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Optional

import numpy as np

from cable_transport_msgs.msg import InternalMotion, PayloadReference, SystemState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from rclpy.node import Node
from sensor_msgs.msg import Joy

from cable_transport_ros.cli import answer_help
from cable_transport_ros.fastio import fast_publisher

from teleop_node.runner import run
from cable_transport.control.reference_hold import extrapolated_for_s, held_reference
from cable_transport.control.task_space import PayloadReference as CoreReference
from cable_transport.teleop.filter import FilterState, VelocityCommand, initial_state, resume_state, step
from cable_transport.teleop.mapping import initial_joy_state, map_joy, validate_joy
from teleop_node import conversions as conv
from teleop_node.params import declare_and_load, help_docs
from teleop_node.qos import (QOS_CMD_VEL, QOS_DIAGNOSTICS, QOS_INTERNAL_MOTION, QOS_JOY,
                             QOS_REFERENCE, QOS_STATE)

THROTTLE_S = 2.0
WALL_VS_SIM_S = 86400.0  # [s] state stamp this far from the node clock: not the same clock


class TeleopNode(Node):
    """See module docstring. Constructor takes ``context``/``namespace``/overrides so the node
    can be composed in one process with others."""

    def __init__(self, *, context=None, namespace: str = "", parameter_overrides=None) -> None:
        super().__init__("teleop_node", context=context, namespace=namespace,
                         parameter_overrides=parameter_overrides or [])
        self.cfg = declare_and_load(self)
        self._joy_state = dataclasses.replace(initial_joy_state(self.cfg.mapping),
                                              mode=self.cfg.internal_motion_mode,
                                              alpha=self.cfg.alpha)
        self._cmd: Optional[VelocityCommand] = None
        self._state: Optional[FilterState] = None
        self._init_pose = None if self.cfg.initial_pose_from_state else (
            self.cfg.initial_p_W, self.cfg.initial_R_WL)
        self.rejected = {"joy": 0, "cmd_vel": 0, "state": 0}
        self.clock_mismatch = False  # the first /sim/state was stamped on another clock
        self.accepted = {"joy": 0, "cmd_vel": 0}
        self.resumed = 0  # gaps after which the reference resumed from the controllers' hold

        self._ref_pub = fast_publisher(self, PayloadReference, "/payload/reference", QOS_REFERENCE)
        self._im_pub = self.create_publisher(InternalMotion, "/internal_motion", QOS_INTERNAL_MOTION)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/teleop/diagnostics", QOS_DIAGNOSTICS)
        self.create_subscription(Joy, "/joy", self._on_joy, QOS_JOY)
        self.create_subscription(Twist, "/teleop/cmd_vel", self._on_cmd_vel, QOS_CMD_VEL)
        self._state_sub = None
        if self.cfg.initial_pose_from_state:
            self._state_sub = self.create_subscription(SystemState, "/sim/state", self._on_state,
                                                       QOS_STATE)
        self.create_timer(1.0 / self.cfg.rate_hz, self._on_tick)
        self.create_timer(1.0, self._on_slow)
        self._publish_internal_motion()

    # ------------------------------------------------------------------ inputs
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_joy(self, msg: Joy) -> None:
        axes, buttons = conv.joy_arrays(msg)
        reason = validate_joy(self.cfg.mapping, axes, buttons)
        if reason is not None:
            self.rejected["joy"] += 1
            self.get_logger().warning(f"rejected Joy ({self.rejected['joy']} so far): {reason}",
                                      throttle_duration_sec=THROTTLE_S)
            return
        self.accepted["joy"] += 1
        jc, self._joy_state = map_joy(self.cfg.mapping, self._joy_state, axes, buttons)
        self._cmd = VelocityCommand(jc.velocity, jc.frame, jc.deadman, self._now())
        if jc.internal_motion_changed:
            self._publish_internal_motion()

    def _on_cmd_vel(self, msg: Twist) -> None:
        v, reason = conv.twist_to_velocity(msg)
        if v is None:
            self.rejected["cmd_vel"] += 1
            self.get_logger().warning(f"rejected Twist ({self.rejected['cmd_vel']} so far): "
                                      f"{reason}", throttle_duration_sec=THROTTLE_S)
            return
        self.accepted["cmd_vel"] += 1
        self._cmd = VelocityCommand(v, self.cfg.cmd_vel_frame, True, self._now())

    def _on_state(self, msg: SystemState) -> None:
        try:
            problem = conv.initial_state_problem(msg, self.cfg.control_rate_hz)
            if problem == "tick_stamp":
                problem += (f" (stamp is not the sim time of its tick at control_rate_hz "
                            f"{self.cfg.control_rate_hz:g}: set control_rate_hz to sim_node's)")
            if problem is not None:
                raise ValueError(problem)
            self._init_pose = conv.body_state_pose(msg.payload)
        except ValueError as exc:
            self.rejected["state"] += 1
            self.get_logger().warning(f"rejected SystemState ({self.rejected['state']} so far): {exc}",
                                      throttle_duration_sec=THROTTLE_S)
            return
        self.destroy_subscription(self._state_sub)  # only needed once (few deliveries per tick)
        self._state_sub = None
        t_state = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.clock_mismatch = abs(self._now() - t_state) > WALL_VS_SIM_S
        if self.clock_mismatch:
            self.get_logger().warning(
                f"/sim/state is stamped {t_state:.2f} s but this node's clock reads "
                f"{self._now():.2f} s: references are not in sim time; start teleop_node with "
                "-p use_sim_time:=true next to sim_node")

    # ------------------------------------------------------------------ outputs
    def _on_tick(self) -> None:
        now = self._now()
        if self._state is None:
            if self._init_pose is None:
                self.get_logger().info("waiting for /sim/state to initialise the reference",
                                       throttle_duration_sec=THROTTLE_S)
                return
            self._state = initial_state(now, *self._init_pose)
        elif now - self._state.t > extrapolated_for_s(self.cfg.controllers_reference_timeout_s):
            self._resume(now)
        else:
            new = step(self.cfg.filter_params, self._state, self._cmd, now - self._state.t)
            if new is self._state:  # clock did not advance
                return
            self._state = new
        self._ref_pub.publish(conv.reference_to_msg(
            self._state, conv.seconds_to_time(now), self.cfg.frame_id,
            tick=conv.sim_tick(now, self.cfg.control_rate_hz)))

    def _resume(self, now: float) -> None:
        """A gap in this node's references longer than the controllers' coast (the node was
        short of CPU or stopped): they have been braking the last reference to rest since
        (reference_hold.held_reference). Resume from where they hold it, not from where the
        filter would have got: that jump is what they would chase (issue 14's malformed-input
        trials: a 0.2 s gap, then 7-8 mm of error)."""
        gap = now - self._state.t
        s = self._state
        held = held_reference(CoreReference(p_W=s.p_W, R_WL=s.R_WL, v_W=s.v[:3], omega_W=s.v[3:],
                                            a_W=s.a[:3], omegadot_W=s.a[3:]),
                              gap, self.cfg.controllers_reference_timeout_s)
        self._state = dataclasses.replace(
            resume_state(now, held.p_W, held.R_WL, np.concatenate([held.v_W, held.omega_W]),
                         np.concatenate([held.a_W, held.omegadot_W]), self.cfg.filter_params.grid_dt),
            tick=s.tick + 1, status=s.status)
        self.resumed += 1
        self.get_logger().warning(f"no reference published for {gap:.3f} s of sim time: resumed from "
                                  f"where the controllers hold it ({self.resumed} so far)",
                                  throttle_duration_sec=THROTTLE_S)

    def _publish_internal_motion(self) -> None:
        js = self._joy_state
        self._im_pub.publish(conv.internal_motion_to_msg(
            int(js.mode), js.alpha, self.get_clock().now().to_msg(), self.cfg.frame_id))

    def _on_slow(self) -> None:
        self._publish_internal_motion()
        st = self._state.status if self._state is not None else None
        level = DiagnosticStatus.OK
        message = "ok"
        if st is None:
            level, message = DiagnosticStatus.WARN, "waiting for initial pose"
        elif st.watchdog_tripped:
            level, message = DiagnosticStatus.WARN, "watchdog: no recent command, holding"
        elif not st.deadman_ok:
            message = "dead-man released, holding"
        values = [(f"rejected_{k}", v) for k, v in self.rejected.items()]
        values += [(f"accepted_{k}", v) for k, v in self.accepted.items()]
        if st is not None:
            values += [("deadman_ok", st.deadman_ok), ("watchdog_tripped", st.watchdog_tripped),
                       ("saturated", st.saturated), ("at_workspace_limit", st.at_workspace_limit),
                       ("at_tilt_limit", st.at_tilt_limit),
                       ("tick", self._state.tick)]
        values += [("resumed_after_gap", self.resumed),
                   ("internal_motion_mode", int(self._joy_state.mode)),
                   ("alpha", self._joy_state.alpha)]
        self._diag_pub.publish(conv.diagnostics_msg(self.get_clock().now().to_msg(),
                                                    "teleop_node", level, message, values))


HELP_NOTES = ("Next to sim_node start it with -p use_sim_time:=true (ct_demo does): its timer "
              "and stamps then follow /clock; on the wall clock the controllers cannot pair its "
              "references with the simulator's states.",)


def main(args=None) -> int:
    if answer_help("teleop_node", __doc__.split("\n\n")[0] + " " + __doc__.split("\n\n")[1],
                   help_docs(), args, "teleop_node --ros-args --params-file "
                   "ros_ws/config/teleop.yaml -p use_sim_time:=true", HELP_NOTES):
        return 0
    return run(TeleopNode, "teleop_node", args)


if __name__ == "__main__":
    sys.exit(main())
