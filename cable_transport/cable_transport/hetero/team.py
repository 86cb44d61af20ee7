"""Team of paper 2 (Lippi & Marino 2018, Sec. II and IV): N_a UAVs on cables, N_g ground
manipulators rigidly grasping the object, and the object itself.

Vectors follow the paper's convention (Sec. II, list after Fig. 1): ``r_a_o`` of UAV i is
r^o_{a,i}, the vector *from the cable's attach point to the object's centre of mass*, in the
object frame Sigma_o; ``r_g_o`` of ground robot i is r^o_{g,i}, from the end-effector contact
point to the centre of mass. So the attach point is at ``p_o - R_o r^o_{a,i}`` (eq. (2)).

Every dataclass is frozen and validated at construction; a bad value raises
:class:`~cable_transport.errors.ConfigError` naming the field (e.g. ``uavs[2].cable_length``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..geometry import rpy_to_rot
from ..model import GRAVITY, TensionBounds, _array, _inertia, _per_cable, _positive, _section, read_yaml

Array = NDArray[np.float64]


def _rotation(name: str, value: Any) -> Array:
    R = _array(name, value, (3, 3))
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0.0:
        raise ConfigError(name, "is not a proper rotation matrix (R^T R = I, det R = +1)")
    return R


@dataclass(frozen=True)
class AerialRobot:
    """Quadrotor on a cable, eqs. (3)-(6).

    mass: m_{a,i} [kg]; inertia_B: I^{a,i}_{a,i} (3, 3) [kg m^2] in the body frame (a (3,)
    diagonal is accepted); cable_length: l_i [m]; r_a_o: r^o_{a,i} (3,) [m], attach point ->
    object centre of mass, object frame.
    """

    mass: float
    inertia_B: Array
    cable_length: float
    r_a_o: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _positive("mass", self.mass))
        object.__setattr__(self, "inertia_B", _inertia("inertia", self.inertia_B))
        object.__setattr__(self, "cable_length", _positive("cable_length", self.cable_length))
        object.__setattr__(self, "r_a_o", _array("r", self.r_a_o, (3,)))


@dataclass(frozen=True)
class GroundManipulator:
    """Ground manipulator's end-effector with imposed impedance, eq. (1): M_g vdot_g = u_g - h_g.

    inertia: M_{g,i} (6, 6) [kg, kg m^2] on v_g = [pdot; omega] (a (6,) diagonal is accepted);
    r_g_o: r^o_{g,i} (3,) [m], contact point -> object centre of mass, object frame;
    R_og: R^o_{g,i} (3, 3), the constant grasp orientation of Sigma_{g,i} in Sigma_o (eq. (19)).
    """

    inertia: Array
    r_g_o: Array
    R_og: Array = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", _inertia("inertia", self.inertia, 6))
        object.__setattr__(self, "r_g_o", _array("r", self.r_g_o, (3,)))
        object.__setattr__(self, "R_og", _rotation("R", self.R_og))


@dataclass(frozen=True)
class RigidObject:
    """The transported object, eqs. (9)-(11): mass m_o [kg], inertia I^o_o (3, 3) [kg m^2] about
    its centre of mass in the object frame."""

    mass: float
    inertia_o: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _positive("object.mass", self.mass))
        object.__setattr__(self, "inertia_o", _inertia("object.inertia", self.inertia_o))


@dataclass(frozen=True)
class HeteroTeam:
    """N_a UAVs, N_g ground manipulators, the object, the cable tension bounds (15) and g.

    gravity: |g| [m/s^2]; the gravity vector is g = [0, 0, -gravity] in Sigma_w.
    """

    obj: RigidObject
    uavs: tuple[AerialRobot, ...]
    ground: tuple[GroundManipulator, ...]
    bounds: TensionBounds
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        if len(self.uavs) < 1:
            raise ConfigError("uavs", "at least one UAV is needed")
        if self.bounds.t_min.shape != (len(self.uavs),):
            raise ConfigError("tension_bounds", f"need {len(self.uavs)} bounds, one per cable")
        object.__setattr__(self, "gravity", _positive("gravity", self.gravity, allow_zero=True))

    @property
    def n_a(self) -> int:
        """N_a, the number of UAVs (cables)."""
        return len(self.uavs)

    @property
    def n_g(self) -> int:
        """N_g, the number of ground manipulators."""
        return len(self.ground)

    @property
    def g_W(self) -> Array:
        """Gravity vector g (3,) [m/s^2; world], pointing downwards."""
        return np.array([0.0, 0.0, -self.gravity])

    @property
    def r_a_o(self) -> Array:
        """r^o_{a,i} stacked (N_a, 3) [m]."""
        return np.array([u.r_a_o for u in self.uavs]).reshape(-1, 3)

    @property
    def r_g_o(self) -> Array:
        """r^o_{g,i} stacked (N_g, 3) [m]."""
        return np.array([g.r_g_o for g in self.ground]).reshape(-1, 3)

    @property
    def cable_lengths(self) -> Array:
        """l_i (N_a,) [m]."""
        return np.array([u.cable_length for u in self.uavs])


_UAV_KEYS = {"mass", "inertia", "cable_length", "r"}
_GROUND_KEYS = {"inertia", "r", "R", "rpy_deg"}
_TOP_KEYS = {"object", "uav", "uavs", "ground_robots", "tension_bounds", "gravity"}


def _prefixed(prefix: str, fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except ConfigError as exc:
        raise ConfigError(f"{prefix}.{exc.field.split('.')[-1]}", exc.message) from None
    except TypeError as exc:
        raise ConfigError(prefix, str(exc)) from None


def _require(sec: Mapping[str, Any], prefix: str, key: str) -> Any:
    if key not in sec:
        raise ConfigError(f"{prefix}.{key}", "missing")
    return sec[key]


def _mapping_list(d: Mapping[str, Any], key: str) -> Sequence[Any]:
    lst = d.get(key, []) or []
    if not isinstance(lst, Sequence) or isinstance(lst, (str, bytes)):
        raise ConfigError(key, "must be a list of mappings")
    return lst


def hetero_team_from_dict(d: Mapping[str, Any]) -> HeteroTeam:
    """Build a validated :class:`HeteroTeam` from a mapping (the YAML schema, see
    ``config/hetero_sec4.yaml``): ``object``, ``uavs`` (each ``mass``, ``inertia``,
    ``cable_length``, ``r``; a ``uav`` mapping gives shared defaults), ``ground_robots`` (each
    ``inertia``, ``r`` and optionally ``R`` or ``rpy_deg``), ``tension_bounds``, ``gravity``."""
    if not isinstance(d, Mapping):
        raise ConfigError("<root>", "configuration must be a mapping")
    unknown = set(d) - _TOP_KEYS
    if unknown:
        raise ConfigError(sorted(unknown)[0], f"unknown top-level field (allowed: {sorted(_TOP_KEYS)})")
    o = _section(d, "object", {"mass", "inertia"})
    obj = RigidObject(mass=_require(o, "object", "mass"), inertia_o=_require(o, "object", "inertia"))
    template = _section(d, "uav", _UAV_KEYS, required=False)
    uavs = []
    for i, u in enumerate(_mapping_list(d, "uavs")):
        p = f"uavs[{i}]"
        if not isinstance(u, Mapping):
            raise ConfigError(p, "must be a mapping")
        if set(u) - _UAV_KEYS:
            raise ConfigError(f"{p}.{sorted(set(u) - _UAV_KEYS)[0]}", f"unknown field (allowed: {sorted(_UAV_KEYS)})")
        s = {**template, **u}
        try:
            uavs.append(_prefixed(p, AerialRobot, mass=_require(s, p, "mass"), inertia_B=_require(s, p, "inertia"),
                                  cable_length=_require(s, p, "cable_length"), r_a_o=_require(s, p, "r")))
        except ConfigError as exc:
            key = exc.field.rsplit(".", 1)[-1]
            if key in template and key not in u:  # the shared value is the bad one
                raise ConfigError(f"uav.{key}", f"{exc.message} (the uav mapping shared by every UAV)") from None
            if exc.message == "missing":
                raise ConfigError(exc.field, f"missing (give it here or in the shared uav.{key})") from None
            raise
    ground = []
    for i, g in enumerate(_mapping_list(d, "ground_robots")):
        p = f"ground_robots[{i}]"
        if not isinstance(g, Mapping):
            raise ConfigError(p, "must be a mapping")
        if set(g) - _GROUND_KEYS:
            raise ConfigError(f"{p}.{sorted(set(g) - _GROUND_KEYS)[0]}", f"unknown field (allowed: {sorted(_GROUND_KEYS)})")
        if "R" in g and "rpy_deg" in g:
            raise ConfigError(f"{p}.R", "give R or rpy_deg, not both")
        R = g["R"] if "R" in g else rpy_to_rot(np.radians(_prefixed(p, _array, "rpy_deg", g.get("rpy_deg", [0, 0, 0]), (3,))))
        ground.append(_prefixed(p, GroundManipulator, inertia=_require(g, p, "inertia"), r_g_o=_require(g, p, "r"), R_og=R))
    if not uavs:
        raise ConfigError("uavs", "missing or empty: at least one UAV is needed")
    tb = _section(d, "tension_bounds", {"t_min", "t_max"})
    n = len(uavs)
    bounds = TensionBounds(
        t_min=_per_cable("tension_bounds.t_min", _require(tb, "tension_bounds", "t_min"), n),
        t_max=_per_cable("tension_bounds.t_max", _require(tb, "tension_bounds", "t_max"), n),
    )
    return HeteroTeam(obj=obj, uavs=tuple(uavs), ground=tuple(ground), bounds=bounds,
                      gravity=d.get("gravity", GRAVITY))


def load_hetero_team(path: str | Path) -> HeteroTeam:
    """Load and validate a :class:`HeteroTeam` from a YAML file."""
    return hetero_team_from_dict(read_yaml(path))


def sec4_team_path() -> Path:
    """Path of the packaged team of paper 2, Sec. IV (3 UAVs, 2 ground robots, the cylinder)."""
    return Path(__file__).resolve().parent.parent / "config" / "hetero_sec4.yaml"


def sec4_team() -> HeteroTeam:
    """The team of paper 2, Sec. IV."""
    return load_hetero_team(sec4_team_path())


__all__ = ["AerialRobot", "GroundManipulator", "RigidObject", "HeteroTeam", "hetero_team_from_dict",
           "load_hetero_team", "sec4_team", "sec4_team_path"]
