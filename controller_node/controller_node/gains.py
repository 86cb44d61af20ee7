"""The outer-loop gains a controller node runs with: the given ones (team file or parameters)
scaled for the control rate and the deployment's latency budget (cable_transport.control.
rate_gains, issue 15). ``latency_budget_s`` 0 (lockstep, the default) or an unknown rate
(``control_rate_hz`` 0) leaves them as given at 25 Hz and up."""
from __future__ import annotations

from typing import Any

import numpy as np
from cable_transport.control.rate_gains import gains_for_rate
from cable_transport.model import Gains

from .common import ParamSpec

LATENCY_BUDGET_SPEC = ParamSpec(
    'latency_budget_s', 0.0, 'how late a command may reach the vehicle [s, wall]: the outer-loop '
    'gains are scaled down where the loop, sampled at control_rate_hz with that delay, would '
    'damp less than 0.7 (0 = commands apply in their own tick, as in lockstep; ct_demo sets 0.03 '
    'in real time)', range=(0.0, 1.0), read_only=True)


def effective_gains(node: Any, given: Gains, rate_hz: float, budget_s: float, which: str) -> Gains:
    """``given`` scaled for ``rate_hz`` / ``budget_s``; logs the scale of the ``which`` loop
    ('uav': k1/k2, 'task_space': K1/K2) when it is not 1."""
    if not rate_hz > 0.0:
        if budget_s > 0.0:
            node.get_logger().warning('latency_budget_s is set but control_rate_hz is 0 (unknown): '
                                      'gains used as given')
        return given
    out = gains_for_rate(given, rate_hz, budget_s)
    kd_name = 'k1' if which == 'uav' else 'K1'
    s = np.asarray(getattr(out, kd_name)) / np.asarray(getattr(given, kd_name))
    if np.any(s < 1.0):
        node.get_logger().info(
            f'{kd_name}/{kd_name[0]}2 scaled by {", ".join(f"{x:.2f}" for x in s)} (x s, x s^2) for '
            f'{rate_hz:g} Hz with commands up to {1e3 * budget_s:g} ms late: '
            f'{kd_name} {np.round(getattr(out, kd_name), 2).tolist()}')
    return out
