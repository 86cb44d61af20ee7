"""How soon are a restarted publisher's messages received? FastDDS defaults against the graph's
profile (cable_transport_tools.dds_profile), issue 14.

Each configuration: 12 busy participants (100 Hz, 4 topics out and 4 in each: the load of a
graph of separate processes), the recorder (``ct_record``, every topic) and one plain
subscriber ("watcher") of ``/bench/reference``; a 100 Hz publisher of ``/bench/reference``
(header.stamp = wall time of publishing) is started, killed with SIGKILL after
``--life`` s, and started again, ``--restarts`` times. Per restart: how long after its first
message the first message the recorder recorded and the watcher received was published, in
[ms] (0 = the first message itself). The first start is the recorder's topic discovery (its
``discovery_period_s`` poll) and is reported apart.

    .venv/bin/python bench/bench_rediscovery.py [--rounds 2] [--restarts 8] [--out FILE]

And the price: the CPU time that 15 idle participants (nothing but discovery) take together,
per configuration. The configurations alternate (defaults, the graph's profile, announcements
every 1 s, defaults, ...) so that a change of the machine's load hits each. Writes
``bench/results/rediscovery.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "rediscovery.json"
TOPIC = "/bench/reference"

PUBLISHER = r"""
import sys, time, rclpy
from geometry_msgs.msg import PoseStamped
rclpy.init()
node = rclpy.create_node(sys.argv[1])
pubs = [node.create_publisher(PoseStamped, t, 10) for t in sys.argv[2].split(',')]
subs = [node.create_subscription(PoseStamped, t, lambda m: None, 10) for t in sys.argv[3].split(',') if t]
first = []
def tick():
    m = PoseStamped()
    ns = time.time_ns()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
    if not first:
        first.append(ns)
        print(f'FIRST {ns}', flush=True)
    for p in pubs:
        p.publish(m)
node.create_timer(0.01, tick)
rclpy.spin(node)
"""

WATCHER = r"""
import sys, rclpy
from geometry_msgs.msg import PoseStamped
rclpy.init()
node = rclpy.create_node('watcher')
def got(m):
    print(f'RX {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec}', flush=True)
