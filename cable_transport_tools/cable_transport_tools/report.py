"""Summary figures and plots of a recorded run (``ct_report RUN.mcap``).

The summary is computed from the MCAP alone (read back with ``mcap-ros2-support``):

- position / orientation error: TRUE payload pose (``/sim/state_true``) against the payload
  reference (``/payload/reference``) as the task-space controller holds it (:func:`reference_at`:
  extrapolated to the state's stamp to second order, braked to rest once older than 0.1 s);
  orientation error = angle of ``R_d R^T`` [deg];
- anchor error: TRUE UAV position at tick k against ``/uav{i}/anchor_reference`` of tick k;
- tensions: desired (distributed) and the pseudoinverse baseline from ``/tensions``, and the
  simulated ones (``/sim/state_true``: the force each cable delivered over the tick); slack /
  taut events = taut -> slack / slack -> taut transitions of the simulated cables between
  recorded ticks, and sim_node's counters (``/sim/diagnostics``: every physics step, so a
  bounce inside one tick counts too);
- thrust loss (sim_node's ``thrust_loss_uav`` / ``thrust_loss_window_s``, from its
  diagnostics): the recovery, time from the restore (the window's end) until the payload
  position error stays under RECOVERY_BOUND_M to the end of the run (None: it does not);
- real-time factor: sim time span / recorder receive-time span of ``/sim/state_true``, from
  the first state to the last (the start-up before tick 0 is not in it; ``ct_demo``'s progress
  lines say what they measure); latency: wall
  time from the simulator publishing ``/sim/state`` k to the arrival of the last UAV command
  of tick k, measured by sim_node (``/sim/applied_commands.latency_s``; ticks that advanced on
  the lockstep timeout are left out; real-time runs have no such figure, and then only the
  per-UAV command topics, if recorded, give one). Anchor references come from ``/anchor_references``
  (or the per-UAV topics when those were recorded).

A warm-up of ``warmup_s`` seconds (sim time) after the first reference is excluded from the
error maxima and stated in the summary.

Every figure comes from the messages the controllers accept (``runlog``: finite, unit
quaternions, the team's size); the others are counted per topic and reason in
``rejected_messages`` and printed. No figure is ever NaN: what cannot be computed is None
("n/a"), with a note saying why when the cause is known.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from cable_transport.geometry import quat_to_rot, so3_exp, so3_log

from .mcap_io import READ_ERRORS, RecordingError, check_recording, damaged
from .runlog import RunLog, load_run, metadata_value

Array = np.ndarray


def reference_timeout_s(run: RunLog) -> float:
    """The controllers' ``reference_timeout_s`` of the run [s, sim]: the scenario's value for
    the task-space controller if it set one, else the parameter's default."""
    given = (run.metadata.get("params") or {}).get("task_space_controller", {}).get("reference_timeout_s")
    if given is not None:
        return float(given)
    from cable_transport.model import default_team
    from controller_node.params import task_space_specs

    return float(next(s.default for s in task_space_specs(default_team()) if s.name == "reference_timeout_s"))


def reference_at(run: RunLog, t: Array, timeout_s: float | None = None) -> tuple[Array, Array, Array]:
    """Reference position (K,3), rotation (K,3,3) and validity (K,) at times t, as the
    controllers hold it (cable_transport.control.reference_hold.held_reference, as
    ReferenceTracker): the newest accepted reference extrapolated to second order for up to
    REFERENCE_COAST_S (or ``timeout_s``, default: the run's, :func:`reference_timeout_s`; 0 =
    for ever), then braked to rest and held.
    Extrapolating a stale reference for ever made a run whose teleop node died report metres
    of error while the payload followed the braked reference within millimetres."""
    p, R, ok, _ = _held_references(run, t, None, timeout_s)
    return p, R, ok


