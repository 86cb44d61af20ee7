"""Watching the processes of a run (``ct_demo``): say at once which one died and how, restart
what can be restarted, keep the recording whole.

Policy (``on_failure``):
- ``restart`` (default): a controller, the teleop node or the joy player that dies is started
  again with the same command line (at most ``max_restarts`` times each; it rejoins the
  lockstep by itself: sim_node waits for the commands of the tick it published, and the
  controllers reset their tick bookkeeping when they see it jump). A recorder that dies is
  started again into the next part file (``<run>.part2.mcap``, ...); in lockstep the
  simulator is held (its ``hold`` parameter: the whole graph waits on it) until the new
  recorder has subscribed to every per-tick topic, so no tick goes unrecorded; in real time
  the wall clock cannot wait and the gap is stated. (SIGSTOP of sim_node was tried: a stopped
  process answers no DDS discovery, so the new recorder could not find its topics.) At the end the parts, complete or cut short, are joined into the run's file (:func:`finish_recording`), so the
  report covers everything that was recorded and the gap is stated.
- A process that exits with 2 (a node's configuration error) is not restarted: the run stops.
- ``stop``: the first death stops the run cleanly (status ``stopped: ...``); the summary is
  still written from what was recorded.
sim_node dying always ends the run (there is no physics to go on with).
"""
from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .procs import NodeProcesses

POLICIES = ("restart", "stop")
RECORDER = "ct_record"
EXIT_CONFIG = 2  # a node's "bad configuration" exit (cable_transport_ros.config_errors): a restart cannot help
# what a restarted recorder must have subscribed to before a held simulator goes on
RECORDED_EVERY_TICK = ("/sim/state_true", "/sim/state", "/sim/applied_commands", "/payload/reference",
                       "/task_space/command", "/tensions", "/anchor_references")
NOT_RESTARTED = ("sim_node",)


def describe_exit(rc: int) -> str:
    """'killed by SIGKILL', 'exited with 1', ..."""
    if rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exited with {rc}"


def part_path(mcap_path: Path, n: int) -> Path:
    """The n-th recorder file of a run (n >= 2; part 1 is written at ``mcap_path`` itself)."""
    return mcap_path.with_name(f"{mcap_path.stem}.part{n}.mcap")