node.create_subscription(PoseStamped, sys.argv[1], got, 100)
rclpy.spin(node)
"""


IDLE = "import rclpy; rclpy.init(); rclpy.spin(rclpy.create_node('idle'))"


def _env(profile: str | None, domain: int) -> dict[str, str]:
    from cable_transport_tools.dds_profile import PROFILE_ENV_VARS

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    for var in PROFILE_ENV_VARS:
        env.pop(var, None)
    if profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
    return env


def _first_after(stamps: list[int], t_ns: int, until_ns: int) -> float | None:
    later = [s for s in stamps if t_ns <= s < until_ns]
    return (min(later) - t_ns) / 1e6 if later else None


def one_config(profile: str | None, domain: int, restarts: int, life_s: float, work: Path) -> dict:
    from cable_transport_tools.mcap_io import read_messages

    env = _env(profile, domain)
    procs: list[subprocess.Popen] = []

    def start(argv: list[str], log: Path) -> subprocess.Popen:
        p = subprocess.Popen(argv, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)
        procs.append(p)
        return p

    n_load = 12
    mcap = work / "rec.mcap"
    try:
        start([str(Path(sys.prefix) / "bin" / "ct_record"), "--ros-args", "-p", f"output:={mcap}"],
              work / "recorder.log")
        for i in range(n_load):
            outs = ",".join(f"/bench/load{i}_{k}" for k in range(4))
            ins = ",".join(f"/bench/load{(i + 1) % n_load}_{k}" for k in range(4))
            start([sys.executable, "-c", PUBLISHER, f"load{i}", outs, ins], work / f"load{i}.log")
        start([sys.executable, "-c", WATCHER, TOPIC], work / "watcher.log")
        time.sleep(6.0)
        windows = []
        for k in range(restarts + 1):
            log = work / f"pub{k}.log"
            p = start([sys.executable, "-c", PUBLISHER, "reference_publisher", TOPIC, ""], log)
            time.sleep(life_s)
            p.send_signal(signal.SIGKILL)
            p.wait()
            end_ns = time.time_ns()
            first = [ln for ln in log.read_text().splitlines() if ln.startswith("FIRST ")]
            windows.append((int(first[0].split()[1]) if first else None, end_ns))
            time.sleep(1.0)
    finally:
        for p in procs:  # the recorder first, then the rest
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=20.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    if procs[0].returncode != 0:
        raise RuntimeError(f"the recorder exited {procs[0].returncode}: "
                           + (work / "recorder.log").read_text()[-2000:])
    recorded = sorted(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                      for topic, _t, msg in read_messages(mcap) if topic == TOPIC)
    watched = sorted(int(ln.split()[1]) for ln in (work / "watcher.log").read_text().splitlines()
                     if ln.startswith("RX "))
    rows = [{"recorder_ms": _first_after(recorded, t0, t1) if t0 else None,
             "watcher_ms": _first_after(watched, t0, t1) if t0 else None,
             "published": t0 is not None} for t0, t1 in windows]
    return {"profile": profile or "FastDDS defaults", "first_start": rows[0], "restarts": rows[1:]}


def idle_cpu(profile: str | None, domain: int, seconds: float, participants: int = 15) -> float:
    """CPU time per second [s/s] that ``participants`` idle nodes (one process each, nothing
    but discovery) take together: the price of the announcements."""
    sys.path.insert(0, str(HERE))
    from bench_executor import _proc_cpu_s

    env = _env(profile, domain)
    procs = [subprocess.Popen([sys.executable, "-c", IDLE], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL) for _ in range(participants)]

    def cpu_s() -> float:
        return sum(_proc_cpu_s(p.pid) for p in procs)

    try:
        time.sleep(15.0)  # started and discovered
        c0, t0 = cpu_s(), time.monotonic()
        time.sleep(seconds)
        return (cpu_s() - c0) / (time.monotonic() - t0)
    finally:
        for p in procs:
            p.kill()  # SIGKILL: an rclpy.spin can hang on SIGINT (seen once here)
            p.wait()


def _summary(rows: list[dict], key: str) -> dict:
    vals = [r[key] for r in rows if r["published"]]
    got = [v for v in vals if v is not None]
    return {"restarts": len(vals), "never_received": len(vals) - len(got),
            "late": sum(1 for v in got if v > 0), "median_ms": statistics.median(got) if got else None,
            "max_ms": max(got) if got else None}


def main(argv: list[str] | None = None) -> int:
    from cable_transport_tools import dds_profile

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--restarts", type=int, default=8)
    ap.add_argument("--life", type=float, default=10.0, help="seconds each publisher runs")
    ap.add_argument("--idle-s", type=float, default=30.0, help="seconds of the idle-cost sample")
    ap.add_argument("--domain-base", type=int, default=170)
    ap.add_argument("--out", type=Path, default=RESULTS)
    a = ap.parse_args(argv)
    configs = {"FastDDS defaults": None,
               "graph profile (0.5 s)": str(dds_profile.profile_file(dds_profile.profiles_xml())),
               "announcements every 1 s": str(dds_profile.profile_file(
                   dds_profile.profiles_xml(announcement_period_ns=1_000_000_000)))}
    runs: dict[str, list[dict]] = {name: [] for name in configs}
    idle: dict[str, list[float]] = {name: [] for name in configs}
    t_start = time.monotonic()
    domain = a.domain_base
    with tempfile.TemporaryDirectory(prefix="ct_rediscovery_") as tmp:
        for r in range(a.rounds):
            for name, prof in configs.items():
                domain += 1
                work = Path(tmp) / f"{domain}"
                work.mkdir()
                res = one_config(prof, domain, a.restarts, a.life, work)
                runs[name].append(res)
                print(name, json.dumps([x["recorder_ms"] for x in res["restarts"]]),
                      json.dumps([x["watcher_ms"] for x in res["restarts"]]), flush=True)
            for name, prof in configs.items():
                domain += 1
                idle[name].append(idle_cpu(prof, domain, a.idle_s))
                print(name, "idle CPU", idle[name][-1], flush=True)
    summary = {name: {**{who: _summary([x for run in rs for x in run["restarts"]], f"{who}_ms")
                         for who in ("recorder", "watcher")},
                      "idle_cpu_s_per_s": statistics.median(idle[name])}
               for name, rs in runs.items()}
    for name, s in summary.items():
        print(f"{name}: recorder {s['recorder']}\n  watcher {s['watcher']}\n"
              f"  15 idle participants: {s['idle_cpu_s_per_s']:.3f} CPU-s per s")
    out = {"what": __doc__.split("\n")[0], "command": "bench/bench_rediscovery.py " + " ".join(argv or sys.argv[1:]),
           "profile": dds_profile.profiles_xml(), "summary": summary, "runs": runs, "idle_cpu_s_per_s": idle,
           "wall_s": round(time.monotonic() - t_start, 1), "load_average_at_end": list(os.getloadavg()),
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
           "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
