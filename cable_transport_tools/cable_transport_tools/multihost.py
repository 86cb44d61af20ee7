"""The node graph across hosts: ground station and vehicles in separate network namespaces.

``run_multihost(scenario, ...)`` builds a :class:`~cable_transport_tools.netns.Topology` (a
ground-station namespace with sim_node, the task-space controller, the tension distributor,
the anchor reference node, teleop, joy_player and the recorder; one namespace per vehicle with
its ``uav_controller``; veth links to a bridge), runs the scenario with
:func:`cable_transport_tools.demo.run_scenario` *inside* the ground-station namespace (the
same runner, recorder and report as ``ct_demo``; only the UAV controllers are started in their
vehicles' namespaces), optionally cuts one vehicle's link for a while mid-run, and returns the
run's summary with the bytes each link carried and, for a cut, what happened to that UAV and
to the payload (read back from the recording).

DDS runs on UDPv4 only (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``: shared memory would cross the
namespaces of one machine) with discovery by multicast on the bridge or by static peers with
multicast blocked at the bridge (:meth:`Topology.dds_env`).

``python -m cable_transport_tools.multihost [--seconds S] [--out JSON]`` measures scenario B
on one host and across the namespaces (both discovery modes, plus a 1 s link cut) and prints
a table; ``make multihost`` runs the tests of ``tests/multihost`` and then this.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .netns import DISCOVERY_MODES, Topology, counter_delta

RUNNER_TIMEOUT_S = 900.0  # [s, wall] longest run of the runner inside the ground station
STARTUP_S = 5.0  # [s, wall] from sim_node's start to tick 0 (discovery), measured here: 4-5 s


@dataclass(frozen=True)
class LinkCut:
    """Cut the link of ``host`` (bridge port down) ``after_s`` [s, wall] after sim_node
    started, for ``duration_s`` [s, wall], then restore it."""

    host: str = "uav3"
    after_s: float = 12.0
    duration_s: float = 1.0


# ---------------------------------------------------------------------------- runner (in gs)
def _runner(spec_path: Path) -> int:
    """Inside the ground-station namespace: run the scenario, UAV controllers in theirs."""
    from .demo import run_scenario
    from .scenario import load_scenario

    spec = json.loads(spec_path.read_text())
    sc = load_scenario(spec["scenario"])
    if spec.get("control_rate_hz"):
        sc = replace(sc, control_rate_hz=float(spec["control_rate_hz"]))
    cut = spec.get("cut")
    events: dict[str, Any] = {}

    def do_cut() -> None:
        time.sleep(cut["after_s"])
        port = spec["ports"][cut["host"]]
        events["down_ns"] = time.time_ns()
        subprocess.run(["ip", "-n", spec["switch"], "link", "set", port, "down"], check=True)
        time.sleep(cut["duration_s"])
        subprocess.run(["ip", "-n", spec["switch"], "link", "set", port, "up"], check=True)
        events["up_ns"] = time.time_ns()

    def launcher(name: str, argv: list[str]) -> list[str]:
        if name.startswith("uav_controller_") and not spec["vehicles_in_gs"]:
            host = "uav" + name.rsplit("_", 1)[1]
            env = spec["env"][host]
            return ["ip", "netns", "exec", spec["ns"][host], "env",
                    *(a for k, v in env.items() if v is None for a in ("-u", k)),
                    *(f"{k}={v}" for k, v in env.items() if v is not None), *argv]
        if name == "sim_node" and cut:
            threading.Thread(target=do_cut, daemon=True).start()
        return argv

    out: dict[str, Any] = {"events": events}
    try:
        out["summary"] = run_scenario(
            sc, Path(spec["runs_dir"]), duration_s=spec["duration_s"], mode=spec["mode"],
            domain_id=spec["domain_id"], figures=False, quiet=True,
            env_overrides={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, launcher=launcher)
    except (RuntimeError, KeyboardInterrupt) as exc:
        out["error"] = str(exc) or type(exc).__name__
    Path(spec["result"]).write_text(json.dumps(out, default=float))
    return 0 if "summary" in out else 1


# ---------------------------------------------------------------------------- orchestrator
def run_multihost(scenario: str, runs_dir: Path, *, discovery: str = "multicast",
                  duration_s: float = 20.0, mode: str = "lockstep", domain_id: int = 70,
                  cut: LinkCut | None = None, vehicles_in_gs: bool = False,
                  control_rate_hz: float | None = None) -> dict[str, Any]:
    """Run ``scenario`` with the ground station and each vehicle in its own namespace (or,
    ``vehicles_in_gs``, everything in the ground station's: one host, same transport).
    Returns the run's summary plus ``bytes_over_links``, ``links`` (per host), ``discovery``,
    ``hosts`` and, with ``cut``, ``link_cut`` (:func:`analyze_cut`)."""
    from .scenario import load_scenario

    if discovery not in DISCOVERY_MODES:
        raise ValueError(f"discovery must be one of {DISCOVERY_MODES}, got {discovery!r}")
    sc = load_scenario(scenario)
    runs_dir = Path(runs_dir).resolve()
    runs_dir.mkdir(parents=True, exist_ok=True)
    vehicles = 0 if vehicles_in_gs else sc.num_uavs
    with Topology(vehicles, multicast=(discovery == "multicast")) as topo:
        spec = {
            "scenario": scenario, "runs_dir": str(runs_dir), "duration_s": float(duration_s),
            "mode": mode, "domain_id": int(domain_id), "vehicles_in_gs": vehicles_in_gs,
            "control_rate_hz": control_rate_hz,
            "ns": {n: h.ns for n, h in topo.hosts.items()},
            "ports": {n: h.port for n, h in topo.hosts.items()},
            "switch": topo.switch,
            "env": {n: topo.dds_env(n, discovery) for n in topo.hosts},
            "cut": None if cut is None else cut.__dict__,
            "result": str(topo.workdir / "result.json"),
        }
        spec_path = topo.workdir / "spec.json"
        spec_path.write_text(json.dumps(spec))
        env = dict(os.environ)
        env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
        argv = topo.exec_argv("gs", [sys.executable, "-m", "cable_transport_tools.multihost",
                                     "_run", str(spec_path)], topo.dds_env("gs", discovery))
        before = topo.counters()
        log = open(runs_dir / f"multihost-runner-{topo.tag}.log", "wb")
        runner = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                                  stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            runner.wait(RUNNER_TIMEOUT_S)
        finally:
            if runner.poll() is None:  # interrupted or timed out: let it stop its nodes
                os.killpg(runner.pid, signal.SIGINT)
                try:
                    runner.wait(20)
                except subprocess.TimeoutExpired:
                    os.killpg(runner.pid, signal.SIGKILL)
            log.close()
        after = topo.counters()
        result_path = Path(spec["result"])
        if not result_path.is_file():
            raise RuntimeError(f"multi-host runner exited with {runner.returncode} and no result; "
                               f"log {log.name}")
        result = json.loads(result_path.read_text())
        hosts = {n: {"ns": h.ns, "addr": h.addr} for n, h in topo.hosts.items()}
        env_gs = topo.dds_env("gs", discovery)
        env_uav = topo.dds_env("uav0", discovery) if vehicles else None
    if "error" in result:
        raise RuntimeError(f"multi-host run ({discovery}): {result['error']}; log {log.name}")
    s = result["summary"]
    links = counter_delta(before, after)
    s["links"] = links
    # bytes carried by the links: each byte crosses the sender's link and the receiver's, so
    # count what the hosts sent (rx of their bridge ports)
    s["bytes_over_links"] = int(sum(v["sent_bytes"] for v in links.values()))
    s["discovery"] = discovery
    s["hosts"] = hosts
    s["dds_env"] = {"gs": env_gs, "uav0": env_uav}
    if cut is not None:
        s["link_cut"] = analyze_cut(runs_dir / s["file"], cut, result["events"])
    return s


# ---------------------------------------------------------------------------- link cut
def analyze_cut(mcap: Path, cut: LinkCut, events: Mapping[str, int]) -> dict[str, Any]:
    """What the cut did, from the recording: ticks the cut UAV's command was missing (the
    simulator applied its last command, then after ``command_timeout_s`` its safe default),
    when it rejoined, its anchor error and the payload error around the cut against before."""
    from .mcap_io import read_messages
    from .report import anchor_errors, tracking_errors
    from .runlog import load_run

    uav = int(cut.host.removeprefix("uav"))
    run = load_run(mcap)
    st = run.state_true
    down, up = events.get("down_ns"), events.get("up_ns")
    if st is None or down is None or up is None:
        return {"error": "no state or the cut did not happen", "events": dict(events)}
    fresh: dict[int, list[bool]] = {}
    stale_seen: set[int] = set()
    applied_ns: dict[int, int] = {}
    uav_diag: dict[str, str] = {}
    uav_diag_topic = f"/uav{uav}/uav_controller/diagnostics"
    for topic, log_ns, msg in read_messages(mcap, ["/sim/applied_commands", "/sim/diagnostics",
                                                   uav_diag_topic]):
        if topic == "/sim/applied_commands":
            fresh[int(msg.tick)] = [bool(f) for f in msg.fresh]
            applied_ns[int(msg.tick)] = log_ns
        elif topic == uav_diag_topic:
            for status in msg.status:
                uav_diag = {kv.key: kv.value for kv in status.values}
        else:
            for status in msg.status:
                for kv in status.values:
                    if kv.key == "stale_uavs" and kv.value:
                        stale_seen.update(int(x) for x in kv.value.split(","))
    ticks = sorted(fresh)
    row = {int(k): j for j, k in enumerate(st.tick)}
    t_of = {k: float(st.t[row[k]]) for k in ticks if k in row}
    # the ticks open while the link was down: state published (recorder time) before up
    in_cut = [int(k) for k, ns in zip(st.tick, st.log_ns) if down <= ns <= up]
    rejoin_tick = next((k for k in ticks if applied_ns[k] > up and fresh[k][uav]), None)
    # from the first tick open at the cut to the one it rejoined on (real time: commands for
    # an earlier tick are common anyway, so counted only there, and the others' beside them)
    lo = in_cut[0] if in_cut else None
    hi = rejoin_tick if rejoin_tick is not None else (ticks[-1] if ticks else None)
    window = [k for k in ticks if lo is not None and lo <= k <= hi]
    missing = [k for k in window if not fresh[k][uav]]
    others_missing = [k for k in window if not all(f for i, f in enumerate(fresh[k]) if i != uav)]
    outside = [k for k in ticks if k not in set(window)]
    missing_outside = sum(1 for k in outside if not fresh[k][uav])
    t, e_p, e_r, ok = tracking_errors(run)
    anchors = anchor_errors(run)
    ta, ea = anchors.get(uav, (np.zeros(0), np.zeros(0)))
    t_down = t_of.get(in_cut[0]) if in_cut else None
    t_back = t_of.get(rejoin_tick) if rejoin_tick is not None else None
    out: dict[str, Any] = {
        "host": cut.host, "uav": uav, "wall_duration_s": (up - down) * 1e-9,
        "ticks_while_down": len(in_cut),
        "sim_seconds_while_down": (t_of[in_cut[-1]] - t_of[in_cut[0]] + 1.0 / _rate(st))
        if len(in_cut) >= 1 and in_cut[0] in t_of and in_cut[-1] in t_of else 0.0,
        "ticks_cut_to_rejoin": len(window),
        "ticks_without_its_command": len(missing),
        "ticks_without_another_uavs_command": len(others_missing),
        "fraction_without_its_command_elsewhere": missing_outside / max(1, len(outside)),
        "uav_controller_diagnostics": uav_diag,
        "first_missing_tick": missing[0] if missing else None,
        "last_missing_tick": missing[-1] if missing else None,
        "rejoined": rejoin_tick is not None,
        "rejoin_wall_s_after_link_up": (applied_ns[rejoin_tick] - up) * 1e-9
        if rejoin_tick is not None else None,
        "safe_default_used": uav in stale_seen,
        "lockstep_timeouts": int(run.sim_diagnostics.get("lockstep_timeouts", "0") or 0),
        "sim_time_cut_s": t_down, "sim_time_rejoined_s": t_back,
    }
    if t_down is not None:
        warm = 1.0
        pre = ok & (t >= t[ok][0] + warm) & (t < t_down) if ok.any() else ok
        win_end = (t_back if t_back is not None else t_down) + 2.0
        win = ok & (t >= t_down) & (t <= win_end)
        out["payload_pos_err_max_before_m"] = _fmax(e_p[pre])
        out["payload_pos_err_max_around_cut_m"] = _fmax(e_p[win])
        out["payload_rot_err_max_before_deg"] = _fmax(e_r[pre])
        out["payload_rot_err_max_around_cut_deg"] = _fmax(e_r[win])
        after = ok & (t > win_end)
        out["payload_pos_err_max_after_recovery_m"] = _fmax(e_p[after])
        out["payload_rot_err_max_after_recovery_deg"] = _fmax(e_r[after])
        sel_pre = (ta >= t_down - 5.0) & (ta < t_down)
        sel_win = (ta >= t_down) & (ta <= win_end)
        out["uav_anchor_err_max_before_m"] = _fmax(ea[sel_pre])
        out["uav_anchor_err_max_around_cut_m"] = _fmax(ea[sel_win])
        j0 = int(np.searchsorted(st.t, t_down))
        j1 = int(np.searchsorted(st.t, win_end))
        if j1 > j0:
            ten = st.tension[j0:j1, uav]
            out["uav_cable_tension_range_N"] = [float(ten.min()), float(ten.max())]
            out["uav_cable_slack_ticks"] = int(np.sum(~st.taut[j0:j1, uav]))
    return out


def _rate(st: Any) -> float:
    return float(1.0 / np.median(np.diff(st.t))) if len(st.t) > 2 else 100.0


def _fmax(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else None


# ---------------------------------------------------------------------------- figures
FIELDS = ("rtf", "latency_ms", "lockstep_timeouts", "max_pos_err_m", "max_rot_err_deg",
          "bytes_over_links")


def figures(s: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of one run that bench/results/multihost.json keeps."""
    diag = s.get("sim_diagnostics", {})
    out = {"rtf": s.get("rtf"), "latency_ms": s.get("latency_ms"),
           "lockstep_timeouts": int(diag.get("lockstep_timeouts", 0) or 0),
           "max_pos_err_m": s.get("max_pos_err_m"), "max_rot_err_deg": s.get("max_rot_err_deg"),
           "bytes_over_links": s.get("bytes_over_links", 0), "sim_seconds": s.get("sim_seconds"),
           "ticks": s.get("ticks"), "processes": s.get("processes"), "status": s.get("status"),
           "mode": s.get("mode")}
    if s.get("mode") == "realtime":
        missed = int(diag.get("realtime_missed_ticks", 0) or 0)
        out["missed_ticks"] = missed
        out["missed_tick_fraction"] = missed / max(1, int(s.get("ticks") or 0) + missed)
    for key in ("discovery", "links", "link_cut", "dds_env"):
        if key in s:
            out[key] = s[key]
    if s.get("ticks") and s.get("bytes_over_links"):
        out["bytes_per_tick"] = s["bytes_over_links"] / s["ticks"]
    return out


