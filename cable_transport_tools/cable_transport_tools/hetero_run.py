"""Planned (paper 2) runs of ``ct_demo``: plan before the graph starts, and what the report adds.

:func:`prepare` plans the scenario's problem (core :mod:`cable_transport.planning`), writes the
``.plan.json`` and a team file whose initial state is the plan's start (object pose, cables in
the planned formation phi(0)) into the run's log directory. :func:`hetero_summary` reads the
recording back (the file's embedded schemas, like every run tool) and gives the figures a
hetero run is judged by: executed phi against the plan, the grasp wrenches, the UAVs' share of
the vertical load (executed and planned), tensions against the bounds.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cable_transport.errors import ConfigError
from cable_transport.geometry import quat_to_rot, rot_to_rpy
from cable_transport.hetero.closed_loop import team_at_plan_start
from cable_transport.hetero.execute import PlanFollower, executed_phi
from cable_transport.model import load_team
from cable_transport.planning.planner import plan
from cable_transport.planning.problem import CONFIG_DIR

from .mcap_io import read_messages
from .plan import plan_json, summary as plan_summary
from .scenario import HeteroFiles, Scenario, config_dir, plan_problem

DEFAULT_TEAM = CONFIG_DIR / "hetero_sec4_sim.yaml"


def _team_path(sc: Scenario) -> Path:
    if not sc.team_config:
        return DEFAULT_TEAM
    p = Path(sc.team_config)
    for cand in (p, config_dir() / p, CONFIG_DIR / p):
        if cand.is_file():
            return cand
    raise ConfigError("scenario.team_config", f"{sc.team_config}: file not found")


def prepare(sc: Scenario, out_dir: Path, quiet: bool = False) -> HeteroFiles:
    """Plan ``sc.plan`` and write ``<name>.plan.json`` and ``team_at_plan_start.yaml`` to out_dir."""
    prob = plan_problem(sc.plan)  # the scenario's plan entry, as load_scenario checked it
    r = plan(prob)
    if not r.ok:
        raise ConfigError("scenario.plan", f"{prob.name}: the plan is infeasible, nothing to fly")
    doc = plan_json(prob, r)
    out_dir.mkdir(parents=True, exist_ok=True)
    plan_file = out_dir / f"{prob.name}.plan.json"
    plan_file.write_text(json.dumps(doc))
    s = plan_summary(prob, r)
    if not quiet:
        print(f"  planned {prob.name} on {prob.n_phi} x {prob.n_phidot} in {r.plan_time_s:.2f} s: J* = {r.J:.6g},"
              f" phi(0) = {r.phi0:.3f} rad, UAVs carry {100 * s['uav_vertical_share_mean']:.1f} % of the vertical load",
              flush=True)
    src = _team_path(sc)
    team = team_at_plan_start(load_team(src), PlanFollower(doc))
    if team.m != prob.team.n_a or len(team.ground) != prob.team.n_g:
        raise ConfigError("scenario.team_config", f"{src}: {team.m} UAVs / {len(team.ground)} ground robots, "
                          f"the plan's team has {prob.team.n_a} / {prob.team.n_g}")
    d = yaml.safe_load(src.read_text())
    d["initial"] = {"position": team.initial.p_W.tolist(),
                    "rpy_deg": np.degrees(rot_to_rpy(team.initial.R_WL)).tolist(),
                    "cable_directions": team.initial.n_W.tolist()}
    team_file = out_dir / "team_at_plan_start.yaml"
    team_file.write_text(yaml.safe_dump(d, sort_keys=False))
    w = prob.weights
    return HeteroFiles(plan_file=plan_file, team_config=team_file, weights=(w.g1, w.g2), num_ground=len(team.ground))


def _stamp(h: Any) -> float:
    return float(h.stamp.sec) + 1e-9 * float(h.stamp.nanosec)


def hetero_summary(mcap: Path, files: HeteroFiles, figures: bool = False) -> dict[str, Any]:
    """Figures of a planned run from its recording (``/sim/state_true``) and its plan file;
    with ``figures``, ``<run>.hetero.png`` (phi planned vs executed, grasp forces, tensions)."""
    doc = json.loads(Path(files.plan_file).read_text())
    follower = PlanFollower(doc)
    team = load_team(files.team_config)
    b_L = team.payload.attachments_L
    t, phi_err, share, hg_max, tens, phis, hgs = [], [], [], 0.0, [], [], []
    for _topic, _ns, msg in read_messages(mcap, "/sim/state_true"):
        q = msg.payload.pose.orientation
        R = quat_to_rot(np.array([q.w, q.x, q.y, q.z]))
        p = np.array([msg.payload.pose.position.x, msg.payload.pose.position.y, msg.payload.pose.position.z])
        a = np.array([[u.pose.position.x, u.pose.position.y, u.pose.position.z] for u in msg.uavs])
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(R))):
            continue
        ts = _stamp(msg.header)
        l_vec = a - p - b_L @ R.T
        n = l_vec / np.linalg.norm(l_vec, axis=1, keepdims=True)
        phi_exec = executed_phi(b_L, p, R, a)
        t.append(ts)
        phi_err.append(abs(phi_exec - follower.formation(ts).phi))
        phis.append((phi_exec, follower.formation(ts).phi))
        tc = np.asarray(msg.cable_tension, dtype=float)
        tens.append(tc)
        hg = np.array([[w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
                       for w in msg.ground_wrench]).reshape(-1, 6)
        hgs.append(np.linalg.norm(hg[:, :3], axis=1) if hg.size else np.zeros(0))
        if hg.size:
            hg_max = max(hg_max, float(np.linalg.norm(hg[:, :3], axis=1).max()))
            fz_c = float(n[:, 2] @ tc)
            share.append(fz_c / (fz_c + float(hg[:, 2].sum())))
    if not t:
        return {"hetero": {"note": "no /sim/state_true in the recording"}}
    tens = np.array(tens)
    hgs = np.array(hgs)
    out_figs = _figure(mcap, np.array(t), np.array(phis), hgs, tens, team) if figures else []
    plan_t = np.asarray(doc["t"], dtype=float)
    plan_share = np.interp(t, plan_t, np.array(doc["h_oa"])[:, 2] / np.array(doc["h_od"])[:, 2])
    return {
        "max_phi_err_rad": float(np.max(phi_err)),
        "ground_wrench_max_N": hg_max,
        "ground_force_max_N_per_robot": hgs.max(axis=0).tolist() if hgs.size else [],
        "uav_load_share": float(np.mean(share)) if share else None,
        "uav_load_share_planned": float(np.mean(plan_share)),  # over the same stamps
        "cable_tension_true_min_N": float(tens.min()), "cable_tension_true_max_N": float(tens.max()),
        "tension_bounds_N": [float(team.bounds.t_min.min()), float(team.bounds.t_max.max())],
        "plan": {k: doc.get(k) for k in ("name", "grid", "J", "phi0", "phiddot_max", "weights")},
        "hetero_figures": out_figs,
    }


def _figure(mcap: Path, t: np.ndarray, phis: np.ndarray, hgs: np.ndarray, tens: np.ndarray, team: Any) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(t, phis[:, 1], "k--", label="planned")
    ax[0].plot(t, phis[:, 0], label="executed (true)")
    ax[0].set_ylabel("phi [rad]")
    ax[0].legend(fontsize=8)
    for j in range(hgs.shape[1]):
        ax[1].plot(t, hgs[:, j], label=f"ground robot {j}")
    ax[1].set_ylabel("|f_g| [N]")
    ax[1].legend(fontsize=8)
    for i in range(tens.shape[1]):
        ax[2].plot(t, tens[:, i], label=f"cable {i}")
    for b in (team.bounds.t_min.min(), team.bounds.t_max.max()):
        ax[2].axhline(b, color="k", ls=":", lw=0.8)
    ax[2].set_ylabel("tension [N]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize=8)
    fig.suptitle(f"{mcap.stem}: formation, ground robots, cables (true)")
    fig.tight_layout()
    path = mcap.with_name(mcap.stem + ".hetero.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [path.name]
