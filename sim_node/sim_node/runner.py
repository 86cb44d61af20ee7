"""sim_node's process: ``--help``, rclpy without its signal handlers, spin, clean stop.

SIGINT/SIGTERM: rclpy's own handlers shut the context down from their signal thread while a
callback may still run on the spinning thread; a tick being published then failed with
``RCLError: publisher's context is invalid`` (exit 1, 1 of 7 trials with the whole graph
stopped at once, issue 14). Here rclpy installs no handlers: a signal asks the node to stop
(``SimNode.stop``: no further tick, the spin returns at its next wake-up, at most
LeanExecutor.MAX_WAIT_S later); the final diagnostics go out, and only then, on the same
thread, is the node destroyed and the context shut down. Further signals are ignored by the
same handler (a process stopper sends SIGINT twice, then SIGTERM, then SIGKILL); it stays
installed to the end: switching to SIG_IGN inside it made CPython print "Signal 15 ignored due
to race condition" with a traceback when the next signal was already on its way.
"""
from __future__ import annotations

import signal
import sys
import time
from typing import Any

import rclpy
from cable_transport_ros.cli import answer_help
from cable_transport_ros.config_errors import init_or_report
from cable_transport_ros.executor import LeanExecutor
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from cable_transport.errors import ConfigError

from .node import SimNode
from .params import HELP_EXAMPLE, HELP_NOTES, HELP_SUMMARY, help_docs

FLUSH_S = 0.25  # [s, wall] spin after the end so the final messages go out
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _StopOnSignal:
    """Signal handler: the first signal stops the node (or, before it exists, interrupts the
    start-up); later ones, and any once ``closing`` is set, are ignored."""

    def __init__(self) -> None:
        self.node: Any = None
        self.signum: int | None = None
        self.closing = False

    def __call__(self, signum: int, _frame: Any) -> None:
        if self.signum is not None or self.closing:
            return
        self.signum = signum
        if self.node is None:
            raise KeyboardInterrupt
        self.node.stop(signal.Signals(signum).name)


def main(args: list[str] | None = None) -> int:
    if answer_help('sim_node', HELP_SUMMARY, help_docs(), args, HELP_EXAMPLE, HELP_NOTES):
        return 0
    # a bad --params-file or --ros-args: one line, exit 2; remembers args for the check of
    # undeclared overrides (params.py), also when main(args) is called in-process
    if not init_or_report('sim_node', args, signal_handler_options=SignalHandlerOptions.NO):
        return 2
    handler = _StopOnSignal()
    for s in STOP_SIGNALS:
        signal.signal(s, handler)
    node, rc = None, 0
    try:
        node = SimNode()
        handler.node = node
        executor = LeanExecutor()
        executor.add_node(node)
        executor.spin_until_future_complete(node.finished)
        deadline = time.monotonic() + FLUSH_S  # let DDS deliver the final state/diagnostics
        while rclpy.ok() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=deadline - time.monotonic())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, ParameterException) as err:  # rclpy's: wrong type, out of range
        print(f'sim_node: configuration error: {err}', file=sys.stderr)
        rc = 2
    finally:
        handler.closing = True  # nothing interrupts the clean-up
        if node is not None and node.trace:
            node.trace.write()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc
