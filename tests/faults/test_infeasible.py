"""Fault class 6: infeasible demands from the pilot (issue 14).

The pilot pitches the payload far beyond the wrench-feasible tilt window, at B's pilot rate
(0.12 rad/s) and at full stick (0.35 rad/s, the teleop default). The teleop node limits the
reference's tilt (``tilt_max_rad``, 12 deg in teleop.yaml), the tension distributor reports its
status (INFEASIBLE_CLOSEST where no distribution within the bounds exists), the simulator counts
slack events, and nothing may turn non-finite. Both trials must be survived: back under 5 mm
after the pilot pitches back, within 20 mm throughout, every cable taut at the end.

Full stick used to lose 3-6 cables for good: the tilt governor simulated the stop at every grid
point near the limit, teleop_node fell behind sim time, and the controllers extrapolated its
late references past the limit (the figures are in tests/unit/test_teleop_tilt_governor.py,
which reproduces it in the core). Each trial records how far apart the references were
(``max_reference_gap_s``: one timer period, 0.02 s, when the teleop keeps up).

The short subset (``make test``) flies the full-stick trial once; ``make faults`` both, 3 each.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml

import _suite

pytestmark = [pytest.mark.integration, pytest.mark.timeout(3600)]


def _scenario(tmp: Path, amplitude: float) -> Path:
    script = (_suite.HERE / "data" / "over_tilt_session.yaml").read_text().replace("AMPLITUDE", str(amplitude))
    (tmp / "session.yaml").write_text(script)
    from cable_transport_tools.scenario import config_dir

    sc = yaml.safe_load((config_dir() / "scenarios" / "B_pilot.yaml").read_text())
    sc.update(name="F_over_tilt", duration_s=11.0, joy_script=str(tmp / "session.yaml"))
    path = tmp / "F_over_tilt.yaml"
    path.write_text(yaml.safe_dump(sc))
    return path


def _reference_figures(path: Path) -> tuple[float, float]:
    """(largest tilt of the published reference [deg], largest gap between reference stamps [s])."""
    from mcap_ros2.reader import read_ros2_messages

    worst, gap, last = 0.0, 0.0, None
    for m in read_ros2_messages(str(path), topics=["/payload/reference"]):
        q = m.ros_msg.pose.orientation
        worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (q.x * q.x + q.y * q.y))))))
        stamp = m.ros_msg.header.stamp.sec + 1e-9 * m.ros_msg.header.stamp.nanosec
        if last is not None:
            gap = max(gap, stamp - last)
        last = stamp
    return worst, gap


def _taut_at_end(path: Path, seconds: float = 1.0) -> int:
    """Fewest taut cables over the last ``seconds`` of the recording (/sim/state_true)."""
    from mcap_ros2.reader import read_ros2_messages

    rows = [(m.ros_msg.header.stamp.sec + 1e-9 * m.ros_msg.header.stamp.nanosec, sum(m.ros_msg.cable_taut))
            for m in read_ros2_messages(str(path), topics=["/sim/state_true"])]
    t_end = rows[-1][0]
    return min(n for t, n in rows if t >= t_end - seconds)


@pytest.mark.parametrize("amplitude", [0.35, 1.0])
def test_pilot_beyond_the_feasible_tilt_window(tmp_path: Path, amplitude: float) -> None:
    if not _suite.FULL and amplitude != 1.0:
        pytest.skip("the short subset flies full stick only; make faults flies both rates")
    from cable_transport.model import default_team

    m = default_team().m
    results = []
    for i in range(_suite.trials(3, 1)):
        d = tmp_path / f"t{i}"
        d.mkdir()
        s, status = _suite.run_b(d, 11.0, scenario=str(_scenario(d, amplitude)))
        assert s is not None, status
        path = d / s["file"]
        text = json.dumps(s)
        assert "NaN" not in text and "Infinity" not in text  # nothing non-finite anywhere
        tilt, gap = _reference_figures(path)
        assert tilt <= 12.1, tilt  # the teleop held the pilot at its limit (35 or 100 deg asked)
        t, e_p = _suite.errors(path)
        rec = _suite.recovery_s(t, e_p, 8.5)  # during "pitch back" (8.5 s on), then for good
        taut = _taut_at_end(path)
        results.append(_suite.Trial(
            survived=(status == "completed" and rec is not None and s["max_pos_err_m"] <= 0.02 and taut == m),
            max_pos_err_m=s["max_pos_err_m"], recovery_s=rec, lockstep_timeouts=_suite.timeouts(s),
            extra={"status": status, "max_reference_tilt_deg": tilt, "max_reference_gap_s": gap,
                   "tension_status_counts": s["tension_status_counts"], "slack_events": s["slack_events"],
                   "taut_at_end": taut, "max_rot_err_deg": s["max_rot_err_deg"]}))
    rate = 0.35 * amplitude
    row = _suite.add_row(f"pilot beyond the tilt window, {rate:.2f} rad/s", results)
    assert row.survived == row.trials, [r.extra for r in results]
