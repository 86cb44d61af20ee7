"""Where an override comes from and which undeclared ones are refused (issue 14):
cable_transport_ros.param_overrides, no ROS."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from cable_transport_ros.param_overrides import (CLI, CLI_NODE, OWN, SHARED, NodeParams, file_sections,
                                                 pattern_matches, ros_arguments, sources, undeclared)


def _file(tmp_path: Path, doc: dict, name: str = 'p.yaml') -> str:
    f = tmp_path / name
    f.write_text(yaml.safe_dump(doc))
    return str(f)


def test_ros_arguments_are_the_ros_args_sections_only() -> None:
    argv = ['prog', 'a', '--ros-args', '-p', 'x:=1', '--', '-p', 'user:=2', '--ros-args', '-r', 'a:=b']
    assert ros_arguments(argv) == ['-p', 'x:=1', '-r', 'a:=b']
    assert ros_arguments(['prog', '-p', 'x:=1']) == []  # not ROS arguments


@pytest.mark.parametrize('pattern, fqn, hit', [
    ('/**', '/sim_node', True), ('/**', '/uav0/deeper/x', True), ('/*', '/sim_node', True),
    ('/*', '/uav0/uav_controller', False), ('/uav0/*', '/uav0/uav_controller', True),
    ('/**/uav_controller', '/uav0/uav_controller', True), ('/**/uav_controller', '/uav_controller', True),
    ('/uav_controller', '/uav0/uav_controller', False), ('/sim_node', '/sim_node', True),
    ('/sim_node', '/sim', False), ('/uav0/uav_controller', '/uav1/uav_controller', False)])
def test_node_patterns_match_as_rcl(pattern: str, fqn: str, hit: bool) -> None:
    assert pattern_matches(pattern, fqn) is hit


def test_file_sections_nest_namespaces_and_flatten_names() -> None:
    doc = {'/**': {'ros__parameters': {'a': 1}},
           'sim_node': {'ros__parameters': {'noise': {'position': 0.1, 'rate': 0.2}, 'wind': [0.0, 1.0]}},
           '/uav0': {'uav_controller': {'ros__parameters': {'k1': [1.0, 2.0, 3.0]}}}}
    assert file_sections(doc) == [('/**', ['a']), ('/sim_node', ['noise.position', 'noise.rate', 'wind']),
                                  ('/uav0/uav_controller', ['k1'])]
    assert file_sections('not a mapping') == []


def test_sources_tell_cli_node_prefixed_own_and_shared(tmp_path: Path) -> None:
    f = _file(tmp_path, {'/**': {'ros__parameters': {'shared_key': 1}},
                         '/sim_node': {'ros__parameters': {'own_key': 1}},
                         '/ns/*': {'ros__parameters': {'ns_key': 1}}})
    srcs = sources(['x', '--ros-args', '-r', '__ns:=/a', '--params-file', f, '-p', 'k:=1',
                    '--param', 'sim_node:j:=2', '--log-level', 'warn'])
    kinds = {(s.name, s.kind, s.pattern) for s in srcs}
    assert kinds == {('shared_key', SHARED, '/**'), ('own_key', OWN, '/sim_node'), ('ns_key', SHARED, '/ns/*'),
                     ('k', CLI, '/**'), ('j', CLI_NODE, '/sim_node')}
    # a file that cannot be read was refused by rcl at init: nothing from it
    assert sources(['x', '--ros-args', '--params-file', str(tmp_path / 'none.yaml')]) == []


def _node(fqn: str, overrides: set[str], declared: set[str]) -> NodeParams:
    return NodeParams(fqn, frozenset(overrides), frozenset(declared))


def test_a_misspelled_p_is_refused_with_the_close_declared_name() -> None:
    node = _node('/uav0/uav_controller', {'uv_id'}, {'uav_id', 'k1', 'use_sim_time'})
    (name, why), = undeclared([node], ['x', '--ros-args', '-p', 'uv_id:=0'], known={'uav_id'})
    assert name == 'uv_id' and '/uav0/uav_controller' in why and "did you mean 'uav_id'" in why
    assert '-p uv_id' in why


def test_a_p_is_fine_when_another_node_of_the_process_declares_it() -> None:
    """controller_container: -p solver:=fast reaches every node, the distributor declares it."""
    nodes = [_node('/task_space_controller', {'solver'}, {'K1'}),
             _node('/tension_distributor', set(), {'solver'})]
    assert undeclared(nodes, ['x', '--ros-args', '-p', 'solver:=fast']) == []
    nodes = [_node('/task_space_controller', {'solvr'}, {'K1'}),
             _node('/tension_distributor', {'solvr'}, {'solver'})]
    (name, why), = undeclared(nodes, ['x', '--ros-args', '-p', 'solvr:=fast'])  # said once
    assert name == 'solvr' and 'any of the 2 nodes' in why and "did you mean 'solver'" in why


def test_a_p_meant_for_another_project_node_is_still_refused() -> None:
    """-p uav_id:=0 given to sim_node: a name of the project, but the command line is sim_node's."""
    node = _node('/sim_node', {'uav_id'}, {'mode'})
    (name, _why), = undeclared([node], ['x', '--ros-args', '-p', 'uav_id:=0'], known={'uav_id', 'mode'})
    assert name == 'uav_id'


def test_shared_section_keys_of_project_nodes_pass_unknown_ones_do_not(tmp_path: Path) -> None:
    f = _file(tmp_path, {'/**': {'ros__parameters': {'solver': 'fast', 'slver': 'fast', 'K1': [1.0] * 6}}})
    node = _node('/task_space_controller', {'solver', 'slver', 'K1'}, {'K1'})
    errs = undeclared([node], ['x', '--ros-args', '--params-file', f], known={'solver', 'K1'})
    assert [n for n, _ in errs] == ['slver']
    assert 'no node of the project declares it' in errs[0][1] and "did you mean 'solver'" in errs[0][1]


def test_own_section_and_node_prefixed_p_are_strict(tmp_path: Path) -> None:
    f = _file(tmp_path, {'sim_node': {'ros__parameters': {'K1': [1.0] * 6}}})
    node = _node('/sim_node', {'K1', 'seed2'}, {'seed'})
    errs = dict(undeclared([node], ['x', '--ros-args', '--params-file', f, '-p', 'sim_node:seed2:=1'],
                           known={'K1', 'seed'}))
    assert set(errs) == {'K1', 'seed2'}  # K1 is a project name, but this section is sim_node's own
    assert '[/sim_node]' in errs['K1'] and "did you mean 'seed'" in errs['seed2']


def test_section_of_another_node_does_not_count(tmp_path: Path) -> None:
    """A key of /teleop_node's section that also reaches sim_node through /** is judged as /**."""
    f = _file(tmp_path, {'/**': {'ros__parameters': {'rate_hz': 5.0}},
                         'teleop_node': {'ros__parameters': {'rate_hz': 5.0}}})
    node = _node('/sim_node', {'rate_hz'}, {'mode'})
    assert undeclared([node], ['x', '--ros-args', '--params-file', f], known={'rate_hz'}) == []


def test_an_override_of_unknown_origin_must_be_declared() -> None:
    """A constructor's parameter_overrides (or arguments that could not be read): strict."""
    node = _node('/sim_node', {'contrl_rate_hz', 'mode'}, {'mode', 'control_rate_hz'})
    (name, why), = undeclared([node], None, known={'contrl_rate_hz'})
    assert name == 'contrl_rate_hz' and "did you mean 'control_rate_hz'" in why
    assert undeclared([_node('/sim_node', {'mode'}, {'mode'})], None) == []
