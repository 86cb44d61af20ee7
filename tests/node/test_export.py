"""ct_export on a file it did not write (mcap_ros2.writer, _run_files.py): CSV and Parquet
tables with the recorded values, log and publish times, arrays expanded (CSV) or kept as lists
(Parquet); bad input is one line and exit 1."""
from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _run_files import ANCHORS, M, P0, WALL0_NS, write_run  # noqa: E402

from cable_transport_tools import schemas  # noqa: E402
from cable_transport_tools.export import export, main as export_main  # noqa: E402

pytestmark = pytest.mark.node

TICKS = 40


@pytest.fixture(scope='module')
def run(tmp_path_factory) -> Path:
    return write_run(tmp_path_factory.mktemp('export') / 'run.mcap', ticks=TICKS, rtf=2.0,
                     markers=True)


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def test_csv_flattens_fields_with_times(run, tmp_path) -> None:
    out = export(run, ['/sim/state*', '/tensions'], 'csv', tmp_path)
    assert sorted(out) == ['/sim/state', '/sim/state_true', '/tensions']
    assert out['/sim/state_true'] == tmp_path / 'sim_state_true.csv'
    rows = _rows(out['/sim/state_true'])
    assert len(rows) == TICKS
    cols = list(rows[0])
    assert cols[:2] == ['log_time_ns', 'publish_time_ns']
    for k, r in enumerate(rows):
        # write_run: /sim/state_true 1000 ns after the tick's log time, rtf 2 at 100 Hz
        assert int(r['log_time_ns']) == WALL0_NS + int(k * 0.01 / 2.0 * 1e9) + 1000
        assert r['publish_time_ns'] == r['log_time_ns']
        assert int(r['tick']) == k
        assert float(r['header.stamp.sec']) + 1e-9 * float(r['header.stamp.nanosec']) == \
            pytest.approx(k * 0.01, abs=1e-9)
    last = rows[-1]
    assert float(last['payload.pose.position.z']) == P0[2]
    assert float(last['payload.pose.orientation.w']) == 1.0
    assert f'uavs[{M}].pose.position.x' not in last
    assert float(last[f'uavs[{M - 1}].pose.position.x']) == pytest.approx(ANCHORS[M - 1][0])
    assert [float(last[f'cable_tension[{i}]']) for i in range(M)] == [5.0] * M
    assert last['cable_taut[0]'] == 'true' and last['source'] == '0'
    ten = _rows(out['/tensions'])
    assert len(ten) == TICKS and ten[3]['solver'] == 'fast'
    assert float(ten[3]['tension_baseline[7]']) == 4.0 and float(ten[3]['t_max[0]']) == 10.0


def test_csv_arrays_of_varying_length_get_the_longest_columns(tmp_path) -> None:
    from mcap_ros2.writer import Writer

    path = tmp_path / 'joy.mcap'
    with open(path, 'wb') as f:
        w = Writer(f)
        joy = w.register_msgdef('sensor_msgs/msg/Joy', schemas.message_definition('sensor_msgs/msg/Joy'))
        for k, axes in enumerate(([0.5], [0.1, -0.2, 0.3], [])):
            w.write_message('/joy', joy, {'header': {'stamp': {'sec': k, 'nanosec': 0}},
                                          'axes': axes, 'buttons': [1] * len(axes)},
                            log_time=10 + k, publish_time=5 + k)
        w.finish()
    rows = _rows(export(path, ['/joy'], 'csv', tmp_path / 'out')['/joy'])
    assert [r['publish_time_ns'] for r in rows] == ['5', '6', '7']
    assert [r['axes[2]'] == '' for r in rows] == [True, False, True]  # float32: 0.30000001...
    assert [float(rows[1][f'axes[{i}]']) for i in range(3)] == pytest.approx([0.1, -0.2, 0.3])
    assert 'axes[3]' not in rows[0] and rows[0]['buttons[0]'] == '1'


def test_parquet_keeps_arrays_as_lists(run, tmp_path) -> None:
    pq = pytest.importorskip('pyarrow.parquet')
    out = export(run, ['/sim/state_true', '/sim/markers', '/clock'], 'parquet', tmp_path)
    t = pq.read_table(out['/sim/state_true']).to_pylist()
    assert len(t) == TICKS
    assert t[5]['tick'] == 5 and t[5]['payload.pose.position.z'] == P0[2]
    assert t[5]['log_time_ns'] == WALL0_NS + int(5 * 0.01 / 2.0 * 1e9) + 1000
    assert t[5]['cable_tension'] == [5.0] * M and t[5]['cable_taut'] == [True] * M
    assert len(t[5]['uavs']) == M
    assert t[5]['uavs'][2]['pose']['position']['x'] == pytest.approx(ANCHORS[2][0])
    markers = pq.read_table(out['/sim/markers']).to_pylist()
    assert len(markers) == TICKS // 10 and markers[0]['markers'][0]['ns'] == 'payload'
    clock = pq.read_table(out['/clock']).to_pylist()
    assert [c['clock.nanosec'] for c in clock[:3]] == [0, 10_000_000, 20_000_000]


def test_default_out_dir_and_console_script(run) -> None:
    exe = Path(sys.executable).parent / 'ct_export'
    r = subprocess.run([str(exe), str(run), '--topics', '/clock'], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    made = run.with_name('run_export') / 'clock.csv'
    assert made.is_file() and len(_rows(made)) == TICKS and str(made) in r.stdout


@pytest.mark.parametrize('case, argv, expect', [
    ('missing', ['{d}/nope.mcap'], 'no such file'),
    ('junk', ['{d}/junk.mcap'], 'not an MCAP file'),
    ('cut', ['{d}/cut.mcap'], 'ct_repair'),
    ('topic', ['{run}', '--topics', '/nope*'], "no topic matches '/nope*'"),
    ('format', ['{run}', '--format', 'xlsx'], "unknown format 'xlsx'"),
    ('schema', ['{d}/json.mcap'], 'not ros2msg/cdr'),
])
def test_bad_input_is_one_line_and_exit_1(run, tmp_path, case, argv, expect, capsys) -> None:
    from mcap.writer import Writer

    (tmp_path / 'junk.mcap').write_text('root:x:0:0:root:/root:/bin/bash\n')
    data = run.read_bytes()
    (tmp_path / 'cut.mcap').write_bytes(data[:len(data) // 2])
    with open(tmp_path / 'json.mcap', 'wb') as f:
        w = Writer(f)
        w.start()
        ch = w.register_channel('/foo', 'json', w.register_schema('Foo', 'jsonschema', b'{}'))
        w.add_message(ch, log_time=1, data=b'{"a": 1}', publish_time=1)
        w.finish()
    args = [a.format(d=tmp_path, run=run) for a in argv] + ['--out', str(tmp_path / 'out')]
    assert export_main(args) == 1
    err = capsys.readouterr().err
    assert err.startswith('ct_export: ') and expect in err and err.count('\n') == 1, err
    assert not (tmp_path / 'out').exists()
