"""Benchmark of rclpy executors: a two-process ping-pong of a small message over FastDDS.

Process A (this one) publishes ``cable_transport_msgs/UavCommand`` with ``tick = k`` on
``/bench/ping``; process B (a subprocess running this file with ``--peer``) echoes every
message it receives on ``/bench/pong``; A publishes ``k + 1`` when it receives the echo of
``k``. QoS RELIABLE, KEEP_LAST depth 10, VOLATILE; ordinary (non-raw) rclpy messages on both
sides. Both processes use the same executor, once ``rclpy.executors.SingleThreadedExecutor``
(``single_threaded``) and once ``cable_transport_ros.executor.LeanExecutor`` (``lean``);
``--repeats`` runs of each, alternating (the machine's load then changes both alike), every
run a fresh pair of processes in its own ROS_DOMAIN_ID (``--domain``, ``--domain + 1``, ...;
localhost discovery).

A waits for discovery (``publisher.get_subscription_count() > 0`` and B's publisher in the
graph), runs ``--warmup`` round trips (a ping without an echo within 0.5 s is sent again:
the first echoes can be lost while B's publisher is still matching A's subscription; such
resends are counted), then ``--round-trips`` timed ones. Figures over the timed window:
- ``round_trips_per_s``: round trips / wall time of the window,
- ``rtt_us``: median and p99 of the round-trip time (``time.perf_counter`` from publish to
  the echo's callback in A),
- ``cpu_us_per_rt``: CPU time (user + system, all threads of the process) per round trip,
  for A from ``resource.getrusage`` over its window and for B from ``resource.getrusage``
  taken by B itself at the first and at the end-marker ping of the window (same number of
  round trips); ``cpu_us_per_rt_B_proc_stat`` is B's figure read by A from
  ``/proc/<pid>/stat`` (10 ms clock ticks) over A's window, as a cross-check.

Writes ``bench/results/executor.json``::

    {"single_threaded": {"round_trips": N, "round_trips_per_s": .., "rtt_us": {"median", "p99"},
                         "cpu_us_per_rt": {"A": .., "B": ..}, "cpu_us_per_rt_B_proc_stat": ..,
                         "resends": .., "runs": [{same figures of one run, "wall_s",
                                                  "discovery_s", "domain_id"}, ...]},
     "lean": {...}, "cpu_ratio_A_single_over_lean": .., "cpu_ratio_B_single_over_lean": ..,
     "message": .., "qos": .., "warmup": .., "repeats": .., "machine": {...}}

The figures of each executor are medians over its runs (the p99 too: median of the runs' p99).

Run from the repository root: ``.venv/bin/python bench/bench_executor.py [--round-trips N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import select
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "executor.json"
if str(ROOT / "cable_transport_ros") not in sys.path:
    sys.path.insert(0, str(ROOT / "cable_transport_ros"))

PING, PONG = "/bench/ping", "/bench/pong"
EXECUTORS = ("single_threaded", "lean")
DEFAULT_DOMAIN = 176  # one domain per run: 176, 177, ... (2 x --repeats of them)
DISCOVERY_TIMEOUT_S = 30.0
RESEND_AFTER_S = 0.5


def _ros_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("AMENT_PREFIX_PATH", str(ROOT / ".venv"))
    return env


def _qos() -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _executor(kind: str, context: Any) -> Any:
    if kind == "single_threaded":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    if kind == "lean":
        from cable_transport_ros.executor import LeanExecutor

        return LeanExecutor(context)
    raise ValueError(f"unknown executor {kind!r} (one of {EXECUTORS})")


def _cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def _proc_cpu_s(pid: int) -> float:
    """utime + stime of process ``pid`` (all threads) from /proc/<pid>/stat [s]."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# ------------------------------------------------------------------------------- process B
