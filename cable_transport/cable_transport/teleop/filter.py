"""Jerk-limited reference filter for teleoperation (paper 1, Sec. VI-B).

A pilot commands payload velocities with a joystick; "these commands are filtered to provide
the signals x_nu,d, xdot_d, xddot_d" (paper 1, Sec. VI-B). This module is that filter: a pure
function ``step(params, state, cmd, dt) -> state`` with no hidden state and no clock.

Design
------
Each of the six twist components ``xdot = [pdot_W (3), omega_W (3)]`` (world frame, paper 1
Sec. III) is a third-order chain ``jerk -> acceleration -> velocity`` whose velocity tracks the
(clipped) command. The filter runs on a fixed internal time grid of period ``grid_dt`` (the
braking look-ahead below is exact only for a fixed step; a caller's irregular ticks would break
the no-overshoot guarantee); ``step`` evaluates the exact piecewise-cubic trajectory at the
requested time, so the output does not depend on how time is split into calls. Per grid step the
jerk is constant, so the integration is exact::

    a' = a + j dt,   v' = v + a dt + j dt^2 / 2,   p' = p + v dt + a dt^2 / 2 + j dt^3 / 6.

The jerk is chosen by a one-step look-ahead on the *stopping velocity*
``v_stop(v, a) = v + B(a)``: the velocity reached if the acceleration is brought to zero as fast
as the jerk limit allows (full ``J`` steps, then one partial step; ``B`` is the exact discrete
velocity gained, piecewise linear in ``a``). The jerk ``j`` in ``[-J, J]`` (restricted so that
``|a'| <= A``) is the one that moves ``v_stop(v', a')`` as close to the command as possible
without crossing it (exact root of a monotone piecewise-linear function). Consequences, which the
unit tests check:

- ``|j| <= J``, ``|a| <= A``, ``|v| <= V`` at every tick (exactly, up to rounding), hence
  ``|a' - a| <= J dt``: the acceleration is continuous;
- after a step of the command from rest the velocity converges to it without overshoot (once
  ``v_stop`` reaches the command the filter follows the braking profile, whose ``v_stop`` is
  invariant);
- the settling is time-optimal up to one tick (bang-bang in the jerk).

Translational commands can be given in the world or the payload frame (rotated by ``R_WL``);
the linear and the angular parts are scaled uniformly (direction preserved) to the per-axis
velocity limits, raising ``saturated``. The orientation is integrated on SO(3),
``R <- exp([omega_mean dt]x) R`` with the exact mean angular velocity over the tick, and
re-orthonormalised each tick (never by adding angles).

Workspace box (optional, position only): per world axis, the candidate next state is accepted
only if the jerk-limited stop from it (the same tracker with command 0, which is deterministic,
so a stop started later continues the same trajectory) ends inside the box; otherwise that axis
is commanded to 0 in this tick. By induction the reference never leaves the box and never exceeds
the acceleration/jerk limits: it brakes at the last possible tick and stops at (or just before)
the wall, then may slide along it. If the reference starts outside the box, motion further out is
refused and motion inward is allowed.

Safety: with the dead-man released, or no command for longer than ``watchdog_timeout`` (sim
time), the command is taken as zero: the reference decelerates along the same jerk-limited
profile and holds.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np
from numpy.typing import NDArray

from cable_transport.errors import ConfigError
from cable_transport.geometry import orthonormalize, so3_exp
from cable_transport.teleop.tilt import stop_tilt_bound, tilt

Array = NDArray[np.float64]

_ZERO_TOL = 1e-12  # |v|, |a| below this snap to exactly zero (hold)
# Lower bounds of grid_dt [s]. The cost of one step() grows as 1/grid_dt (grid points per call)
# and, with the workspace box, as 1/grid_dt^2 (each point simulates the stop tick by tick):
# measured per 10 ms call, unloaded machine, from issue 16: box on 0.4 ms at 0.01 s, 42 ms at
# 1e-3 and 7.2 s at 1e-4; box off 1.5 ms at 1e-3, 14 ms at 1e-4 (shared machine).
GRID_DT_MIN = 1e-3
GRID_DT_MIN_WORKSPACE = 5e-3
ROTATION_TOL = 1e-6  # max |R^T R - I| accepted by initial_state (then re-orthonormalised)
_STAMP_SLACK = 1e-9  # [s] a command stamped up to this much after the step's end is current


class Frame(enum.IntEnum):
    """Frame a velocity command is expressed in."""

    WORLD = 0
    PAYLOAD = 1


def _vec(name: str, value, n: int, positive: bool) -> Tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, f"not a numeric vector: {value!r}") from exc
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise ConfigError(name, f"expected {n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(name, f"values must be finite, got {arr.tolist()}")
    if positive and not np.all(arr > 0.0):
        raise ConfigError(name, f"values must be > 0, got {arr.tolist()}")
    return tuple(float(x) for x in arr)


def _pos(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, f"not a number: {value!r}") from exc
    if not math.isfinite(x) or x <= 0.0:
        raise ConfigError(name, f"must be finite and > 0, got {value!r}")
    return x


@dataclass(frozen=True)
class FilterParams:
    """Limits of the teleoperation filter, per twist axis ``[x, y, z, roll, pitch, yaw]`` (world).

    v_max: [m/s] x3, [rad/s] x3; a_max: [m/s^2] x3, [rad/s^2] x3; j_max: [m/s^3] x3,
    [rad/s^3] x3. A scalar is broadcast to the six axes. watchdog_timeout [s] (sim time).
    workspace_min/max: (3,) [m, world] or both None (no box). grid_dt [s]: period of the
    filter's fixed internal time grid (jerk constant per grid step; commands take effect at the
    next grid point, i.e. within grid_dt); >= GRID_DT_MIN (1 ms), >= GRID_DT_MIN_WORKSPACE
    (5 ms) with the box, whose exact stop check costs O(1/grid_dt^2) per call.
    tilt_max [rad] or None (no limit): the reference's tilt (angle between its z axis and the
    world's) stays within it, the roll/pitch rates braking (jerk-limited) so that their stop
    ends inside; a pilot who asks for more is held at the limit (``at_tilt_limit``). Beyond
    the team's wrench-feasible tilt window no tension distribution within the bounds exists:
    the fault suite's over-tilt trial lost 3-6 cables and did not recover without it.
    """

    v_max: Tuple[float, ...] = (0.5, 0.5, 0.5, 0.35, 0.35, 0.5)
    a_max: Tuple[float, ...] = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5)
    j_max: Tuple[float, ...] = (2.0, 2.0, 2.0, 2.0, 2.0, 2.0)
    watchdog_timeout: float = 0.5
    workspace_min: Optional[Tuple[float, ...]] = None
    workspace_max: Optional[Tuple[float, ...]] = None
    grid_dt: float = 0.01
    tilt_max: Optional[float] = None

    def __post_init__(self) -> None:
        for name in ("v_max", "a_max", "j_max"):
            object.__setattr__(self, name, _vec(name, getattr(self, name), 6, positive=True))
        object.__setattr__(self, "watchdog_timeout", _pos("watchdog_timeout", self.watchdog_timeout))
        object.__setattr__(self, "grid_dt", _pos("grid_dt", self.grid_dt))
        if self.tilt_max is not None:
            tm = _pos("tilt_max", self.tilt_max)
            if tm >= math.pi / 2:
                raise ConfigError("tilt_max", f"must be < pi/2 rad, got {tm}")
            object.__setattr__(self, "tilt_max", tm)
        lo, hi = self.workspace_min, self.workspace_max
        if (lo is None) != (hi is None):
            raise ConfigError("workspace_min" if lo is None else "workspace_max",
                              "workspace_min and workspace_max must be given together")
        if lo is not None:
            lo_t = _vec("workspace_min", lo, 3, positive=False)
            hi_t = _vec("workspace_max", hi, 3, positive=False)
            if not all(h > l for l, h in zip(lo_t, hi_t)):
                raise ConfigError("workspace_max", f"must be > workspace_min per axis: {lo_t} vs {hi_t}")
            object.__setattr__(self, "workspace_min", lo_t)
            object.__setattr__(self, "workspace_max", hi_t)
        g_min = GRID_DT_MIN_WORKSPACE if lo is not None else GRID_DT_MIN
        if self.grid_dt < g_min:
            raise ConfigError("grid_dt", f"must be >= {g_min} s{' with the workspace box' if lo is not None else ''}"
                                         f" (cost per call grows as 1/grid_dt"
                                         f"{'^2' if lo is not None else ''}), got {self.grid_dt}")

    @property
    def has_workspace(self) -> bool:
        return self.workspace_min is not None


@dataclass(frozen=True)
class VelocityCommand:
    """One pilot command.

    velocity: (6,) ``[v (3) [m/s], omega (3) [rad/s]]`` in ``frame``, finite; deadman: pilot
    holds the enable button (a bool: "False" or NaN are refused, not read as held); stamp:
    finite sim time [s] the command was received (for the watchdog; a command stamped after
    the end of the step it is used in is treated as stale by :func:`step`, so a future stamp
    cannot disable the watchdog). A bad field raises ConfigError naming it.
    """

    velocity: Array
    frame: Frame
    deadman: bool
    stamp: float

    def __post_init__(self) -> None:
        try:
            v = np.array(self.velocity, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError("velocity", f"not a numeric vector: {self.velocity!r}") from None
        if v.shape != (6,):
            raise ConfigError("velocity", f"expected 6 values, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise ConfigError("velocity", f"values must be finite, got {v.tolist()}")
        v.setflags(write=False)
        object.__setattr__(self, "velocity", v)
        try:
            object.__setattr__(self, "frame", Frame(self.frame))
        except ValueError:
            raise ConfigError("frame", f"unknown frame {self.frame!r}") from None
        if not isinstance(self.deadman, (bool, np.bool_)):
            raise ConfigError("deadman", f"must be a bool, got {self.deadman!r}")
        object.__setattr__(self, "deadman", bool(self.deadman))
        if isinstance(self.stamp, (bool, np.bool_)) or not isinstance(self.stamp, (int, float, np.number)):
            raise ConfigError("stamp", f"must be a number [s], got {self.stamp!r}")
        if not math.isfinite(float(self.stamp)):
            raise ConfigError("stamp", f"must be finite, got {self.stamp!r}")
        object.__setattr__(self, "stamp", float(self.stamp))


@dataclass(frozen=True)
class FilterStatus:
    """Flags of the last tick."""

    deadman_ok: bool = False
    watchdog_tripped: bool = True
    saturated: bool = False
    at_workspace_limit: bool = False
    at_tilt_limit: bool = False
    holding: bool = True  # velocity and acceleration exactly zero


def _frozen(a, shape) -> Array:
    arr = np.array(a, dtype=float).reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class GridPoint:
    """The filter on its fixed time grid: state at grid point k and the segment to k + 1.

    k: grid index (time t0 + k grid_dt); p_W (3,), R_WL (3, 3), v (6,), a (6,) at the point;
    j (6,): jerk over [k, k + 1]; p1, R1, v1, a1: values at k + 1 (exact, zero-snapped).
    """

    k: int
    p_W: Array
    R_WL: Array
    v: Array
    a: Array
    j: Array
    p1: Array
    R1: Array
    v1: Array
    a1: Array

    def __post_init__(self) -> None:
        for name, shape in (("p_W", (3,)), ("R_WL", (3, 3)), ("v", (6,)), ("a", (6,)),
                            ("j", (6,)), ("p1", (3,)), ("R1", (3, 3)), ("v1", (6,)), ("a1", (6,))):
            object.__setattr__(self, name, _frozen(getattr(self, name), shape))


@dataclass(frozen=True)
class FilterState:
    """Reference state (all world frame) at sim time t, plus the internal grid segment.

    t [s]; p_W (3,) [m]; R_WL (3, 3); v (6,) = [pdot_W [m/s], omega_W [rad/s]];
    a (6,) = [pddot_W [m/s^2], omegadot_W [rad/s^2]]; t0: time of grid point 0 [s];
    grid: active segment (t0 + grid.k grid_dt <= t); tick: number of step() calls.
    Arrays are read-only.
    """

    t: float
    p_W: Array
    R_WL: Array
    v: Array
    a: Array
    t0: float
    grid: GridPoint
    tick: int = 0
    status: FilterStatus = FilterStatus()

    def __post_init__(self) -> None:
        object.__setattr__(self, "p_W", _frozen(self.p_W, (3,)))
        object.__setattr__(self, "R_WL", _frozen(self.R_WL, (3, 3)))
        object.__setattr__(self, "v", _frozen(self.v, (6,)))
        object.__setattr__(self, "a", _frozen(self.a, (6,)))


def initial_state(t: float, p_W: Array, R_WL: Array) -> FilterState:
    """Reference at rest at pose (p_W (3,), R_WL (3, 3)) at sim time t [s] (grid starts at t).

    R_WL must be a proper rotation to ROTATION_TOL (round-off is then removed); a zero matrix,
    5 I or a reflection raise ConfigError("R_WL") instead of becoming the identity."""
    try:
        p = np.asarray(p_W, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ConfigError("p_W", f"expected 3 numbers, got {p_W!r}") from None
    try:
        R = np.asarray(R_WL, dtype=float).reshape(3, 3)
    except (TypeError, ValueError):
        raise ConfigError("R_WL", f"expected a 3x3 matrix, got {R_WL!r}") from None
    if not math.isfinite(float(t)):
        raise ConfigError("t", f"must be finite, got {t!r}")
    if not np.all(np.isfinite(p)):
        raise ConfigError("p_W", f"must be finite, got {p.tolist()}")
    if not np.all(np.isfinite(R)):
        raise ConfigError("R_WL", "must be finite")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > ROTATION_TOL or np.linalg.det(R) < 0.0:
        raise ConfigError("R_WL", f"not a rotation matrix (max |R^T R - I| = {err:.3g}, "
                                  f"det = {np.linalg.det(R):.3g})")
    R = orthonormalize(R)
    z = np.zeros(6)
    g = GridPoint(k=0, p_W=p, R_WL=R, v=z, a=z, j=z, p1=p, R1=R, v1=z, a1=z)
    return FilterState(t=float(t), p_W=p, R_WL=R, v=z, a=z, t0=float(t), grid=g)


def resume_state(t: float, p_W: Array, R_WL: Array, v: Array, a: Array, grid_dt: float) -> FilterState:
    """The filter at sim time t [s] in motion: pose (p_W (3,), R_WL (3, 3)), twist v (6,) and
    acceleration a (6,) (world frame, as FilterState), its grid restarted at t with a
    zero-jerk first segment, so that the state at t is exactly the given one and the segment
    continues it (the pilot's command acts from the next grid point, within the filter's
    limits from there). teleop_node resumes so from where the controllers hold its reference
    after a gap in its output (cable_transport.control.reference_hold).

    Raises ConfigError naming the argument for a non-finite value or a non-rotation."""
    base = initial_state(t, p_W, R_WL)
    rates = {}
    for name, value in (("v", v), ("a", a)):
        try:
            arr = np.asarray(value, dtype=float).reshape(6)
        except (TypeError, ValueError):
            raise ConfigError(name, f"expected 6 numbers, got {value!r}") from None
        if not np.all(np.isfinite(arr)):
            raise ConfigError(name, f"must be finite, got {arr.tolist()}")
        rates[name] = arr
    v6, a6 = rates["v"], rates["a"]
    h = float(grid_dt)
    p, R = base.p_W, base.R_WL
    p1 = p + v6[:3] * h + 0.5 * a6[:3] * h * h
    R1 = _renormalize(_rotation_at(R, v6[3:], a6[3:], np.zeros(3), h))
    g = GridPoint(k=0, p_W=p, R_WL=R, v=v6, a=a6, j=np.zeros(6), p1=p1, R1=R1, v1=v6 + a6 * h, a1=a6)
    return FilterState(t=float(t), p_W=p, R_WL=R, v=v6, a=a6, t0=float(t), grid=g)


# --------------------------------------------------------------------------------------------
# scalar jerk-limited velocity tracker
# --------------------------------------------------------------------------------------------

def brake_gain(a: float, J: float, dt: float) -> float:
    """Velocity gained while bringing acceleration a to zero at jerk J (discrete, exact).

    Full steps of jerk -sign(a) J, then one partial step landing on a = 0. Piecewise linear,
    odd and increasing in a; for n = floor(|a| / (J dt)), r = |a| - n J dt:
    B = n |a| dt - J dt^2 n^2 / 2 + r dt / 2 (signed like a).
    """
    ax = abs(a)
    step = J * dt
    n = math.floor(ax / step)
    r = max(0.0, ax - n * step)
    g = n * ax * dt - 0.5 * J * dt * dt * n * n + 0.5 * r * dt
    return g if a >= 0.0 else -g


def select_jerk(v: float, a: float, vc: float, A: float, J: float, dt: float) -> float:
    """Jerk [unit/s^3] for one tick of the tracker of velocity command vc (see module doc)."""
    jl = max(-J, (-A - a) / dt)
    jh = min(J, (A - a) / dt)
    if jl > jh:  # |a| > A only by rounding: move back toward the band
        jl = jh = min(J, max(-J, (math.copysign(A, a) - a) / dt))

    def f(j: float) -> float:
        return v + a * dt + 0.5 * j * dt * dt + brake_gain(a + j * dt, J, dt) - vc

    fh = f(jh)
    if fh <= 0.0:
        return jh
    fl = f(jl)
    if fl >= 0.0:
        return jl
    # root of a monotone piecewise-linear function: breakpoints where a + j dt = k J dt
    pts = [jl]
    k0 = math.ceil((a + jl * dt) / (J * dt))
    k1 = math.floor((a + jh * dt) / (J * dt))
    for k in range(k0, k1 + 1):
        jk = (k * J * dt - a) / dt
        if jl < jk < jh:
            pts.append(jk)
    pts.append(jh)
    lo, flo = pts[0], fl
    for hi in pts[1:]:
        fhi = fh if hi == jh else f(hi)
        if fhi >= 0.0:
            if fhi == flo:
                return hi
            return lo + (hi - lo) * (-flo) / (fhi - flo)
        lo, flo = hi, fhi
    return jh  # unreachable (f(jh) > 0)


def _axis_step(p: float, v: float, a: float, vc: float, A: float, J: float, dt: float):
    j = select_jerk(v, a, vc, A, J, dt)
    p2 = p + v * dt + 0.5 * a * dt * dt + j * dt ** 3 / 6.0
    v2 = v + a * dt + 0.5 * j * dt * dt
    a2 = a + j * dt
    if abs(v2) < _ZERO_TOL and abs(a2) < _ZERO_TOL and vc == 0.0:
        v2, a2 = 0.0, 0.0
    return p2, v2, a2, j


def stop_extent(p: float, v: float, a: float, A: float, J: float, dt: float) -> Tuple[float, float]:
    """(min, max) position [m] along the jerk-limited stop (command 0) from (p, v, a)."""
    lo = hi = p
    # bound on the number of ticks of the stop: time to zero a, then v, with slack
    vmax_abs = abs(v) + a * a / (2.0 * J) + abs(a) * dt
    n_max = int(math.ceil((abs(a) / J + vmax_abs / A + 2.0 * A / J) / dt)) + 10
    for _ in range(n_max):
        if v == 0.0 and a == 0.0:
            break
        p, v, a, _ = _axis_step(p, v, a, 0.0, A, J, dt)
        lo, hi = min(lo, p), max(hi, p)
    return lo, hi


def _stop_distance_bound(v: float, a: float, A: float, J: float, dt: float) -> float:
    """Conservative upper bound on |displacement| during a stop from (v, a)."""
    vpk = abs(v) + a * a / (2.0 * J) + (abs(a) + J * dt) * dt
    t_stop = abs(a) / J + vpk / A + 2.0 * A / J + 3.0 * dt
    return 1.5 * vpk * t_stop + 1e-9


# --------------------------------------------------------------------------------------------
# the filter step
# --------------------------------------------------------------------------------------------

def command_to_world(cmd: VelocityCommand, R_WL: Array) -> Array:
    """Velocity command (6,) rotated into the world frame (payload frame: R_WL v, R_WL omega)."""
    v = np.asarray(cmd.velocity, dtype=float)
    if cmd.frame == Frame.PAYLOAD:
        return np.concatenate([R_WL @ v[:3], R_WL @ v[3:]])
    return v.copy()


def _scale_to_limits(v: Array, vmax: Array) -> Tuple[Array, bool]:
    """Uniformly scale v (3,) so that |v_i| <= vmax_i (direction preserved)."""
    ratio = np.max(np.abs(v) / vmax)
    if ratio > 1.0:
        return v / ratio, True
    return v, False


def _stale(params: FilterParams, cmd: Optional[VelocityCommand], t_now: float,
           t_latest: float) -> bool:
    """Watchdog: no command, older than watchdog_timeout at t_now, or stamped after t_latest
    (a stamp in the future, e.g. +inf or another clock, must not keep a command alive)."""
    return (cmd is None or not (t_now - cmd.stamp <= params.watchdog_timeout)
            or not (cmd.stamp <= t_latest + _STAMP_SLACK))


def effective_command(params: FilterParams, R_WL: Array,
                      cmd: Optional[VelocityCommand], t_now: float,
                      t_latest: float = math.inf) -> Tuple[Array, FilterStatus]:
    """World-frame command (6,) the tracker follows at time t_now, with the safety flags
    (t_latest: the latest valid stamp, the end of the current step)."""
    deadman_ok = cmd is not None and bool(cmd.deadman)
    tripped = _stale(params, cmd, t_now, t_latest)
    vmax = np.asarray(params.v_max)
    if not deadman_ok or tripped:
        return np.zeros(6), FilterStatus(deadman_ok=deadman_ok, watchdog_tripped=tripped)
    vw = command_to_world(cmd, R_WL)
    if not np.all(np.isfinite(vw)):  # never reaches here from validated input; be safe anyway
        return np.zeros(6), FilterStatus(deadman_ok=deadman_ok, watchdog_tripped=tripped, saturated=True)
    lin, s1 = _scale_to_limits(vw[:3], vmax[:3])
    ang, s2 = _scale_to_limits(vw[3:], vmax[3:])
    return np.concatenate([lin, ang]), FilterStatus(deadman_ok=True, watchdog_tripped=False,
                                                    saturated=s1 or s2)


def _plan_segment(params: FilterParams, k: int, p: Array, R: Array, v: Array, a: Array,
                  vc: Array, h: float) -> Tuple[GridPoint, bool, bool]:
    """Jerks of the segment [k, k + 1] from the grid state, with the workspace and tilt
    governors; (point, at the workspace limit, at the tilt limit)."""
    A, J = params.a_max, params.j_max
    j, p1, v1, a1 = np.zeros(6), np.empty(3), np.empty(6), np.empty(6)
    at_limit = False
    for i in range(6):
        pi = p[i] if i < 3 else 0.0
        pi2, vi2, ai2, ji = _axis_step(pi, v[i], a[i], float(vc[i]), A[i], J[i], h)
        if i < 3 and params.has_workspace:
            lo = min(params.workspace_min[i], p[i])
            hi = max(params.workspace_max[i], p[i])
            bound = _stop_distance_bound(vi2, ai2, A[i], J[i], h)
            if pi2 - bound < lo or pi2 + bound > hi:
                smin, smax = stop_extent(pi2, vi2, ai2, A[i], J[i], h)
                if smin < lo or smax > hi:
                    at_limit = True
                    pi2, vi2, ai2, ji = _axis_step(pi, v[i], a[i], 0.0, A[i], J[i], h)
        if i < 3:
            p1[i] = pi2
        v1[i], a1[i], j[i] = vi2, ai2, ji
    R1 = _renormalize(_rotation_at(R, v[3:], a[3:], j[3:], h))
    tilt_limited = False
    if params.tilt_max is not None and (vc[3] or vc[4] or v1[3] or v1[4] or a1[3] or a1[4]):
        # the largest tilt along the stop from (R1, v1, a1), bounded in closed form (tilt.py:
        # O(1); simulating the stop here made teleop_node fall behind sim time, issue 14); a
        # motion whose stop stays below the current tilt (back toward level from beyond the
        # limit) is always allowed
        if stop_tilt_bound(R1, v1, a1, A, J, h) > max(params.tilt_max, tilt(R)):
            tilt_limited = True
            for i in (3, 4):
                _, v1[i], a1[i], j[i] = _axis_step(0.0, v[i], a[i], 0.0, A[i], J[i], h)
            R1 = _renormalize(_rotation_at(R, v[3:], a[3:], j[3:], h))
    g = GridPoint(k=k, p_W=p, R_WL=R, v=v, a=a, j=j, p1=p1, R1=R1, v1=v1, a1=a1)
    return g, at_limit, tilt_limited


def stop_tilt_simulated(R: Array, v: Array, a: Array, A: Sequence[float], J: Sequence[float],
                        h: float) -> float:
    """Largest tilt [rad] along the jerk-limited stop (command 0) of the roll and pitch rates
    (v, a)[3:5] from the orientation R, simulated on the filter's grid (yaw left out): the
    reference that :func:`tilt.stop_tilt_bound` (what the governor uses) is tested against;
    O(stop length) rotations per call, too slow for every grid point (issue 14)."""
    w, dw = [float(v[3]), float(v[4])], [float(a[3]), float(a[4])]
    worst = tilt(R)
    for _ in range(100000):
        if not any(w) and not any(dw):
            break
        nxt = [_axis_step(0.0, w[n], dw[n], 0.0, A[i], J[i], h) for n, i in enumerate((3, 4))]
        R = _renormalize(_rotation_at(R, np.array([w[0], w[1], 0.0]), np.array([dw[0], dw[1], 0.0]),
                                      np.array([nxt[0][3], nxt[1][3], 0.0]), h))
        w, dw = [nxt[0][1], nxt[1][1]], [nxt[0][2], nxt[1][2]]
        worst = max(worst, tilt(R))
    return worst


def _renormalize(R: Array) -> Array:
    """One Newton-Schulz polar step R (3/2 I - R^T R / 2): squares the orthonormality error
    (the grid rotation stays orthonormal to machine precision over arbitrarily long runs)."""
    return R @ (1.5 * np.eye(3) - 0.5 * (R.T @ R))


def _rotation_at(R_k: Array, w: Array, dw: Array, ddw: Array, tau: float) -> Array:
    """R_WL at tau [s] into a segment: exp([omega_mean tau]x) R_k, omega_mean the exact mean of
    omega(s) = w + dw s + ddw s^2 / 2 over [0, tau] (paper 1 Sec. III: omega in world frame)."""
    w_mean = w + 0.5 * dw * tau + ddw * tau * tau / 6.0
    return so3_exp(w_mean * tau) @ R_k


def _evaluate(g: GridPoint, tau: float) -> Tuple[Array, Array, Array, Array]:
    """(p_W, R_WL, v, a) at tau in [0, grid_dt] into the segment (piecewise-cubic, exact)."""
    p = g.p_W + g.v[:3] * tau + 0.5 * g.a[:3] * tau * tau + g.j[:3] * tau ** 3 / 6.0
    v = g.v + g.a * tau + 0.5 * g.j * tau * tau
    a = g.a + g.j * tau
    return p, _rotation_at(g.R_WL, g.v[3:], g.a[3:], g.j[3:], tau), v, a


def _always_zero(params: FilterParams, cmd: Optional[VelocityCommand], t: float,
                 t_latest: float) -> bool:
    """True if the effective command is zero at t and at every later time of this step."""
    return cmd is None or not cmd.deadman or _stale(params, cmd, t, t_latest)


def step(params: FilterParams, state: FilterState, cmd: Optional[VelocityCommand],
         dt: float) -> FilterState:
    """Advance the reference by dt [s] (sim time) under the latest pilot command.

    cmd: the most recent command (None if none ever arrived); it is re-used until a newer one
    arrives, and the watchdog compares its stamp with the time of each grid point. Internally
    the filter runs on a fixed grid of period params.grid_dt (constant jerk per grid step);
    the returned state is the exact piecewise-cubic trajectory evaluated at state.t + dt, so
    the result does not depend on how the time is split into calls.
    Returns the new state (tick + 1); dt <= 0 or non-finite returns the state unchanged.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        return state
    h = params.grid_dt
    t_new = state.t + dt
    g = state.grid
    status = state.status
    at_limit = at_tilt = False
    n_cross = int(math.floor((t_new - state.t0) / h + 1e-9)) - g.k
    if n_cross > 2 and _always_zero(params, cmd, state.t0 + (g.k + 1) * h, t_new) and not np.any(g.v1) \
            and not np.any(g.a1) and not np.any(g.v) and not np.any(g.a):
        # at rest with a zero command from now on: jump to the last grid point
        g = dataclasses.replace(g, k=g.k + n_cross - 1)
        n_cross = 1
    for _ in range(max(0, n_cross)):
        k = g.k + 1
        t_k = state.t0 + k * h
        R_k = g.R1
        vc, flags = effective_command(params, R_k, cmd, t_k, t_new)
        g, lim, tilted = _plan_segment(params, k, np.array(g.p1), R_k, np.array(g.v1), np.array(g.a1), vc, h)
        at_limit, at_tilt = at_limit or lim, at_tilt or tilted
        holding = bool(not np.any(g.v) and not np.any(g.a) and not np.any(g.v1) and not np.any(g.a1))
        status = FilterStatus(deadman_ok=flags.deadman_ok, watchdog_tripped=flags.watchdog_tripped,
                              saturated=flags.saturated, at_workspace_limit=at_limit,
                              at_tilt_limit=at_tilt, holding=holding)
    tau = min(max(t_new - (state.t0 + g.k * h), 0.0), h)
    p, R, v, a = _evaluate(g, tau)
    if tau == 0.0:
        R = g.R_WL
    return FilterState(t=t_new, p_W=p, R_WL=R, v=v, a=a, t0=state.t0, grid=g,
                       tick=state.tick + 1, status=status)


def twist(state: FilterState) -> Tuple[Array, Array]:
    """(pdot_W (3,) [m/s], omega_W (3,) [rad/s]) of the reference."""
    return np.array(state.v[:3]), np.array(state.v[3:])


def accel(state: FilterState) -> Tuple[Array, Array]:
    """(pddot_W (3,) [m/s^2], omegadot_W (3,) [rad/s^2]) of the reference."""
    return np.array(state.a[:3]), np.array(state.a[3:])
