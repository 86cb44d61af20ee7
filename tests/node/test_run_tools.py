"""The run tools on files they did not write (mcap_ros2.writer, see _run_files.py) and on bad
input: one clear line and a non-zero exit, never a traceback (issue 13)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _run_files import write_run  # noqa: E402

from cable_transport_ros.validate import quaternion_problem, reference_problem  # noqa: E402
from cable_transport_tools import mcap_io  # noqa: E402
from cable_transport_tools.report import format_table, main as report_main, report  # noqa: E402

pytestmark = pytest.mark.node


@pytest.fixture(scope='module')
def runs(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp('runs')
    good = write_run(d / 'good.mcap', metadata={'run': {'scenario': '"synthetic"'}})
    pubs = {'/payload/reference': ['/rogue', '/teleop_node'], '/tensions': ['/tension_distributor']}
    bad = write_run(d / 'bad.mcap', bad_references=True,
                    metadata={'end': {'publishers': json.dumps(pubs)}})
    data = good.read_bytes()
    cut = d / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    junk = d / 'junk.mcap'
    junk.write_text('root:x:0:0:root:/root:/bin/bash\n')
    return {'good': good, 'bad': bad, 'cut': cut, 'junk': junk, 'dir': d}


def test_reference_validation_is_the_controllers(runs) -> None:
    assert quaternion_problem(0.0, 0.0, 0.0, 1.0) is None
    assert quaternion_problem(0.0, 0.6, 0.0, 0.8) is None
    assert quaternion_problem(0.0, 0.0, 0.0, 0.0) == 'quaternion'
    assert quaternion_problem(0.0, 0.0, 0.0, 1.01) == 'quaternion'
    assert quaternion_problem(0.0, 0.0, 0.0, float('nan')) == 'nonfinite'
    # on the objects mcap-ros2-support decodes from a recording (what ct_report sees)
    got = [reference_problem(m) for _, _, m in mcap_io.read_messages(runs['bad'], '/payload/reference')]
    assert got[:3] == [None, 'nonfinite', 'quaternion'] and len(got) == 450


def test_report_uses_only_what_the_controllers_accept(runs) -> None:
    """Before: 1000.00 mm of payload error and 'nan mm' of anchor error for a run whose
    accepted references were 1.3 mm away; now the same figures as the clean run, and the
    rejected messages counted and printed."""
    clean = report(runs['good'], figures=False)
    s = report(runs['bad'], figures=False)
    assert s['max_pos_err_m'] == pytest.approx(0.0013, abs=1e-6)
    assert s['max_anchor_err_m'] == pytest.approx(0.001, abs=1e-6)
    for key in ('max_pos_err_m', 'max_rot_err_deg', 'max_anchor_err_m', 'tension_min_N'):
        assert s[key] == pytest.approx(clean[key], abs=1e-9), key
    assert s['rejected_messages'] == {'/payload/reference': {'nonfinite': 150, 'quaternion': 150},
                                      '/anchor_references': {'nonfinite': 1}}
    assert clean['rejected_messages'] == {}
    table = format_table(s)
    assert 'nan' not in table.lower()
    assert '/payload/reference 300 (nonfinite 150, quaternion 150)' in table
    json.dumps(s, allow_nan=False)  # no NaN anywhere in the summary either
    # the recorder's list of publishers: a second one on a topic is said
    assert s['publishers'] == {'/payload/reference': ['/rogue', '/teleop_node']}
    assert '/payload/reference had 2 publishers (/rogue, /teleop_node)' in table


def test_report_says_why_a_wall_time_reference_gives_no_error(tmp_path) -> None:
    """teleop_node without use_sim_time stamps references in wall time: every error was n/a
    with no reason given."""
    import _run_files

    path = tmp_path / 'wall.mcap'
    orig = _run_files._reference

    def wall_stamped(t, tick, p, q=(0.0, 0.0, 0.0, 1.0), vx=0.0):
        msg = orig(t, tick, p, q, vx)
        msg['header']['stamp']['sec'] += 1_765_000_000
        return msg

    _run_files._reference = wall_stamped
    try:
        write_run(path, ticks=50)
    finally:
        _run_files._reference = orig
    s = report(path, figures=False)
    assert s['max_pos_err_m'] is None
    assert any('use_sim_time:=true' in n for n in s['notes'])
    assert 'use_sim_time:=true' in format_table(s)


@pytest.mark.parametrize('case, expect', [
    ('junk', 'not an MCAP file'),
    ('cut', 'truncated MCAP file'),
    ('missing', 'no such file'),
    ('dir', 'not a file'),
])
def test_report_bad_input_is_one_line_and_exit_1(runs, case, expect, capsys) -> None:
    path = runs.get(case, runs['dir'] / 'missing.mcap')
    assert report_main([str(path), '--no-figures']) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expect in err, err
    if case == 'cut':
        assert f'ct_repair {path}' in err and 'cut.repaired.mcap' in err


def test_report_console_script_on_a_non_mcap_file_has_no_traceback(runs) -> None:
    exe = Path(sys.prefix) / 'bin' / 'ct_report'
    p = subprocess.run([str(exe), str(runs['junk'])], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and 'Traceback' not in p.stderr
    assert p.stderr.strip() == f'ct_report: {runs["junk"]}: not an MCAP file (no MCAP magic at its start)'


def test_progress_line_says_what_its_real_time_factor_measures(tmp_path) -> None:
    """Before: 'rtf 0.13' at the end of a run whose summary said 1.96, the start-up (50 s of a
    cold start) counted in the line and not in the summary, neither saying so."""
    from cable_transport_tools.demo import _progress_line

    assert _progress_line('B', 0.0, 8.0, 41.7, 31.7, 0.0).endswith(
        'starting up (controllers, then sim_node)')
    line = _progress_line('B', 30.0, 118.0, 40.0, 30.0, 15.0)
    assert line.endswith('real-time factor 1.50 over the last 10 s')
    assert 'real-time factor (first to last state)' in format_table(
        report(write_run(tmp_path / 'r.mcap', ticks=20), figures=False))


# ------------------------------------------------------------------------------ ct_info
def test_info_describes_a_file_from_another_writer(runs, capsys) -> None:
    from cable_transport_tools.info import main as info_main, recording_info

    info = recording_info(runs['good'])
    assert info.complete and info.message_count == 300 * 6 + 150
    assert info.profile == 'ros2' and 'mcap-ros2-support' in info.library
    by_topic = {t.topic: t for t in info.topics}
    st = by_topic['/sim/state']
    assert st.type == 'cable_transport_msgs/msg/SystemState' and st.count == 300
    assert st.rate_hz == pytest.approx(200.0, rel=0.05)   # 100 Hz of sim time at rtf 2, log times
    assert by_topic['/payload/reference'].count == 150
    assert info.duration_s == pytest.approx(299 * 0.005, abs=1e-3)
    assert info.metadata['run'] == {'scenario': 'synthetic'}
    assert info_main([str(runs['good']), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['complete'] is True and doc['message_count'] == info.message_count
    assert {t['topic']: t['count'] for t in doc['topics']}['/tensions'] == 300
    assert info_main([str(runs['good'])]) == 0
    text = capsys.readouterr().out
    assert 'Complete:          yes' in text and '/sim/state_true' in text and 'Count:     300' in text


def test_info_of_a_truncated_file_says_what_is_readable_and_how_to_repair(runs, capsys) -> None:
    from cable_transport_tools.info import main as info_main, recording_info
    from cable_transport_tools.repair import repair

    info = recording_info(runs['cut'])
    assert not info.complete and 0 < info.message_count < 1950
    assert info.readable_bytes and info.readable_bytes <= info.size_bytes
    # what it calls readable is what ct_repair recovers
    rep = repair(runs['cut'], runs['dir'] / 'cut_check.mcap')
    assert {t.topic: t.count for t in info.topics if t.count} == {k: v for k, v in rep.messages.items() if v}
    assert info_main([str(runs['cut']), '--json']) == 1
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc['complete'] is False and doc['repair_command'].startswith(f"ct_repair {runs['cut']}")
    assert err.strip().splitlines() == [
        f"ct_info: {runs['cut']}: truncated; `ct_repair {runs['cut']}` writes "
        f"{runs['dir'] / 'cut.repaired.mcap'} with every complete message"]


@pytest.mark.parametrize('case', ['junk', 'missing'])
def test_info_bad_input_is_one_line(runs, case, capsys) -> None:
    from cable_transport_tools.info import main as info_main

    path = runs.get(case, runs['dir'] / 'missing.mcap')
    assert info_main([str(path)]) == 1
    out, err = capsys.readouterr()
    assert out == '' and len(err.strip().splitlines()) == 1 and err.startswith('ct_info: ')


# ------------------------------------------------------------------------------ ct_play (no ROS)
def test_play_remaps_and_qos_from_the_recording() -> None:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from cable_transport_tools.playlist import PlayError, parse_remaps, qos_from_offers
    from cable_transport_tools.recorder import qos_profiles_yaml

    assert parse_remaps(['/sim/state:=/replay/state', 'tensions:=/t2']) == {
        '/sim/state': '/replay/state', '/tensions': '/t2'}
    for bad in ('/sim/state', '/a:=', ':=/b', '/a b:=/c', '/a=/b'):
        with pytest.raises(PlayError, match='bad remap'):
            parse_remaps([bad])
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sensor = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    q = qos_from_offers(qos_profiles_yaml([latched]))      # what ct_record writes
    assert q.reliable and q.transient_local and q.depth == 1 and q.from_recording
    q = qos_from_offers(qos_profiles_yaml([latched, sensor]))
    assert not q.reliable and not q.transient_local and q.depth == 5
    assert qos_from_offers('') == qos_from_offers('not: [yaml') == qos_from_offers('[]')


def test_play_selection_window_and_bad_topics(runs) -> None:
    from cable_transport_tools.playlist import PlayError, Schedule, iter_raw, make_playlist

    pl = make_playlist(runs['good'], topics=['/sim/*'], exclude=['/sim/applied_commands'],
                       remaps={'/sim/state': '/r/state'}, start_s=0.5, duration_s=0.25)
    assert [(t.topic, t.out_topic) for t in pl.topics] == [('/sim/state', '/r/state'),
                                                            ('/sim/state_true', '/sim/state_true')]
    got = list(iter_raw(pl))
    times = [ns for _, ns, _ in got]
    assert times == sorted(times) and pl.start_ns <= times[0] and times[-1] <= pl.end_ns
    # 0.25 s at 200 Hz of log time, both ends included: 51 states, 50 true states (written 1 us
    # after each state, so the last one falls outside the window)
    assert len(got) == 51 + 50
    assert all(isinstance(data, bytes) for _, _, data in got)   # raw CDR, not decoded
    assert [t.topic for t in make_playlist(runs['good'], topics=['/tensions'], always=['/clock']).topics] == [
        '/clock', '/tensions']
    with pytest.raises(PlayError, match="matches '/nope'"):
        make_playlist(runs['good'], topics=['/nope'])
    with pytest.raises(PlayError, match='no such topic'):
        make_playlist(runs['good'], remaps={'/nope': '/x'})
    with pytest.raises(PlayError, match='past the end'):
        make_playlist(runs['good'], start_s=100.0)
    with pytest.raises(mcap_io.TruncatedRecording):
        make_playlist(runs['cut'])
    s = Schedule(2.0, 1_000_000_000)
    s.start(10.0)
    assert s.due(1_500_000_000) == pytest.approx(10.25)
    s.shift(1.0)                                     # a pause of 1 s
    assert s.due(1_500_000_000) == pytest.approx(11.25)
    s0 = Schedule(0.0, 0)
    s0.start(3.0)
    assert s0.due(10**12) == 3.0
    with pytest.raises(PlayError):
        Schedule(-1.0, 0)


@pytest.mark.parametrize('argv, expect', [
    (['--topics', '/nope'], "matches '/nope'"),
    (['--remap', 'x'], 'bad remap'),
    (['--rate', '-2'], '--rate must be >= 0'),
])
def test_play_bad_input_is_one_line_without_starting_ros(runs, argv, expect, capsys) -> None:
    from cable_transport_tools.play import main as play_main

    assert play_main([str(runs['good']), *argv]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expect in err and err.startswith('ct_play: ')
    assert play_main([str(runs['junk'])]) == 1
    assert 'not an MCAP file' in capsys.readouterr().err


def test_play_a_type_that_is_not_installed_is_one_line(tmp_path, capsys) -> None:
    from mcap_ros2.writer import Writer

    from cable_transport_tools.play import main as play_main

    path = tmp_path / 'foreign.mcap'
    with open(path, 'wb') as f:
        w = Writer(f)
        schema = w.register_msgdef('their_pkg/msg/Thing', 'float64 x\n')
        for k in range(3):
            w.write_message('/thing', schema, {'x': float(k)}, log_time=k, publish_time=k)
        w.finish()
    assert play_main([str(path)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == ('ct_play: /thing has type their_pkg/msg/Thing, which is not installed here; '
                   '--exclude /thing plays the rest')


# ------------------------------------------------------------------------------ --compare, --html
def test_compare_two_runs_and_the_html_pages(runs, tmp_path, capsys) -> None:
    import base64
    import re

    a = write_run(tmp_path / 'a.mcap', ticks=180)
    b = write_run(tmp_path / 'b.mcap', ticks=150, ref_offset_m=0.004, anchor_offset_m=0.002)
    assert report_main(['--compare', str(a), str(b), '--html']) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if 'max payload position error' in line)
    assert '1.30 mm' in row and '4.00 mm' in row and '+2.7 mm' in row, row
    assert 'payload A vs B (true, same tick)' in out and '150 ticks' in out
    doc = json.loads((tmp_path / 'a.vs.b.compare.json').read_text())
    assert doc['trajectory_difference']['common_ticks'] == 150
    assert doc['a']['max_pos_err_m'] == pytest.approx(0.0013, abs=1e-6)
    page = (tmp_path / 'a.vs.b.html').read_text()
    imgs = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(imgs) == 1 + 2 * 3 and all(base64.b64decode(i)[:8] == b'\x89PNG\r\n\x1a\n' for i in imgs)
    assert 'http' not in page.replace('<!DOCTYPE html>', '')   # self-contained
    # one run: the page next to it, with the table and its figures
    assert report_main([str(a), '--html']) == 0
    page = (tmp_path / 'a.html').read_text()
    assert 'max payload position error' in page and page.count('data:image/png;base64,') == 3
    # bad input
    assert report_main(['--compare', str(a), str(runs['junk'])]) == 1
    assert 'not an MCAP file' in capsys.readouterr().err


def test_play_reads_header_stamps_raw(runs) -> None:
    from cable_transport_tools.playlist import header_stamp_ns, iter_raw, make_playlist

    pl = make_playlist(runs['good'], topics=['/sim/state', '/clock'])
    assert {t.topic: t.has_header for t in pl.topics} == {'/sim/state': True, '/clock': False}
    stamps = [header_stamp_ns(d) for k, _, d in iter_raw(pl) if pl.topics[k].topic == '/sim/state']
    assert stamps[:3] == [0, 10_000_000, 20_000_000] and len(stamps) == 300
