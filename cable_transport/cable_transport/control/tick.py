"""Whole-team controller tick (paper 1, Sec. V): task space (23) -> tension distribution
(24)-(26) -> anchor references (Prop. 1 + internal motion, Remark 5) -> UAV outer loops (27).

Pure: all state (the integrated reference formation N_d, the tension solver's warm token and
last status) is passed in and returned in :class:`ControllerState`.

Design choices (documented):

* Anchor references come from the payload REFERENCE (p_d, R_d, xdot_d, xddot_d) and the
  reference formation N_d integrated along it (Remark 5, :func:`formation_step`), so
  (chi_d, chidot_d, chiddot_d) is a consistent trajectory of (2) with rho fixed: the anchors
  never ask for a cable length change, whatever the tracking errors are.
* The desired tensions t_d use the geometry J_R of the CURRENT measured cable directions
  (from the measured anchors and payload pose via (1)) and payload pose: the wrench the
  payload actually feels is J_R(measured)^T t, so that is the matrix to invert in (24).
* The cable-force feed-forward ``n_i t_d,i`` of each UAV's outer loop uses the measured cable
  direction as well (the UAV feels ``-n_i t_i`` along the actual cable, eq. (20)), and only
  while the cable carries load: given the measured tensions, a slack cable gets none (uav.py,
  "Slack cables"); the outer loops are tilt-limited (uav.TILT_MAX_RAD).
* tension solver: "fast" (default, warm-started), "clarabel" (reference QP) or "pinv"
  (paper baseline lambda = 0); the pinv baseline is always returned for comparison (Fig. 4i).
  The baseline ``t = W^+ f_d`` is computed as ``W^T (W W^T)^-1 f_d`` from one Cholesky
  factorisation of the n x n matrix ``W W^T`` (plus one refinement step) when W has full,
  well-conditioned row rank, and by :func:`tension.distribute_pinv` (lstsq) otherwise: same
  TensionResult, t equal to lstsq's to 1e-9 (relative above 1 N; ~1e-13 for the team
  geometries) (tests/unit/test_tick_fast_path.py).

Cost (bench/bench_controller_tick.py, m = 8): everything is batched over (m, 3) arrays; the
per-UAV ``setpoints`` / ``commands`` objects are only built when a caller reads them; team
constants (UAV parameters, gains, bounds) are gathered once per Team object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import kinematics as kin
from .._vec import cross_rows, memo
from ..model import Team
from . import tension as tension_mod
from .task_space import PayloadReference, PayloadStateEstimate, TaskSpaceOutput, task_space_wrench
from .uav import (TILT_MAX_RAD, AnchorSetpoint, ThrustAttitude, UavState, attitude_control_batch,
                  position_control_batch)

try:  # LAPACK Cholesky without numpy.linalg's per-call overhead
    from scipy.linalg.lapack import dpocon as _dpocon
    from scipy.linalg.lapack import dpotrf as _dpotrf
    from scipy.linalg.lapack import dpotrs as _dpotrs
except ImportError:  # pragma: no cover - scipy is a dependency of clarabel
    _dpotrf = _dpotrs = _dpocon = None

Array = NDArray[np.float64]

SOLVERS = ("fast", "clarabel", "pinv")

#: reciprocal condition number of W W^T (LAPACK dpocon estimate) above which the pinv baseline
#: uses the Cholesky route; below it (cond(W) >~ 1e4, or rank deficient) lstsq is used [-]
PINV_CHOL_RCOND: float = 1e-8


@dataclass(frozen=True)
class ControllerState:
    """formation: reference cable directions N_d; warm: tension solver warm token (opaque);
    last_status: TensionStatus of the previous tick (-1 before the first)."""

    formation: kin.FormationState
    warm: Optional[tuple] = None
    last_status: int = -1


def initial_controller_state(team: Team) -> ControllerState:
    """Controller state at the team's initial formation (team.initial.n_W)."""
    return ControllerState(formation=kin.FormationState(np.array(team.initial.n_W)))


