"""Scenarios: a YAML file naming the run's duration, clocks, noise, pilot script and per-node
parameters, and the process list that runs it (every node its own process, or the
controllers composed into one).

Scenario files live in ``ros_ws/config/scenarios/<name>.yaml`` (installed to
``share/cable_transport_tools/config/scenarios`` by colcon). Schema::

    name: B_pilot                  # required, used in file names
    description: "..."
    duration_s: 125.0              # simulated seconds
    control_rate_hz: 100           # graph rate (sim_node advances one period per tick)
    mode: lockstep                 # or realtime
    joy_script: pilot_session.yaml # joy_player script, relative to the config directory
    params:                        # per-executable ROS parameters (override the YAMLs)
      sim_node: {...}              # e.g. the faults disturbance_force / disturbance_window_s,
                                   # thrust_loss_uav / thrust_loss_window_s (C_thrust_loss)
      tension_distributor: {solver: fast}
    plan:                          # paper 2 (UAVs + ground robots): plan first, then fly it
      problem: case1               # ct_plan's case1 | case2 | a problem YAML
      grid: [609, 81]              # optional overrides of the problem
      phiddot_max: 1.0
    team_config: ...               # with plan: the simulator-schema team (its initial state is
                                   # replaced by the plan's start)

With ``plan``, ct_demo plans (cable_transport_tools.hetero_run), and the graph runs
plan_follower instead of teleop_node, the tension distributor in hetero mode, anchor_reference
with the planned formation, one ground_controller per ground robot, and sim_node with
ground_lockstep.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from cable_transport.errors import ConfigError

from .node_params import check_params, executable_params
from .procs import executable, ros_args

CONTROLLER_EXES = ("task_space_controller", "tension_distributor", "anchor_reference")
_KEYS = {"name", "description", "duration_s", "control_rate_hz", "mode", "joy_script",
         "params", "num_uavs", "team_config", "plan"}


_STEM = re.compile(r"[A-Za-z0-9_.-]+")
# executables a scenario's params may address (node_commands and the pilots of ct_demo)
EXECUTABLES = (*CONTROLLER_EXES, "uav_controller", "controller_container", "ground_controller",
               "teleop_node", "joy_player", "plan_follower", "sim_node", "teleop_keyboard", "joy_reader")


def _number(d: Mapping[str, Any], key: str) -> float:
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"scenario.{key}", f"must be a number, got {v!r}")
    return float(v)


def _team_file_exists(cfg: Path, name: str) -> bool:
    """As ct_demo resolves it: the path itself, in the config directory, or a packaged core file."""
    from cable_transport.planning.problem import CONFIG_DIR as CORE_CONFIG_DIR

    p = Path(name)
    return any(c.is_file() for c in (p, cfg / p, Path(CORE_CONFIG_DIR) / p))


def config_dir() -> Path:
    """Directory of parameter YAMLs and scenarios: $CT_CONFIG_DIR, ./ros_ws/config, or the
    colcon share directory of this package."""
    env = os.environ.get("CT_CONFIG_DIR")
    if env:
        return Path(env)
    for base in (Path.cwd(), *Path(__file__).resolve().parents):
        cand = base / "ros_ws" / "config"
        if (cand / "scenarios").is_dir():
            return cand
    import sys

    share = Path(sys.prefix) / "share" / "cable_transport_tools" / "config"
    if share.is_dir():
        return share
    raise ConfigError("config_dir", "no ros_ws/config/scenarios found; set CT_CONFIG_DIR")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see module docstring)."""

    name: str
    description: str
    duration_s: float
    control_rate_hz: float
    mode: str
    joy_script: Path | None
    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    num_uavs: int = 8
    team_config: str = ""
    source: Path | None = None
    plan: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class HeteroFiles:
    """What a planned (paper 2) run needs: the plan file, the team file at the plan's start,
    the allocation weights [gamma_1, gamma_2] and the number of ground robots."""

    plan_file: Path
    team_config: Path
    weights: tuple[float, float]
    num_ground: int


def list_scenarios(cfg: Path | None = None) -> list[str]:
    cfg = cfg or config_dir()
    return sorted(p.stem for p in (cfg / "scenarios").glob("*.yaml"))


