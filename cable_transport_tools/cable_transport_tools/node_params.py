"""Every executable's parameters (name, type, range, choices, length), read from the node
packages' own specs, so that a scenario's per-node ``params`` are checked when the scenario is
loaded, before ct_demo starts anything (issue 14), with the checks the node would make:
rclpy's (the override's type must be the declared one: an integer for a double parameter is
refused; a scalar's range) and the node's (array elements in the range, array lengths, allowed
strings, finite values).

Sources: sim_node.params (PARAMS), controller_node.params and common (ParamSpec lists),
teleop_node.params (teleop_node's, and SMALL_NODE_PARAMS for joy_player, teleop_keyboard,
joy_reader) and teleop_node.plan_follower (PARAMS). tests/node/test_param_registry.py checks
the result against the declarations of the running nodes.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping, Optional

from cable_transport.errors import ConfigError


@dataclass(frozen=True)
class Spec:
    """One parameter of one executable; ``default`` fixes the type (as rclpy declares it)."""

    name: str
    default: Any
    range: Optional[tuple[float, float]] = None
    choices: tuple[str, ...] = ()
    length: Optional[int] = None


USE_SIM_TIME = Spec('use_sim_time', False)
CONTROLLER_EXES = ('task_space_controller', 'tension_distributor', 'anchor_reference', 'uav_controller',
                   'ground_controller', 'controller_container')
# set by ct_demo for each node of the graph: a scenario value would give every node the same
PER_NODE = {'uav_controller': ('uav_id',), 'controller_container': ('uav_id',), 'ground_controller': ('robot_id',)}


def _sim() -> list[Spec]:
    from sim_node.params import MODES, PARAMS, STARTUP_SUBSCRIBERS

    out = [Spec(n, d, r, MODES if n == 'mode' else (), len(d) if isinstance(d, list) and d else None)
           for n, d, _desc, r, _ro in PARAMS]
    return out + [Spec(STARTUP_SUBSCRIBERS.name, [])]


def _controllers(exe: str) -> list[Spec]:
    from cable_transport.model import default_team
    from controller_node import params as P
    from controller_node.common import TEAM_CONFIG_SPEC, diagnostics_spec
    from controller_node.ground_controller_node import ground_controller_specs

    team = default_team()
    specs = {'task_space_controller': P.task_space_specs, 'tension_distributor': P.tension_specs,
             'anchor_reference': P.anchor_reference_specs, 'uav_controller': P.uav_controller_specs,
             'ground_controller': ground_controller_specs, 'controller_container': P.container_specs}[exe](team)
    out: dict[str, Spec] = {}
    for s in [TEAM_CONFIG_SPEC, *specs, diagnostics_spec()]:
        rng = None if s.name in ('uav_id', 'robot_id') else s.range  # team-dependent
        out.setdefault(s.name, Spec(s.name, s.default, rng, tuple(s.choices), s.length))
    from cable_transport_ros.qos import LOCKSTEP_QUEUE_DEPTH, QUEUE_DEPTH_RANGE

    return [*out.values(), Spec('queue_depth', LOCKSTEP_QUEUE_DEPTH, QUEUE_DEPTH_RANGE)]


def _teleop(exe: str) -> list[Spec]:
    from teleop_node.params import SMALL_NODE_PARAMS, _PARAMS, _mapping_params

    if exe == 'teleop_node':
        return [Spec(n, d, r, ('world', 'payload') if n == 'cmd_vel_frame' else (),
                     len(d) if isinstance(d, list) and d else None)
                for n, d, _desc, r in _PARAMS + _mapping_params()]
    if exe == 'plan_follower':
        from teleop_node.plan_follower import PARAMS

        return [Spec(p.name, p.default) for p in PARAMS]
    return [Spec(n, d, r, tuple(c)) for n, d, r, c in SMALL_NODE_PARAMS[exe]]


@lru_cache(maxsize=None)
def executable_params(exe: str) -> Mapping[str, Spec]:
    """{name: Spec} of every parameter ``exe`` declares (KeyError: not a node executable)."""
    if exe == 'sim_node':
        specs = _sim()
    elif exe in CONTROLLER_EXES:
        specs = _controllers(exe)
    elif exe in ('teleop_node', 'plan_follower', 'joy_player', 'teleop_keyboard', 'joy_reader'):
        specs = _teleop(exe)
    else:
        raise KeyError(exe)
    return {s.name: s for s in [*specs, USE_SIM_TIME]}


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return 'a boolean'
    if isinstance(v, int):
        return 'an integer'
    if isinstance(v, float):
        return 'a double'
    if isinstance(v, str):
        return 'a string'
    return 'an array'


_PLURAL = {'a boolean': 'booleans', 'an integer': 'integers', 'a double': 'doubles', 'a string': 'strings'}


def _type_ok(default: Any, v: Any) -> bool:
    if isinstance(default, (list, tuple)):
        if not isinstance(v, list):
            return False
        want = _kind(default[0]) if default else 'a string'  # empty defaults: string arrays
        return all(_kind(x) == want for x in v)
    return _kind(v) == _kind(default) and not isinstance(v, list)


def check_value(spec: Spec, v: Any) -> Optional[str]:
    """Why ``v`` is refused for ``spec`` (None: the node would accept it)."""
    if not _type_ok(spec.default, v):
        want = _kind(spec.default)
        if isinstance(spec.default, (list, tuple)):
            want = 'an array of ' + _PLURAL[_kind(spec.default[0] if spec.default else '')]
        hint = ' (write it with a decimal point)' if isinstance(spec.default, float) and isinstance(v, int) \
            and not isinstance(v, bool) else ''
        return f'must be {want} (as the node declares it), got {v!r}{hint}'
    values = v if isinstance(v, list) else [v]
    if spec.length is not None and isinstance(v, list) and len(v) != spec.length:
        return f'needs {spec.length} values, got {len(v)}'
    for x in values:
        if isinstance(x, float) and not math.isfinite(x):
            return f'must be finite, got {v!r}'
        if spec.range is not None and not isinstance(x, (bool, str)) and not spec.range[0] <= x <= spec.range[1]:
            return f'{x} is outside [{spec.range[0]:g}, {spec.range[1]:g}]'
    if spec.choices and v not in spec.choices:
        return f'must be one of {list(spec.choices)}, got {v!r}'
    return None


def check_params(exe: str, params: Mapping[str, Any], field: str) -> None:
    """ConfigError ``<field>.<name>`` for the first parameter of ``params`` that ``exe`` does
    not declare or would refuse."""
    specs = executable_params(exe)
    for name, v in params.items():
        if name not in specs:
            close = difflib.get_close_matches(str(name), sorted(specs), n=1, cutoff=0.6)
            raise ConfigError(f'{field}.{name}', f'not a parameter of {exe}'
                              + (f"; did you mean '{close[0]}'?" if close else f' (it has {sorted(specs)})'))
        if name in PER_NODE.get(exe, ()):
            raise ConfigError(f'{field}.{name}', f'ct_demo sets it for each {exe} node; a scenario cannot')
        why = check_value(specs[name], v)
        if why:
            raise ConfigError(f'{field}.{name}', why)
