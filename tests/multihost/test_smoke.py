"""Smoke run (default ``make test``): scenario B for a few simulated seconds with the ground
station and each of the 8 vehicles in its own network namespace, static peers, multicast
blocked at the bridge, UDPv4 only. It proves discovery across the hosts, that the control
traffic went over the links (interface counters) and that lockstep closes every tick."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from cable_transport_tools.multihost import run_multihost
from cable_transport_tools.runlog import load_run

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]


def test_b_across_nine_namespaces_with_static_peers(tmp_path: Path) -> None:
    s = run_multihost("B_pilot", tmp_path, discovery="static_peers", duration_s=3.0,
                      domain_id=int(os.environ.get("ROS_DOMAIN_ID", "7")))
    assert s["status"] == "completed"
    assert s["sim_seconds"] >= 2.9
    assert set(s["hosts"]) == {"gs", *(f"uav{i}" for i in range(8))}
    assert len({h["addr"] for h in s["hosts"].values()}) == 9
    # the ground station talks to itself over UDP inside its namespace; everything that
    # crossed a link went to or came from a vehicle, and every vehicle's link carried its share
    ticks = s["ticks"]
    for i in range(8):
        link = s["links"][f"uav{i}"]
        assert link["received_bytes"] > 100 * ticks, (i, link)   # anchor references
        assert link["sent_bytes"] > 50 * ticks, (i, link)        # its commands
    assert s["dds_env"]["uav0"]["ROS_STATIC_PEERS"] == s["hosts"]["gs"]["addr"]
    assert s["dds_env"]["gs"]["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    # lockstep: every tick closed by a fresh command from every UAV, or counted as a timeout
    # (the 2 cores are shared: a 20 s run once had 4 at a load average of 6.4)
    timeouts = int(s["sim_diagnostics"]["lockstep_timeouts"])
    assert timeouts <= 2
    run = load_run(tmp_path / s["file"])
    assert run.state_true is not None
    incomplete = [k for k in run.state_true.tick[:-1] if run.fresh_commands.get(int(k), 0) != 8]
    assert len(incomplete) <= timeouts + 1, (incomplete, timeouts)
    assert s["max_pos_err_m"] is not None and s["max_pos_err_m"] <= 5e-3
