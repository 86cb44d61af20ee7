"""The run supervisor's pure parts: exit descriptions and joining recorder parts (a part cut
short included) into one file that both independent readers read completely."""
from __future__ import annotations

import signal
from pathlib import Path

from cable_transport_tools.repair import join
from cable_transport_tools.supervise import describe_exit, finish_recording, part_path


def _write(path: Path, t0_ns: int, n: int, cut: int = 0) -> None:
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("std_msgs/msg/String", "string data")
        for k in range(n):
            w.write_message(topic="/chatter", schema=schema, message={"data": f"m{k}"},
                            log_time=t0_ns + k * 10_000_000, publish_time=t0_ns + k * 10_000_000)
        w.finish()
    if cut:
        data = path.read_bytes()
        path.write_bytes(data[:-cut])


def test_describe_exit():
    assert describe_exit(-signal.SIGKILL) == "killed by SIGKILL"
    assert describe_exit(-signal.SIGSEGV) == "killed by SIGSEGV"
    assert describe_exit(1) == "exited with 1"


def test_join_and_finish_recording(tmp_path: Path):
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader

    run = tmp_path / "run.mcap"
    _write(run, 1_000_000_000, 50, cut=200)        # the killed recorder's file: no footer
    part2 = part_path(run, 2)
    assert part2.name == "run.part2.mcap"
    _write(part2, 3_000_000_000, 30)
    out = finish_recording(run, [run, part2], say=lambda _t: None)
    assert out["parts"] == 2 and out["repaired"] == ["run.mcap"]
    assert (tmp_path / "run.part1.mcap").is_file()
    msgs = [m.ros_msg.data for m in read_ros2_messages(str(run))]
    assert msgs[-30:] == [f"m{k}" for k in range(30)] and 0 < len(msgs) - 30 <= 50
    assert out["messages"] == len(msgs)
    # the gap between the parts [s, log time]
    assert 1.5 <= out["gaps_s"][0] <= 2.0
    with AnyReader([run]) as reader:
        assert sum(1 for _ in reader.messages()) == len(msgs)
        assert len(reader.connections) == 1  # one channel for the topic of both parts


def test_join_refuses_its_own_input(tmp_path: Path):
    a = tmp_path / "a.mcap"
    _write(a, 0, 3)
    try:
        join([a], a)
    except ValueError as exc:
        assert "differ" in str(exc)
    else:
        raise AssertionError("join wrote over its input")


def _dying(tmp_path: Path):
    import sys

    from cable_transport_tools.procs import NodeProcesses

    procs = NodeProcesses({"PATH": "/usr/bin:/bin"}, tmp_path / "logs")
    argv = [sys.executable, "-c", "import os, signal; print('bye', flush=True); os.kill(os.getpid(), signal.SIGKILL)"]
    return procs, argv


def _poll_until(sup, procs, predicate, timeout=20.0):
    import time

    end = time.monotonic() + timeout
    out = None
    while time.monotonic() < end:
        out = sup.poll(1.5)
        if predicate(out):
            return out
        time.sleep(0.05)
    return out


def test_supervisor_restarts_then_gives_up(tmp_path: Path):
    from cable_transport_tools.supervise import Supervisor

    procs, argv = _dying(tmp_path)
    said: list[str] = []
    with procs:
        procs.start("task_space_controller", argv)
        sup = Supervisor(procs, {"task_space_controller": argv}, tmp_path / "run.mcap", lambda p: argv,
                         "restart", max_restarts=2, say=said.append)
        out = _poll_until(sup, procs, lambda o: o is not None)
    assert out == "stopped: task_space_controller killed by SIGKILL (restarted 2 times already)"
    assert sup.restarts == {"task_space_controller": 2}
    assert [e["action"] for e in sup.events] == ["restarted", "restarted", "stop"]
    assert said[0].startswith("ct_demo: task_space_controller killed by SIGKILL at sim 1.50 s")
    assert "bye" in said[0]  # its last log lines
    log = (tmp_path / "logs" / "task_space_controller.log").read_text()
    assert log.count("restarted by the supervisor") == 2


def test_supervisor_stop_policy_and_normal_exits(tmp_path: Path):
    import sys

    from cable_transport_tools.supervise import Supervisor

    procs, argv = _dying(tmp_path)
    with procs:
        procs.start("joy_player", [sys.executable, "-c", "pass"])  # exit 0: nothing to do
        procs.start("ct_record", argv)
        sup = Supervisor(procs, {}, tmp_path / "run.mcap", lambda p: argv, "stop", say=lambda _t: None)
        out = _poll_until(sup, procs, lambda o: o is not None)
    assert out == "stopped: ct_record killed by SIGKILL"
    assert [e["process"] for e in sup.events] == ["ct_record"] and not sup.restarts


def test_supervisor_does_not_restart_a_configuration_error(tmp_path: Path):
    import sys

    from cable_transport_tools.procs import NodeProcesses
    from cable_transport_tools.supervise import Supervisor

    procs = NodeProcesses({"PATH": "/usr/bin:/bin"}, tmp_path / "logs")
    argv = [sys.executable, "-c", "import sys; print('joy_player: configuration error: rate_hz'); sys.exit(2)"]
    with procs:
        procs.start("joy_player", argv)
        sup = Supervisor(procs, {"joy_player": argv}, tmp_path / "run.mcap", lambda p: argv, "restart",
                         say=lambda _t: None)
        out = _poll_until(sup, procs, lambda o: o is not None)
    assert out == "stopped: joy_player exited with 2 (a configuration error: see its last lines)"
    assert not sup.restarts
