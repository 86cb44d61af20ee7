"""Fault class 2: a second, well-formed publisher on a command topic (issue 14).

The graph cannot authenticate it (the FastDDS wheels on PyPI have no DDS Security), so the
receiving nodes detect it: more than one publisher on a topic that must have one is a
diagnostics ERROR and counts in ``extra_publishers`` (sim_node for /uavN/command, the
controllers for /payload/reference, /sim/state, ...). README "Security" says how a real
deployment closes this. The payload error of the trial is reported: a well-formed impostor
is obeyed whenever its message is the newest, which is why detection matters.
"""
from __future__ import annotations

from pathlib import Path

import pytest

import _suite

pytestmark = [pytest.mark.integration, pytest.mark.timeout(3600)]


def _diagnostics(path: Path) -> dict[str, list[tuple[int, str, dict]]]:
    """Every diagnostics topic: [(level, message, {key: value})] in log order."""
    from mcap_ros2.reader import read_ros2_messages

    out: dict[str, list] = {}
    for m in read_ros2_messages(str(path)):
        if m.channel.topic.endswith("diagnostics") and m.channel.topic != "/recorder/diagnostics":
            for st in m.ros_msg.status:
                out.setdefault(m.channel.topic, []).append(
                    (int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level),
                     st.message, {kv.key: kv.value for kv in st.values}))
    return out


@pytest.mark.parametrize("topic, watcher", [("/uav3/command", "/sim/diagnostics"),
                                            ("/payload/reference", "/task_space_controller/diagnostics")])
def test_second_publisher_is_an_error_in_the_diagnostics(tmp_path: Path, topic: str, watcher: str) -> None:
    if not _suite.FULL and topic != "/uav3/command":
        pytest.skip("make faults (CT_FAULTS=full) runs every topic")
    results = []
    for i in range(_suite.trials(3, 1)):
        argv = [*_suite.INJECT, "--topics", topic, "--kinds", "valid", "--seed", str(300 + i)]
        d = tmp_path / f"t{i}"
        s, status = _suite.run_b(d, 5.0, extra=[("impostor", argv)])
        assert s is not None, status
        diags = _diagnostics(d / s["file"])
        assert watcher in diags, sorted(diags)
        errors = [(lv, msg, kv) for lv, msg, kv in diags[watcher] if lv == 2]
        detected = bool(errors) and topic in errors[-1][1] and int(errors[-1][2]["extra_publishers"]) > 0
        results.append(_suite.Trial(survived=detected and status == "completed",
                                    max_pos_err_m=s["max_pos_err_m"], lockstep_timeouts=_suite.timeouts(s),
                                    extra={"status": status, "detected": detected,
                                           "message": errors[-1][1] if errors else None,
                                           "report_notes": s.get("notes", [])}))
        if not topic.endswith("/command"):  # recorded (per-UAV commands are not): the report says it too
            assert any(topic in n and "2 publishers" in n for n in s.get("notes", [])), s.get("notes")
    row = _suite.add_row(f"second publisher on {topic} (detected)", results)
    assert row.survived == row.trials, [r.extra for r in results]
