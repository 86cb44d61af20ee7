"""Executing a paper-2 plan closed loop: the pieces the node graph needs, as pure functions.

Paper 2 stops at an offline plan (phi(t) and the load split). Executing it takes:

* :class:`PlanFollower`: the object reference (the plan's trajectory, exact quintics) and the
  planned formation phi(t), phidot(t), phiddot(t) at any time, from a ``.plan.json`` document
  (``ct_plan``). phi is a C2 cubic spline through the plan's samples phi_k with the plan's end
  slopes (phidot = 0 at rest), so the UAVs get continuous accelerations.
* :func:`planned_anchors`: the UAV anchor references of the planned formation: cable
  directions ``n_i = R_o c^o_i(phi)`` of (34) with their derivatives, anchors by paper 1's
  Prop. 1, ``a_i = p + R b_i + l_i n_i``.
* :func:`allocate`: the online load split, the reduced QP (33) of
  :mod:`cable_transport.planning.allocation` at the measured cable directions and object
  orientation, for the task-space controller's desired object wrench: cable tensions and the
  ground robots' grasp wrenches h_g (minimum norm).
* :func:`ground_inputs`: each ground robot's command ``u_g = h_g,d + M_g vdot_g,d + D_g v_g``
  (eq. (1) inverted: the impedance's own inertia and damping compensated, the wrench it must
  exert on the object added).
* :func:`hetero_team_from_team`: the paper-2 view (:class:`HeteroTeam`) of a paper-1
  :class:`~cable_transport.model.Team` with ground robots, which the simulator and nodes load.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from ..control.task_space import PayloadReference
from ..errors import ConfigError
from ..geometry import rot_error
from ..kinematics import anchor_kinematics
from ..model import Team, TensionBounds
from ..planning import allocation as al
from ..planning.formation import directions_world
from ..planning.trajectory import ObjectTrajectory, trajectory_from_dict
from .model import grasp_matrices, wrench_generators
from .team import AerialRobot, GroundManipulator, HeteroTeam, RigidObject

Array = NDArray[np.float64]


def hetero_team_from_team(team: Team) -> HeteroTeam:
    """The paper-2 description of ``team``: r^o_{a,i} = c_L - b_i, r^o_{g,i} = c_L - g_i (vectors
    to the centre of mass, load frame), the same masses, inertias, cable lengths and bounds."""
    if not team.ground:
        raise ConfigError("ground_robots", "paper 2's model needs at least one ground robot")
    c = team.payload.com_L
    uavs = tuple(AerialRobot(mass=u.mass, inertia_B=np.diag(u.inertia_diag), cable_length=float(rho), r_a_o=c - b)
                 for u, rho, b in zip(team.uavs, team.cable_lengths, team.payload.attachments_L))
    ground = tuple(GroundManipulator(inertia=g.inertia, r_g_o=c - g.grasp_L) for g in team.ground)
    return HeteroTeam(obj=RigidObject(team.payload.mass, team.payload.inertia_com_L), uavs=uavs, ground=ground,
                      bounds=TensionBounds(team.bounds.t_min, team.bounds.t_max), gravity=team.gravity)


# ---------------------------------------------------------------------------------------------
# the plan as a reference
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FormationSample:
    """phi [rad], phidot [rad/s], phiddot [rad/s^2] of the planned formation at one time."""

    phi: float
    phidot: float
    phiddot: float


class PlanFollower:
    """Reference of a ``.plan.json`` document (see module docstring). Immutable after build."""

    def __init__(self, doc: Mapping[str, Any]) -> None:
        for key in ("t", "phi", "phidot", "theta", "trajectory", "tensions"):
            if key not in doc:
                raise ConfigError(f"plan.{key}", "missing (write the plan with ct_plan)")
        if doc.get("status", "ok") != "ok":
            raise ConfigError("plan.status", f"the plan is {doc.get('status')!r}, nothing to follow")
        t = np.asarray(doc["t"], dtype=float)
        phi = np.asarray(doc["phi"], dtype=float)
        phid = np.asarray(doc["phidot"], dtype=float)
        if t.ndim != 1 or t.size < 2 or phi.shape != t.shape or phid.shape != t.shape or np.any(np.diff(t) <= 0):
            raise ConfigError("plan.t", "t, phi and phidot must be equal-length lists, t increasing")
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(phid))):
            raise ConfigError("plan.phi", "contains NaN or inf")
        self.t = t
        self.theta = np.asarray(doc["theta"], dtype=float)
        self.trajectory: ObjectTrajectory = trajectory_from_dict(doc["trajectory"])
        self.tensions = np.asarray(doc["tensions"], dtype=float)
        self.h_g = np.asarray(doc.get("h_g", np.zeros((t.size, 0))), dtype=float)
        self._spline = CubicSpline(t, phi, bc_type=((1, float(phid[0])), (1, float(phid[-1]))))
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def formation(self, t: float) -> FormationSample:
        """phi, phidot, phiddot at t [s] (held at the ends outside the plan)."""
        if t <= self.t[0] or t >= self.t[-1]:
            tc = float(np.clip(t, self.t[0], self.t[-1]))
            return FormationSample(float(self._spline(tc)), 0.0, 0.0)
        return FormationSample(float(self._spline(t)), float(self._d1(t)), float(self._d2(t)))

    def reference(self, t: float) -> PayloadReference:
        """The object reference at t [s] (the plan's trajectory, held at its end)."""
        s = self.trajectory.sample(np.array([min(max(t, 0.0), self.trajectory.duration)]))
        v, a = s["v"][0], s["vdot"][0]
        if t > self.trajectory.duration:
            v, a = np.zeros(6), np.zeros(6)
        return PayloadReference(p_W=s["p"][0], R_WL=s["R"][0], v_W=v[:3], omega_W=v[3:], a_W=a[:3], omegadot_W=a[3:])

    def planned_tensions(self, t: float) -> Array:
        """The plan's tensions (N_a,) [N] at t, linear between samples."""
        return np.array([np.interp(t, self.t, self.tensions[:, i]) for i in range(self.tensions.shape[1])])


def load_plan_file(path: str) -> PlanFollower:
    """The follower of a ``.plan.json`` file; ConfigError naming ``plan_file`` otherwise."""
    import json
    from pathlib import Path

    if not path:
        raise ConfigError("plan_file", "missing: give the path of a .plan.json (ct_plan writes <name>.plan.json)")
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ConfigError("plan_file", f"{path}: file not found") from None
    except (OSError, ValueError) as exc:
        raise ConfigError("plan_file", f"{path}: not a plan file ({exc})") from None
    if not isinstance(doc, dict):
        raise ConfigError("plan_file", f"{path}: not a plan file (a JSON object is expected)")
    return PlanFollower(doc)


def planned_anchors(team: Team, theta: Array, ref: PayloadReference, f: FormationSample
                    ) -> tuple[Array, Array, Array, Array, Array]:
    """Anchors a, adot, addot and cable directions n, ndot (each (m, 3), world) of the planned
    formation: ``n_i = R_o c^o_i(phi)`` (34) and Prop. 1 of paper 1 (``a = p + R b + l n``)."""
    n, nd, ndd = directions_world(f.phi, f.phidot, f.phiddot, theta, ref.R_WL, ref.omega_W, ref.omegadot_W)
    a, ad, add = anchor_kinematics(ref.p_W, ref.R_WL, np.concatenate([ref.v_W, ref.omega_W]),
                                   np.concatenate([ref.a_W, ref.omegadot_W]), team.payload.attachments_L,
                                   team.cable_lengths, n, nd, ndd)
    return a, ad, add, n, nd


# ---------------------------------------------------------------------------------------------
# online allocation and the ground robots' inputs
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HeteroSplit:
    """tensions (N_a,) [N]; h_g (N_g, 6) [N, N m; world] at the contact points; ok: the box QP
    was solved (else the tensions are the clipped unconstrained answer); residual: |W t + G_g
    h_g - h_d| [N] (0 up to rounding when ok); t_free (N_a,) [N]: the same QP without the
    tension box (the tensions themselves when not ok)."""

    tensions: Array
    h_g: Array
    ok: bool
    residual: float
    t_free: Array


def allocate(hteam: HeteroTeam, weights: al.Weights, R_WL: Array, n_W: Array, wrench_W: Array,
             t_min: Array | None = None, t_max: Array | None = None) -> HeteroSplit:
    """The reduced QP (33) at the measured geometry: min gamma_2 |t|^2 + w^T Q w over the tension
    box, ``w = h_d - W t``, then ``h_g = G_g^T (G_g G_g^T)^{-1} w``. wrench_W (6,): the desired
    object wrench [force; torque about the centre of mass], world. n_W (N_a, 3) unit cable
    directions (attach point -> UAV). Never NaN: a non-finite input gives ok=False and the
    tension midpoints. t_min/t_max (N_a,) override the team's bounds."""
    lo = hteam.bounds.t_min if t_min is None else np.asarray(t_min, dtype=float)
    hi = hteam.bounds.t_max if t_max is None else np.asarray(t_max, dtype=float)
    ng = hteam.n_g
    if not (np.all(np.isfinite(R_WL)) and np.all(np.isfinite(n_W)) and np.all(np.isfinite(wrench_W))):
        mid = 0.5 * (lo + hi)
        return HeteroSplit(mid, np.zeros((ng, 6)), False, float("inf"), mid)
    W = wrench_generators(n_W, hteam.r_a_o @ R_WL.T)
    Gg = grasp_matrices(hteam.r_g_o @ R_WL.T)
    Q = al.q_matrix(Gg, weights)
    H = al.reduced_hessian(W[None], Q, weights)
    f = -2.0 * (W.T @ (Q @ wrench_W))
    t, ok = al.box_qp_batch(H, f[None, None, :], lo, hi)
    solved = bool(ok[0, 0])
    tens = t[0, 0] if solved else np.clip(np.linalg.lstsq(H[0], -f, rcond=None)[0], lo, hi)
    hg = al.ground_wrenches(W, Gg, wrench_W, tens)
    res = float(np.linalg.norm(W @ tens + Gg @ hg - wrench_W))
    t_free = np.linalg.solve(H[0], -f) if solved else tens
    return HeteroSplit(tens, hg.reshape(ng, 6), solved, res, t_free)


def executed_phi(b_L: Array, p_W: Array, R_WL: Array, a_W: Array) -> float:
    """The formation angle actually flown: the mean over the cables of the angle between each
    cable (attachment ``p + R b_i`` -> UAV ``a_i``) and the object's z axis (phi of (34))."""
    l_vec = a_W - p_W - b_L @ R_WL.T
    n = l_vec / np.linalg.norm(l_vec, axis=1, keepdims=True)
    return float(np.mean(np.arccos(np.clip(n @ R_WL[:, 2], -1.0, 1.0))))


def grasp_accelerations(team: Team, R_WL: Array, omega_W: Array, acc_W: Array, omegadot_W: Array) -> Array:
    """vdot_g (G, 6) of the grasp points rigidly attached at ``R ^L g_j`` from O_L, world."""
    out = np.zeros((len(team.ground), 6))
    for j, g in enumerate(team.ground):
        r = R_WL @ g.grasp_L
        out[j, :3] = acc_W + np.cross(omegadot_W, r) + np.cross(omega_W, np.cross(omega_W, r))
        out[j, 3:] = omegadot_W
    return out


def ground_inputs(team: Team, h_g: Array, vdot_g: Array, v_g: Array) -> Array:
    """u_g (G, 6) = h_g,d + M_g vdot_g,d + D_g v_g: eq. (1) with the simulator's impedance damping
    (``M_g vdot_g = u_g - D_g v_g - h_g``), so the end-effector exerts h_g,d while following."""
    return np.array([h_g[j] + g.inertia @ vdot_g[j] + g.damping * v_g[j] for j, g in enumerate(team.ground)]).reshape(-1, 6)


def commanded_acceleration(team: Team, ref: PayloadReference, p_W: Array, R_WL: Array, v_W: Array,
                           omega_W: Array) -> tuple[Array, Array]:
    """The object's commanded acceleration of the task-space law (23): ``xddot_d + K1 (xdot_d -
    xdot) + K2 e`` as (acc_W (3,), omegadot_W (3,)); the ground robots feed it forward."""
    e = np.concatenate([ref.p_W - p_W, rot_error(ref.R_WL, R_WL)])
    ed = np.concatenate([ref.v_W - v_W, ref.omega_W - omega_W])
    z = np.concatenate([ref.a_W, ref.omegadot_W]) + team.gains.K1 * ed + team.gains.K2 * e
    return z[:3], z[3:]
