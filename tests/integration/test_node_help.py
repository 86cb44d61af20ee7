"""Every node executable answers --help: usage and its parameters on stdout, exit 0, without
starting ROS (issue 13: they ignored --help and started running)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

# executable -> parameters its help must name (a few, incl. the shared ones)
EXPECTED = {
    'sim_node': ['mode = lockstep', 'control_rate_hz = 100', 'startup_timeout_s', 'lockstep_timeout_s'],
    'task_space_controller': ['K1 = [', 'reference_timeout_s', 'team_config', 'queue_depth'],
    'tension_distributor': ['solver = fast', 't_min', 't_max', 'diagnostics_period_s'],
    'anchor_reference': ['internal_motion_mode', 'alpha', 'initial_formation'],
    'uav_controller': ['uav_id = 0', 'vehicle_mode', 'k1', 'state_source'],
    'controller_container': ['K1', 'solver', 'uav_id', 'vehicle_mode'],
    'teleop_node': ['rate_hz', 'control_rate_hz', 'use_sim_time', 'joy.deadband'],
}


@pytest.mark.parametrize('exe', sorted(EXPECTED))
def test_help_lists_parameters_and_exits_0_without_ros(exe, tmp_path) -> None:
    # a ROS domain nobody else uses, and no way to reach one: --help must not need it
    env = {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path), 'ROS_DOMAIN_ID': '231'}
    try:
        p = subprocess.run([str(Path(sys.prefix) / 'bin' / exe), '--help'], capture_output=True,
                           text=True, timeout=30, env=env)
    except subprocess.TimeoutExpired:
        pytest.fail(f'{exe} --help did not return within 30 s (it started the node?)')
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f'usage: {exe} [-h] [--ros-args'), p.stdout
    for name in EXPECTED[exe]:
        assert name in p.stdout, (name, p.stdout)
    assert 'Traceback' not in p.stderr and '[INFO]' not in p.stderr, p.stderr
