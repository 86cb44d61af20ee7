"""FastDDS itself takes the graph's profiles: a node started on each one logs no XML parser
error and talks to another node started on it, while a damaged copy is reported (so the
check is one that can fail)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cable_transport_tools import dds_profile
from tests.helpers import ros_env

PAIR = r"""
import sys, time, rclpy
from std_msgs.msg import String
rclpy.init()
a, b = rclpy.create_node('profile_pub'), rclpy.create_node('profile_sub')
got = []
b.create_subscription(String, '/profile_check', got.append, 10)
pub = a.create_publisher(String, '/profile_check', 10)
deadline = time.monotonic() + 20.0
while not got and time.monotonic() < deadline:
    pub.publish(String(data='x'))
    for n in (a, b):
        rclpy.spin_once(n, timeout_sec=0.05)
print('received' if got else 'nothing received', flush=True)
"""


def _run(profile: Path) -> subprocess.CompletedProcess:
    env = ros_env({"FASTRTPS_DEFAULT_PROFILES_FILE": str(profile)})
    env.pop("FASTDDS_DEFAULT_PROFILES_FILE", None)
    # FastDDS logs its errors on stdout
    return subprocess.run([sys.executable, "-c", PAIR], env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=60)


@pytest.mark.parametrize("kwargs", [{}, {"writer_heartbeat_ns": 5_000_000}],
                         ids=["graph", "ct_play"])
def test_fastdds_takes_the_profile(tmp_path: Path, kwargs: dict) -> None:
    out = _run(dds_profile.profile_file(dds_profile.profiles_xml(**kwargs), tmp_path))
    assert out.returncode == 0, out.stdout
    assert out.stdout.strip() == "received", out.stdout  # and nothing else: no error


def test_a_damaged_profile_is_reported(tmp_path: Path) -> None:
    bad = dds_profile.profiles_xml().replace("<count>10</count>", "<count>ten</count>")
    out = _run(dds_profile.profile_file(bad, tmp_path))
    assert "XMLPARSER" in out.stdout and "Error parsing" in out.stdout, out.stdout