@dataclass(frozen=True)
class TickOutput:
    """Result of one tick.

    wrench: TaskSpaceOutput (f_d, errors); tension: TensionResult of the selected solver;
    baseline: TensionResult of pinv (eq. (26) with lambda = 0); setpoints / commands: per-UAV
    AnchorSetpoint / ThrustAttitude lists (built on first access from the arrays); arrays for
    batched consumers: thrust (m,) [N], R_d (m, 3, 3), omega_d_B (m, 3), torque_B (m, 3) or
    None (direct-torque mode only), n_meas_W (m, 3) measured cable directions, a_d_W / v_d_W /
    acc_d_W (m, 3) anchor refs, yaw (m,) [rad] setpoint headings.
    """

    wrench: TaskSpaceOutput
    tension: object
    baseline: object
    thrust: Array
    R_d: Array
    omega_d_B: Array
    torque_B: Optional[Array]
    n_meas_W: Array
    a_d_W: Array
    v_d_W: Array
    acc_d_W: Array
    yaw: Array

    @property
    def baseline_tensions(self) -> Array:
        """t of the pinv baseline (m,) [N]."""
        return self.baseline.t

    @cached_property
    def setpoints(self) -> list:
        """Per-UAV AnchorSetpoint (a_d, v_d, acc_d, MEASURED n, t_d,i of the solver, yaw)."""
        t = np.asarray(self.tension.t, dtype=float).tolist()
        yaw = self.yaw.tolist()
        a, v, acc, n = self.a_d_W, self.v_d_W, self.acc_d_W, self.n_meas_W
        return [AnchorSetpoint(a[i], v[i], acc[i], n[i], t[i], yaw[i]) for i in range(len(t))]

    @cached_property
    def commands(self) -> list:
        """Per-UAV ThrustAttitude (thrust, R_d, omega_d_B) of the outer loops (27)."""
        th = self.thrust.tolist()
        return [ThrustAttitude(th[i], self.R_d[i], self.omega_d_B[i]) for i in range(len(th))]


@dataclass(frozen=True)
class _TeamConst:
    """Per-Team constants of the tick, gathered once (Team is frozen, its arrays read-only)."""

    m: int
    axes: Optional[list]  # task rows of W, None when all six
    b_L: Array
    rho: Array
    mass: Array
    thrust_min: Array
    thrust_max: Array
    J: Array
    torque_max: Array
    t_min: Array
    t_max: Array
    t_min_l: list
    t_max_l: list
    zeros_m: Array


def _uav_params(team: Team) -> tuple:
    u = team.uavs
    return (
        np.array([x.mass for x in u]),
        np.array([x.thrust_min for x in u]),
        np.array([x.thrust_max for x in u]),
        np.array([x.inertia_diag for x in u]),
        np.array([x.torque_max for x in u]),
    )


def _team_const(team: Team) -> _TeamConst:
    mass, tmin, tmax, J, tqmax = _uav_params(team)
    axes = list(team.task_axes)
    lo = np.array(team.bounds.t_min, dtype=float)
    hi = np.array(team.bounds.t_max, dtype=float)
    zeros = np.zeros(team.m)
    for a in (mass, tmin, tmax, J, tqmax, lo, hi, zeros):
        a.setflags(write=False)
    return _TeamConst(
        m=team.m, axes=None if axes == list(range(6)) else axes, b_L=team.payload.attachments_L,
        rho=team.cable_lengths, mass=mass, thrust_min=tmin, thrust_max=tmax, J=J,
        torque_max=tqmax, t_min=lo, t_max=hi, t_min_l=lo.tolist(), t_max_l=hi.tolist(),
        zeros_m=zeros,
    )


