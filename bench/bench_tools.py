"""Benchmark of the run tools on a recording (issue 13's targets are for the `make demo` one).

- ``ct_info_s``: wall time of ``ct_info RUN.mcap`` (the process, median of 3);
- ``ct_report_s``: wall time of ``ct_report RUN.mcap --no-figures`` (the process, once);
  ``ct_report_figures_s``: the same with the PNG figures (the default);
- ``ct_export_s``: wall time of ``ct_export RUN.mcap`` of every topic, ``--format csv`` and
  ``--format parquet`` (the process, once each), with the size of what it wrote;
- ``ct_play_rate0``: ``ct_play --rate 0`` of every topic to one subscriber process (this one,
  raw subscriptions to every topic, spun by the graph's LeanExecutor): wall time, messages
  received, the recording's log-time span over the play time (``x_real_time``);
  ``ct_play_rate0_single_threaded_subscriber``: the same into a subscriber spun by rclpy's
  SingleThreadedExecutor (one callback per spin_once: slower than the player, so it loses
  what overflows its depth-1000 queues);
- ``ct_play_rate1``: ``ct_play --rate 1`` of the last 10 s, same subscriber: ct_play's own
  publish-time error (time it published minus due time) median and max [ms].

Targets (issue 13, on the 118 s / ~100k message `make demo` recording): ct_info <= 0.5 s,
ct_report <= 10 s, --rate 0 >= 10x real time, --rate 1 publish-time error median <= 1 ms.

Writes ``bench/results/tools.json`` with the recording used, its size and message count, and
the machine's load average before and after each step (``uptime``'s 1/5/15-min figures; this
machine is shared: say so when comparing).

Run from the repository root: ``.venv/bin/python bench/bench_tools.py [--mcap RUN.mcap]``
(default: the newest ``runs/*B_pilot.mcap``).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "tools.json"
BIN = Path(sys.prefix) / "bin"


CPU: dict[str, float] = {}   # CPU time [s, user + system] of the last _timed process, by label


def _timed(argv: list[str], env: dict[str, str], label: str = "") -> tuple[float, subprocess.CompletedProcess]:
    """Wall time of one process [s]; its CPU time goes to CPU[label] (on the shared machine
    the wall time grows with the load average, the CPU time much less)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=900)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if label:
        CPU[label] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, p


