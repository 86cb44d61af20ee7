"""Parameters of the controller nodes (ParamSpec lists, defaults from a Team): what each node
declares and what its ``--help`` lists (read without starting ROS)."""
from __future__ import annotations

from typing import Any

from cable_transport.kinematics import InternalMotionMode
from cable_transport.model import Team

from .common import TOPIC_ANCHOR_ARRAY, ParamSpec
from .gains import LATENCY_BUDGET_SPEC

SOLVERS = ('fast', 'clarabel', 'pinv')

# Messages of the simulator's clock carry tick k and stamp t_k = k / rate: with the rate known
# a message whose stamp and tick disagree (a stamp far in the past or future, a tick that is
# not its own) is rejected before any tick bookkeeping (cable_transport_ros.validate).
CONTROL_RATE_SPEC = ParamSpec('control_rate_hz', 0.0, "the simulator's tick rate [Hz]: messages whose "
                              'stamp is not the sim time of their tick are rejected (0 = not checked; '
                              'ct_demo sets the scenario rate)', range=(0.0, 1e4), read_only=True)
MODES = tuple(m.name.lower() for m in InternalMotionMode)


def task_space_specs(team: Team) -> list[ParamSpec]:
    """The node's own parameters (defaults from ``team``); also its ``--help``."""
    g = team.gains
    return [
        ParamSpec('K1', list(g.K1), 'eq. (23) damping gains [1/s], [x y z rx ry rz]',
                  range=(1e-6, 1e4), length=6),
        ParamSpec('K2', list(g.K2), 'eq. (23) stiffness gains [1/s^2], [x y z rx ry rz]',
                  range=(1e-6, 1e6), length=6),
        ParamSpec('reference_timeout_s', 0.5,
                  'reference older than this [s, sim time] -> hold last pose, zero twist (0 = never)',
                  range=(0.0, 1e6)),
        ParamSpec('state_timeout_s', 1.0, 'no state for this long [s, wall] -> WARN + timeout count (0 = off)',
                  range=(0.0, 1e6)),
        ParamSpec('publish_wrench_stamped', False,
                  'also publish ~/wrench (WrenchStamped) for RViz (one more message per tick)'),
        CONTROL_RATE_SPEC,
        LATENCY_BUDGET_SPEC,
    ]


def tension_specs(team: Team) -> list[ParamSpec]:
    """The node's own parameters (defaults from ``team``); also its ``--help``."""
    return [
        ParamSpec('solver', 'fast', 'tension distribution solver', choices=SOLVERS),
        ParamSpec('t_min', list(team.bounds.t_min), 'lower tension bounds, eq. (25) [N] (m values or 1)',
                  range=(0.0, 1e4)),
        ParamSpec('t_max', list(team.bounds.t_max), 'upper tension bounds, eq. (25) [N] (m values or 1)',
                  range=(0.0, 1e4)),
        ParamSpec('state_timeout_s', 1.0,
                  'no task-space command for this long [s, wall] -> WARN + timeout count (0 = off)',
                  range=(0.0, 1e6)),
        ParamSpec('allocation', 'cables', "'cables': paper 1's distribution (24)-(26); 'hetero': paper 2's "
                  'load split (33) between the cables and the ground robots, which also publishes '
                  '/ground{j}/wrench_setpoint', choices=('cables', 'hetero'), read_only=True),
        ParamSpec('hetero_weights', [0.9, 0.1], "[gamma_1, gamma_2] of paper 2's (29) in hetero mode",
                  range=(0.0, 1e6), length=2, read_only=True),
        CONTROL_RATE_SPEC,
    ]


def anchor_settable_specs() -> list[ParamSpec]:
    return [
        ParamSpec('internal_motion_mode', 'rigid_with_payload', 'initial internal motion', choices=MODES),
        ParamSpec('alpha', 0.0, 'shrink (> 0) / bloom (< 0) rate of eq. (29) [rad/s]', range=(-10.0, 10.0)),
        ParamSpec('alpha_rate_max', 0.2, 'ramp of the applied alpha toward the command [rad/s^2]',
                  range=(1e-3, 1e3)),
        ParamSpec('reference_timeout_s', 0.5,
                  'reference older than this [s, sim time] -> hold last pose, zero twist (0 = never)',
                  range=(0.0, 1e6)),
    ]


