"""Physical model of the team: payload, quadrotors, cables, ground robots, bounds and gains.

Every dataclass is frozen and validated at construction; a bad value raises
:class:`~cable_transport.errors.ConfigError` naming the field. Arrays are stored as read-only
float64 numpy arrays. :func:`load_team` / :func:`team_from_dict` build a :class:`Team` from YAML.

Symbols follow paper 1 (Masone et al. 2016, Sec. II and IV): ``m_L`` payload mass, ``^L c_L``
centre of mass in the load frame, ``^L J_L`` inertia about the centre of mass in load axes,
``^L b_i`` attachment points, ``rho_i`` cable lengths, ``t_min``/``t_max`` the bounds of (25).
Ground end-effectors follow paper 2 (Lippi & Marino 2018), eq. (1): imposed inertia ``M_g``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .errors import ConfigError
from .geometry import rpy_to_rot

Array = NDArray[np.float64]

GRAVITY = 9.81  # [m/s^2], paper 1 after eq. (19)


# ---------------------------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------------------------
def _floats(name: str, value: Any) -> Array:
    """``np.array(value, dtype=float)``; ConfigError naming ``name`` if it is not numeric or
    ragged."""
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, f"not a numeric array ({exc})") from None


def _array(name: str, value: Any, shape: tuple[int, ...] | None = None) -> Array:
    a = _floats(name, value)
    if shape is not None and a.shape != shape:
        raise ConfigError(name, f"expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or inf")
    a.setflags(write=False)
    return a


def _positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a number: {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(name, "is NaN or inf")
    if v < 0.0 or (v == 0.0 and not allow_zero):
        raise ConfigError(name, f"must be {'>= 0' if allow_zero else '> 0'}, got {v}")
    return v


def _spd(name: str, M: Array) -> None:
    if not np.allclose(M, M.T, atol=1e-12 * max(1.0, float(np.abs(M).max()))):
        raise ConfigError(name, "is not symmetric")
    if np.linalg.eigvalsh(M).min() <= 0.0:
        raise ConfigError(name, "is not positive definite")


def _inertia(name: str, value: Any, dim: int = 3) -> Array:
    a = _floats(name, value) if value is not None else None
    if a is not None and a.shape == (dim,):
        a = np.diag(a)
    M = _array(name, a, (dim, dim))
    _spd(name, M)
    return M


# ---------------------------------------------------------------------------------------------
# dataclasses
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Payload:
    """Rigid payload (paper 1, Sec. IV-1).

    mass: m_L [kg]; inertia_com_L: ^L J_L (3, 3) [kg m^2] about the centre of mass, load axes;
    com_L: ^L c_L (3,) [m]; attachments_L: ^L b_i (m, 3) [m], cable attachment points B_i.
    """

    mass: float
    inertia_com_L: Array
    com_L: Array
    attachments_L: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _positive("payload.mass", self.mass))
        object.__setattr__(self, "inertia_com_L", _inertia("payload.inertia", self.inertia_com_L))
        object.__setattr__(self, "com_L", _array("payload.com", self.com_L, (3,)))
        b = _floats("payload.attachments", self.attachments_L)
        if b.ndim != 2 or b.shape[1] != 3 or b.shape[0] < 1:
            raise ConfigError("payload.attachments", f"expected shape (m, 3), got {b.shape}")
        b = _array("payload.attachments", b)
        for i in range(len(b)):
            for j in range(i):
                if np.linalg.norm(b[i] - b[j]) < 1e-9:
                    raise ConfigError(
                        f"payload.attachments[{i}]", f"duplicates attachment point {j}"
                    )
        object.__setattr__(self, "attachments_L", b)


@dataclass(frozen=True)
class Uav:
    """Quadrotor (paper 1, eqs. (20)-(21)).

    mass: m_i [kg]; inertia_diag: diag(J_i) (3,) [kg m^2], body frame; thrust_min/max [N]
    collective thrust along body z; torque_max (3,) [N m] per body axis (symmetric limits);
    motor_time_constant [s] first-order lag of thrust and torque (0 = none).
    """

    mass: float
    inertia_diag: Array
    thrust_min: float = 0.0
    thrust_max: float = 30.0
    torque_max: Array = field(default_factory=lambda: np.array([1.0, 1.0, 0.5]))
    motor_time_constant: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _positive("uav.mass", self.mass))
        J = _array("uav.inertia", self.inertia_diag, (3,))
        if np.any(J <= 0.0):
            raise ConfigError("uav.inertia", "diagonal inertia must be positive")
        object.__setattr__(self, "inertia_diag", J)
        tmin = _positive("uav.thrust_min", self.thrust_min, allow_zero=True)
        tmax = _positive("uav.thrust_max", self.thrust_max)
        if tmin >= tmax:
            raise ConfigError("uav.thrust_min", f"must be < thrust_max ({tmin} >= {tmax})")
        object.__setattr__(self, "thrust_min", tmin)
        object.__setattr__(self, "thrust_max", tmax)
        tq = _array("uav.torque_max", self.torque_max, (3,))
        if np.any(tq <= 0.0):
            raise ConfigError("uav.torque_max", "must be positive")
        object.__setattr__(self, "torque_max", tq)
        object.__setattr__(
            self,
            "motor_time_constant",
            _positive("uav.motor_time_constant", self.motor_time_constant, allow_zero=True),
        )

    @property
    def inertia(self) -> Array:
        """J_i (3, 3) [kg m^2], body frame."""
        return np.diag(self.inertia_diag)


@dataclass(frozen=True)
class GroundRobot:
    """Ground manipulator end-effector rigidly grasping the payload (paper 2, eq. (1)).

    inertia: imposed inertia M_g (6, 6) (or diagonal (6,)) [kg, kg m^2] acting on
    v_g = [pdot_W, omega_W]; grasp_L (3,) [m] grasp point in the load frame; damping (6,)
    [N s/m, N m s/rad] of the imposed impedance (0 = pure inertia).
    """

    inertia: Array
    grasp_L: Array
    damping: Array = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", _inertia("ground.inertia", self.inertia, 6))
        object.__setattr__(self, "grasp_L", _array("ground.grasp", self.grasp_L, (3,)))
        d = _array("ground.damping", self.damping, (6,))
        if np.any(d < 0.0):
            raise ConfigError("ground.damping", "must be >= 0")
        object.__setattr__(self, "damping", d)


@dataclass(frozen=True)
class TensionBounds:
    """Tension bounds of paper 1, eq. (25): 0 <= t_min <= t <= t_max. Arrays (m,) [N]."""

    t_min: Array
    t_max: Array

    def __post_init__(self) -> None:
        lo = _array("tension_bounds.t_min", self.t_min)
        hi = _array("tension_bounds.t_max", self.t_max)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise ConfigError("tension_bounds", "t_min and t_max must be (m,) arrays of one size")
        if np.any(lo < 0.0):
            raise ConfigError("tension_bounds.t_min", "must be >= 0 (cables only pull)")
        if np.any(lo > hi):
            raise ConfigError("tension_bounds.t_min", f"must be <= tension_bounds.t_max ({lo.tolist()} > {hi.tolist()})")
        object.__setattr__(self, "t_min", lo)
        object.__setattr__(self, "t_max", hi)

    @property
    def t_mid(self) -> Array:
        """t_m = (t_max + t_min) / 2 (paper 1, after eq. (26))."""
        return 0.5 * (self.t_min + self.t_max)


def _gain_vec(name: str, value: Any, n: int) -> Array:
    a = np.full(n, _floats(name, value)) if np.isscalar(value) else _floats(name, value)
    a = _array(name, a, (n,))
    if np.any(a <= 0.0):
        raise ConfigError(name, "gains must be > 0")
    return a


@dataclass(frozen=True)
class Gains:
    """Controller gains.

    K1/K2: task-space damping/stiffness of eq. (23), (6,) [1/s], [1/s^2] for
    [position (3), rotation (3)]; k1/k2: UAV outer loop (27) velocity/position gains (3,);
    kp_att/kd_att: attitude loop (28) gains (3,) [1/s^2], [1/s].
    """

    K1: Array = field(default_factory=lambda: np.full(6, 8.0))
    K2: Array = field(default_factory=lambda: np.full(6, 16.0))
    k1: Array = field(default_factory=lambda: np.full(3, 12.0))
    k2: Array = field(default_factory=lambda: np.full(3, 36.0))
    kp_att: Array = field(default_factory=lambda: np.full(3, 400.0))
    kd_att: Array = field(default_factory=lambda: np.full(3, 40.0))

    def __post_init__(self) -> None:
        for f, n in (("K1", 6), ("K2", 6), ("k1", 3), ("k2", 3), ("kp_att", 3), ("kd_att", 3)):
            object.__setattr__(self, f, _gain_vec(f"gains.{f}", getattr(self, f), n))


@dataclass(frozen=True)
class InitialState:
    """Initial configuration: payload pose and cable directions (Remark 5 needs N(0)).

    p_W (3,) [m]; R_WL (3, 3); n_W (m, 3) unit cable directions from B_i to A_i, world.
    """

    p_W: Array
    R_WL: Array
    n_W: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "p_W", _array("initial.position", self.p_W, (3,)))
        R = _array("initial.orientation", self.R_WL, (3, 3))
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) <= 0:
            raise ConfigError("initial.orientation", "is not a rotation matrix")
        object.__setattr__(self, "R_WL", R)
        n = _floats("initial.cable_directions", self.n_W)
        if n.ndim != 2 or n.shape[1] != 3:
            raise ConfigError("initial.cable_directions", f"expected (m, 3), got {n.shape}")
        norms = np.linalg.norm(n, axis=1)
        if np.any(~np.isfinite(norms)) or np.any(norms < 1e-9):
            raise ConfigError("initial.cable_directions", "zero, NaN or inf direction")
        object.__setattr__(self, "n_W", _array("initial.cable_directions", n / norms[:, None]))


TASK_AXES_ALL = (0, 1, 2, 3, 4, 5)


@dataclass(frozen=True)
class Team:
    """The whole system: payload, m UAVs with one cable each, ground robots, bounds, gains.

    ``task_axes`` selects the n <= 6 controlled components of x = [p (3), rotation (3)]
    (paper 1, footnote I); m >= n is required (footnote II).
    """

    payload: Payload
    uavs: tuple[Uav, ...]
    cable_lengths: Array
    bounds: TensionBounds
    gains: Gains
    initial: InitialState
    ground: tuple[GroundRobot, ...] = ()
    task_axes: tuple[int, ...] = TASK_AXES_ALL
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        m = len(self.payload.attachments_L)
        if len(self.uavs) != m:
            raise ConfigError("uavs", f"{len(self.uavs)} UAVs for {m} attachment points")
        try:
            axes = tuple(int(a) for a in self.task_axes)
        except (TypeError, ValueError):
            raise ConfigError("task_axes", f"must be distinct indices in 0..5, got {self.task_axes!r}") from None
        if len(axes) == 0 or len(set(axes)) != len(axes) or any(a < 0 or a > 5 for a in axes):
            raise ConfigError("task_axes", f"must be distinct indices in 0..5, got {axes}")
        object.__setattr__(self, "task_axes", tuple(sorted(axes)))
        if m < len(axes) and not self.ground:  # ground robots (paper 2) can supply the rest
            raise ConfigError("uavs", f"m = {m} cables < task dimension n = {len(axes)} (task_axes) and no ground_robots")
        rho = _array("cables.length", self.cable_lengths)
        if rho.shape != (m,):
            raise ConfigError("cables.length", f"expected {m} lengths, got shape {rho.shape}")
        if np.any(rho <= 0.0):
            raise ConfigError("cables.length", "must be > 0")
        object.__setattr__(self, "cable_lengths", rho)
        if self.bounds.t_min.shape != (m,):
            raise ConfigError("tension_bounds", f"expected {m} bounds, got {self.bounds.t_min.shape}")
        if self.initial.n_W.shape != (m, 3):
            raise ConfigError("initial.cable_directions", f"expected ({m}, 3)")
        g = _positive("gravity", self.gravity, allow_zero=True)
        object.__setattr__(self, "gravity", g)
        object.__setattr__(self, "uavs", tuple(self.uavs))
        object.__setattr__(self, "ground", tuple(self.ground))

    @property
    def m(self) -> int:
        """Number of UAVs / cables."""
        return len(self.uavs)

    @property
    def n(self) -> int:
        """Task-space dimension."""
        return len(self.task_axes)

    def initial_anchors_W(self) -> Array:
        """Anchor positions a_i (m, 3) [m] of the initial state from eq. (1)."""
        b_W = self.payload.attachments_L @ self.initial.R_WL.T
        return self.initial.p_W + b_W + self.cable_lengths[:, None] * self.initial.n_W


# ---------------------------------------------------------------------------------------------
# YAML / dict loading
# ---------------------------------------------------------------------------------------------
_TOP_KEYS = {
    "payload", "uav", "uavs", "cables", "tension_bounds", "gains", "initial",
    "ground_robots", "task_axes", "gravity",
}


def _section(d: Mapping[str, Any], key: str, allowed: set[str], required: bool = True) -> dict:
    if key not in d:
        if required:
            raise ConfigError(key, "missing section")
        return {}
    sec = d[key]
    if not isinstance(sec, Mapping):
        raise ConfigError(key, f"must be a mapping, got {type(sec).__name__}")
    unknown = set(sec) - allowed
    if unknown:
        raise ConfigError(f"{key}.{sorted(unknown)[0]}", f"unknown field (allowed: {sorted(allowed)})")
    return dict(sec)


def _per_cable(name: str, value: Any, m: int) -> Array:
    if isinstance(value, (int, float)):
        return np.full(m, float(value))
    a = _array(name, value)
    if a.shape != (m,):
        raise ConfigError(name, f"expected a scalar or {m} values, got shape {a.shape}")
    return a


def _require(sec: Mapping[str, Any], prefix: str, key: str) -> Any:
    if key not in sec:
        raise ConfigError(f"{prefix}.{key}", "missing")
    return sec[key]


def _uav_from(sec: Mapping[str, Any], prefix: str) -> Uav:
    """A Uav from its mapping; errors name the field under ``prefix`` (``uavs[3].mass``)."""
    kw = {k: v for k, v in sec.items() if k not in ("inertia", "mass")}
    mass, inertia = _require(sec, prefix, "mass"), _require(sec, prefix, "inertia")
    try:
        return Uav(mass=mass, inertia_diag=inertia, **kw)
    except ConfigError as exc:
        raise ConfigError(f"{prefix}.{exc.field.split('.', 1)[-1]}", exc.message) from None


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a number: {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(name, "is NaN or inf")
    return v


def _directions(init: Mapping[str, Any], b_L: Array, R_WL: Array) -> Array:
    """Cable directions: an explicit list, or generated from the attachment points.

    Generated: each cable is tilted from the vertical by ``cable_tilt_deg`` towards the
    horizontal direction of its attachment point, rotated about the vertical by
    ``+cable_twist_deg`` for even and ``-cable_twist_deg`` for odd cables (a purely radial
    formation gives no yaw authority: b_i x n_i has no vertical component).
    """
    if "cable_directions" in init:
        return _floats("initial.cable_directions", init["cable_directions"])
    tilt = math.radians(_finite("initial.cable_tilt_deg", init.get("cable_tilt_deg", 0.0)))
    twist = math.radians(_finite("initial.cable_twist_deg", init.get("cable_twist_deg", 0.0)))
    n = np.zeros((len(b_L), 3))
    for i, b in enumerate(b_L @ R_WL.T):
        r = np.array([b[0], b[1], 0.0])
        r = r / np.linalg.norm(r) if np.linalg.norm(r) > 1e-9 else np.zeros(3)
        beta = twist if i % 2 == 0 else -twist
        c, s_ = math.cos(beta), math.sin(beta)
        r = np.array([c * r[0] - s_ * r[1], s_ * r[0] + c * r[1], 0.0])
        n[i] = math.cos(tilt) * np.array([0.0, 0.0, 1.0]) + math.sin(tilt) * r
    return n


def team_from_dict(d: Mapping[str, Any]) -> Team:
    """Build a validated :class:`Team` from a plain mapping (the YAML schema, see README)."""
    if not isinstance(d, Mapping):
        raise ConfigError("<root>", "configuration must be a mapping")
    unknown = set(d) - _TOP_KEYS
    if unknown:
        raise ConfigError(sorted(unknown)[0], f"unknown top-level field (allowed: {sorted(_TOP_KEYS)})")
    p = _section(d, "payload", {"mass", "inertia", "com", "attachments"})
    payload = Payload(
        mass=_require(p, "payload", "mass"),
        inertia_com_L=_require(p, "payload", "inertia"),
        com_L=p.get("com", [0.0, 0.0, 0.0]),
        attachments_L=_require(p, "payload", "attachments"),
    )
    m = len(payload.attachments_L)
    uav_keys = {"mass", "inertia", "thrust_min", "thrust_max", "torque_max", "motor_time_constant"}
    if "uavs" in d:
        lst = d["uavs"]
        if not isinstance(lst, Sequence) or isinstance(lst, (str, bytes)):
            raise ConfigError("uavs", "must be a list of UAV mappings")
        template = _section(d, "uav", uav_keys, required=False)
        uavs = []
        for i, u in enumerate(lst):
            if not isinstance(u, Mapping):
                raise ConfigError(f"uavs[{i}]", f"must be a mapping with fields {sorted(uav_keys)}")
            if set(u) - uav_keys:
                raise ConfigError(f"uavs[{i}].{sorted(set(u) - uav_keys)[0]}",
                                  f"unknown field (allowed: {sorted(uav_keys)})")
            uavs.append(_uav_from({**template, **u}, f"uavs[{i}]"))
    else:
        if "uav" not in d:
            raise ConfigError("uav", "missing section (give a uav mapping shared by all, or a uavs list)")
        template = _section(d, "uav", uav_keys)
        uavs = [_uav_from(template, "uav")] * m
    c = _section(d, "cables", {"length"})
    rho = _per_cable("cables.length", _require(c, "cables", "length"), m)
    tb = _section(d, "tension_bounds", {"t_min", "t_max"})
    bounds = TensionBounds(
        t_min=_per_cable("tension_bounds.t_min", _require(tb, "tension_bounds", "t_min"), m),
        t_max=_per_cable("tension_bounds.t_max", _require(tb, "tension_bounds", "t_max"), m),
    )
    gains = Gains(**_section(d, "gains", {"K1", "K2", "k1", "k2", "kp_att", "kd_att"}, required=False))
    init = _section(d, "initial", {"position", "rpy_deg", "cable_directions", "cable_tilt_deg", "cable_twist_deg"}, required=False)
    rpy = _array("initial.rpy_deg", init.get("rpy_deg", [0.0, 0.0, 0.0]), (3,))
    R_WL = rpy_to_rot(np.radians(rpy))
    initial = InitialState(
        p_W=init.get("position", [0.0, 0.0, 0.0]),
        R_WL=R_WL,
        n_W=_directions(init, payload.attachments_L, R_WL),
    )
    ground = []
    for i, g in enumerate(d.get("ground_robots", []) or []):
        ground_keys = {"inertia", "grasp", "damping"}
        if not isinstance(g, Mapping):
            raise ConfigError(f"ground_robots[{i}]", "must be a mapping with inertia, grasp, damping")
        if set(g) - ground_keys:
            raise ConfigError(f"ground_robots[{i}].{sorted(set(g) - ground_keys)[0]}",
                              f"unknown field (allowed: {sorted(ground_keys)})")
        try:
            ground.append(
                GroundRobot(
                    inertia=_require(g, f"ground_robots[{i}]", "inertia"),
                    grasp_L=_require(g, f"ground_robots[{i}]", "grasp"),
                    damping=g.get("damping", np.zeros(6)),
                )
            )
        except ConfigError as exc:
            raise ConfigError(f"ground_robots[{i}].{exc.field.split('.', 1)[-1]}", exc.message) from None
    return Team(
        payload=payload,
        uavs=tuple(uavs),
        cable_lengths=rho,
        bounds=bounds,
        gains=gains,
        initial=initial,
        ground=tuple(ground),
        task_axes=tuple(d.get("task_axes", TASK_AXES_ALL)),
        gravity=d.get("gravity", GRAVITY),
    )


def read_yaml(path: str | Path, hint: str = "") -> Any:
    """The content of a YAML file; ConfigError naming the file when it is missing or invalid
    (``hint`` is appended to the "file not found" message)."""
    import yaml  # local import: only the loaders need PyYAML

    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(str(path), "file not found" + (f" ({hint})" if hint else "")) from None
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), f"invalid YAML: {exc}") from None


def load_team(path: str | Path) -> Team:
    """Load and validate a team from a YAML file (schema: :func:`team_from_dict`)."""
    return team_from_dict(read_yaml(path, "the team file: team_config"))


def default_team_path() -> Path:
    """Path of the packaged default team (the paper's eight quadrotors)."""
    return Path(__file__).with_name("config") / "default_team.yaml"


def default_team() -> Team:
    """The default team: 8 quadrotors, 6-DoF payload, tensions 0.5..10 N (paper 1, Sec. VI)."""
    return load_team(default_team_path())


__all__ = [
    "GRAVITY", "Payload", "Uav", "GroundRobot", "TensionBounds", "Gains", "InitialState", "Team",
    "team_from_dict", "load_team", "default_team", "default_team_path", "read_yaml",
]
