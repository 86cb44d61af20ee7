"""ct_record as a process against a publisher process (real FastDDS, private domain).

Files are read back with two independent decoders: mcap-ros2-support (through
cable_transport_tools.mcap_io) and rosbags (AnyReader on the bare .mcap, types from the
embedded schemas).
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import pytest
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _pub_recording import (BEST_EFFORT_TOPIC, LATCHED_TOPIC, RELIABLE_TOPICS,  # noqa: E402
                            tension_values)
from _smoke_common import N_GROUND, N_UAVS  # noqa: E402

from cable_transport_tools import mcap_io  # noqa: E402
from cable_transport_tools.repair import repair  # noqa: E402

pytestmark = pytest.mark.integration

PUB = [sys.executable, str(HERE / '_pub_recording.py')]
PUB_NODE = '/rec_test_pub'
RECORD = [sys.executable, '-m', 'cable_transport_tools.recorder']
REPAIR = [sys.executable, '-m', 'cable_transport_tools.repair']


def poll_until(predicate: Callable[[], bool], timeout: float, what: str,
               describe: Callable[[], str] = lambda: '') -> None:
    """Poll a condition on files/process output (no ROS in this process)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout} s waiting for {what}\n{describe()}')
        time.sleep(0.05)


def recorded_so_far(path: Path, probe: Path) -> dict[str, int]:
    """Messages per topic already flushed into a file still being written."""
    if not path.exists() or path.stat().st_size < 16:
        return {}
    try:
        return repair(path, probe).messages
    except ValueError:
        return {}


def read_rosbags(path: Path) -> dict[str, list[tuple[int, object]]]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([path]) as reader:
        for conn, log_time, raw in reader.messages():
            out.setdefault(conn.topic, []).append((log_time, reader.deserialize(raw, conn.msgtype)))
    return out


def test_clean_stop_records_everything_readable_by_two_decoders(ros_process, tmp_path) -> None:
    out = tmp_path / 'run.mcap'
    count = 300
    meta_file = tmp_path / 'scenario.yaml'
    scenario = {'scenario': {'name': 'hover_8uav', 'duration_s': 3.0, 'wind': [0.5, 0.0, 0.0]},
                'parameters': {'task_space_controller': {'K1': [4.0] * 6},
                               'tension_distributor': {'solver': 'fast', 't_min': 0.5}},
                'operator': 'ci'}
    meta_file.write_text(yaml.safe_dump(scenario))
    meta_json = json.dumps({'notes': {'text': 'clean stop "quoted"', 'seed': 7}})

    pub = ros_process(PUB + ['--count', str(count), '--rate', '100', '--wait-subscribers'])
    rec = ros_process(RECORD + ['-o', str(out), '--metadata-file', str(meta_file),
                                '--metadata-json', meta_json])
    both = lambda: pub.describe() + '\n' + rec.describe()  # noqa: E731
    poll_until(lambda: 'done' in pub.stdout(), 60, 'the publisher to finish', both)
    probe = tmp_path / 'probe.mcap'
    poll_until(lambda: all(recorded_so_far(out, probe).get(t, 0) >= count
                           for t in RELIABLE_TOPICS), 10, 'the recorder to write everything', both)
    assert rec.stop(grace=10) == 0, rec.describe()

    # --- mcap-ros2-support
    summary = mcap_io.summarize(out)
    for topic in RELIABLE_TOPICS:
        assert summary[topic].message_count == count, (topic, summary[topic])  # no loss
    assert summary['/rec/state'].type_name == 'cable_transport_msgs/msg/SystemState'
    assert summary[LATCHED_TOPIC].message_count == 1  # published before the recorder existed
    assert 0.9 * count <= summary[BEST_EFFORT_TOPIC].message_count <= count

    states = [m for _, _, m in mcap_io.read_messages(out, '/rec/state')]
    assert [s.tick for s in states] == list(range(count))
    s = states[-1]
    assert len(s.uavs) == N_UAVS and len(s.ground) == N_GROUND
    assert s.uavs[7].accel.angular.y == 1e300 / 8
    assert s.payload.pose.position.x == 100 + 1.0 / 3.0
    assert list(s.cable_taut) == [i % 3 != 0 for i in range(N_UAVS)]
    assert s.header.frame_id == 'world' and s.source == 1
    tensions = list(mcap_io.read_messages(out, '/rec/tensions'))
    assert [list(m.tension) for _, _, m in tensions] == [tension_values(k) for k in range(count)]
    assert tensions[10][2].solver == 'clarabel'
    log_times = [t for _, t, _ in tensions]
    assert log_times == sorted(log_times)
    assert 2.0 < (log_times[-1] - log_times[0]) * 1e-9 < 6.0  # ~3 s at 100 Hz, receive times
    chatter = [m.data for _, _, m in mcap_io.read_messages(out, '/rec/chatter')]
    assert chatter == [str(k) for k in range(count)]
    (_, _, latched), = mcap_io.read_messages(out, LATCHED_TOPIC)
    assert latched.mode == 1 and latched.alpha == 0.25

    # --- rosbags, independent decoder, types only from the embedded schemas
    rb = read_rosbags(out)
    assert [m.tick for _, m in rb['/rec/state']] == list(range(count))
    rb_last = rb['/rec/state'][-1][1]
    assert rb_last.uavs[3].twist.angular.z == -math.e * 3
    assert rb_last.header.stamp.sec == s.header.stamp.sec
    assert rb_last.header.stamp.nanosec == s.header.stamp.nanosec
    assert [list(m.tension) for _, m in rb['/rec/tensions']][-1] == tension_values(count - 1)
    assert [m.data for _, m in rb['/rec/chatter']] == chatter

    # --- metadata round trip
    meta = mcap_io.read_metadata(out)
    assert meta['scenario'] == scenario['scenario']
    assert meta['parameters'] == scenario['parameters']
    assert meta['notes'] == {'text': 'clean stop "quoted"', 'seed': 7}
    assert meta['run']['operator'] == 'ci'
    assert meta['run']['ros_domain_id'] == int(os.environ['ROS_DOMAIN_ID'])
    assert meta['end']['message_counts']['/rec/state'] == count
    # who published (a report names a topic's second publisher)
    assert meta['end']['publishers']['/rec/state'] == [PUB_NODE]
    # topics it subscribed to that never delivered are not counted as recorded topics
    written = {t for t, n in meta['end']['message_counts'].items() if n}
    assert f'on {len(written)} topics' in rec.stderr(), rec.stderr()


