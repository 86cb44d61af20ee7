"""Benchmark of the forward simulation of paper 2's constrained model (cable_transport.hetero.simulate).

The Sec. IV team from the taut formation (34) at phi = 0.5 rad, hover input plus perturbation,
RK4 / RKMK4 at 1 ms; both forms of B (paper (5) and thrust vector). Writes
``bench/results/hetero_sim.json``::

    {"paper_form": {"duration_s", "dt_s", "wall_s", "us_per_step", "real_time_factor",
                    "residual_max", "velocity_residual_max", "energy_balance_max_J",
                    "work_in_max_abs_J", "tension_min_N", "tension_max_N", ...},
     "thrust_vector": {...},
     "model_path_us_per_step": per-step cost with use_model_accelerations=True (0.1 s run),
     "load_avg_1min": float}

Run: ``python bench/bench_hetero_sim.py [--duration S] [--dt S]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

_HERE = os.path.dirname(os.path.abspath(__file__))
_ROOT = os.path.dirname(_HERE)
if os.path.join(_ROOT, "cable_transport") not in sys.path:
    sys.path.insert(0, os.path.join(_ROOT, "cable_transport"))

from cable_transport.hetero import simulate as hs  # noqa: E402
from cable_transport.hetero.team import sec4_team  # noqa: E402


def _run(duration: float, dt: float, thrust_vector: bool) -> dict:
    t0 = time.perf_counter()
    rec, _ = hs.run_sec4_hover(duration, dt, thrust_vector=thrust_vector)
    wall = time.perf_counter() - t0
    steps = len(rec.t) - 1
    return {"duration_s": duration, "dt_s": dt, "wall_s": wall, "us_per_step": 1e6 * wall / steps,
            "real_time_factor": duration / wall, **hs.summary(rec)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    args = ap.parse_args()
    out = {"paper_form": _run(args.duration, args.dt, False), "thrust_vector": _run(args.duration, args.dt, True)}
    team = sec4_team()
    st = hs.formation_at_rest(team, 0.5)
    hov = hs.hover_input(team, st)
    st = hs.formation_at_rest(team, 0.5, R_a=hov.R_a)
    t0 = time.perf_counter()
    hs.simulate(team, st, hov, 0.1, 1e-3, use_model_accelerations=True)
    out["model_path_us_per_step"] = 1e6 * (time.perf_counter() - t0) / 100
    out["load_avg_1min"] = os.getloadavg()[0]
    path = os.path.join(_HERE, "results", "hetero_sim.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=2)
    for k in ("paper_form", "thrust_vector"):
        r = out[k]
        print(f"{k}: {r['wall_s']:.2f} s wall for {r['duration_s']} s ({r['us_per_step']:.0f} us/step), "
              f"residual {r['residual_max']:.1e}, |A_c v| {r['velocity_residual_max']:.1e}, "
              f"energy balance {r['energy_balance_max_J']:.1e} J (W_in {r['work_in_max_abs_J']:.2f} J)")
    print(f"model path: {out['model_path_us_per_step']:.0f} us/step; wrote {path}")


if __name__ == "__main__":
    main()
