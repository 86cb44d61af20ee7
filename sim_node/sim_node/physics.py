"""The simulated world of sim_node: the core state, the cable report of the last tick (StepInfo:
tension = force delivered over the tick, taut flags, length residuals), the slack/taut event
counters, the ground robots' wrenches, and the faults of the configuration (thrust loss,
disturbance window: params.SimNodeConfig)."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from cable_transport.control.uav import AnchorSetpoint, UavState, position_control
from cable_transport.kinematics import brake_to_rest, cable_geometry
from cable_transport.sim import advance, hover_inputs, initial_state, measure

from . import conversions as conv
from .params import SimNodeConfig


FAILSAFE_BRAKE_MPS2 = 0.5  # [m/s^2] a UAV without commands brakes at this (= a stale reference's)


class Physics:
    def __init__(self, c: SimNodeConfig) -> None:
        self.c = c
        team, m = c.team, c.team.m
        self.rng = np.random.default_rng(c.seed)  # measurement noise
        self.state = initial_state(team)
        hover = hover_inputs(team, self.state)
        self.hover_rows = conv.rows_from_inputs(hover)
        G = len(team.ground)
        self.ground_wrench = np.zeros((G, 6)) if G else None  # commanded u_g [N, N m; world]
        self.grasp_wrench = np.zeros((G, 6))  # h_g of the last tick [N, N m; world]
        self.tension = np.zeros(m) if self.state.tension is None else np.array(self.state.tension)
        self.taut, self.residual = np.array(self.state.taut, dtype=bool), np.zeros(m)
        self.slack_events = self.taut_events = 0
        self._hold: dict[int, tuple] = {}  # UAV -> (t [s], a_W, v_W) where its commands stopped
        # Load the compiled physics kernel now (numba's on-disk cache: ~1 s the first time),
        # not inside the first ticks: in real-time mode that stall counted as missed ticks.
        # Twice: advance returns read-only arrays, another specialisation of the kernel (57 ms
        # in the second tick before). The results are discarded (advance is pure); measure()
        # uses its own generator.
        warm, _ = advance(team, c.sim, self.state, hover, c.steps_per_tick, self.ground_wrench)
        advance(team, c.sim, warm, hover, c.steps_per_tick, self.ground_wrench)
        measure(warm, c.sim, np.random.default_rng(0))

    def advance(self, rows: Sequence[conv.UavRow]) -> None:
        """One control period with these command rows (thrust-loss fault and disturbance of
        the tick's start time applied)."""
        c, s = self.c, self.state
        inputs = c.inputs_at(s.t, conv.stack_rows(rows))
        self.state, info = advance(c.team, c.sim_at(s.t), s, inputs, c.steps_per_tick, self.ground_wrench)
        self.tension, self.taut, self.residual = info.tension, info.taut, info.residual
        if c.team.ground:
            self.grasp_wrench = np.asarray(info.grasp_wrench, dtype=float).reshape(-1, 6)
        self.slack_events += int(info.slack_events)
        self.taut_events += int(info.taut_events)

    def failsafe_row(self, i: int) -> conv.UavRow:
        """The command of UAV ``i`` while it gets none (after ``command_timeout_s``): its
        autopilot brakes to rest from the velocity it had when the commands stopped, at
        FAILSAFE_BRAKE_MPS2 along a straight line, and holds the point reached: the outer loop
        (27) of the core on that setpoint, with the cable force it measures now (the tick's
        tension along the cable's direction) as feed-forward, gated as in the controllers.
        Every UAV of a moving team brakes alike, so the formation (and the payload) comes to
        rest as with a stale payload reference. Before, the fallback was hover thrust at a
        level attitude: with a sloped taut cable that is no equilibrium, the UAV drifted and
        the team sagged (a task-space controller stopped for 11 s mid-transport: 73 slack
        events, 45 mm, no recovery); holding the point where the commands stopped, without
        braking, still left slack cables in 1 of 5 anchor-reference kills at 0.3 m/s."""
        s, team = self.state, self.c.team
        if i not in self._hold:
            self._hold[i] = (float(s.t), np.array(s.a_W[i], dtype=float), np.array(s.v_uav_W[i], dtype=float))
        t0, a0, v0 = self._hold[i]
        dp, v_d, acc_d = brake_to_rest(v0, float(s.t) - t0, FAILSAFE_BRAKE_MPS2)
        a_d = a0 + dp
        n_W, _ = cable_geometry(s.p_W, s.R_WL, team.payload.attachments_L, s.a_W)
        R = np.asarray(s.R_WB[i], dtype=float)
        t_i = max(float(self.tension[i]), 0.0)
        sp = AnchorSetpoint(a_W=a_d, v_W=v_d, acc_W=acc_d, n_W=n_W[i], tension=t_i,
                            yaw=float(np.arctan2(R[1, 0], R[0, 0])), tension_measured=t_i)
        cmd = position_control(team.uavs[i], team.gains, UavState(s.a_W[i], s.v_uav_W[i], R, s.omega_B[i]),
                               sp, team.gravity)
        return conv.UavRow(mode=conv.MODE_ATTITUDE, thrust=float(cmd.thrust), R_d=np.asarray(cmd.R_d),
                           omega_d_B=np.asarray(cmd.omega_d_B), torque_B=np.zeros(3))

    def release(self, i: int) -> None:
        """UAV ``i`` is commanded again: its failsafe lets go of the held position."""
        self._hold.pop(i, None)

    def measured(self) -> Any:
        """The noisy state of /sim/state."""
        return measure(self.state, self.c.sim, self.rng)

    def cables(self) -> tuple:
        return self.tension, self.taut, self.residual
