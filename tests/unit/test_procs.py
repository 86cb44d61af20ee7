"""cable_transport_tools.procs.raise_priority on a real child process: it reports what it gave,
and that is what the kernel then has for every thread of the child, later ones included."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from cable_transport_tools.procs import autogroup_nice, raise_priority

# a child that starts a second thread after it has been given its niceness, then sleeps
CHILD = """
import sys, threading, time
sys.stdin.readline()
threading.Thread(target=time.sleep, args=(30,), daemon=True).start()
print('started', flush=True)
time.sleep(30)
"""


def _threads(pid: int) -> list[int]:
    return [int(t) for t in os.listdir(f'/proc/{pid}/task')]


def test_raise_priority_reaches_every_thread() -> None:
    p = subprocess.Popen([sys.executable, '-c', CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        given = raise_priority(p.pid, nice=-4)
        p.stdin.write('\n')
        p.stdin.flush()
        assert p.stdout.readline().strip() == 'started'
        deadline = time.monotonic() + 5
        while len(_threads(p.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        tids = _threads(p.pid)
        assert len(tids) >= 2
        assert all(os.sched_getscheduler(t) == os.SCHED_OTHER for t in tids)
        if given == 'nice:-4':
            assert all(os.getpriority(os.PRIO_PROCESS, t) == -4 for t in tids)
        else:  # not permitted: nothing changed
            assert given == ''
            assert all(os.getpriority(os.PRIO_PROCESS, t) == 0 for t in tids)
        if os.geteuid() == 0:
            assert given == 'nice:-4'
    finally:
        p.kill()
        p.wait(5)


def _autogroup_nice(pid: int) -> int | None:
    return autogroup_nice(pid)


def test_autogroup_nice_reads_the_file_and_its_empty_form(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A process in the boot-time default group (CI's test process was) reads an empty
    /proc/<pid>/autogroup: that is "in no autogroup", not an error (it was an IndexError)."""
    import builtins
    real_open = builtins.open
    texts = {'1': '/autogroup-123 nice -4\n', '2': '', '3': 'garbage'}

    def fake_open(path: Any, *args: Any, **kw: Any) -> Any:
        m = re.fullmatch(r'/proc/(\d+)/autogroup', str(path))
        if m and m.group(1) in texts:
            f = tmp_path / m.group(1)
            f.write_text(texts[m.group(1)])
            return real_open(f, *args, **kw)
        return real_open(path, *args, **kw)

    monkeypatch.setattr(builtins, 'open', fake_open)
    assert autogroup_nice(1) == -4
    assert autogroup_nice(2) is None
    assert autogroup_nice(3) is None
    assert autogroup_nice(2 ** 30) is None


def test_raise_priority_reaches_the_autogroup_of_its_own_session() -> None:
    """With sched_autogroup (Debian's default), every session is a scheduling group of its own
    and a thread's niceness only weighs inside its group: sim_node (a session of its own, as
    ct_demo starts every node) at nice -10 still got 1/N of the CPU against N sessions at nice
    19 (measured: a -10 busy loop lost 4.2 s of 8 s to three nice-19 loops in other sessions,
    none to the same loops in its own). So the session's autogroup gets the niceness too."""
    p = subprocess.Popen([sys.executable, '-c', CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True, start_new_session=True)
    mine = _autogroup_nice(os.getpid())
    try:
        before = _autogroup_nice(p.pid)
        given = raise_priority(p.pid, nice=-4)
        if before is None or os.geteuid() != 0:
            assert 'autogroup' not in given
            return
        assert given == 'nice:-4,autogroup:-4'
        assert _autogroup_nice(p.pid) == -4
        assert _autogroup_nice(os.getpid()) == mine  # the caller's session untouched
    finally:
        p.kill()
        p.wait(5)


def test_raise_priority_leaves_a_shared_session_alone() -> None:
    """A process in the caller's own session (not its leader): raising the autogroup would
    raise every process of that session (the user's shell), so only the threads are raised."""
    mine = _autogroup_nice(os.getpid())
    p = subprocess.Popen([sys.executable, '-c', CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        given = raise_priority(p.pid, nice=-4)
        assert 'autogroup' not in given
        assert _autogroup_nice(os.getpid()) == mine
    finally:
        p.kill()
        p.wait(5)


def test_raise_priority_of_a_gone_process_is_nothing() -> None:
    p = subprocess.Popen([sys.executable, '-c', 'pass'])
    p.wait(10)
    assert raise_priority(p.pid, nice=-4) == ''


def test_ct_demo_names_uav_controllers_like_the_container_and_readme() -> None:
    """Issue 13: ct_demo named them /uav_controller_<i>, the README /uav0/uav_controller."""
    from cable_transport_tools.scenario import load_scenario, node_commands

    sc = load_scenario('B_pilot')
    cmds = dict(node_commands(sc))
    argv = cmds['uav_controller_3']
    assert argv[argv.index('-r') + 1] == '__ns:=/uav3' and '__node:=uav_controller_3' not in argv
    assert 'startup_subscribers:=[/sim/state_true,"/sim/state:2"]' in cmds['sim_node']
    teleop = cmds['teleop_node']
    assert 'control_rate_hz:=100.0' in teleop and 'use_sim_time:=true' in teleop
