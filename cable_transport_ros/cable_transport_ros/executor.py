"""LeanExecutor: a single-threaded rclpy executor that costs less CPU per wake-up.

Why: on this 2-core machine the node graph's cost is in rclpy, not in the math. Measured with
a two-process ping-pong of a small message (``bench/bench_executor.py``), rclpy's
``SingleThreadedExecutor`` spends about 455 us of CPU per received-and-answered message,
this executor about 234 us (``bench/results/executor.json``). The standard executor rebuilds
its entity lists through Python generators, builds a new ``WaitSet`` on every wait, wraps
every callback in a ``Task`` coroutine and triggers its own guard condition after every take
(a second wake-up per message). This one keeps one wait set, re-arms it with the same handles, takes every ready
entity in one pass (a ready subscription is drained: all its queued messages, in order) and
calls the callbacks directly.

What it runs (the nodes of this project use nothing else):
- subscriptions (plain callbacks, with or without ``MessageInfo``; raw subscriptions too),
- timers (any clock; wall/steady deadlines also cap each wait, sim-time timers are woken by
  rcl through their clock's jump guard condition),
- services (the parameter services of every node),
- guard conditions,
- futures: :meth:`spin_until_future_complete` returns when the future is done, also when it
  is completed from another thread (a done callback wakes the wait).
What it does not run: service clients and action clients/servers (``add_node`` of a node with
clients, or with any waitable other than QoS event handlers, raises ``ValueError`` naming
the node; use ``SingleThreadedExecutor`` for those), coroutine (``async def``) callbacks, and
entities created or destroyed from another thread while it spins (all nodes here change their
entities on the spinning thread). QoS event handlers (incompatible QoS, lost messages) are
left out of the wait set unless ``qos_events=True``: each one is another entity to re-arm and
check on every wake-up; the graph's QoS is fixed by the project (docs/GRAPH_CONTRACT.md).

Garbage collection: ``spin`` and ``spin_until_future_complete`` first collect and then
``gc.freeze()`` everything allocated so far (unless ``freeze_gc=False``). A node process holds
~60,000 objects after start-up (numpy, numba, rclpy); one full collection of them took 47 ms
here, and those pauses were most of the simulator's missed real-time ticks (gaps of 22-70 ms
at 100 Hz with no other node running). Frozen objects are never collected, which costs
nothing for start-up state that lives as long as the process.

Shutdown: like rclpy's executors, a SIGINT raises ``KeyboardInterrupt`` in the spinning thread
(the signal guard condition wakes the wait) and a shut-down context (SIGTERM, or
``rclpy.shutdown()``) raises ``rclpy.executors.ExternalShutdownException``.
Exceptions raised by callbacks propagate out of ``spin*`` unchanged.
"""
from __future__ import annotations

import gc
import time
from typing import Any, Optional

from rclpy.context import Context
from rclpy.event_handler import EventHandler
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.subscription import Subscription
from rclpy.task import Future
from rclpy.utilities import get_default_context


# spin() waits at most this long per wait [s]: a wake-up lost to a race with a signal or a
# shutdown from another thread then costs at most this much, and one idle wake per second
# costs nothing measurable.
MAX_WAIT_S = 1.0


