"""Scenario B across hosts against one host (``make multihost``; deselected otherwise).

One measurement (``cable_transport_tools.multihost.measure``, the runs ``python -m
cable_transport_tools.multihost`` makes): the ordinary one-host graph, the graph in one
namespace over UDP, the ground station and 8 vehicles in 9 namespaces with multicast and with
static-peer discovery, and the same with one vehicle's link cut for 1 s mid-run, in lockstep
and in real time. The table is printed at the end of the session.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cable_transport_tools.multihost import measure
from cable_transport_tools.netns import Topology

pytestmark = [pytest.mark.integration, pytest.mark.multihost_full, pytest.mark.timeout(1800)]

SECONDS = float(os.environ.get("CT_MULTIHOST_SECONDS", "20"))
ROUNDS = int(os.environ.get("CT_MULTIHOST_ROUNDS", "1"))
SMOKE = Path(__file__).resolve().parents[1] / "integration"


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory, multihost_results: dict) -> dict:
    keep = os.environ.get("CT_MULTIHOST_RUNS_DIR")  # make multihost: runs/multihost (logs kept)
    res = measure(SECONDS, Path(keep) if keep else tmp_path_factory.mktemp("multihost"),
                  rounds=ROUNDS)
    multihost_results.update(res)  # printed (and written) at the end of the session
    return res


@pytest.mark.parametrize("name", ["single_host", "one_namespace_udp", "multi_host_multicast",
                                  "multi_host_static_peers"])
def test_b_runs_within_targets(results: dict, name: str) -> None:
    r = results[name]
    assert "error" not in r, r.get("error")
    # every repetition, not only the median one. Lockstep timeouts: one of 3 static-peer
    # rounds had 4 (1-min load average 6.4 on the 2 shared cores), the other 11 uncut rounds 0
    for x in r.get("rounds", []):
        assert x.get("status") == "completed", x
        assert x["lockstep_timeouts"] <= 5 and x["max_pos_err_m"] <= 5e-3, x
    assert r["status"] == "completed"
    assert r["sim_seconds"] >= SECONDS - 0.1
    assert r["lockstep_timeouts"] <= 3
    assert r["max_pos_err_m"] <= 5e-3 and r["max_rot_err_deg"] <= 0.5
    if name.startswith("multi_host"):
        for i in range(8):  # every vehicle's link carried its controller's traffic
            link = r["links"][f"uav{i}"]
            assert link["sent_bytes"] > 50 * r["ticks"] and link["received_bytes"] > 100 * r["ticks"]
    else:  # one host: only the ground station's own discovery multicast reaches its link
        assert all(v["sent_bytes"] < 1_000_000 for v in r.get("links", {}).values())


@pytest.mark.parametrize("name", ["single_host_realtime", "multi_host_multicast_realtime"])
def test_b_in_real_time(results: dict, name: str) -> None:
    """Real time (reported, not held to the lockstep targets: the 2 cores are shared)."""
    r = results[name]
    assert "error" not in r, r.get("error")
    assert r["status"] == "completed" and r["mode"] == "realtime"
    assert 0.0 <= r["missed_tick_fraction"] < 0.5
    assert r["max_pos_err_m"] is not None and r["max_pos_err_m"] < 0.05


def test_lockstep_link_cut_the_uav_rejoins_and_the_payload_holds(results: dict) -> None:
    r = results["multi_host_link_cut_lockstep"]
    assert "error" not in r, r.get("error")
    cut = r["link_cut"]
    assert cut["ticks_while_down"] >= 1 and cut["ticks_without_its_command"] >= 1
    assert cut["ticks_without_another_uavs_command"] <= 1
    assert cut["rejoined"] and cut["rejoin_wall_s_after_link_up"] < 5.0
    assert r["lockstep_timeouts"] >= 1           # the simulator waited, then advanced
    assert cut["payload_pos_err_max_around_cut_m"] <= 5e-3


def test_realtime_link_cut_the_uav_rejoins(results: dict) -> None:
    r = results.get("multi_host_link_cut_realtime")
    if r is None:
        pytest.skip("real-time cut not measured")
    assert "error" not in r, r.get("error")
    cut = r["link_cut"]
    # 1 s of real time is ~100 ticks without its command: the simulator held its last one,
    # then (command_timeout_s) the safe default; it must come back
    assert cut["ticks_without_its_command"] >= 50
    assert cut["rejoined"] and cut["rejoin_wall_s_after_link_up"] < 5.0
    assert cut["payload_pos_err_max_around_cut_m"] is not None


def test_multicast_is_blocked_in_the_static_peer_topology() -> None:
    """Negative control: with multicast blocked at the bridge, two hosts without static peers
    discover nothing; as soon as one of them lists the other in ROS_STATIC_PEERS they do."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = "9"
    with Topology(1, multicast=False) as topo:
        # the talker never lists a peer: the listener's announcements must reach it by unicast
        pub = subprocess.Popen(topo.exec_argv("gs", [sys.executable, str(SMOKE / "_smoke_pub.py")],
                                              topo.dds_env("gs", "multicast")), env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            echo = [sys.executable, str(SMOKE / "_smoke_echo.py")]
            with pytest.raises(subprocess.TimeoutExpired):
                subprocess.run(topo.exec_argv("uav0", echo, topo.dds_env("uav0", "multicast")),
                               env=env, capture_output=True, timeout=8)
            r = subprocess.run(topo.exec_argv("uav0", echo, topo.dds_env("uav0", "static_peers")),
                               env=env, capture_output=True, text=True, timeout=30)
            assert r.returncode == 0 and '"frame_id": "world"' in r.stdout
        finally:
            pub.terminate()
            pub.wait(10)
