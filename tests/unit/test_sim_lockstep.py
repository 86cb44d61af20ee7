"""Lockstep gate, command hold and real-time statistics of sim_node (pure, no ROS)."""
from __future__ import annotations

import pytest

from sim_node.lockstep import CommandTable, LockstepGate, RealtimeStats


def test_gate_completes_only_when_every_uav_sent_the_open_tick():
    gate = LockstepGate(3, timeout_s=0.5)
    gate.open(7, wall_now=10.0)
    assert not gate.arrive(0, 7)
    assert not gate.arrive(0, 7)          # a duplicate does not complete it
    assert not gate.arrive(1, 6)          # late command of the previous tick: ignored
    assert not gate.arrive(2, 8)          # early command: ignored
    assert gate.missing() == [1, 2]
    assert not gate.arrive(1, 7)
    assert gate.arrive(2, 7)
    assert gate.complete and not gate.expired(100.0)
    gate.close()
    assert not gate.arrive(0, 7)          # nothing awaited after close


def test_gate_ignores_out_of_range_ids_and_commands_before_open():
    gate = LockstepGate(2, timeout_s=0.5)
    assert not gate.arrive(0, 0)          # not opened yet
    gate.open(0, 0.0)
    assert not gate.arrive(5, 0) and not gate.arrive(-1, 0)
    assert gate.missing() == [0, 1]


def test_gate_timeout_counts_missing_commands():
    gate = LockstepGate(4, timeout_s=0.2)
    gate.open(3, wall_now=1.0)
    gate.arrive(0, 3)
    assert not gate.expired(1.1)
    assert gate.expired(1.2)
    gate.count_timeout()
    gate.close()
    assert (gate.timeouts, gate.missing_total) == (1, 3)
    gate.open(4, wall_now=2.0)            # reopening clears the arrivals
    assert gate.missing() == [0, 1, 2, 3]


def test_gate_rejects_empty_team():
    with pytest.raises(ValueError):
        LockstepGate(0, 1.0)


def _table(timeout=0.1):
    return CommandTable(['hover0', 'hover1'], lambda i: f'safe{i}', command_timeout_s=timeout)


def test_table_hovers_before_the_first_command_forever():
    table = _table()
    assert table.rows(0.0) == ['hover0', 'hover1']
    assert table.rows(1e6) == ['hover0', 'hover1']
    assert table.stale() == [] and table.commanded() == [False, False]


def test_table_holds_a_command_for_the_timeout_then_safe_default():
    table = _table(timeout=0.1)
    table.accept(1, 'cmd1', t_sim=1.0)
    assert table.rows(1.05) == ['hover0', 'cmd1']
    assert table.rows(1.1) == ['hover0', 'cmd1']            # exactly at the timeout: held
    assert table.rows(1.11) == ['hover0', 'safe1']
    assert table.stale() == [1] and table.stale_events == 1
    table.rows(1.2)
    assert table.stale_events == 1                           # counted once per transition
    table.accept(1, 'cmd1b', t_sim=1.3)                      # recovers
    assert table.rows(1.31) == ['hover0', 'cmd1b'] and table.stale() == []
    table.rows(2.0)
    assert table.stale_events == 2


def test_realtime_stats_count_overruns_and_missed_ticks():
    rt = RealtimeStats(period_s=0.01)
    for t in (0.0, 0.01, 0.02):
        rt.fired(t)
    assert rt.missed_ticks == 0
    rt.fired(0.05)                         # 2 periods skipped
    assert rt.missed_ticks == 2
    rt.work_done(0.005)
    rt.work_done(0.02)
    assert rt.overruns == 1


def test_latency_tracker_reports_the_newest_complete_tick_once():
    from sim_node.lockstep import LatencyTracker

    lt = LatencyTracker(m=2, keep=3)
    assert lt.take() == -1.0
    lt.published(0, 10.0)
    lt.published(1, 10.01)
    lt.arrived(0, 0, 10.004)
    lt.arrived(0, 0, 10.005)  # the same UAV twice does not complete the tick
    assert lt.take() == -1.0
    lt.arrived(0, 1, 10.013)  # tick 0 complete while tick 1 runs
    assert lt.take() == pytest.approx(0.013)
    assert lt.take() == -1.0  # once
    lt.arrived(7, 0, 10.02)  # never published: ignored
    for k in range(2, 6):  # only the newest 3 ticks are kept
        lt.published(k, 10.0 + 0.01 * k)
    lt.arrived(1, 0, 10.1)
    lt.arrived(1, 1, 10.1)
    assert lt.take() == -1.0  # tick 1 was forgotten
    lt.arrived(5, 1, 10.06)
    lt.arrived(5, 0, 10.07)
    assert lt.take() == pytest.approx(0.02)
