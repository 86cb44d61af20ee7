"""``ct_plan``: paper 2's formation planner from the command line.

``ct_plan case1|case2|PATH.yaml [--grid NPHI NPHIDOT] [--out DIR] [--no-figures]`` plans the
problem (core :mod:`cable_transport.planning`), prints a summary, and writes
``<out>/<name>.plan.json`` plus figures like the paper's Figs. 4-8 (``<name>_phi.png``,
``_tensions.png``, ``_split.png``, ``_costmap.png``). Also usable as :func:`run_plan`.
A bad problem file is one line naming the field and exit 2; an infeasible problem is a
summary saying so and exit 1.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from cable_transport.errors import ConfigError
from cable_transport.planning.planner import PlanResult, plan
from cable_transport.planning.problem import PlanProblem, load_problem

PHASES_S = (0.0, 1.5, 4.5, 7.5, 11.5, 13.0)  # the Sec. IV trajectory's phase boundaries [s]


def summary(prob: PlanProblem, r: PlanResult) -> dict[str, Any]:
    """The figures ct_plan prints and stores (JSON-ready, no NaN)."""
    out: dict[str, Any] = {"name": r.name, "status": r.status, "grid": list(r.grid), "aligned_grid": r.aligned,
                           "weights": [prob.weights.g1, prob.weights.g2, prob.weights.g3],
                           "volume_kind": prob.volume_kind, "plan_time_s": r.plan_time_s,
                           "timing_s": {k: round(v, 6) for k, v in r.timing.items()}}
    if not r.ok:
        return out
    fz = r.h_od[:, 2]
    share = r.h_oa[:, 2] / np.where(np.abs(fz) > 1e-9, fz, np.nan)
    phases = {f"{t:g}": float(np.interp(t, r.t, r.phi)) for t in PHASES_S if t <= r.t[-1] + 1e-9}
    out.update(
        J=r.J, J_path=r.J_path, phi0=r.phi0, phi_at_s=phases,
        tension_min_N=float(r.tensions.min()), tension_max_N=float(r.tensions.max()),
        uav_vertical_share_mean=float(np.nanmean(share)), uav_vertical_share_min=float(np.nanmin(share)),
        ground_force_max_N=float(np.linalg.norm(r.h_og[:, :3], axis=1).max()),
    )
    return out


def plan_json(prob: PlanProblem, r: PlanResult) -> dict[str, Any]:
    """The ``.plan.json`` document: the summary plus the time series."""
    doc = summary(prob, r)
    doc.update(T=prob.T, t=r.t.tolist(), phi=r.phi.tolist(), phidot=r.phidot.tolist(),
               phiddot=r.phiddot.tolist(), tensions=r.tensions.tolist(), h_g=r.h_g.tolist(),
               h_od=r.h_od.tolist(), h_oa=r.h_oa.tolist(), h_og=r.h_og.tolist(), l=r.l.tolist(),
               theta=prob.theta.tolist(), trajectory=prob.trajectory.to_dict(), phiddot_max=prob.phiddot_max)
    if not r.ok:
        doc["J"] = None
    return doc


def _print_summary(s: dict[str, Any]) -> None:
    print(f"{s['name']}: {s['status']}  grid {s['grid'][0]} x {s['grid'][1]}"
          f" ({'aligned' if s['aligned_grid'] else 'interpolated'})  weights {s['weights']}  volume {s['volume_kind']}")
    if s["status"] != "ok":
        print("  no formation path satisfies the constraints (tension bounds, phi/phidot ranges, boundary values)")
        return
    print(f"  J* = {s['J']:.6g} (sum over k of T l(k); path re-evaluated: {s['J_path']:.6g})   phi(0) = {s['phi0']:.4f} rad")
    print("  phi at " + ", ".join(f"{k} s: {v:.3f}" for k, v in s["phi_at_s"].items()) + " [rad]")
    print(f"  tensions {s['tension_min_N']:.2f} .. {s['tension_max_N']:.2f} N;  UAVs carry"
          f" {100 * s['uav_vertical_share_mean']:.1f} % of the vertical load on average"
          f" (min {100 * s['uav_vertical_share_min']:.1f} %); ground force up to {s['ground_force_max_N']:.2f} N")
    tm = s["timing_s"]
    print(f"  plan time {s['plan_time_s']:.3f} s (stage costs {tm.get('stage_costs_s', 0):.3f} s,"
          f" DP {tm.get('dp_s', 0):.3f} s, path {tm.get('path_s', 0):.3f} s)")


def figures(prob: PlanProblem, r: PlanResult, out: Path) -> list[Path]:
    """PNG figures like the paper's Figs. 4-8; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    name = r.name
    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax[0].plot(r.t, r.phi)
    ax[0].set_ylabel("phi [rad]")
    ax[1].plot(r.t, r.phidot)
    ax[1].set_ylabel("phidot [rad/s]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        for tb in PHASES_S[1:-1]:
            a.axvline(tb, color="0.8", lw=0.8)
    fig.suptitle(f"{name}: optimal formation angle (cf. paper Figs. 5, 7)")
    paths.append(_save(fig, out / f"{name}_phi.png"))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for i in range(r.tensions.shape[1]):
        ax.plot(r.t, r.tensions[:, i], label=f"t_{i + 1}")
    ax.axhline(prob.team.bounds.t_min[0], color="k", ls=":", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tension [N]")
    ax.legend()
    fig.suptitle(f"{name}: cable tensions (cf. paper Figs. 6, 8)")
    paths.append(_save(fig, out / f"{name}_tensions.png"))
    # force split at a few instants (cf. Fig. 4): x-z components of f_od, f_oa, f_og
    inst = [t for t in (0.5, 3.0, 6.0, 9.5, 12.25) if t <= r.t[-1]]
    fig, axs = plt.subplots(1, len(inst), figsize=(2.6 * len(inst), 3), sharey=True)
    for a, t in zip(np.atleast_1d(axs), inst):
        k = int(round(t / prob.T))
        for vec, col, lab in ((r.h_od[k, :3], "k", "f_o,d"), (r.h_oa[k, :3], "tab:blue", "f_o,a"), (r.h_og[k, :3], "tab:red", "f_o,g")):
            a.annotate("", xy=(vec[0], vec[2]), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color=col, lw=1.5))
            a.plot([], [], color=col, label=lab)
        a.set_title(f"t = {t:g} s, phi = {r.phi[k]:.2f}", fontsize=8)
        a.set_xlabel("x [N]")
        lim = 1.1 * float(np.abs(r.h_od[:, [0, 2]]).max())
        a.set_xlim(-lim / 2, lim / 2)
        a.set_ylim(-lim * 0.1, lim)
    np.atleast_1d(axs)[0].set_ylabel("z [N]")
    np.atleast_1d(axs)[0].legend(fontsize=7)
    fig.suptitle(f"{name}: object force split UAVs / ground robots (cf. paper Fig. 4)")
    paths.append(_save(fig, out / f"{name}_split.png"))
    if r.stage is not None:
        fig, ax = plt.subplots(figsize=(7, 4))
        grid = prob.grid()
        L = np.log10(np.where(np.isfinite(r.stage.l), r.stage.l, np.nan))
        im = ax.imshow(L.T, origin="lower", aspect="auto", extent=(r.t[0], r.t[-1], grid.phi[0], grid.phi[-1]), cmap="viridis")
        ax.plot(r.t, r.phi, "w-", lw=1.5, label="optimal phi")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("phi [rad]")
        ax.legend(loc="upper right", fontsize=8)
        fig.colorbar(im, label="log10 l(k, phi)")
        fig.suptitle(f"{name}: stage cost map and the optimal path")
        paths.append(_save(fig, out / f"{name}_costmap.png"))
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def run_plan(problem: str | Path, grid: tuple[int, int] | None = None, out: str | Path = ".",
             make_figures: bool = True, quiet: bool = False) -> tuple[PlanResult, dict[str, Any], Path]:
    """Plan, write ``<out>/<name>.plan.json`` (and figures); returns (result, summary, json path)."""
    prob = load_problem(problem)
    if grid is not None:
        prob = prob.with_grid(*grid)
    if not quiet:
        print(f"planning {prob.name}: {prob.K} steps of T = {prob.T} s, grid {prob.n_phi} x {prob.n_phidot}"
              f" (phi {prob.phi_min:.3f}..{prob.phi_max:.3f} rad, |phidot| <= {prob.phidot_max} rad/s)", flush=True)
    r = plan(prob, keep_stage=make_figures)
    s = summary(prob, r)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{prob.name}.plan.json"
    path.write_text(json.dumps(plan_json(prob, r)))
    if not quiet:
        _print_summary(s)
    if make_figures and r.ok:
        written = figures(prob, r, out)
        if not quiet:
            print("  wrote " + ", ".join(str(p) for p in [path, *written]))
    elif not quiet:
        print(f"  wrote {path}")
    return r, s, path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ct_plan", description="Plan the formation of paper 2 (Lippi & Marino 2018) by dynamic programming.")
    ap.add_argument("problem", help="case1, case2 (paper 2, Sec. IV-A/B) or a problem YAML")
    ap.add_argument("--grid", nargs=2, type=int, metavar=("NPHI", "NPHIDOT"), help="grid size (default: the problem's)")
    ap.add_argument("--out", default=".", help="output directory (default: .)")
    ap.add_argument("--no-figures", action="store_true", help="write the JSON only")
    a = ap.parse_args(argv)
    try:
        r, _, _ = run_plan(a.problem, tuple(a.grid) if a.grid else None, a.out, not a.no_figures)
    except ConfigError as exc:
        print(f"ct_plan: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"ct_plan: error: {exc}", file=sys.stderr)
        return 2
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
