"""Session-wide test environment.

Each pytest session gets its own ROS_DOMAIN_ID (1..100, never 0: the first free one from
a pid-derived start, held by a lock file while the session runs, so concurrent sessions on
this machine never share one) and
localhost-only discovery, so concurrent runs and stray nodes on this machine do not see
each other. Field type checks of generated messages are on (ROS_PYTHON_CHECK_FIELDS=1).
Set before any test imports rclpy; child processes inherit it.
"""
from __future__ import annotations

import fcntl
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable, Iterator, Mapping, Sequence

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from helpers import RosProcess, clean_stale_shm  # noqa: E402


_DOMAIN_LOCK = None  # open lock file of this session's domain id, held until exit


def _claim_domain_id(pid: int) -> int:
    """First domain id in 1..100, starting from one derived from ``pid``, that no other
    pytest session holds (0 is the default domain everyone else uses)."""
    global _DOMAIN_LOCK
    for k in range(100):
        domain = 1 + (pid + k) % 100
        f = open(os.path.join(tempfile.gettempdir(), f'cable_transport_ros_domain_{domain}.lock'), 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _DOMAIN_LOCK = f
        return domain
    return 1 + pid % 100  # all held: share one rather than fail


def pytest_configure(config: pytest.Config) -> None:
    os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id(os.getpid()))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_PYTHON_CHECK_FIELDS'] = '1'
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    # what ct_demo gives its processes (a restarted node's publisher is found within 0.5 s)
    from cable_transport_tools.dds_profile import use_profile
    use_profile(os.environ)


def pytest_report_header(config: pytest.Config) -> str:
    return (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')} "
            f"AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH')} "
            f"FASTRTPS_DEFAULT_PROFILES_FILE={os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE')}")


@pytest.fixture(scope='session')
def ros_domain_id() -> int:
    """This session's ROS_DOMAIN_ID."""
    return int(os.environ['ROS_DOMAIN_ID'])


@pytest.fixture
def ros_process() -> Iterator[Callable[..., RosProcess]]:
    """Factory ``ros_process(cmd, env=None, cwd=None) -> RosProcess``.

    Each process runs in its own process group; at teardown every group gets SIGINT,
    then SIGKILL, and stale FastDDS shared-memory files of dead processes are removed.
    """
    started: list[RosProcess] = []

    def start(cmd: Sequence[str], env: Mapping[str, str] | None = None,
              cwd: str | None = None) -> RosProcess:
        proc = RosProcess(cmd, env=env, cwd=cwd)
        started.append(proc)
        return proc

    try:
        yield start
    finally:
        for proc in reversed(started):
            proc.stop()
        clean_stale_shm()
