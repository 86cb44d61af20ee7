"""``ct_report RUN.mcap --animate [gif|mp4]``: a 3-D animation of the run.

What the simulator showed (its ``/sim/markers``, 10 Hz of sim time): the payload as its box
(``payload`` cube marker: pose and size), the UAVs (``uavs`` spheres), the cables (``cables``
line lists, attachment point to UAV, in the simulator's colour: taut or slack) and the payload's
path so far. Frame k shows the last marker message stamped at or before
``t0 + k * speedup / fps`` [s, sim time]: ``floor((t_last - t0) * fps / speedup) + 1`` frames.
``speedup`` (sim seconds per second of animation) defaults to what makes the animation at most
``MAX_DEFAULT_S`` long (at least 1): a 3-D frame takes matplotlib 0.2-0.5 s to draw here, so
the 118 s make-demo run is 148 frames (about a minute) instead of 1181.

GIF through matplotlib's PillowWriter (pillow comes with matplotlib); MP4 through its
FFMpegWriter when an ``ffmpeg`` executable is on PATH. Written beside the recording as
``RUN.animation.gif`` / ``.mp4``. Messages are read through the tools' one reading path
(:func:`.mcap_io.read_messages`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .mcap_io import RecordingError, read_messages, summarize

MARKERS_TOPIC = "/sim/markers"
FORMATS = ("gif", "mp4")
MAX_DEFAULT_S = 15.0   # [s] longest animation without an explicit speedup


@dataclass
class MarkerFrames:
    """The marker messages of a run as arrays (F messages, m UAVs)."""

    t: np.ndarray                 # (F,) [s] sim time (header stamp)
    payload_p: np.ndarray         # (F, 3) [m; world]
    payload_R: np.ndarray         # (F, 3, 3) R_WL
    payload_size: np.ndarray      # (3,) box edges [m]
    uavs: np.ndarray              # (F, m, 3) [m; world]
    cables: np.ndarray            # (F, m, 2, 3) attachment point, UAV end [m; world]
    cable_rgb: np.ndarray         # (F, m, 3) colours


def _rot(q: Any) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def load_markers(path: Path) -> MarkerFrames:
    """Raises RecordingError when the recording has no usable /sim/markers."""
    if MARKERS_TOPIC not in summarize(path):
        raise RecordingError(f"{path}: no {MARKERS_TOPIC} to animate (recorded with --exclude?)")
    t, pp, pr, uav, cab, col = [], [], [], [], [], []
    size = np.zeros(3)
    for _topic, _ns, msg in read_messages(path, MARKERS_TOPIC):
        by = {"payload": {}, "uavs": {}, "cables": {}}
        for mk in msg.markers:
            if mk.ns in by:
                by[mk.ns][mk.id] = mk
        if 0 not in by["payload"] or not by["uavs"]:
            continue
        p = by["payload"][0]
        ids = sorted(by["uavs"])
        t.append(p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec)
        pp.append([p.pose.position.x, p.pose.position.y, p.pose.position.z])
        pr.append(_rot(p.pose.orientation))
        size = np.array([p.scale.x, p.scale.y, p.scale.z])
        uav.append([[by["uavs"][i].pose.position.x, by["uavs"][i].pose.position.y,
                     by["uavs"][i].pose.position.z] for i in ids])
        lines, rgb = [], []
        for i in ids:
            c = by["cables"].get(i)
            if c is not None and len(c.points) >= 2:
                lines.append([[c.points[0].x, c.points[0].y, c.points[0].z],
                              [c.points[1].x, c.points[1].y, c.points[1].z]])
                rgb.append([c.color.r, c.color.g, c.color.b])
            else:
                lines.append([pp[-1], uav[-1][len(lines)]])
                rgb.append([0.5, 0.5, 0.5])
        cab.append(lines)
        col.append(rgb)
    if not t:
        raise RecordingError(f"{path}: {MARKERS_TOPIC} has no payload and UAV markers to animate")
    sizes = {len(u) for u in uav}
    keep = [k for k, u in enumerate(uav) if len(u) == max(sizes, key=[len(x) for x in uav].count)]
    order = sorted(keep, key=lambda k: t[k])
    return MarkerFrames(t=np.array([t[k] for k in order]), payload_p=np.array([pp[k] for k in order]),
                        payload_R=np.array([pr[k] for k in order]), payload_size=size,
                        uavs=np.array([uav[k] for k in order]), cables=np.array([cab[k] for k in order]),
                        cable_rgb=np.clip(np.array([col[k] for k in order]), 0.0, 1.0))


def frame_indices(t: Sequence[float], fps: float, speedup: float) -> list[int]:
    """Index of the marker message each frame shows (see module docstring)."""
    if not (fps > 0 and speedup > 0):
        raise RecordingError(f"--fps and --speedup must be > 0, got {fps} and {speedup}")
    t = np.asarray(t, dtype=float)
    n = int(math.floor((t[-1] - t[0]) * fps / speedup + 1e-9)) + 1
    times = t[0] + np.arange(n) * speedup / fps
    return [int(i) for i in np.searchsorted(t, times + 1e-9, side="right") - 1]


_EDGES = [(0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5), (2, 6), (3, 7)]


def _box(p: np.ndarray, R: np.ndarray, size: np.ndarray) -> list[np.ndarray]:
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
    w = p + (corners * size) @ R.T
    return [w[[a, b]] for a, b in _EDGES]


def animate(path: str | Path, fmt: str = "gif", fps: float = 10.0, speedup: float | None = None,
            out: str | Path | None = None, dpi: int = 80) -> Path:
    """Write the animation (see module docstring); returns its path.

    Raises:
        RecordingError: no markers, a bad format or rate, or mp4 without ffmpeg.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if fmt not in FORMATS:
        raise RecordingError(f"unknown animation format {fmt!r} (gif or mp4)")
    if fmt == "mp4" and not animation.writers.is_available("ffmpeg"):
        raise RecordingError("--animate mp4 needs ffmpeg on PATH (apt-get install ffmpeg); "
                             "--animate gif needs nothing more")
    src = Path(path)
    mf = load_markers(src)
    if speedup is None:
        speedup = max(1.0, float(mf.t[-1] - mf.t[0]) / MAX_DEFAULT_S)
    idx = frame_indices(mf.t, fps, speedup)
    target = Path(out) if out is not None else src.with_suffix("").with_name(
        src.with_suffix("").name + f".animation.{fmt}")
    pts = np.concatenate([mf.uavs.reshape(-1, 3), mf.payload_p,
                          mf.cables.reshape(-1, 3)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.5) + 0.2
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(max(0.0, mid[2] - half), mid[2] + half)
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    m = mf.uavs.shape[1]
    box = [ax.plot([], [], [], "k-", lw=1.5)[0] for _ in _EDGES]
    cables = [ax.plot([], [], [], "-", lw=1.0)[0] for _ in range(m)]
    uavs = ax.plot([], [], [], "o", color="tab:blue", ms=5, ls="none")[0]
    trail = ax.plot([], [], [], "-", color="tab:orange", lw=1.0)[0]
    title = ax.set_title("")

    def draw(k: int) -> list[Any]:
        f = idx[k]
        for line, seg in zip(box, _box(mf.payload_p[f], mf.payload_R[f], mf.payload_size)):
            line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
        for i, line in enumerate(cables):
            seg = mf.cables[f, i]
            line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
            line.set_color(mf.cable_rgb[f, i])
        uavs.set_data_3d(mf.uavs[f, :, 0], mf.uavs[f, :, 1], mf.uavs[f, :, 2])
        path_so_far = mf.payload_p[: f + 1]
        trail.set_data_3d(path_so_far[:, 0], path_so_far[:, 1], path_so_far[:, 2])
        title.set_text(f"{src.stem}   sim t = {mf.t[f] - mf.t[0]:6.1f} s")
        return [*box, *cables, uavs, trail, title]

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), blit=False)
    writer = (animation.PillowWriter(fps=fps) if fmt == "gif"
              else animation.FFMpegWriter(fps=fps))
    try:
        anim.save(str(target), writer=writer, dpi=dpi)
    finally:
        plt.close(fig)
    return target
