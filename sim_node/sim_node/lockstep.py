"""Pure bookkeeping of the simulator's clock protocol (no rclpy, no wall clock of its own:
every time is passed in).

- :class:`LockstepGate`: tick k is complete when a command with ``tick == k`` arrived from
  every UAV, or when ``timeout_s`` [s, wall] passed since the tick opened (counted).
- :class:`CommandTable`: the inputs fed to the physics per UAV. Before a UAV's first command:
  its hover row (the system starts in equilibrium). A command is held for
  ``command_timeout_s`` [s, SIM time] after it arrived; then the UAV falls back to its safe
  default row (sim_node: its failsafe, hold position; physics.Physics.failsafe_row) and is
  reported stale.
- :class:`RealtimeStats`: overruns and missed ticks of a wall-clock paced loop.
- :class:`LatencyTracker`: state -> last command latency when commands lag the clock.
"""
from __future__ import annotations

import math
from typing import Callable, Generic, Sequence, TypeVar

Row = TypeVar('Row')


class LockstepGate:
    """Which UAVs have delivered the command of the current tick."""

    def __init__(self, m: int, timeout_s: float) -> None:
        if m < 1:
            raise ValueError('m must be >= 1')
        self.m = m
        self.timeout_s = float(timeout_s)
        self.tick: int | None = None
        self.opened_at = 0.0
        self._arrived = [False] * m
        self.timeouts = 0          # ticks advanced on timeout [-]
        self.missing_total = 0     # UAV commands missing at those timeouts [-]

    def open(self, tick: int, wall_now: float) -> None:
        """Tick ``tick`` was published at ``wall_now`` [s]; wait for its commands."""
        self.tick = int(tick)
        self.opened_at = float(wall_now)
        self._arrived = [False] * self.m

    def arrive(self, uav_id: int, tick: int) -> bool:
        """A valid command of ``uav_id`` for ``tick``; True when the open tick is complete.

        Commands for other ticks (late or early) do not count.
        """
        if self.tick is None or tick != self.tick or not 0 <= uav_id < self.m:
            return False
        self._arrived[uav_id] = True
        return all(self._arrived)

    @property
    def complete(self) -> bool:
        return self.tick is not None and all(self._arrived)

    def missing(self) -> list[int]:
        return [i for i, a in enumerate(self._arrived) if not a]

    def expired(self, wall_now: float) -> bool:
        """True if the open tick is incomplete and its timeout passed."""
        return (self.tick is not None and not all(self._arrived)
                and wall_now - self.opened_at >= self.timeout_s - 1e-9)

    def count_timeout(self) -> None:
        """Record that the open tick advances without all commands."""
        self.timeouts += 1
        self.missing_total += len(self.missing())

    def close(self) -> None:
        """The open tick was advanced; nothing is awaited until the next open()."""
        self.tick = None


class CommandTable(Generic[Row]):
    """Per-UAV command hold with a sim-time timeout and hover/safe defaults.

    hover_rows: inputs before the first command; safe_row(i): the fallback row of UAV i
    after ``command_timeout_s`` [s, sim] without a command (evaluated when needed, so it can
    depend on the current state, e.g. keep the yaw).
    """

    def __init__(self, hover_rows: Sequence[Row], safe_row: Callable[[int], Row],
                 command_timeout_s: float) -> None:
        self.m = len(hover_rows)
        self._rows: list[Row] = list(hover_rows)
        self._safe_row = safe_row
        self.command_timeout_s = float(command_timeout_s)
        self._last_t: list[float | None] = [None] * self.m
        self._stale = [False] * self.m
        self.stale_events = 0      # transitions fresh -> stale [-]

    def accept(self, uav_id: int, row: Row, t_sim: float) -> None:
        """A validated command row of ``uav_id`` at sim time ``t_sim`` [s]."""
        self._rows[uav_id] = row
        self._last_t[uav_id] = float(t_sim)
        self._stale[uav_id] = False

    def rows(self, t_sim: float) -> list[Row]:
        """The m rows to apply from ``t_sim`` [s]; UAVs silent for longer than the timeout
        get their safe row (a UAV that never sent a command keeps hovering)."""
        out = list(self._rows)
        for i, last in enumerate(self._last_t):
            if last is not None and t_sim - last > self.command_timeout_s + 1e-12:
                if not self._stale[i]:
                    self._stale[i] = True
                    self.stale_events += 1
                out[i] = self._safe_row(i)
        return out

    def stale(self) -> list[int]:
        """UAVs currently on their safe default."""
        return [i for i, s in enumerate(self._stale) if s]

    def commanded(self) -> list[bool]:
        """Whether each UAV has sent at least one valid command."""
        return [t is not None for t in self._last_t]


class RealtimeStats:
    """Overruns (a tick's work took longer than the period) and missed ticks (timer fired
    late by one period or more) of a loop paced at ``period_s`` [s, wall]."""

    def __init__(self, period_s: float) -> None:
        self.period_s = float(period_s)
        self.overruns = 0
        self.missed_ticks = 0
        self._last_fire: float | None = None

    def fired(self, wall_now: float) -> None:
        if self._last_fire is not None:
            late = (wall_now - self._last_fire) / self.period_s - 1.0
            if late >= 1.0:
                self.missed_ticks += int(math.floor(late))
        self._last_fire = wall_now

    def work_done(self, work_s: float) -> None:
        if work_s > self.period_s:
            self.overruns += 1


class LatencyTracker:
    """State -> last command latency in real-time mode, where commands for tick k arrive
    while later ticks run: ``published(k, t)`` records when /sim/state k went out [s, wall];
    ``arrived(k, uav_id, t)`` records a command computed from it; when all ``m`` UAVs have
    answered tick k, ``take()`` returns ``t_last - t_published`` of the newest such tick once
    (-1.0 when none completed since the last take). Only the newest ``keep`` ticks are kept.
    """

    def __init__(self, m: int, keep: int = 64) -> None:
        self.m, self.keep = int(m), int(keep)
        self._sent: dict[int, float] = {}
        self._arrived: dict[int, set[int]] = {}
        self._latest = -1.0

    def published(self, tick: int, wall_s: float) -> None:
        self._sent[int(tick)] = wall_s
        while len(self._sent) > self.keep:
            old = min(self._sent)
            del self._sent[old]
            self._arrived.pop(old, None)

    def arrived(self, tick: int, uav_id: int, wall_s: float) -> None:
        tick = int(tick)
        if tick not in self._sent:
            return
        got = self._arrived.setdefault(tick, set())
        got.add(int(uav_id))
        if len(got) == self.m:
            self._latest = wall_s - self._sent.pop(tick)
            del self._arrived[tick]

    def take(self) -> float:
        out, self._latest = self._latest, -1.0
        return out
