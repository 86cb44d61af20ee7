"""Read a recorded run (MCAP) back into numpy arrays, with an independent reader.

Decoding is the tools' one reading path (:func:`.mcap_io.read_records`), which knows nothing
of our Python message classes: it decodes from the ``ros2msg`` schemas embedded in the file
(parsed by ``mcap-ros2-support``, as any third-party tool would).

Arrays are indexed by simulation tick where the topic carries one (state, tensions, anchor
references, commands) and by message order otherwise (reference, internal motion).

Only what the controllers accept is kept: a message the consumers reject (a NaN or inf in a
field they use, a payload reference whose orientation is not a unit quaternion, a state with
another team size) is left out and counted in ``RunLog.rejected`` per topic and reason. The
reference test is the controllers' own (``cable_transport_ros.validate``). A recording does not
say which publisher sent a message, so a valid message from a second publisher is used, as the
controllers use it; ``RunLog.publishers`` lists the publishers the recorder saw per topic.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cable_transport_ros import validate

from .mcap_io import read_metadata, read_records
from .mcap_io import summarize as summarize_topics

Array = NDArray[np.float64]

_UAV_TOPIC = re.compile(r"^/uav(\d+)/(anchor_reference|command)$")


def _stamp(h: Any) -> float:
    return _stamp_of(h.stamp)


def _stamp_of(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _xyz(v: Any) -> list[float]:
    return [v.x, v.y, v.z]


def _pos(p: Any) -> list[float]:
    return [p.position.x, p.position.y, p.position.z]


def _quat_wxyz(p: Any) -> list[float]:
    o = p.orientation
    return [o.w, o.x, o.y, o.z]


@dataclass
class StateSeries:
    """One SystemState topic: arrays over ticks (K samples)."""

    tick: Array  # (K,)
    t: Array  # (K,) [s] sim time
    log_ns: Array  # (K,) receive time at the recorder [ns]
    p_W: Array  # (K, 3)
    q_WL: Array  # (K, 4) [w, x, y, z]
    a_W: Array  # (K, m, 3) UAV positions
    tension: Array  # (K, m) [N]
    taut: Array  # (K, m) bool
    residual: Array  # (K, m) [m]


@dataclass
class RunLog:
    """Everything a report needs from one MCAP file."""

    path: Path
    metadata: dict[str, dict[str, Any]]
    state_true: StateSeries | None
    state_meas: StateSeries | None
    ref_t: Array  # (R,) reference stamps [s]
    ref_p: Array  # (R, 3)
    ref_q: Array  # (R, 4) [w, x, y, z]
    ref_v: Array  # (R, 6) [v_W, omega_W]
    ref_a: Array  # (R, 6)
    ten_tick: Array  # (T,)
    ten_t: Array  # (T,) [s]
    tension: Array  # (T, m) distributed [N]
    tension_baseline: Array  # (T, m) pinv baseline [N]
    t_min: Array  # (m,)
    t_max: Array  # (m,)
    ten_status: Array  # (T,)
    anchor_ref: dict[int, dict[int, Array]] = field(default_factory=dict)  # uav -> tick -> (3,)
    command_log_ns: dict[int, dict[int, int]] = field(default_factory=dict)  # tick -> uav -> ns
    latency_s: dict[int, float] = field(default_factory=dict)  # tick -> sim-side latency [s]
    fresh_commands: dict[int, int] = field(default_factory=dict)  # tick -> UAVs with a fresh command
    topics: dict[str, int] = field(default_factory=dict)  # message count per topic
    sim_diagnostics: dict[str, str] = field(default_factory=dict)  # last /sim/diagnostics
    rejected: dict[str, dict[str, int]] = field(default_factory=dict)  # topic -> reason -> count
    publishers: dict[str, list[str]] = field(default_factory=dict)  # topic -> nodes (ct_record)
    # tick -> [(stamp [s] of the reference the task-space controller followed (0: none yet),
    # its pose error (6,) = [p_d - p; log(R_d R^T)] against the measured state)], one per
    # accepted /task_space/command of the tick (empty for recordings before reference_stamp)
    followed: dict[int, list[tuple[float, Array]]] = field(default_factory=dict)


def _finite(values: Any) -> bool:
    return all(math.isfinite(float(v)) for v in values)


def _body_finite(b: Any) -> bool:
    return _finite(_pos(b.pose) + _quat_wxyz(b.pose))


def state_problem(msg: Any) -> str | None:
    """Why a SystemState is left out (None: kept): a non-finite pose or cable value."""
    if not (_body_finite(msg.payload) and all(_body_finite(u) for u in msg.uavs)
            and _finite(msg.cable_tension) and _finite(msg.cable_residual)):
        return "nonfinite"
    return None


def _series(rows: list[tuple[int, float, int, Any]], rejected: dict[str, int]
            ) -> StateSeries | None:
    if not rows:
        return None
    rows.sort(key=lambda r: r[0])
    sizes = [len(r[3].uavs) for r in rows]
    m = max(set(sizes), key=sizes.count)  # the team size of most states
    keep = [r for r in rows if len(r[3].uavs) == m]
    if len(keep) < len(rows):
        rejected["team_size"] = rejected.get("team_size", 0) + len(rows) - len(keep)
    msgs = [r[3] for r in keep]
    return StateSeries(
        tick=np.array([r[0] for r in keep], dtype=np.int64),
        t=np.array([r[1] for r in keep]),
        log_ns=np.array([r[2] for r in keep], dtype=np.int64),
        p_W=np.array([_pos(s.payload.pose) for s in msgs]),
        q_WL=np.array([_quat_wxyz(s.payload.pose) for s in msgs]),
        a_W=np.array([[_pos(u.pose) for u in s.uavs] for s in msgs]).reshape(len(msgs), m, 3),
        tension=np.array([list(s.cable_tension) or [0.0] * m for s in msgs]),
        taut=np.array([list(s.cable_taut) or [True] * m for s in msgs], dtype=bool),
        residual=np.array([list(s.cable_residual) or [0.0] * m for s in msgs]),
    )


def load_run(path: str | Path, measured: bool = False) -> RunLog:
    """Decode the topics a report uses from an MCAP file (see module docstring).

    ``measured``: also decode ``/sim/state`` (the noisy states the controllers saw) into
    ``RunLog.state_meas``; the report does not need them (None otherwise)."""
    path = Path(path)
    st_true: list[tuple[int, float, int, Any]] = []
    st_meas: list[tuple[int, float, int, Any]] = []
    ref: list[tuple[float, Any]] = []
    ten: list[tuple[int, float, Any]] = []
    anchor: dict[int, dict[int, Array]] = {}
    cmd_ns: dict[int, dict[int, int]] = {}
    counts: dict[str, int] = {}
    sim_diag: dict[str, str] = {}
    latency: dict[int, float] = {}
    fresh: dict[int, int] = {}
    followed: dict[int, list[tuple[float, Array]]] = {}
    wanted = {"/sim/state_true", "/sim/state", "/payload/reference", "/tensions",
              "/sim/diagnostics", "/anchor_references", "/sim/applied_commands", "/task_space/command"}
    rejected: dict[str, dict[str, int]] = {}

    def reject(topic: str, why: str | None) -> bool:
        if why is not None:
            per = rejected.setdefault(topic, {})
            per[why] = per.get(why, 0) + 1
        return why is not None

    # decode only what the report uses (markers, diagnostics of every node, /rosout... are
    # counted from the summary; /sim/state only if asked): decoding is most of ct_report's time
    counts = {t: s.message_count for t, s in summarize_topics(path).items()}
    decode = sorted(t for t in counts if (t in wanted and (measured or t != "/sim/state"))
                    or _UAV_TOPIC.match(t))
    # the controllers' own checks (cable_transport_ros.validate), with the run's tick rate
    # when the recording says it (ct_demo's run record): the report uses what they accepted
    metadata = read_metadata(path)
    rate = float(metadata.get("run", {}).get("control_rate_hz") or 0.0)
    # file order: everything below is keyed or sorted by tick or stamp afterwards
    for topic, log_ns, _pub_ns, msg in read_records(path, decode, log_time_order=False):
        if topic in ("/sim/state_true", "/sim/state"):
            if not reject(topic, state_problem(msg) or validate.state_problem(msg, len(msg.uavs), rate)):
                rows = st_true if topic == "/sim/state_true" else st_meas
                rows.append((int(msg.tick), _stamp(msg.header), int(log_ns), msg))
        elif topic == "/payload/reference":
            if not reject(topic, validate.reference_problem(msg, rate)):
                ref.append((_stamp(msg.header), msg))
        elif topic == "/tensions":
            if not reject(topic, "nonfinite" if not _finite(msg.tension)
                          else validate.tensions_problem(msg, len(msg.tension), rate, directions=False)):
                ten.append((int(msg.tick), _stamp(msg.header), msg))
        elif topic == "/anchor_references":
            if reject(topic, None if all(_finite(_xyz(a.position)) for a in msg.anchors)
                      else "nonfinite"):
                continue
            for a in msg.anchors:
                p = a.position
                anchor.setdefault(int(a.uav_id), {})[int(msg.tick)] = np.array([p.x, p.y, p.z])
        elif topic == "/task_space/command":
            stamp = getattr(msg, "reference_stamp", None)
            if stamp is not None and not reject(topic, "nonfinite" if not _finite(msg.pose_error) else
                                                validate.task_space_problem(msg, len(msg.cable_direction) // 3, rate)):
                followed.setdefault(int(msg.tick), []).append((_stamp_of(stamp), np.array(msg.pose_error, dtype=float)))
        elif topic == "/sim/applied_commands":
            latency[int(msg.tick)] = float(msg.latency_s)
            fresh[int(msg.tick)] = int(sum(bool(f) for f in msg.fresh))
        elif topic == "/sim/diagnostics":
            for status in msg.status:
                if status.name.startswith("sim_node"):
                    sim_diag = {kv.key: kv.value for kv in status.values}
        elif topic not in wanted:
            mt = _UAV_TOPIC.match(topic)
            if mt and mt.group(2) == "anchor_reference":
                p = msg.position
                if reject(topic, None if _finite(_xyz(p)) else "nonfinite"):
                    continue
                anchor.setdefault(int(mt.group(1)), {})[int(msg.tick)] = np.array([p.x, p.y, p.z])
            elif mt:
                cmd_ns.setdefault(int(msg.tick), {})[int(mt.group(1))] = int(log_ns)
    ref.sort(key=lambda r: r[0])
    ten.sort(key=lambda r: r[0])

    def twist6(tw: Any) -> list[float]:
        return [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z]

    m_cables = len(ten[0][2].tension) if ten else 0
    ten_ok = [r for r in ten if len(r[2].tension) == m_cables]
    publishers = metadata.get("end", {}).get("publishers") or {}
    return RunLog(
        path=path,
        metadata=metadata,
        state_true=_series(st_true, rejected.setdefault("/sim/state_true", {})),
        state_meas=_series(st_meas, rejected.setdefault("/sim/state", {})),
        ref_t=np.array([r[0] for r in ref]),
        ref_p=np.array([_pos(r[1].pose) for r in ref]).reshape(-1, 3),
        ref_q=np.array([_quat_wxyz(r[1].pose) for r in ref]).reshape(-1, 4),
        ref_v=np.array([twist6(r[1].twist) for r in ref]).reshape(-1, 6),
        ref_a=np.array([twist6(r[1].accel) for r in ref]).reshape(-1, 6),
        ten_tick=np.array([r[0] for r in ten_ok], dtype=np.int64),
        ten_t=np.array([r[1] for r in ten_ok]),
        tension=np.array([list(r[2].tension) for r in ten_ok]).reshape(len(ten_ok), m_cables),
        tension_baseline=np.array(
            [list(r[2].tension_baseline) or [np.nan] * m_cables for r in ten_ok]
        ).reshape(len(ten_ok), m_cables),
        t_min=np.array(list(ten_ok[0][2].t_min)) if ten_ok else np.zeros(0),
        t_max=np.array(list(ten_ok[0][2].t_max)) if ten_ok else np.zeros(0),
        ten_status=np.array([int(r[2].status) for r in ten_ok], dtype=np.int64),
        anchor_ref=anchor,
        command_log_ns=cmd_ns,
        latency_s=latency,
        fresh_commands=fresh,
        topics=counts,
        sim_diagnostics=sim_diag,
        rejected={t: r for t, r in rejected.items() if r},
        publishers={str(t): list(v) for t, v in publishers.items()} if isinstance(publishers, dict) else {},
        followed=followed,
    )


def measured_poses(path: str | Path, ticks: set[int], rate_hz: float = 0.0) -> dict[int, tuple[Array, Array]]:
    """tick -> (p_W (3,), q_WL (4,) [w, x, y, z]) of the accepted /sim/state of those ticks
    (the measured states the controllers saw; decoded only when a report needs them)."""
    out: dict[int, tuple[Array, Array]] = {}
    for _topic, _log, _pub, msg in read_records(path, ["/sim/state"], log_time_order=False):
        tick = int(msg.tick)
        if tick in ticks and tick not in out and state_problem(msg) is None \
                and validate.state_problem(msg, len(msg.uavs), rate_hz) is None:
            out[tick] = (np.array(_pos(msg.payload.pose)), np.array(_quat_wxyz(msg.payload.pose)))
    return out


def metadata_value(run: RunLog, name: str, key: str) -> Any:
    """A metadata value (decoded by :func:`mcap_io.read_metadata`), or None."""
    return run.metadata.get(name, {}).get(key)