def _held_references(run: RunLog, t: Array, ticks: Array | None, timeout_s: float | None = None
                     ) -> tuple[Array, Array, Array, dict[int, Array]]:
    """:func:`reference_at`, and where the recording says which reference the task-space
    controller followed at a tick (``RunLog.followed``, by ``ticks``), that one: the newest
    recorded one need not be it (a reference can reach the recorder before a state and the
    controller after it). Also returns, for the ticks whose followed reference the recorder
    did not get, k -> the controller's pose error (6,) (to rebuild the reference from)."""
    from cable_transport.control.reference_hold import held_reference
    from cable_transport.control.task_space import PayloadReference

    timeout = reference_timeout_s(run) if timeout_s is None else float(timeout_s)
    K = len(t)
    p = np.full((K, 3), np.nan)
    R = np.tile(np.eye(3), (K, 1, 1))
    ok = np.zeros(K, dtype=bool)
    unrecorded: dict[int, Array] = {}
    followed = getattr(run, "followed", None) or {}
    idx = np.searchsorted(run.ref_t, t + 1e-9, side="right") - 1 if len(run.ref_t) else np.full(K, -1)
    for k in range(K):
        j = int(idx[k])
        entries = followed.get(int(ticks[k])) if ticks is not None else None
        if entries:
            j, error = _followed_index(run.ref_t, entries)
            if error is not None:
                unrecorded[k] = error
                continue
        if j < 0:
            continue
        v, a = run.ref_v[j], run.ref_a[j]
        ref = PayloadReference(p_W=run.ref_p[j], R_WL=quat_to_rot(run.ref_q[j]), v_W=v[:3], omega_W=v[3:],
                               a_W=a[:3], omegadot_W=a[3:])
        ref = held_reference(ref, float(t[k] - run.ref_t[j]), timeout)
        p[k], R[k], ok[k] = ref.p_W, ref.R_WL, True
    return p, R, ok, unrecorded


def _followed_index(ref_t: Array, entries: list[tuple[float, Array]]) -> tuple[int, Array | None]:
    """(index of the recorded reference a tick's task-space command followed, -1 if it
    followed none yet; None) or (-1, its pose error) if the recorder did not get that one."""
    for stamp, _ in entries:
        if stamp == 0.0:
            return -1, None
        j = int(np.searchsorted(ref_t, stamp - 5e-9))
        if j < len(ref_t) and abs(ref_t[j] - stamp) < 5e-9:
            return j, None
    return -1, entries[0][1]


def tracking_errors(run: RunLog) -> tuple[Array, Array, Array, Array]:
    """(t, position error [m], orientation error [deg], valid mask) over true-state ticks:
    the true payload pose against the reference the task-space controller followed, held to
    the state's time. Where the recorder did not get that reference (a recording gap), it is
    rebuilt from the controller's recorded pose error and the measured state it saw
    (p_d = p + e_p, R_d = exp(e_R) R): the figure is then still the flight's, not the
    recording's (a teleop restart whose references the recorder missed read 222 mm)."""
    return _tracking(run)[:4]


def _tracking(run: RunLog) -> tuple[Array, Array, Array, Array, int]:
    """:func:`tracking_errors` and the number of ticks whose followed reference the recorder
    did not get."""
    st = run.state_true
    if st is None:
        return np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool), 0
    p_ref, R_ref, ok, unrecorded = _held_references(run, st.t, st.tick)
    if unrecorded:
        from .runlog import measured_poses

        rate = float(metadata_value(run, "run", "control_rate_hz") or 0.0)
        seen = measured_poses(run.path, {int(st.tick[k]) for k in unrecorded}, rate)
        for k, e in unrecorded.items():
            if int(st.tick[k]) in seen:
                p_m, q_m = seen[int(st.tick[k])]
                p_ref[k], R_ref[k], ok[k] = p_m + e[:3], so3_exp(e[3:]) @ quat_to_rot(q_m), True
    e_p = np.linalg.norm(st.p_W - p_ref, axis=1)
    e_r = np.zeros(len(st.t))
    for k in range(len(st.t)):
        if ok[k]:
            e_r[k] = math.degrees(np.linalg.norm(so3_log(R_ref[k] @ quat_to_rot(st.q_WL[k]).T)))
    return st.t, np.where(ok, e_p, np.nan), np.where(ok, e_r, np.nan), ok, len(unrecorded)