@dataclass
class Supervisor:
    """Called from the run loop: :meth:`poll` after every spin (see module docstring)."""

    procs: NodeProcesses
    argv: dict[str, list[str]]                 # the command line each process was started with
    mcap_path: Path
    recorder_argv: Callable[[Path], list[str]]  # the recorder's command line for an output file
    on_failure: str = "restart"
    max_restarts: int = 3
    say: Callable[[str], None] = print
    hold: Callable[[bool], bool] | None = None  # lockstep: set sim_node's hold (True if it took)
    subscribers: Callable[[str], set] | None = None  # graph query: subscription endpoints of a topic
    spin: Callable[[float], None] = time.sleep  # wait while the graph goes on being served
    started: Callable[[str, int], None] | None = None  # (name, pid) of a restarted process: its priority
    t0: float = field(default_factory=time.monotonic)
    events: list[dict] = field(default_factory=list)
    restarts: dict[str, int] = field(default_factory=dict)
    parts: list[Path] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.on_failure not in POLICIES:
            raise ValueError(f"on_failure must be one of {POLICIES}, got {self.on_failure!r}")
        self.parts = [self.mcap_path]

    def poll(self, sim_time: float) -> str | None:
        """Handle the processes that died since the last call; returns the status that ends
        the run, or None to go on. sim_node exiting with 0 is the normal end ('completed')."""
        for name, rc in self.procs.exited():
            if name == "sim_node" and rc == 0:
                return "completed"
            if rc == 0:  # e.g. joy_player at the end of its script: nothing to do
                self.procs.forget(name)
                continue
            how = describe_exit(rc)
            event = {"process": name, "how": how, "wall_s": round(time.monotonic() - self.t0, 3),
                     "sim_s": sim_time, "action": "stop"}
            self.events.append(event)
            tail = self.procs.log_tail(name, 5)
            self.say(f"ct_demo: {name} {how} at sim {sim_time:.2f} s" + (f"; its last lines:\n{tail}" if tail else ""))
            if name in NOT_RESTARTED or self.on_failure == "stop" or rc == EXIT_CONFIG \
                    or self.restarts.get(name, 0) >= self.max_restarts:
                self.procs.forget(name)
                why = (" (a configuration error: see its last lines)" if rc == EXIT_CONFIG else
                       "" if self.on_failure == "stop" or name in NOT_RESTARTED else
                       f" (restarted {self.max_restarts} times already)")
                return f"stopped: {name} {how}{why}"
            self.restarts[name] = self.restarts.get(name, 0) + 1
            if name == RECORDER:
                part = part_path(self.mcap_path, len(self.parts) + 1)
                self.parts.append(part)
                self.argv[name] = self.recorder_argv(part)
                event["action"] = f"restarted into {part.name}"
                event["held_sim_s"] = self._restart_recorder()
            else:
                event["action"] = "restarted"
                p = self.procs.restart(name, self.argv[name])
                if self.started is not None:
                    self.started(name, p.pid)
            self.say(f"ct_demo: {name} {event['action']}")
        return None

    def _restart_recorder(self, timeout_s: float = 30.0) -> float:
        """Start the recorder again; with ``hold``, the simulator is held until the new
        recorder has subscribed to every per-tick topic (new subscription endpoints: the dead
        recorder's stay in the graph until their lease expires), plus a moment for the
        matching. Returns how long [s, wall] the simulator was held (0.0 if it was not)."""
        t0 = time.monotonic()
        held = self.hold is not None and self.subscribers is not None and self.hold(True)
        before = {t: self.subscribers(t) for t in RECORDED_EVERY_TICK} if held else {}
        try:
            self.procs.restart(RECORDER, self.argv[RECORDER])
            if held:
                waiting = set(RECORDED_EVERY_TICK)
                while waiting and time.monotonic() - t0 < timeout_s:
                    self.spin(0.05)
                    waiting = {t for t in waiting if not self.subscribers(t) - before[t]}
                if waiting:
                    self.say(f"ct_demo: the new recorder did not subscribe to {', '.join(sorted(waiting))} "
                             f"within {timeout_s:g} s; releasing the simulator")
                self.spin(0.5)  # the new readers and the writers match
        finally:
            if held:
                self.hold(False)
        return round(time.monotonic() - t0, 3) if held else 0.0

    def summary(self) -> dict:
        return {"policy": self.on_failure, "events": self.events, "restarts": self.restarts,
                "recording_parts": [p.name for p in self.parts]}


def finish_recording(mcap_path: Path, parts: list[Path], say: Callable[[str], None] = print) -> dict:
    """Make ``mcap_path`` one complete recording of every part (a part cut short by a killed
    recorder is repaired on the way). Returns what was done: parts, messages recovered, and
    the gaps between parts [s, log time]."""
    from .mcap_io import check_recording
    from .repair import join

    existing = [p for p in parts if p.is_file()]
    incomplete = []
    for p in existing:
        try:
            check_recording(p)
        except Exception:  # noqa: BLE001 - any damage: the join repairs it
            incomplete.append(p.name)
    if len(existing) <= 1 and not incomplete:
        return {"parts": len(existing), "repaired": []}
    joined = mcap_path.with_name(mcap_path.stem + ".joined.mcap")
    reports = join(existing, joined)
    gaps = [round((b.first_log_time_ns - a.last_log_time_ns) * 1e-9, 3)
            for a, b in zip(reports, reports[1:]) if a.last_log_time_ns and b.first_log_time_ns]
    kept = mcap_path.with_name(mcap_path.stem + ".part1.mcap")
    if mcap_path in existing:
        os.replace(mcap_path, kept)
    os.replace(joined, mcap_path)
    out = {"parts": len(existing), "repaired": incomplete,
           "messages": sum(r.message_count for r in reports), "gaps_s": gaps,
           "part_files": [kept.name if p == mcap_path else p.name for p in existing]}
    say(f"ct_demo: recording joined from {len(existing)} part(s) into {mcap_path.name}"
        + (f" (repaired: {', '.join(incomplete)})" if incomplete else "")
        + (f"; gaps {', '.join(f'{g:.3f}' for g in gaps)} s" if gaps else ""))
    return out
