"""When sim_node publishes tick 0 (docs/GRAPH_CONTRACT.md, "Tick protocol"): in lockstep,
once /sim/state has a subscriber and every command topic a publisher; in either mode, once the
``startup_subscribers`` (``TOPIC`` or ``TOPIC:N``) have theirs; then (lockstep, or with
``startup_subscribers``) once the graph sim_node sees has not changed for STARTUP_SETTLE_S;
or when ``startup_timeout_s`` passed (the node then warns and starts anyway).

Why the settle (issue 14): /sim/state is reliable and volatile, so a sample written before a
reader matched sim_node's writer is lost to that reader, and a lost tick 0 is a lockstep
timeout (the chain behind it never answers). sim_node sees its own side of a match only: a
subscriber appears in its graph, while the subscriber's process learns of sim_node's writer
from the same discovery exchange, a little later or earlier. A count alone also let tick 0
out too early: ct_demo's ``/sim/state:2`` was met by the recorder and one controller before
sim_node had discovered the task-space controller (2 of 20 runs of B timed out at tick 0, every
UAV missing, no /task_space/command of tick 0 in the recording). So tick 0 waits until the
discovery traffic is over: no publisher or subscriber count of any topic changed for
STARTUP_SETTLE_S."""
from __future__ import annotations

from typing import Sequence

from rclpy.node import Node

STARTUP_CHECK_S = 0.05   # [s, wall] period of the "is the loop closed yet" check
STARTUP_SETTLE_S = 1.0   # [s, wall] the graph unchanged this long before tick 0
STARTUP_REPORT_S = 2.0   # [s, wall] while waiting, how often the log says for what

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
        self._graph: frozenset | None = None   # (topic, publishers, subscribers) last seen
        self._changed_at = t_created           # [s, wall] when it last changed
        self._reported_at = t_created          # [s, wall] last "still waits for" line
        self._now = t_created                  # [s, wall] of the last poll
        self._last_change = ''                 # the topics whose counts changed last

    @property
    def settles(self) -> bool:
        """Whether tick 0 waits for the graph to settle (lockstep or startup_subscribers)."""
        return self.lockstep or bool(self.startup_subscribers)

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

    def graph(self) -> frozenset:
        """What sim_node sees of the graph: every topic with its publisher and subscriber
        counts (this node's own endpoints included; they do not change)."""
        n = self._node
        return frozenset((topic, n.count_publishers(topic), n.count_subscribers(topic))
                         for topic, _types in n.get_topic_names_and_types())

    def unsettled_s(self) -> float:
        """[s, wall] how much longer the graph must stay as it is (0 = settled or no settle)."""
        if not self.settles:
            return 0.0
        return max(0.0, STARTUP_SETTLE_S - (self._now - self._changed_at))

    def not_connected(self) -> list[str]:
        n = self._node
        out = [] if not self.lockstep or n.count_subscribers('/sim/state') > 0 \
            else ['a /sim/state subscriber']
        out += [f'a {t} subscriber' for t in self.observers()]
        if self.lockstep:
            out += [f'a {t} publisher' for t in self.command_topics if n.count_publishers(t) == 0]
        if not out and self.unsettled_s() > 0.0:
            out.append(f'a settled graph (it changed {self._now - self._changed_at:.2f} s ago; '
                       f'tick 0 waits until nothing changed for {STARTUP_SETTLE_S:g} s)')
        return out

    def ready(self) -> bool:
        return (not self.lockstep or self.loop_closed()) and not self.observers()

    def connections(self) -> str:
        """Who tick 0 goes to: /sim/state's subscribers and the command publishers, by node."""
        n = self._node

        def names(infos) -> str:  # noqa: ANN001 - rclpy TopicEndpointInfo list
            return ', '.join(sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in infos)) \
                or 'nobody'

        cmd = '; '.join(f'{t} <- {names(n.get_publishers_info_by_topic(t))}' for t in self.command_topics)
        return f'/sim/state -> {names(n.get_subscriptions_info_by_topic("/sim/state"))}; {cmd}'

    def poll(self, now: float, timeout_s: float) -> str:
        """WAIT, START (everything connected, the graph settled) or START_LATE (timeout_s
        [s, wall] passed); logs what it waits for every STARTUP_REPORT_S and whom tick 0 goes to."""
        self._now = now
        if self.settles:
            graph = self.graph()
            if graph != self._graph:
                if self._graph is not None:
                    topics = sorted({t for t, _p, _s in graph ^ self._graph})
                    more = f' (+{len(topics) - 3})' if len(topics) > 3 else ''
                    self._last_change = ', '.join(topics[:3]) + more
                self._graph, self._changed_at = graph, now
        if self.ready() and self.unsettled_s() == 0.0:
            last = (f', the last change ({self._last_change}) at {self._changed_at - self._t_created:.2f} s'
                    if self._last_change else '')
            self._node.get_logger().info(
                f'tick 0 goes out now: {self.connections()}; {now - self._t_created:.2f} s after start{last}')
            return START
        if now - self._t_created >= timeout_s:
            return START_LATE
        if now - self._reported_at >= STARTUP_REPORT_S:
            self._reported_at = now
            self._node.get_logger().info(f'tick 0 still waits for {", ".join(self.not_connected())}')
        return WAIT