def anchor_errors(run: RunLog) -> dict[int, tuple[Array, Array]]:
    """Per UAV: (t, |a_true - a_ref|) [s], [m] over the ticks that have both."""
    st = run.state_true
    out: dict[int, tuple[Array, Array]] = {}
    if st is None:
        return out
    row = {int(k): j for j, k in enumerate(st.tick)}
    for i, refs in sorted(run.anchor_ref.items()):
        ts, es = [], []
        for k, a_ref in sorted(refs.items()):
            j = row.get(k)
            if j is not None and i < st.a_W.shape[1]:
                ts.append(st.t[j])
                es.append(float(np.linalg.norm(st.a_W[j, i] - a_ref)))
        out[i] = (np.array(ts), np.array(es))
    return out


def latencies_ms(run: RunLog) -> Array:
    """State -> last command latency per complete tick [ms]: as the simulator measured it
    (``/sim/applied_commands``) or, without that topic, from the recorder's receive times."""
    measured = [v for v in run.latency_s.values() if v >= 0.0]
    if measured:  # none (-1) only if no tick completed: then receive times if recorded
        return 1e3 * np.array(measured)
    st = run.state_true
    if st is None or not run.command_log_ns:
        return np.zeros(0)
    m = st.a_W.shape[1]
    out = []
    for k, ns_state in zip(st.tick, st.log_ns):
        cmds = run.command_log_ns.get(int(k))
        if cmds and len(cmds) == m:
            out.append((max(cmds.values()) - int(ns_state)) * 1e-6)
    return np.array(out)


RECOVERY_BOUND_M = 5e-3  # [m] payload position error under which a run is back from a fault
SETTLED_S = 1.0          # [s, sim] the last stretch of a run whose error says it settled


def _int_or_none(v: str | None) -> int | None:
    return int(v) if v is not None and v.strip().lstrip("-").isdigit() else None


def cable_events(run: RunLog) -> dict[str, Any]:
    """Slack/taut events and simulated tensions of the cables (module docstring)."""
    st = run.state_true
    out: dict[str, Any] = {"slack_events": 0, "taut_events": 0, "slack_uav_ticks": 0,
                           "cable_tension_min_N": None, "cable_tension_max_N": None,
                           "sim_slack_events": _int_or_none(run.sim_diagnostics.get("slack_events")),
                           "sim_taut_events": _int_or_none(run.sim_diagnostics.get("taut_events"))}
    if st is not None and len(st.t) > 1:
        out["slack_events"] = int(np.sum(st.taut[:-1] & ~st.taut[1:]))
        out["taut_events"] = int(np.sum(~st.taut[:-1] & st.taut[1:]))
    if st is not None and len(st.t):
        out["slack_uav_ticks"] = int(np.sum(~st.taut))
        out["cable_tension_min_N"], out["cable_tension_max_N"] = _min(st.tension.ravel()), _max(st.tension.ravel())
    return out


def thrust_loss_window(run: RunLog) -> tuple[int, float, float] | None:
    """(UAV, start [s], end [s]) of the run's thrust-loss fault, None without one."""
    d = run.sim_diagnostics
    try:
        uav = int(d.get("thrust_loss_uav", "-1"))
        lo, hi = (float(x) for x in d["thrust_loss_window_s"].split(","))
    except (KeyError, ValueError):
        return None
    return (uav, lo, hi) if uav >= 0 and math.isfinite(lo) and math.isfinite(hi) else None


def thrust_loss_recovery(run: RunLog, t: Array, e_p: Array, ok: Array,
                         bound_m: float = RECOVERY_BOUND_M) -> dict[str, Any] | None:
    """The run's thrust loss and the payload's recovery from it (module docstring); None
    without a thrust loss. ``t, e_p, ok`` as from :func:`tracking_errors`."""
    fault = thrust_loss_window(run)
    if fault is None:
        return None
    uav, lo, hi = fault
    sel = ok & np.isfinite(e_p)
    out: dict[str, Any] = {"uav": uav, "window_s": [lo, hi], "bound_m": bound_m, "recovery_s": None,
                           "max_err_m": _max(e_p[sel & (t >= lo - 1e-9)]),
                           "settled_err_m": None}
    idx = np.nonzero(sel & (t >= hi - 1e-9))[0]
    if len(idx) == 0:
        return out
    bad = e_p[idx] > bound_m
    if not bad[-1]:
        j = np.nonzero(bad)[0]
        out["recovery_s"] = 0.0 if len(j) == 0 else float(t[idx[j[-1] + 1]] - hi)
    if t[idx[-1]] - t[idx[0]] >= SETTLED_S:
        out["settled_err_m"] = _max(e_p[idx][t[idx] >= t[idx[-1]] - SETTLED_S])
    return out


