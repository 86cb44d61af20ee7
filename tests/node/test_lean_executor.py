"""LeanExecutor runs what the nodes use (subscriptions, timers, parameter services, guard
conditions, futures) and stops the way rclpy's executors do."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS venv (make test)')

from helpers import private_context  # noqa: E402

pytestmark = pytest.mark.node


def _executor(ctx):
    from cable_transport_ros.executor import LeanExecutor

    return LeanExecutor(context=ctx)


def _spin_until(executor, cond, timeout: float = 20.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        executor.spin_once(0.05)
    return cond()


def test_delivers_messages_in_order_and_runs_timers() -> None:
    from std_msgs.msg import Int32

    with private_context() as ctx:
        node = rclpy.create_node('lean_a', context=ctx)
        other = rclpy.create_node('lean_b', context=ctx)
        got: list[int] = []
        with_info: list[int] = []
        node.create_subscription(Int32, 'lean/n', lambda m: got.append(m.data), 100)
        other.create_subscription(Int32, 'lean/n', lambda m, info: with_info.append(
            info['source_timestamp'] > 0 and m.data), 100)
        pub = other.create_publisher(Int32, 'lean/n', 100)
        ticks = []
        node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
        ex = _executor(ctx)
        ex.add_node(node)
        ex.add_node(other)
        assert not ex.add_node(node)  # already there
        assert _spin_until(ex, lambda: pub.get_subscription_count() == 2)
        for k in range(1, 51):
            pub.publish(Int32(data=k))
        assert _spin_until(ex, lambda: len(got) == 50 and len(with_info) == 50)
        assert got == list(range(1, 51))
        assert with_info == list(range(1, 51))
        assert _spin_until(ex, lambda: len(ticks) >= 5)
        ex.shutdown()
        node.destroy_node()
        other.destroy_node()


def test_entities_created_and_destroyed_in_callbacks_are_picked_up() -> None:
    from std_msgs.msg import Int32

    with private_context() as ctx:
        node = rclpy.create_node('lean_dyn', context=ctx)
        pub = node.create_publisher(Int32, 'lean/dyn', 10)
        got: list[int] = []
        state: dict = {}

        def first(msg: Int32) -> None:  # replaces itself by a second subscription
            got.append(-msg.data)
            node.destroy_subscription(state['sub'])
            state['sub'] = node.create_subscription(Int32, 'lean/dyn', lambda m: got.append(m.data), 10)

        state['sub'] = node.create_subscription(Int32, 'lean/dyn', first, 10)
        ex = _executor(ctx)
        ex.add_node(node)
        assert _spin_until(ex, lambda: pub.get_subscription_count() == 1)
        pub.publish(Int32(data=1))
        assert _spin_until(ex, lambda: got == [-1])
        assert _spin_until(ex, lambda: pub.get_subscription_count() == 1)
        pub.publish(Int32(data=2))
        assert _spin_until(ex, lambda: got == [-1, 2])
        ex.shutdown()
        node.destroy_node()


def test_parameter_services_answer_a_client_in_another_executor() -> None:
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    with private_context() as ctx:
        server = rclpy.create_node('lean_params', context=ctx)
        server.declare_parameter('gain', 1.0)
        client_node = rclpy.create_node('lean_client', context=ctx)
        cli = client_node.create_client(SetParameters, '/lean_params/set_parameters')
        lean = _executor(ctx)
        lean.add_node(server)
        stop = threading.Event()
        errors: list[BaseException] = []

        def serve() -> None:
            try:
                while not stop.is_set():
                    lean.spin_once(0.05)
            except BaseException as exc:  # noqa: BLE001 - reported below
                errors.append(exc)

        th = threading.Thread(target=serve)
        th.start()
        try:
            assert cli.wait_for_service(timeout_sec=20.0)
            fut = cli.call_async(SetParameters.Request(
                parameters=[Parameter('gain', value=2.5).to_parameter_msg()]))
            other = SingleThreadedExecutor(context=ctx)
            other.add_node(client_node)
            other.spin_until_future_complete(fut, timeout_sec=20.0)
            assert fut.done() and fut.result().results[0].successful
        finally:
            stop.set()
            th.join(10)
        assert not errors
        assert server.get_parameter('gain').value == 2.5
        lean.shutdown()
        server.destroy_node()
        client_node.destroy_node()


def test_rejects_nodes_with_clients_naming_them() -> None:
    from rcl_interfaces.srv import GetParameters

    with private_context() as ctx:
        node = rclpy.create_node('lean_with_client', context=ctx)
        node.create_client(GetParameters, '/x/get_parameters')
        ex = _executor(ctx)
        with pytest.raises(ValueError, match='lean_with_client'):
            ex.add_node(node)
        ex.shutdown()
        node.destroy_node()


def test_future_completed_from_another_thread_wakes_the_spin() -> None:
    from rclpy.task import Future

    with private_context() as ctx:
        node = rclpy.create_node('lean_future', context=ctx)
        ex = _executor(ctx)
        ex.add_node(node)
        fut = Future()
        threading.Timer(0.2, lambda: fut.set_result(7)).start()
        t0 = time.monotonic()
        ex.spin_until_future_complete(fut, timeout_sec=20.0)
        assert fut.result() == 7 and time.monotonic() - t0 < 10.0
        # a timeout returns without the future
        t0 = time.monotonic()
        ex.spin_until_future_complete(Future(), timeout_sec=0.2)
        assert 0.15 < time.monotonic() - t0 < 10.0
        ex.shutdown()
        node.destroy_node()


def test_context_shutdown_raises_external_shutdown() -> None:
    from rclpy.executors import ExternalShutdownException

    with private_context() as ctx:
        node = rclpy.create_node('lean_shutdown', context=ctx)
        ex = _executor(ctx)
        ex.add_node(node)
        threading.Timer(0.2, ctx.shutdown).start()
        with pytest.raises(ExternalShutdownException):
            ex.spin()
        ex.shutdown()
        node.destroy_node()


_SIGNAL_CHILD = r'''
import sys, rclpy
from rclpy.executors import ExternalShutdownException
from cable_transport_ros.executor import LeanExecutor
rclpy.init()
node = rclpy.create_node("lean_signal_child")
ex = LeanExecutor()
ex.add_node(node)
print("spinning", flush=True)
try:
    ex.spin()
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
except ExternalShutdownException:
    print("ExternalShutdownException", flush=True)
ex.shutdown()
node.destroy_node()
rclpy.try_shutdown()
'''


@pytest.mark.parametrize('sig, expected', [(signal.SIGINT, 'KeyboardInterrupt'),
                                           (signal.SIGTERM, 'ExternalShutdownException')])
def test_signals_stop_a_blocked_spin_like_rclpy(sig: int, expected: str) -> None:
    p = subprocess.Popen([sys.executable, '-c', _SIGNAL_CHILD], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    try:
        assert p.stdout.readline().strip() == 'spinning'
        time.sleep(0.5)  # blocked in wait() with no timeout
        p.send_signal(sig)
        out, _ = p.communicate(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
    assert expected in out, out
    assert p.returncode == 0, out