def peer(kind: str, domain: int, start_tick: int, end_tick: int, deadline_s: float) -> int:
    """Echo every ping; report own CPU between the pings ``start_tick`` and ``end_tick``
    (one JSON line on stdout), then go on echoing until killed or ``deadline_s``."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from cable_transport_msgs.msg import UavCommand

    parent = os.getppid()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("bench_executor_echo", context=context)
    pub = node.create_publisher(UavCommand, PONG, _qos())
    marks: dict[str, float] = {}

    def on_ping(msg: UavCommand) -> None:
        if msg.tick == start_tick and "start" not in marks:
            marks["start"] = _cpu_s()
        elif msg.tick == end_tick and "end" not in marks:
            marks["end"] = _cpu_s()
        pub.publish(msg)
        if msg.tick == end_tick and "reported" not in marks:
            marks["reported"] = 1.0
            print(json.dumps({"cpu_s": marks["end"] - marks.get("start", marks["end"])}),
                  flush=True)

    node.create_subscription(UavCommand, PING, on_ping, _qos())
    ex = _executor(kind, context)
    ex.add_node(node)
    end = time.monotonic() + deadline_s
    try:
        while time.monotonic() < end and os.getppid() == parent:
            ex.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ex.shutdown()
        node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
    return 0


# ------------------------------------------------------------------------------- process A
def _read_line(proc: subprocess.Popen, timeout_s: float) -> str | None:
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout_s)
    return proc.stdout.readline() if ready else None


def run_pair(kind: str, domain: int, round_trips: int, warmup: int) -> dict[str, Any]:
    """One ping-pong of ``round_trips`` timed round trips with both processes on ``kind``."""
    import rclpy

    from cable_transport_msgs.msg import UavCommand

    start_tick, end_tick = warmup, warmup + round_trips
    cmd = [sys.executable, str(Path(__file__).resolve()), "--peer", kind, "--domain", str(domain),
           "--warmup", str(warmup), "--round-trips", str(round_trips)]
    # this process: same discovery settings (the domain id is passed to rclpy.init)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("AMENT_PREFIX_PATH", str(ROOT / ".venv"))
    proc = subprocess.Popen(cmd, env=_ros_env(domain), stdout=subprocess.PIPE, text=True)
    context = rclpy.Context()
    ex = node = None
    try:
        rclpy.init(context=context, domain_id=domain)
        node = rclpy.create_node("bench_executor_ping", context=context)
        pub = node.create_publisher(UavCommand, PING, _qos())
        st = SimpleNamespace(k=0, t_send=0.0, done=False, resends=0, rtts=[], win={})
        ping = UavCommand(uav_id=3, mode=UavCommand.ATTITUDE, thrust=4.9)
        ping.header.frame_id = "world"
        ping.attitude.w = 1.0

        def send(k: int) -> None:
            ping.tick = k
            st.t_send = time.perf_counter()
            pub.publish(ping)

        def on_pong(msg: UavCommand) -> None:
            if msg.tick != st.k:  # a duplicate of a resent ping
                return
            now = time.perf_counter()
            if start_tick <= st.k < end_tick:
                st.rtts.append(now - st.t_send)
            st.k += 1
            if st.k == start_tick:
                st.win.update(t0=now, cpu0=_cpu_s(), peer0=_proc_cpu_s(proc.pid))
            elif st.k == end_tick:
                st.win.update(t1=time.perf_counter(), cpu1=_cpu_s(), peer1=_proc_cpu_s(proc.pid))
            if st.k > end_tick:
                st.done = True
                return
            send(st.k)

        node.create_subscription(UavCommand, PONG, on_pong, _qos())
        ex = _executor(kind, context)
        ex.add_node(node)
        t_disc = time.monotonic()
        while pub.get_subscription_count() == 0 or node.count_publishers(PONG) == 0:
            if proc.poll() is not None:
                raise RuntimeError(f"peer exited with {proc.returncode} before discovery")
            if time.monotonic() - t_disc > DISCOVERY_TIMEOUT_S:
                raise RuntimeError(f"no discovery within {DISCOVERY_TIMEOUT_S} s")
            ex.spin_once(timeout_sec=0.05)
        discovery_s = time.monotonic() - t_disc
        if start_tick == 0:
            st.win.update(t0=time.perf_counter(), cpu0=_cpu_s(), peer0=_proc_cpu_s(proc.pid))
        send(0)
        deadline = time.monotonic() + 60.0 + round_trips * 0.01
        last_k, last_progress = st.k, time.monotonic()
        while not st.done:
            ex.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            if st.k != last_k:
                last_k, last_progress = st.k, now
            elif now - last_progress > RESEND_AFTER_S:  # echo lost (only while matching)
                st.resends += 1
                last_progress = now
                send(st.k)
            if now > deadline:
                raise RuntimeError(f"{kind}: ping-pong did not finish (at tick {st.k})")
        line = _read_line(proc, 10.0)
        if not line:
            raise RuntimeError(f"{kind}: the peer did not report its CPU time")
        peer_cpu_s = float(json.loads(line)["cpu_s"])
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if ex is not None:
            ex.shutdown()
        if node is not None:
            node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
    w = st.win
    wall = w["t1"] - w["t0"]
    rtt = np.asarray(st.rtts) * 1e6
    return {
        "round_trips": round_trips,
        "round_trips_per_s": round(round_trips / wall, 1),
        "rtt_us": {"median": round(float(np.median(rtt)), 1),
                   "p99": round(float(np.percentile(rtt, 99)), 1)},
        "cpu_us_per_rt": {"A": round((w["cpu1"] - w["cpu0"]) / round_trips * 1e6, 1),
                          "B": round(peer_cpu_s / round_trips * 1e6, 1)},
        "cpu_us_per_rt_B_proc_stat": round((w["peer1"] - w["peer0"]) / round_trips * 1e6, 1),
        "wall_s": round(wall, 3),
        "resends": st.resends,
        "discovery_s": round(discovery_s, 2),
        "domain_id": domain,
    }


def _summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Median over the runs of every figure; the runs themselves under ``runs``."""
    def med(get: Any) -> float:
        return round(float(np.median([get(r) for r in runs])), 1)

    return {
        "round_trips": runs[0]["round_trips"],
        "round_trips_per_s": med(lambda r: r["round_trips_per_s"]),
        "rtt_us": {"median": med(lambda r: r["rtt_us"]["median"]),
                   "p99": med(lambda r: r["rtt_us"]["p99"])},
        "cpu_us_per_rt": {"A": med(lambda r: r["cpu_us_per_rt"]["A"]),
                          "B": med(lambda r: r["cpu_us_per_rt"]["B"])},
        "cpu_us_per_rt_B_proc_stat": med(lambda r: r["cpu_us_per_rt_B_proc_stat"]),
        "resends": sum(r["resends"] for r in runs),
        "runs": runs,
    }


