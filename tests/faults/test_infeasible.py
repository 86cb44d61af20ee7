"""Fault class 6: infeasible demands from the pilot (issue 14).

The pilot pitches the payload far beyond the wrench-feasible tilt window. The teleop node
limits the reference's tilt (``tilt_max_rad``, 12 deg in teleop.yaml), the tension
distributor reports its status (INFEASIBLE_CLOSEST where no distribution within the bounds
exists), the simulator counts slack events, and nothing may turn non-finite.

Found and not fixed (README "Faults"): at full stick (0.35 rad/s of pitch rate, the teleop
default) the team loses 3-6 cables at the tilt limit and does not recover within the run,
even with the limit at 8 deg, while the same excursion at B's pilot rate (0.12 rad/s) stays
within 1 mm. That trial runs in ``make faults`` and is reported as not survived.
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


def _max_reference_tilt_deg(path: Path) -> float:
    from mcap_ros2.reader import read_ros2_messages

    worst = 0.0
    for m in read_ros2_messages(str(path), topics=["/payload/reference"]):
        q = m.ros_msg.pose.orientation
        worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (q.x * q.x + q.y * q.y))))))
    return worst


@pytest.mark.parametrize("amplitude", [0.35, 1.0])
def test_pilot_beyond_the_feasible_tilt_window(tmp_path: Path, amplitude: float) -> None:
    if not _suite.FULL and amplitude != 0.35:
        pytest.skip("the full-stick trial (a known failure, reported) runs in make faults")
    results = []
    for i in range(_suite.trials(3, 1)):
        d = tmp_path / f"t{i}"
        d.mkdir()
        s, status = _suite.run_b(d, 11.0, scenario=str(_scenario(d, amplitude)))
        assert s is not None, status
        path = d / s["file"]
        text = json.dumps(s)
        assert "NaN" not in text and "Infinity" not in text  # nothing non-finite anywhere
        tilt = _max_reference_tilt_deg(path)
        assert tilt <= 12.1, tilt  # the teleop held the pilot at its limit (35 or 100 deg asked)
        t, e_p = _suite.errors(path)
        statuses = s["tension_status_counts"]
        rec = _suite.recovery_s(t, e_p, 8.5)  # after "pitch back"
        results.append(_suite.Trial(
            survived=status == "completed" and rec is not None and s["max_pos_err_m"] <= 0.02,
            max_pos_err_m=s["max_pos_err_m"], recovery_s=rec, lockstep_timeouts=_suite.timeouts(s),
            extra={"status": status, "max_reference_tilt_deg": tilt, "tension_status_counts": statuses,
                   "slack_events": s["slack_events"], "max_rot_err_deg": s["max_rot_err_deg"]}))
    rate = 0.35 * amplitude
    row = _suite.add_row(f"pilot beyond the tilt window, {rate:.2f} rad/s", results)
    if amplitude == 0.35:
        assert row.survived == row.trials, [r.extra for r in results]
    else:  # the known failure: still reported by the distributor and the simulator
        for r in results:
            assert r.extra["slack_events"] > 0 and int(r.extra["tension_status_counts"].get("1", 0)) > 0, r.extra
