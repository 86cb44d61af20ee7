"""The paper's two simulations, short versions, through the whole node graph.

Every node is its own process (launch-free: ``cable_transport_tools.demo.run_scenario``
starts them), each run on its own ROS_DOMAIN_ID with localhost discovery. The assertions are
computed from the recorded MCAP read back with ``mcap-ros2-support`` (the report) and, in one
test, with ``rosbags``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

# whole-graph runs: tens of seconds of simulated time at a real-time factor well below 1
pytestmark = [pytest.mark.integration, pytest.mark.timeout(1200)]

from cable_transport.model import default_team  # noqa: E402
from cable_transport_tools.demo import run_scenario  # noqa: E402
from cable_transport_tools.runlog import load_run  # noqa: E402
from cable_transport_tools.scenario import load_scenario  # noqa: E402

_DOMAIN = [int(os.environ.get("ROS_DOMAIN_ID", "30"))]


def _domain() -> int:
    """A fresh domain id per run, distinct from the session's (0..101 are valid here)."""
    _DOMAIN[0] = 1 + (_DOMAIN[0] + 37) % 100
    return _DOMAIN[0]


@pytest.fixture(scope="module")
def run_b(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    d = tmp_path_factory.mktemp("runB")
    s = run_scenario(load_scenario("B_pilot"), d, duration_s=25.0, domain_id=_domain(),
                     figures=True, quiet=True)
    return s, d / s["file"]


@pytest.fixture(scope="module")
def run_a(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    d = tmp_path_factory.mktemp("runA")
    s = run_scenario(load_scenario("A_internal_motion"), d, duration_s=20.0,
                     domain_id=_domain(), figures=False, quiet=True)
    return s, d / s["file"]


def test_b_tracks_the_pilot_within_targets(run_b: tuple[dict, Path]) -> None:
    s, path = run_b
    assert s["status"] == "completed"
    assert s["sim_seconds"] >= 24.0
    assert s["max_pos_err_m"] is not None and s["max_pos_err_m"] <= 5e-3
    assert s["max_rot_err_deg"] is not None and s["max_rot_err_deg"] <= 0.5
    # distributed tensions stay inside the bounds on every tick
    assert s["ticks_outside_bounds"] == 0
    assert s["tension_min_N"] >= s["t_min_N"] - 1e-6
    assert s["tension_max_N"] <= s["t_max_N"] + 1e-6
    assert s["slack_events"] == 0
    # lockstep: every process keeps the default scheduling policy but the teleop node (the
    # one part the lockstep does not pace; a real-time run raises sim_node too)
    assert {n: v for n, v in s["scheduling"].items() if n != "teleop_node"} == {
        n: "" for n in s["scheduling"] if n != "teleop_node"}
    if os.geteuid() == 0:
        assert s["scheduling"]["teleop_node"].startswith("nice:-5"), s["scheduling"]
    assert len(s["scheduling"]) == s["processes"] and "ct_record" in s["scheduling"]
    # the summary and the figures are written next to the recording
    assert path.with_name(path.stem + ".summary.json").is_file()
    assert (path.parent / "latest.summary.json").is_file()
    for f in s["figures"]:
        assert (path.parent / f).stat().st_size > 10_000


def test_b_every_tick_has_every_command(run_b: tuple[dict, Path]) -> None:
    _, path = run_b
    run = load_run(path)
    m = default_team().m
    st = run.state_true
    assert st is not None and len(st.tick) > 100
    # ticks are consecutive and each one was closed by a fresh command from every UAV
    # (lockstep), as the simulator reports on /sim/applied_commands
    assert np.all(np.diff(st.tick) == 1)
    # A tick not closed by all m fresh commands must be one the simulator advanced on its
    # lockstep timeout (and counted). sim_node starts once the controllers publish, and the
    # distributor warms its solver up before it does: a fresh clone used to compile it inside
    # the first tick (12 timeouts of 0.5 s in one CI run).
    incomplete = sum(1 for k in st.tick[:-1] if run.fresh_commands.get(int(k), 0) != m)
    timeouts = int(run.sim_diagnostics.get("lockstep_timeouts", "0"))
    assert incomplete <= timeouts + 1, (incomplete, timeouts)
    assert timeouts <= 3
    assert len(run.latency_s) >= len(st.tick) - 1
    # each UAV got an anchor reference for (almost) every tick
    for i in range(m):
        assert len(run.anchor_ref[i]) >= len(st.tick) - 3


def test_a_internal_motion_moves_uavs_not_payload(run_a: tuple[dict, Path]) -> None:
    s, path = run_a
    assert s["status"] == "completed"
    assert s["max_anchor_err_m"] is not None and s["max_anchor_err_m"] <= 5e-3
    assert s["payload_drift_m"] is not None and s["payload_drift_m"] <= 5e-3
    run = load_run(path)
    st = run.state_true
    team = default_team()
    # each UAV moves on an arc centred on its attachment point: |a_i - B_i| = rho_i while
    # the cable direction turns by a visible angle
    from cable_transport.geometry import quat_to_rot

    turned = []
    for i in range(team.m):
        B = np.array([st.p_W[k] + quat_to_rot(st.q_WL[k]) @ team.payload.attachments_L[i]
                      for k in range(len(st.t))])
        d = np.linalg.norm(st.a_W[:, i] - B, axis=1)
        assert np.max(np.abs(d - team.cable_lengths[i])) < 1e-4
        n0 = (st.a_W[0, i] - B[0]) / d[0]
        ang = np.degrees(np.arccos(np.clip((st.a_W[:, i] - B) @ n0 / d, -1, 1)))
        turned.append(ang.max())
    assert min(turned) > 5.0, f"cables turned by only {turned} deg"


def test_run_is_readable_with_rosbags(run_b: tuple[dict, Path]) -> None:
    from rosbags.highlevel import AnyReader

    _, path = run_b
    with AnyReader([path]) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert {"/sim/state_true", "/tensions", "/payload/reference", "/anchor_references",
                "/sim/applied_commands"} <= set(topics)
        assert "/uav0/command" not in topics  # recorded through /sim/applied_commands
        n = 0
        for conn, _, raw in reader.messages(connections=[topics["/sim/state_true"]]):
            msg = reader.deserialize(raw, conn.msgtype)
            assert len(msg.uavs) == default_team().m
            assert all(t > 0.0 for t in msg.cable_tension)
            n += 1
        assert n > 100
        assert all(re.match(r"^/", t) for t in topics)


def test_composed_controllers_run_the_same_graph(tmp_path: Path) -> None:
    s = run_scenario(load_scenario("B_pilot"), tmp_path, duration_s=8.0, composed=True,
                     domain_id=_domain(), figures=False, quiet=True)
    assert s["status"] == "completed"
    assert s["processes"] < 8
    assert s["ticks_outside_bounds"] == 0
    assert s["max_pos_err_m"] <= 5e-3


def test_run_duration_is_checked_and_taken_as_float(tmp_path: Path) -> None:
    """An integer duration reaches sim_node as a double (it refused an int and crashed the
    run); a non-positive one is a configuration error naming the field, before any process."""
    from cable_transport.errors import ConfigError
    from cable_transport_tools.scenario import node_commands

    sc = load_scenario("B_pilot")
    sim = dict(node_commands(sc, duration_s=3))["sim_node"]
    assert any(a == "duration_s:=3.0" for a in sim), sim
    for bad in (0, -1.0, float("nan")):
        with pytest.raises(ConfigError, match="duration_s"):
            run_scenario(sc, tmp_path, duration_s=bad)
    assert not any(tmp_path.iterdir())


def test_open_loop_regression_reproduces_the_run_and_sees_a_changed_gain(
        run_b: tuple[dict, Path], tmp_path: Path) -> None:
    """Issue 13: the recorded /sim/state (and references) replayed into fresh controllers give
    the commands the simulator applied, tick by tick (measured: identical, 0 N / 0 deg); a
    UAV gain changed by 4 % shows up."""
    from cable_transport_tools.regress import regress

    _, path = run_b
    same = regress(path, duration_s=2.0, log_dir=tmp_path / "same")
    assert same.ok, same.describe()
    assert same.ticks >= 200 and same.compared >= 8 * 195 and same.missing == 0
    assert same.max_thrust_N <= 1e-6 and same.max_attitude_deg <= 1e-6, same.describe()
    assert same.references_as_recorded and same.reference_mismatch == 0, same.describe()
    changed = regress(path, duration_s=1.0, overrides={"k2": "[150.0, 150.0, 150.0]"},
                      log_dir=tmp_path / "changed")
    assert not changed.ok and changed.over_tolerance > 0.9 * changed.compared, changed.describe()
    assert changed.max_thrust_N > 1e-2


def _first_reference_logged_before_the_state_it_missed(src: Path, dst: Path) -> int:
    """A copy of ``src`` in which the recorder got the first /payload/reference before the
    state preceding the first tick that followed it (as in the CI run that failed: 0.29 N at
    tick 2), the controllers still after. Returns that state's tick."""
    from cable_transport_msgs.msg import SystemState, TaskSpaceCommand
    from cable_transport_ros.cdr import codec_for
    from mcap.reader import make_reader

    with open(src, "rb") as f:
        reader = make_reader(f)
        records = list(reader.iter_messages(log_time_order=True))
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    cmd_dec, state_dec = codec_for(TaskSpaceCommand).decode, codec_for(SystemState).decode
    first_following = min(int(cmd_dec(m.data).tick) for _, c, m in records
                          if c.topic == "/task_space/command" and cmd_dec(m.data).reference_stamp.nanosec
                          + cmd_dec(m.data).reference_stamp.sec > 0)
    missed = first_following - 1
    state_time = next(m.log_time for _, c, m in records
                      if c.topic == "/sim/state" and int(state_dec(m.data).tick) == missed)
    first_ref = next(m for _, c, m in records if c.topic == "/payload/reference")
    assert first_ref.log_time > state_time
    _copy_recording(records, metadata, dst, lambda _c, m: state_time - 1 if m is first_ref else m.log_time)
    return missed


def _copy_recording(records: list, metadata: list, dst: Path, log_time: Any) -> None:
    """Write ``records`` ((schema, channel, message) in log order) and ``metadata`` to
    ``dst``, each message at ``log_time(channel, message)`` (None: left out)."""
    from mcap.writer import Writer

    with open(dst, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, msg in records:
            t = log_time(channel, msg)
            if t is None:
                continue
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], dict(channel.metadata))
            w.add_message(channels[channel.id], t, msg.data, msg.publish_time, msg.sequence)
        for name, data in metadata:
            w.add_metadata(name, data)
        w.finish()


def test_report_measures_against_the_followed_reference_through_a_recording_gap(
        run_b: tuple[dict, Path], tmp_path: Path) -> None:
    """Issue 14: after a teleop restart the recorder got none of the new node's references
    for 4 s while the controllers did, and the report, holding the last recorded one, read
    222 mm. The task-space command names the reference it followed: the report uses exactly
    that one, and where the recorder lacks it rebuilds it from the controller's pose error,
    saying how many ticks. 1.5 s of references cut from the recording change nothing."""
    from mcap.reader import make_reader

    from cable_transport_tools.report import summarize, tracking_errors
    from cable_transport_tools.runlog import load_run

    _, path = run_b
    with open(path, "rb") as f:
        reader = make_reader(f)
        records = list(reader.iter_messages(log_time_order=True))
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    # a gap of 75 references (1.5 s of the pilot's motion at 50 Hz) a third into the run, by
    # count: a log-time window holds fewer of them the slower the machine runs the lockstep
    refs = [m.log_time for _, c, m in records if c.topic == "/payload/reference"]
    first = len(refs) // 3
    cut = (refs[first], refs[first + 75])   # [ns]
    gap = tmp_path / "gap.mcap"
    _copy_recording(records, metadata, gap, lambda c, m: None if c.topic == "/payload/reference"
                    and cut[0] <= m.log_time < cut[1] else m.log_time)
    whole, cut_run = load_run(path), load_run(gap)
    assert len(cut_run.ref_t) < len(whole.ref_t) - 50
    t, e_whole, r_whole, ok = tracking_errors(whole)
    t2, e_gap, r_gap, ok2 = tracking_errors(cut_run)
    assert np.array_equal(t, t2) and np.array_equal(ok, ok2)
    np.testing.assert_allclose(e_gap[ok], e_whole[ok], atol=1e-9)
    np.testing.assert_allclose(r_gap[ok], r_whole[ok], atol=1e-6)
    s = summarize(cut_run)
    assert s["reference_unrecorded_ticks"] > 100 and summarize(whole)["reference_unrecorded_ticks"] == 0


def test_regression_feeds_each_controller_the_references_it_followed(
        run_b: tuple[dict, Path], tmp_path: Path) -> None:
    """CI failed test above once: its recorder got the first reference before state 2, the
    controllers after; fed in the recorder's order, the replayed controllers followed it one
    tick early (0.29 N, 0.2 deg at tick 2). The commands now say which reference they followed
    and the replay feeds exactly those: the same recording with the first reference logged
    early is reproduced."""
    from cable_transport_tools.regress import regress

    _, path = run_b
    moved = tmp_path / "moved.mcap"
    missed = _first_reference_logged_before_the_state_it_missed(path, moved)
    assert missed >= 0
    rep = regress(moved, duration_s=0.5, log_dir=tmp_path / "moved")
    assert rep.ok and rep.reference_mismatch == 0 and rep.reference_not_recorded == 0, rep.describe()
    assert rep.max_thrust_N <= 1e-6 and rep.max_attitude_deg <= 1e-6, rep.describe()