ANCHOR_FIXED_SPECS = [
    ParamSpec('initial_formation', 'measured', 'initial N_d', choices=('measured', 'team'), read_only=True),
    ParamSpec('formation_source', 'internal_motion', 'cable directions from the internal-motion modes '
              '(paper 1) or from /formation/planned (paper 2, eq. (34); plan_follower)',
              choices=('internal_motion', 'planned'), read_only=True),
    ParamSpec('plan_file', '', 'with formation_source planned: evaluate the plan (.plan.json) at each '
              "tick's stamp instead of extrapolating /formation/planned (deterministic whatever "
              "plan_follower's timing; '' = use the topic)", read_only=True),
    ParamSpec('publish_array', True, 'also publish all references as one AnchorReferenceArray on '
              f'{TOPIC_ANCHOR_ARRAY} (what the demo records instead of the m topics)', read_only=True),
]


def anchor_reference_specs(team: Any = None) -> list[ParamSpec]:
    """The node's own parameters; also its ``--help``."""
    return anchor_settable_specs() + ANCHOR_FIXED_SPECS + [CONTROL_RATE_SPEC]


def uav_id_spec(team: Team) -> ParamSpec:
    return ParamSpec('uav_id', 0, 'index of the UAV/cable', range=(0, team.m - 1), read_only=True)


def uav_settable_specs(team: Team) -> list[ParamSpec]:
    g = team.gains
    gain = lambda name, v, d: ParamSpec(name, list(v), d, range=(1e-6, 1e6), length=3)  # noqa: E731
    return [
        ParamSpec('vehicle_mode', 'attitude', 'command type', choices=('attitude', 'torque')),
        gain('k1', g.k1, 'eq. (27) velocity gains [1/s]'),
        gain('k2', g.k2, 'eq. (27) position gains [1/s^2]'),
        gain('kp_att', g.kp_att, 'eq. (28) attitude gains [1/s^2] (torque mode)'),
        gain('kd_att', g.kd_att, 'eq. (28) rate gains [1/s] (torque mode)'),
        ParamSpec('setpoint_timeout_s', 0.1, 'anchor reference older than this [s, sim time] -> hover in place',
                  range=(1e-3, 1e6)),
        ParamSpec('state_timeout_s', 1.0, 'no state (with state_source setpoint: no anchor reference) for this '
                  'long [s, wall] -> WARN + timeout count (0 = off)',
                  range=(0.0, 1e6)),
    ]


UAV_STATE_SOURCE_SPEC = ParamSpec('state_source', 'setpoint', 'where the UAV state comes from',
                               choices=('setpoint', 'system_state'), read_only=True)


def uav_controller_specs(team: Team) -> list[ParamSpec]:
    """The node's own parameters (defaults from ``team``); also its ``--help``."""
    return [uav_id_spec(team), *uav_settable_specs(team), UAV_STATE_SOURCE_SPEC, CONTROL_RATE_SPEC,
            LATENCY_BUDGET_SPEC]


def container_specs(team: Team) -> list[ParamSpec]:
    """Every parameter of the nodes controller_container runs (the first of each name)."""
    return [*task_space_specs(team), *tension_specs(team), *anchor_reference_specs(team),
            *uav_controller_specs(team)]


def parameter_names() -> set[str]:
    """Every parameter a controller node declares (config_errors.project_parameter_names)."""
    from cable_transport.model import default_team

    from .common import TEAM_CONFIG_SPEC, diagnostics_spec
    from .ground_controller_node import ground_controller_specs

    team = default_team()
    specs = [*container_specs(team), *ground_controller_specs(None), TEAM_CONFIG_SPEC, diagnostics_spec()]
    return {s.name for s in specs} | {'queue_depth', 'use_sim_time'}
