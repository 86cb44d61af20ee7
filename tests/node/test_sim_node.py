"""sim_node in-process: lockstep with hover commands, rejection of bad commands, lockstep
timeouts and safe defaults, duration exit, real-time mode, parameter descriptors.

The test process drives the node like the controllers would: on /sim/state tick k it
publishes one UavCommand per UAV with tick k (the core hover_inputs), on one executor with
the sim node, in a private rclpy Context.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.node

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from cable_transport.errors import ConfigError  # noqa: E402
from cable_transport.model import default_team  # noqa: E402
from cable_transport.sim import hover_inputs, initial_state, static_tensions  # noqa: E402
from cable_transport_msgs.msg import SystemState, UavCommand  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from helpers import private_context, spin_until  # noqa: E402
from sim_node import conversions as conv  # noqa: E402
from sim_node.diagnostics import diagnostics_values  # noqa: E402
from sim_node.qos import QOS_CONTROL, QOS_SENSOR  # noqa: E402
from sim_node.node import SimNode  # noqa: E402

TEAM = default_team()
M = TEAM.m
HOVER_ROWS = conv.rows_from_inputs(hover_inputs(TEAM, initial_state(TEAM)))
T_STATIC = static_tensions(TEAM, TEAM.initial.p_W, TEAM.initial.R_WL, TEAM.initial.n_W)


class Driver(Node):
    """Answers /sim/state tick k with hover commands for tick k (minus ``silent`` UAVs)."""

    def __init__(self, ctx):
        super().__init__('sim_test_driver', context=ctx)
        self.pubs = [self.create_publisher(UavCommand, f'/uav{i}/command', QOS_CONTROL)
                     for i in range(M)]
        self.true: list[SystemState] = []
        self.measured: list[SystemState] = []
        self.clock: list[Clock] = []
        self.diag: list[DiagnosticArray] = []
        self.markers: list[MarkerArray] = []
        self.silent: set[int] = set()
        self.hover = HOVER_ROWS  # command rows answered for each UAV
        self.silent_from_tick = 0
        self.bad_at_tick: int | None = None
        self.create_subscription(SystemState, '/sim/state', self._on_state, QOS_CONTROL)
        self.create_subscription(SystemState, '/sim/state_true', self.true.append, QOS_CONTROL)
        self.create_subscription(Clock, '/clock', self.clock.append, QOS_CONTROL)
        self.create_subscription(DiagnosticArray, '/sim/diagnostics', self.diag.append, QOS_SENSOR)
        self.create_subscription(MarkerArray, '/sim/markers', self.markers.append, QOS_SENSOR)

    def _on_state(self, msg: SystemState) -> None:
        self.measured.append(msg)
        k, t = msg.tick, conv.seconds_from_stamp(msg.header.stamp)
        if k == self.bad_at_tick:
            nan_cmd = conv.command_from_row(HOVER_ROWS[3], 3, k, t).to_msg()
            nan_cmd.thrust = math.nan
            self.pubs[3].publish(nan_cmd)
            self.pubs[0].publish(conv.command_from_row(HOVER_ROWS[0], 99, k, t).to_msg())
        for i in range(len(self.pubs)):
            if i in self.silent and k >= self.silent_from_tick:
                continue
            self.pubs[i].publish(conv.command_from_row(self.hover[i], i, k, t).to_msg())


@pytest.fixture
def ctx():
    with private_context() as c:
        yield c


def _setup(ctx, **params):
    sim = SimNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    driver = Driver(ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(sim)
    ex.add_node(driver)
    return sim, driver, ex


def _teardown(sim, driver, ex):
    ex.shutdown()
    sim.destroy_node()
    driver.destroy_node()


def test_lockstep_hover_stays_in_equilibrium_one_tick_per_round(ctx):
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=5.0, marker_rate_hz=10.0)
    try:
        assert spin_until(ex, lambda: len(drv.true) > 100 and len(drv.clock) > 100, timeout=60.0)
        ticks = [s.tick for s in drv.true]
        assert ticks == list(range(len(ticks)))           # one tick per command round
        assert [s.tick for s in drv.measured[:101]] == list(range(101))
        assert sim.gate.timeouts == 0 and sum(sim.rejected.values()) == 0
        p0 = np.array(TEAM.initial.p_W)
        for s in drv.true[:101]:
            a = conv.system_state_arrays(s)
            assert s.source == SystemState.TRUE
            assert conv.seconds_from_stamp(s.header.stamp) == pytest.approx(0.01 * s.tick, abs=1e-9)
            assert np.linalg.norm(a['p_W'] - p0) < 1e-3      # payload drift < 1 mm
            assert np.allclose(a['tension'], T_STATIC, rtol=1e-4, atol=1e-4)
            assert a['taut'].all() and np.abs(a['residual']).max() < 1e-6
            assert len(s.uavs) == M and np.isfinite(a['a_W']).all()
        assert drv.measured[0].source == SystemState.MEASURED
        stamps = [conv.seconds_from_stamp(c.clock) for c in drv.clock[:101]]
        assert stamps == pytest.approx([0.01 * k for k in range(101)], abs=1e-9)
        assert spin_until(ex, lambda: len(drv.diag) >= 1 and len(drv.markers) >= 5, timeout=10.0)
        d = diagnostics_values(drv.diag[0])
        assert d['lockstep_timeouts'] == '0' and d['rejected_total'] == '0'
        assert len(drv.markers[0].markers) == 1 + 2 * M
    finally:
        _teardown(sim, drv, ex)


def test_nan_and_unknown_uav_commands_are_rejected_and_the_sim_advances(ctx):
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=5.0)
    drv.bad_at_tick = 5
    try:
        assert spin_until(ex, lambda: len(drv.true) > 20, timeout=60.0)
        assert sim.rejected[conv.REJECT_NONFINITE] == 1
        assert sim.rejected[conv.REJECT_UNKNOWN_ID] == 1
        assert sim.gate.timeouts == 0
        assert [s.tick for s in drv.true] == list(range(len(drv.true)))
        last = conv.system_state_arrays(drv.true[-1])
        assert np.isfinite(last['p_W']).all()
        assert np.linalg.norm(last['p_W'] - TEAM.initial.p_W) < 1e-3   # NaN never reached physics
        sim.publish_diagnostics()
        assert spin_until(ex, lambda: any(diagnostics_values(d).get('rejected_total') == '2'
                                          for d in drv.diag), timeout=10.0)
    finally:
        _teardown(sim, drv, ex)


def test_stopped_controller_counts_timeouts_then_safe_default_and_duration_exit(ctx):
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=0.2, command_timeout_s=0.03, duration_s=0.15)
    drv.silent, drv.silent_from_tick = {2}, 5
    try:
        assert spin_until(ex, lambda: sim.finished.done() and len(drv.true) == 16, timeout=60.0)
        # ticks 5..14 each waited for UAV 2 and advanced on the timeout (on a loaded machine
        # another UAV's command can also miss a timeout: >=, the stale UAV is checked below)
        assert sim.gate.timeouts == 10 and sim.gate.missing_total >= 10
        assert sim.tick == 15 and [s.tick for s in drv.true] == list(range(16))
        assert sim.table.stale() == [2] and sim.table.stale_events == 1
        assert spin_until(ex, lambda: any(diagnostics_values(d).get('final') == 'True'
                                          for d in drv.diag), timeout=10.0)
        final = [diagnostics_values(d) for d in drv.diag if diagnostics_values(d).get('final') == 'True']
        assert final[-1]['lockstep_timeouts'] == '10' and final[-1]['stale_uavs'] == '2'
        assert final[-1]['tick'] == '15'
    finally:
        _teardown(sim, drv, ex)


def test_realtime_mode_advances_on_the_wall_timer_without_commands(ctx):
    sim, drv, ex = _setup(ctx, mode='realtime', duration_s=0.05)
    drv.silent, drv.silent_from_tick = set(range(M)), 0
    try:
        assert spin_until(ex, lambda: sim.finished.done(), timeout=30.0)
        assert sim.tick == 5
        a = conv.system_state_arrays(drv.true[-1]) if drv.true else None
        if a is not None:  # the hover inputs before any command keep the equilibrium
            assert np.linalg.norm(a['p_W'] - TEAM.initial.p_W) < 1e-3
    finally:
        _teardown(sim, drv, ex)


def test_parameters_are_declared_with_descriptors_and_validated(ctx):
    sim = SimNode(context=ctx)
    try:
        desc = sim.describe_parameters(['team_config', 'mode', 'control_rate_hz',
                                        'lockstep_timeout_s', 'seed'])
        assert desc[0].read_only and desc[1].read_only and desc[2].read_only
        assert desc[2].floating_point_range[0].from_value == 1.0
        assert not desc[3].read_only and desc[4].integer_range
        result = sim.set_parameters([Parameter('lockstep_timeout_s', value=-1.0)])[0]
        assert not result.successful                       # outside the range
        assert not sim.set_parameters([Parameter('mode', value='realtime')])[0].successful
        assert sim.set_parameters([Parameter('lockstep_timeout_s', value=0.2),
                                   Parameter('command_timeout_s', value=0.3)])[0].successful
        assert sim.gate.timeout_s == 0.2 and sim.timer.timer_period_ns == 200_000_000
        assert sim.table.command_timeout_s == 0.3
    finally:
        sim.destroy_node()
    with pytest.raises(ConfigError, match='physics_rate_hz'):
        SimNode(context=ctx, parameter_overrides=[Parameter('physics_rate_hz', value=1050.0)])
    with pytest.raises(ConfigError, match='mode'):
        SimNode(context=ctx, parameter_overrides=[Parameter('mode', value='fast')])


def test_measured_state_is_noisy_with_the_seeded_generator(ctx):
    from cable_transport.sim import measure

    sim, drv, ex = _setup(ctx, lockstep_timeout_s=5.0, seed=3, **{'noise.position': 0.01})
    try:
        assert spin_until(ex, lambda: len(drv.true) > 3 and len(drv.measured) > 3, timeout=30.0)
        true0, meas0 = (conv.system_state_arrays(s) for s in (drv.true[0], drv.measured[0]))
        want = measure(initial_state(TEAM), sim.c.sim, np.random.default_rng(3))
        assert np.allclose(meas0['p_W'], want.p_W) and np.allclose(meas0['a_W'], want.a_W)
        assert 1e-4 < np.linalg.norm(meas0['p_W'] - true0['p_W']) < 0.1
        assert np.allclose(meas0['tension'], true0['tension'])
        assert np.allclose(true0['p_W'], TEAM.initial.p_W)   # the truth is noise free
    finally:
        _teardown(sim, drv, ex)


def test_ground_robot_team_publishes_end_effectors_and_takes_ground_commands(ctx, tmp_path):
    import yaml

    from cable_transport.model import default_team_path
    from cable_transport_msgs.msg import GroundCommand

    cfg = yaml.safe_load(default_team_path().read_text())
    cfg['ground_robots'] = [{'inertia': [2.0, 2.0, 2.0, 0.1, 0.1, 0.1], 'grasp': [0.3, 0.0, 0.0]}]
    path = tmp_path / 'team.yaml'
    path.write_text(yaml.safe_dump(cfg))
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=0.02, team_config=str(path))
    drv.silent = set(range(M))  # advance on the timeout with the hover inputs
    pub = drv.create_publisher(GroundCommand, '/ground0/command', QOS_CONTROL)
    try:
        assert spin_until(ex, lambda: len(drv.true) > 2, timeout=30.0)
        assert len(drv.true[0].ground) == 1
        g = conv.vec_from_msg(drv.true[0].ground[0].pose.position)
        assert np.allclose(g, np.array(TEAM.initial.p_W) + [0.3, 0.0, 0.0])
        bad = GroundCommand(robot_id=1)
        good = GroundCommand(robot_id=0)
        good.wrench.force.z = 1.0
        pub.publish(bad)
        pub.publish(good)
        assert spin_until(ex, lambda: sim.ground_wrench[0, 2] == 1.0
                          and sim.rejected[conv.REJECT_UNKNOWN_ID] == 1, timeout=10.0)
        n = len(drv.true)
        assert spin_until(ex, lambda: len(drv.true) > n + 2, timeout=30.0)
        assert np.isfinite(conv.system_state_arrays(drv.true[-1])['p_W']).all()
    finally:
        _teardown(sim, drv, ex)


def test_ground_lockstep_waits_for_the_ground_commands_and_reports_grasp_wrenches(ctx):
    """ground_lockstep: a tick with every UAV command but no ground command does not advance
    until the ground commands of that tick arrive; /sim/state carries h_g of every robot."""
    from cable_transport.model import load_team
    from cable_transport.planning.problem import CONFIG_DIR
    from cable_transport_msgs.msg import GroundCommand

    path = CONFIG_DIR / 'hetero_sec4_sim.yaml'
    team = load_team(path)
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=30.0, team_config=str(path), ground_lockstep=True)
    drv.pubs = [drv.create_publisher(UavCommand, f'/uav{i}/command', QOS_CONTROL) for i in range(team.m)]
    drv.hover = conv.rows_from_inputs(hover_inputs(team, initial_state(team)))
    gpubs = [drv.create_publisher(GroundCommand, f'/ground{j}/command', QOS_CONTROL) for j in range(2)]
    try:
        assert spin_until(ex, lambda: len(drv.measured) >= 1, timeout=30.0)
        spin_until(ex, lambda: False, timeout=0.5)
        assert sim.tick == 0 and len(drv.measured) == 1  # UAV commands alone do not advance it
        for j, pub in enumerate(gpubs):
            cmd = GroundCommand(robot_id=j, tick=0)
            cmd.wrench.force.z = 3.0
            pub.publish(cmd)
        assert spin_until(ex, lambda: len(drv.measured) >= 2, timeout=10.0)
        st = drv.true[-1]
        assert len(st.ground_wrench) == 2 and sim.gate.timeouts == 0
        assert all(np.isfinite(w.force.z) for w in st.ground_wrench)
    finally:
        _teardown(sim, drv, ex)


def _run_ticks(n, **params):
    with private_context() as c:
        sim, drv, ex = _setup(c, lockstep_timeout_s=5.0, **params)
        try:
            assert spin_until(ex, lambda: len(drv.measured) > n, timeout=60.0)
            return [conv.system_state_arrays(s) for s in drv.measured[:n + 1]]
        finally:
            _teardown(sim, drv, ex)


def test_lockstep_runs_are_reproducible_with_the_same_seed():
    params = {'seed': 11, 'noise.position': 0.005, 'noise.attitude': 0.01}
    a, b = _run_ticks(15, **params), _run_ticks(15, **params)
    c = _run_ticks(15, **{**params, 'seed': 12})
    for x, y in zip(a, b):
        for key in x:
            assert np.array_equal(x[key], y[key]), key
    assert not np.array_equal(a[5]['p_W'], c[5]['p_W'])


def test_a_uav_without_commands_holds_its_position(ctx):
    """Issue 14: once a UAV's commands stop for command_timeout_s its autopilot holds the
    position where they stopped, with the cable force it measures as feed-forward. The level
    hover it got before is no equilibrium on a sloped taut cable: the UAV drifted off (556 mm in
    1.5 s here) and the fault suite's stopped controllers left the team with slack cables."""
    sim, drv, ex = _setup(ctx, lockstep_timeout_s=0.01, command_timeout_s=0.05, duration_s=1.5)
    drv.silent, drv.silent_from_tick = {2}, 5
    try:
        assert spin_until(ex, lambda: sim.finished.done(), timeout=120.0)
        assert sim.table.stale() == [2]
        at = {s.tick: conv.system_state_arrays(s) for s in drv.true}
        a0 = at[5]['a_W'][2]
        drift = max(np.linalg.norm(at[k]['a_W'][2] - a0) for k in at if k >= 5)
        assert drift < 5e-3, drift
        assert max(np.linalg.norm(at[k]['p_W'] - TEAM.initial.p_W) for k in at) < 5e-3
        assert all(at[k]['taut'].all() for k in at)
    finally:
        _teardown(sim, drv, ex)
