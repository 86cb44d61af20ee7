"""Paper 2 through the node graph (every node its own process, lockstep, noise): the full 13 s
runs of hetero_case1 and hetero_case2 (real-time factor, errors, executed phi, load share), and
the disturbance test of issue 12: a constant 5 N horizontal force on the object, lateral to the
motion (+y), during the translation (1.5-11.5 s), with case 1 and with case 2.
Writes bench/results/hetero.json. Run: ``make bench BENCH_ARGS=hetero``.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import replace
from pathlib import Path

from cable_transport_tools.demo import run_scenario
from cable_transport_tools.scenario import load_scenario

RESULTS = Path(__file__).resolve().parent / "results" / "hetero.json"
KEYS = ("rtf", "max_pos_err_m", "max_rot_err_deg", "max_anchor_err_m",
        "max_phi_err_rad", "ground_wrench_max_N", "uav_load_share", "uav_load_share_planned",
        "cable_tension_true_min_N", "cable_tension_true_max_N", "latency_ms", "sim_diagnostics")
DISTURBANCE = {"disturbance_force": [0.0, 5.0, 0.0], "disturbance_window_s": [1.5, 11.5]}


def _run(name: str, extra_sim: dict | None = None) -> dict:
    sc = load_scenario(name)
    if extra_sim:
        params = {k: dict(v) for k, v in sc.params.items()}
        params["sim_node"] = {**params.get("sim_node", {}), **extra_sim}
        sc = replace(sc, params=params)
    with tempfile.TemporaryDirectory() as d:
        s = run_scenario(sc, Path(d), figures=False, quiet=True, domain_id=60 + os.getpid() % 30)
    return {k: s.get(k) for k in KEYS if k in s} | {"status": s["status"], "sim_seconds": s.get("sim_seconds")}


def main() -> int:
    out = {"load_avg_at_start": os.getloadavg()[0], "cpus": os.cpu_count()}
    for case in ("hetero_case1", "hetero_case2"):
        out[case] = _run(case)
        out[case + "_disturbed_5N_y"] = _run(case, DISTURBANCE)
        for k in (case, case + "_disturbed_5N_y"):
            r = out[k]
            print(f"{k}: pos {1000 * r['max_pos_err_m']:.2f} mm, rot {r['max_rot_err_deg']:.3f} deg, "
                  f"phi err {r['max_phi_err_rad']:.4f} rad, ground force max {r['ground_wrench_max_N']:.2f} N, "
                  f"UAV share {100 * r['uav_load_share']:.2f} % (plan {100 * r['uav_load_share_planned']:.2f} %), "
                  f"rtf {r.get('rtf')}")
    out["load_avg_at_end"] = os.getloadavg()[0]
    RESULTS.write_text(json.dumps(out, indent=1))
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