def pinv_baseline(W: Array, f_d: Array, t_min: Array, t_max: Array) -> object:
    """Paper 1 baseline, eq. (26) with lambda = 0: ``t = W^+ f_d`` (minimum norm), NOT clipped.

    Same TensionResult as :func:`tension.distribute_pinv` (status OPTIMAL inside the bounds
    (25), BOUNDS_VIOLATED outside; residual ||W t - f_d||; per-cable signs), computed for a
    full-row-rank W (n, m) as ``t = W^T y`` with ``(W W^T) y = f_d`` by one Cholesky
    factorisation of the n x n normal matrix, reused for one step of iterative refinement.
    Falls back to distribute_pinv (lstsq) when W W^T is not numerically SPD with reciprocal
    condition number > PINV_CHOL_RCOND, or W / f_d are not finite. t_min, t_max (m,) [N].
    """
    W = np.asarray(W, dtype=float)
    f = np.asarray(f_d, dtype=float)
    lo = np.asarray(t_min, dtype=float)
    hi = np.asarray(t_max, dtype=float)
    n, m = W.shape if W.ndim == 2 else (0, 0)
    if _dpotrf is None or n == 0 or n > m or f.shape != (n,) or lo.shape != (m,) or hi.shape != (m,):
        return tension_mod.distribute_pinv(W, f, lo, hi)
    # non-finite W or f_d: NaN/inf reach rcond (NaN fails the test) or the residual (checked)
    M = W @ W.T
    c, info = _dpotrf(M)
    if info != 0:
        return tension_mod.distribute_pinv(W, f, lo, hi)
    rcond, info = _dpocon(c, float(np.abs(M).sum(axis=0).max()))
    if info != 0 or not rcond > PINV_CHOL_RCOND:
        return tension_mod.distribute_pinv(W, f, lo, hi)
    t = W.T @ _dpotrs(c, f)[0]
    r = f - W @ t
    t += W.T @ _dpotrs(c, r)[0]  # one refinement step: error ~ eps cond(W) like lstsq
    r = W @ t
    r -= f
    res = math.sqrt(float(r @ r))
    if not math.isfinite(res):
        return tension_mod.distribute_pinv(W, f, lo, hi)
    tl, lol, hil = t.tolist(), lo.tolist(), hi.tolist()
    s = tuple(int(x > h) - int(x < l) for x, l, h in zip(tl, lol, hil))
    inside = not any(s)
    status = tension_mod.TensionStatus.OPTIMAL if inside else tension_mod.TensionStatus.BOUNDS_VIOLATED
    return tension_mod.TensionResult(t, status, res, s, 0, "pinv")


