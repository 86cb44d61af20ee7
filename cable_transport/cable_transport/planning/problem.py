"""The planning problem of paper 2, eq. (31), as a validated frozen config (YAML).

Schema (``config/plan_case1.yaml`` is the paper's first case study)::

    team: hetero_sec4.yaml        # a HeteroTeam YAML: absolute, next to this file, or packaged
    weights: [0.9, 0.1, 0.0]      # gamma_1, gamma_2, gamma_3 of (29)
    volume: {kind: force_normalized, length: 0.3}   # V(D), see planning.zonotope
    T: 0.05                       # [s] sample time of (31)
    grid: [1217, 161]             # n_phi, n_phidot
    phi: {min: 0.05, max_deg: 90, start: free, end: free}   # [rad] (or *_deg)
    phidot: {max: 2.0, start: 0.0, end: 0.0}                # [rad/s]; start/end: a value or free
    phiddot_max: null             # [rad/s^2], optional
    input_bounds:                 # optional, constraint 4) of (33), on the ground inputs u_g
      ground: {lo: [-30, -30, -30, -5, -5, -5], hi: [30, 30, 30, 5, 5, 5]}  # [N, N m], grasp frame
    formation: {azimuth_deg: [0, -120, 120]}   # theta_i of (34); default: azimuth of r^o_a,i
    trajectory: {...}             # planning.trajectory.trajectory_from_dict

A bad file raises ConfigError naming the field.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..hetero.team import HeteroTeam, load_hetero_team
from ..model import read_yaml
from .allocation import Weights
from .dp import Boundary, Grid
from .formation import default_azimuths
from .trajectory import ObjectTrajectory, trajectory_from_dict
from .trajectory import _num as _finite_number
from .zonotope import KINDS

Array = NDArray[np.float64]

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
CASES = {"case1": CONFIG_DIR / "plan_case1.yaml", "case2": CONFIG_DIR / "plan_case2.yaml"}

_TOP = {"team", "weights", "volume", "T", "grid", "phi", "phidot", "phiddot_max", "formation", "trajectory", "name",
        "input_bounds"}


@dataclass(frozen=True)
class PlanProblem:
    """Everything (31) needs. theta (N_a,) [rad] of (34); phidot_max [rad/s]; phi_min/max [rad];
    ug_lo/ug_hi (6,): bounds of every ground robot's input u_g = M_g vdot_g + h_g [N, N m] in
    its grasp frame (= the object frame up to R^o_g; None = unbounded)."""

    name: str
    team: HeteroTeam
    weights: Weights
    volume_kind: str
    volume_length: float
    T: float
    n_phi: int
    n_phidot: int
    phi_min: float
    phi_max: float
    phidot_max: float
    phiddot_max: float | None
    boundary: Boundary
    theta: Array
    trajectory: ObjectTrajectory
    ug_lo: Array | None = None
    ug_hi: Array | None = None

    def __post_init__(self) -> None:
        if self.phiddot_max is not None and self.n_phidot > 1:
            step = 2.0 * self.phidot_max / (self.n_phidot - 1)
            if self.phiddot_max * self.T < step * (1.0 - 1e-9):
                raise ConfigError("phiddot_max", f"phiddot_max T = {self.phiddot_max * self.T:g} rad/s is below the phidot"
                                  f" grid step {step:g} rad/s, so phidot could never change: refine the phidot grid"
                                  f" (n_phidot >= {int(np.ceil(2 * self.phidot_max / (self.phiddot_max * self.T))) + 1})"
                                  " or raise the bound")

    @property
    def K(self) -> int:
        """Number of samples k = 0..K-1 (t_k = k T, up to the trajectory's duration)."""
        return int(round(self.trajectory.duration / self.T)) + 1

    def grid(self) -> Grid:
        """The (phi, phidot) grid: both uniform, endpoints included."""
        return Grid(np.linspace(self.phi_min, self.phi_max, self.n_phi),
                    np.linspace(-self.phidot_max, self.phidot_max, self.n_phidot), self.T)

    def with_grid(self, n_phi: int, n_phidot: int) -> "PlanProblem":
        """The same problem on another grid (validated)."""
        _grid_check(n_phi, n_phidot)
        return _replace(self, n_phi=n_phi, n_phidot=n_phidot)


def _replace(p: PlanProblem, **kw: Any) -> PlanProblem:
    from dataclasses import replace

    return replace(p, **kw)


def _grid_check(n_phi: Any, n_phidot: Any) -> tuple[int, int]:
    try:
        a, b = int(n_phi), int(n_phidot)
    except (TypeError, ValueError):
        raise ConfigError("grid", f"needs two integers [n_phi, n_phidot], got {n_phi!r}, {n_phidot!r}") from None
    if a < 2 or b < 1:
        raise ConfigError("grid", f"needs n_phi >= 2 and n_phidot >= 1, got [{a}, {b}]")
    if b % 2 == 0:
        raise ConfigError("grid", f"n_phidot must be odd so that phidot = 0 is on the grid, got {b}")
    return a, b


def _num(name: str, v: Any, lo: float | None = None, strict: bool = False) -> float:
    x = _finite_number(name, v)
    if lo is not None and (x < lo or (strict and x == lo)):
        raise ConfigError(name, f"must be {'>' if strict else '>='} {lo}, got {x}")
    return x


def _angle(sec: Mapping[str, Any], prefix: str, key: str, default: Any = None) -> Any:
    if key in sec and f"{key}_deg" in sec:
        raise ConfigError(f"{prefix}.{key}", f"give {key} or {key}_deg, not both")
    if f"{key}_deg" in sec:
        v = sec[f"{key}_deg"]
        return v if v in (None, "free") else math.radians(_num(f"{prefix}.{key}_deg", v))
    return sec.get(key, default)


def _free(name: str, v: Any) -> float | None:
    return None if v in (None, "free") else _num(name, v)


def _section(d: Mapping[str, Any], key: str, allowed: set[str]) -> Mapping[str, Any]:
    sec = d.get(key, {}) or {}
    if not isinstance(sec, Mapping):
        raise ConfigError(key, "must be a mapping")
    if set(sec) - allowed:
        raise ConfigError(f"{key}.{sorted(set(sec) - allowed)[0]}", f"unknown field (allowed: {sorted(allowed)})")
    return sec


def problem_from_dict(d: Mapping[str, Any], base: Path = CONFIG_DIR) -> PlanProblem:
    """Build a validated :class:`PlanProblem`; ``team`` paths are relative to ``base``."""
    if not isinstance(d, Mapping):
        raise ConfigError("<root>", "configuration must be a mapping")
    if set(d) - _TOP:
        raise ConfigError(sorted(set(d) - _TOP)[0], f"unknown top-level field (allowed: {sorted(_TOP)})")
    plan_name = d.get("name", "plan")
    if not isinstance(plan_name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", plan_name):
        raise ConfigError("name", f"must be a file-name stem (letters, digits, _ . -), got {plan_name!r}")
    if "team" not in d:
        raise ConfigError("team", "missing (path of a team YAML)")
    tp = Path(str(d["team"]))
    if not tp.is_absolute():  # next to the problem file, else a packaged team (config/)
        tp = base / tp if (base / tp).exists() or not (CONFIG_DIR / tp).exists() else CONFIG_DIR / tp
    try:
        team = load_hetero_team(tp)
    except ConfigError as exc:
        if exc.field == str(tp):  # the file itself: missing or not YAML
            raise ConfigError("team", f"{tp}: {exc.message}") from None
        raise
    wts = d.get("weights")
    if not isinstance(wts, (list, tuple)) or len(wts) != 3:
        raise ConfigError("weights", f"needs three numbers [gamma_1, gamma_2, gamma_3], got {wts!r}")
    g = [_num(f"weights[{i}]", x, 0.0) for i, x in enumerate(wts)]
    if g[0] + g[1] <= 0.0:
        raise ConfigError("weights", "gamma_1 + gamma_2 must be > 0 (otherwise the load split is undefined)")
    vol = _section(d, "volume", {"kind", "length"})
    kind = vol.get("kind", "force")
    if kind not in KINDS:
        raise ConfigError("volume.kind", f"unknown volume {kind!r} (allowed: {list(KINDS)})")
    length = _num("volume.length", vol.get("length", float(np.max(np.linalg.norm(team.r_a_o, axis=1)))), 0.0, True)
    T = _num("T", d.get("T"), 0.0, True)
    grid = d.get("grid", [1217, 161])
    if not isinstance(grid, (list, tuple)) or len(grid) != 2:
        raise ConfigError("grid", f"needs [n_phi, n_phidot], got {grid!r}")
    n_phi, n_phidot = _grid_check(*grid)
    ph = _section(d, "phi", {"min", "max", "min_deg", "max_deg", "start", "end", "start_deg", "end_deg"})
    def phi_name(key: str) -> str:  # the key the file used: phi.<key> or phi.<key>_deg
        return f"phi.{key}_deg" if f"{key}_deg" in ph else f"phi.{key}"

    phi_min = _num(phi_name("min"), _angle(ph, "phi", "min", 0.05))
    phi_max = _num(phi_name("max"), _angle(ph, "phi", "max", math.pi / 2))
    if not phi_min < phi_max:
        raise ConfigError(phi_name("min"), f"must be < {phi_name('max')} ({phi_min} >= {phi_max} rad)")
    pd = _section(d, "phidot", {"max", "start", "end"})
    phidot_max = _num("phidot.max", pd.get("max", 2.0), 0.0, True)
    pdd = d.get("phiddot_max")
    pdd = None if pdd is None else _num("phiddot_max", pdd, 0.0, True)
    bc = Boundary(phi0=_free(phi_name("start"), _angle(ph, "phi", "start", "free")),
                  phif=_free(phi_name("end"), _angle(ph, "phi", "end", "free")),
                  phidot0=_free("phidot.start", pd.get("start", 0.0)),
                  phidotf=_free("phidot.end", pd.get("end", 0.0)))
    for name, v in ((phi_name("start"), bc.phi0), (phi_name("end"), bc.phif)):
        if v is not None and not phi_min <= v <= phi_max:
            raise ConfigError(name, f"{v} rad is outside [phi.min, phi.max] = [{phi_min}, {phi_max}] rad")
    for name, v in (("phidot.start", bc.phidot0), ("phidot.end", bc.phidotf)):
        if v is not None and abs(v) > phidot_max:
            raise ConfigError(name, f"|{v}| exceeds phidot.max = {phidot_max}")
    fm = _section(d, "formation", {"azimuth_deg"})
    if "azimuth_deg" in fm:
        az = fm["azimuth_deg"]
        if not isinstance(az, (list, tuple)) or len(az) != team.n_a:
            raise ConfigError("formation.azimuth_deg", f"needs {team.n_a} angles, one per UAV")
        theta = np.radians([_num(f"formation.azimuth_deg[{i}]", a) for i, a in enumerate(az)])
    else:
        theta = default_azimuths(team.r_a_o)
    ib = _section(d, "input_bounds", {"ground", "uav"})
    if "uav" in ib:
        raise ConfigError("input_bounds.uav", "bounds on the UAV inputs are not supported: the thrusts absorb the "
                          "UAVs' accelerations, so they would make l depend on phidot and phiddot (docs/PAPER2_RESULTS.md)")
    ug_lo = ug_hi = None
    if "ground" in ib:
        gb = _section({"input_bounds.ground": ib["ground"]}, "input_bounds.ground", {"lo", "hi"}) \
            if isinstance(ib["ground"], Mapping) else None
        if gb is None:
            raise ConfigError("input_bounds.ground", "needs lo and hi, 6 numbers each")
        for key in ("lo", "hi"):
            if key not in gb:
                raise ConfigError(f"input_bounds.ground.{key}", "missing (lo and hi, 6 numbers each)")
        ug = []
        for key in ("lo", "hi"):
            v = gb[key]
            if not isinstance(v, (list, tuple)) or len(v) != 6:
                raise ConfigError(f"input_bounds.ground.{key}", "needs 6 numbers [fx, fy, fz, tx, ty, tz]")
            ug.append(np.array([_num(f"input_bounds.ground.{key}[{i}]", x) for i, x in enumerate(v)]))
        ug_lo, ug_hi = ug
        if np.any(ug_lo > ug_hi):
            raise ConfigError("input_bounds.ground.lo", "must be <= hi")
        if team.n_g == 0:
            raise ConfigError("input_bounds.ground", "the team has no ground robots")
    return PlanProblem(
        name=plan_name, ug_lo=ug_lo, ug_hi=ug_hi, team=team, weights=Weights(*g), volume_kind=kind, volume_length=length,
        T=T, n_phi=n_phi, n_phidot=n_phidot, phi_min=phi_min, phi_max=phi_max, phidot_max=phidot_max,
        phiddot_max=pdd, boundary=bc, theta=theta, trajectory=trajectory_from_dict(d.get("trajectory")),
    )


def load_problem(path_or_case: str | Path) -> PlanProblem:
    """A problem from ``case1`` / ``case2`` (paper 2, Sec. IV-A/B) or a YAML path."""
    path = CASES.get(str(path_or_case), Path(path_or_case))
    data = read_yaml(path, "give case1, case2 or a YAML path")
    if isinstance(data, Mapping) and "name" not in data:
        data = {**data, "name": Path(path).stem.replace("plan_", "")}
    return problem_from_dict(data, Path(path).resolve().parent)
