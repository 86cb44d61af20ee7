"""Whole node graph: real-time factor and latency against the control rate, two deployments.

Runs scenario B (the scripted pilot, every node a real process over FastDDS, recorder on) for
``--seconds`` of simulated time at each control rate, with
- ``separate``: every node its own OS process (15 processes for 8 UAVs), and
- ``composed``: the controllers composed into one process (like ROS 2 components; 5 processes),
in lockstep (RTF = how much faster than real time the loop closes) and, per rate, once in
real-time mode (missed ticks = the loop could not hold the rate; sim_node raised as ct_demo
raises it, see cable_transport_tools.demo). The figures come from each
run's summary (the recorded MCAP read back with mcap-ros2-support). Right before each
real-time run, ``bench_jitter.paced_loop`` measures the machine's floor at that rate: the
missed ticks of an empty loop with nothing of ours running (``floor_missed_tick_fraction``);
the graph cannot do better than that.

Writes ``bench/results/graph.json``:
``{"lockstep": {"separate": {"100": {"rtf":.., "latency_ms": {"median":.., "p99":..},
"processes":.., "scheduling": [..]}, ...}, "composed": {...}}, "realtime": {...same with
"missed_tick_fraction", "floor_missed_tick_fraction", "floor_late_ms"}, "sim_seconds":..,
"machine": {...}}``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "graph.json"


def _one(sc, rate: float, composed: bool, mode: str, seconds: float, domain: int) -> dict:
    from cable_transport_tools.demo import run_scenario

    floor = None
    if mode == "realtime":
        sys.path.insert(0, str(HERE))
        from bench_jitter import paced_loop

        floor = paced_loop(rate, seconds)

    scr = replace(sc, control_rate_hz=rate)
    with tempfile.TemporaryDirectory() as d:
        s = run_scenario(scr, Path(d), duration_s=seconds, composed=composed, mode=mode,
                         domain_id=domain, figures=False, quiet=True)
    diag = s.get("sim_diagnostics", {})
    ticks = max(1, int(s.get("ticks", 0)))
    out = {"rtf": s["rtf"], "latency_ms": s["latency_ms"], "processes": s["processes"],
           "sim_seconds": s["sim_seconds"], "max_pos_err_m": s["max_pos_err_m"],
           "max_rot_err_deg": s.get("max_rot_err_deg"),
           "max_anchor_err_m": s["max_anchor_err_m"],
           "scheduling": sorted(set(s.get("scheduling", {}).values()))}
    if mode == "realtime":
        missed = int(diag.get("realtime_missed_ticks", 0))
        out["missed_ticks"] = missed
        out["missed_tick_fraction"] = missed / (ticks + missed)
        out["overruns"] = int(diag.get("realtime_overruns", 0))
        out["floor_missed_tick_fraction"] = floor["missed_tick_fraction"]
        out["floor_late_ms"] = floor["late_ms"]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--rates", type=float, nargs="+", default=[50.0, 100.0])
    args = ap.parse_args(argv if argv is not None else [])
    from cable_transport_tools.scenario import load_scenario

    os.chdir(HERE.parent)  # scenario files are found from the repository root
    sc = load_scenario("B_pilot")
    result: dict = {"lockstep": {"separate": {}, "composed": {}},
                    "realtime": {"separate": {}, "composed": {}},
                    "sim_seconds": args.seconds, "scenario": sc.name,
                    "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                "load_avg_start": os.getloadavg()[0]}}
    domain = 60
    for mode in ("lockstep", "realtime"):
        for deployment in ("separate", "composed"):
            for rate in args.rates:
                domain = 60 + (domain - 59) % 30
                t0 = time.monotonic()
                r = _one(sc, rate, deployment == "composed", mode, args.seconds, domain)
                result[mode][deployment][str(int(rate))] = r
                extra = (f", missed {100 * r['missed_tick_fraction']:.1f} % of ticks (empty loop "
                         f"{100 * r['floor_missed_tick_fraction']:.1f} %)" if mode == "realtime" else "")
                print(f"   {mode:8s} {deployment:8s} {rate:5.0f} Hz: rtf {r['rtf']:.2f}, "
                      f"latency median {r['latency_ms']['median']} ms{extra} "
                      f"({time.monotonic() - t0:.0f} s)", flush=True)
    result["machine"]["load_avg_end"] = os.getloadavg()[0]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2, sort_keys=True))
    print(f"   wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
