"""``ct_demo [SCENARIO]``: run a scenario through the whole node graph and report it.

Every node is started as its own OS process (no launch system; ``--composed`` puts the
controllers into one process instead), the recorder writes
``runs/<timestamp>-<scenario>.mcap``, progress is shown while the simulation runs, and at the
end every process is stopped (also on Ctrl-C), shared memory is cleaned, and the report
(summary table, ``<run>.summary.json``, ``runs/latest.summary.json``, PNG figures) is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import fnmatch
import json
import os
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable, Mapping, Sequence

from cable_transport.errors import ConfigError

from . import dds_profile
from .mcap_io import RecordingError
from .pilot import PILOTS, Pilot, check_terminal, human, pilot_command
from .procs import NodeProcesses, executable, raise_priority, ros_args
from .supervise import POLICIES, Supervisor, finish_recording
from .report import format_table, report
from .scenario import Scenario, config_dir, list_scenarios, load_scenario, node_commands


def _env(domain_id: int | None, overrides: Mapping[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None
                               else int(env.get("ROS_DOMAIN_ID", 0)) or 40 + os.getpid() % 50)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    dds_profile.use_profile(env)  # announcements that find a restarted node soon (unless the user's)
    env.update(overrides or {})  # e.g. multi-host discovery (cable_transport_tools.multihost)
    return env


# Recorded through their per-tick bundles instead (/anchor_references, /sim/applied_commands):
# 2m fewer deliveries per tick for the recorder and 2m fewer subscribers for the publishers.
PER_UAV_TOPICS = ["/uav*/anchor_reference", "/uav*/command"]
# Real time: sim_node stands for the physical world and runs above the controllers, at
# nice -10 when permitted. Measured on the 2-core VM, B at 100 Hz, every node its own
# process, interleaved 10 s runs: missed ticks 9.7-10.1 % at nice 0, 3.2-10.0 % at nice -10,
# while an empty loop missed 1.1-2.4 % (bench/bench_jitter.py: the machine's own floor).
# SCHED_FIFO was tried and dropped (procs.raise_priority says why).
SIM_NICE_REALTIME = -10
# The reference publishers (the pilot's side) are the one part of the graph the lockstep does
# not pace: short of CPU, teleop_node fell 0.2 s of sim time behind, the controllers braked its
# last reference from 0.1 s on and then met its next one ahead of them (issue 14's
# malformed-input trials, 15 processes and the injector on 2 cores: 5.5 and 7.2 mm against
# 1.1-1.8 mm). They run above the controllers in both modes, below a real-time sim_node.
PILOT_NICE = -5
PILOT_NODES = ("teleop_node", "plan_follower")


READY_TIMEOUT_S = 60.0  # [s, wall] longest wait for the controllers before sim_node starts
START_SETTLE_S = 1.5    # [s, wall] the graph unchanged this long before sim_node starts


def _controller_topics(sc: Scenario, num_ground: int = 0) -> list[str]:
    """What the controllers publish every tick: sim_node starts once all of these have a
    publisher (in a fresh clone the distributor compiled its solver for 6.3 s inside the
    first tick, and the simulator's lockstep timed out 12 times)."""
    return ["/task_space/command", "/tensions", *(f"/uav{i}/command" for i in range(sc.num_uavs)),
            *(f"/ground{j}/command" for j in range(num_ground))]


def _chain_inputs(sc: Scenario, num_ground: int = 0) -> list[str]:
    """The topics of the tick chain that a controller subscribes to (GRAPH_CONTRACT.md,
    "Tick protocol"): sim_node starts once each has a subscriber (issue 14)."""
    return ["/sim/state", "/task_space/command", "/tensions",
            *(f"/uav{i}/anchor_reference" for i in range(sc.num_uavs)),
            *(f"/ground{j}/wrench_setpoint" for j in range(num_ground))]


def _chain_outputs(sc: Scenario, num_ground: int = 0) -> list[str]:
    """What the controllers publish every tick, the per-UAV and per-robot links included."""
    return [*_controller_topics(sc, num_ground), *(f"/uav{i}/anchor_reference" for i in range(sc.num_uavs)),
            *(f"/ground{j}/wrench_setpoint" for j in range(num_ground))]


def _with_state_subscribers(argv: list[str], n: int) -> list[str]:
    """sim_node's ``argv`` with its ``startup_subscribers`` entry of /sim/state raised to ``n``
    (added if absent); the other entries as they were."""
    import yaml

    key = "startup_subscribers:="
    at = next((k for k, a in enumerate(argv) if a.startswith(key)), None)
    entries = [str(e) for e in (yaml.safe_load(argv[at][len(key):]) or [])] if at is not None else []
    have = [int(e.partition(":")[2] or 1) for e in entries if e.partition(":")[0] == "/sim/state"]
    entries = [e for e in entries if e.partition(":")[0] != "/sim/state"]
    entries.append(f"/sim/state:{max([n, *have])}")
    value = key + json.dumps(entries, separators=(",", ":"))
    if at is not None:
        return [*argv[:at], value, *argv[at + 1:]]
    return [*argv, *([] if "--ros-args" in argv else ["--ros-args"]), "-p", value]


def _schedule(name: str, pid: int, realtime: bool) -> str:
    """Raise one started process (raise_priority's answer; "" = left at the default policy):
    sim_node in real time, the reference publishers (PILOT_NODES) always."""
    if name == "sim_node" and realtime:
        return raise_priority(pid, SIM_NICE_REALTIME)
    if name in PILOT_NODES:
        return raise_priority(pid, PILOT_NICE)
    return ""


class _Progress:
    """Follows /sim/diagnostics (1 Hz of sim time) to print progress."""

    def __init__(self, env: dict[str, str]) -> None:
        # the graph's own discovery settings (domain, range, static peers, transports)
        os.environ.update({k: v for k, v in env.items()
                           if k.startswith(("ROS_", "FASTDDS_", "FASTRTPS_"))})
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.rclpy = rclpy
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node("ct_demo_progress", context=self.ctx,
                                      start_parameter_services=False, enable_rosout=False)
        self.sim_time = 0.0
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(DiagnosticArray, "/sim/diagnostics", self._on_diag, qos)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._params = None  # sim_node's parameter client (hold_sim), made when first needed

    def _on_diag(self, msg) -> None:  # noqa: ANN001 - diagnostic_msgs/DiagnosticArray
        for status in msg.status:
            for kv in status.values:
                if kv.key == "sim_time_s":
                    self.sim_time = float(kv.value)

    def wait_for_chain(self, publishers: Sequence[str], subscribers: Sequence[str], settle_s: float,
                       timeout_s: float) -> list[str]:
        """Spin until every topic of ``publishers`` has a publisher and every one of
        ``subscribers`` a subscriber, and then the graph (as this node sees it: each topic's
        publisher and subscriber counts) stayed as it is for ``settle_s``; at most
        ``timeout_s`` [s, wall]. Returns what is still missing ("a publisher of T")."""
        t0 = time.monotonic()
        graph, changed = None, t0
        while True:
            now = time.monotonic()
            g = self.graph()
            if g != graph:
                graph, changed = g, now
            missing = [f"a publisher of {t}" for t in publishers if self.node.count_publishers(t) == 0]
            missing += [f"a subscriber of {t}" for t in subscribers if self.node.count_subscribers(t) == 0]
            if (not missing and now - changed >= settle_s) or now - t0 >= timeout_s:
                return missing
            self.spin(0.05)

    def graph(self) -> frozenset:
        """Every topic with its publisher and subscriber counts, as this node sees them."""
        n = self.node
        return frozenset((t, n.count_publishers(t), n.count_subscribers(t))
                         for t, _types in n.get_topic_names_and_types())

    def count_subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def hold_sim(self, on: bool, timeout_s: float = 5.0) -> bool:
        """Set sim_node's ``hold`` parameter (lockstep: no tick advances while on); True if it
        took effect within ``timeout_s`` [s, wall]."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        if self._params is None:
            self._params = AsyncParameterClient(self.node, "sim_node")
        if not self._params.services_are_ready():
            self.spin(0.1)
            if not self._params.services_are_ready():
                return False
        future = self._params.set_parameters([Parameter("hold", Parameter.Type.BOOL, on)])
        end = time.monotonic() + timeout_s
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return future.done() and all(r.successful for r in future.result().results)

    def subscription_endpoints(self, topic: str) -> set:
        """The subscriptions of ``topic`` in the graph (endpoint gids)."""
        return {tuple(i.endpoint_gid) for i in self.node.get_subscriptions_info_by_topic(topic)}

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


def _progress_line(name: str, sim: float, duration: float, wall: float, wall_before: float,
                   sim_before: float) -> str:
    """One progress line. Its real-time factor is the recent one (sim time over wall time since
    the previous line); the summary's is the whole run's from the first state to the last.
    Neither counts the start-up before tick 0, which the line shows as such."""
    head = f"  {name}: sim {sim:7.1f} / {duration:.0f} s ({100.0 * sim / duration:5.1f} %), wall {wall:6.1f} s"
    if sim <= 0.0:
        return head + ", starting up (controllers, then sim_node)"
    rtf = (sim - sim_before) / max(wall - wall_before, 1e-9)
    return head + f", real-time factor {rtf:.2f} over the last {wall - wall_before:.0f} s"


def run_scenario(sc: Scenario, runs_dir: Path, *, composed: bool = False,
                 duration_s: float | None = None, mode: str | None = None,
                 domain_id: int | None = None, figures: bool = True,
                 wall_timeout_s: float | None = None, quiet: bool = False,
                 record_per_uav_topics: bool = False,
                 env_overrides: Mapping[str, str] | None = None,
                 launcher: Callable[[str, list[str]], list[str]] | None = None,
                 extra_processes: Sequence[tuple[str, list[str]]] = (),
                 pilot: str = "script", on_failure: str = "restart",
                 monitor: Callable[[NodeProcesses, float], None] | None = None) -> dict:
    """Run one scenario end to end; returns the summary (also written next to the MCAP).

    ``pilot`` (cable_transport_tools.pilot): ``script`` plays the scenario's joy script;
    ``keyboard`` / ``joystick`` run teleop_keyboard / joy_reader in the foreground of this
    terminal instead (the joy script dropped, real time unless ``mode`` says otherwise), and the
    pilot quitting ends the run (``summary["ended_by"] == "pilot"``).

    ``extra_processes``: (name, argv) started right before sim_node (e.g. ``ct_play`` of a
    recorded /joy, cable_transport_tools.refly).

    ``on_failure`` (cable_transport_tools.supervise): what a process that dies mid-run gets,
    ``restart`` or ``stop``; ``monitor(procs, sim_time)`` is called after every spin of the
    run loop (the fault-injection suite kills and stops processes from it).

    ``env_overrides`` go into every process's environment after the defaults (localhost
    discovery); ``launcher(name, argv)`` returns the argv actually started, right before each
    start (e.g. inside another network namespace: cable_transport_tools.multihost)."""
    # a float: sim_node declares duration_s as a double and refuses an integer
    duration = float(duration_s if duration_s is not None else sc.duration_s)
    if not duration > 0.0:
        raise ConfigError("duration_s", f"must be > 0 [s], got {duration_s!r}")
    flown = human(pilot)
    if flown:
        check_terminal(pilot)
        if sc.plan is not None:
            raise ConfigError("pilot", f"scenario {sc.name} follows a plan: it has no pilot")
        sc = dataclasses.replace(sc, joy_script=None)
        mode = mode or "realtime"
    runs_dir.mkdir(parents=True, exist_ok=True)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%d-%H%M%S")
    mcap_path = runs_dir / f"{stamp}-{sc.name}.mcap"
    env = _env(domain_id, env_overrides)
    log_dir = runs_dir / "logs" / mcap_path.stem
    log_dir.mkdir(parents=True, exist_ok=True)
    hetero = None
    if sc.plan is not None:  # paper 2: plan first (about a second), then fly and drive it
        from .hetero_run import prepare

        hetero = prepare(sc, log_dir, quiet)
    commands = node_commands(sc, composed=composed, duration_s=duration, mode=mode, hetero=hetero)
    commands = commands[:-1] + [(n, list(a)) for n, a in extra_processes] + commands[-1:]  # sim last
    meta = {
        "scenario": sc.name, "description": sc.description, "mode": mode or sc.mode,
        "control_rate_hz": sc.control_rate_hz, "duration_s": duration, "composed": composed,
        "processes": len(commands) + 1 + int(flown), "num_uavs": sc.num_uavs, "pilot": pilot,
        "scenario_file": str(sc.source), "params": sc.params,
        "command_lines": {name: " ".join(argv) for name, argv in commands},
    }
    if hetero is not None:
        meta["plan_file"] = str(hetero.plan_file)
        meta["team_config"] = str(hetero.team_config)
    timeout = wall_timeout_s if wall_timeout_s is not None else 120.0 + 10.0 * duration
    meta_file = log_dir / "metadata.json"
    meta_file.write_text(json.dumps(meta, indent=1))
    rec_params: dict = {"output": str(mcap_path), "metadata_file": str(meta_file)}
    if not record_per_uav_topics:
        rec_params["exclude"] = PER_UAV_TOPICS
    def recorder_argv(output: Path) -> list[str]:
        return [executable("ct_record"), *ros_args({**rec_params, "output": str(output)})]

    rec_argv = recorder_argv(mcap_path)
    progress = None
    scheduling: dict[str, str] = {}
    realtime = meta["mode"] == "realtime"
    t_start = time.monotonic()
    status = "completed"
    ended_by = "duration"
    pilot_proc: Pilot | None = None
    if flown and not quiet:
        print(f"ct_demo: starting the graph ({meta['mode']}); the {pilot} pilot takes this terminal "
              "once the controllers are up (quit it to end the run)", flush=True)
    with NodeProcesses(env, log_dir) as procs:
        launch = launcher or (lambda _name, argv: argv)
        supervisor = Supervisor(procs, {}, mcap_path, lambda out: launch("ct_record", recorder_argv(out)),
                                on_failure, say=(lambda _t: None) if quiet else
                                (lambda text: print(text, file=sys.stderr, flush=True)))
        try:
            progress = _Progress(env)
            supervisor.hold = None if realtime else progress.hold_sim
            supervisor.started = lambda name, pid: scheduling.__setitem__(name, _schedule(name, pid, realtime))
            supervisor.subscribers, supervisor.spin = progress.subscription_endpoints, progress.spin
            supervisor.argv["ct_record"] = launch("ct_record", rec_argv)
            p = procs.start("ct_record", supervisor.argv["ct_record"])
            scheduling["ct_record"] = _schedule("ct_record", p.pid, realtime)
            for name, argv in commands:
                if name == "sim_node":
                    # the first tick once the controllers publish (the distributor warms up
                    # its solver first), every link of the tick chain has its subscriber and
                    # the graph has settled (issue 14: a tick sent before a reader matched is
                    # lost to it, and the tick times out)
                    ground = hetero.num_ground if hetero else 0
                    missing = progress.wait_for_chain(_chain_outputs(sc, ground), _chain_inputs(sc, ground),
                                                      START_SETTLE_S, READY_TIMEOUT_S)
                    if missing and not quiet:
                        print(f"  {sc.name}: no {', '.join(m.removeprefix('a ') for m in missing)} "
                              f"after {READY_TIMEOUT_S:.0f} s; starting the simulator anyway", flush=True)
                    # tick 0 waits until sim_node sees every /sim/state subscriber there is now
                    # plus the recorder's (it subscribes once the topic has a publisher): the
                    # scenario's count alone was met by the recorder and one controller while
                    # the task-space controller was still undiscovered
                    recorded = not any(fnmatch.fnmatchcase("/sim/state", pattern)
                                       for pattern in rec_params.get("exclude", []))
                    argv = _with_state_subscribers(
                        argv, progress.count_subscribers("/sim/state") + int(recorded))
                    if flown:  # the terminal is the pilot's from here on (no progress lines)
                        pname, pargv = pilot_command(pilot, sc.params)
                        pilot_proc = Pilot.start(pname, launch(pname, pargv), env)
                        scheduling[pname] = ""
                supervisor.argv[name] = launch(name, argv)
                p = procs.start(name, supervisor.argv[name])
                scheduling[name] = _schedule(name, p.pid, realtime)
            last_print, last_sim = 0.0, 0.0
            tty = sys.stdout.isatty()
            while True:
                progress.spin(0.5)
                if monitor is not None:
                    monitor(procs, progress.sim_time)
                if pilot_proc is not None and pilot_proc.poll() is not None:
                    rc = pilot_proc.poll()
                    if rc != 0:
                        status = f"pilot {pilot_proc.name} exited with {rc}"
                    ended_by = "pilot"
                    break
                ended = supervisor.poll(progress.sim_time)
                if ended is not None:
                    status = ended
                    break
                wall = time.monotonic() - t_start
                if wall > timeout:
                    status = f"wall-clock timeout after {wall:.0f} s"
                    break
                if not quiet and pilot_proc is None and wall - last_print >= (1.0 if tty else 10.0):
                    print(("\r" if tty else "") + _progress_line(
                        sc.name, progress.sim_time, duration, wall, last_print, last_sim),
                        end="" if tty else "\n", flush=True)
                    last_print, last_sim = wall, progress.sim_time
            if not quiet and tty and pilot_proc is None:
                print()
            if pilot_proc is not None and ended_by == "pilot" and not quiet:
                print(f"ct_demo: the pilot ended the run at sim {progress.sim_time:.1f} s; "
                      "stopping the graph", flush=True)
            time.sleep(0.5)  # let the recorder take the last messages
        except KeyboardInterrupt:
            status = "interrupted"
        finally:
            if pilot_proc is not None:
                pilot_proc.stop()  # the terminal back from raw mode before anything prints
            if progress is not None:
                progress.close()
    if not mcap_path.is_file():
        raise RuntimeError(f"run {sc.name}: no recording was written ({status}); logs in {log_dir}")
    recording = finish_recording(mcap_path, supervisor.parts, supervisor.say)
    summary = report(mcap_path, figures=figures)
    summary["supervisor"] = {**supervisor.summary(), "recording": recording}
    if hetero is not None:
        from .hetero_run import hetero_summary

        summary.update(hetero_summary(mcap_path, hetero, figures=figures))
        summary["figures"] = [*summary.get("figures", []), *summary.pop("hetero_figures", [])]
    summary["status"] = status
    summary["pilot"] = pilot
    summary["ended_by"] = ended_by  # "duration" (sim_node finished) or "pilot" (it quit)
    # what each process was given ("nice:-10"; "" = the default policy)
    summary["scheduling"] = scheduling
    summary["wall_seconds_total"] = time.monotonic() - t_start
    summary_path = mcap_path.with_suffix("").with_name(mcap_path.stem + ".summary.json")
    text = json.dumps(summary, indent=2, sort_keys=True)
    summary_path.write_text(text)
    (runs_dir / "latest.summary.json").write_text(text)
    if status == "interrupted":
        raise KeyboardInterrupt
    if status != "completed":
        raise RuntimeError(f"run {sc.name}: {status} (partial report in {summary_path})")
    return summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ct_demo", description=__doc__.split("\n")[0])
    ap.add_argument("scenario", nargs="?", default="B_pilot", help="scenario name or YAML path")
    ap.add_argument("--list", action="store_true", help="list the scenarios and exit")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), help="override the clock mode")
    ap.add_argument("--duration", type=float, help="override the simulated duration [s]")
    ap.add_argument("--composed", action="store_true",
                    help="controllers in one process (components) instead of one each")
    ap.add_argument("--runs-dir", type=Path, default=Path("runs"))
    ap.add_argument("--domain-id", type=int)
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--refly", type=Path, metavar="RUN.mcap",
                    help="re-fly a recorded pilot session: the scenario of RUN.mcap with its /joy "
                         "played by sim time instead of the joy script; prints how far the payload "
                         "trajectories are apart")
    ap.add_argument("--pilot", choices=PILOTS, default="script",
                    help="who flies: the scenario's joy script (default), or you from this "
                         "terminal's keyboard (teleop_keyboard) or a gamepad (joy_reader); a human "
                         "pilot flies in real time (unless --mode) and quitting ends the run")
    ap.add_argument("--on-failure", choices=POLICIES, default="restart",
                    help="a process that dies mid-run: restart it (a recorder into the next part "
                         "file, joined at the end) or stop the run; the summary is written either way")
    ap.add_argument("--record-per-uav-topics", action="store_true",
                    help="also record /uav*/anchor_reference and /uav*/command (their content is "
                         "in /anchor_references and /sim/applied_commands anyway)")
    args = ap.parse_args(argv)
    try:
        if args.list:
            print("\n".join(list_scenarios()))
            return 0
        if args.refly is not None:
            from .refly import describe, refly

            s = refly(args.refly, args.runs_dir, duration_s=args.duration, composed=args.composed,
                      domain_id=args.domain_id, figures=not args.no_figures)
            print(describe(s))
        else:
            sc = load_scenario(args.scenario)
            print(f"ct_demo: scenario {sc.name} ({sc.description.strip()}), config {config_dir()}")
            s = run_scenario(sc, args.runs_dir, composed=args.composed, duration_s=args.duration,
                             mode=args.mode, domain_id=args.domain_id, figures=not args.no_figures,
                             record_per_uav_topics=args.record_per_uav_topics, pilot=args.pilot,
                             on_failure=args.on_failure)
    except ConfigError as exc:
        print(f"ct_demo: configuration error: {exc}", file=sys.stderr)
        return 2
    except (RuntimeError, RecordingError) as exc:
        print(f"ct_demo: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nct_demo: interrupted; all processes stopped", file=sys.stderr)
        return 130
    print(format_table(s))
    if "max_phi_err_rad" in s:  # a planned (paper 2) run
        print(f"  {'executed phi vs plan (max)':38s}  {s['max_phi_err_rad']:.4f} rad")
        print(f"  {'ground robots: max grasp force':38s}  {s['ground_wrench_max_N']:.2f} N")
        print(f"  {'UAV share of the vertical load':38s}  {100 * s['uav_load_share']:.2f} % "
              f"(planned {100 * s['uav_load_share_planned']:.2f} %)")
        print(f"  {'true cable tensions [min, max]':38s}  [{s['cable_tension_true_min_N']:.2f}, "
              f"{s['cable_tension_true_max_N']:.2f}] N (bounds {s['tension_bounds_N']})")
    if s.get("ended_by") == "pilot":
        print(f"  {'run ended by':38s}  the pilot ({args.pilot}), after {s['sim_seconds']:.1f} s of sim time")
    print(f"  recording: {args.runs_dir / s['file']}")
    for f in s.get("figures", []):
        print(f"  figure: {args.runs_dir / f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