def _play_to_subscriber(mcap: Path, extra: list[str], env: dict[str, str],
                        executor: str = "lean") -> dict:
    """ct_play into one subscriber node in this process, spun by ``executor``: ``lean``
    (cable_transport_ros.executor.LeanExecutor, what every node of the graph spins) or
    ``single_threaded`` (rclpy's SingleThreadedExecutor; one callback per spin_once)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from cable_transport_ros.executor import LeanExecutor

    from cable_transport_tools.info import recording_info
    from cable_transport_tools.recorder import _message_class

    info = recording_info(mcap)
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_tools_sink", context=ctx)
    count = [0]
    for t in info.topics:
        reliable = all(q.get("reliability") == "reliable" for q in t.qos) if t.qos else True
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE if reliable
                         else ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(_message_class(t.type), t.topic,
                                 lambda _d: count.__setitem__(0, count[0] + 1), qos, raw=True)
    ex = (LeanExecutor(context=ctx, freeze_gc=False) if executor == "lean"
          else SingleThreadedExecutor(context=ctx))
    ex.add_node(node)
    proc = subprocess.Popen([str(BIN / "ct_play"), str(mcap), "--wait-subscribers", "-q", *extra],
                            stderr=subprocess.PIPE, text=True, env=env)
    while proc.poll() is None:
        ex.spin_once(timeout_sec=0.01)
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    err = proc.stderr.read() if proc.stderr else ""
    node.destroy_node()
    ctx.try_shutdown()
    m = re.search(r"in ([\d.]+) s \(([\d.]+) x the recording's time\)(?:, publish-time error "
                  r"median ([\d.]+) ms, max ([\d.]+) ms)?", err)
    out = {"executor": executor, "received": count[0], "ct_play_line": err.strip().splitlines()[-1] if err.strip() else ""}
    if m:
        out.update(wall_s=float(m.group(1)), x_real_time=float(m.group(2)))
        if m.group(3):
            out.update(publish_error_median_ms=float(m.group(3)),
                       publish_error_max_ms=float(m.group(4)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mcap", type=Path)
    args = ap.parse_args(argv or [])
    mcap = args.mcap or max((ROOT / "runs").glob("*B_pilot.mcap"), default=None,
                            key=lambda p: p.stat().st_mtime)
    if mcap is None:
        print("bench_tools: no recording (run `make demo` first, or pass --mcap)")
        return 1
    env = dict(os.environ, AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH", sys.prefix),
               ROS_DOMAIN_ID=str(60 + os.getpid() % 30),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    from cable_transport_tools.info import recording_info

    info = recording_info(mcap)
    load_before = os.getloadavg()
    loads: dict[str, list[float]] = {}
    info_s, info_cpu = [], []
    for _ in range(3):
        info_s.append(_timed([str(BIN / "ct_info"), str(mcap)], env, "ct_info")[0])
        info_cpu.append(CPU["ct_info"])
    loads["ct_info"] = list(os.getloadavg())
    report_s, rp = _timed([str(BIN / "ct_report"), str(mcap), "--no-figures"], env, "ct_report")
    loads["ct_report"] = list(os.getloadavg())
    figures_s, _ = _timed([str(BIN / "ct_report"), str(mcap)], env, "ct_report_figures")
    loads["ct_report_figures"] = list(os.getloadavg())
    export: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in ("csv", "parquet"):
            out = Path(tmp) / fmt
            t, ep = _timed([str(BIN / "ct_export"), str(mcap), "--format", fmt, "--out", str(out)],
                           env, "ct_export")
            files = list(out.glob(f"*.{fmt}"))
            export[fmt] = {"wall_s": t, "cpu_s": CPU["ct_export"], "rc": ep.returncode, "files": len(files),
                           "bytes": sum(f.stat().st_size for f in files)}
            loads[f"ct_export_{fmt}"] = list(os.getloadavg())
    rate0 = _play_to_subscriber(mcap, ["--rate", "0"], env)
    loads["ct_play_rate0"] = list(os.getloadavg())
    rate0_ste = _play_to_subscriber(mcap, ["--rate", "0"], env, executor="single_threaded")
    loads["ct_play_rate0_single_threaded"] = list(os.getloadavg())
    # the last 10 s (a demo recording starts with the graph's start-up, no ticks yet)
    start = max(0.0, info.duration_s - 10.0)
    rate1 = _play_to_subscriber(mcap, ["--rate", "1", "--start", f"{start:.3f}"], env)
    loads["ct_play_rate1"] = list(os.getloadavg())
    result = {
        "recording": {"path": str(mcap), "bytes": info.size_bytes,
                      "messages": info.message_count, "log_span_s": info.duration_s},
        "ct_info_s": {"median": statistics.median(info_s), "runs": info_s,
                      "cpu_s_median": statistics.median(info_cpu)},
        "ct_report_s": report_s, "ct_report_cpu_s": CPU["ct_report"], "ct_report_rc": rp.returncode,
        "ct_report_figures_s": figures_s, "ct_report_figures_cpu_s": CPU["ct_report_figures"],
        "ct_export_s": export,
        "ct_play_rate0": rate0, "ct_play_rate0_single_threaded_subscriber": rate0_ste,
        "ct_play_rate1": rate1,
        "targets": {"ct_info_s": 0.5, "ct_report_s": 10.0, "rate0_x_real_time": 10.0,
                    "rate1_publish_error_median_ms": 1.0},
        "machine": {"cpus": os.cpu_count(), "load_avg_before": load_before,
                    "load_avg_after": os.getloadavg(), "load_avg_after_each": loads,
                    "uptime": subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip(),
                    "note": "2-core VM shared with other developers' work while measured"},
    }
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
