"""The command inputs of sim_node (a mixin of SimNode, node.py): UAV and ground-robot commands
are validated first (conversions.command_is_valid: nothing invalid touches the bookkeeping),
then held in the command table and counted toward the lockstep gate of the open tick."""
from __future__ import annotations

import time

from cable_transport_msgs.msg import GroundCommand, UavCommand

from . import conversions as conv


class CommandInputs:
    """Callbacks of /uavN/command and /groundJ/command (state lives on the SimNode)."""

    def _on_command(self, topic_id: int, msg: UavCommand) -> None:
        ok, reason = conv.command_is_valid(msg, self.team.m, topic_id, self.tick, self.c.control_period_s)
        if not ok:
            self.rejected[reason] += 1
            self.get_logger().warn(f'rejected UavCommand (uav_id {msg.uav_id}, tick {msg.tick}): '
                                   f'{reason}', throttle_duration_sec=1.0)
            return
        self.table.accept(msg.uav_id, conv.row_from_command(msg), self.state.t)
        self.phys.release(msg.uav_id)
        self.last_cmd[msg.uav_id] = msg
        if self.c.mode == 'lockstep':
            if self.gate.arrive(msg.uav_id, msg.tick):
                self._complete(time.monotonic() - self._t_state_pub)
        else:
            self.rt_latency.arrived(msg.tick, msg.uav_id, time.monotonic())
        if self.trace:
            self.trace.command(time.monotonic(), msg.uav_id, msg.tick, self.tick)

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
            self._complete(time.monotonic() - self._t_state_pub)
