"""Stamps of the pilots' Joy messages (teleop_keyboard, joy_reader).

With ``use_sim_time:=true`` a node's clock reads 0 until its first /clock message arrives, which
under load can be seconds after the pilot's screen is up. A Joy stamped 0 would look a whole run
old to anyone pairing it with the states (and ``ct_demo --refly`` replays by stamp), so the
pilots publish nothing until the clock runs and say so on their screen.
"""
from __future__ import annotations

from typing import Optional

from builtin_interfaces.msg import Time
from rclpy.node import Node


def stamp_now(node: Node) -> Optional[Time]:
    """The node clock's now as a stamp, or None while a sim clock has not started yet."""
    now = node.get_clock().now()
    if now.nanoseconds == 0 and node.get_parameter("use_sim_time").value:
        return None
    return now.to_msg()