def test_sigkill_loses_at_most_half_a_second_and_repairs(ros_process, tmp_path) -> None:
    out = tmp_path / 'killed.mcap'
    # explicit topic list: nothing else may be recorded
    rec = ros_process(RECORD + ['-o', str(out), '/rec/state', '/rec/tensions'])
    pub = ros_process(PUB + ['--rate', '100', '--wait-subscribers', '--wait-topic', '/rec/state',
                             '--wait-topic', '/rec/tensions'])
    both = lambda: pub.describe() + '\n' + rec.describe()  # noqa: E731
    probe = tmp_path / 'probe.mcap'
    poll_until(lambda: recorded_so_far(out, probe).get('/rec/state', 0) >= 150, 60,
               '1.5 s of recording', both)
    assert rec.poll() is None and pub.poll() is None, both()
    # The probe just saw a flush; kill late in the flush period (the worst phase).
    time.sleep(0.17)
    t_kill = time.time_ns()
    os.killpg(rec.pid, signal.SIGKILL)
    rec.wait(timeout=10)

    repaired = tmp_path / 'repaired.mcap'
    done = subprocess.run(REPAIR + [str(out), str(repaired)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'truncated' in done.stdout, done.stdout

    summary = mcap_io.summarize(repaired)
    assert set(summary) == {'/rec/state', '/rec/tensions'}
    assert mcap_io.read_metadata(repaired)['run']['topics'] == ['/rec/state', '/rec/tensions']
    for topic in ('/rec/state', '/rec/tensions'):
        msgs = list(mcap_io.read_messages(repaired, topic))
        ticks = [m.tick for _, _, m in msgs]
        assert ticks == list(range(ticks[0], ticks[0] + len(ticks))), f'gap in {topic}'
        last_stamp = msgs[-1][2].header.stamp
        last_pub_ns = last_stamp.sec * 1_000_000_000 + last_stamp.nanosec
        lost_s = (t_kill - last_pub_ns) * 1e-9
        print(f'{topic}: {len(ticks)} recovered, lost the last {lost_s * 1e3:.0f} ms '
              'before SIGKILL')
        # everything published up to 0.5 s before the kill is in the repaired file
        assert lost_s <= 0.5, lost_s
    rb = read_rosbags(repaired)  # the repaired file is valid for the other decoder too
    assert len(rb['/rec/state']) == summary['/rec/state'].message_count