def _max(a: Array) -> float | None:
    a = a[np.isfinite(a)] if a.size else a
    return float(a.max()) if a.size else None


def _min(a: Array) -> float | None:
    a = a[np.isfinite(a)] if a.size else a
    return float(a.min()) if a.size else None


def summarize(run: RunLog, warmup_s: float = 1.0) -> dict[str, Any]:
    """The summary figures of a run (see module docstring); JSON-serialisable."""
    st = run.state_true
    scenario = metadata_value(run, "run", "scenario")
    t, e_p, e_r, ok, unrecorded = _tracking(run)
    t0 = float(t[ok][0]) + warmup_s if ok.any() else math.inf
    sel = ok & (t >= t0)
    anchors = anchor_errors(run)
    anchor_max = [v for v in (_max(e[ts >= t0]) for ts, e in anchors.values()) if v is not None]
    lat = latencies_ms(run)
    sim_seconds = float(st.t[-1] - st.t[0]) if st is not None and len(st.t) > 1 else 0.0
    wall = float(st.log_ns[-1] - st.log_ns[0]) * 1e-9 if st is not None and len(st.t) > 1 else 0.0
    cables = cable_events(run)
    ten_sel = run.ten_t >= t0 if len(run.ten_t) else np.zeros(0, dtype=bool)
    ten = run.tension[ten_sel] if len(run.ten_t) else np.zeros((0, 0))
    base = run.tension_baseline[ten_sel] if len(run.ten_t) else np.zeros((0, 0))
    t_min = float(run.t_min.min()) if run.t_min.size else None
    t_max = float(run.t_max.max()) if run.t_max.size else None
    ten_min, ten_max = _min(ten.ravel()), _max(ten.ravel())
    rate = metadata_value(run, "run", "control_rate_hz")
    if rate is None and st is not None and len(st.t) > 2:
        rate = float(1.0 / np.median(np.diff(st.t)))
    summary: dict[str, Any] = {
        "scenario": scenario,
        "file": run.path.name,
        "sim_seconds": sim_seconds,
        "wall_seconds": wall,
        "warmup_s": warmup_s,
        "max_pos_err_m": _max(e_p[sel]),
        "max_rot_err_deg": _max(e_r[sel]),
        # ticks whose followed reference the recorder missed (their error is rebuilt from the
        # controller's own pose error, see tracking_errors): a recording gap, stated
        "reference_unrecorded_ticks": unrecorded,
        "max_anchor_err_m": max(anchor_max) if anchor_max else None,
        "payload_drift_m": _max(e_p[sel]),
        "tension_min_N": ten_min,
        "tension_max_N": ten_max,
        "baseline_tension_min_N": _min(base.ravel()),
        "baseline_tension_max_N": _max(base.ravel()),
        "t_min_N": t_min,
        "t_max_N": t_max,
        "tension_margin_N": (
            min(ten_min - t_min, t_max - ten_max)
            if None not in (ten_min, ten_max, t_min, t_max) else None
        ),
        "ticks_outside_bounds": int(
            np.sum(np.any((ten < run.t_min - 1e-6) | (ten > run.t_max + 1e-6), axis=1))
        ) if ten.size else 0,
        "baseline_ticks_below_t_min": int(np.sum(np.any(base < run.t_min - 1e-9, axis=1)))
        if base.size else 0,
        "tension_status_counts": {str(int(s)): int(c) for s, c in zip(*np.unique(run.ten_status, return_counts=True))},
        **cables,
        "thrust_loss": thrust_loss_recovery(run, t, e_p, ok),
        "rtf": sim_seconds / wall if wall > 0 else None,
        "control_rate_hz": rate,
        "processes": metadata_value(run, "run", "processes"),
        "mode": metadata_value(run, "run", "mode"),
        "latency_ms": {
            "median": float(np.median(lat)) if lat.size else None,
            "p99": float(np.percentile(lat, 99)) if lat.size else None,
        },
        "ticks": int(len(st.t)) if st is not None else 0,
        "sim_diagnostics": {k: run.sim_diagnostics[k] for k in (
            "lockstep_timeouts", "realtime_overruns", "realtime_missed_ticks",
            "rejected_total", "stale_events") if k in run.sim_diagnostics},
        "topics": run.topics,
        "rejected_messages": run.rejected,
        "publishers": {t: p for t, p in run.publishers.items() if len(p) > 1 and t in CONTROL_TOPICS},
        "notes": _notes(run, ok),
    }
    return summary


