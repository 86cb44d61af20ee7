"""sim_node's failsafe for a UAV without commands (physics.Physics.failsafe_row): it brakes to
rest from the velocity it had when its commands stopped and holds the point reached."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip('rclpy')  # sim_node's package imports its message types

from cable_transport import sim  # noqa: E402
from cable_transport.model import default_team  # noqa: E402
from sim_node.params import SimNodeConfig  # noqa: E402
from cable_transport.kinematics import brake_to_rest  # noqa: E402
from sim_node.physics import FAILSAFE_BRAKE_MPS2, Physics  # noqa: E402


def _braked(a0, v0, tau, decel):
    """Position, velocity, acceleration of the failsafe's stop from a0 (as failsafe_row uses it)."""
    dp, v, a = brake_to_rest(v0, tau, decel)
    return a0 + dp, v, a


def test_braked_profile_stops_at_the_braking_distance() -> None:
    a0, v0 = np.array([1.0, 2.0, 3.0]), np.array([0.3, 0.4, 0.0])  # 0.5 m/s
    p, v, a = _braked(a0, v0, 0.0, 0.5)
    assert np.allclose(p, a0) and np.allclose(v, v0) and np.allclose(a, -v0 / 1.0)
    p, v, a = _braked(a0, v0, 0.5, 0.5)
    assert np.allclose(v, v0 * 0.5) and np.allclose(p, a0 + v0 * (0.5 - 0.125))
    p, v, a = _braked(a0, v0, 5.0, 0.5)
    assert np.allclose(p, a0 + v0 * 0.5) and not v.any() and not a.any()   # 0.25 m, at rest
    p, v, a = _braked(a0, np.zeros(3), 1.0, 0.5)
    assert np.allclose(p, a0) and not v.any()


def test_failsafe_of_a_moving_uav_brakes_and_a_command_releases_it() -> None:
    team = default_team()
    c = SimNodeConfig(team=team, sim=sim.SimConfig(dt=1e-3), mode='lockstep', control_period_s=0.01,
                      steps_per_tick=10, seed=0)
    ph = Physics(c)
    moving = np.array(ph.state.v_uav_W, dtype=float)
    moving[:] = [0.3, 0.0, 0.0]
    ph.state = replace(ph.state, v_uav_W=moving)
    row0 = ph.failsafe_row(2)
    hover = ph.hover_rows[2]
    # braking at 0.5 m/s^2 along -x: the desired force leans back (-x) against the hover's
    assert row0.R_d[0, 2] < hover.R_d[0, 2] - 1e-3
    assert np.isfinite(row0.thrust) and row0.thrust > 0
    t0, a0, v0 = ph._hold[2]
    assert np.allclose(v0, [0.3, 0.0, 0.0]) and FAILSAFE_BRAKE_MPS2 == 0.5
    ph.release(2)
    assert 2 not in ph._hold
