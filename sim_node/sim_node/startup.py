"""When sim_node publishes tick 0 (docs/GRAPH_CONTRACT.md, "Clock protocol"): in lockstep,
once /sim/state has a subscriber and every command topic a publisher; in either mode, once the
``startup_subscribers`` (``TOPIC`` or ``TOPIC:N``) have theirs and then STARTUP_SETTLE_S more;
or when ``startup_timeout_s`` passed (the node then warns and starts anyway)."""
from __future__ import annotations

from typing import Sequence

from rclpy.node import Node

STARTUP_CHECK_S = 0.05   # [s, wall] period of the "is the loop closed yet" check
STARTUP_SETTLE_S = 0.5   # [s, wall] after the startup_subscribers appeared, before tick 0

WAIT, START, START_LATE = 'wait', 'start', 'start_late'


class StartupCheck:
    """Polled every STARTUP_CHECK_S until it says START or START_LATE."""

    def __init__(self, node: Node, lockstep: bool, command_topics: Sequence[str],
                 startup_subscribers: Sequence[str], t_created: float) -> None:
        self._node = node
        self.lockstep = lockstep
        self.command_topics = list(command_topics)
        self.startup_subscribers = list(startup_subscribers)
        self._t_created = t_created
        self._ready_since: float | None = None

    def loop_closed(self) -> bool:
        n = self._node
        return n.count_subscribers('/sim/state') > 0 and all(
            n.count_publishers(t) > 0 for t in self.command_topics)

    def observers(self) -> list[str]:
        """startup_subscribers still without their subscribers."""
        out = []
        for entry in self.startup_subscribers:
            topic, _, n = entry.partition(':')
            if self._node.count_subscribers(topic) < int(n or 1):
                out.append(f'{n} x {topic}' if n else topic)
        return out

    def not_connected(self) -> list[str]:
        n = self._node
        out = [] if n.count_subscribers('/sim/state') > 0 else ['a /sim/state subscriber']
        out += [f'a {t} subscriber' for t in self.observers()]
        return out + [f'a {t} publisher' for t in self.command_topics if n.count_publishers(t) == 0]

    def ready(self) -> bool:
        return (not self.lockstep or self.loop_closed()) and not self.observers()

    def poll(self, now: float, timeout_s: float) -> str:
        """WAIT, START (everything connected) or START_LATE (timeout_s [s, wall] passed)."""
        if not self.ready():
            self._ready_since = None
            return WAIT if now - self._t_created < timeout_s else START_LATE
        if self.startup_subscribers:
            # the subscriber side matches our writer a little after we see it: a tick sent
            # before that is lost to it (volatile), as a late-starting recorder lost tick 0
            self._ready_since = self._ready_since or now
            if now - self._ready_since < STARTUP_SETTLE_S:
                return WAIT
        return START
