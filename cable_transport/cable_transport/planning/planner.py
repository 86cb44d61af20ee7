"""The planner of paper 2, Sec. III: stage costs l(k, phi) on the grid, dynamic programming, and
the load split along the optimal formation path.

Where the time goes (1217 x 161 grid, K = 261): the stage costs are 261 x 1217 box QPs in the
N_a tensions (:func:`cable_transport.planning.allocation.box_qp_batch`, all at once), the
volumes V(phi) 1217 small determinants, the DP 260 steps of an (n_phidot, n_phi) gather and
minimum (:mod:`.dp`). ``PlanResult.timing`` has the measured split.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..hetero.model import grasp_matrices
from . import allocation as al
from . import dp
from .formation import directions_o
from .problem import PlanProblem
from .trajectory import required_wrench
from .zonotope import feasible_wrench_volumes

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StageCosts:
    """l(k, phi_i) (K, n_phi) [N^2] (inf: excluded); t (K, n_phi, N_a) [N] the optimal tensions;
    alloc (K, n_phi) its first two terms; volume (n_phi,) V(D(phi))."""

    l: Array
    t: Array
    alloc: Array
    volume: Array


@dataclass(frozen=True)
class PlanResult:
    """The optimal plan. Arrays are per sample k (K,) unless said otherwise.

    t [s]; phi [rad], phidot [rad/s], phiddot [rad/s^2]; tensions (K, N_a) [N]; h_g (K, 6 N_g)
    ground wrenches [world]; h_od, h_oa, h_og (K, 6) the required, aerial and ground object
    wrenches [world]; l (K,) stage cost; J the DP value; J_path = sum T l along the path (equal
    on aligned grids); phi0; status "ok" or "infeasible"; timing [s] per phase.
    """

    status: str
    name: str
    grid: tuple[int, int]
    aligned: bool
    J: float
    J_path: float
    phi0: float | None
    t: Array
    phi: Array
    phidot: Array
    phiddot: Array
    tensions: Array
    h_g: Array
    h_od: Array
    h_oa: Array
    h_og: Array
    l: Array
    volume: Array
    plan_time_s: float
    timing: dict = field(default_factory=dict)
    stage: StageCosts | None = None
    J_start: Array | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _to_object(R: Array, x: Array) -> Array:
    """World (K, ..., 6) wrench-like vectors -> object frame with R_o(k) (K, 3, 3)."""
    RT = np.transpose(R, (0, 2, 1))
    sh = x.shape
    y = x.reshape(sh[0], -1, 2, 3)
    return np.einsum("kij,kmsj->kmsi", RT, y).reshape(sh)


def _object_frame(prob: PlanProblem) -> tuple[Array, Array, Array, Array]:
    """t_k (K,), R_o(k) (K, 3, 3), h^o_{o,d}(k) (K, 6) and the ground end-effectors' inertial
    wrenches ``M_g vdot_g`` (K, N_g, 6) of the rigid grasp, both in the object frame."""
    tk = np.arange(prob.K) * prob.T
    s = prob.trajectory.sample(tk)
    team = prob.team
    h = required_wrench(team.obj.mass, team.obj.inertia_o, team.g_W, s["R"], s["v"], s["vdot"])
    w, wd, a = s["v"][:, 3:], s["vdot"][:, 3:], s["vdot"][:, :3]
    inert = np.zeros((prob.K, team.n_g, 6))
    for j, g in enumerate(team.ground):  # contact point p_o - R r^o_g: (19) differentiated twice
        r = np.einsum("kij,j->ki", s["R"], g.r_g_o)
        acc = a - np.cross(wd, r) - np.cross(w, np.cross(w, r))
        inert[:, j] = np.hstack([acc, wd]) @ g.inertia.T
    return tk, s["R"], _to_object(s["R"], h), _to_object(s["R"], inert)


def generators_o(prob: PlanProblem, phi: Array) -> Array:
    """W^o(phi) (P, 6, N_a): the wrench generators (14) in the object frame."""
    c = directions_o(phi, prob.theta)  # (P, N_a, 3)
    r = np.broadcast_to(prob.team.r_a_o, c.shape)
    return np.concatenate([np.transpose(c, (0, 2, 1)), np.transpose(-np.cross(r, c), (0, 2, 1))], axis=1)


def stage_costs(prob: PlanProblem, phi: Array, h_o: Array, pairwise: bool = True,
                inertial_g: Array | None = None) -> StageCosts:
    """l(k, phi) of (29)/(33) for every sample of h^o_{o,d} (K, 6) and every phi (P,), or, with
    ``pairwise=False``, for the matched pairs (h_o[p], phi[p]) (then K = 1 in the result).

    With ground input bounds (``prob.ug_lo``), h_g is boxed by ``u_g - M_g vdot_g`` (inertial_g,
    (K, N_g, 6) object frame, per h_o sample) and every pair is solved by clarabel: slow (about
    0.3 ms per pair), exact."""
    team, w = prob.team, prob.weights
    W = generators_o(prob, phi)
    lo, hi = team.bounds.t_min, team.bounds.t_max
    vol = feasible_wrench_volumes(W, lo, hi, prob.volume_kind, prob.volume_length)
    P, na = len(phi), team.n_a
    hk = h_o[:, None, :] if pairwise else h_o[None, :, :]  # (K, P or 1, 6)
    K = hk.shape[0]
    Gg = grasp_matrices(team.r_g_o)
    if prob.ug_lo is not None:
        t = np.full((K, P, na), np.nan)
        alloc = np.full((K, P), np.inf)
        for k in range(K):
            for p in range(P):
                kk = k if pairwise else p
                hlo = (prob.ug_lo[None, :] - inertial_g[kk]).ravel()
                hhi = (prob.ug_hi[None, :] - inertial_g[kk]).ravel()
                a = al.allocation_clarabel(W[p], Gg, hk[k, min(p, hk.shape[1] - 1)], lo, hi, w, hlo, hhi)
                t[k, p], alloc[k, p] = a.t, a.cost
    elif team.n_g >= 1:
        Q = al.q_matrix(Gg, w)
        f = al.reduced_linear(W, Q, h_o) if pairwise else -2.0 * np.einsum("pia,ij,pj->pa", W, Q, h_o)[None]
        t, ok = al.box_qp_batch(al.reduced_hessian(W, Q, w), f, lo, hi)
        r = hk - np.einsum("pia,kpa->kpi", W, np.nan_to_num(t))
        alloc = w.g2 * np.einsum("kpa,kpa->kp", t, t) + np.einsum("kpi,kpi->kp", r @ Q, r)
        for k, p in zip(*np.nonzero(~ok)):  # H singular (gamma_2 = 0 and rank-deficient W)
            a = al.allocation_clarabel(W[p], Gg, hk[k, min(p, hk.shape[1] - 1)], lo, hi, w)
            t[k, p], alloc[k, p] = a.t, a.cost
    else:
        t = np.full((K, P, na), np.nan)
        alloc = np.full((K, P), np.inf)
        for k in range(K):
            for p in range(P):
                a = al.allocation_clarabel(W[p], Gg, hk[k, min(p, hk.shape[1] - 1)], lo, hi, w)
                t[k, p], alloc[k, p] = a.t, a.cost
    alloc = np.where(np.isfinite(alloc), alloc, np.inf)
    inv_v = np.full(P, np.inf)
    np.divide(1.0, vol, out=inv_v, where=vol > 0.0)
    l = alloc + (w.g3 * inv_v[None, :] if w.g3 > 0.0 else 0.0)
    return StageCosts(l=l, t=t, alloc=alloc, volume=vol)


def plan(prob: PlanProblem, keep_stage: bool = False) -> PlanResult:
    """Solve (31) by dynamic programming (32) with the reduced QP (33) as the stage cost."""
    t0 = time.perf_counter()
    timing: dict[str, float] = {}
    grid = prob.grid()
    tk, R, h_o, inert_g = _object_frame(prob)
    timing["trajectory_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    sc = stage_costs(prob, grid.phi, h_o, inertial_g=inert_g)
    timing["stage_costs_s"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    res = dp.solve(sc.l, grid, prob.boundary, prob.phiddot_max)
    timing["dp_s"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    K, na, ng = prob.K, prob.team.n_a, prob.team.n_g
    if not res.ok:  # a status, with empty paths (no NaN)
        timing["path_s"] = time.perf_counter() - t3
        e1, e2 = np.zeros(0), np.zeros((0, 6))
        return PlanResult("infeasible", prob.name, (prob.n_phi, prob.n_phidot), grid.aligned, float("inf"),
                          float("inf"), None, tk, e1, e1, e1, np.zeros((0, na)), np.zeros((0, 6 * ng)),
                          e2, e2, e2, e1, sc.volume, time.perf_counter() - t0, timing,
                          sc if keep_stage else None, res.J_start)
    # the load split along the path, solved at the path's exact phi (off-grid on non-aligned grids)
    on_grid = np.abs((res.phi - grid.phi[0]) / grid.h - np.round((res.phi - grid.phi[0]) / grid.h)) < 1e-9
    if on_grid.all():
        idx = np.round((res.phi - grid.phi[0]) / grid.h).astype(int)
        tens, lk = sc.t[np.arange(K), idx], sc.l[np.arange(K), idx]
    else:
        s1 = stage_costs(prob, res.phi, h_o, pairwise=False, inertial_g=inert_g)
        tens, lk = s1.t[0], s1.l[0]
    W = generators_o(prob, res.phi)  # (K, 6, N_a), object frame
    Gg = grasp_matrices(prob.team.r_g_o)
    h_oa_o = np.einsum("kia,ka->ki", W, tens)
    if not ng:
        hg_o = np.zeros((K, 0))
    elif prob.ug_lo is None:  # the minimum-norm grasp wrenches of the reduction
        hg_o = np.array([al.ground_wrenches(W[k], Gg, h_o[k], tens[k]) for k in range(K)])
    else:  # boxed: the QP's own h_g
        w, lo, hi = prob.weights, prob.team.bounds.t_min, prob.team.bounds.t_max
        hg_o = np.array([al.allocation_clarabel(W[k], Gg, h_o[k], lo, hi, w, (prob.ug_lo - inert_g[k]).ravel(),
                                                (prob.ug_hi - inert_g[k]).ravel()).h_g for k in range(K)])

    def to_world(x: Array) -> Array:  # (K, 6m) object-frame wrenches -> world
        x = x.reshape(K, -1, 2, 3)
        return np.einsum("kij,kmsj->kmsi", R, x).reshape(K, -1)

    h_od = to_world(h_o)
    h_oa = to_world(h_oa_o)
    phidd = np.append(np.diff(res.phidot) / prob.T, 0.0)
    timing["path_s"] = time.perf_counter() - t3
    return PlanResult(
        "ok", prob.name, (prob.n_phi, prob.n_phidot), grid.aligned, res.J, float(np.sum(prob.T * lk)), res.phi[0],
        tk, res.phi, res.phidot, phidd, tens, to_world(hg_o) if ng else hg_o, h_od, h_oa, h_od - h_oa, lk,
        sc.volume, time.perf_counter() - t0, timing, sc if keep_stage else None, res.J_start,
    )
