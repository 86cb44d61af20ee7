"""Paper 2's planner: plan time of both case studies on the 1217 x 161 grid, end to end (stage
costs + DP + path), best and median of N runs, with the phase split; and the grid-refinement
study of phi(0) and J* (three grids) for docs/PAPER2_RESULTS.md. Writes bench/results/planner.json.

Run: ``make bench BENCH_ARGS=planner`` or ``.venv/bin/python bench/bench_planner.py``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from pathlib import Path

from cable_transport.planning.planner import plan
from cable_transport.planning.problem import load_problem
from cable_transport.planning.problem import problem_from_dict

RESULTS = Path(__file__).resolve().parent / "results" / "planner.json"
GRID = (1217, 161)
REFINEMENT = ((153, 21), (305, 41), (609, 81), (1217, 161), (2433, 321))
REPEATS = 7


def _volume_variant(case: str, kind: str):
    import yaml

    from cable_transport.planning.problem import CASES

    d = yaml.safe_load(CASES[case].read_text())
    d["volume"] = {"kind": kind}
    return problem_from_dict(d, CASES[case].parent)


def main() -> int:
    out: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                             "load_avg_at_start": os.getloadavg()[0]}, "repeats": REPEATS}
    for case in ("case1", "case2"):
        prob = load_problem(case).with_grid(*GRID)
        plan(prob)  # warm caches (imports, BLAS threads)
        times, r = [], None
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            r = plan(prob)
            times.append(time.perf_counter() - t0)
        out[case] = {"grid": list(GRID), "plan_time_s": min(times), "plan_time_median_s": statistics.median(times),
                     "J": r.J, "phi0": r.phi0, "timing_s": r.timing}
        print(f"{case}: plan {min(times):.3f} s best, {statistics.median(times):.3f} s median of {REPEATS}"
              f"  J = {r.J:.6f}  phi0 = {r.phi0:.4f}  split {({k: round(v, 3) for k, v in r.timing.items()})}")
        ref = []
        for g in REFINEMENT:
            rr = plan(load_problem(case).with_grid(*g))
            ref.append({"grid": list(g), "J": rr.J, "J_path": rr.J_path, "phi0": rr.phi0, "plan_time_s": rr.plan_time_s})
            print(f"   grid {g}: J = {rr.J:.6f}  phi0 = {rr.phi0:.5f}  ({rr.plan_time_s:.2f} s)")
        out[case]["refinement"] = ref
    # how case 2 depends on the volume's definition (gamma_3 V^-1 of (29))
    out["case2_volume_kinds"] = {}
    for kind in ("force", "force_normalized", "wrench_span"):
        rr = plan(_volume_variant("case2", kind).with_grid(609, 81))
        idx = [int(round(t / 0.05)) for t in (0.0, 1.5, 4.5, 7.5, 11.5, 13.0)]
        out["case2_volume_kinds"][kind] = {"grid": [609, 81], "J": rr.J, "phi0": rr.phi0,
                                           "phi_at_phases": [float(rr.phi[i]) for i in idx],
                                           "tension_range_N": [float(rr.tensions.min()), float(rr.tensions.max())]}
        print(f"case2 with volume {kind}: phi0 = {rr.phi0:.4f}, phi at phases {[round(float(rr.phi[i]), 3) for i in idx]}")
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1))
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
