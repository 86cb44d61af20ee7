"""Teleop core API validation for direct callers (issue 16, "Also"): commands, initial state,
Joy mapping and the grid_dt bound. (teleop_node already guards these; the core must too.)"""

from __future__ import annotations

import numpy as np
import pytest

from cable_transport.errors import ConfigError
from cable_transport.teleop.filter import (
    GRID_DT_MIN, GRID_DT_MIN_WORKSPACE, FilterParams, Frame, VelocityCommand, initial_state, step,
    twist,
)
from cable_transport.teleop.mapping import JoyMapping, initial_joy_state, map_joy

V = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0]
PARAMS = FilterParams(v_max=0.5, a_max=0.5, j_max=2.0, watchdog_timeout=0.5)


@pytest.mark.parametrize("deadman", ["False", "True", float("nan"), 1.0, None, 1])
def test_deadman_must_be_a_bool(deadman):
    """Before: "False" and NaN were truthy, so the reference moved as if the button was held."""
    with pytest.raises(ConfigError) as err:
        VelocityCommand(V, Frame.WORLD, deadman, 0.0)
    assert err.value.field == "deadman"


@pytest.mark.parametrize("stamp", [float("inf"), float("-inf"), float("nan"), "0.0", None, True])
def test_stamp_must_be_finite(stamp):
    with pytest.raises(ConfigError) as err:
        VelocityCommand(V, Frame.WORLD, True, stamp)
    assert err.value.field == "stamp"


@pytest.mark.parametrize("velocity, field", [([np.nan, 0, 0, 0, 0, 0], "velocity"),
                                              ([0.1] * 5, "velocity"), (["a"] * 6, "velocity")])
def test_velocity_checked(velocity, field):
    with pytest.raises(ConfigError) as err:
        VelocityCommand(velocity, Frame.WORLD, True, 0.0)
    assert err.value.field == field


def test_valid_command_normalised():
    c = VelocityCommand(V, 1, np.bool_(True), np.float32(2.5))
    assert c.frame is Frame.PAYLOAD and c.deadman is True and c.stamp == 2.5


def test_future_stamp_does_not_disable_the_watchdog():
    """Before: a command stamped in the future (or +inf) kept the watchdog from ever tripping:
    one such command drove the reference for as long as it ran. Now it counts as stale."""
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    cmd = VelocityCommand(V, Frame.WORLD, True, 1000.0)
    for _ in range(300):
        s = step(PARAMS, s, cmd, 0.01)
    assert s.status.watchdog_tripped and s.status.holding
    assert np.all(s.p_W == 0.0)
    # a command stamped at the end of the step it is used in is current
    s = initial_state(0.0, np.zeros(3), np.eye(3))
    for k in range(1, 201):
        s = step(PARAMS, s, VelocityCommand(V, Frame.WORLD, True, k * 0.01), 0.01)
    assert not s.status.watchdog_tripped
    assert twist(s)[0][0] == pytest.approx(0.3, abs=1e-9)
    # and one released stamp, the watchdog stops it after watchdog_timeout
    last = VelocityCommand(V, Frame.WORLD, True, s.t)
    for _ in range(300):
        s = step(PARAMS, s, last, 0.01)
    assert s.status.watchdog_tripped and s.status.holding


@pytest.mark.parametrize("R", [np.zeros((3, 3)), 5.0 * np.eye(3), np.diag([1.0, 1.0, -1.0]),
                               np.full((3, 3), np.nan)])
def test_initial_state_refuses_non_rotations(R):
    """Before: a zero matrix or 5 I silently became the identity."""
    with pytest.raises(ConfigError) as err:
        initial_state(0.0, np.zeros(3), R)
    assert err.value.field == "R_WL"


def test_initial_state_accepts_round_off_and_checks_the_rest():
    c, s_ = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]) * (1.0 + 1e-9)
    st = initial_state(0.0, np.zeros(3), R)
    assert np.abs(st.R_WL.T @ st.R_WL - np.eye(3)).max() < 1e-14
    assert abs(st.R_WL[1, 0] - s_) < 1e-8
    with pytest.raises(ConfigError) as err:
        initial_state(0.0, [0.0, np.inf, 0.0], np.eye(3))
    assert err.value.field == "p_W"
    with pytest.raises(ConfigError) as err:
        initial_state(float("nan"), np.zeros(3), np.eye(3))
    assert err.value.field == "t"


def test_map_joy_validates_its_message():
    """Before: NaN axes that skipped validate_joy came out as NaN velocities."""
    m = JoyMapping()
    axes = [0.0] * m.n_axes
    buttons = [0] * m.n_buttons
    cmd, _ = map_joy(m, initial_joy_state(m), axes, buttons)
    assert np.all(np.isfinite(cmd.velocity))
    bad = list(axes)
    bad[m.axis_x] = float("nan")
    with pytest.raises(ValueError, match="axis"):
        map_joy(m, initial_joy_state(m), bad, buttons)
    with pytest.raises(ValueError, match="axes"):
        map_joy(m, initial_joy_state(m), axes[:-1], buttons)
    with pytest.raises(ValueError, match="button"):
        map_joy(m, initial_joy_state(m), axes, [2] + buttons[1:])


def test_grid_dt_bounded():
    """Before: grid_dt = 1e-4 with the workspace box made one 10 ms tick cost 7.2 s."""
    box = dict(workspace_min=[-1, -1, 0], workspace_max=[1, 1, 2])
    with pytest.raises(ConfigError) as err:
        FilterParams(grid_dt=1e-4)
    assert err.value.field == "grid_dt"
    with pytest.raises(ConfigError) as err:
        FilterParams(grid_dt=1e-3, **box)
    assert err.value.field == "grid_dt"
    FilterParams(grid_dt=GRID_DT_MIN)
    p = FilterParams(grid_dt=GRID_DT_MIN_WORKSPACE, **box)
    # the box still holds at the smallest grid: push into the wall for 3 s
    s = initial_state(0.0, np.array([0.5, 0.0, 1.0]), np.eye(3))
    for k in range(1, 301):
        s = step(p, s, VelocityCommand([0.5, 0, 0, 0, 0, 0], Frame.WORLD, True, k * 0.01), 0.01)
        assert s.p_W[0] <= 1.0 + 1e-9
    assert s.p_W[0] > 0.95
