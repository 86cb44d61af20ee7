"""Parameter declarations of teleop_node (every one with a ParameterDescriptor) and their
translation into validated core objects (FilterParams, JoyMapping)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, List, Optional, Tuple

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from cable_transport_ros.cli import USE_SIM_TIME, ParamDoc
from cable_transport_ros.config_errors import undeclared_message, undeclared_overrides

from cable_transport.errors import ConfigError
from cable_transport.geometry import rpy_to_rot
from cable_transport.teleop.filter import GRID_DT_MIN, GRID_DT_MIN_WORKSPACE, FilterParams, Frame
from cable_transport.teleop.mapping import InternalMotionMode, JoyMapping

_LIMIT_RANGE = (1e-6, 100.0)

# name, default, description, (min, max) or None
_PARAMS: List[Tuple[str, Any, str, Optional[Tuple[float, float]]]] = [
    ("rate_hz", 100.0, "Reference publication rate [Hz] (timer on the node clock; sim time "
     "with use_sim_time)", (1.0, 1000.0)),
    ("control_rate_hz", 100.0, "The simulator's control rate [Hz] (sim_node's control_rate_hz): "
     "PayloadReference.tick = round(stamp * control_rate_hz), the simulator tick whose time "
     "the reference was computed at (with use_sim_time)", (1.0, 2000.0)),
    ("frame_id", "world", "header.frame_id of the published messages", None),
    ("initial_pose_from_state", True, "Initialise the reference at the payload pose of the "
     "first /sim/state (else from initial_position/initial_rpy)", None),
    ("initial_position", [0.0, 0.0, 0.0], "Initial reference position [m, world] (3)",
     (-1000.0, 1000.0)),
    ("initial_rpy", [0.0, 0.0, 0.0], "Initial reference roll, pitch, yaw [rad] (3)",
     (-math.pi, math.pi)),
    ("v_max", list(FilterParams().v_max), "Max reference velocity per axis x,y,z [m/s], "
     "roll,pitch,yaw [rad/s] (6, world)", _LIMIT_RANGE),
    ("a_max", list(FilterParams().a_max), "Max reference acceleration per axis [m/s^2, "
     "rad/s^2] (6)", _LIMIT_RANGE),
    ("j_max", list(FilterParams().j_max), "Max reference jerk per axis [m/s^3, rad/s^3] (6)",
     _LIMIT_RANGE),
    ("watchdog_timeout_s", 0.5, "No command for longer than this [s, node clock] -> "
     "decelerate to hold", (1e-3, 60.0)),
    ("grid_dt_s", 0.01, "Period of the filter's fixed internal grid [s] (commands act within it); "
     f">= {GRID_DT_MIN_WORKSPACE:g} s with workspace_enabled (a tick's cost grows as 1/grid_dt_s, "
     "as 1/grid_dt_s^2 with the box)", (GRID_DT_MIN, 1.0)),
    ("workspace_enabled", False, "Keep the reference position inside the workspace box", None),
    ("tilt_max_rad", 0.0, "Keep the reference's tilt (its z axis from the world's) within this [rad], "
     "braking the roll/pitch rates; 0 = no limit. Beyond the team's wrench-feasible tilt window "
     "no distribution within the tension bounds exists (teleop.yaml: 0.21 rad for the default team)",
     (0.0, 1.5)),
    ("workspace_min", [-5.0, -5.0, 0.2], "Workspace box lower corner [m, world] (3)",
     (-1000.0, 1000.0)),
    ("workspace_max", [5.0, 5.0, 5.0], "Workspace box upper corner [m, world] (3)",
     (-1000.0, 1000.0)),
    ("cmd_vel_frame", "world", "Frame of /teleop/cmd_vel: 'world' or 'payload'", None),
    ("internal_motion_mode", 0, "Initial internal motion: 0 RIGID_WITH_PAYLOAD (eq. 30), "
     "1 SHRINK_BLOOM (eq. 29), 2 FIXED_WORLD", (0, 2)),
    ("alpha", 0.0, "Initial signed shrink/bloom rate [rad/s] (>0 shrink, <0 bloom)", (-1.0, 1.0)),
    ("controllers_reference_timeout_s", 0.5, "The controllers' reference_timeout_s [s, sim] "
     "(controllers.yaml; 0 = never stale): a reference older than min(0.1 s, it) is braked to rest "
     "by them, so after a longer gap in this node's references (short of CPU, stopped) the "
     "reference resumes from where they hold it instead of jumping to where the filter got",
     (0.0, 60.0)),
]


@dataclass(frozen=True)
class TeleopConfig:
    rate_hz: float
    control_rate_hz: float
    frame_id: str
    initial_pose_from_state: bool
    initial_p_W: np.ndarray
    initial_R_WL: np.ndarray
    filter_params: FilterParams
    mapping: JoyMapping
    cmd_vel_frame: Frame
    internal_motion_mode: InternalMotionMode
    alpha: float
    controllers_reference_timeout_s: float = 0.5


def _descriptor(name: str, default: Any, description: str,
                rng: Optional[Tuple[float, float]]) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=description, read_only=True)
    if rng is not None:
        base = default[0] if isinstance(default, list) else default
        if isinstance(base, bool):
            pass
        elif isinstance(base, int):
            d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=0)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]),
                                                         to_value=float(rng[1]), step=0.0)]
    return d


def _mapping_params() -> List[Tuple[str, Any, str, Optional[Tuple[float, float]]]]:
    out = []
    for f in dataclasses.fields(JoyMapping):
        default = f.default
        if isinstance(default, tuple):
            default = list(default)
        if f.name.startswith(("axis_", "button_")) and f.name != "axis_tolerance":
            desc, rng = f"Joy index of {f.name[f.name.index('_') + 1:]} (-1 = unused)", (-1, 63)
        elif f.name.startswith("sign_"):
            desc, rng = f"Sign (+1/-1) of the {f.name[5:]} command", (-1.0, 1.0)
        elif f.name in ("n_axes", "n_buttons"):
            desc, rng = f"Exact {f.name[2:]} count of a valid Joy message", (1, 64)
        elif f.name == "v_scale":
            desc, rng = "Velocity at full stick x,y,z [m/s], roll,pitch,yaw [rad/s] (6)", (0.0, 100.0)
        else:
            desc, rng = f"Joy mapping {f.name} (see cable_transport.teleop.mapping)", (0.0, 1.0)
        out.append((f"joy.{f.name}", default, desc, rng))
    return out


# The other nodes of this package, whose parameters are declared in their modules: name,
# default, (min, max) or None, allowed strings. tests/node/test_param_registry.py checks this
# table against the nodes' declarations.
SMALL_NODE_PARAMS: dict = {
    "joy_player": [("script", "", None, ()), ("rate_hz", 50.0, (1.0, 1000.0), ()),
                   ("on_end", "exit", None, ("exit", "zero", "hold_last")), ("frame_id", "joy", None, ())],
    "teleop_keyboard": [("rate_hz", 50.0, (1.0, 500.0), ()), ("level", 0.8, (0.0, 1.0), ()),
                        ("step", 0.25, (0.01, 1.0), ()), ("hold_s", 0.6, (0.05, 5.0), ()),
                        ("tap_s", 0.15, (0.02, 2.0), ())],
    "joy_reader": [("device", "", None, ()), ("backend", "auto", None, ("auto", "evdev", "pygame")),
                   ("rate_hz", 50.0, (1.0, 1000.0), ())],
}


def parameter_names() -> set:
    """Every parameter a node of this package declares (config_errors.project_parameter_names)."""
    from teleop_node.plan_follower import PARAMS as FOLLOWER

    names = {p[0] for p in _PARAMS + _mapping_params()} | {p.name for p in FOLLOWER}
    return names | {p[0] for ps in SMALL_NODE_PARAMS.values() for p in ps} | {"use_sim_time"}


def help_docs() -> List[ParamDoc]:
    """Every parameter of teleop_node as ``--help`` lists it (no ROS needed)."""
    return [ParamDoc(name, default, desc, True, f"in [{rng[0]:g}, {rng[1]:g}]" if rng else "")
            for name, default, desc, rng in _PARAMS + _mapping_params()] + [USE_SIM_TIME]


def _check_range(name: str, value: Any, rng: Optional[Tuple[float, float]]) -> None:
    # rclpy enforces ranges of scalars only; check array elements here
    if rng is None or not isinstance(value, (list, tuple, np.ndarray)):
        return
    for x in value:
        if not (rng[0] <= float(x) <= rng[1]):
            raise ConfigError(name, f"element {x} outside [{rng[0]}, {rng[1]}]")


def declare_and_load(node: Node) -> TeleopConfig:
    """Declare every parameter of teleop_node and build the validated configuration."""
    values = {}
    for name, default, desc, rng in _PARAMS + _mapping_params():
        node.declare_parameter(name, default, _descriptor(name, default, desc, rng))
    # every parameter of teleop_node is declared above: an override of any other would be
    # ignored by rclpy, a typo (issue 14); a parameter declared later elsewhere would be refused
    errors = undeclared_overrides([node])
    if errors:
        raise ConfigError(*undeclared_message(errors))
    for name, default, desc, rng in _PARAMS + _mapping_params():
        values[name] = node.get_parameter(name).value
        _check_range(name, values[name], rng)
    if values["workspace_enabled"] and values["grid_dt_s"] < GRID_DT_MIN_WORKSPACE:
        raise ConfigError("grid_dt_s", f"must be >= {GRID_DT_MIN_WORKSPACE:g} s with workspace_enabled "
                          f"(the box's stop check costs O(1/grid_dt_s^2) per tick), got {values['grid_dt_s']}")
    fp = FilterParams(
        v_max=tuple(values["v_max"]), a_max=tuple(values["a_max"]), j_max=tuple(values["j_max"]),
        watchdog_timeout=values["watchdog_timeout_s"], grid_dt=values["grid_dt_s"],
        workspace_min=tuple(values["workspace_min"]) if values["workspace_enabled"] else None,
        workspace_max=tuple(values["workspace_max"]) if values["workspace_enabled"] else None,
        tilt_max=values["tilt_max_rad"] or None)
    kw = {f.name: values[f"joy.{f.name}"] for f in dataclasses.fields(JoyMapping)}
    kw["v_scale"] = tuple(kw["v_scale"])
    try:
        mapping = JoyMapping(**kw)
    except ConfigError as err:  # JoyMapping names its field (v_scale): name the parameter
        known = err.field.split("[")[0].split(".")[0] in kw
        raise ConfigError(f"joy.{err.field}" if known else "joy", err.message if known else str(err)) from None
    frames = {"world": Frame.WORLD, "payload": Frame.PAYLOAD}
    if values["cmd_vel_frame"] not in frames:
        raise ConfigError("cmd_vel_frame", f"must be 'world' or 'payload', got {values['cmd_vel_frame']!r}")
    for name in ("initial_position", "initial_rpy"):
        if len(values[name]) != 3:
            raise ConfigError(name, f"expected 3 values, got {len(values[name])}")
    return TeleopConfig(
        rate_hz=float(values["rate_hz"]), control_rate_hz=float(values["control_rate_hz"]),
        frame_id=str(values["frame_id"]),
        initial_pose_from_state=bool(values["initial_pose_from_state"]),
        initial_p_W=np.asarray(values["initial_position"], dtype=float),
        initial_R_WL=rpy_to_rot(np.asarray(values["initial_rpy"], dtype=float)),
        filter_params=fp, mapping=mapping, cmd_vel_frame=frames[values["cmd_vel_frame"]],
        internal_motion_mode=InternalMotionMode(values["internal_motion_mode"]),
        alpha=float(values["alpha"]),
        controllers_reference_timeout_s=float(values["controllers_reference_timeout_s"]))