def load_scenario(name_or_path: str, cfg: Path | None = None) -> Scenario:
    """Load a scenario by name (``ros_ws/config/scenarios/<name>.yaml``) or path."""
    cfg = cfg or config_dir()
    path = Path(name_or_path)
    if not path.is_file():
        path = cfg / "scenarios" / f"{name_or_path}.yaml"
    if not path.is_file():
        raise ConfigError("scenario", f"unknown scenario {name_or_path!r}; known: {list_scenarios(cfg)}")
    d = yaml.safe_load(path.read_text()) or {}
    if not isinstance(d, dict):
        raise ConfigError("scenario", f"{path} must be a mapping")
    unknown = set(d) - _KEYS
    if unknown:
        raise ConfigError(f"scenario.{sorted(unknown)[0]}", f"unknown field (allowed: {sorted(_KEYS)})")
    for key in ("name", "duration_s", "control_rate_hz"):
        if key not in d:
            raise ConfigError(f"scenario.{key}", "missing")
    name = d["name"]
    if not (isinstance(name, str) and _STEM.fullmatch(name)):
        raise ConfigError("scenario.name", f"must be a file-name stem (letters, digits, _ . -), got {name!r}")
    mode = str(d.get("mode", "lockstep"))
    if mode not in ("lockstep", "realtime"):
        raise ConfigError("scenario.mode", f"must be lockstep or realtime, got {mode!r}")
    duration = _number(d, "duration_s")
    rate = _number(d, "control_rate_hz")
    if not duration > 0:
        raise ConfigError("scenario.duration_s", "must be > 0")
    if not 1.0 <= rate <= 1000.0:
        raise ConfigError("scenario.control_rate_hz", "must be in [1, 1000]")
    num_uavs = d.get("num_uavs", 8)
    if isinstance(num_uavs, bool) or not isinstance(num_uavs, int) or num_uavs < 1:
        raise ConfigError("scenario.num_uavs", f"must be an integer >= 1, got {num_uavs!r}")
    params = d.get("params") or {}
    if not isinstance(params, dict) or not all(isinstance(v, dict) for v in params.values()):
        raise ConfigError("scenario.params", "must map executable names to parameter mappings")
    unknown_exe = sorted(set(params) - set(EXECUTABLES))
    if unknown_exe:
        raise ConfigError(f"scenario.params.{unknown_exe[0]}", f"not an executable of the graph (known: {list(EXECUTABLES)})")
    for exe, ps in params.items():  # as the node would refuse them, before anything starts
        check_params(exe, ps, f"scenario.params.{exe}")
    _check_faults(params.get("sim_node") or {}, duration)
    script = d.get("joy_script")
    if script is not None and not (isinstance(script, str) and (cfg / script).is_file()):
        raise ConfigError("scenario.joy_script", f"no such file {script!r} in {cfg}")
    team_file = d.get("team_config")
    if team_file and not (isinstance(team_file, str) and _team_file_exists(cfg, team_file)):
        raise ConfigError("scenario.team_config", f"no such file {team_file!r} (a path, or in {cfg} or the core's config)")
    plan = d.get("plan")
    if plan is not None:
        plan_problem(plan)
    if plan is not None and script:
        raise ConfigError("scenario.joy_script", "a planned scenario has no pilot")
    return Scenario(
        plan=plan,
        name=str(d["name"]),
        description=str(d.get("description", "")),
        duration_s=duration,
        control_rate_hz=rate,
        mode=mode,
        joy_script=(cfg / script) if script else None,
        params=params,
        num_uavs=num_uavs,
        team_config=str(d.get("team_config", "") or ""),
        source=path,
    )


PLAN_KEYS = ("problem", "grid", "phiddot_max")


