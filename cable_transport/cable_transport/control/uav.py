"""Quadrotor controllers: outer position loop (paper 1, eq. (27), corrected) and inner
attitude loop on SO(3) (replacing eq. (28)). Batched over UAVs ((m, 3) arrays) for the
controller tick, with single-UAV wrappers of the API contract.

Outer loop (derivation). UAV dynamics (20): ``m addot = -m g e3 + thrust R e3 - n t``. To
track the anchor reference with the stable error dynamics ``e_ddot + k1 e_dot + k2 e = 0`` the
UAV needs ``addot = y_ddot`` with ``y_ddot = acc_d + k1 (v_d - v) + k2 (a_d - a)`` (27, third
line), i.e. a total propeller force ::

    F = thrust R e3 = m (y_ddot + g e3) + n t_d                                   (*)

All three components of ``n t_d`` enter (the printed (27) adds ``[n t]_3`` to the thrust and
writes ``[y_ddot]_{1:2} + [n t]_{1:2}`` without the mass, with a stray "mT/tau"; its small-angle
inversion via sin(theta_d), sin(phi_d) is replaced here by the exact geometric construction):
the desired body z-axis is ``b3_d = F / |F|``, the heading is set by the setpoint yaw
(``b1_c = [cos yaw, sin yaw, 0]``, ``b2_d = b3_d x b1_c / |.|``, ``b1_d = b2_d x b3_d``), and
the thrust is the projection ``thrust = F . (R e3)`` on the CURRENT body axis (Lee et al.
2010), equal to |F| once the attitude has converged; saturated to [thrust_min, thrust_max].
At hover with cable force n t: ``thrust = |m g e3 + n t|`` and ``R_d e3`` is along it.
Desired angular velocity (feed-forward, optional): ``omega_d = b3 x b3dot + yaw_rate b3_z b3``
with ``b3dot = (I - b3 b3^T) Fdot / |F|`` and ``Fdot ~ m jerk_d`` (feedback and tension rates
neglected); zero when the setpoint has no jerk / yaw rate.

Inner loop (28) on SO(3). With ``E = R^T R_d`` (desired attitude seen from the body),
``e_R = log(E)`` (body-frame rotation vector taking R to R_d; exact for large angles, no
E(nu)^-1 singularity) and ``e_w = omega_B - E omega_d_B`` (desired rate in the current body
frame) ::

    torque_B = J (kp e_R - kd e_w) + omega_B x J omega_B,   clipped to +-torque_max

With (21) this gives ``omegadot = kp e_R - kd e_w`` (before saturation): linear error
dynamics ``e_ddot + kd e_dot + kp e = 0`` about a fixed axis, locally for any axis.

Slack cables (the paper assumes taut ones, A2). Two additions to (*), both found with the core
closed loop after one UAV lost its thrust for 0.2 s (tests/unit/test_uav_slack_recovery.py):

* The cable-force feed-forward uses ``t_ff = t_d w``, ``w = clip(t_meas / FF_ENGAGE_TENSION_N,
  0, 1)`` with the measured tension ``t_meas`` (:func:`feedforward_tension`; none given: w = 1).
  A slack cable pulls nothing, so ``n t_d`` was an unbalanced force (5-7 N on a 1 kg UAV) whose
  equilibrium, ``t_d / (m k2)`` beyond the anchor reference, lies outside the cable's reach: the
  UAV climbed into its cable and snapped it taut at ~1 m/s, the jerk knocked neighbouring
  cables slack, and their UAVs did the same (a sustained cycle; the payload never settled).
* The desired force is tilt-limited (:data:`TILT_MAX_RAD`, 45 deg): ``F_z`` is kept (clamped at
  0) and the horizontal part scaled to at most ``F_z tan(tilt_max)``, as flight stacks do. With
  the errors a fall leaves (0.1-0.3 m at k2 = 144/s^2) the unlimited law asked for 3 g
  sideways, tilted the UAV past 80 deg (upside down at times) and it lost its height again.
  The low-level :func:`position_control_batch` / :func:`position_control_floats` take
  ``tilt_max=None`` (no limit, the construction above); :func:`position_control`, the
  controller tick and the UAV node use :data:`TILT_MAX_RAD`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from .._vec import cross, cross_rows
from ..model import Gains, Uav

Array = NDArray[np.float64]
_E3 = np.array([0.0, 0.0, 1.0])

#: largest tilt of the desired thrust direction from the vertical [rad] (module docstring)
TILT_MAX_RAD: float = math.radians(45.0)
#: measured cable tension at and above which the full feed-forward n t_d applies [N]; below it
#: the feed-forward fades linearly to 0 (a slack cable, t_meas = 0, gets none)
FF_ENGAGE_TENSION_N: float = 0.1


def feedforward_tension(t_d, t_meas=None):
    """Cable-force feed-forward of (*) [N]: ``t_d * clip(t_meas / FF_ENGAGE_TENSION_N, 0, 1)``
    (module docstring, "Slack cables"); ``t_meas`` None: ``t_d`` (cable assumed taut, A2).
    Floats or (m,) arrays."""
    if t_meas is None:
        return t_d
    if isinstance(t_d, float) and isinstance(t_meas, float):
        return t_d * min(max(t_meas / FF_ENGAGE_TENSION_N, 0.0), 1.0)
    return np.asarray(t_d, dtype=float) * np.clip(np.asarray(t_meas, dtype=float) / FF_ENGAGE_TENSION_N, 0.0, 1.0)


def _limit_tilt_rows(F: Array, tilt_max: float) -> None:
    """In place: ``F_z = max(F_z, 0)`` and the horizontal part of each row scaled to at most
    ``F_z tan(tilt_max)`` (module docstring)."""
    fz = np.maximum(F[:, 2], 0.0)
    h = np.sqrt(F[:, 0] * F[:, 0] + F[:, 1] * F[:, 1])
    lim = fz * math.tan(tilt_max)
    over = h > lim
    if over.any():
        F[over, :2] *= (lim[over] / h[over])[:, None]
    F[:, 2] = fz


@dataclass(frozen=True)
class UavState:
    """a_W (3,) [m] anchor = UAV CoM; v_W (3,) [m/s]; R_WB (3, 3); omega_B (3,) [rad/s] body."""

    a_W: Array
    v_W: Array
    R_WB: Array
    omega_B: Array


@dataclass(frozen=True)
class AnchorSetpoint:
    """Anchor reference: a_W, v_W, acc_W (3,); n_W (3,) unit cable direction (B_i -> A_i);
    tension [N] desired t_d,i; yaw [rad] heading; jerk_W (3,) and yaw_rate [rad/s] optional
    feed-forward for omega_d (default 0); tension_measured [N] the measured tension of the
    cable, which gates the feed-forward (:func:`feedforward_tension`; None: not gated)."""

    a_W: Array
    v_W: Array
    acc_W: Array
    n_W: Array
    tension: float
    yaw: float = 0.0
    jerk_W: Optional[Array] = None
    yaw_rate: float = 0.0
    tension_measured: Optional[float] = None


@dataclass(frozen=True)
class ThrustAttitude:
    """Outer-loop command: thrust [N], R_d (3, 3) desired attitude, omega_d_B (3,) [rad/s]."""

    thrust: float
    R_d: Array
    omega_d_B: Array


# ---------------------------------------------------------------------------------------------
# batched cores
# ---------------------------------------------------------------------------------------------
def _unit_rows(v: Array) -> tuple[Array, Array]:
    nv = np.sqrt(np.einsum("ij,ij->i", v, v))
    return v / np.where(nv > 1e-12, nv, 1.0)[:, None], nv


def position_control_batch(
    mass: Array,
    k1: Array,
    k2: Array,
    a_W: Array,
    v_W: Array,
    R_WB: Array,
    a_d: Array,
    v_d: Array,
    acc_d: Array,
    n_W: Array,
    tension: Array,
    yaw: Array,
    thrust_min: Array,
    thrust_max: Array,
    gravity: float = 9.81,
    jerk_d: Optional[Array] = None,
    yaw_rate: Optional[Array] = None,
    *,
    tension_meas: Optional[Array] = None,
    tilt_max: Optional[float] = None,
) -> tuple[Array, Array, Array]:
    """Outer loop (27, corrected; module docstring) for m UAVs at once.

    Shapes: mass, tension, yaw, thrust_min, thrust_max (m,); k1, k2 (3,) or (m, 3); vectors
    (m, 3); R_WB (m, 3, 3). ``tension`` is t_d; ``tension_meas`` (m,) [N] the measured cable
    tensions that gate its feed-forward (:func:`feedforward_tension`; None: no gate);
    ``tilt_max`` [rad] the tilt limit (None: none). Returns ``(thrust (m,), R_d (m, 3, 3),
    omega_d_B (m, 3))``.
    """
    F = v_d - v_W
    F *= k1
    F += acc_d
    F += k2 * (a_d - a_W)  # y_ddot
    F[:, 2] += gravity
    F *= mass[:, None]
    F += n_W * feedforward_tension(tension, tension_meas)[:, None]
    if tilt_max is not None:
        _limit_tilt_rows(F, tilt_max)
    nF = np.sqrt((F * F).sum(axis=1))
    small = nF <= 1e-12
    b3 = F / np.where(small, 1.0, nF)[:, None]
    if small.any():
        b3[small] = _E3
    cy, sy = np.cos(yaw), np.sin(yaw)
    # b2 = b3 x b1c / |b3 x b1c| with b1c = [cy, sy, 0] and b1 = b2 x b3, computed as
    # b1 = (b1c - (b3.b1c) b3) / |b3 x b1c| (= (b3 x b1c) x b3 / |.|, b3 unit) and b2 = b3 x b1
    R_d = np.empty((b3.shape[0], 3, 3))
    R_d[:, :, 2] = b3
    d = b3[:, 0] * cy
    d += b3[:, 1] * sy
    b1 = b3 * -d[:, None]
    b1[:, 0] += cy
    b1[:, 1] += sy
    b2n = np.sqrt((b1 * b1).sum(axis=1))  # = |b3 x b1c|
    use_alt = b2n < 0.1  # b3 (nearly) along b1c: build b1 from b2c = [-sy, cy, 0] instead
    b1 /= np.where(b2n > 1e-12, b2n, 1.0)[:, None]
    if use_alt.any():
        b2c = np.stack([-sy, cy, np.zeros_like(cy)], axis=1)[use_alt]
        alt = cross(b2c, b3[use_alt])
        b1[use_alt] = alt / np.linalg.norm(alt, axis=1, keepdims=True)
    R_d[:, :, 0] = b1
    R_d[:, :, 1] = cross_rows(b3, b1)
    thrust = np.minimum(np.maximum((F * R_WB[:, :, 2]).sum(axis=1), thrust_min), thrust_max)
    if jerk_d is None and yaw_rate is None:
        return thrust, R_d, np.zeros(F.shape)
    Fd = mass[:, None] * (np.zeros_like(F) if jerk_d is None else jerk_d)
    b3d = (Fd - b3 * np.einsum("ij,ij->i", b3, Fd)[:, None]) / np.where(small, 1.0, nF)[:, None]
    w_W = cross(b3, b3d)
    if yaw_rate is not None:
        w_W = w_W + (np.asarray(yaw_rate) * b3[:, 2])[:, None] * b3
    return thrust, R_d, np.einsum("mji,mj->mi", R_d, w_W)


def position_control_floats(mass: float, k1: Sequence[float], k2: Sequence[float],
                            a_W: Sequence[float], v_W: Sequence[float], e3_W: Sequence[float],
                            a_d_W: Sequence[float], v_d_W: Sequence[float], acc_d_W: Sequence[float],
                            n_W: Sequence[float], tension: float, yaw: float, gravity: float,
                            thrust_min: float, thrust_max: float, *, tension_meas: Optional[float] = None,
                            tilt_max: Optional[float] = None) -> tuple[float, tuple[float, ...]]:
    """Outer loop (27): one row of :func:`position_control_batch` (no jerk / yaw-rate
    feed-forward) on plain floats: anchor position/velocity ``a_W, v_W`` [m, m/s], the body
    z axis ``e3_W`` (third column of R_WB), the setpoint, cable direction ``n_W`` and desired
    tension [N]; ``tension_meas`` [N] and ``tilt_max`` [rad] as in the batch.

    Returns ``(thrust [N], R_d)`` with R_d row by row as 9 floats (columns b1, b2, b3)."""
    ax, ay, az = a_W
    vx, vy, vz = v_W
    dx, dy, dz = a_d_W
    ux, uy, uz = v_d_W
    cx, cy_, cz = acc_d_W
    nx, ny, nz = n_W
    m, t = float(mass), float(tension)
    if tension_meas is not None:
        t = feedforward_tension(t, float(tension_meas))
    Fx = m * (k1[0] * (ux - vx) + cx + k2[0] * (dx - ax)) + nx * t
    Fy = m * (k1[1] * (uy - vy) + cy_ + k2[1] * (dy - ay)) + ny * t
    Fz = m * (k1[2] * (uz - vz) + cz + k2[2] * (dz - az) + gravity) + nz * t
    if tilt_max is not None:  # _limit_tilt_rows on one row
        Fz = max(Fz, 0.0)
        h = math.sqrt(Fx * Fx + Fy * Fy)
        lim = Fz * math.tan(tilt_max)
        if h > lim:
            Fx, Fy = Fx * (lim / h), Fy * (lim / h)
    nF = math.sqrt(Fx * Fx + Fy * Fy + Fz * Fz)
    if nF <= 1e-12:
        b3x, b3y, b3z = 0.0, 0.0, 1.0
    else:
        b3x, b3y, b3z = Fx / nF, Fy / nF, Fz / nF
    cy, sy = math.cos(yaw), math.sin(yaw)
    d = b3x * cy + b3y * sy
    b1x, b1y, b1z = cy - d * b3x, sy - d * b3y, -d * b3z
    b2n = math.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
    if b2n < 0.1:  # b3 (nearly) along b1c: b1 from b2c = [-sy, cy, 0] x b3
        b1x, b1y, b1z = cy * b3z, sy * b3z, -sy * b3y - cy * b3x
        na = math.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
        b1x, b1y, b1z = b1x / na, b1y / na, b1z / na
    elif b2n > 1e-12:
        b1x, b1y, b1z = b1x / b2n, b1y / b2n, b1z / b2n
    b2x, b2y, b2z = b3y * b1z - b3z * b1y, b3z * b1x - b3x * b1z, b3x * b1y - b3y * b1x
    thrust = min(max(Fx * e3_W[0] + Fy * e3_W[1] + Fz * e3_W[2], float(thrust_min)), float(thrust_max))
    return thrust, (b1x, b2x, b3x, b1y, b2y, b3y, b1z, b2z, b3z)


def _position_control_floats(uav: Uav, k1: list, k2: list, state: UavState, sp: AnchorSetpoint,
                             gravity: float, tilt_max: Optional[float]) -> ThrustAttitude:
    """:func:`position_control_floats` on core types."""
    f = lambda a: np.asarray(a, dtype=float).tolist()  # noqa: E731
    thrust, rows = position_control_floats(
        uav.mass, k1, k2, f(state.a_W), f(state.v_W), f(np.asarray(state.R_WB, dtype=float)[:, 2]),
        f(sp.a_W), f(sp.v_W), f(sp.acc_W), f(sp.n_W), sp.tension, sp.yaw, gravity,
        uav.thrust_min, uav.thrust_max, tension_meas=sp.tension_measured, tilt_max=tilt_max)
    return ThrustAttitude(thrust=thrust, R_d=np.array(rows).reshape(3, 3), omega_d_B=np.zeros(3))


def so3_log_batch(E: Array) -> Array:
    """Rotation vectors (m, 3) of rotation matrices E (m, 3, 3), |phi| <= pi."""
    from ..geometry import so3_log

    c = np.clip(0.5 * (E[:, 0, 0] + E[:, 1, 1] + E[:, 2, 2] - 1.0), -1.0, 1.0)
    th = np.arccos(c)
    v = 0.5 * np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1)
    s = np.sin(th)
    scale = np.where(th < 1e-6, 1.0 + th * th / 6.0, th / np.where(th < 1e-6, 1.0, s))
    out = v * scale[:, None]
    near_pi = th > np.pi - 1e-4
    for i in np.nonzero(near_pi)[0]:
        out[i] = so3_log(E[i])
    return out


def attitude_control_batch(
    J_diag: Array,
    kp: Array,
    kd: Array,
    R_WB: Array,
    omega_B: Array,
    R_d: Array,
    omega_d_B: Array,
    torque_max: Array,
) -> Array:
    """Inner loop on SO(3) for m UAVs: torque_B (m, 3) [N m] (module docstring).

    J_diag, torque_max (m, 3) or (3,); kp, kd (3,); R_WB, R_d (m, 3, 3); omega (m, 3).
    """
    E = np.einsum("mji,mjk->mik", R_WB, R_d)
    e_R = so3_log_batch(E)
    e_w = omega_B - np.einsum("mij,mj->mi", E, omega_d_B)
    tq = J_diag * (kp * e_R - kd * e_w) + cross(omega_B, J_diag * omega_B)
    return np.clip(tq, -torque_max, torque_max)


# ---------------------------------------------------------------------------------------------
# single-UAV API (contract)
# ---------------------------------------------------------------------------------------------
def position_control(
    uav: Uav, gains: Gains, state: UavState, sp: AnchorSetpoint, gravity: float = 9.81,
    tilt_max: Optional[float] = TILT_MAX_RAD,
) -> ThrustAttitude:
    """Outer loop (27), corrected: thrust and desired attitude for one UAV (module docstring),
    feed-forward gated by ``sp.tension_measured`` (when given), tilt limited to ``tilt_max``.

    Without jerk / yaw-rate feed-forward (what the node sends) it runs on Python floats, the
    same arithmetic as :func:`position_control_batch` for one row (tested equal): a UAV node
    runs this once per tick and numpy's per-call overhead on 3-vectors was most of its cost.
    """
    k1 = np.asarray(gains.k1, dtype=float)
    k2 = np.asarray(gains.k2, dtype=float)
    if sp.jerk_W is None and sp.yaw_rate == 0.0 and k1.shape == (3,) and k2.shape == (3,):
        return _position_control_floats(uav, k1.tolist(), k2.tolist(), state, sp, gravity, tilt_max)
    jerk = None if sp.jerk_W is None else np.asarray(sp.jerk_W, dtype=float)[None]
    yr = None if sp.yaw_rate == 0.0 else np.array([sp.yaw_rate])
    thrust, R_d, w_d = position_control_batch(
        np.array([uav.mass]), gains.k1, gains.k2,
        np.asarray(state.a_W, dtype=float)[None], np.asarray(state.v_W, dtype=float)[None],
        np.asarray(state.R_WB, dtype=float)[None], np.asarray(sp.a_W, dtype=float)[None],
        np.asarray(sp.v_W, dtype=float)[None], np.asarray(sp.acc_W, dtype=float)[None],
        np.asarray(sp.n_W, dtype=float)[None], np.array([sp.tension], dtype=float),
        np.array([sp.yaw], dtype=float), np.array([uav.thrust_min]), np.array([uav.thrust_max]),
        gravity, jerk, yr, tilt_max=tilt_max,
        tension_meas=None if sp.tension_measured is None else np.array([sp.tension_measured], dtype=float),
    )
    return ThrustAttitude(thrust=float(thrust[0]), R_d=R_d[0], omega_d_B=w_d[0])


def attitude_control(
    uav: Uav, gains: Gains, R_WB: Array, omega_B: Array, R_d: Array, omega_d_B: Array
) -> Array:
    """Inner attitude loop on SO(3) (replaces (28)): torque_B (3,) [N m], saturated."""
    return attitude_control_batch(
        uav.inertia_diag, gains.kp_att, gains.kd_att, np.asarray(R_WB, dtype=float)[None],
        np.asarray(omega_B, dtype=float)[None], np.asarray(R_d, dtype=float)[None],
        np.asarray(omega_d_B, dtype=float)[None], uav.torque_max,
    )[0]


def thrust_torque_control(
    uav: Uav, gains: Gains, state: UavState, sp: AnchorSetpoint, gravity: float = 9.81
) -> tuple[float, Array]:
    """Direct-torque mode (UavInputs mode 1): position_control then attitude_control.

    Returns ``(thrust [N], torque_B (3,) [N m])``.
    """
    cmd = position_control(uav, gains, state, sp, gravity)
    return cmd.thrust, attitude_control(uav, gains, state.R_WB, state.omega_B, cmd.R_d, cmd.omega_d_B)


__all__ = [
    "UavState", "AnchorSetpoint", "ThrustAttitude", "position_control", "position_control_floats",
    "attitude_control", "thrust_torque_control", "position_control_batch", "attitude_control_batch",
    "so3_log_batch", "feedforward_tension", "TILT_MAX_RAD", "FF_ENGAGE_TENSION_N",
]