class LeanExecutor:
    """Single-threaded executor with a reused wait set (see the module docstring)."""

    def __init__(self, context: Optional[Context] = None, *, qos_events: bool = False,
                 freeze_gc: bool = True) -> None:
        self._context = context if context is not None else get_default_context()
        self._qos_events = bool(qos_events)
        self._nodes: list[Node] = []
        self._sigint_gc = SignalHandlerGuardCondition(self._context)
        self._wake_gc = GuardCondition(None, None, context=self._context)
        self._context.on_shutdown(self.wake)  # a shutdown from another thread ends the wait
        self._dirty = True  # entity lists to be (re)built before the next wait
        self._wait_set: Any = None
        self._subs: list[Subscription] = []
        self._timers: list[Any] = []
        self._services: list[Any] = []
        self._guards: list[GuardCondition] = []
        self._waitables: list[Any] = []
        self._is_shutdown = False
        self._freeze_gc, self._frozen = bool(freeze_gc), False
        self.wakeups = 0  # wait() returns, for tests and benchmarks

    @property
    def context(self) -> Context:
        return self._context

    # -- nodes ----------------------------------------------------------------------------------
    def add_node(self, node: Node) -> bool:
        """Add ``node`` (False if it was already added). Raises ValueError if it has clients."""
        if node in self._nodes:
            return False
        self._check_supported(node)
        self._nodes.append(node)
        node.executor = self
        self._dirty = True
        self.wake()
        return True

    def remove_node(self, node: Node) -> None:
        if node in self._nodes:
            self._nodes.remove(node)
            self._dirty = True
            self.wake()

    def get_nodes(self) -> list[Node]:
        return list(self._nodes)

    def create_task(self, callback: Any, *args: Any, **kwargs: Any) -> Future:
        """Run a plain callable now (rclpy calls this for future done-callbacks and for
        ``node.executor.create_task``); returns a done Future with its result."""
        future = Future()
        future.set_result(callback(*args, **kwargs))
        return future

    @staticmethod
    def _check_supported(node: Node) -> None:
        others = [type(w).__name__ for w in node.waitables if not isinstance(w, EventHandler)]
        if others:
            raise ValueError(f'LeanExecutor cannot run {", ".join(others)} (node {node.get_name()}); '
                             'use rclpy.executors.SingleThreadedExecutor')
        if list(node.clients):
            names = ', '.join(c.srv_name for c in node.clients)
            raise ValueError(f'LeanExecutor cannot run service clients (node {node.get_name()}: '
                             f'{names}); use rclpy.executors.SingleThreadedExecutor')

    # -- wait set -------------------------------------------------------------------------------
    def _rebuild(self) -> None:
        self._dirty = False  # first: a wake() during the rebuild asks for another one
        subs, timers, services, guards, waitables = [], [], [], [], []
        for n in self._nodes:
            self._check_supported(n)
            subs += n.subscriptions
            timers += n.timers
            services += n.services
            guards += n.guards
            waitables += [w for w in n.waitables
                          if self._qos_events or not isinstance(w, EventHandler)]
        n_subs, n_guards, n_timers = len(subs), len(guards) + 2, len(timers)
        n_clients, n_services, n_events = 0, len(services), 0
        for w in waitables:
            c = w.get_num_entities()
            n_subs += c.num_subscriptions
            n_guards += c.num_guard_conditions
            n_timers += c.num_timers
            n_clients += c.num_clients
            n_services += c.num_services
            n_events += c.num_events
        self._subs, self._timers, self._services = subs, timers, services
        self._guards, self._waitables = guards, waitables
        with self._context.handle:
            self._wait_set = _rclpy.WaitSet(n_subs, n_guards, n_timers, n_clients, n_services,
                                            n_events, self._context.handle)

    # -- spinning -------------------------------------------------------------------------------
    def wake(self) -> None:
        """Make a blocked ``spin_once`` return (thread-safe). rclpy's Node calls this after
        every creation or destruction of an entity, so it also marks the wait set for a rebuild."""
        self._dirty = True
        try:
            self._wake_gc.trigger()
        except (InvalidHandle, RuntimeError):  # already destroyed
            pass

    def spin_once(self, timeout_sec: Optional[float] = None) -> None:
        """Wait (at most ``timeout_sec``; None = forever) and run every callback that is ready."""
        if self._is_shutdown:
            raise ExternalShutdownException()
        if not self._context.ok():
            raise ExternalShutdownException()
        if self._dirty:
            self._rebuild()
        ws = self._wait_set
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        for t in self._timers:
            ws.add_timer(t.handle)
        for s in self._services:
            ws.add_service(s.handle)
        for g in self._guards:
            ws.add_guard_condition(g.handle)
        ws.add_guard_condition(self._sigint_gc.handle)
        ws.add_guard_condition(self._wake_gc.handle)
        for w in self._waitables:
            w.add_to_wait_set(ws)
        timeout_ns = -1 if timeout_sec is None or timeout_sec < 0 else int(timeout_sec * 1e9)
        # Wake for the next timer ourselves: with this reused wait set rcl_wait overslept
        # timer deadlines (a 20 ms timer with 3 ms callbacks: gaps of 40-90 ms, 7 in 5 s;
        # the simulator's real-time clock missed 13 % of its ticks with no other node running).
        for t in self._timers:
            if getattr(t.clock, 'ros_time_is_active', False):
                continue  # sim time: rcl wakes these through the clock's jump guard condition
            try:
                left = t.handle.time_until_next_call()
            except (InvalidHandle, RuntimeError):
                continue
            if left is not None:
                left = max(0, int(left))
                timeout_ns = left if timeout_ns < 0 else min(timeout_ns, left)
        ws.wait(timeout_ns)
        self.wakeups += 1
        if self._is_shutdown or not self._context.ok():
            raise ExternalShutdownException()
        self._dispatch(ws)

    def _dispatch(self, ws: Any) -> None:
        for i, s in enumerate(self._subs):
            if ws.is_ready('subscription', i):
                only_msg = s._callback_type is Subscription.CallbackType.MessageOnly
                for _ in range(s.qos_profile.depth or 1000):
                    # drain the queue, in order; at most one queue's worth per pass, so a
                    # callback slower than its publisher cannot starve the other entities
                    try:
                        taken = s.handle.take_message(s.msg_type, s.raw)
                    except (InvalidHandle, RuntimeError):  # destroyed by a callback of this pass
                        break
                    if taken is None:
                        break
                    if only_msg:
                        s.callback(taken[0])
                    else:
                        s.callback(*taken)
        for i, t in enumerate(self._timers):
            if ws.is_ready('timer', i):
                try:
                    t.handle.call_timer()
                except (InvalidHandle, RuntimeError):  # destroyed or canceled meanwhile
                    continue
                t.callback()
        for i, s in enumerate(self._services):
            if ws.is_ready('service', i):
                try:
                    request, header = s.handle.service_take_request(s.srv_type.Request)
                except (InvalidHandle, RuntimeError):  # destroyed by a callback of this pass
                    continue
                if header is not None:
                    s.send_response(s.callback(request, s.srv_type.Response()), header)
        for i, g in enumerate(self._guards):
            if ws.is_ready('guard_condition', i) and g.callback is not None:
                g.callback()
        for w in self._waitables:
            if w.is_ready(ws):
                _run_coroutine(w.execute(w.take_data()))

    def _freeze_heap(self) -> None:
        if self._freeze_gc and not self._frozen:
            self._frozen = True
            gc.collect()
            gc.freeze()

    def spin(self) -> None:
        self._freeze_heap()
        while True:
            self.spin_once(MAX_WAIT_S)

    def spin_until_future_complete(self, future: Future,
                                   timeout_sec: Optional[float] = None) -> None:
        """Spin until ``future`` is done or ``timeout_sec`` (None = no limit) has passed."""
        self._freeze_heap()
        future.add_done_callback(lambda _f: self.wake())
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        while not future.done():
            if end is None:
                self.spin_once(MAX_WAIT_S)
            else:
                left = end - time.monotonic()
                if left <= 0.0:
                    return
                self.spin_once(min(left, MAX_WAIT_S))

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:  # noqa: ARG002 - rclpy API
        """Stop: later ``spin*`` calls raise ExternalShutdownException; nodes are released."""
        if not self._is_shutdown:
            self._is_shutdown = True
            self.wake()
            for n in list(self._nodes):
                if n.executor is self:
                    n.executor = None  # rclpy calls remove_node
            self._nodes.clear()
            self._wait_set = None
            for gc in (self._sigint_gc, self._wake_gc):
                try:
                    gc.destroy()
                except (InvalidHandle, ValueError):
                    pass
        return True


def _run_coroutine(coro: Any) -> None:
    """Run a waitable's ``execute`` coroutine to completion (it awaits nothing that blocks)."""
    try:
        coro.send(None)
    except StopIteration:
        return
    raise RuntimeError('a waitable awaited a future: LeanExecutor runs plain callbacks only')