# The topics the figures come from (a second publisher on /rosout or a diagnostics topic is
# no news; one on these is).
CONTROL_TOPICS = frozenset({"/sim/state", "/sim/state_true", "/payload/reference", "/tensions",
                            "/anchor_references", "/sim/applied_commands", "/internal_motion"})


def _notes(run: RunLog, ok: Array) -> list[str]:
    """Why figures are missing or to be read with care (plain sentences)."""
    notes = []
    st = run.state_true
    if st is not None and len(st.t) and len(run.ref_t) and not ok.any():
        notes.append(
            f"no payload reference is stamped within the run's sim time ({st.t[0]:.2f}-"
            f"{st.t[-1]:.2f} s; references {run.ref_t[0]:.2f}-{run.ref_t[-1]:.2f} s): was "
            "teleop_node started without -p use_sim_time:=true?")
    for topic, nodes in sorted(run.publishers.items()):
        if len(nodes) > 1 and topic in CONTROL_TOPICS:
            notes.append(f"{topic} had {len(nodes)} publishers ({', '.join(nodes)}); a "
                         "recording does not say which sent a message: every accepted one is "
                         "used, as the controllers use it")
    return notes


def rejected_text(rejected: dict[str, dict[str, int]]) -> str:
    """'/payload/reference 300 (nonfinite 150, quaternion 150)' per topic, or 'none'."""
    if not rejected:
        return "none"
    return "; ".join(
        f"{t} {sum(r.values())} (" + ", ".join(f"{k} {n}" for k, n in sorted(r.items())) + ")"
        for t, r in sorted(rejected.items()))


def write_figures(run: RunLog, prefix: Path) -> list[Path]:
    """PNG figures like paper 1's Figs. 3-4; returns the written paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: list[Path] = []
    st = run.state_true
    if st is None:
        return out
    # 3-D trajectories
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*st.p_W.T, "k", lw=2, label="payload")
    for i in range(st.a_W.shape[1]):
        ax.plot(*st.a_W[:, i].T, lw=0.8, label=f"UAV {i}" if i < 8 else None)
    if len(run.ref_p):
        ax.plot(*run.ref_p.T, "k:", lw=1, label="payload reference")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("Trajectories (true)")
    out.append(prefix.with_name(prefix.name + ".trajectories.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    # tracking errors
    t, e_p, e_r, _ = tracking_errors(run)
    anchors = anchor_errors(run)
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(t, 1e3 * e_p)
    axs[0].set_ylabel("payload pos. err. [mm]")
    axs[1].plot(t, e_r)
    axs[1].set_ylabel("payload rot. err. [deg]")
    for i, (ts, es) in anchors.items():
        axs[2].plot(ts, 1e3 * es, lw=0.8, label=f"UAV {i}")
    axs[2].set_ylabel("anchor err. [mm]")
    axs[2].set_xlabel("sim time [s]")
    fault = thrust_loss_window(run)
    if fault is not None:
        for a in axs:
            a.axvspan(fault[1], fault[2], color="r", alpha=0.15, lw=0)
        axs[0].set_title(f"UAV {fault[0]} without thrust in the shaded window", fontsize=9)
    if anchors:
        axs[2].legend(fontsize=6, ncol=4)
    for a in axs:
        a.grid(alpha=0.3)
    out.append(prefix.with_name(prefix.name + ".errors.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    # tensions: distribution vs baseline (paper Fig. 4f vs 4i)
    fig, axs = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    panels = ((run.tension, "desired t_d, distribution (26) [N]"),
              (run.tension_baseline, "baseline lambda = 0 [N]"),
              (st.tension, "simulated cable tension [N]"))
    for a, (data, label) in zip(axs, panels):
        tt = st.t if data is st.tension else run.ten_t
        if data.size:
            a.plot(tt, data, lw=0.8)
        if run.t_min.size:
            a.axhline(float(run.t_min.min()), color="k", ls="--", lw=1)
            a.axhline(float(run.t_max.max()), color="k", ls=":", lw=1)
        a.set_ylabel(label, fontsize=8)
        a.grid(alpha=0.3)
    axs[-1].set_xlabel("sim time [s]")
    out.append(prefix.with_name(prefix.name + ".tensions.png"))
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def _scheduling_text(sched: dict[str, str] | None) -> str:
    """", scheduling default x14, nice:-10 x1" from run_scenario's {process: policy}."""
    if not sched:
        return ""
    counts: dict[str, int] = {}
    for v in sched.values():
        counts[v or "default"] = counts.get(v or "default", 0) + 1
    return ", scheduling " + ", ".join(f"{k} x{n}" for k, n in sorted(counts.items()))


