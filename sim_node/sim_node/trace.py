"""Timing trace of sim_node's clock for a whole run (real-time pacing, issue 15).

Enabled by the environment variable ``CT_SIM_TRACE=<file.npz>`` (off by default: it costs a few
list appends per tick). Written when the node stops (runner.py). Arrays, wall times from
``time.monotonic()`` [s]:

- ``fire``: each tick timer callback (real time): wall time, tick advanced from, work [s]
  (commands applied, physics, publishing), the thread's CPU time of that work [s] (work much
  longer than its CPU time: the thread was preempted);
- ``cmd``: each valid UAV command: wall time, UAV id, its tick, sim_node's open tick;
- ``pub``: each tick published: wall time, tick;
- ``phys``: the physics' share of each advance [s].

``bench/trace_realtime.py`` runs scenario B with it and explains the missed ticks.
"""
from __future__ import annotations

import os
import time

import numpy as np

ENV = "CT_SIM_TRACE"


class Trace:
    def __init__(self, path: str) -> None:
        self.path = path
        self.fire: list[tuple[float, int, float, float]] = []
        self._cpu0 = 0.0
        self.cmd: list[tuple[float, int, int, int]] = []
        self.pub: list[tuple[float, int]] = []
        self.phys: list[float] = []

    @classmethod
    def from_env(cls) -> "Trace | None":
        path = os.environ.get(ENV, "")
        return cls(path) if path else None

    def start(self) -> None:
        """A tick's work begins (its thread CPU time is measured from here)."""
        self._cpu0 = time.thread_time()

    def fired(self, t0: float, tick: int) -> None:
        self.fire.append((t0, tick, time.monotonic() - t0, time.thread_time() - self._cpu0))

    def command(self, t: float, uav_id: int, tick: int, open_tick: int) -> None:
        self.cmd.append((t, uav_id, tick, open_tick))

    def physics(self, seconds: float) -> None:
        self.phys.append(seconds)

    def published(self, t: float, tick: int) -> None:
        self.pub.append((t, tick))

    def write(self) -> None:
        np.savez(self.path, fire=np.array(self.fire, dtype=float).reshape(-1, 4),
                 cmd=np.array(self.cmd, dtype=float).reshape(-1, 4),
                 pub=np.array(self.pub, dtype=float).reshape(-1, 2), phys=np.array(self.phys, dtype=float))
