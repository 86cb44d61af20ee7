"""The machine's own real-time floor: how often an empty wall-clock loop misses a tick here.

The node graph's real-time target counts a tick as missed when sim_node's timer fires one
period or more late (``sim_node.lockstep.RealtimeStats``). This benchmark runs, with no ROS and
nothing else of ours running, the same count on two loops of one Python thread:

- ``paced``: sleep until the next deadline of a ``rate_hz`` schedule, as an rcl timer does
  (a late wake-up skips the periods it missed), and do nothing else; the missed-tick
  fraction is ``missed / (fired + missed)``, as in ``bench_graph.py``;
- ``spin``: a busy loop reading ``time.monotonic()``; every gap between two reads longer than
  ``--gap-ms`` is time the thread did not have the CPU although it never blocked. On a
  machine of our own such gaps are rare and short; in a virtual machine whose host
  deschedules the virtual CPU they are frequent and long, and the kernel's steal counter
  (``/proc/stat``) may not show them.

Whatever the graph does, its real-time figures cannot be better than ``paced`` at the same
rate. Writes ``bench/results/jitter.json``::

    {"paced": {"100": {"missed_tick_fraction":.., "missed_ticks":.., "fired":..,
                       "late_ms": {"median":.., "p99":.., "max":..}}, "50": {...}},
     "spin": {"gaps":.., "lost_fraction":.., "max_gap_ms":.., "gap_ms_p90":.., "steal_s":..},
     "seconds":.., "machine": {...}}

Run: ``.venv/bin/python bench/bench_jitter.py [--seconds S] [--rates 50 100]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "jitter.json"


def _stats(period_s: float):
    # the simulator's own counter, so the floor and the graph count alike
    from sim_node.lockstep import RealtimeStats

    return RealtimeStats(period_s)


def _pct(sorted_vals: list[float], q: float) -> float:
    return sorted_vals[min(len(sorted_vals) - 1, int(q * len(sorted_vals)))] if sorted_vals else 0.0


def paced_loop(rate_hz: float, seconds: float) -> dict:
    """Missed ticks of an empty loop paced at ``rate_hz`` [Hz] for ``seconds`` [s, wall]."""
    period = 1.0 / rate_hz
    stats = _stats(period)
    late: list[float] = []
    fired = 0
    t_next = time.monotonic() + period
    t_end = t_next + seconds
    while t_next < t_end:
        delay = t_next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        now = time.monotonic()
        stats.fired(now)
        fired += 1
        late.append(now - t_next)
        # like an rcl timer: the next deadline is the first one still in the future
        t_next += period * (1 + max(0, int((now - t_next) / period)))
    late.sort()
    missed = stats.missed_ticks
    return {"missed_tick_fraction": missed / max(1, fired + missed), "missed_ticks": missed,
            "fired": fired, "late_ms": {"median": 1e3 * _pct(late, 0.5),
                                        "p99": 1e3 * _pct(late, 0.99), "max": 1e3 * late[-1]}}


def _steal_s() -> float:
    """Steal time of all CPUs so far [s] (the 8th value of /proc/stat's ``cpu`` line)."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def spin_gaps(seconds: float, gap_s: float) -> dict:
    """Busy loop: gaps longer than ``gap_s`` [s] between consecutive clock reads."""
    steal0 = _steal_s()
    gaps: list[float] = []
    last = t0 = time.monotonic()
    t_end = t0 + seconds
    while last < t_end:
        now = time.monotonic()
        if now - last > gap_s:
            gaps.append(now - last)
        last = now
    gaps.sort()
    return {"gaps": len(gaps), "lost_fraction": sum(gaps) / (last - t0),
            "max_gap_ms": 1e3 * (gaps[-1] if gaps else 0.0), "gap_ms_p90": 1e3 * _pct(gaps, 0.9),
            "steal_s": _steal_s() - steal0, "gap_threshold_ms": 1e3 * gap_s}


def measure_floor(rates: list[float], seconds: float) -> dict:
    """``paced`` for each rate; used by ``bench_graph.py`` right before its real-time runs."""
    return {str(int(r)): paced_loop(r, seconds) for r in rates}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds per loop")
    ap.add_argument("--rates", type=float, nargs="+", default=[50.0, 100.0])
    ap.add_argument("--gap-ms", type=float, default=2.0, help="spin: a gap longer than this [ms]")
    args = ap.parse_args(argv if argv is not None else [])
    result = {"paced": measure_floor(args.rates, args.seconds),
              "spin": spin_gaps(args.seconds, args.gap_ms / 1e3), "seconds": args.seconds,
              "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                          "kernel": platform.release(), "load_avg": os.getloadavg()[0]}}
    for rate, r in result["paced"].items():
        print(f"   paced {rate:>4s} Hz: missed {100 * r['missed_tick_fraction']:.1f} % of ticks, "
              f"late median {r['late_ms']['median']:.2f} ms, p99 {r['late_ms']['p99']:.1f} ms, "
              f"max {r['late_ms']['max']:.1f} ms", flush=True)
    s = result["spin"]
    print(f"   spin: {s['gaps']} gaps > {args.gap_ms} ms, {100 * s['lost_fraction']:.1f} % of the "
          f"time lost, longest {s['max_gap_ms']:.1f} ms, steal counter {s['steal_s']:.2f} s")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(f"   wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
