"""The simulated world of sim_node: the core state, the cable report of the last tick (StepInfo:
tension = force delivered over the tick, taut flags, length residuals), the slack/taut event
counters, the ground robots' wrenches, and the faults of the configuration (thrust loss,
disturbance window: params.SimNodeConfig)."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from cable_transport.sim import advance, hover_inputs, initial_state, measure

from . import conversions as conv
from .params import SimNodeConfig


class Physics:
    def __init__(self, c: SimNodeConfig) -> None:
        self.c = c
        team, m = c.team, c.team.m
        self.rng = np.random.default_rng(c.seed)  # measurement noise
        self.state = initial_state(team)
        hover = hover_inputs(team, self.state)
        self.hover_rows = conv.rows_from_inputs(hover)
        self.safe_thrust = [float(hover.thrust[i] * hover.R_d[i][2, 2]) for i in range(m)]
        G = len(team.ground)
        self.ground_wrench = np.zeros((G, 6)) if G else None  # commanded u_g [N, N m; world]
        self.grasp_wrench = np.zeros((G, 6))  # h_g of the last tick [N, N m; world]
        self.tension = np.zeros(m) if self.state.tension is None else np.array(self.state.tension)
        self.taut, self.residual = np.array(self.state.taut, dtype=bool), np.zeros(m)
        self.slack_events = self.taut_events = 0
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

    def measured(self) -> Any:
        """The noisy state of /sim/state."""
        return measure(self.state, self.c.sim, self.rng)

    def cables(self) -> tuple:
        return self.tension, self.taut, self.residual
