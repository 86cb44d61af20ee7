"""Simulator data types: configuration, state, inputs and per-step report.

Frames and units follow docs/CONVENTIONS.md: payload twist ``[v_W, omega_W]`` of the load-frame
origin O_L with WORLD-frame angular velocity; UAV angular velocity in the BODY frame (paper 1,
eq. (21)); quaternions never appear here (rotation matrices only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

Array = NDArray[np.float64]


def _vec3(name: str, value: Any) -> Array:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a numeric 3-vector: {value!r}") from None
    if a.shape != (3,):
        raise ConfigError(name, f"expected 3 values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or inf")
    a.setflags(write=False)
    return a


def _nonneg(name: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool):
        raise ConfigError(name, f"not a number: {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a number: {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(name, "is NaN or inf")
    if v < 0.0 or (positive and v == 0.0):
        raise ConfigError(name, f"must be {'> 0' if positive else '>= 0'}, got {v}")
    return v


@dataclass(frozen=True)
class SimConfig:
    """Simulator configuration (validated; a bad value raises ConfigError naming the field).

    dt [s] fixed RK4 step (<= 0.05 s here; step/advance also require it below the team's
    attitude-loop stability bound, params.attitude_dt_max: 0.025 s for the default gains);
    restitution e in [0, 1] of the slack-to-taut jerk (Newton's law along
    the cable: relative cable-elongation rate after = -e * before); baumgarte_omega [rad/s] and
    baumgarte_zeta [-]: Baumgarte stabilisation phi_dd + 2 zeta w phi_d + w^2 phi = 0 inside
    the multiplier solve (default off: with the projection on it only adds a small
    dissipation; set e.g. 40 rad/s when projection=False); projection: position + velocity
    projection after every step (default, keeps |phi| at round-off);
    projection_tol [m] skip the position projection below this residual;
    slack_velocity_tol [m/s]: a cable at its length that shortens faster than this (and than
    its settling speed) is slack. Contacts settle (cables.post_step): a slack cable that reaches
    its length with an approach speed below ``dt * max(g, a_rel)`` (a_rel: its free relative
    approach acceleration, i.e. what one step of the free motion adds) is an inelastic contact
    whatever the restitution and joins the taut set, and a taut cable shortening slower than
    that stays taut, so a resting cable is taut and carries its load;
    wind_W (3,) [m/s] air velocity; drag_*_uav/payload: linear [N s/m] and quadratic
    [N s^2/m^2] drag on the air-relative velocity (payload drag acts at its CoM);
    force_payload_W (3,) [N] constant disturbance force at the payload CoM;
    sigma_position [m], sigma_velocity [m/s], sigma_attitude [rad], sigma_rate [rad/s]:
    measurement noise of :func:`~cable_transport.sim.sensors.measure`;
    use_kernel: use the compiled (numba) step when available ("auto"), always ("on"), or the
    numpy reference ("off"). Gravity and onboard attitude gains come from the Team.
    """

    dt: float = 1e-3
    restitution: float = 0.0
    baumgarte_omega: float = 0.0
    baumgarte_zeta: float = 1.0
    projection: bool = True
    projection_tol: float = 1e-12
    slack_velocity_tol: float = 1e-6
    wind_W: Array = field(default_factory=lambda: np.zeros(3))
    drag_linear_uav: float = 0.0
    drag_quadratic_uav: float = 0.0
    drag_linear_payload: float = 0.0
    drag_quadratic_payload: float = 0.0
    force_payload_W: Array = field(default_factory=lambda: np.zeros(3))
    sigma_position: float = 0.0
    sigma_velocity: float = 0.0
    sigma_attitude: float = 0.0
    sigma_rate: float = 0.0
    use_kernel: str = "auto"

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "dt", _nonneg("dt", self.dt, positive=True))
        if self.dt > 0.05:
            # a ceiling only: the team-dependent bound (stability of the sampled onboard
            # attitude loop, params.attitude_dt_max, 0.025 s for the default gains) is checked
            # when the team and the configuration meet, in integrator.advance
            raise ConfigError("dt", f"must be <= 0.05 s, got {self.dt}")
        e = _nonneg("restitution", self.restitution)
        if e > 1.0:
            raise ConfigError("restitution", f"must be in [0, 1], got {e}")
        s(self, "restitution", e)
        for name in (
            "baumgarte_omega", "baumgarte_zeta", "projection_tol", "slack_velocity_tol",
            "drag_linear_uav", "drag_quadratic_uav", "drag_linear_payload",
            "drag_quadratic_payload", "sigma_position", "sigma_velocity", "sigma_attitude",
            "sigma_rate",
        ):
            s(self, name, _nonneg(name, getattr(self, name)))
        if not isinstance(self.projection, (bool, np.bool_)):
            raise ConfigError("projection", f"must be a boolean, got {self.projection!r}")
        s(self, "projection", bool(self.projection))
        s(self, "wind_W", _vec3("wind_W", self.wind_W))
        s(self, "force_payload_W", _vec3("force_payload_W", self.force_payload_W))
        if self.use_kernel not in ("auto", "on", "off"):
            raise ConfigError("use_kernel", f"must be 'auto', 'on' or 'off', got {self.use_kernel!r}")


def sim_config_from_dict(d: Mapping[str, Any] | None) -> SimConfig:
    """Validated :class:`SimConfig` from a mapping (unknown keys rejected, field named)."""
    if d is None:
        return SimConfig()
    if not isinstance(d, Mapping):
        raise ConfigError("sim", "configuration must be a mapping")
    allowed = {f.name for f in fields(SimConfig)}
    for k in d:
        if k not in allowed:
            raise ConfigError(str(k), f"unknown simulator field (allowed: {sorted(allowed)})")
    return SimConfig(**dict(d))


@dataclass(frozen=True)
class SimState:
    """Full simulator state at time t [s].

    Payload: p_W (3,) [m] origin O_L, R_WL (3,3), v_W (3,) [m/s] velocity of O_L, omega_W (3,)
    [rad/s] world frame. UAVs: a_W (m,3) [m], R_WB (m,3,3), v_uav_W (m,3) [m/s], omega_B (m,3)
    [rad/s] body frame, thrust_actual (m,) [N] and torque_actual (m,3) [N m] (motor-lag states;
    equal to the saturated commands when motor_time_constant = 0), taut (m,) bool: the cable's
    distance constraint is active. tension (m,) [N]: last step's delivered tension
    (StepInfo.tension; warm start of the active set; None = zeros).
    """

    t: float
    p_W: Array
    R_WL: Array
    v_W: Array
    omega_W: Array
    a_W: Array
    R_WB: Array
    v_uav_W: Array
    omega_B: Array
    thrust_actual: Array
    torque_actual: Array
    taut: NDArray[np.bool_]
    tension: Array | None = None

    @property
    def m(self) -> int:
        return int(self.a_W.shape[0])


@dataclass(frozen=True)
class UavInputs:
    """Per-UAV commands to the onboard flight controllers.

    mode (m,) int: 0 = collective thrust + attitude setpoint (R_d, omega_d_B) tracked by the
    onboard attitude loop at the physics rate; 1 = collective thrust + body torque directly.
    thrust (m,) [N]; R_d (m,3,3); omega_d_B (m,3) [rad/s]; torque_B (m,3) [N m] (mode 1).
    Commands are saturated at the Uav limits by the simulator.
    """

    mode: NDArray[np.int_]
    thrust: Array
    R_d: Array
    omega_d_B: Array
    torque_B: Array

    @staticmethod
    def torque_mode(thrust: Array, torque_B: Array) -> "UavInputs":
        """Mode-1 inputs (thrust + body torque) for all UAVs."""
        thrust = np.asarray(thrust, dtype=float)
        m = thrust.shape[0]
        return UavInputs(
            mode=np.ones(m, dtype=int), thrust=thrust, R_d=np.tile(np.eye(3), (m, 1, 1)),
            omega_d_B=np.zeros((m, 3)), torque_B=np.asarray(torque_B, dtype=float).reshape(m, 3),
        )


@dataclass(frozen=True)
class StepInfo:
    """Report of one physics step (or of the last step of :func:`advance`).

    tension (m,) [N]: the force each cable delivered over the step, ``(integral of t dt +
    impulses) / dt`` (RK4-weighted tensions while taut, plus the slack-to-taut jerks and the
    velocity projection; 0 only for a cable slack over the whole step), so that a cable that
    is jerked every step reports what it carries; taut (m,) bool; residual (m,) [m] = |l_i| - rho_i after the step; slack_events /
    taut_events: transitions counted during the call; impulse (m,) [N s]: cable impulses of
    the slack-to-taut jerk and velocity projection of the last step; grasp_wrench (G,6):
    h_g = [force_W, torque_W] exerted by each ground end-effector on the payload at its grasp
    point (paper 2, eq. (1)), RK4-weighted mean; grasp_W (G,3) [m] grasp points in the world;
    lcp_iterations: active-set iterations of the last evaluation.
    """

    tension: Array
    taut: NDArray[np.bool_]
    residual: Array
    slack_events: int
    taut_events: int
    impulse: Array
    grasp_wrench: Array
    grasp_W: Array
    lcp_iterations: int = 0


__all__ = ["SimConfig", "sim_config_from_dict", "SimState", "UavInputs", "StepInfo"]
