"""Trace a real-time run of scenario B and say what its missed ticks are made of (issue 15).

Runs B (every node its own process unless ``--composed``) in real-time mode at ``--rate`` with
sim_node's timing trace on (``CT_SIM_TRACE``, sim_node/sim_node/trace.py) and, right before,
the machine's floor (``bench_jitter.paced_loop``: an empty loop at that rate). Then, from the
trace, per tick: how late the tick timer fired against its schedule, how long the tick's work
took, and when the commands computed from each published state came back. A missed tick is a
timer firing a period or more late; each is attributed to what preceded it: the previous tick's
own work running over (``overrun``), the commands' callbacks keeping sim_node busy past the
deadline (``commands``), or sim_node idle yet woken late (``wake-up``: the machine or the
executor's wait).

Usage: ``.venv/bin/python bench/trace_realtime.py --rate 50 --seconds 10 [--out trace.npz]``
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def analyse(fire: np.ndarray, cmd: np.ndarray, pub: np.ndarray, period_s: float,
            phys: np.ndarray | None = None) -> dict:
    """Figures of one trace (arrays as written by sim_node.trace.Trace)."""
    t = fire[:, 0]
    gaps = np.diff(t)
    phase0 = t[0]
    # the timer keeps its phase: the k-th call is due at phase0 + k' period for some k'
    slot = np.round((t - phase0) / period_s)
    late = t - (phase0 + slot * period_s)
    missed_at = np.nonzero(gaps >= 2.0 * period_s - 1e-4)[0]
    causes = {"overrun": 0, "commands": 0, "wake-up": 0}
    detail = []
    for i in missed_at:
        t_prev, work_prev = t[i], fire[i, 2]
        t_next = t[i + 1]
        due = t_prev + period_s
        busy_cmd = cmd[(cmd[:, 0] > due) & (cmd[:, 0] < t_next)] if len(cmd) else cmd
        if t_prev + work_prev > due:
            cause = "overrun"
        elif len(busy_cmd):
            cause = "commands"
        else:
            cause = "wake-up"
        causes[cause] += 1
        detail.append({"at_s": round(float(t_prev - phase0), 4), "gap_ms": round(1e3 * float(t_next - t_prev), 2),
                       "work_prev_ms": round(1e3 * float(work_prev), 2),
                       "work_prev_cpu_ms": round(1e3 * float(fire[i, 3]), 2),
                       "physics_prev_ms": round(1e3 * float(phys[i]), 2) if phys is not None and i < len(phys) else None,
                       "cause": cause,
                       "commands_in_gap": int(len(busy_cmd))})
    # state -> command latency per (tick, uav)
    sent = {int(k): w for w, k in pub}
    lat = np.array([w - sent[int(k)] for w, _u, k, _o in cmd if int(k) in sent])
    # commands applied one tick later than computed for
    lag = cmd[:, 3] - cmd[:, 2] if len(cmd) else np.zeros(0)
    return {"ticks": int(len(t)), "missed_ticks": int(sum(np.floor(gaps[missed_at] / period_s - 1.0 + 1e-9))),
            "missed_events": int(len(missed_at)), "causes": causes,
            "work_cpu_ms": {"median": float(1e3 * np.median(fire[:, 3])), "p99": float(1e3 * np.quantile(fire[:, 3], 0.99)),
                            "max": float(1e3 * fire[:, 3].max())},
            "work_ms": {"median": float(1e3 * np.median(fire[:, 2])), "p99": float(1e3 * np.quantile(fire[:, 2], 0.99)),
                        "max": float(1e3 * fire[:, 2].max())},
            "timer_late_ms": {"median": float(1e3 * np.median(late)), "p99": float(1e3 * np.quantile(late, 0.99)),
                              "max": float(1e3 * late.max())},
            "latency_ms": {"median": float(1e3 * np.median(lat)) if len(lat) else None,
                           "p99": float(1e3 * np.quantile(lat, 0.99)) if len(lat) else None},
            "commands_after_their_tick": int((lag > 0).sum()), "commands": int(len(cmd)),
            "rtf_wall": float(len(t) * period_s / (t[-1] - t[0] + period_s)),
            "missed": detail[:40]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--composed", action="store_true")
    ap.add_argument("--out", default="", help="keep the raw trace here (.npz)")
    ap.add_argument("--domain", type=int, default=91)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from bench_jitter import paced_loop
    from cable_transport_tools.demo import run_scenario
    from cable_transport_tools.scenario import load_scenario

    os.chdir(HERE.parent)
    sc = replace(load_scenario("B_pilot"), control_rate_hz=args.rate)
    floor = paced_loop(args.rate, args.seconds)
    with tempfile.TemporaryDirectory() as d:
        trace = args.out or str(Path(d) / "trace.npz")
        s = run_scenario(sc, Path(d), duration_s=args.seconds, composed=args.composed, mode="realtime",
                         domain_id=args.domain, figures=False, quiet=True,
                         env_overrides={"CT_SIM_TRACE": trace})
        z = np.load(trace)
        out = analyse(z["fire"], z["cmd"], z["pub"], 1.0 / args.rate, z["phys"])
    out.update(rate_hz=args.rate, composed=args.composed, load_avg=os.getloadavg()[0],
               floor_missed_tick_fraction=floor["missed_tick_fraction"], summary_rtf=s["rtf"],
               summary_max_pos_err_mm=1e3 * s["max_pos_err_m"],
               summary_max_rot_err_deg=s.get("max_rot_err_deg"),
               sim_node_scheduling=s.get("scheduling", {}).get("sim_node", ""))
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