def format_table(results: Mapping[str, Mapping[str, Any]]) -> str:
    """One row per run: rtf, latency median/p99, lockstep timeouts, payload error, bytes."""
    head = (f"{'run':34s} {'rtf':>5s} {'rtf of rounds':>13s} {'lat med':>8s} {'lat p99':>8s} {'timeouts':>8s} "
            f"{'pos err':>8s} {'rot err':>8s} {'link bytes':>11s} {'missed':>7s}")
    lines = [head, "-" * len(head)]

    def f(v: Any, scale: float = 1.0, nd: int = 2) -> str:
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v * scale:.{nd}f}"

    for name, r in results.items():
        if not isinstance(r, Mapping) or "rtf" not in r:
            continue
        lat = r.get("latency_ms") or {}
        rr = [x.get("rtf") for x in r.get("rounds", []) if x.get("rtf") is not None]
        span = f"{min(rr):.2f}-{max(rr):.2f}" if rr else "-"
        lines.append(f"{name:34s} {f(r['rtf']):>5s} {span:>13s} {f(lat.get('median'), nd=1):>8s} "
                     f"{f(lat.get('p99'), nd=1):>8s} {r.get('lockstep_timeouts', 0):>8d} "
                     f"{f(r.get('max_pos_err_m'), 1e3, 1) + ' mm':>8s} "
                     f"{f(r.get('max_rot_err_deg'), nd=2):>8s} {r.get('bytes_over_links', 0):>11d} "
                     f"{f(r.get('missed_tick_fraction'), 100, 1) + ' %' if 'missed_tick_fraction' in r else '-':>7s}")
        cut = r.get("link_cut")
        if cut and "error" not in cut:
            lines.append(
                f"  cut {cut['host']} for {cut['wall_duration_s']:.1f} s: {cut['ticks_while_down']} "
                f"ticks open while down, {cut['ticks_without_its_command']} without its command "
                f"({cut['ticks_without_another_uavs_command']} without another's), "
                f"{'rejoined %.2f s after link up' % cut['rejoin_wall_s_after_link_up'] if cut['rejoined'] else 'did NOT rejoin'}, "
                f"safe default {'used' if cut['safe_default_used'] else 'not used'}; payload error "
                f"{f(cut.get('payload_pos_err_max_before_m'), 1e3, 1)} mm before, "
                f"{f(cut.get('payload_pos_err_max_around_cut_m'), 1e3, 1)} mm around the cut; "
                f"UAV anchor error {f(cut.get('uav_anchor_err_max_before_m'), 1e3, 1)} -> "
                f"{f(cut.get('uav_anchor_err_max_around_cut_m'), 1e3, 1)} mm")
    return "\n".join(lines)


