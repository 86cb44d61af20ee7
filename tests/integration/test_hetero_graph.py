"""Paper 2 through the node graph, short: plan, then fly and drive it closed loop.

``run_scenario`` plans hetero_case2 and starts every node as its own process (sim_node with
ground_lockstep, plan_follower, task-space controller, tension distributor in hetero mode,
anchor_reference with the planned formation, 3 uav_controllers, 2 ground_controllers,
recorder) on its own ROS_DOMAIN_ID; every assertion is computed from the recorded MCAP.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(900)]

from cable_transport_tools.demo import run_scenario  # noqa: E402
from cable_transport_tools.mcap_io import read_messages  # noqa: E402
from cable_transport_tools.scenario import load_scenario  # noqa: E402


@pytest.fixture(scope="module")
def run_h(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    d = tmp_path_factory.mktemp("hetero")
    domain = 1 + (int(os.environ.get("ROS_DOMAIN_ID", "30")) + 61) % 100
    s = run_scenario(load_scenario("hetero_case2"), d, duration_s=5.0, domain_id=domain,
                     figures=False, quiet=True)
    return s, d / s["file"]


def test_hetero_run_tracks_the_plan(run_h: tuple[dict, Path]) -> None:
    s, _ = run_h
    print({k: s.get(k) for k in ("status", "sim_seconds", "max_pos_err_m", "max_rot_err_deg", "max_phi_err_rad",
                                 "cable_tension_true_min_N", "uav_load_share", "uav_load_share_planned")})
    # the recorder may miss the last few ticks when sim_node exits (as in test_graph_scenarios)
    assert s["status"] == "completed" and s["sim_seconds"] >= 4.0
    assert s["max_pos_err_m"] <= 5e-3 and s["max_rot_err_deg"] <= 0.5
    assert s["max_phi_err_rad"] <= 0.01
    lo, hi = s["tension_bounds_N"]
    assert lo <= s["cable_tension_true_min_N"] and s["cable_tension_true_max_N"] <= hi
    assert s["ground_wrench_max_N"] > 1.0  # the ground robots do carry part of the load
    assert s["uav_load_share"] == pytest.approx(s["uav_load_share_planned"], abs=0.03)
    assert s["slack_events"] == 0


def test_hetero_run_is_lockstep_with_every_ground_command(run_h: tuple[dict, Path]) -> None:
    s, path = run_h
    assert s["sim_diagnostics"]["lockstep_timeouts"] == "0"
    ticks = {0: set(), 1: set()}
    for topic, _ns, msg in read_messages(path, ["/ground0/wrench_setpoint", "/ground1/wrench_setpoint"]):
        ticks[int(topic[7])].add(int(msg.tick))
        assert np.isfinite([msg.wrench.force.z, msg.wrench.torque.x]).all()
    assert len(ticks[0]) >= 400 and abs(len(ticks[0]) - len(ticks[1])) <= 2
    grasp = [len(m.ground_wrench) for _t, _n, m in read_messages(path, "/sim/state_true")]
    assert len(grasp) >= 400 and set(grasp) == {2}
    # every recorded tick was closed by both ground commands (none missing at a timeout)
    cmd = {0: set(), 1: set()}
    for topic, _ns, msg in read_messages(path, ["/ground0/command", "/ground1/command"]):
        cmd[int(topic[7])].add(int(msg.tick))
    assert len(cmd[0] & cmd[1]) >= 400
