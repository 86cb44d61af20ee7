"""sim_node's thrust-loss fault (issue 16) and the parameter bounds of physics_rate_hz (the
attitude loop's dt bound, sim.check_dt) and teleop's grid_dt_s (the filter's cost), each
rejected with an error naming the parameter."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from cable_transport.errors import ConfigError  # noqa: E402
from cable_transport.teleop.filter import GRID_DT_MIN, GRID_DT_MIN_WORKSPACE  # noqa: E402
from rclpy.exceptions import InvalidParameterValueException  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from helpers import private_context  # noqa: E402
from sim_node import conversions as conv  # noqa: E402
from sim_node.node import SimNode  # noqa: E402
from sim_node.params import PHYSICS_RATE_MIN_HZ, help_docs  # noqa: E402
from sim_node.physics import Physics  # noqa: E402
from teleop_node.teleop_node import TeleopNode  # noqa: E402

pytestmark = pytest.mark.node
DEFAULT_TEAM = Path(__file__).resolve().parents[2] / 'cable_transport/cable_transport/config/default_team.yaml'


@pytest.fixture
def ctx():
    with private_context() as c:
        yield c


def _sim(ctx, **params) -> SimNode:
    return SimNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_thrust_loss_cuts_one_uav_for_its_window_only(ctx):
    sim = _sim(ctx, thrust_loss_uav=2, thrust_loss_window_s=[0.05, 0.15])
    try:
        c = sim.c
        assert [c.thrust_cut_at(t) for t in (0.0, 0.04, 0.05, 0.1, 0.14, 0.15, 0.3)] == [-1, -1, 2, 2, 2, -1, -1]
        phys = Physics(c)  # a world of its own, hover commands every tick
        z = []
        for k in range(25):
            phys.advance(phys.hover_rows)
            z.append((phys.state.t, phys.state.v_uav_W[:, 2].copy(), phys.taut.copy(), phys.tension.copy()))
        t = np.array([r[0] for r in z])
        vz = np.array([r[1] for r in z])
        taut = np.array([r[2] for r in z])
        # before the window: hover; in it: UAV 2 falls (about g over 0.1 s), its cable slack
        # and 0 N; the other UAVs keep flying; after it, UAV 2 has its thrust back
        assert np.abs(vz[t <= 0.05 + 1e-9]).max() < 1e-6
        assert vz[np.isclose(t, 0.15), 2][0] < -0.8
        assert not taut[(t > 0.07) & (t < 0.15), 2].any()
        assert all(r[3][2] == 0.0 for r, tt in zip(z, t) if 0.07 < tt < 0.15)
        assert np.abs(vz[np.isclose(t, 0.15)][0, [0, 1, 3]]).max() < 0.3  # open loop: they sway
        assert vz[-1, 2] > vz[np.isclose(t, 0.15), 2][0] + 0.3  # thrust back: decelerating
        # /sim/applied_commands shows what the UAV was commanded, not the cut
        assert conv.stack_rows(phys.hover_rows).thrust[2] > 0.0
    finally:
        sim.destroy_node()


def test_thrust_loss_off_by_default_and_bad_values_name_the_parameter(ctx):
    sim = _sim(ctx)
    try:
        assert sim.c.thrust_loss_uav == -1 and sim.c.thrust_cut_at(0.0) == -1
    finally:
        sim.destroy_node()
    with pytest.raises(ConfigError, match='thrust_loss_uav'):
        _sim(ctx, thrust_loss_uav=8, thrust_loss_window_s=[1.0, 1.2])  # the team has UAVs 0..7
    for window in ([1.0, 1.0], [1.2, 1.0], [1.0]):
        with pytest.raises(ConfigError, match='thrust_loss_window_s'):
            _sim(ctx, thrust_loss_uav=0, thrust_loss_window_s=window)
    with pytest.raises(InvalidParameterValueException, match='thrust_loss_uav'):
        _sim(ctx, thrust_loss_uav=-2)
    docs = {d.name: d for d in help_docs()}
    assert 'thrust_loss_uav' in docs and 'thrust_loss_window_s' in docs


def test_physics_rate_range_is_the_attitude_loop_bound(ctx, tmp_path):
    # the default gains' bound: dt < 0.025 s. Below 40 Hz the descriptor range rejects it;
    # 40 Hz itself (inside the range) check_dt, both naming the parameter; 50 Hz is accepted
    with pytest.raises(InvalidParameterValueException, match='physics_rate_hz'):
        _sim(ctx, physics_rate_hz=39.0, control_rate_hz=39.0)
    with pytest.raises(ConfigError, match='physics_rate_hz.*too slow.*0.025'):
        _sim(ctx, physics_rate_hz=PHYSICS_RATE_MIN_HZ, control_rate_hz=PHYSICS_RATE_MIN_HZ)
    sim = _sim(ctx, physics_rate_hz=50.0, control_rate_hz=50.0)
    sim.destroy_node()
    # stiffer onboard gains lower the bound: rejected at construction, naming the parameter
    team = re.sub(r'kp_att: \[1600\.0, 1600\.0, 1600\.0\]', 'kp_att: [6400.0, 6400.0, 6400.0]',
                  DEFAULT_TEAM.read_text())
    team = re.sub(r'kd_att: \[80\.0, 80\.0, 80\.0\]', 'kd_att: [160.0, 160.0, 160.0]', team)
    path = tmp_path / 'stiff_team.yaml'
    path.write_text(team)
    with pytest.raises(ConfigError, match='physics_rate_hz.*too slow'):
        _sim(ctx, team_config=str(path), physics_rate_hz=50.0, control_rate_hz=50.0)
    sim = _sim(ctx, team_config=str(path), physics_rate_hz=1000.0)
    sim.destroy_node()


def _teleop(ctx, **params) -> TeleopNode:
    return TeleopNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_teleop_grid_dt_bounds_name_the_parameter(ctx):
    with pytest.raises(InvalidParameterValueException, match='grid_dt_s'):
        _teleop(ctx, grid_dt_s=GRID_DT_MIN / 10)        # 7.2 s per 10 ms tick with the box
    n = _teleop(ctx, grid_dt_s=GRID_DT_MIN)            # box off: the boundary is accepted
    n.destroy_node()
    with pytest.raises(ConfigError, match='grid_dt_s.*workspace_enabled'):
        _teleop(ctx, grid_dt_s=GRID_DT_MIN_WORKSPACE / 2, workspace_enabled=True)
    n = _teleop(ctx, grid_dt_s=GRID_DT_MIN_WORKSPACE, workspace_enabled=True)
    n.destroy_node()


def test_teleop_joy_mapping_errors_name_the_parameter(ctx):
    with pytest.raises(ConfigError, match=r'^joy\.v_scale'):
        _teleop(ctx, **{'joy.v_scale': [0.5, 0.5, 0.5]})   # 6 values wanted
