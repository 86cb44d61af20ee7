"""Issue 14, misspelled parameters, against real rclpy nodes: where rclpy takes an override
from is where cable_transport_ros.param_overrides says; the nodes refuse an override they do
not declare; the registries (ct_demo's scenario check, node_params; the project's names,
config_errors.project_parameter_names) are what the nodes declare."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from rclpy.context import Context  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from cable_transport.errors import ConfigError  # noqa: E402
from cable_transport_ros import config_errors  # noqa: E402
from cable_transport_ros.param_overrides import pattern_matches, sources  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CFG = REPO / 'ros_ws' / 'config'
CORE_CFG = REPO / 'cable_transport' / 'cable_transport' / 'config'
RCLPY_OWN = {'start_type_description_service'}  # declared by rclpy's Node itself


def _ctx(argv: list[str]) -> Context:
    ctx = Context()
    assert config_errors.init_or_report('test', argv, context=ctx,
                                        signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    return ctx


def test_sources_agree_with_rclpy_on_what_reaches_each_node(tmp_path: Path) -> None:
    doc = {'/**': {'ros__parameters': {'a_all': 1}}, 'sim_node': {'ros__parameters': {'b_rel': 1, 'n': {'x': 2.0}}},
           '/sim_node': {'ros__parameters': {'c_abs': 1}}, '/**/uav_controller': {'ros__parameters': {'d_wild': 1}},
           '/**/sim_node': {'ros__parameters': {'d2_wild_root': 1}},
           'uav_controller': {'ros__parameters': {'e_rel': 1}}, '/uav0/uav_controller': {'ros__parameters': {'f_abs': 1}},
           '/uav0/*': {'ros__parameters': {'g_ns_star': 1}}, '/uav0': {'uav_controller': {'ros__parameters': {'h_nest': 1}}},
           '/*': {'ros__parameters': {'i_star': 1}}}
    f = tmp_path / 'p.yaml'
    f.write_text(yaml.safe_dump(doc))
    argv = ['x', '--ros-args', '--params-file', str(f), '-p', 'k_cli:=1', '-p', 'sim_node:l_node:=1',
            '-p', 'uav_controller:m_node:=1']
    srcs = sources(argv)
    ctx = _ctx(argv)
    try:
        for name, ns in (('sim_node', ''), ('uav_controller', '/uav0'), ('other', '/uav0/deeper')):
            node = Node(name, namespace=ns, context=ctx)
            fqn = node.get_fully_qualified_name()
            ours = {s.name for s in srcs if pattern_matches(s.pattern, fqn)}
            assert ours == set(node._parameter_overrides), fqn  # noqa: SLF001
            node.destroy_node()
    finally:
        ctx.try_shutdown()


def _make(cls: type, **kw: Any) -> Node:
    """The node, also when its constructor refuses to finish after declaring its parameters
    (plan_follower without a plan, joy_reader without a device)."""

    class Probe(cls):  # type: ignore[misc, valid-type]
        def __init__(self) -> None:
            try:
                super().__init__(**kw)
            except Exception:  # noqa: BLE001 -- its parameters are declared by then
                pass

    return Probe()


def _nodes(ctx: Context) -> dict[str, Callable[[], Node]]:
    from controller_node.anchor_reference_node import AnchorReferenceNode
    from controller_node.ground_controller_node import GroundControllerNode
    from controller_node.task_space_node import TaskSpaceControllerNode
    from controller_node.tension_node import TensionDistributorNode
    from controller_node.uav_controller_node import UavControllerNode
    from sim_node.node import SimNode
    from teleop_node.joy_player import JoyPlayer
    from teleop_node.joy_reader import JoyReader
    from teleop_node.keyboard import KeyboardNode
    from teleop_node.plan_follower import PlanFollowerNode
    from teleop_node.teleop_node import TeleopNode

    hetero = [Parameter('team_config', value=str(CORE_CFG / 'hetero_sec4_sim.yaml'))]
    return {
        'sim_node': lambda: SimNode(context=ctx),
        'task_space_controller': lambda: TaskSpaceControllerNode(context=ctx),
        'tension_distributor': lambda: TensionDistributorNode(context=ctx),
        'anchor_reference': lambda: AnchorReferenceNode(context=ctx),
        'uav_controller': lambda: UavControllerNode(context=ctx),
        'ground_controller': lambda: GroundControllerNode(context=ctx, parameter_overrides=hetero),
        'teleop_node': lambda: TeleopNode(context=ctx),
        'joy_player': lambda: JoyPlayer(context=ctx, parameter_overrides=[
            Parameter('script', value=str(CFG / 'pilot_session.yaml'))]),
        'teleop_keyboard': lambda: KeyboardNode(context=ctx),
        'joy_reader': lambda: _make(JoyReader, context=ctx, parameter_overrides=[
            Parameter('device', value='/dev/input/event-none'), Parameter('backend', value='evdev')]),
        'plan_follower': lambda: _make(PlanFollowerNode, context=ctx),
    }


def _scalar_range(node: Node, name: str) -> tuple[float, float] | None:
    d = node.describe_parameter(name)
    r = list(d.floating_point_range) or list(d.integer_range)
    return (r[0].from_value, r[0].to_value) if r else None


def test_registries_are_what_the_nodes_declare() -> None:
    from cable_transport_tools.node_params import executable_params

    project = config_errors.project_parameter_names()
    ctx = Context()
    rclpy.init(context=ctx, args=['x'], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    declared_by_controllers: dict[str, Parameter.Type] = {}
    declared_by_any: set[str] = set()
    try:
        for exe, make in _nodes(ctx).items():
            node = make()
            params = node.get_parameters_by_prefix('')
            declared_by_any |= set(params) - RCLPY_OWN
            reg = executable_params(exe)
            assert set(reg) == set(params) - RCLPY_OWN, exe
            assert set(params) - RCLPY_OWN <= project, (exe, set(params) - project)
            for name, p in params.items():
                if name in RCLPY_OWN:
                    continue
                spec = reg[name]
                want = Parameter.Type.STRING_ARRAY if spec.default == [] else \
                    Parameter.Type.from_parameter_value(spec.default)
                got = Parameter.Type(node.describe_parameter(name).type)  # also when not set
                assert want == got, (exe, name, want, got)
                if not isinstance(spec.default, list) and name not in ('uav_id', 'robot_id'):
                    assert _scalar_range(node, name) == (None if spec.range is None else tuple(
                        type(spec.default)(x) for x in spec.range)), (exe, name)
                if exe in ('task_space_controller', 'tension_distributor', 'anchor_reference', 'uav_controller'):
                    declared_by_controllers[name] = got
            node.destroy_node()
    finally:
        ctx.try_shutdown()
    container = executable_params('controller_container')
    assert set(container) == set(declared_by_controllers)
    assert project == declared_by_any  # no stale name would let a /** typo through


def test_sim_and_teleop_nodes_refuse_an_undeclared_override() -> None:
    from sim_node.node import SimNode
    from teleop_node.teleop_node import TeleopNode

    ctx = _ctx(['x'])
    try:
        with pytest.raises(ConfigError) as e:
            SimNode(context=ctx, parameter_overrides=[Parameter('contrl_rate_hz', value=50.0)])
        assert e.value.field == 'contrl_rate_hz' and "did you mean 'control_rate_hz'" in str(e.value)
        with pytest.raises(ConfigError) as e:
            TeleopNode(context=ctx, parameter_overrides=[Parameter('joy.v_scal', value=[1.0] * 6)])
        assert e.value.field == 'joy.v_scal' and "did you mean 'joy.v_scale'" in str(e.value)
    finally:
        ctx.try_shutdown()


def test_a_shared_file_of_other_nodes_is_accepted_a_typo_in_it_is_not(tmp_path: Path) -> None:
    """sim_node with controllers.yaml (every key under /**, declared by the controllers):
    accepted; the same file with one key misspelled: refused, naming the file."""
    from sim_node.node import SimNode

    ctx = _ctx(['x', '--ros-args', '--params-file', str(CFG / 'controllers.yaml')])
    try:
        SimNode(context=ctx).destroy_node()
    finally:
        ctx.try_shutdown()
    doc = yaml.safe_load((CFG / 'controllers.yaml').read_text())
    doc['/**']['ros__parameters']['setpoint_timeot_s'] = 0.1
    f = tmp_path / 'typo.yaml'
    f.write_text(yaml.safe_dump(doc))
    ctx = _ctx(['x', '--ros-args', '--params-file', str(f)])
    try:
        with pytest.raises(ConfigError) as e:
            SimNode(context=ctx)
        assert e.value.field == 'setpoint_timeot_s' and str(f) in str(e.value)
        assert "did you mean 'setpoint_timeout_s'" in str(e.value)
    finally:
        ctx.try_shutdown()


def test_ros_argv_is_what_init_saw_for_that_context_else_sys_argv() -> None:
    argv = ['x', '--ros-args', '-p', 'a:=1']
    ctx = _ctx(argv)
    other = Context()
    rclpy.init(context=other, args=['y'], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        assert config_errors.ros_argv(ctx) == argv
        assert config_errors.ros_argv(other) == sys.argv
    finally:
        ctx.try_shutdown()
        other.try_shutdown()