def format_table(s: dict[str, Any]) -> str:
    """Human-readable summary table."""
    rows = table_rows(s)
    w = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)


def _events_text(s: dict[str, Any]) -> str:
    """"3 / 3 between ticks, 5 / 5 in the physics steps, 21 UAV-ticks slack"."""
    text = f"{s['slack_events']} / {s.get('taut_events', 'n/a')} between ticks"
    if s.get("sim_slack_events") is not None:
        text += f", {s['sim_slack_events']} / {s.get('sim_taut_events')} in the physics steps"
    return text + (f", {s['slack_uav_ticks']} UAV-ticks slack" if s.get("slack_uav_ticks") else "")


def _thrust_loss_text(tl: dict[str, Any]) -> str:
    lo, hi = tl["window_s"]
    head = f"UAV {tl['uav']} on [{lo:g}, {hi:g}) s: "
    mm = lambda v: "n/a" if v is None else f"{1e3 * v:.2f} mm"  # noqa: E731
    rec = (f"back under {mm(tl['bound_m'])} {tl['recovery_s']:.2f} s after the restore"
           if tl.get("recovery_s") is not None else f"NOT back under {mm(tl['bound_m'])} by the end")
    return head + rec + f" (max {mm(tl.get('max_err_m'))}, last {SETTLED_S:g} s {mm(tl.get('settled_err_m'))})"


def table_rows(s: dict[str, Any]) -> list[tuple[str, str]]:
    """(label, value text) rows of the summary table (also the HTML page and --compare)."""

    def f(v: Any, scale: float = 1.0, unit: str = "", nd: int = 3) -> str:
        if v is None or not math.isfinite(v):
            return "n/a"
        return f"{v * scale:.{nd}f}{unit}"

    lat = s.get("latency_ms") or {}
    rows = [
        ("scenario", str(s.get("scenario"))),
        ("sim time", f(s["sim_seconds"], unit=" s", nd=1)),
        ("real-time factor (first to last state)", f(s["rtf"], nd=2)),
        ("control rate", f(s["control_rate_hz"], unit=" Hz", nd=0)),
        ("processes", str(s.get("processes")) + _scheduling_text(s.get("scheduling"))),
        ("max payload position error", f(s["max_pos_err_m"], 1e3, " mm", 2)),
        ("max payload orientation error", f(s["max_rot_err_deg"], unit=" deg", nd=3)),
        ("max UAV anchor error", f(s["max_anchor_err_m"], 1e3, " mm", 2)),
        ("desired tensions [min, max]", f"[{f(s['tension_min_N'], nd=2)}, {f(s['tension_max_N'], nd=2)}] N"),
        ("bounds [t_min, t_max]", f"[{f(s['t_min_N'], nd=2)}, {f(s['t_max_N'], nd=2)}] N"),
        ("margin to bounds", f(s["tension_margin_N"], unit=" N", nd=2)),
        ("baseline (lambda=0) min tension", f(s["baseline_tension_min_N"], unit=" N", nd=2)),
        ("baseline ticks below t_min", str(s["baseline_ticks_below_t_min"])),
        ("slack / taut events", _events_text(s)),
        ("simulated cable tensions [min, max]",
         f"[{f(s.get('cable_tension_min_N'), nd=2)}, {f(s.get('cable_tension_max_N'), nd=2)}] N"),
        *([("thrust loss", _thrust_loss_text(s["thrust_loss"]))] if s.get("thrust_loss") else []),
        ("sim diagnostics", ", ".join(f"{k} {v}" for k, v in s["sim_diagnostics"].items())),
        ("latency state->last command", f"median {f(lat.get('median'), nd=2)} ms, p99 {f(lat.get('p99'), nd=2)} ms"),
        ("rejected messages (not used)", rejected_text(s.get("rejected_messages") or {})),
        *([("references not recorded", f"{s['reference_unrecorded_ticks']} ticks followed a reference the "
            "recorder did not get (error from the controller's own pose error there)")]
          if s.get("reference_unrecorded_ticks") else []),
    ]
    rows += [("note", n) for n in s.get("notes") or []]
    return rows