def controller_tick(
    team: Team,
    ctrl_state: ControllerState,
    payload_state: PayloadStateEstimate,
    uav_states: Sequence[UavState],
    reference: PayloadReference,
    mode: int,
    alpha: float,
    dt: float,
    solver: str = "fast",
    *,
    alpha_dot: float = 0.0,
    uav_yaw: Optional[Array] = None,
    compute_torque: bool = False,
    tension_meas: Optional[Array] = None,
    tilt_max: Optional[float] = TILT_MAX_RAD,
) -> tuple[ControllerState, TickOutput]:
    """One controller tick (module docstring). mode: kin.InternalMotionMode; alpha [rad/s]
    shrink(>0)/bloom(<0) rate of (29); dt [s] tick period (advances N_d); solver in SOLVERS.
    ``tension_meas`` (m,) [N]: the measured cable tensions of the tick (the simulator's
    StepInfo.tension of the last tick, /sim/state's cable_tension); they gate each UAV's cable
    feed-forward (uav.feedforward_tension: none for a slack cable); None: not gated (the
    paper's taut cables, A2). ``tilt_max`` [rad]: tilt limit of the outer loops (uav.py,
    "Slack cables"; None: none).

    With ``compute_torque`` the attitude loop is also run (UavInputs mode 1: thrust + torque).
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    C = memo(team, "controller_tick", _team_const)
    g = team.gravity
    gains = team.gains
    # 1) task space (23) on the measured state
    ts = task_space_wrench(team.payload, gains, payload_state, reference, g)
    # 2) tension distribution with the CURRENT measured geometry: n_i from (1), W = J_R^T (12)
    a_meas = np.array([s.a_W for s in uav_states], dtype=float)
    v_meas = np.array([s.v_W for s in uav_states], dtype=float)
    R_meas = np.array([s.R_WB for s in uav_states], dtype=float)
    b_W = kin.attachment_vectors_W(payload_state.R_WL, C.b_L)
    l = a_meas - payload_state.p_W
    l -= b_W
    ln = np.sqrt((l * l).sum(axis=1))
    n_meas = l / np.where(ln > 1e-12, ln, 1.0)[:, None]
    W = np.empty((6, C.m))
    W[:3] = n_meas.T
    W[3:] = cross_rows(b_W, n_meas).T
    f_d = ts.wrench_W
    if C.axes is not None:
        W = W[C.axes]
        f_d = f_d[C.axes]
    lo, hi = C.t_min, C.t_max
    baseline = pinv_baseline(W, f_d, lo, hi)
    if solver == "fast":
        res = tension_mod.distribute_fast(W, f_d, lo, hi, warm=ctrl_state.warm)
    elif solver == "clarabel":
        res = tension_mod.distribute_clarabel(W, f_d, lo, hi)
    else:
        res = baseline
    t_d = np.asarray(res.t, dtype=float)
    # 3) anchor references from the payload reference and the reference formation N_d
    n_d = ctrl_state.formation.n_W
    w_d = np.asarray(reference.omega_W, dtype=float)
    wd_d = np.asarray(reference.omegadot_W, dtype=float)
    ndot, nddot = kin.internal_motion(mode, n_d, alpha, w_d, wd_d, alpha_dot)
    xdot_d = np.empty(6)
    xdot_d[:3] = reference.v_W
    xdot_d[3:] = w_d
    xddot_d = np.empty(6)
    xddot_d[:3] = reference.a_W
    xddot_d[3:] = wd_d
    a_d, v_d, acc_d = kin.anchor_kinematics(
        reference.p_W, reference.R_WL, xdot_d, xddot_d, C.b_L, C.rho, n_d, ndot, nddot
    )
    formation = kin.formation_step(ctrl_state.formation, mode, alpha, w_d, wd_d, dt, alpha_dot)
    # 4) UAV outer loops (27), batched
    yaw = C.zeros_m if uav_yaw is None else np.asarray(uav_yaw, dtype=float)
    thrust, R_d, w_dB = position_control_batch(
        C.mass, gains.k1, gains.k2, a_meas, v_meas, R_meas, a_d, v_d, acc_d,
        n_meas, t_d, yaw, C.thrust_min, C.thrust_max, g, tension_meas=tension_meas, tilt_max=tilt_max,
    )
    torque = None
    if compute_torque:
        w_meas = np.array([s.omega_B for s in uav_states], dtype=float)
        torque = attitude_control_batch(
            C.J, gains.kp_att, gains.kd_att, R_meas, w_meas, R_d, w_dB, C.torque_max
        )
    new_state = ControllerState(
        formation=formation,
        warm=res.active_set if solver == "fast" else ctrl_state.warm,
        last_status=int(res.status),
    )
    out = TickOutput(
        wrench=ts, tension=res, baseline=baseline, thrust=thrust, R_d=R_d, omega_d_B=w_dB,
        torque_B=torque, n_meas_W=n_meas, a_d_W=a_d, v_d_W=v_d, acc_d_W=acc_d, yaw=yaw,
    )
    return new_state, out


__all__ = [
    "ControllerState", "TickOutput", "initial_controller_state", "controller_tick", "pinv_baseline",
    "SOLVERS", "PINV_CHOL_RCOND",
]