def claim_domain_id(start: int) -> tuple[int, Any]:
    """A ROS domain id no other session on this machine holds (the lock files of
    tests/conftest.py), and its open lock file (keep it open while the id is used)."""
    import fcntl
    import tempfile

    for k in range(100):
        domain = 1 + (start + k) % 100
        f = open(os.path.join(tempfile.gettempdir(), f"cable_transport_ros_domain_{domain}.lock"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        return domain, f
    raise RuntimeError("no free ROS domain id in 1..100")


def machine() -> dict[str, Any]:
    return {"cpus": os.cpu_count(), "python": platform.python_version(),
            "load_avg_1min": os.getloadavg()[0],
            "ros_python_check_fields": os.environ.get("ROS_PYTHON_CHECK_FIELDS", ""),
            "note": "2-core VM shared with other developers' processes while this ran"}


ROUND_FIELDS = ("rtf", "latency_ms", "lockstep_timeouts", "max_pos_err_m", "max_rot_err_deg",
                "bytes_over_links", "wall_s", "load_avg_1min_after", "status",
                "missed_tick_fraction")
CUT_FIELDS = ("ticks_while_down", "ticks_without_its_command",
              "ticks_without_another_uavs_command", "rejoined", "rejoin_wall_s_after_link_up",
              "safe_default_used", "payload_pos_err_max_around_cut_m",
              "payload_rot_err_max_around_cut_deg", "payload_pos_err_max_after_recovery_m",
              "uav_anchor_err_max_around_cut_m")


def measure(seconds: float, runs_dir: Path, *, realtime_cut: bool = True,
            rounds: int = 1) -> dict[str, Any]:
    """Scenario B: one host (the ordinary ct_demo graph), one namespace over UDP, across the
    namespaces with both discovery modes (lockstep), one host and across the namespaces in real
    time, and with a 1 s link cut (lockstep, and real time).
    With ``rounds`` > 1 the runs are interleaved (every other round in reverse order, the
    machine's load drifts); each entry then holds the round with the median real-time factor
    and ``rounds``, the main figures of every round."""
    from .demo import run_scenario
    from .scenario import load_scenario

    out: dict[str, Any] = {"scenario": "B_pilot", "sim_seconds": seconds, "rounds": rounds,
                           "machine": machine()}
    t0 = time.monotonic()
    sc = load_scenario("B_pilot")
    # the one-host run shares the machine's network with everyone's: a domain nobody holds
    single_domain, lock = claim_domain_id(71 + os.getpid() % 29)
    cut_at = STARTUP_S + seconds / 2
    plan: list[tuple[str, Any]] = [
        ("single_host", lambda d: run_scenario(sc, d, duration_s=seconds,
                                               domain_id=single_domain, figures=False,
                                               quiet=True)),
        ("one_namespace_udp", lambda d: run_multihost("B_pilot", d, discovery="multicast",
                                                      duration_s=seconds, domain_id=72,
                                                      vehicles_in_gs=True)),
        ("multi_host_multicast", lambda d: run_multihost("B_pilot", d, discovery="multicast",
                                                         duration_s=seconds, domain_id=73)),
        ("multi_host_static_peers", lambda d: run_multihost("B_pilot", d,
                                                            discovery="static_peers",
                                                            duration_s=seconds, domain_id=74)),
        ("single_host_realtime", lambda d: run_scenario(sc, d, duration_s=seconds,
                                                        domain_id=single_domain, mode="realtime",
                                                        figures=False, quiet=True)),
        ("multi_host_multicast_realtime", lambda d: run_multihost(
            "B_pilot", d, discovery="multicast", duration_s=seconds, domain_id=77,
            mode="realtime")),
        ("multi_host_link_cut_lockstep", lambda d: run_multihost(
            "B_pilot", d, discovery="multicast", duration_s=seconds, domain_id=75,
            cut=LinkCut("uav3", after_s=cut_at, duration_s=1.0))),
    ]
    if realtime_cut:
        plan.append(("multi_host_link_cut_realtime", lambda d: run_multihost(
            "B_pilot", d, discovery="multicast", duration_s=seconds, domain_id=76,
            mode="realtime", cut=LinkCut("uav3", after_s=cut_at, duration_s=1.0))))
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name, _ in plan}
    try:
        for r in range(rounds):
            for name, fn in (plan if r % 2 == 0 else plan[::-1]):
                t1 = time.monotonic()
                try:
                    res = figures(fn(runs_dir / f"{name}-{r}"))
                except RuntimeError as exc:
                    res = {"error": str(exc)}
                res["wall_s"] = time.monotonic() - t1
                res["load_avg_1min_after"] = os.getloadavg()[0]
                runs[name].append(res)
                print(f"  round {r}: {name}: {json.dumps({k: res.get(k) for k in FIELDS})} "
                      f"({res['wall_s']:.0f} s)", flush=True)
    finally:
        lock.close()
    for name, rs in runs.items():
        ok = [x for x in rs if "error" not in x] or rs
        ok_sorted = sorted(ok, key=lambda x: x.get("rtf") or 0.0)
        out[name] = dict(ok_sorted[len(ok_sorted) // 2])
        if rounds > 1:
            out[name]["rounds"] = [
                {**{k: x.get(k) for k in ROUND_FIELDS},
                 **({"link_cut": {k: x["link_cut"].get(k) for k in CUT_FIELDS}}
                    if "link_cut" in x else {}),
                 **({"error": x["error"]} if "error" in x else {})} for x in rs]
    out["wall_s_total"] = time.monotonic() - t0
    out["machine"]["load_avg_1min_end"] = os.getloadavg()[0]
    return out


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["_run"]:
        return _runner(Path(argv[1]))
    from .netns import unavailable_reason

    ap = argparse.ArgumentParser(prog="python -m cable_transport_tools.multihost",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--out", type=Path, help="write the figures here (JSON)")
    ap.add_argument("--runs-dir", type=Path, default=Path("runs/multihost"))
    ap.add_argument("--no-realtime-cut", action="store_true")
    ap.add_argument("--rounds", type=int, default=1, help="interleaved repetitions")
    args = ap.parse_args(argv)
    reason = unavailable_reason()
    if reason:
        print(f"multihost: {reason}", file=sys.stderr)
        return 2
    try:
        res = measure(args.seconds, args.runs_dir, realtime_cut=not args.no_realtime_cut,
                      rounds=args.rounds)
    except KeyboardInterrupt:
        print("\nmultihost: interrupted; namespaces and processes removed", file=sys.stderr)
        return 130
    print(format_table(res))
    print(f"  machine: {res['machine']['cpus']} cores shared with other developers; load "
          f"average {res['machine']['load_avg_1min']:.2f} at the start, "
          f"{res['machine']['load_avg_1min_end']:.2f} at the end")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(res, indent=2, sort_keys=True, default=float))
        print(f"  wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
