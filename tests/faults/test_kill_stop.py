"""Fault classes 3 and 4: a node SIGKILLed mid-run and restarted by ct_demo's supervisor, and a
node SIGSTOPped for 0.2 s, 1 s or 5 s and then continued (issue 14).

Per trial: peak payload error (against the reference as the controllers hold it: a stale one
brakes to rest, _suite.errors), slack events, recovery time (from the restart / the SIGCONT until the error
stays under 5 mm), lockstep timeouts (in lockstep a tick without all commands advances after
lockstep_timeout_s = 0.5 s of wall time with the held, then the safe commands: a dead or
stopped node costs about one timeout per 0.5 s, by design), whether every tick after the
recovery was closed by a fresh command from every UAV (the node rejoined the lockstep), what
the simulator's diagnostics said (stale UAVs), and for a UAV controller the thrust step its
restart caused.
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

KILLED = ["task_space_controller", "tension_distributor", "anchor_reference", "uav_controller_3",
          "teleop_node"]
UAV = 3


def _thrust(path: Path, uav: int) -> tuple[np.ndarray, np.ndarray]:
    from mcap_ros2.reader import read_ros2_messages

    t, f = [], []
    for m in read_ros2_messages(str(path), topics=["/sim/applied_commands"]):
        msg = m.ros_msg
        t.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        f.append(msg.commands[uav].thrust)
    order = np.argsort(t)
    return np.array(t)[order], np.array(f)[order]


def _fault_trial(runs: Path, node: str, action: str, at_s: float, hold_s: float,
                 duration: float) -> _suite.Trial:
    info: dict = {}

    def monitor(procs, sim_t: float) -> None:  # noqa: ANN001
        pid = procs.pid(node)
        if info or sim_t < at_s or pid is None:
            return
        info["sim_s"] = sim_t
        if action == "kill":
            os.killpg(pid, signal.SIGKILL)
        else:
            os.killpg(pid, signal.SIGSTOP)
            time.sleep(hold_s)
            os.killpg(pid, signal.SIGCONT)

    s, status = _suite.run_b(runs, duration, monitor=monitor)
    assert info, f"{node} was never {action}ed"
    assert s is not None, status
    path = runs / s["file"]
    t, e_p = _suite.errors(path)
    events = s["supervisor"]["events"]
    # the fault ends when the restarted node is back (its first fresh tick) or at SIGCONT
    from cable_transport_tools.runlog import load_run

    run = load_run(path)
    m = 8
    ticks = sorted(run.fresh_commands)
    k_fault = int(round(info["sim_s"] * 100))
    gap = [k for k in ticks if k >= k_fault and run.fresh_commands[k] < m]
    k_back = next((k for k in ticks if k > (gap[-1] if gap else k_fault) and run.fresh_commands[k] == m), None)
    t_back = (k_back or k_fault) / 100.0
    rejoined = k_back is not None and all(run.fresh_commands[k] == m for k in ticks if k >= k_back)
    extra = {"status": status, "fault_sim_s": info["sim_s"], "events": events,
             "ticks_without_all_commands": len(gap), "rejoined_lockstep": rejoined,
             "back_at_sim_s": t_back, "stale_events": s.get("sim_diagnostics", {}).get("stale_events")}
    if node.startswith("uav_controller"):
        tt, f = _thrust(path, UAV)
        steps = np.abs(np.diff(f))
        before = steps[(tt[1:] > 1.0) & (tt[1:] < info["sim_s"])]
        after = steps[(tt[1:] >= t_back - 0.02) & (tt[1:] <= t_back + 0.5)]
        extra["thrust_step_N"] = float(after.max()) if after.size else None
        extra["thrust_step_before_N"] = float(before.max()) if before.size else None
    extra["report_max_pos_err_m"] = s["max_pos_err_m"]  # against the newest reference extrapolated for ever
    extra["slack_events"] = s.get("sim_slack_events")
    # ticks whose followed reference the recorder lacks (a restarted publisher matched late)
    extra["reference_unrecorded_ticks"] = s.get("reference_unrecorded_ticks")
    err = _suite.max_error(t, e_p)
    ok = status == "completed" and rejoined and err is not None
    rec = _suite.recovery_s(t, e_p, t_back)
    return _suite.Trial(survived=ok and rec is not None, max_pos_err_m=err,
                        recovery_s=rec, lockstep_timeouts=_suite.timeouts(s), extra=extra)


@pytest.mark.parametrize("node", KILLED)
def test_sigkill_and_restart(tmp_path: Path, node: str) -> None:
    if not _suite.FULL and node != f"uav_controller_{UAV}":
        pytest.skip("make faults (CT_FAULTS=full) kills every node type")
    duration = 8.0 if _suite.FULL else 5.0
    results = [_fault_trial(tmp_path / f"t{i}", node, "kill", 2.0 + 0.37 * i, 0.0, duration)
               for i in range(_suite.trials(5, 1))]
    row = _suite.add_row(f"SIGKILL + restart: {node}", results)
    for r in results:
        assert [e["process"] for e in r.extra["events"]] == [node], r.extra
        assert r.extra["events"][0]["how"] == "killed by SIGKILL"
        assert r.extra["events"][0]["action"] == "restarted"
        assert r.extra["rejoined_lockstep"], r.extra
    if node.startswith("uav_controller"):
        for r in results:
            # no step in thrust: the restarted controller's first commands change the thrust
            # no more than the controller itself does from tick to tick while tracking
            step, normal = r.extra["thrust_step_N"], r.extra["thrust_step_before_N"]
            assert step is not None and normal is not None and step <= max(3.0 * normal, 0.5), r.extra
    assert row.survived == row.trials, [r.extra for r in results]
    assert row.max_pos_err_m <= 0.05


@pytest.mark.parametrize("hold_s", [0.2, 1.0, 5.0])
@pytest.mark.parametrize("node", [f"uav_controller_{UAV}", "task_space_controller"])
def test_sigstop_then_sigcont(tmp_path: Path, node: str, hold_s: float) -> None:
    if not _suite.FULL and (hold_s != 1.0 or node != f"uav_controller_{UAV}"):
        pytest.skip("make faults (CT_FAULTS=full) runs every node and duration")
    duration = 8.0 if _suite.FULL else 5.0
    results = [_fault_trial(tmp_path / f"t{i}", node, "stop", 2.0 + 0.37 * i, hold_s, duration)
               for i in range(_suite.trials(5, 1))]
    row = _suite.add_row(f"SIGSTOP {hold_s:g} s: {node}", results)
    for r in results:
        assert not r.extra["events"], r.extra  # stopped, not dead: nothing restarted
        assert r.extra["rejoined_lockstep"], r.extra
        # one timeout per lockstep_timeout_s (0.5 s) of the stop, at most (+1 for the edges)
        assert r.lockstep_timeouts <= int(hold_s / 0.5) + 1, r.extra
    assert row.survived == row.trials, [r.extra for r in results]
    assert row.max_pos_err_m <= 0.05
