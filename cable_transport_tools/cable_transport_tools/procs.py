"""Start ROS nodes as OS processes and always take them down again (no launch system).

Each node runs in its own session (process group), its output goes to a log file, and
:meth:`NodeProcesses.stop_all` stops them in reverse start order with SIGINT, then SIGTERM,
then SIGKILL. FastDDS shared-memory segments left by killed processes are removed with the
venv's ``fastdds shm clean``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Mapping, Sequence


def executable(name: str) -> str:
    """Absolute path of a console script of this environment (venv bin first, then PATH)."""
    cand = Path(sys.prefix) / "bin" / name
    if cand.is_file():
        return str(cand)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"executable {name!r} not found in {cand.parent} or on PATH")
    return found


def ros_args(params: Mapping[str, object], params_files: Sequence[Path] = (),
             remaps: Mapping[str, str] | None = None, node_name: str | None = None) -> list[str]:
    """``--ros-args`` for parameter overrides (``-p name:=value``), files and remaps."""
    out = ["--ros-args"]
    if node_name:
        out += ["-r", f"__node:={node_name}"]
    for src, dst in (remaps or {}).items():
        out += ["-r", f"{src}:={dst}"]
    for f in params_files:
        out += ["--params-file", str(f)]
    for k, v in params.items():
        out += ["-p", f"{k}:={_param_text(v)}"]
    return out


def _param_text(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_param_text(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        if any(c in v for c in ":,[]{}#&*!|>'\"%@`"):
            return json.dumps(v)  # a YAML double-quoted scalar ('/sim/state:2' in a list)
        return v if v else "''"
    return str(v)


@dataclass
class _Proc:
    name: str
    popen: subprocess.Popen
    log: IO[bytes]


class NodeProcesses:
    """A set of node processes sharing one environment, stopped together."""

    def __init__(self, env: Mapping[str, str], log_dir: Path) -> None:
        self.env = dict(env)
        self.log_dir = log_dir
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.procs: list[_Proc] = []

    def __enter__(self) -> "NodeProcesses":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop_all()

    def start(self, name: str, argv: Sequence[str]) -> subprocess.Popen:
        """Start one node; stdout/stderr go to ``<log_dir>/<name>.log``."""
        log = open(self.log_dir / f"{name}.log", "wb")
        p = subprocess.Popen(list(argv), env=self.env, stdout=log, stderr=subprocess.STDOUT,
                             stdin=subprocess.DEVNULL, start_new_session=True)
        self.procs.append(_Proc(name, p, log))
        return p

    def forget(self, name: str) -> None:
        """Drop the exited process(es) called ``name`` (their exit was handled)."""
        for p in [p for p in self.procs if p.name == name and p.popen.poll() is not None]:
            p.log.close()
            self.procs.remove(p)

    def restart(self, name: str, argv: Sequence[str]) -> subprocess.Popen:
        """Start ``name`` again after it exited; its log file goes on (a line marks the restart)."""
        self.forget(name)
        log = open(self.log_dir / f"{name}.log", "ab")
        log.write(f"\n--- restarted by the supervisor at {time.strftime('%H:%M:%S')} ---\n".encode())
        log.flush()
        p = subprocess.Popen(list(argv), env=self.env, stdout=log, stderr=subprocess.STDOUT,
                             stdin=subprocess.DEVNULL, start_new_session=True)
        self.procs.append(_Proc(name, p, log))
        return p

    def pid(self, name: str) -> int | None:
        """The pid of the running process called ``name`` (None if none runs)."""
        for p in self.procs:
            if p.name == name and p.popen.poll() is None:
                return p.popen.pid
        return None

    def exited(self) -> list[tuple[str, int]]:
        """Processes that have exited, with their return codes."""
        return [(p.name, p.popen.returncode) for p in self.procs if p.popen.poll() is not None]

    def log_tail(self, name: str, lines: int = 20) -> str:
        path = self.log_dir / f"{name}.log"
        try:
            return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""

    def stop(self, name: str, timeout: float = 5.0) -> None:
        for p in self.procs:
            if p.name == name:
                _terminate(p.popen, timeout)

    def stop_all(self, timeout: float = 5.0) -> None:
        """SIGINT every process group (reverse order), escalate to SIGTERM, SIGKILL."""
        for p in reversed(self.procs):
            if p.popen.poll() is None:
                _signal_group(p.popen, signal.SIGINT)
        deadline = time.monotonic() + timeout
        for p in reversed(self.procs):
            _terminate(p.popen, max(0.1, deadline - time.monotonic()))
            p.log.close()
        self.procs.clear()
        clean_shared_memory(self.env)


def _signal_group(p: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(p.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _terminate(p: subprocess.Popen, timeout: float) -> None:
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        if p.poll() is not None:
            break
        _signal_group(p, sig)
        try:
            p.wait(wait)
        except subprocess.TimeoutExpired:
            continue
    # the group may still hold children (e.g. the .pth re-exec keeps the same pid)
    _signal_group(p, signal.SIGKILL)


def _threads(pid: int) -> list[int]:
    try:
        return sorted(int(t) for t in os.listdir(f"/proc/{pid}/task"))
    except OSError:
        return [pid]


def raise_priority(pid: int, nice: int = -10) -> str:
    """Give a process a larger CPU share: niceness ``nice`` on every thread it has now (those
    it starts later inherit it; needs root or CAP_SYS_NICE) and, if the process leads a session
    of its own (ct_demo starts every node so), on that session's autogroup. Returns
    ``"nice:<n>"`` or ``"nice:<n>,autogroup:<n>"``, or ``""`` when not permitted (nothing
    changed).

    The autogroup: with ``kernel.sched_autogroup_enabled`` (Debian's default) the scheduler
    first shares the CPU between sessions, equally, and a thread's niceness only weighs inside
    its session. Every node of the graph is a session of its own, so sim_node at nice -10 got
    no more CPU than any controller: in real-time runs its physics step (1 ms of CPU) took up
    to 31 ms of wall time, preempted, and those ticks were missed (issue 15, ``bench/
    trace_realtime.py``). A process sharing the caller's session is left at its threads'
    niceness: raising that autogroup would raise the user's whole shell session.

    Not SCHED_FIFO, which was tried (measured in README "Performance"): with every process
    SCHED_FIFO a FastDDS thread (``dds.asyn``) spun and starved the machine; with only
    sim_node's main thread SCHED_FIFO, real-time runs missed fewer ticks but the payload
    error reached 17-66 mm in 3 of 5 runs at 50 Hz (2-3 mm at nice -10): commands then
    arrived through sim_node's ordinary-priority FastDDS threads after the tick that should
    have applied them.
    """
    try:
        for tid in _threads(pid):
            os.setpriority(os.PRIO_PROCESS, tid, nice)
    except (PermissionError, ProcessLookupError, OSError):
        return ""
    given = f"nice:{nice}"
    try:
        if os.getsid(pid) == pid and autogroup_nice(pid) is not None:
            with open(f"/proc/{pid}/autogroup", "w") as f:
                f.write(str(nice))
            if autogroup_nice(pid) == nice:
                given += f",autogroup:{nice}"
    except (PermissionError, ProcessLookupError, OSError):
        pass  # no autogroups in this kernel, or not permitted: the threads' niceness stands
    return given


def autogroup_nice(pid: int) -> int | None:
    """The niceness of the autogroup ``pid``'s session is in, or None when it is in none:
    no such process, a kernel without autogroups, or the boot-time default group (the file
    is then empty, as it was on the CI machine, whose test process had never left it)."""
    try:
        with open(f"/proc/{pid}/autogroup") as f:
            text = f.read()     # "/autogroup-123 nice 0", or "" outside any autogroup
    except OSError:
        return None
    m = re.fullmatch(r"\s*/autogroup-\d+\s+nice\s+(-?\d+)\s*", text)
    return int(m.group(1)) if m else None


def clean_shared_memory(env: Mapping[str, str] | None = None) -> None:
    """Remove FastDDS shared-memory segments of dead processes (``fastdds shm clean``)."""
    tool = Path(sys.prefix) / "bin" / "fastdds"
    if tool.is_file():
        subprocess.run([str(tool), "shm", "clean"], env=dict(env or os.environ),
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=30,
                       check=False)
