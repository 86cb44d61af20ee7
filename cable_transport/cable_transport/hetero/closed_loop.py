"""A paper-2 plan flown and driven closed loop in the core simulator, without ROS.

The same chain the node graph runs (one function per node), at the control rate:
task-space law (23) on the measured object state -> online load split (:func:`execute.allocate`)
-> planned-formation anchors (:func:`execute.planned_anchors`) -> UAV outer loops (27) with the
measured cable directions -> onboard attitude loops in the simulator; ground robots
``u_g = h_g,d + M_g vdot_g,d + D_g v_g``. Used by the tests to check the control design against
the plan (tracking errors, tensions, executed phi) before the graph is involved.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..control.task_space import PayloadStateEstimate, task_space_wrench
from ..control.uav import position_control_batch
from ..geometry import so3_log
from ..model import InitialState, Team
from ..planning.allocation import Weights
from ..planning.formation import directions_o
from ..sim.integrator import advance, initial_state
from ..sim.sensors import measure
from ..sim.state import SimConfig, UavInputs
from .execute import (PlanFollower, allocate, commanded_acceleration, executed_phi, grasp_accelerations,
                      ground_inputs, hetero_team_from_team, planned_anchors)

Array = NDArray[np.float64]


def team_at_plan_start(team: Team, follower: PlanFollower) -> Team:
    """``team`` with its initial state at the plan's start: the object at the trajectory's
    start pose, cables in the planned formation phi(0) (34)."""
    ref = follower.reference(0.0)
    n0 = directions_o(follower.formation(0.0).phi, follower.theta)[0] @ ref.R_WL.T
    return replace(team, initial=InitialState(p_W=ref.p_W, R_WL=ref.R_WL, n_W=n0))


@dataclass(frozen=True)
class ClosedLoopRecord:
    """Per control tick (K,): t [s]; pos_err [m]; rot_err [rad] (true object pose against the
    reference); phi_exec [rad] (mean over the cables of the executed angle between each cable
    and the object's z axis) and phi_plan [rad]; tensions (K, N_a) [N] true; tensions_d (K, N_a)
    desired; h_g (K, G, 6) true grasp wrenches; uav_share (K,): vertical force of the cables /
    vertical force on the object by cables and ground robots."""

    t: Array
    pos_err: Array
    rot_err: Array
    phi_exec: Array
    phi_plan: Array
    tensions: Array
    tensions_d: Array
    h_g: Array
    uav_share: Array


def run(team: Team, follower: PlanFollower, weights: Weights, cfg: SimConfig, control_rate_hz: float = 100.0,
        duration_s: float | None = None, seed: int = 0) -> ClosedLoopRecord:
    """Fly the plan in the core simulator (module docstring). ``cfg`` sets dt, noise, disturbance."""
    team = team_at_plan_start(team, follower)
    hteam = hetero_team_from_team(team)
    rng = np.random.default_rng(seed)
    steps = max(1, int(round(1.0 / (control_rate_hz * cfg.dt))))
    T = steps * cfg.dt
    K = int(round((follower.duration if duration_s is None else duration_s) / T)) + 1
    state = initial_state(team)
    mass = np.array([u.mass for u in team.uavs])
    tmin = np.array([u.thrust_min for u in team.uavs])
    tmax = np.array([u.thrust_max for u in team.uavs])
    b_L = team.payload.attachments_L
    out = {k: [] for k in ("t", "pos", "rot", "phi", "phip", "tens", "tens_d", "hg", "share")}
    for k in range(K):
        t = k * T
        meas = measure(state, cfg, rng)
        ref = follower.reference(t)
        fs = follower.formation(t)
        est = PayloadStateEstimate(meas.p_W, meas.R_WL, meas.v_W, meas.omega_W)
        wrench = task_space_wrench(team.payload, team.gains, est, ref, team.gravity).wrench_W
        c_W = meas.R_WL @ team.payload.com_L
        wrench_c = wrench.copy()
        wrench_c[3:] -= np.cross(c_W, wrench[:3])  # torque about the centre of mass
        l_vec = meas.a_W - meas.p_W - b_L @ meas.R_WL.T
        n_meas = l_vec / np.linalg.norm(l_vec, axis=1, keepdims=True)
        split = allocate(hteam, weights, meas.R_WL, n_meas, wrench_c)
        a_d, v_d, acc_d, _, _ = planned_anchors(team, follower.theta, ref, fs)
        thrust, R_d, w_d = position_control_batch(
            mass, team.gains.k1, team.gains.k2, meas.a_W, meas.v_uav_W, meas.R_WB, a_d, v_d, acc_d,
            n_meas, split.tensions, np.zeros(team.m), tmin, tmax, team.gravity)
        acc_c, wdot_c = commanded_acceleration(team, ref, meas.p_W, meas.R_WL, meas.v_W, meas.omega_W)
        vdot_g = grasp_accelerations(team, meas.R_WL, meas.omega_W, acc_c, wdot_c)
        v_g = np.array([np.concatenate([meas.v_W + np.cross(meas.omega_W, meas.R_WL @ g.grasp_L), meas.omega_W])
                        for g in team.ground])
        u_g = ground_inputs(team, split.h_g, vdot_g, v_g)
        inputs = UavInputs(mode=np.zeros(team.m, dtype=int), thrust=thrust, R_d=R_d, omega_d_B=w_d,
                           torque_B=np.zeros((team.m, 3)))
        # record the true state against the reference of this tick
        l_true = state.a_W - state.p_W - b_L @ state.R_WL.T
        n_true = l_true / np.linalg.norm(l_true, axis=1, keepdims=True)
        out["t"].append(t)
        out["pos"].append(float(np.linalg.norm(ref.p_W - state.p_W)))
        out["rot"].append(float(np.linalg.norm(so3_log(ref.R_WL @ state.R_WL.T))))
        out["phi"].append(executed_phi(b_L, state.p_W, state.R_WL, state.a_W))
        out["phip"].append(fs.phi)
        out["tens_d"].append(split.tensions)
        if k == K - 1:
            out["tens"].append(out["tens"][-1] if out["tens"] else split.tensions)
            out["hg"].append(out["hg"][-1] if out["hg"] else split.h_g)
            out["share"].append(out["share"][-1] if out["share"] else np.nan)
            break
        state, info = advance(team, cfg, state, inputs, steps, u_g)
        out["tens"].append(info.tension)
        hg = np.asarray(info.grasp_wrench).reshape(-1, 6)
        out["hg"].append(hg)
        fz_c = float(n_true[:, 2] @ info.tension)
        out["share"].append(fz_c / (fz_c + float(hg[:, 2].sum())))
    return ClosedLoopRecord(
        t=np.array(out["t"]), pos_err=np.array(out["pos"]), rot_err=np.array(out["rot"]),
        phi_exec=np.array(out["phi"]), phi_plan=np.array(out["phip"]), tensions=np.array(out["tens"]),
        tensions_d=np.array(out["tens_d"]), h_g=np.array(out["hg"]), uav_share=np.array(out["share"]),
    )
