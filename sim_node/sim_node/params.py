"""Parameters of sim_node (every one declared with a ParameterDescriptor) and their
translation into the core's Team and SimConfig (docs/GRAPH_CONTRACT.md, "Parameters")."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from cable_transport_ros.cli import ParamDoc
from cable_transport_ros.config_errors import undeclared_message, undeclared_overrides

from cable_transport.errors import ConfigError
from cable_transport.model import Team, default_team, load_team
from cable_transport.sim import SimConfig, UavInputs, check_dt, sim_config_from_dict

MODES = ('lockstep', 'realtime')
# physics_rate_hz's range starts at 1 / sim.attitude_dt_max of the default gains (0.025 s);
# declare_parameters then checks the team's own bound with sim.check_dt (dt strictly below it,
# so 40 Hz itself is rejected there), naming physics_rate_hz
PHYSICS_RATE_MIN_HZ = 40.0

# name, default, description, (min, max) or None, read_only
PARAMS: list[tuple[str, Any, str, tuple[float, float] | None, bool]] = [
    ('team_config', '', 'Path of the team YAML ("" = packaged default team)', None, True),
    ('mode', 'lockstep', "'lockstep' (advance when every UAV command of the tick arrived) or "
     "'realtime' (wall timer at the control rate, latest commands)", None, True),
    ('control_rate_hz', 100.0, 'Control (tick) rate [Hz]; /clock and states every tick',
     (1.0, 2000.0), True),
    ('physics_rate_hz', 1000.0, 'Physics rate [Hz]; must be an integer multiple of '
     'control_rate_hz (physics_steps_per_tick) and above the stability bound of the onboard '
     'attitude loop, 1/sim.attitude_dt_max (40 Hz for the default gains; checked with the team)',
     (PHYSICS_RATE_MIN_HZ, 100000.0), True),
    ('duration_s', 0.0, 'Stop after this sim time [s] (final diagnostics, exit 0); 0 = forever',
     (0.0, 1e7), False),
    ('lockstep_timeout_s', 0.5, 'Lockstep: advance with the last commands after this wall '
     'time [s] without all commands of the tick (counted)', (1e-3, 600.0), False),
    ('command_timeout_s', 0.1, 'A UAV without a new command for this sim time [s] brakes to '
     'rest at 0.5 m/s^2 and holds the point reached (its failsafe)',
     (0.0, 600.0), False),
    ('hold', False, 'Lockstep: while true no tick advances (no timeout is counted; the tick '
     'whose commands all arrived meanwhile advances on release). ct_demo holds the simulator '
     'while it restarts a recorder that died, so no tick goes unrecorded', None, False),
    ('noise.position', 0.0, 'Measurement noise sigma of positions [m] (/sim/state)', (0.0, 10.0), True),
    ('noise.velocity', 0.0, 'Measurement noise sigma of velocities [m/s]', (0.0, 10.0), True),
    ('noise.attitude', 0.0, 'Measurement noise sigma of attitudes [rad]', (0.0, 3.0), True),
    ('noise.rate', 0.0, 'Measurement noise sigma of angular rates [rad/s]', (0.0, 10.0), True),
    ('seed', 0, 'Seed of the measurement-noise generator (numpy default_rng)', (0, 2**31 - 1), True),
    ('wind', [0.0, 0.0, 0.0], 'Wind velocity [m/s, world] (3)', (-100.0, 100.0), True),
    ('startup_timeout_s', 10.0, 'Lockstep: publish tick 0 once /sim/state has a subscriber and '
     'every /uav{i}/command a publisher, or after this wall time [s]', (0.0, 3600.0), True),
    ('clock_period_s', 0.0, 'Publish /clock at most every this sim time [s]; 0 = every tick. '
     'Only nodes with sim-time timers (teleop, joy_player) need it: fewer deliveries per tick',
     (0.0, 10.0), False),
    ('queue_depth', 1000, 'History depth of the command subscriptions: sized, as the '
     "controllers' (cable_transport_ros.qos), for another publisher's flood while the node is "
     'behind (1 = newest only: a late command is replaced, not queued; ct_demo uses 1 in '
     'real-time runs)', (1, 1000), True),
    ('marker_rate_hz', 10.0, 'Rate of /sim/markers [Hz, sim time]; 0 = off', (0.0, 1000.0), False),
    ('restitution', 0.0, 'Restitution of the slack-to-taut cable jerk [-]', (0.0, 1.0), True),
    ('ground_lockstep', False, 'Lockstep: every tick also waits for a /ground{j}/command with its '
     'tick from every ground robot (the hetero scenarios; off: the latest ground command is '
     'applied, at any rate)', None, True),
    ('disturbance_force', [0.0, 0.0, 0.0], 'Disturbance force on the payload CoM [N, world] (3), '
     'applied during disturbance_window_s', (-1e4, 1e4), True),
    ('disturbance_window_s', [0.0, 0.0], 'Sim-time window [start, end] [s] of disturbance_force',
     (0.0, 1e7), True),
    ('thrust_loss_uav', -1, 'Fault injection: this UAV produces 0 N of thrust during '
     'thrust_loss_window_s (its onboard attitude loop keeps running: a loss of collective thrust '
     'only; /sim/applied_commands still shows what it was commanded); -1 = off', (-1, 1023), True),
    ('thrust_loss_window_s', [0.0, 0.0], 'Sim-time window [start, end) [s] of thrust_loss_uav, '
     'applied per tick (a tick starting inside it is cut)', (0.0, 1e7), True),
]


HELP_SUMMARY = (
    'The multibody simulator (payload, quadrotors with their onboard attitude loop, cables, '
    'ground robots) as a ROS 2 node: owns /clock and publishes /sim/state (noisy), '
    '/sim/state_true, /sim/applied_commands, /sim/markers and /sim/diagnostics; takes '
    '/uav{i}/command and /ground{j}/command (docs/GRAPH_CONTRACT.md).')
HELP_NOTES = (
    'Lockstep (the default): tick 0 goes out once /sim/state has a subscriber and every '
    '/uav{i}/command a publisher, or after startup_timeout_s; every tick then waits for the '
    'commands of all UAVs, at most lockstep_timeout_s of wall time. Started alone it therefore '
    'waits, and says so: run the controllers too (ct_demo runs the whole graph).',
    'Other nodes follow its time with -p use_sim_time:=true.')
HELP_EXAMPLE = 'sim_node --ros-args --params-file ros_ws/config/sim.yaml -p duration_s:=10.0'


STARTUP_SUBSCRIBERS = ParamDoc(
    'startup_subscribers', [], 'Topics that must each have a subscriber (TOPIC) or N of them '
    '(TOPIC:N) before tick 0, in either mode, at most startup_timeout_s (ct_demo: '
    '/sim/state_true for the recorder, /sim/state:2 for the task-space controller and the '
    'anchor-reference node, so every node gets tick 0)', True)


def parameter_names() -> set[str]:
    """Every parameter sim_node declares (config_errors.project_parameter_names)."""
    return {p[0] for p in PARAMS} | {STARTUP_SUBSCRIBERS.name, 'use_sim_time'}


def help_docs() -> list[ParamDoc]:
    """Every parameter as ``--help`` shows it (from PARAMS: no ROS needed)."""
    return [ParamDoc(name, default, desc, ro, f'in [{rng[0]:g}, {rng[1]:g}]' if rng else '')
            for name, default, desc, rng, ro in PARAMS] + [STARTUP_SUBSCRIBERS]


def descriptor(name: str, default: Any, description: str, rng: tuple[float, float] | None,
               read_only: bool) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=description, read_only=read_only)
    base = default[0] if isinstance(default, list) else default
    if rng is not None and not isinstance(base, (bool, str)):
        if isinstance(base, int):
            d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]),
                                                         to_value=float(rng[1]), step=0.0)]
    return d


@dataclass(frozen=True)
class SimNodeConfig:
    team: Team
    sim: SimConfig
    mode: str
    control_period_s: float
    steps_per_tick: int
    seed: int
    ground_lockstep: bool = False
    disturbed: SimConfig | None = None  # sim with the disturbance force, None = no disturbance
    disturbance_window_s: tuple[float, float] = (0.0, 0.0)
    startup_subscribers: tuple[str, ...] = ()
    thrust_loss_uav: int = -1  # -1 = no thrust loss
    thrust_loss_window_s: tuple[float, float] = (0.0, 0.0)

    def sim_at(self, t: float) -> SimConfig:
        """The SimConfig of the tick starting at sim time t [s] (disturbance window)."""
        lo, hi = self.disturbance_window_s
        return self.disturbed if self.disturbed is not None and lo <= t + 1e-9 < hi else self.sim

    def thrust_cut_at(self, t: float) -> int:
        """The UAV whose thrust is cut in the tick starting at sim time t [s], or -1."""
        lo, hi = self.thrust_loss_window_s
        return self.thrust_loss_uav if self.thrust_loss_uav >= 0 and lo <= t + 1e-9 < hi else -1

    def inputs_at(self, t: float, inputs: UavInputs) -> UavInputs:
        """``inputs`` of the tick starting at t [s] with the thrust-loss fault applied."""
        i = self.thrust_cut_at(t)
        if i < 0:
            return inputs
        thrust = np.array(inputs.thrust, dtype=float)
        thrust[i] = 0.0
        return replace(inputs, thrust=thrust)


def _check_elements(name: str, values: Any, rng: tuple[float, float]) -> None:
    """rclpy checks the range of scalars only: every element of an array parameter must be
    finite and inside it (ConfigError naming the parameter, not the core field it feeds)."""
    for x in values or []:
        if not (math.isfinite(float(x)) and rng[0] <= float(x) <= rng[1]):
            raise ConfigError(name, f'element {x} is not a finite value in [{rng[0]:g}, {rng[1]:g}]')


def declare_parameters(node: Node) -> SimNodeConfig:
    """Declare every parameter and build the validated configuration (ConfigError names
    the bad parameter)."""
    for name, default, desc, rng, ro in PARAMS:
        node.declare_parameter(name, default, descriptor(name, default, desc, rng, ro))
    node.declare_parameter(STARTUP_SUBSCRIBERS.name, Parameter.Type.STRING_ARRAY,
                           ParameterDescriptor(name=STARTUP_SUBSCRIBERS.name, read_only=True,
                                               description=STARTUP_SUBSCRIBERS.description))
    # every parameter of sim_node is declared above: an override of any other would be ignored
    # by rclpy, a typo (issue 14); a parameter declared later elsewhere would be refused here
    errors = undeclared_overrides([node])
    if errors:
        raise ConfigError(*undeclared_message(errors))
    get = lambda n: node.get_parameter(n).value  # noqa: E731
    for name, default, _, rng, _ in PARAMS:
        if isinstance(default, list) and rng is not None:
            _check_elements(name, get(name), rng)
    try:
        observers = tuple(t for t in (get(STARTUP_SUBSCRIBERS.name) or []) if t)
        for entry in observers:
            if not entry.partition(':')[2].isdigit() and ':' in entry:
                raise ConfigError(STARTUP_SUBSCRIBERS.name, f'{entry!r}: want TOPIC or TOPIC:N')
    except ParameterUninitializedException:
        observers = ()
    mode = get('mode')
    if mode not in MODES:
        raise ConfigError('mode', f"must be one of {MODES}, got {mode!r}")
    control, physics = float(get('control_rate_hz')), float(get('physics_rate_hz'))
    steps = int(round(physics / control))
    if steps < 1 or abs(steps * control - physics) > 1e-6 * physics:
        raise ConfigError('physics_rate_hz', f'{physics} Hz is not an integer multiple of '
                          f'control_rate_hz {control} Hz')
    path = get('team_config')
    team = load_team(path) if path else default_team()
    wind = np.array(get('wind'), dtype=float)
    if wind.shape != (3,):
        raise ConfigError('wind', f'expected 3 values, got {wind.shape}')
    sim = sim_config_from_dict({
        'dt': 1.0 / physics, 'restitution': float(get('restitution')), 'wind_W': wind,
        'sigma_position': float(get('noise.position')),
        'sigma_velocity': float(get('noise.velocity')),
        'sigma_attitude': float(get('noise.attitude')), 'sigma_rate': float(get('noise.rate')),
    })
    try:
        check_dt(team, sim)
    except ConfigError as err:
        raise ConfigError('physics_rate_hz', f'{physics} Hz is too slow for this team: {err}') from None
    force = np.array(get('disturbance_force'), dtype=float)
    window = np.array(get('disturbance_window_s'), dtype=float)
    if force.shape != (3,):
        raise ConfigError('disturbance_force', f'expected 3 values, got {force.shape}')
    if window.shape != (2,) or window[0] > window[1]:
        raise ConfigError('disturbance_window_s', f'expected [start, end] with start <= end, got {window.tolist()}')
    loss_uav = int(get('thrust_loss_uav'))
    loss = np.array(get('thrust_loss_window_s'), dtype=float)
    if loss_uav >= team.m:
        raise ConfigError('thrust_loss_uav', f'{loss_uav} is not a UAV of this team (0..{team.m - 1}, or -1 = off)')
    if loss.shape != (2,) or not np.all(np.isfinite(loss)) or loss[0] > loss[1] \
            or (loss_uav >= 0 and not loss[0] < loss[1]):
        raise ConfigError('thrust_loss_window_s', f'expected [start, end] with start < end (start <= end '
                          f'when thrust_loss_uav is -1), got {loss.tolist()}')
    return SimNodeConfig(team=team, sim=sim, mode=mode, control_period_s=steps / physics,
                         thrust_loss_uav=loss_uav, thrust_loss_window_s=(float(loss[0]), float(loss[1])),
                         steps_per_tick=steps, seed=int(get('seed')), startup_subscribers=observers,
                         ground_lockstep=bool(get('ground_lockstep')) and len(team.ground) > 0,
                         disturbed=replace(sim, force_payload_W=force) if np.any(force != 0.0) else None,
                         disturbance_window_s=(float(window[0]), float(window[1])))
