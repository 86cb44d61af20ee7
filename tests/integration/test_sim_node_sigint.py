"""SIGINT to the whole running graph at once (issue 14): sim_node exits 0 without a traceback.

Before: in 1 of 7 trials sim_node exited 1 with ``RCLError: publisher's context is invalid``
(rclpy's signal thread shut the context down while a tick was being published; runner.py).
Each trial runs scenario B's graph (controllers composed in one process, teleop, joy_player,
sim_node) on a fresh ROS_DOMAIN_ID, waits until the simulation is past tick 100 (its
/sim/diagnostics), then SIGINTs every process group in the same instant.
"""
from __future__ import annotations

import dataclasses
import os
import signal
import time

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(600)]

from cable_transport_tools.scenario import load_scenario, node_commands  # noqa: E402
from helpers import private_context, spin_until  # noqa: E402

TRIALS = 5
_DOMAIN = [int(os.environ.get("ROS_DOMAIN_ID", "30"))]


def _domain() -> int:
    _DOMAIN[0] = 1 + (_DOMAIN[0] + 41) % 100
    return _DOMAIN[0]


def _sim_past_tick(domain: int, tick: int, timeout: float) -> bool:
    """Listen on /sim/diagnostics of that domain until it reports a tick >= ``tick``."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from sim_node.diagnostics import diagnostics_values
    from sim_node.qos import QOS_DIAGNOSTICS

    seen = [-1]

    def on_diag(msg: DiagnosticArray) -> None:
        seen[0] = max(seen[0], int(diagnostics_values(msg).get("tick", -1)))

    os.environ["ROS_DOMAIN_ID"], old = str(domain), os.environ["ROS_DOMAIN_ID"]
    try:
        with private_context() as ctx:
            node = rclpy.create_node("sigint_probe", context=ctx)
            node.create_subscription(DiagnosticArray, "/sim/diagnostics", on_diag, QOS_DIAGNOSTICS)
            ok = spin_until(node, lambda: seen[0] >= tick, timeout)
            node.destroy_node()
            return ok
    finally:
        os.environ["ROS_DOMAIN_ID"] = old


@pytest.mark.parametrize("trial", range(TRIALS))
def test_sigint_to_the_running_graph_exits_sim_node_cleanly(ros_process, trial):
    sc = load_scenario("B_pilot")
    params = {**sc.params, "sim_node": {**sc.params["sim_node"], "startup_subscribers": ["/sim/state:1"]}}
    sc = dataclasses.replace(sc, params=params)
    domain = _domain()
    env = {"ROS_DOMAIN_ID": str(domain)}
    procs = {name: ros_process(argv, env=env) for name, argv in node_commands(sc, composed=True, duration_s=60.0)}
    sim = procs["sim_node"]
    assert _sim_past_tick(domain, 100, 90.0), sim.describe()
    for p in procs.values():  # every group in the same instant, as a Ctrl-C in a terminal
        os.killpg(p.pid, signal.SIGINT)
    deadline = time.monotonic() + 20.0
    rc = None
    while rc is None and time.monotonic() < deadline:
        rc = sim.poll()
        time.sleep(0.05)
    assert rc == 0, sim.describe()
    err = sim.stderr()
    assert "Traceback" not in err and "context is invalid" not in err, sim.describe()
    assert "SIGINT: stopping at tick" in err + sim.stdout(), sim.describe()


@pytest.mark.parametrize("signals", [(signal.SIGTERM,), (signal.SIGINT, signal.SIGINT, signal.SIGTERM)])
def test_sim_node_alone_stops_cleanly_on_sigterm_and_repeated_signals(ros_process, signals):
    """sim_node in real time without a graph: SIGTERM, or the burst a process stopper sends
    (SIGINT twice, then SIGTERM), gives exit 0, the final diagnostics, no traceback."""
    import sys
    from pathlib import Path

    domain = _domain()
    sim = ros_process([str(Path(sys.prefix) / "bin" / "sim_node"), "--ros-args", "-p", "mode:=realtime"],
                      env={"ROS_DOMAIN_ID": str(domain)})
    assert _sim_past_tick(domain, 100, 60.0), sim.describe()
    for sig in signals:
        os.killpg(sim.pid, sig)
    assert sim.wait(20.0) == 0, sim.describe()
    out = sim.stderr() + sim.stdout()
    assert "Traceback" not in out, sim.describe()
    assert f"{signal.Signals(signals[0]).name}: stopping at tick" in out, sim.describe()