def plan_problem(plan: Any) -> Any:
    """The PlanProblem a scenario's ``plan`` entry asks for (ct_plan's problem with the
    entry's grid and phiddot_max), checked as ct_demo will plan it; ConfigError
    ``scenario.plan.<key>`` otherwise."""
    from dataclasses import replace

    from cable_transport.planning.problem import load_problem

    if not isinstance(plan, dict):
        raise ConfigError("scenario.plan", f"must be a mapping with problem (and optional grid, phiddot_max), got {plan!r}")
    unknown = sorted(set(plan) - set(PLAN_KEYS))
    if unknown:
        raise ConfigError(f"scenario.plan.{unknown[0]}", f"unknown field (allowed: {sorted(PLAN_KEYS)})")
    if "problem" not in plan:
        raise ConfigError("scenario.plan.problem", "missing (ct_plan's case1, case2 or a problem YAML)")
    problem = plan["problem"]
    if not isinstance(problem, str) or not problem:
        raise ConfigError("scenario.plan.problem", f"must be case1, case2 or the path of a problem YAML, got {problem!r}")
    try:
        prob = load_problem(problem)
    except ConfigError as exc:
        raise ConfigError("scenario.plan.problem", f"{problem}: {exc}") from None
    if "grid" in plan:
        grid = plan["grid"]
        if not (isinstance(grid, list) and len(grid) == 2
                and all(isinstance(n, int) and not isinstance(n, bool) for n in grid)):
            raise ConfigError("scenario.plan.grid", f"needs two integers [n_phi, n_phidot], got {grid!r}")
        try:
            prob = prob.with_grid(*grid)
        except ConfigError as exc:
            raise ConfigError("scenario.plan.grid", exc.message) from None
    if "phiddot_max" in plan and plan["phiddot_max"] is None:  # null: no bound (the problem's dropped)
        prob = replace(prob, phiddot_max=None)
    elif "phiddot_max" in plan:
        pdd = plan["phiddot_max"]
        if isinstance(pdd, bool) or not isinstance(pdd, (int, float)) or not math.isfinite(pdd) or not pdd > 0:
            raise ConfigError("scenario.plan.phiddot_max", f"must be a number > 0 [rad/s^2] (or null: no bound), got {pdd!r}")
        try:
            prob = replace(prob, phiddot_max=float(pdd))
        except ConfigError as exc:
            raise ConfigError("scenario.plan.phiddot_max", exc.message) from None
    return prob


def _check_faults(sim: Mapping[str, Any], duration_s: float) -> None:
    """A scenario's sim_node fault windows are [start, end] pairs that start inside the run
    (sim_node validates the rest at start-up, naming the parameter)."""
    for name, on in (("thrust_loss_window_s", int(sim.get("thrust_loss_uav", -1)) >= 0),
                     ("disturbance_window_s", any(float(x) != 0.0 for x in sim.get("disturbance_force", []) or []))):
        if name not in sim:
            if on:
                raise ConfigError(f"scenario.params.sim_node.{name}", "missing (the fault needs its window)")
            continue
        w = sim[name]
        if not (isinstance(w, list) and len(w) == 2 and all(isinstance(x, (int, float)) for x in w)
                and w[0] <= w[1]):
            raise ConfigError(f"scenario.params.sim_node.{name}", f"must be [start, end] in s with start <= end, got {w!r}")
        if on and not w[0] < duration_s:
            raise ConfigError(f"scenario.params.sim_node.{name}", f"starts at {w[0]} s, after the run ({duration_s} s)")


HETERO_PARAMS = {  # per executable, in planned (paper 2) runs; the scenario's params override
    "anchor_reference": {"formation_source": "planned"},
    "sim_node": {"ground_lockstep": True},
}


def _files(cfg: Path, *names: str) -> list[Path]:
    return [cfg / n for n in names if (cfg / n).is_file()]


# Real-time runs: every control-path subscription keeps only the newest sample, and the
# controllers scale their outer-loop gains for commands up to REALTIME_LATENCY_BUDGET_S late
# (cable_transport.control.rate_gains; lockstep keeps the team's gains). Before, a fixed 6 rad/s
# UAV loop stood for that at every rate. 30 ms: the state -> command latency's p99 on this
# machine under load (bench/trace_realtime.py: 12-33 ms at 50 Hz, 17-23 ms at 100 Hz with two
# other test suites running), i.e. three ticks at 100 Hz and two at 50 Hz.
REALTIME_PARAMS: dict[str, Any] = {"queue_depth": 1}
REALTIME_LATENCY_BUDGET_S = 0.03
REALTIME_GAIN_EXES = ("uav_controller", "task_space_controller", "controller_container")


