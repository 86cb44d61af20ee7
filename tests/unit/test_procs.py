"""cable_transport_tools.procs.raise_priority on a real child process: it reports what it gave,
and that is what the kernel then has for every thread of the child, later ones included."""
from __future__ import annotations

import os
import subprocess
import sys
import time

from cable_transport_tools.procs import raise_priority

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
