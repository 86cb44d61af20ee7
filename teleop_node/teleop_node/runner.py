"""main() of the teleop programs: init, construct, spin (until the node's ``done`` future if
it has one), Ctrl-C/SIGTERM end it cleanly, a ConfigError exits 2 naming the field."""
from __future__ import annotations

import sys
from typing import Callable, Optional

import rclpy
from cable_transport_ros.executor import LeanExecutor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from cable_transport.errors import ConfigError


def run(factory: Callable[[], Node], prog: str, args: Optional[list[str]] = None) -> int:
    """Run one node; returns the process exit code (0, or 2 on a bad parameter)."""
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = LeanExecutor()
        executor.add_node(node)
        done = getattr(node, "done", None)
        if done is not None:
            executor.spin_until_future_complete(done)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:
        print(f"{prog}: bad parameter {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