def node_commands(sc: Scenario, *, composed: bool = False, duration_s: float | None = None,
                  mode: str | None = None, cfg: Path | None = None,
                  hetero: HeteroFiles | None = None) -> list[tuple[str, list[str]]]:
    """(name, argv) of every node process of the scenario, in start order (sim last)."""
    cfg = cfg or config_dir()
    # the controllers reject messages whose stamp is not the sim time of their tick (issue 14)
    common: dict[str, Any] = {"control_rate_hz": float(sc.control_rate_hz)}
    realtime = (mode or sc.mode) == "realtime"
    if sc.plan is not None and hetero is None:
        raise ConfigError("scenario.plan", "a planned scenario needs its plan: run it with ct_demo")
    if sc.plan is not None and composed:
        raise ConfigError("composed", "planned (hetero) scenarios run every node as its own process")
    if hetero is not None:
        common["team_config"] = str(hetero.team_config)
    elif sc.team_config:
        team = Path(sc.team_config)
        common["team_config"] = str(team if team.is_absolute() else cfg / team)

    def args(exe: str, files: list[Path], extra: Mapping[str, Any] | None = None,
             remaps: Mapping[str, str] | None = None) -> list[str]:
        rt: dict[str, Any] = {}
        if realtime and exe in (*CONTROLLER_EXES, "uav_controller", "controller_container", "sim_node"):
            rt = dict(REALTIME_PARAMS)
            if exe in REALTIME_GAIN_EXES:
                rt["latency_budget_s"] = REALTIME_LATENCY_BUDGET_S
        het = HETERO_PARAMS.get(exe, {}) if hetero is not None else {}
        if hetero is not None and exe == "tension_distributor":
            het = {"allocation": "hetero", "hetero_weights": list(hetero.weights)}
        if hetero is not None and exe == "anchor_reference":
            het = {**het, "plan_file": str(hetero.plan_file)}
        declared = executable_params(exe)  # a node refuses an override it does not declare
        p = {**{k: v for k, v in common.items() if k in declared}, **rt, **het, **(extra or {}),
             **sc.params.get(exe, {})}
        return [executable(exe), *ros_args(p, files, remaps=remaps)]

    out: list[tuple[str, list[str]]] = []
    ctl = _files(cfg, "controllers.yaml")
    if composed:
        out.append(("controller_container", args("controller_container", ctl)))
    else:
        for exe in CONTROLLER_EXES:
            out.append((exe, args(exe, ctl)))
        for i in range(sc.num_uavs):
            # node /uav{i}/uav_controller, as in the README, Docker and controller_container
            out.append((f"uav_controller_{i}",
                        args("uav_controller", ctl, {"uav_id": i}, remaps={"__ns": f"/uav{i}"})))
        for j in range(hetero.num_ground if hetero is not None else 0):
            out.append((f"ground_controller_{j}",
                        args("ground_controller", ctl, {"robot_id": j}, remaps={"__ns": f"/ground{j}"})))
    # control_rate_hz: PayloadReference.tick is then the simulator tick (GRAPH_CONTRACT.md)
    if hetero is not None:
        out.append(("plan_follower", args("plan_follower", [], {
            "use_sim_time": True, "control_rate_hz": float(sc.control_rate_hz),
            "plan_file": str(hetero.plan_file)})))
    else:
        out.append(("teleop_node", args("teleop_node", _files(cfg, "teleop.yaml"),
                                        {"use_sim_time": True,
                                         "control_rate_hz": float(sc.control_rate_hz)})))
    if sc.joy_script is not None:
        out.append(("joy_player", args("joy_player", [], {"use_sim_time": True,
                                                           "script": str(sc.joy_script)})))
    # tick 0 waits for the recorder (only it subscribes to /sim/state_true: under load a run's
    # recording started at tick 117) and for both /sim/state subscribers, the task-space
    # controller and the anchor-reference node (the latter once missed tick 0 and set its
    # formation from tick 1, which an open-loop replay from tick 0 then could not reproduce)
    sim_params = {"startup_subscribers": ["/sim/state_true", "/sim/state:2"],
                  "mode": mode or sc.mode, "control_rate_hz": sc.control_rate_hz,
                  "duration_s": float(duration_s if duration_s is not None else sc.duration_s)}
    out.append(("sim_node", args("sim_node", _files(cfg, "sim.yaml"), sim_params)))
    return out