def report(path: Path, figures: bool = True, warmup_s: float = 1.0) -> dict[str, Any]:
    """Summarise one run: writes ``<run>.summary.json`` (and PNGs); returns the summary."""
    run = load_run(path)
    s = summarize(run, warmup_s=warmup_s)
    stem = path.with_suffix("")
    if figures:
        s["figures"] = [str(p.name) for p in write_figures(run, stem)]
    summary_path = stem.with_name(stem.name + ".summary.json")
    summary_path.write_text(json.dumps(s, indent=2, sort_keys=True))
    latest = path.parent / "latest.summary.json"
    latest.write_text(json.dumps(s, indent=2, sort_keys=True))
    return s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ct_report", description=__doc__.split("\n")[0])
    ap.add_argument("mcap", type=Path, nargs="?", help="recorded run (.mcap)")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"),
                    help="two runs side by side (A.vs.B.compare.json, with --html a page)")
    ap.add_argument("--html", action="store_true",
                    help="also write a self-contained HTML page (RUN.html, A.vs.B.html)")
    ap.add_argument("--no-figures", action="store_true", help="summary only")
    ap.add_argument("--warmup", type=float, default=1.0, help="seconds excluded from maxima")
    ap.add_argument("--animate", nargs="?", const="gif", choices=("gif", "mp4"),
                    help="also write a 3-D animation of /sim/markers, RUN.animation.gif (or mp4, "
                         "with ffmpeg): cable_transport_tools.animate")
    args = ap.parse_args(argv)
    if (args.mcap is None) == (args.compare is None):
        ap.error("give one RUN.mcap, or --compare A.mcap B.mcap")
    try:
        if args.compare:
            return _compare_main(args)
        check_recording(args.mcap)
        try:
            s = report(args.mcap, figures=not args.no_figures, warmup_s=args.warmup)
            if args.html:
                from .compare import write_html

                page = write_html(args.mcap, args.mcap.with_suffix(".html"), args.warmup)
            if args.animate:
                from .animate import animate

                movie = animate(args.mcap, fmt=args.animate)
        except READ_ERRORS as err:
            raise damaged(args.mcap, err) from None
    except RecordingError as err:
        print(f"ct_report: {err}", file=sys.stderr)
        return 1
    print(format_table(s))
    if args.html:
        print(f"  page: {page}")
    if args.animate:
        print(f"  animation: {movie}")
    return 0


def _compare_main(args: argparse.Namespace) -> int:
    from .compare import compare, format_compare, json_safe, write_compare_html

    a, b = args.compare
    for p in (a, b):
        check_recording(p)
    try:
        c = compare(a, b, args.warmup)
        stem = f"{a.with_suffix('').name}.vs.{b.with_suffix('').name}"
        a.with_name(stem + ".compare.json").write_text(
            json.dumps(json_safe(c), indent=2, sort_keys=True))
        page = write_compare_html(c, a.with_name(stem + ".html")) if args.html else None
    except READ_ERRORS as err:
        raise damaged(f"{a} or {b}", err) from None
    print(format_compare(c))
    if page is not None:
        print(f"  page: {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
