"""Joystick mapping (pure): Joy axes/buttons -> 6-DoF velocity command, frame, dead-man and
internal-motion selection (paper 1, Sec. V and VI).

Default map (Xbox-like pad as the ROS ``joy`` node reports it; sticks are +1 when pushed up or
left, so "up" = +x forward, "left" = +y, REP-103)::

    input                        | translation mode (default)  | rotation mode (RB held)
    -----------------------------+-----------------------------+-------------------------
    left stick up/down  axis 1   | +x / -x   [v_scale[0] m/s]  | +pitch / -pitch (nose down = +)
    left stick left/right axis 0 | +y / -y   [v_scale[1] m/s]  | -roll / +roll (tilt left = -roll)
    right stick up/down axis 4   | +z / -z   [v_scale[2] m/s]  | +z / -z
    right stick left/right axis 3| +yaw / -yaw (CCW = +)       | +yaw / -yaw
    LB  button 4 (hold)          | dead-man: motion only while held
    RB  button 5 (hold)          | rotation mode (left stick -> roll/pitch)
    Back button 6 (press)        | toggle command frame WORLD <-> PAYLOAD
    A   button 0 (press)         | internal motion RIGID_WITH_PAYLOAD (paper 1 eq. (30))
    X   button 2 (press)         | SHRINK_BLOOM, alpha = +|alpha| (shrink toward e3, eq. (29))
    Y   button 3 (press)         | SHRINK_BLOOM, alpha = -|alpha| (bloom)
    B   button 1 (press)         | stop shrink/bloom (alpha = 0)
    Start button 7 (press)       | internal motion FIXED_WORLD
    D-pad up/down axis 7 (press) | |alpha| +/- alpha_step (clamped to [0, alpha_max])

Each stick value passes a dead band with rescaling, ``s = sign(x) (|x| - d) / (1 - d)`` for
``|x| > d`` (0 inside), so the output is continuous at the band edge and reaches 1 at full stick.

A Joy message is validated before it reaches the filter (:func:`validate_joy`): the axis and
button counts must match the mapping, axes must be finite with ``|x| <= 1 + axis_tolerance``,
buttons 0 or 1. A rejected message returns a reason and changes nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np
from numpy.typing import NDArray

from cable_transport.errors import ConfigError
from cable_transport.kinematics import InternalMotionMode  # 0 eq. (30), 1 eq. (29), 2 fixed
from cable_transport.teleop.filter import Frame

__all__ = ["InternalMotionMode", "JoyMapping", "JoyState", "JoyCommand", "initial_joy_state",
           "apply_deadband", "validate_joy", "map_joy"]

Array = NDArray[np.float64]


_INT_FIELDS = (
    "axis_x", "axis_y", "axis_z", "axis_yaw", "axis_roll", "axis_pitch", "axis_alpha",
    "button_deadman", "button_rotation_mode", "button_frame_toggle", "button_rigid",
    "button_stop", "button_shrink", "button_bloom", "button_fixed_world",
)


@dataclass(frozen=True)
class JoyMapping:
    """Joy -> command map (defaults: Xbox-like pad, see the module table).

    n_axes, n_buttons: exact counts a valid message has. Axis/button fields are indices; a
    negative index disables the input. sign_*: +1/-1 per command component. v_scale (6,):
    velocity at full stick [m/s] x3, [rad/s] x3. alpha_* [rad/s].
    """

    n_axes: int = 8
    n_buttons: int = 11
    axis_tolerance: float = 0.01
    deadband: float = 0.1
    axis_x: int = 1
    axis_y: int = 0
    axis_z: int = 4
    axis_yaw: int = 3
    axis_roll: int = 0  # rotation mode only
    axis_pitch: int = 1  # rotation mode only
    axis_alpha: int = 7  # d-pad vertical
    sign_x: float = 1.0
    sign_y: float = 1.0
    sign_z: float = 1.0
    sign_roll: float = -1.0
    sign_pitch: float = 1.0
    sign_yaw: float = 1.0
    button_deadman: int = 4
    button_rotation_mode: int = 5
    button_frame_toggle: int = 6
    button_rigid: int = 0
    button_stop: int = 1
    button_shrink: int = 2
    button_bloom: int = 3
    button_fixed_world: int = 7
    v_scale: Tuple[float, ...] = (0.5, 0.5, 0.5, 0.35, 0.35, 0.5)
    alpha_default: float = 0.1
    alpha_step: float = 0.02
    alpha_max: float = 0.5

    def __post_init__(self) -> None:
        for name in ("n_axes", "n_buttons"):
            val = getattr(self, name)
            if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < 1:
                raise ConfigError(name, f"must be an integer >= 1, got {val!r}")
        for name in _INT_FIELDS:
            val = getattr(self, name)
            if not isinstance(val, (int, np.integer)) or isinstance(val, bool):
                raise ConfigError(name, f"must be an integer index, got {val!r}")
            limit = self.n_axes if name.startswith("axis") else self.n_buttons
            if val >= limit:
                raise ConfigError(name, f"index {val} out of range (< {limit})")
        for name in ("sign_x", "sign_y", "sign_z", "sign_roll", "sign_pitch", "sign_yaw"):
            if getattr(self, name) not in (1.0, -1.0):
                raise ConfigError(name, f"must be +1 or -1, got {getattr(self, name)!r}")
        if not (0.0 <= self.deadband < 1.0):
            raise ConfigError("deadband", f"must be in [0, 1), got {self.deadband!r}")
        if not (math.isfinite(self.axis_tolerance) and 0.0 <= self.axis_tolerance <= 0.5):
            raise ConfigError("axis_tolerance", f"must be in [0, 0.5], got {self.axis_tolerance!r}")
        vs = np.asarray(self.v_scale, dtype=float).reshape(-1)
        if vs.size != 6 or not np.all(np.isfinite(vs)) or not np.all(vs >= 0.0):
            raise ConfigError("v_scale", f"expected 6 finite values >= 0, got {self.v_scale!r}")
        object.__setattr__(self, "v_scale", tuple(float(x) for x in vs))
        for name in ("alpha_default", "alpha_step", "alpha_max"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0.0):
                raise ConfigError(name, f"must be finite and >= 0, got {x!r}")
        if self.alpha_default > self.alpha_max:
            raise ConfigError("alpha_default", f"must be <= alpha_max ({self.alpha_max})")


@dataclass(frozen=True)
class JoyState:
    """Edge-detection memory and latched selections (frame, internal motion)."""

    frame: Frame = Frame.WORLD
    mode: InternalMotionMode = InternalMotionMode.RIGID_WITH_PAYLOAD
    alpha: float = 0.0  # signed rate in use [rad/s] (0 unless SHRINK_BLOOM)
    alpha_magnitude: float = 0.1  # |alpha| applied on the next shrink/bloom press [rad/s]
    prev_buttons: Tuple[int, ...] = ()
    prev_alpha_dir: int = 0


@dataclass(frozen=True)
class JoyCommand:
    """Result of mapping one valid Joy message.

    velocity (6,) [m/s, rad/s] in ``frame``; deadman: enable held; internal_motion_changed:
    mode or alpha changed with this message.
    """

    velocity: Array
    frame: Frame
    deadman: bool
    mode: InternalMotionMode
    alpha: float
    internal_motion_changed: bool


def initial_joy_state(mapping: JoyMapping) -> JoyState:
    return JoyState(alpha_magnitude=mapping.alpha_default)


def apply_deadband(x: float, d: float) -> float:
    """Dead band with rescaling: 0 for |x| <= d, sign(x)(|x| - d)/(1 - d) beyond, clipped to 1."""
    ax = min(abs(x), 1.0)
    if ax <= d:
        return 0.0
    return math.copysign((ax - d) / (1.0 - d), x)


def validate_joy(mapping: JoyMapping, axes: Sequence[float], buttons: Sequence[int]) -> Optional[str]:
    """None if the message is usable, else the reason it is rejected."""
    if len(axes) != mapping.n_axes:
        return f"expected {mapping.n_axes} axes, got {len(axes)}"
    if len(buttons) != mapping.n_buttons:
        return f"expected {mapping.n_buttons} buttons, got {len(buttons)}"
    for i, x in enumerate(axes):
        try:
            xf = float(x)
        except (TypeError, ValueError):
            return f"axis {i} is not a number"
        if not math.isfinite(xf):
            return f"axis {i} is not finite ({xf})"
        if abs(xf) > 1.0 + mapping.axis_tolerance:
            return f"axis {i} out of range: |{xf}| > 1 + {mapping.axis_tolerance}"
    for i, b in enumerate(buttons):
        if b not in (0, 1):
            return f"button {i} must be 0 or 1, got {b!r}"
    return None


def _axis(axes: Sequence[float], idx: int, d: float) -> float:
    return 0.0 if idx < 0 else apply_deadband(float(axes[idx]), d)


def _pressed(buttons: Sequence[int], prev: Tuple[int, ...], idx: int) -> bool:
    if idx < 0:
        return False
    was = prev[idx] if idx < len(prev) else 0
    return bool(buttons[idx]) and not was


def _held(buttons: Sequence[int], idx: int) -> bool:
    return idx >= 0 and bool(buttons[idx])


def map_joy(mapping: JoyMapping, state: JoyState, axes: Sequence[float],
            buttons: Sequence[int]) -> Tuple[JoyCommand, JoyState]:
    """Map one Joy message to a command and new state. The message is validated here too
    (:func:`validate_joy`): a malformed one (wrong sizes, NaN or out-of-range axes, buttons
    not 0/1) raises ValueError with the reason instead of producing NaN velocities."""
    reason = validate_joy(mapping, axes, buttons)
    if reason is not None:
        raise ValueError(f"Joy message rejected: {reason}")
    m, d = mapping, mapping.deadband
    vs = m.v_scale
    rot_mode = _held(buttons, m.button_rotation_mode)
    cmd = np.zeros(6)
    if rot_mode:
        cmd[3] = m.sign_roll * _axis(axes, m.axis_roll, d) * vs[3]
        cmd[4] = m.sign_pitch * _axis(axes, m.axis_pitch, d) * vs[4]
    else:
        cmd[0] = m.sign_x * _axis(axes, m.axis_x, d) * vs[0]
        cmd[1] = m.sign_y * _axis(axes, m.axis_y, d) * vs[1]
    cmd[2] = m.sign_z * _axis(axes, m.axis_z, d) * vs[2]
    cmd[5] = m.sign_yaw * _axis(axes, m.axis_yaw, d) * vs[5]

    prev = state.prev_buttons
    frame = state.frame
    if _pressed(buttons, prev, m.button_frame_toggle):
        frame = Frame.PAYLOAD if frame == Frame.WORLD else Frame.WORLD

    mode, alpha, mag = state.mode, state.alpha, state.alpha_magnitude
    # d-pad: edge-triggered magnitude change
    a_dir = 0
    if m.axis_alpha >= 0:
        x = float(axes[m.axis_alpha])
        a_dir = 1 if x > 0.5 else (-1 if x < -0.5 else 0)
    if a_dir != 0 and a_dir != state.prev_alpha_dir:
        mag = min(m.alpha_max, max(0.0, mag + a_dir * m.alpha_step))
        if mode == InternalMotionMode.SHRINK_BLOOM and alpha != 0.0:
            alpha = math.copysign(mag, alpha)
    if _pressed(buttons, prev, m.button_rigid):
        mode, alpha = InternalMotionMode.RIGID_WITH_PAYLOAD, 0.0
    elif _pressed(buttons, prev, m.button_fixed_world):
        mode, alpha = InternalMotionMode.FIXED_WORLD, 0.0
    elif _pressed(buttons, prev, m.button_shrink):
        mode, alpha = InternalMotionMode.SHRINK_BLOOM, mag
    elif _pressed(buttons, prev, m.button_bloom):
        mode, alpha = InternalMotionMode.SHRINK_BLOOM, -mag
    elif _pressed(buttons, prev, m.button_stop):
        if mode == InternalMotionMode.SHRINK_BLOOM:
            alpha = 0.0
    changed = mode != state.mode or alpha != state.alpha
    new_state = JoyState(frame=frame, mode=mode, alpha=alpha, alpha_magnitude=mag,
                         prev_buttons=tuple(int(b) for b in buttons), prev_alpha_dir=a_dir)
    out = JoyCommand(velocity=cmd, frame=frame, deadman=_held(buttons, m.button_deadman),
                     mode=mode, alpha=alpha, internal_motion_changed=changed)
    return out, new_state