def _table(result: dict[str, Any]) -> str:
    lines = [f"{'executor':16s} {'rt/s':>8s} {'rtt med us':>11s} {'rtt p99 us':>11s} "
             f"{'CPU A us/rt':>12s} {'CPU B us/rt':>12s} {'B /proc':>8s} {'resends':>8s}"]
    for kind in (k for k in EXECUTORS if k in result):
        r = result[kind]
        lines.append(f"{kind:16s} {r['round_trips_per_s']:8.0f} {r['rtt_us']['median']:11.1f} "
                     f"{r['rtt_us']['p99']:11.1f} {r['cpu_us_per_rt']['A']:12.1f} "
                     f"{r['cpu_us_per_rt']['B']:12.1f} {r['cpu_us_per_rt_B_proc_stat']:8.0f} "
                     f"{r['resends']:8d}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--round-trips", type=int, default=3000, help="timed round trips per executor")
    ap.add_argument("--warmup", type=int, default=200, help="round trips before timing")
    ap.add_argument("--domain", type=int, default=DEFAULT_DOMAIN,
                    help="ROS_DOMAIN_ID of the first run (the next runs: domain + 1, ...)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="runs per executor (alternating); figures are medians over the runs")
    ap.add_argument("--executors", nargs="+", choices=EXECUTORS, default=list(EXECUTORS))
    ap.add_argument("--peer", choices=EXECUTORS, help=argparse.SUPPRESS)
    ap.add_argument("--deadline", type=float, default=300.0, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv if argv is not None else [])
    if args.peer:
        return peer(args.peer, args.domain, args.warmup, args.warmup + args.round_trips,
                    args.deadline)

    from rclpy.utilities import get_rmw_implementation_identifier

    result: dict[str, Any] = {}
    machine = {"cpus": os.cpu_count(), "python": platform.python_version(),
               "platform": platform.platform(), "rmw": get_rmw_implementation_identifier(),
               "load_avg_start": round(os.getloadavg()[0], 2)}
    runs: dict[str, list[dict[str, Any]]] = {k: [] for k in args.executors}
    domain = args.domain
    for rep in range(args.repeats):  # alternate the executors: load changes hit both alike
        for kind in args.executors:
            t0 = time.monotonic()
            r = run_pair(kind, domain, args.round_trips, args.warmup)
            domain += 1
            runs[kind].append(r)
            print(f"   {kind} (run {rep + 1}/{args.repeats}): {r['round_trips_per_s']:.0f} "
                  f"round trips/s, CPU/rt A {r['cpu_us_per_rt']['A']:.0f} us, "
                  f"B {r['cpu_us_per_rt']['B']:.0f} us ({time.monotonic() - t0:.1f} s)",
                  flush=True)
    for kind, rs in runs.items():
        result[kind] = _summary(rs)
    if all(k in result for k in EXECUTORS):
        for side in ("A", "B"):
            result[f"cpu_ratio_{side}_single_over_lean"] = round(
                result["single_threaded"]["cpu_us_per_rt"][side]
                / result["lean"]["cpu_us_per_rt"][side], 2)
    result.update({"message": "cable_transport_msgs/msg/UavCommand",
                   "qos": "RELIABLE, KEEP_LAST depth 10, VOLATILE", "warmup": args.warmup,
                   "repeats": args.repeats})
    machine["load_avg_end"] = round(os.getloadavg()[0], 2)
    result["machine"] = machine
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(_table(result))
    print(f"   wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
