"""Object reference trajectories for the planner (paper 2, Sec. IV, Fig. 3).

The paper gives waypoints and times but no time laws; here every segment is a quintic
rest-to-rest law ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` (zero velocity and acceleration at
both ends), for the position (between waypoints) and for each elementary rotation about a
world axis (``R_o(t) = exp(S(a) beta(t)) R_o(t_0)``). The required object wrench is the inverse
dynamics (10): ``h_{o,d} = M_o vdot_o + n_o``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..geometry import so3_exp

Array = NDArray[np.float64]


def quintic(t: Array, t0: float, t1: float) -> tuple[Array, Array, Array]:
    """Rest-to-rest quintic s, sdot, sddot (each like t) going 0 -> 1 over [t0, t1]."""
    D = t1 - t0
    tau = np.clip((np.asarray(t, dtype=float) - t0) / D, 0.0, 1.0)
    s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
    sd = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / D
    sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / D ** 2
    return s, sd, sdd


@dataclass(frozen=True)
class Segment:
    """Move to ``target`` (3,) [m] over [t0, t1] [s]."""

    t0: float
    t1: float
    target: Array


@dataclass(frozen=True)
class Rotation:
    """Rotate by ``angle`` [rad] about the unit world axis ``axis`` (3,) over [t0, t1] [s]."""

    t0: float
    t1: float
    axis: Array
    angle: float


@dataclass(frozen=True)
class ObjectTrajectory:
    """Piecewise quintic object trajectory starting at p0 (3,) [m], R0 (3, 3), lasting
    ``duration`` [s]. Segments (and rotations) must not overlap each other."""

    p0: Array
    R0: Array
    segments: tuple[Segment, ...]
    rotations: tuple[Rotation, ...]
    duration: float

    def __post_init__(self) -> None:
        for name, items in (("segments", self.segments), ("rotations", self.rotations)):
            prev = 0.0
            for i, s in sorted(enumerate(items), key=lambda e: e[1].t0):  # i: the index in the file
                if not (s.t1 > s.t0 >= 0.0):
                    raise ConfigError(f"trajectory.{name}[{i}].{'t0' if s.t0 < 0.0 else 't1'}",
                                      f"needs 0 <= t0 < t1, got {s.t0}, {s.t1}")
                if s.t0 < prev - 1e-12:
                    raise ConfigError(f"trajectory.{name}[{i}].t0", "overlaps the previous one")
                if s.t1 > self.duration + 1e-9:
                    raise ConfigError(f"trajectory.{name}[{i}].t1", f"ends after the duration {self.duration}")
                prev = s.t1

    def to_dict(self) -> dict[str, Any]:
        """The :func:`trajectory_from_dict` mapping of this trajectory (R0 must be I)."""
        if not np.allclose(self.R0, np.eye(3)):
            raise ValueError("only trajectories starting at R_o = I have a dict form")
        return {"start": self.p0.tolist(), "duration": self.duration,
                "segments": [{"t0": s.t0, "t1": s.t1, "to": s.target.tolist()} for s in self.segments],
                "rotations": [{"t0": r.t0, "t1": r.t1, "axis": r.axis.tolist(), "angle_deg": float(np.degrees(r.angle))}
                              for r in self.rotations]}

    def sample(self, t: Array) -> dict[str, Array]:
        """Object motion at times t (K,): ``p`` (K, 3), ``R`` (K, 3, 3), ``v`` (K, 6) =
        [pdot, omega], ``vdot`` (K, 6), all world frame."""
        t = np.asarray(t, dtype=float)
        p = np.tile(self.p0, (len(t), 1))
        v = np.zeros((len(t), 6))
        a = np.zeros((len(t), 6))
        start = self.p0
        for s in sorted(self.segments, key=lambda s: s.t0):
            q, qd, qdd = quintic(t, s.t0, s.t1)
            p = p + np.outer(q, s.target - start)
            v[:, :3] += np.outer(qd, s.target - start)
            a[:, :3] += np.outer(qdd, s.target - start)
            start = s.target
        R = np.tile(self.R0, (len(t), 1, 1))
        for r in sorted(self.rotations, key=lambda r: r.t0):
            b, bd, bdd = quintic(t, r.t0, r.t1)
            R = np.einsum("kij,kjl->kil", np.array([so3_exp(r.axis * r.angle * x) for x in b]), R)
            v[:, 3:] += np.outer(bd * r.angle, r.axis)
            a[:, 3:] += np.outer(bdd * r.angle, r.axis)
        return {"p": p, "R": R, "v": v, "vdot": a}


def required_wrench(mass: float, inertia_o: Array, g_W: Array, R: Array, v: Array, vdot: Array) -> Array:
    """h_{o,d} = M_o vdot_o + n_o of eqs. (10)-(11), (K, 6) [N, N m; world]: force
    ``m (pddot - g)``, torque ``I_W omegadot + omega x I_W omega`` with ``I_W = R I^o R^T``."""
    I_W = np.einsum("kij,jl,kml->kim", R, inertia_o, R)
    w, wd = v[:, 3:], vdot[:, 3:]
    f = mass * (vdot[:, :3] - g_W)
    tau = np.einsum("kij,kj->ki", I_W, wd) + np.cross(w, np.einsum("kij,kj->ki", I_W, w))
    return np.hstack([f, tau])


def _vec(name: str, value: Any) -> Array:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a numeric vector: {value!r}") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(name, "must be 3 finite numbers")
    return a


def _num(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"not a number: {value!r}") from None
    if not np.isfinite(x):
        raise ConfigError(name, "is NaN or inf")
    return x


def trajectory_from_dict(d: Mapping[str, Any]) -> ObjectTrajectory:
    """``{start: [x, y, z], duration: s, segments: [{t0, t1, to: [x, y, z]}...],
    rotations: [{t0, t1, axis: [x, y, z], angle_deg}...]}`` (see config/plan_case1.yaml)."""
    if not isinstance(d, Mapping):
        raise ConfigError("trajectory", "must be a mapping")
    allowed = {"start", "duration", "segments", "rotations"}
    if set(d) - allowed:
        raise ConfigError(f"trajectory.{sorted(set(d) - allowed)[0]}", f"unknown field (allowed: {sorted(allowed)})")
    duration = _num("trajectory.duration", d.get("duration"))
    if duration <= 0.0:
        raise ConfigError("trajectory.duration", "must be > 0")
    segs: list[Segment] = []
    for i, s in enumerate(_seq(d, "segments")):
        n = f"trajectory.segments[{i}]"
        _keys(n, s, {"t0", "t1", "to"})
        segs.append(Segment(_num(f"{n}.t0", s.get("t0")), _num(f"{n}.t1", s.get("t1")), _vec(f"{n}.to", s.get("to"))))
    rots: list[Rotation] = []
    for i, r in enumerate(_seq(d, "rotations")):
        n = f"trajectory.rotations[{i}]"
        _keys(n, r, {"t0", "t1", "axis", "angle_deg"})
        axis = _vec(f"{n}.axis", r.get("axis"))
        if np.linalg.norm(axis) < 1e-9:
            raise ConfigError(f"{n}.axis", "must be non-zero")
        rots.append(Rotation(_num(f"{n}.t0", r.get("t0")), _num(f"{n}.t1", r.get("t1")),
                             axis / np.linalg.norm(axis), np.radians(_num(f"{n}.angle_deg", r.get("angle_deg")))))
    return ObjectTrajectory(p0=_vec("trajectory.start", d.get("start")), R0=np.eye(3), segments=tuple(segs),
                            rotations=tuple(rots), duration=duration)


def _seq(d: Mapping[str, Any], key: str) -> Sequence[Mapping[str, Any]]:
    lst = d.get(key, []) or []
    if not isinstance(lst, Sequence) or isinstance(lst, (str, bytes)) or not all(isinstance(x, Mapping) for x in lst):
        raise ConfigError(f"trajectory.{key}", "must be a list of mappings")
    return lst


def _keys(name: str, m: Mapping[str, Any], allowed: set[str]) -> None:
    if set(m) - allowed:
        raise ConfigError(f"{name}.{sorted(set(m) - allowed)[0]}", f"unknown field (allowed: {sorted(allowed)})")
    for k in allowed:
        if k not in m:
            raise ConfigError(f"{name}.{k}", "missing")
