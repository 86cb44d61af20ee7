"""ct_demo --pilot keyboard in a pseudo-terminal: the graph in the background, teleop_keyboard
in the foreground of the same terminal, driven by keys written to the pty; quitting the
keyboard ends the run, which is recorded (real time, /joy stamped with sim time, the
reference moved by the keys) and summarised. Without a terminal, --pilot keyboard fails with
one line before anything starts."""
from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.integration

from rosgraph_msgs.msg import Clock  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from cable_transport_tools.mcap_io import read_messages, read_metadata  # noqa: E402
from helpers import private_context, ros_env, spin_until  # noqa: E402


def _drain(fd: int, sink: bytearray) -> None:
    while select.select([fd], [], [], 0)[0]:
        try:
            data = os.read(fd, 65536)
        except OSError:
            return
        if not data:
            return
        sink.extend(data)


def test_keyboard_pilot_flies_records_and_summarises(tmp_path: Path) -> None:
    master, slave = os.openpty()
    out = bytearray()
    exe = str(Path(sys.executable).parent / 'ct_demo')
    proc = subprocess.Popen([exe, 'B_pilot', '--pilot', 'keyboard', '--composed', '--duration', '60',
                             '--no-figures', '--runs-dir', str(tmp_path)],
                            stdin=slave, stdout=slave, stderr=slave, env=ros_env(),
                            cwd=str(Path(__file__).resolve().parents[2]),
                            start_new_session=True, close_fds=True)
    try:
        with private_context() as ctx:
            node = Node('pilot_test_clock', context=ctx)
            sim = [0.0]
            node.create_subscription(
                Clock, '/clock', lambda m: sim.__setitem__(0, m.clock.sec + 1e-9 * m.clock.nanosec),
                QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            try:
                def flying(t: float):
                    def pred():
                        _drain(master, out)
                        assert proc.poll() is None, out.decode(errors='replace')
                        return sim[0] >= t
                    return pred
                # the keyboard's screen, then sim time running (controllers up, sim_node started)
                assert spin_until(ex, flying(1.0), 120.0), out.decode(errors='replace')
                assert b'dead-man' in out
                os.write(master, b' ')  # dead-man on
                t_push = sim[0]

                def pushing():
                    _drain(master, out)
                    os.write(master, b'w')  # +x, held (auto-repeat)
                    return sim[0] >= t_push + 3.0
                assert spin_until(ex, pushing, 60.0, step=0.1), out.decode(errors='replace')
                os.write(master, b'\x03')  # Ctrl-C in the keyboard (raw mode: a byte)
                t_quit = sim[0]

                def exited():
                    _drain(master, out)
                    return proc.poll() is not None
                assert spin_until(ex, exited, 120.0), out.decode(errors='replace')
            finally:
                ex.remove_node(node)
                node.destroy_node()
                ex.shutdown()
        _drain(master, out)
        text = out.decode(errors='replace')
        assert proc.returncode == 0, text
        assert 'terminal restored' in text and 'the pilot ended the run' in text, text
        assert 'run ended by' in text and 'max payload position error' in text, text
        runs = sorted(tmp_path.glob('*-B_pilot.mcap'))
        assert len(runs) == 1, text
        summary = json.loads(runs[0].with_name(runs[0].stem + '.summary.json').read_text())
        assert summary['ended_by'] == 'pilot' and summary['pilot'] == 'keyboard'
        assert summary['status'] == 'completed'
        # stopped when the pilot quit, not at the 60 s of --duration
        assert t_quit - 1.0 < summary['sim_seconds'] < t_quit + 5.0, (summary['sim_seconds'], t_quit)
        run = read_metadata(runs[0])['run']
        assert run['mode'] == 'realtime' and run['pilot'] == 'keyboard'
        joy = [m for _, _, m in read_messages(runs[0], '/joy')]
        # nothing published before the pilot's clock ran (a Joy stamped 0 looks a run old)
        unstamped = [m for m in joy if m.header.stamp.sec == 0 and m.header.stamp.nanosec == 0]
        assert not unstamped, f'{len(unstamped)} of {len(joy)} Joy messages stamped 0'
        pushed = [m for m in joy if m.buttons[4] == 1 and m.axes[1] > 0.5]
        assert pushed, f'{len(joy)} Joy messages, none with the dead-man held and +x'
        stamp = pushed[0].header.stamp.sec + 1e-9 * pushed[0].header.stamp.nanosec
        assert 0.5 < stamp < t_quit + 1.0  # sim time (use_sim_time), not the wall clock
        ref_x = [m.pose.position.x for _, _, m in read_messages(runs[0], '/payload/reference')]
        assert ref_x[-1] - ref_x[0] > 0.02, (ref_x[0], ref_x[-1])  # the keys moved the payload
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait(timeout=10)
        os.close(master)
        os.close(slave)


def test_keyboard_pilot_needs_a_terminal(tmp_path: Path) -> None:
    exe = str(Path(sys.executable).parent / 'ct_demo')
    t0 = time.monotonic()
    r = subprocess.run([exe, 'B_pilot', '--pilot', 'keyboard', '--runs-dir', str(tmp_path)],
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, env=ros_env(),
                       timeout=60)
    assert r.returncode == 2, r
    assert 'interactive terminal' in r.stderr and 'Traceback' not in r.stderr, r.stderr
    assert not list(tmp_path.glob('*.mcap')) and time.monotonic() - t0 < 30


def test_joystick_pilot_without_a_gamepad_fails_clearly(tmp_path: Path) -> None:
    """No gamepad (or no evdev/pygame) on this machine: joy_reader says what is missing, and
    ct_demo ends the run with one line naming the pilot, exit 1, no traceback."""
    exe = str(Path(sys.executable).parent / 'ct_demo')
    r = subprocess.run([exe, 'B_pilot', '--pilot', 'joystick', '--composed', '--duration', '30',
                        '--no-figures', '--runs-dir', str(tmp_path)],
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, env=ros_env(),
                       cwd=str(Path(__file__).resolve().parents[2]), timeout=180)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert 'ct_demo: run B_pilot: pilot joy_reader exited with 1' in r.stderr, r.stderr
    assert 'joy_reader' in r.stdout + r.stderr and 'Traceback' not in r.stderr, r.stderr
