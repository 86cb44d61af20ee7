"""Publishers and subscriptions that move messages through the fast CDR codec (cdr.py).

The topic and its type are the standard ones (any ROS tool can echo or record them); only the
conversion between bytes and Python objects is ours:
- :func:`fast_publisher` wraps ``node.create_publisher``: ``publish(obj)`` encodes a fast
  object (or any object with the message's fields) and sends the bytes; an rclpy message of
  the topic's type is sent as rclpy would, and ``bytes`` are sent as they are (CDR).
- :func:`fast_subscription` creates a raw subscription and calls ``callback(obj)`` with the
  decoded fast object (``obj.finite()`` says whether every float was finite). Bytes that do
  not decode are not passed on: ``on_error(reason)`` is called instead (count and log there).
"""
from __future__ import annotations

from typing import Any, Callable, Optional

from rclpy.node import Node
from rclpy.qos import QoSProfile

from .cdr import FastMessage, codec_for


class FastPublisher:
    """A publisher whose ``publish`` takes fast objects (see the module docstring)."""

    def __init__(self, publisher: Any) -> None:
        self.publisher = publisher
        self._codec = codec_for(publisher.msg_type)
        self._ros_type = publisher.msg_type

    def publish(self, msg: Any) -> None:
        if isinstance(msg, (self._ros_type, bytes)):
            self.publisher.publish(msg)  # rclpy message, or CDR bytes (publish_raw)
        else:
            self.publisher.publish(self._codec.encode(msg))

    def get_subscription_count(self) -> int:
        return self.publisher.get_subscription_count()

    @property
    def topic_name(self) -> str:
        return self.publisher.topic_name

    @property
    def msg_type(self) -> type:
        return self._ros_type

    def destroy(self) -> None:
        self.publisher.destroy()


def fast_publisher(node: Node, msg_type: type, topic: str, qos: QoSProfile | int) -> FastPublisher:
    return FastPublisher(node.create_publisher(msg_type, topic, qos))


def fast_subscription(node: Node, msg_type: type, topic: str, callback: Callable[[Any], None],
                      qos: QoSProfile | int,
                      on_error: Optional[Callable[[str], None]] = None) -> Any:
    """A raw subscription delivering decoded fast objects to ``callback``."""
    decode = codec_for(msg_type).decode

    def receive(data: bytes) -> None:
        try:
            obj = decode(data)
        except ValueError as exc:
            if on_error is not None:
                on_error(f'{topic}: {exc}')
            else:
                node.get_logger().warning(f'dropped undecodable message on {topic}: {exc}')
            return
        callback(obj)

    return node.create_subscription(msg_type, topic, receive, qos, raw=True)


__all__ = ['FastMessage', 'FastPublisher', 'fast_publisher', 'fast_subscription']
