"""Scenario C_thrust_loss through the whole node graph (issue 16), shortened to 6.5 s (the cut is
on [4.0, 4.2) s): UAV 0's cable goes slack and comes back, the payload recovers, the report
shows it, and no figure of the report is NaN.

Every node is its own process (``cable_transport_tools.demo.run_scenario``), on its own
ROS_DOMAIN_ID with localhost discovery, as tests/integration/test_graph_scenarios.py.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(900)]

from cable_transport_tools.demo import run_scenario  # noqa: E402
from cable_transport_tools.scenario import load_scenario  # noqa: E402

RECOVERY_MAX_S = 1.5   # [s] restore -> payload error under 5 mm for good (ct_demo: ~0.6-0.7 s)
SETTLED_M = 2e-3       # [m] payload error in the last second (measurement noise 1 mm)


def _finite_everywhere(x: Any, path: str = "summary") -> list[str]:
    """Paths of the non-finite floats in a JSON-like structure."""
    if isinstance(x, float):
        return [] if math.isfinite(x) else [path]
    if isinstance(x, dict):
        return [p for k, v in x.items() for p in _finite_everywhere(v, f"{path}.{k}")]
    if isinstance(x, (list, tuple)):
        return [p for i, v in enumerate(x) for p in _finite_everywhere(v, f"{path}[{i}]")]
    return []


def test_thrust_loss_slack_taut_and_recovery_through_the_graph(tmp_path) -> None:
    sc = load_scenario("C_thrust_loss")
    assert sc.params["sim_node"]["thrust_loss_uav"] == 0
    assert sc.params["sim_node"]["thrust_loss_window_s"] == [4.0, 4.2]
    domain = 1 + (int(os.environ.get("ROS_DOMAIN_ID", "30")) + 53) % 100
    s = run_scenario(sc, tmp_path, duration_s=6.5, domain_id=domain, figures=True, quiet=True)
    assert s["status"] == "completed" and s["sim_seconds"] >= 6.0
    assert s["slack_events"] > 0 and s["taut_events"] > 0
    assert s["sim_slack_events"] > 0 and s["sim_taut_events"] > 0
    assert s["slack_uav_ticks"] > 0
    tl = s["thrust_loss"]
    assert tl is not None and tl["uav"] == 0 and tl["window_s"] == [4.0, 4.2]
    assert tl["max_err_m"] > tl["bound_m"]                       # the fault was felt
    assert tl["recovery_s"] is not None and tl["recovery_s"] < RECOVERY_MAX_S, tl
    assert tl["settled_err_m"] is not None and tl["settled_err_m"] < SETTLED_M, tl
    assert int(s["sim_diagnostics"].get("lockstep_timeouts", "0")) <= 3
    assert _finite_everywhere(s) == []
    saved = json.loads((tmp_path / s["file"]).with_suffix("").with_name(
        (tmp_path / s["file"]).stem + ".summary.json").read_text())
    assert saved["thrust_loss"]["recovery_s"] == tl["recovery_s"]
    for f in s["figures"]:
        assert (tmp_path / f).stat().st_size > 10_000
