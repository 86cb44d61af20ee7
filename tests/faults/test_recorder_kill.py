"""Fault class 5: the recorder killed with SIGKILL mid-run (issue 14).

ct_demo's supervisor says which process died and how, starts a new recorder into the next
part file and joins the parts at the end; ``data_lost_s`` is what the killed recorder had
received but not written (its kill instant minus the last message recovered from its file,
both on the recorder's clock); the restart gap (nothing recorded while the new recorder
starts) is reported beside it. Every part, repaired, reads completely with both
``mcap-ros2-support`` and ``rosbags``.
"""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import _suite

pytestmark = [pytest.mark.integration, pytest.mark.timeout(3600)]


def _count_mcap_ros2(path: Path) -> int:
    from mcap_ros2.reader import read_ros2_messages

    return sum(1 for _ in read_ros2_messages(str(path)))


def _count_rosbags(path: Path) -> int:
    from rosbags.highlevel import AnyReader

    n = 0
    with AnyReader([path]) as reader:
        for conn, _t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n


def test_recorder_sigkill_is_survived_and_the_recording_repaired(tmp_path: Path) -> None:
    from cable_transport_tools.repair import repair

    duration = 10.0 if _suite.FULL else 5.0
    rng = np.random.default_rng(14)
    results = []
    for i in range(_suite.trials(20, 1)):
        t_kill = float(rng.uniform(1.0, duration - 2.5))
        killed: dict = {}

        def monitor(procs, sim_t: float) -> None:
            pid = procs.pid("ct_record")
            if not killed and sim_t >= t_kill and pid is not None:
                os.kill(pid, signal.SIGKILL)
                killed.update(wall_ns=time.time_ns(), sim=sim_t)

        d = tmp_path / f"t{i}"
        s, status = _suite.run_b(d, duration, monitor=monitor)
        assert killed, "the recorder was never killed"
        assert s is not None and status == "completed", status
        sup = s["supervisor"]
        assert [e["process"] for e in sup["events"]] == ["ct_record"]
        assert sup["events"][0]["how"] == "killed by SIGKILL"
        assert sup["recording_parts"][1].endswith(".part2.mcap")
        rec = sup["recording"]
        assert rec["parts"] == 2 and rec["repaired"], rec
        path = d / s["file"]
        part1 = path.with_name(path.stem + ".part1.mcap")
        fixed = repair(part1, d / "part1.repaired.mcap")
        lost = (killed["wall_ns"] - fixed.last_log_time_ns) * 1e-9
        # every file reads completely with both independent readers
        for f in (d / "part1.repaired.mcap", path):
            n_a, n_b = _count_mcap_ros2(f), _count_rosbags(f)
            assert n_a == n_b > 0, (f, n_a, n_b)
        assert _count_mcap_ros2(path) == rec["messages"]
        # the report covers the whole run: the end of the run is in the joined file
        assert s["sim_seconds"] >= duration - 0.5
        results.append(_suite.Trial(
            survived=True, max_pos_err_m=s["max_pos_err_m"], lockstep_timeouts=_suite.timeouts(s),
            data_lost_s=lost, extra={"kill_sim_s": killed["sim"], "restart_gap_s": rec["gaps_s"][0]}))
    row = _suite.add_row("recorder SIGKILL (20 random instants)" if _suite.FULL else "recorder SIGKILL",
                         results, restart_gap_s=max(r.extra["restart_gap_s"] for r in results))
    assert row.survived == row.trials
    assert row.data_lost_s is not None and row.data_lost_s <= 0.5, row
