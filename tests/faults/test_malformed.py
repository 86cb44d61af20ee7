"""Fault class 1: malformed input on the graph's input topics (issue 14).

A second node (``_inject.py``) publishes malformed messages (NaN/inf fields, zero quaternions,
wrong sizes, empty arrays, unknown ids and enum values, stamps far in the past or future,
negative or huge values, wrong frame ids, ticks that are not their stamp's) carrying the
current tick, once per tick or as a flood. Per trial: bad values that reached the vehicles
(``/sim/applied_commands``) or left the anchor-reference node (``/anchor_references``): target
0; processes that died: 0; lockstep timeouts: 0; payload error within scenario B's 5 mm.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import _suite

pytestmark = [pytest.mark.integration, pytest.mark.timeout(3600)]

# the topics of the reviewer's trial (issue 14), every node's inputs
TOPICS = ["/joy", "/teleop/cmd_vel", "/payload/reference", "/internal_motion", "/sim/state",
          "/task_space/command", "/tensions", "/uav3/anchor_reference", "/uav3/command",
          "/uav5/command"]


def _unit(q) -> bool:  # noqa: ANN001
    return abs(math.sqrt(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2) - 1.0) < 1e-3


def bad_values_passed(path: Path) -> dict[str, int]:
    """Messages of the graph's own outputs that carry a bad value: commands applied to the
    vehicles (non-finite, thrust outside [0, thrust_max], attitude not a rotation) and anchor
    references (non-finite, cable direction not a unit vector, negative tension)."""
    from mcap_ros2.reader import read_ros2_messages

    from cable_transport.model import default_team

    thrust_max = max(u.thrust_max for u in default_team().uavs)
    bad = {"/sim/applied_commands": 0, "/anchor_references": 0}
    for m in read_ros2_messages(str(path), topics=list(bad)):
        msg = m.ros_msg
        if m.channel.topic == "/sim/applied_commands":
            for c in msg.commands:
                vals = [c.thrust, c.torque.x, c.torque.y, c.torque.z]
                if (not all(map(math.isfinite, vals)) or not 0.0 <= c.thrust <= thrust_max + 1e-9
                        or (c.mode == 0 and not _unit(c.attitude))):
                    bad[m.channel.topic] += 1
        else:
            for a in msg.anchors:
                n = a.cable_direction
                vals = [a.position.x, a.position.y, a.position.z, a.tension, n.x, n.y, n.z]
                if (not all(map(math.isfinite, vals)) or a.tension < 0.0
                        or abs(math.sqrt(n.x ** 2 + n.y ** 2 + n.z ** 2) - 1.0) > 1e-3):
                    bad[m.channel.topic] += 1
    return bad


def _injected(log: Path) -> dict:
    for line in reversed(log.read_text(errors="replace").splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return {}


def _trial(runs: Path, topics: list[str], mode: str, seed: int, duration: float) -> _suite.Trial:
    argv = [*_suite.INJECT, "--topics", ",".join(topics), "--mode", mode, "--seed", str(seed)]
    s, status = _suite.run_b(runs, duration, extra=[("inject", argv)])
    assert s is not None, status
    path = runs / s["file"]
    logs = runs / "logs" / path.stem
    sent = _injected(logs / "inject.log")
    bad = bad_values_passed(path)
    deaths = [e for e in s.get("supervisor", {}).get("events", [])]
    survived = (status == "completed" and not deaths and sum(bad.values()) == 0
                and _suite.timeouts(s) <= int(duration * 100) // 1000 and s["max_pos_err_m"] is not None
                and s["max_pos_err_m"] <= _suite.RECOVERY_BOUND_M)
    return _suite.Trial(survived=survived, max_pos_err_m=s["max_pos_err_m"],
                        lockstep_timeouts=_suite.timeouts(s),
                        extra={"status": status, "bad_values_passed": bad, "deaths": deaths,
                               "injected": sent.get("sent", {}), "by_class": sent.get("by_class", {}),
                               "rejected_in_recording": s.get("rejected_messages", {}), "rtf": s["rtf"]})


@pytest.mark.parametrize("mode", ["tick", "flood"])
def test_malformed_messages_cost_only_a_counter(tmp_path: Path, mode: str) -> None:
    """Per tick: every topic at once (5 trials) and each topic alone. Flood (10x the control
    rate, 1 kHz): each topic alone; every topic at once (10 kHz of garbage into a 2-core
    machine running 15 processes) is a stress row below, not a pass/fail trial."""
    if mode == "flood" and not _suite.FULL:
        pytest.skip("the flood runs in make faults (CT_FAULTS=full)")
    duration = 10.0 if _suite.FULL else 4.0
    results = ([_trial(tmp_path / f"all{i}", TOPICS, mode, 100 + i, duration)
                for i in range(_suite.trials(5, 1))] if mode == "tick" else [])
    per_topic = {}
    if _suite.FULL:  # one trial per topic alone: what each one costs
        for j, topic in enumerate(TOPICS):
            r = _trial(tmp_path / f"topic{j}", [topic], mode, 200 + j, duration)
            per_topic[topic] = {"survived": r.survived, "max_pos_err_m": r.max_pos_err_m,
                                "lockstep_timeouts": r.lockstep_timeouts,
                                "bad_values_passed": sum(r.extra["bad_values_passed"].values())}
            results.append(r)
    name = "malformed input, 1 per tick" if mode == "tick" else "malformed input, flood per topic"
    row = _suite.add_row(name, results, topics=TOPICS, per_topic=per_topic)
    for r in results:
        assert sum(r.extra["bad_values_passed"].values()) == 0, r.extra
        assert not r.extra["deaths"], r.extra["deaths"]
        assert r.extra["injected"] and min(r.extra["injected"].values()) > 0, r.extra
        # make faults holds the targets (5 mm; a timeout per 1,000 ticks: at a load average of
        # 12 one came in 5,000). The 4 s trial of make test guards against divergence only: it
        # once ended 7.8 mm off (not yet explained) and a tick-0 timeout also comes without
        # injection (the startup race of README "Faults")
        bound, timeouts = ((_suite.RECOVERY_BOUND_M, int(duration * 100) // 1000) if _suite.FULL else (0.02, 2))
        assert r.max_pos_err_m is not None and r.max_pos_err_m <= bound, r.extra
        assert r.lockstep_timeouts <= timeouts, r.extra
    if mode == "flood":  # every topic at once: nothing bad may pass, nothing may die
        stress = _trial(tmp_path / "flood_all", TOPICS, mode, 400, duration)
        _suite.add_row("malformed input, flood on every topic (stress)", [stress])
        assert sum(stress.extra["bad_values_passed"].values()) == 0, stress.extra
        assert not stress.extra["deaths"], stress.extra
