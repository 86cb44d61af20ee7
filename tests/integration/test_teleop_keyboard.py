"""teleop_keyboard in a pseudo-terminal: keys -> sensor_msgs/Joy received here, Ctrl-C exits 0
and the terminal attributes are restored; without a TTY it fails clearly. joy_reader without a
device or library exits non-zero with a message."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.integration

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import Joy  # noqa: E402

from helpers import private_context, ros_env, spin_until  # noqa: E402
from teleop_node.qos import QOS_JOY  # noqa: E402


def _exe(name: str) -> str:
    path = Path(sys.executable).parent / name
    if not path.exists():
        found = shutil.which(name)
        if not found:
            pytest.skip(f'{name} not installed (make install)')
        return found
    return str(path)


def _drain(fd: int, sink: bytearray) -> None:
    """Read whatever the child wrote (the pty buffer must not fill up)."""
    import select
    while select.select([fd], [], [], 0)[0]:
        try:
            data = os.read(fd, 65536)
        except OSError:
            return
        if not data:
            return
        sink.extend(data)


def test_keyboard_in_pty_publishes_joy_and_restores_terminal():
    master, slave = os.openpty()
    before = termios.tcgetattr(slave)
    out = bytearray()
    proc = subprocess.Popen([_exe('teleop_keyboard')], stdin=slave, stdout=slave, stderr=slave,
                            env=ros_env(), start_new_session=True, close_fds=True)
    try:
        with private_context() as ctx:
            node = Node('kbd_test_listener', context=ctx)
            got: list[Joy] = []
            node.create_subscription(Joy, '/joy', got.append, QOS_JOY)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            try:
                def idle():
                    _drain(master, out)
                    return len(got) >= 3
                assert spin_until(ex, idle, 30.0), out.decode(errors='replace')
                assert got[-1].buttons[4] == 0  # dead-man off at start
                assert len(got[-1].axes) == 8 and len(got[-1].buttons) == 11
                # raw mode while running: no echo, no canonical line editing
                lflag = termios.tcgetattr(slave)[3]
                assert not lflag & termios.ECHO and not lflag & termios.ICANON
                os.write(master, b' ')  # dead-man on

                def pushing():
                    _drain(master, out)
                    os.write(master, b'w')  # +x (left stick up), auto-repeat emulated
                    return any(m.buttons[4] == 1 and m.axes[1] > 0.5 for m in got[-5:])
                assert spin_until(ex, pushing, 15.0), out.decode(errors='replace')
                n = len(got)
                os.write(master, b'2')  # tap X: shrink

                def tapped():
                    _drain(master, out)
                    return any(m.buttons[2] == 1 for m in got[n:])
                assert spin_until(ex, tapped, 10.0)
                os.write(master, b'\x03')  # Ctrl-C (raw mode: a byte, not a signal)

                def exited():
                    _drain(master, out)
                    return proc.poll() is not None
                assert spin_until(ex, exited, 15.0), out.decode(errors='replace')
                # the last message is safe: neutral sticks, dead-man released
                assert spin_until(ex, lambda: got[-1].buttons[4] == 0, 2.0)
            finally:
                ex.remove_node(node)
                node.destroy_node()
                ex.shutdown()
        assert proc.returncode == 0, out.decode(errors='replace')
        assert termios.tcgetattr(slave) == before
        text = out.decode(errors='replace')
        assert 'dead-man' in text and 'terminal restored' in text
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        os.close(master)
        os.close(slave)


def test_keyboard_with_sim_time_waits_for_the_clock():
    """use_sim_time: no Joy (it would be stamped 0) until /clock runs, and the screen says why;
    then every Joy carries the sim time."""
    from rosgraph_msgs.msg import Clock
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    master, slave = os.openpty()
    out = bytearray()
    proc = subprocess.Popen([_exe('teleop_keyboard'), '--ros-args', '-p', 'use_sim_time:=true'],
                            stdin=slave, stdout=slave, stderr=slave, env=ros_env(),
                            start_new_session=True, close_fds=True)
    try:
        with private_context() as ctx:
            node = Node('kbd_test_clock', context=ctx)
            got: list[Joy] = []
            node.create_subscription(Joy, '/joy', got.append, QOS_JOY)
            clock = node.create_publisher(Clock, '/clock', QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE))
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            try:
                def waiting():
                    _drain(master, out)
                    return b'waiting for the sim clock' in out and node.count_publishers('/joy') == 1
                assert spin_until(ex, waiting, 30.0), out.decode(errors='replace')
                os.write(master, b' ')
                spin_until(ex, lambda: _drain(master, out) or False, 1.0)  # 1 s: ~50 Joy if it sent
                assert got == []
                sim = [5.0]

                def ticking():
                    _drain(master, out)
                    sim[0] += 0.01
                    msg = Clock()
                    msg.clock.sec, msg.clock.nanosec = int(sim[0]), int((sim[0] % 1.0) * 1e9)
                    clock.publish(msg)
                    return len(got) >= 5
                assert spin_until(ex, ticking, 30.0, step=0.01), out.decode(errors='replace')
                stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got]
                assert all(5.0 <= t <= sim[0] for t in stamps), stamps
                assert got[0].buttons[4] == 1  # the key pressed while waiting is not lost
                os.write(master, b'\x03')
                assert spin_until(ex, lambda: _drain(master, out) or proc.poll() is not None, 15.0)
            finally:
                ex.remove_node(node)
                node.destroy_node()
                ex.shutdown()
        assert proc.returncode == 0, out.decode(errors='replace')
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        os.close(master)
        os.close(slave)


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_keyboard_signal_exits_zero_and_restores_terminal(sig):
    master, slave = os.openpty()
    before = termios.tcgetattr(slave)
    out = bytearray()
    proc = subprocess.Popen([_exe('teleop_keyboard')], stdin=slave, stdout=slave, stderr=slave,
                            env=ros_env(), start_new_session=True, close_fds=True)
    try:
        deadline = time.monotonic() + 30.0
        while b'dead-man' not in out and time.monotonic() < deadline:  # screen drawn: raw mode on
            _drain(master, out)
            time.sleep(0.05)  # polling a pty (no ROS graph involved)
        assert b'dead-man' in out
        proc.send_signal(sig)
        deadline = time.monotonic() + 15.0
        while proc.poll() is None and time.monotonic() < deadline:
            _drain(master, out)
            time.sleep(0.05)
        assert proc.returncode == 0, out.decode(errors='replace')
        assert termios.tcgetattr(slave) == before
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        os.close(master)
        os.close(slave)


def test_keyboard_without_tty_fails_clearly():
    r = subprocess.run([_exe('teleop_keyboard')], stdin=subprocess.DEVNULL, capture_output=True,
                       env=ros_env(), timeout=60)
    assert r.returncode == 1
    assert b'not a terminal' in r.stderr


def test_joy_reader_without_device_exits_nonzero():
    env = ros_env()
    r = subprocess.run([_exe('joy_reader'), '--ros-args', '-p', 'device:=/dev/input/event-none',
                        '-p', 'backend:=evdev'], stdin=subprocess.DEVNULL, capture_output=True,
                       env=env, timeout=60)
    assert r.returncode == 1
    assert b'no joystick' in r.stderr


def test_joy_player_exits_after_script(tmp_path):
    script = tmp_path / 's.yaml'
    script.write_text('segments:\n  - {duration: 0.3, axes: {ly: 0.5}, buttons: [lb]}\n')
    t0 = time.monotonic()
    r = subprocess.run([_exe('joy_player'), '--ros-args', '-p', f'script:={script}',
                        '-p', 'on_end:=exit'], stdin=subprocess.DEVNULL, capture_output=True,
                       env=ros_env(), timeout=60)
    assert r.returncode == 0, r.stderr.decode(errors='replace')
    assert time.monotonic() - t0 >= 0.3
