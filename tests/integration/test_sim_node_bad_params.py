"""sim_node as a process with a bad parameter (issue 14, bad configuration): exit 2, one line
naming the parameter, no traceback, for the errors rclpy raises (wrong type, out of range)
as for sim_node's own (array elements: NaN, out of range)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

from helpers import ros_env  # noqa: E402

SIM = str(Path(sys.prefix) / "bin" / "sim_node")


@pytest.mark.parametrize("arg, name", [
    ("control_rate_hz:=abc", "control_rate_hz"),             # rclpy: wrong type
    ("queue_depth:=2001", "queue_depth"),                    # rclpy: out of range
    ("thrust_loss_uav:=2047", "thrust_loss_uav"),
    ("disturbance_force:=[.nan,0.0,0.0]", "disturbance_force"),  # array element: NaN
    ("wind:=[200.0,0.0,0.0]", "wind"),                       # array element: out of range
    ("thrust_loss_window_s:=[.nan,1.0]", "thrust_loss_window_s"),
])
def test_bad_parameter_is_one_line_naming_it(arg, name):
    p = subprocess.run([SIM, "--ros-args", "-p", arg], env=ros_env(), capture_output=True, text=True,
                       timeout=120)
    out = p.stdout + p.stderr
    assert p.returncode == 2, out
    assert "Traceback" not in out, out
    lines = [ln for ln in out.splitlines() if "configuration error" in ln]
    assert len(lines) == 1 and name in lines[0], out


def test_bad_params_file_is_one_line_naming_it(tmp_path):
    bad = tmp_path / "bad_sim.yaml"
    bad.write_text("sim_node: {ros__parameters: [1, 2\n")
    p = subprocess.run([SIM, "--ros-args", "--params-file", str(bad)], env=ros_env(), capture_output=True,
                       text=True, timeout=120)
    out = p.stdout + p.stderr
    assert p.returncode == 2 and "Traceback" not in out, out
    assert any("configuration error" in ln and str(bad) in ln for ln in out.splitlines()), out
