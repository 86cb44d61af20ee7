"""main() of the teleop programs: init, construct, spin (until the node's ``done`` future if
it has one), Ctrl-C/SIGTERM end it cleanly; a bad configuration (ROS arguments, parameter
type or range, a value the node refuses) exits 2 with one line naming it, no traceback."""
from __future__ import annotations

from typing import Callable, Optional

import rclpy
from cable_transport_ros.config_errors import (EXIT_CONFIG, config_errors, init_or_report, report,
                                               undeclared_message, undeclared_overrides)
from cable_transport_ros.executor import LeanExecutor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from cable_transport.errors import ConfigError


def run(factory: Callable[[], Node], prog: str, args: Optional[list[str]] = None) -> int:
    """Run one node; returns the process exit code (0, or 2 on a bad configuration)."""
    if not init_or_report(prog, args):
        return EXIT_CONFIG
    node = None
    try:
        try:
            node = factory()
            # an override the node does not declare (rclpy drops it silently): one line, exit 2
            # (teleop_node checks in its own declarations too; joy_player, plan_follower here)
            errors = undeclared_overrides([node])
            if errors:
                raise ConfigError(*undeclared_message(errors))
        except config_errors() as exc:
            report(prog, exc)
            return EXIT_CONFIG
        executor = LeanExecutor()
        executor.add_node(node)
        done = getattr(node, "done", None)
        if done is not None:
            executor.spin_until_future_complete(done)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:  # refused later, e.g. a script read on the first tick
        report(prog, exc)
        return EXIT_CONFIG
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
