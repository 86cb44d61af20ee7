"""The namespace topology itself: links carry traffic, and everything is removed again on an
exception, SIGINT (Ctrl-C) and SIGTERM."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cable_transport_tools.netns import Topology, our_namespaces

pytestmark = pytest.mark.timeout(120)


def _ping(topo: Topology, src: str, dst: str) -> bool:
    r = subprocess.run(topo.exec_argv(src, ["ping", "-c", "1", "-W", "2", topo.hosts[dst].addr]),
                       capture_output=True, timeout=10)
    return r.returncode == 0


def test_hosts_reach_each_other_only_through_the_bridge_and_leave_nothing() -> None:
    before = set(our_namespaces())
    with pytest.raises(RuntimeError, match="inside"):
        with Topology(2, multicast=False) as topo:
            names = {topo.switch, *(h.ns for h in topo.hosts.values())}
            assert names <= set(our_namespaces())
            c0 = topo.counters()
            if subprocess.run(["which", "ping"], capture_output=True).returncode == 0:
                assert _ping(topo, "uav0", "gs") and _ping(topo, "uav1", "gs")
                topo.set_link("uav1", up=False)
                assert not _ping(topo, "uav1", "gs")   # the cut link carries nothing
                topo.set_link("uav1", up=True)
                time.sleep(0.2)
                assert _ping(topo, "uav1", "gs")
                c1 = topo.counters()
                assert c1["uav0"]["sent_bytes"] > c0["uav0"]["sent_bytes"]
            raise RuntimeError("failure inside the topology")
    assert set(our_namespaces()) == before
    assert not topo.workdir.exists()


_HOLDER = """
import sys, time
from cable_transport_tools.netns import Topology
with Topology(1) as topo:
    sleeper = __import__("subprocess").Popen(topo.exec_argv("uav0", ["sleep", "600"]))
    print(topo.base, sleeper.pid, flush=True)
    time.sleep(600)
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_removes_namespaces_and_their_processes(sig: int) -> None:
    p = subprocess.Popen([sys.executable, "-c", _HOLDER], stdout=subprocess.PIPE, text=True)
    try:
        base, sleeper = p.stdout.readline().split()
        assert any(ns.startswith(base) for ns in our_namespaces())
        p.send_signal(sig)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
    assert not any(ns.startswith(base) for ns in our_namespaces())
    # the process started inside a vehicle namespace was stopped with it (a zombie waiting to
    # be reaped by whatever adopted it has stopped too: kill -0 still finds it)
    assert _stopped(int(sleeper))


def _stopped(pid: int, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
        except (FileNotFoundError, IndexError):
            return True
        if state in ("Z", "X"):
            return True
        time.sleep(0.1)
    return False
