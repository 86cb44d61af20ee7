"""ct_report --animate: a short recording of /sim/markers (written by mcap_ros2.writer) becomes
a readable GIF with one frame per fps/speedup step of sim time, showing the payload where the
markers put it; bad input is one line and exit 1."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap_ros2.writer import Writer

from cable_transport_tools import schemas
from cable_transport_tools.animate import animate, frame_indices, load_markers
from cable_transport_tools.report import main as report_main

pytestmark = pytest.mark.node
PIL = pytest.importorskip('PIL.Image')

M = 3


def _markers(path: Path, n: int = 25, rate_hz: float = 10.0, with_markers: bool = True) -> Path:
    """n MarkerArrays at rate_hz of sim time: the payload moves +x at 0.1 m/s, 3 UAVs above it."""
    with open(path, 'wb') as f:
        w = Writer(f)
        sch = w.register_msgdef('visualization_msgs/msg/MarkerArray',
                                schemas.message_definition('visualization_msgs/msg/MarkerArray'))
        clock = w.register_msgdef('rosgraph_msgs/msg/Clock', schemas.message_definition('rosgraph_msgs/msg/Clock'))
        for k in range(n):
            t = k / rate_hz
            stamp = {'sec': int(t), 'nanosec': int(round((t - int(t)) * 1e9))}
            hdr = {'stamp': stamp, 'frame_id': 'world'}
            px = 0.1 * t
            mk = [{'header': hdr, 'ns': 'payload', 'id': 0, 'type': 1,
                   'pose': {'position': {'x': px, 'z': 1.0}, 'orientation': {'w': 1.0}},
                   'scale': {'x': 0.6, 'y': 0.4, 'z': 0.2}, 'color': {'r': 1.0, 'a': 1.0}}]
            for i in range(M):
                a = (px + math.cos(2 * math.pi * i / M), math.sin(2 * math.pi * i / M), 2.0)
                mk.append({'header': hdr, 'ns': 'uavs', 'id': i, 'type': 2,
                           'pose': {'position': dict(zip('xyz', a)), 'orientation': {'w': 1.0}},
                           'scale': {'x': 0.25, 'y': 0.25, 'z': 0.25}, 'color': {'b': 1.0, 'a': 1.0}})
                mk.append({'header': hdr, 'ns': 'cables', 'id': i, 'type': 5,
                           'points': [{'x': px, 'z': 1.0}, dict(zip('xyz', a))],
                           'scale': {'x': 0.01}, 'color': {'g': 1.0, 'a': 1.0}})
            ns = 1_000_000_000 + int(t * 1e9)
            if with_markers:
                w.write_message('/sim/markers', sch, {'markers': mk}, log_time=ns, publish_time=ns)
            w.write_message('/clock', clock, {'clock': stamp}, log_time=ns, publish_time=ns)
        w.finish()
    return path


def test_frames_follow_sim_time() -> None:
    t = np.arange(25) / 10.0                      # 0.0 .. 2.4 s
    assert frame_indices(t, fps=10, speedup=1) == list(range(25))
    assert frame_indices(t, fps=10, speedup=2) == list(range(0, 25, 2))
    assert frame_indices(t, fps=4, speedup=1) == [0, 2, 5, 7, 10, 12, 15, 17, 20, 22]


def test_gif_has_the_frames_and_shows_the_run(tmp_path) -> None:
    run = _markers(tmp_path / 'run.mcap')
    mf = load_markers(run)
    assert mf.uavs.shape == (25, M, 3) and mf.cables.shape == (25, M, 2, 3)
    assert mf.payload_p[-1, 0] == pytest.approx(0.24) and list(mf.payload_size) == [0.6, 0.4, 0.2]
    gif = animate(run, fps=10, speedup=2)
    assert gif == tmp_path / 'run.animation.gif'
    with PIL.open(gif) as im:
        assert im.format == 'GIF' and im.n_frames == 13   # floor(2.4 * 10 / 2) + 1
        im.seek(0)
        first = np.asarray(im.convert('RGB'), dtype=float)
        im.seek(12)
        last = np.asarray(im.convert('RGB'), dtype=float)
    assert first.shape == last.shape and first.shape[0] > 100
    assert np.abs(first - last).mean() > 0.1   # the payload moved (and the time in the title)


def test_report_flag_and_bad_input(tmp_path, capsys) -> None:
    run = _markers(tmp_path / 'run.mcap', n=6)
    assert report_main([str(run), '--no-figures', '--animate']) == 0
    out = capsys.readouterr().out
    assert f'animation: {tmp_path / "run.animation.gif"}' in out
    with PIL.open(tmp_path / 'run.animation.gif') as im:
        assert im.n_frames == 6   # 0.5 s of markers, speedup 1 (short run), 10 fps
    bare = _markers(tmp_path / 'bare.mcap', n=6, with_markers=False)
    assert report_main([str(bare), '--no-figures', '--animate']) == 1
    err = capsys.readouterr().err
    assert err.startswith('ct_report: ') and 'no /sim/markers' in err and err.count('\n') == 1, err
