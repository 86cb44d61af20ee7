"""Fault class 7 (issue 14): bad configuration. Each field of the team, scenario and plan files
and each node parameter, once missing (where it is required) and once wrong (wrong type, NaN,
out of range, wrong length, as applies): the error names the field, the exit code is non-zero,
no traceback.

The cases are generated from the real files and specs, not listed by hand:
- files (team, scenario, plan): every key of the packaged files (plus variants that use the
  optional keys the files do not), and the keys each loader accepts, probed through its own
  "unknown field (allowed: [...])" error; a coverage test fails when a loader accepts a key
  no case exercises;
- node parameters: every entry of sim_node's ``PARAMS``, the controllers' ``ParamSpec`` lists
  (params.py, common.py) and teleop_node's ``_PARAMS`` + joy mapping; the wrong values follow
  each spec's type, range, choices and length.

Levels: ``api`` calls the loader a user calls (ConfigError/ValueError naming the field);
``main`` runs the executable's real ``main(argv)`` in one helper process with the executor's
spin stubbed out (rc != 0, the field named in its output, no exception escaping: exactly what
the console script would do, at ~30 ms a case); ``process`` starts the real executable (rc,
output, no "Traceback"): a representative set by default (~20 starts), every node case under
``CT_FAULTS=full``.

Also per node: one misspelled parameter name (rclpy drops an undeclared override silently; the
nodes refuse it, cable_transport_ros.param_overrides).

Known failures whose fix lies in a file another engineer is editing are xfail (reason names
the file), strictly: a known failure that passes fails the test, so the list stays true.
"""
from __future__ import annotations

import ast
import contextlib
import copy
import io
import json
import math
import os
import re
import subprocess
import sys
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _suite  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CORE_CFG = REPO / "cable_transport" / "cable_transport" / "config"
ROS_CFG = REPO / "ros_ws" / "config"
BIN = Path(sys.prefix) / "bin"
PROC_TIMEOUT_S = 20.0  # [s, wall] a node that has not failed by then accepted the config

ROWS = {"team": "bad config: team file", "scenario": "bad config: scenario file",
        "plan": "bad config: plan file", "sim_node": "bad config: sim_node parameters",
        "controllers": "bad config: controller parameters", "teleop": "bad config: teleop parameters"}
RESULTS: dict[str, list[tuple[str, _suite.Trial]]] = {k: [] for k in ROWS}


# ---------------------------------------------------------------------------------------------
# cases and outcomes
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    family: str
    id: str
    field: str           # what the error must name
    kind: str            # missing | type | nan | range | length | element | file | choice
    level: str           # api | main | process
    spec: Any = field(default=None, compare=False, hash=False)  # level-specific payload


@dataclass
class Outcome:
    named: bool
    nonzero: bool
    traceback: bool
    text: str

    @property
    def ok(self) -> bool:
        return self.named and self.nonzero and not self.traceback


def names(text: str, name: str) -> bool:
    """Does ``text`` name the field ``name`` (as a whole dotted name, not a prefix of another)?"""
    return re.search(r"(?<![\w])" + re.escape(name) + r"(?![\w])", text) is not None


def api_outcome(fn: Callable[[], Any], field_name: str) -> Outcome:
    """A loader call: a ValueError (ConfigError) naming the field is the wanted answer; any
    other exception is a traceback to the user; no exception means it was accepted."""
    try:
        fn()
    except ValueError as exc:
        return Outcome(names(str(exc), field_name), True, False, f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # noqa: BLE001
        return Outcome(names(str(exc), field_name), True, True, f"{type(exc).__name__}: {exc}")
    return Outcome(False, False, False, "accepted")


# ---------------------------------------------------------------------------------------------
# mutating nested YAML documents
# ---------------------------------------------------------------------------------------------
Path_ = tuple  # of str keys / int indices


def dotted(path: Path_) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def norm(path: Path_) -> str:
    """The path with list indices dropped: ``uavs[2].mass`` -> ``uavs[].mass``."""
    return re.sub(r"\[\d+\]", "[]", dotted(path))


def _get(d: Any, path: Path_) -> Any:
    for p in path:
        d = d[p]
    return d


def with_value(doc: Any, path: Path_, value: Any) -> Any:
    d = copy.deepcopy(doc)
    _get(d, path[:-1])[path[-1]] = value
    return d


def without(doc: Any, path: Path_) -> Any:
    d = copy.deepcopy(doc)
    del _get(d, path[:-1])[path[-1]]
    return d


def _is_num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def leaves(doc: Mapping, prefix: Path_ = ()) -> Iterable[tuple[Path_, Any]]:
    """Every field: sections (mappings) and their keys; of a list of mappings, the last item's
    keys (the index must appear in the error)."""
    for k, v in doc.items():
        p = (*prefix, k)
        yield p, v
        if isinstance(v, Mapping):
            yield from leaves(v, p)
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            yield from leaves(v[-1], (*p, len(v) - 1))


def sections(doc: Mapping, prefix: Path_ = ()) -> Iterable[Path_]:
    """Paths of every mapping in ``doc`` (the root too), for probing the allowed keys."""
    yield prefix
    for p, v in leaves(doc, prefix):
        if isinstance(v, Mapping):
            yield p
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            yield (*p, len(v) - 1)


def generic_wrong(value: Any, *, no_length: bool = False) -> list[tuple[str, Any]]:
    """Wrong values that are wrong for any field of this value's shape."""
    if isinstance(value, (Mapping, bool)):
        return [("type", "abc")]
    if _is_num(value):
        return [("type", "abc"), ("nan", math.nan)]
    if isinstance(value, list) and value and all(isinstance(x, Mapping) for x in value):
        return [("type", "abc")]
    if isinstance(value, list) and value and all(_is_num(x) for x in value):
        out = [("type", "abc"), ("nan", [math.nan, *value[1:]]), ("element", ["abc", *value[1:]])]
        if not no_length:
            out.append(("length", value[:-1] if len(value) > 1 else [*value, *value]))
        return out
    if isinstance(value, list) and value and all(isinstance(x, list) for x in value):
        row = value[0]
        return [("type", "abc"), ("nan", [[math.nan, *row[1:]], *value[1:]]),
                ("element", [["abc", *row[1:]], *value[1:]]), ("length", [row[:-1], *value[1:]])]
    return []


def allowed_from(msg: str) -> set[str]:
    """The key list of a loader's "unknown field" error."""
    m = re.search(r"(?:allowed: |fields )(\[[^\]]*\])", msg)
    if m:
        return set(ast.literal_eval(m.group(1)))
    m = re.search(r"with (.+)$", msg)
    if m:
        return set(re.findall(r"[A-Za-z_][\w]*", m.group(1))) - {"and", "optional"}
    raise AssertionError(f"no key list in {msg!r}")


def probe_allowed(load: Callable[[Any], Any], doc: Mapping) -> dict[str, set[str]]:
    """{normalized section path: keys the loader accepts there}, from its own errors."""
    out: dict[str, set[str]] = {}
    for sec in sections(doc):
        if sec[:1] == ("params",):
            continue  # a scenario's node parameters: the node families
        bad = copy.deepcopy(doc)
        _get(bad, sec)["zz_probe"] = 1
        try:
            load(bad)
        except ValueError as exc:  # naming the unknown key is checked by the "unknown" cases
            out[norm(sec)] = allowed_from(str(exc))
            continue
        raise AssertionError(f"{dotted(sec) or '<root>'}: unknown key zz_probe accepted")
    return out


def file_cases(family: str, docs: Mapping[str, Mapping], required: set[str],
               extra_wrong: Mapping[str, list[tuple[str, Any]]], *, no_length: set[str] = frozenset(),
               no_wrong: set[str] = frozenset()) -> list[Case]:
    """missing (required fields) and wrong cases of every field of ``docs`` ({variant: doc}),
    each normalized field once (from the first variant that has it)."""
    cases: list[Case] = []
    seen: set[str] = set()
    for variant, doc in docs.items():
        for sec in sections(doc):
            if sec[:1] == ("params",) or f"{norm(sec)}.zz_unknown" in seen:
                continue
            seen.add(f"{norm(sec)}.zz_unknown")
            path = (*sec, "zz_unknown")
            cases.append(Case(family, f"{dotted(path)} unknown key", dotted(path), "unknown", "api",
                              (variant, path, 1.0)))
        for path, value in leaves(doc):
            key = norm(path)
            if key in seen:
                continue
            seen.add(key)
            name = dotted(path)
            if key in required:
                cases.append(Case(family, f"{name} missing", name, "missing", "api", (variant, path, None)))
            if key in no_wrong:
                continue
            lookup = re.sub(r"^uavs\[\]\.", "uav.", key)  # uavs[i] items: the uav template's values
            wrong = [*generic_wrong(value, no_length=key in no_length),
                     *extra_wrong.get(key, extra_wrong.get(lookup, []))]
            for kind, bad in {json.dumps(b, allow_nan=True): (k, b) for k, b in wrong}.values():
                cases.append(Case(family, f"{name} {kind} {_short(bad)}", name, kind, "api",
                                  (variant, path, bad)))
    return cases


def _short(v: Any) -> str:
    s = json.dumps(v, allow_nan=True) if not isinstance(v, str) else repr(v)
    return s if len(s) <= 24 else s[:21] + "..."


def mutated(doc: Mapping, path: Path_, bad: Any) -> Any:
    return without(doc, path) if bad is None else with_value(doc, path, bad)


# ---------------------------------------------------------------------------------------------
# family: team file (cable_transport.model.load_team)
# ---------------------------------------------------------------------------------------------
def _yaml(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def team_docs() -> dict[str, dict]:
    base = _yaml(CORE_CFG / "default_team.yaml")
    listed = copy.deepcopy(base)  # per-UAV list instead of the template
    template = listed.pop("uav")
    listed["uavs"] = [copy.deepcopy(template) for _ in base["payload"]["attachments"]]
    generated = copy.deepcopy(base)  # directions generated from tilt/twist, axes given
    del generated["initial"]["cable_directions"]
    generated["initial"].update(cable_tilt_deg=20.0, cable_twist_deg=30.0)
    generated["task_axes"] = [0, 1, 2, 3, 4, 5]
    ground = _yaml(CORE_CFG / "hetero_sec4_sim.yaml")
    ground["ground_robots"][-1]["damping"] = [0.0] * 6
    return {"default_team": base, "uavs_list": listed, "generated": generated, "hetero_sec4_sim": ground}


TEAM_REQUIRED = {"uavs", "ground_robots", "payload", "payload.mass", "payload.inertia", "payload.attachments", "uav", "uav.mass",
                 "uav.inertia", "uavs[].mass", "uavs[].inertia", "cables", "cables.length", "tension_bounds",
                 "tension_bounds.t_min", "tension_bounds.t_max", "ground_robots[].inertia",
                 "ground_robots[].grasp"}
_GAIN_BAD = lambda n: [("range", [0.0] * n), ("range", [-1.0] * n)]  # noqa: E731
TEAM_WRONG: dict[str, list[tuple[str, Any]]] = {
    "payload.mass": [("range", 0.0), ("range", -3.0)],
    "payload.inertia": [("range", [0.1, -0.1, 0.18]), ("range", [[0.1, 0.05, 0], [0, 0.1, 0], [0, 0, 0.18]])],
    "payload.attachments": [("range", [[0.3, 0.3, 0.1], [0.3, 0.3, 0.1]])],
    "uav.mass": [("range", 0.0)],
    "uav.inertia": [("range", [0.01, 0.0, 0.018])],
    "uav.thrust_min": [("range", -1.0), ("range", 100.0)],
    "uav.thrust_max": [("range", 0.0)],
    "uav.torque_max": [("range", [1.0, -1.0, 0.3])],
    "uav.motor_time_constant": [("range", -0.1)],
    "cables.length": [("range", 0.0), ("range", [1.0, 1.0])],
    "tension_bounds.t_min": [("range", -1.0), ("range", 20.0)],
    "tension_bounds.t_max": [("range", 0.1)],
    "gains.K1": _GAIN_BAD(6), "gains.K2": _GAIN_BAD(6), "gains.k1": _GAIN_BAD(3), "gains.k2": _GAIN_BAD(3),
    "gains.kp_att": _GAIN_BAD(3), "gains.kd_att": _GAIN_BAD(3),
    "gravity": [("range", -9.81)],
    "initial.cable_directions": [("range", [[0.0, 0.0, 0.0]] + [[0.0, 0.0, 1.0]] * 7)],
    "initial.cable_tilt_deg": [("range", math.inf)],
    "initial.cable_twist_deg": [("range", math.inf)],
    "task_axes": [("range", [0, 1, 7]), ("range", [0, 0, 1]), ("range", [])],
    "ground_robots[].inertia": [("range", [1, 1, 1, 1, 1, -1])],
    "ground_robots[].damping": [("range", [0, 0, 0, 0, 0, -1])],
}


def load_team_doc(d: Any) -> Any:
    from cable_transport.model import team_from_dict

    return team_from_dict(d)


def team_cases() -> list[Case]:
    return file_cases("team", team_docs(), TEAM_REQUIRED, TEAM_WRONG, no_length={"task_axes"})


# ---------------------------------------------------------------------------------------------
# family: scenario file (cable_transport_tools.scenario.load_scenario)
# ---------------------------------------------------------------------------------------------
def scenario_docs() -> dict[str, dict]:
    pilot = _yaml(ROS_CFG / "scenarios" / "B_pilot.yaml")
    planned = _yaml(ROS_CFG / "scenarios" / "hetero_case1.yaml")
    return {"B_pilot": pilot, "hetero_case1": planned}


SCENARIO_REQUIRED = {"name", "duration_s", "control_rate_hz", "plan.problem"}
SCENARIO_NO_WRONG = {"description"}  # free text: any value is a description
SCENARIO_WRONG: dict[str, list[tuple[str, Any]]] = {
    "name": [("range", ""), ("range", "a/b")],
    "duration_s": [("range", 0.0), ("range", -1.0)],
    "control_rate_hz": [("range", 0.0), ("range", 5000.0)],
    "mode": [("choice", "bogus"), ("type", 5)],
    "joy_script": [("file", "no_such_script.yaml"), ("type", 5)],
    "params": [("type", "abc"), ("type", {"sim_node": "abc"}), ("range", {"no_such_node": {"rate_hz": 1.0}})],
    "num_uavs": [("type", "abc"), ("range", 0), ("range", -1), ("type", 2.5)],
    "team_config": [("file", "no_such_team.yaml"), ("type", 5)],
    "plan": [("type", "abc")],
    "plan.problem": [("file", "no_such_problem"), ("type", 5)],
    "plan.grid": [("type", "abc"), ("length", [609]), ("range", [609, 80])],
    "plan.phiddot_max": [("type", "abc"), ("nan", math.nan), ("range", -1.0)],
}


def load_scenario_doc(d: Any, tmp: Path | None = None) -> Any:
    from cable_transport_tools.scenario import load_scenario

    tmp = tmp or Path(os.environ.get("TMPDIR", "/tmp"))
    path = tmp / f"bad_scenario_{os.getpid()}.yaml"
    path.write_text(yaml.safe_dump(d))
    return load_scenario(str(path), ROS_CFG)


def scenario_param_cases() -> list[Case]:
    """params.<exe>.<name>: each node parameter a scenario sets, wrong once (type), plus a
    misspelled parameter name."""
    out = []
    for variant, doc in scenario_docs().items():
        for exe, ps in (doc.get("params") or {}).items():
            for name, v in ps.items():
                bad = "abc" if not isinstance(v, str) else 5
                path = ("params", exe, name)
                out.append(Case("scenario", f"{dotted(path)} type {_short(bad)}", name, "type", "api",
                                (variant, path, bad)))
            path = ("params", exe, "no_such_param")
            out.append(Case("scenario", f"{dotted(path)} unknown", "no_such_param", "range", "api",
                            (variant, path, 1.0)))
        break  # one variant's params are enough: both scenarios set the same node types
    return out


def scenario_cases() -> list[Case]:
    cases = file_cases("scenario", scenario_docs(), SCENARIO_REQUIRED, SCENARIO_WRONG,
                       no_wrong=SCENARIO_NO_WRONG)
    # params.<exe>[.<name>]: SCENARIO_WRONG["params"] and scenario_param_cases cover them
    cases = [c for c in cases if not (c.spec[1][0] == "params" and len(c.spec[1]) >= 2)]
    return cases + scenario_param_cases()


# ---------------------------------------------------------------------------------------------
# family: plan file (ct_plan: cable_transport.planning.problem.load_problem, with its team)
# ---------------------------------------------------------------------------------------------
def plan_docs() -> dict[str, dict]:
    case1 = _yaml(CORE_CFG / "plan_case1.yaml")
    case1["team"] = str(CORE_CFG / "hetero_sec4.yaml")
    full = copy.deepcopy(case1)  # the optional sections the packaged cases do not use
    full["phi"] = {"min_deg": 3.0, "max": 1.5, "start_deg": 30.0, "end_deg": 30.0}
    full["phidot"] = {"max": 2.0, "start": 0.0, "end": 0.0}
    full["volume"] = {"kind": "force_normalized", "length": 0.3}
    full["phiddot_max"] = 5.0
    full["formation"] = {"azimuth_deg": [0.0, -120.0, 120.0]}
    full["input_bounds"] = {"ground": {"lo": [-30, -30, -30, -5, -5, -5], "hi": [30, 30, 30, 5, 5, 5]}}
    return {"plan_case1": case1, "optional": full}


def hetero_team_docs() -> dict[str, dict]:
    base = _yaml(CORE_CFG / "hetero_sec4.yaml")
    per = copy.deepcopy(base)  # each UAV complete, ground robots with their orientation
    template = per.pop("uav")
    per["uavs"] = [{**copy.deepcopy(template), **u} for u in base["uavs"]]
    per["ground_robots"][0]["R"] = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    per["ground_robots"][1]["rpy_deg"] = [0.0, 0.0, 0.0]
    shared_r = copy.deepcopy(base)  # the last UAV takes r from the shared mapping
    shared_r["uav"]["r"] = shared_r["uavs"][-1].pop("r")
    shared_r["ground_robots"][-1]["R"] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    return {"hetero_sec4": base, "per_uav": per, "shared_r": shared_r}


PLAN_REQUIRED = {"team", "weights", "T", "trajectory", "trajectory.duration", "trajectory.segments[].t0",
                 "trajectory.segments[].t1", "trajectory.segments[].to", "trajectory.rotations[].t0",
                 "trajectory.rotations[].t1", "trajectory.rotations[].axis", "trajectory.rotations[].angle_deg",
                 "trajectory.start", "input_bounds.ground.lo", "input_bounds.ground.hi"}
PLAN_WRONG: dict[str, list[tuple[str, Any]]] = {
    "team": [("file", "no_such_team.yaml"), ("type", 5)],
    "weights": [("range", [-0.1, 0.1, 0.0]), ("range", [0.0, 0.0, 1.0])],
    "volume.kind": [("choice", "bogus"), ("type", 5)],
    "volume.length": [("range", 0.0)],
    "T": [("range", 0.0), ("range", -0.05)],
    "grid": [("range", [1, 161]), ("range", [1217, 160]), ("type", "abc")],
    "name": [("range", "a/b"), ("range", "")],
    "phi.min": [("range", 2.0)],
    "phi.max_deg": [("range", 1.0)],
    "phi.start": [("type", "abc"), ("range", 3.0)],
    "phi.end": [("type", "abc"), ("range", 3.0)],
    "phi.start_deg": [("range", 170.0)],
    "phi.end_deg": [("range", 170.0)],
    "phidot.max": [("range", 0.0)],
    "phidot.start": [("range", 5.0)],
    "phidot.end": [("range", 5.0)],
    "phiddot_max": [("range", 0.0), ("range", 0.01)],
    "formation.azimuth_deg": [("type", "abc")],
    "input_bounds.ground.lo": [("range", [40, 0, 0, 0, 0, 0])],
    "trajectory.duration": [("range", 0.0)],
    "trajectory.rotations[].axis": [("range", [0.0, 0.0, 0.0])],
    "trajectory.segments[].t1": [("range", -1.0)],
}
HETERO_REQUIRED = {"object", "object.mass", "object.inertia", "uavs", "uavs[].r", "ground_robots[].inertia",
                   "ground_robots[].r", "tension_bounds", "tension_bounds.t_min", "tension_bounds.t_max",
                   "uav", "uav.mass", "uav.inertia", "uav.cable_length", "uav.r", "uavs[].mass", "uavs[].inertia",
                   "uavs[].cable_length"}
HETERO_WRONG: dict[str, list[tuple[str, Any]]] = {
    "object.mass": [("range", 0.0)], "object.inertia": [("range", [0.25, -0.25, 0.5])],
    "uav.mass": [("range", 0.0)], "uav.inertia": [("range", [0.007, 0.0, 0.015])],
    "uav.cable_length": [("range", 0.0)],
    "uavs[].mass": [("range", 0.0)], "uavs[].cable_length": [("range", -1.0)],
    "ground_robots[].inertia": [("range", [1, 1, 1, 1, 1, -1])],
    "ground_robots[].R": [("range", [[1, 0, 0], [0, 1, 0], [0, 0, -1]])],
    "tension_bounds.t_min": [("range", -1.0), ("range", 100.0)], "tension_bounds.t_max": [("range", 1.0)],
    "gravity": [("range", -9.81)],
}


def load_plan_doc(d: Any, tmp: Path | None = None) -> Any:
    from cable_transport.planning.problem import load_problem

    tmp = tmp or Path(os.environ.get("TMPDIR", "/tmp"))
    path = tmp / f"bad_plan_{os.getpid()}.yaml"
    path.write_text(yaml.safe_dump(d))
    return load_problem(path)


def load_hetero_doc(d: Any) -> Any:
    from cable_transport.hetero.team import hetero_team_from_dict

    return hetero_team_from_dict(d)


def plan_cases() -> list[Case]:
    cases = file_cases("plan", plan_docs(), PLAN_REQUIRED, PLAN_WRONG)
    path = ("input_bounds", "uav")  # accepted as a key only to say it is not supported
    cases.append(Case("plan", "input_bounds.uav given", "input_bounds.uav", "range", "api",
                      ("optional", path, {"lo": [0.0] * 6, "hi": [1.0] * 6})))
    team = file_cases("plan", hetero_team_docs(), HETERO_REQUIRED, HETERO_WRONG)
    # the team through the plan file: its fields are named team.<field> by nobody; the team's
    # own loader names them (ct_plan prints that message)
    return cases + [Case("plan", f"team file: {c.id}", c.field, c.kind, "api", ("team", *c.spec)) for c in team]


# ---------------------------------------------------------------------------------------------
# node parameters: fields from the specs
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    range: tuple[float, float] | None = None
    choices: tuple[str, ...] = ()
    length: int | None = None


def sim_params() -> list[Param]:
    from sim_node.params import MODES, PARAMS, STARTUP_SUBSCRIBERS

    out = []
    for name, default, _desc, rng, _ro in PARAMS:
        out.append(Param(name, default, rng, MODES if name == "mode" else (),
                         len(default) if isinstance(default, list) and default else None))
    return out + [Param(STARTUP_SUBSCRIBERS.name, STARTUP_SUBSCRIBERS.default)]


def _from_spec(s: Any) -> Param:
    return Param(s.name, s.default, s.range, tuple(s.choices), s.length)


CONTROLLER_EXES = ("task_space_controller", "tension_distributor", "anchor_reference", "uav_controller",
                   "ground_controller")


def controller_params(exe: str) -> list[Param]:
    from cable_transport.model import default_team, load_team
    from controller_node import params as P
    from controller_node.common import TEAM_CONFIG_SPEC, diagnostics_spec
    from controller_node.ground_controller_node import ground_controller_specs

    team = default_team()
    specs = {"task_space_controller": P.task_space_specs, "tension_distributor": P.tension_specs,
             "anchor_reference": P.anchor_reference_specs, "uav_controller": P.uav_controller_specs,
             "ground_controller": ground_controller_specs}[exe]
    if exe == "ground_controller":  # needs a team with ground robots
        team = load_team(CORE_CFG / "hetero_sec4_sim.yaml")
    out = [_from_spec(s) for s in [TEAM_CONFIG_SPEC, *specs(team), diagnostics_spec()]]
    return out + [Param("queue_depth", 1000, (1, 1000))]


def teleop_params() -> list[Param]:
    from teleop_node.params import _PARAMS, _mapping_params

    out = []
    for name, default, _desc, rng in _PARAMS + _mapping_params():
        length = len(default) if isinstance(default, list) and default else None
        out.append(Param(name, default, rng, ("world", "payload") if name == "cmd_vel_frame" else (), length))
    return out


def _text(v: Any) -> str:
    """A ``-p name:=value`` text (YAML, as rcl parses it)."""
    if isinstance(v, float) and math.isnan(v):
        return ".nan"
    if isinstance(v, list):
        return "[" + ",".join(_text(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def param_wrong(p: Param) -> list[tuple[str, Any]]:
    """Wrong values for one parameter, from its default's type and its spec."""
    d = p.default
    out: list[tuple[str, Any]] = []
    if isinstance(d, bool):
        out.append(("type", "abc"))
    elif _is_num(d):
        out.append(("type", "abc"))
        if isinstance(d, float):
            out.append(("nan", math.nan))
        if p.range is not None:
            lo, hi = p.range
            out.append(("range", type(d)(hi * 2 + 1) if hi > 0 else type(d)(lo - 1)))
            if isinstance(d, int) and lo >= 0:
                out.append(("range", -1 if lo == 0 else lo - 1))
    elif isinstance(d, str):
        out.append(("type", 5))
        if p.choices:
            out.append(("choice", "bogus"))
        elif p.name == "team_config":
            out.append(("file", "/nonexistent/team.yaml"))
        elif p.name in ("plan_file", "script"):
            out.append(("file", "/nonexistent/file"))
    elif isinstance(d, list) and (not d or isinstance(d[0], str)):
        out.append(("type", 5))
    elif isinstance(d, list):
        f = [float(x) for x in d]
        out += [("type", "abc"), ("nan", [math.nan, *f[1:]])]
        if p.length is not None:
            out.append(("length", f[:-1] if len(f) > 1 else f + f))
        if p.range is not None:
            lo, hi = p.range
            out.append(("element", [hi * 2 + 1 if hi > 0 else lo - 1, *f[1:]]))
    return out


NODE_EXES = {"sim_node": ("sim_node",), "controllers": CONTROLLER_EXES, "teleop": ("teleop_node",)}
MAINS = {"sim_node": "sim_node.sim_node:main", "teleop_node": "teleop_node.teleop_node:main",
         "task_space_controller": "controller_node.task_space_node:main",
         "tension_distributor": "controller_node.tension_node:main",
         "anchor_reference": "controller_node.anchor_reference_node:main",
         "uav_controller": "controller_node.uav_controller_node:main",
         "ground_controller": "controller_node.ground_controller_node:main",
         "controller_container": "controller_node.container:main",
         "plan_follower": "teleop_node.plan_follower:main", "joy_player": "teleop_node.joy_player:main"}
# what a valid start of each needs besides the bad parameter
BASE_ARGS = {"ground_controller": ["-p", f"team_config:={CORE_CFG / 'hetero_sec4_sim.yaml'}"]}
# parameters that are only read in a mode: the case switches the mode on
PARAM_ARGS = {("anchor_reference", "plan_file"): ["-p", "formation_source:=planned"],
              ("teleop_node", "workspace_min"): ["-p", "workspace_enabled:=true"],
              ("teleop_node", "workspace_max"): ["-p", "workspace_enabled:=true"],
              ("sim_node", "thrust_loss_window_s"): ["-p", "thrust_loss_uav:=0"],
              ("sim_node", "disturbance_window_s"): ["-p", "disturbance_force:=[1.0,0.0,0.0]"]}


def node_params(exe: str) -> list[Param]:
    if exe == "sim_node":
        return sim_params()
    if exe == "teleop_node":
        return teleop_params()
    return controller_params(exe)


def misspelled(name: str) -> str:
    """``name`` with its first vowel after the first character dropped (control -> contrl)."""
    i = next(i for i, ch in enumerate(name) if i > 0 and ch in "aeiou")
    return name[:i] + name[i + 1:]


def node_cases(family: str) -> list[Case]:
    cases = []
    for exe in NODE_EXES[family]:
        # a misspelled parameter: the intended one is silently left at its default
        p0 = next(p for p in node_params(exe) if _is_num(p.default))
        typo = misspelled(p0.name)
        cases.append(Case(family, f"{exe} -p {typo}:={_text(p0.default)} (misspelled {p0.name})", typo, "unknown",
                          "main", (exe, [*BASE_ARGS.get(exe, []), "-p", f"{typo}:={_text(p0.default)}"])))
        for p in node_params(exe):
            if exe == "ground_controller" and p.name == "team_config":
                continue  # the base arguments give it
            for kind, bad in param_wrong(p):
                argv = [*BASE_ARGS.get(exe, []), *PARAM_ARGS.get((exe, p.name), []), "-p", f"{p.name}:={_text(bad)}"]
                cases.append(Case(family, f"{exe} -p {p.name}:={_text(bad)}", p.name, kind, "main", (exe, argv)))
    return cases


def params_file_cases(tmp: Path) -> list[Case]:
    """Each node's real parameter file with one field wrong, and a params file that does not
    exist / is not YAML (representative: one field per file, the first numeric one)."""
    out = []
    files = {"sim_node": (ROS_CFG / "sim.yaml", "sim_node"), "teleop_node": (ROS_CFG / "teleop.yaml", "teleop_node"),
             **{exe: (ROS_CFG / "controllers.yaml", "/**") for exe in CONTROLLER_EXES}}
    fam = {"sim_node": "sim_node", "teleop_node": "teleop"}
    for exe, (src, section) in files.items():
        doc = _yaml(src)
        params = doc[section]["ros__parameters"]
        specs = {p.name: p for p in node_params(exe)}
        flat = {k: v for k, v in params.items() if not isinstance(v, Mapping)}
        name = next(k for k, v in flat.items() if _is_num(v) and k in specs)
        bad = "abc"
        d = copy.deepcopy(doc)
        d[section]["ros__parameters"][name] = bad
        f = tmp / f"{exe}.bad.yaml"
        f.write_text(yaml.safe_dump(d))
        family = fam.get(exe, "controllers")
        base = BASE_ARGS.get(exe, [])
        out.append(Case(family, f"{exe} --params-file {src.name} with {name}: {bad!r}", name, "type", "process",
                        (exe, ["--params-file", str(f), *base])))
        missing = tmp / "no_such_params.yaml"
        out.append(Case(family, f"{exe} --params-file <missing file>", str(missing), "file", "process",
                        (exe, ["--params-file", str(missing), *base])))
        broken = tmp / f"{exe}.broken.yaml"
        broken.write_text(src.read_text() + "\n  : [unclosed\n")
        out.append(Case(family, f"{exe} --params-file <invalid YAML>", str(broken), "file", "process",
                        (exe, ["--params-file", str(broken), *base])))
    return out


# ---------------------------------------------------------------------------------------------
# running the main() of an executable in-process (helper process) and as a real process
# ---------------------------------------------------------------------------------------------
def _run_main_inproc(exe: str, argv: list[str]) -> dict:
    import importlib

    mod, fn = MAINS[exe].split(":")
    main = getattr(importlib.import_module(mod), fn)
    out = io.StringIO()
    rc: Any
    tb = False
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            rc = main([exe, "--ros-args", *argv])
        except SystemExit as exc:
            rc = exc.code
        except BaseException:  # noqa: BLE001 -- what escapes main() is a traceback
            traceback.print_exc(file=out)
            rc, tb = 1, True
    import rclpy

    rclpy.try_shutdown()
    return {"rc": rc if isinstance(rc, int) else (0 if rc is None else 1), "text": out.getvalue(), "traceback": tb}


def sweep_main(jobs: list[tuple[str, list[str]]]) -> list[dict]:
    """In this process: each (exe, argv) through the executable's main() with the executor's
    spin stubbed (a config the node accepts returns 0 at once instead of spinning)."""
    from cable_transport_ros.executor import LeanExecutor

    def _no_spin(self: Any, *a: Any, **k: Any) -> None:
        return None

    LeanExecutor.spin = _no_spin  # type: ignore[method-assign]
    LeanExecutor.spin_until_future_complete = _no_spin  # type: ignore[method-assign]
    LeanExecutor.spin_once = _no_spin  # type: ignore[method-assign]
    return [_run_main_inproc(exe, argv) for exe, argv in jobs]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["ROS_DOMAIN_ID"] = str(_suite.domain())
    env["PYTHONUNBUFFERED"] = "1"
    return env


def run_main_cases(cases: list[Case], tmp: Path) -> dict[str, Outcome]:
    jobs = tmp / "main_jobs.json"
    res = tmp / "main_results.json"
    jobs.write_text(json.dumps([c.spec for c in cases]))
    p = subprocess.run([sys.executable, __file__, "--sweep-main", str(jobs), str(res)], env=_env(),
                       capture_output=True, text=True, timeout=900, cwd=REPO)
    assert res.is_file(), f"main sweep failed (rc {p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    out = {}
    for c, r in zip(cases, json.loads(res.read_text())):
        out[c.id] = Outcome(names(r["text"], c.field), r["rc"] != 0, r["traceback"] or "Traceback" in r["text"],
                            r["text"][-1500:])
    return out


def run_process(argv: list[str], field_name: str, timeout: float = PROC_TIMEOUT_S) -> Outcome:
    """A real executable: rc, stdout+stderr; one that runs past ``timeout`` accepted the config
    (stopped with SIGINT, then killed)."""
    p = subprocess.Popen(argv, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         cwd=REPO, start_new_session=True)
    try:
        text, _ = p.communicate(timeout=timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        p.send_signal(2)
        try:
            text, _ = p.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            text, _ = p.communicate()
        return Outcome(False, False, "Traceback" in text, f"still running after {timeout:g} s\n{text[-1500:]}")
    return Outcome(names(text, field_name), rc != 0, "Traceback" in text, f"rc {rc}\n{text[-1500:]}")


def run_processes(cases: list[Case]) -> dict[str, Outcome]:
    def one(c: Case) -> Outcome:
        try:
            if c.spec[0] in MAINS:
                exe, argv = c.spec
                return run_process([str(BIN / exe), "--ros-args", *argv], c.field)
            return run_process(c.spec, c.field, timeout=120.0)
        except Exception as exc:  # noqa: BLE001 -- one case's harness failure is that case's
            return Outcome(False, False, False, f"harness: {type(exc).__name__}: {exc}")

    with ThreadPoolExecutor(max_workers=2) as pool:  # 2 cores
        return dict(zip([c.id for c in cases], pool.map(one, cases)))


# ---------------------------------------------------------------------------------------------
# known failures whose fix is in a file another engineer is editing (strict: see record)
# ---------------------------------------------------------------------------------------------
def _param(c: Case) -> tuple[str, str]:
    """(name, value text) of a node case's bad ``-p``."""
    name, _, value = c.spec[1][-1].partition(":=")
    return name, value


def _id(pattern: str) -> Callable[[Case], bool]:
    return lambda c: re.search(pattern, c.id) is not None


# (family, predicate, reason); first match wins. Empty: issue 14's last known failures (a
# scenario's node params and plan entries checked only when the nodes start or ct_demo plans,
# misspelled parameters ignored by rclpy) are fixed; a new one goes here with the file to fix.
KNOWN: list[tuple[str, Callable[[Case], bool], str]] = []


def known_failure(c: Case) -> str | None:
    for fam, pred, reason in KNOWN:
        if fam in ("*", c.family) and pred(c):
            return reason
    return None


# ---------------------------------------------------------------------------------------------
# the tests
# ---------------------------------------------------------------------------------------------
def record(c: Case, o: Outcome) -> None:
    RESULTS[c.family].append((c.id, _suite.Trial(survived=o.ok, extra={
        "case": c.id, "field": c.field, "kind": c.kind, "level": c.level, "named": o.named,
        "nonzero_exit": o.nonzero, "traceback": o.traceback,
        **({} if o.ok else {"output": o.text[-300:], "known": known_failure(c)})})))
    reason = known_failure(c)
    if reason and o.ok:
        pytest.fail(f"known failure now passes (remove it from known_failure): {c.id}")
    if reason:
        pytest.xfail(reason)
    assert o.ok, (f"{c.id}: named {c.field!r}: {o.named}, non-zero exit: {o.nonzero}, "
                  f"traceback: {o.traceback}\n{o.text}")


@pytest.fixture(scope="module", autouse=True)
def _rows():
    yield
    import shutil

    shutil.rmtree(_PROC_TMP, ignore_errors=True)
    for fam, trials in RESULTS.items():
        if trials:
            levels: dict[str, int] = {}
            for _id, t in trials:
                levels[t.extra["level"]] = levels.get(t.extra["level"], 0) + 1
            _suite.add_row(ROWS[fam], [t for _id, t in trials], levels=levels,
                           failed=[i for i, t in trials if not t.survived])


TEAM = team_cases()
SCENARIO = scenario_cases()
PLAN = plan_cases()


def _doc_loader(c: Case, tmp: Path) -> Callable[[], Any]:
    if c.family == "team":
        variant, path, bad = c.spec
        return lambda: load_team_doc(mutated(team_docs()[variant], path, bad))
    if c.family == "scenario":
        variant, path, bad = c.spec
        return lambda: load_scenario_doc(mutated(scenario_docs()[variant], path, bad), tmp)
    if c.spec[0] == "team":
        _t, variant, path, bad = c.spec

        def via_plan() -> Any:
            f = tmp / "bad_team.yaml"
            f.write_text(yaml.safe_dump(mutated(hetero_team_docs()[variant], path, bad)))
            return load_plan_doc({**plan_docs()["plan_case1"], "team": str(f)}, tmp)

        return via_plan
    variant, path, bad = c.spec
    return lambda: load_plan_doc(mutated(plan_docs()[variant], path, bad), tmp)


@pytest.mark.parametrize("case", TEAM + SCENARIO + PLAN, ids=lambda c: f"{c.family}: {c.id}")
def test_file_field(case: Case, tmp_path: Path) -> None:
    record(case, api_outcome(_doc_loader(case, tmp_path), case.field))


def _covered(cases: list[Case]) -> set[str]:
    return {norm(c.spec[-2]) for c in cases}


@pytest.mark.parametrize("family", ["team", "scenario", "plan", "hetero_team"])
def test_file_cases_cover_every_field(family: str, tmp_path: Path) -> None:
    """Every key a loader accepts (its own "allowed" lists) has a case; every field the base
    files leave out loads (optional), and every required one is required."""
    if family == "team":
        docs, load, cases, required = team_docs(), load_team_doc, TEAM, TEAM_REQUIRED
    elif family == "scenario":
        docs, load, cases, required = scenario_docs(), lambda d: load_scenario_doc(d, tmp_path), SCENARIO, SCENARIO_REQUIRED
    elif family == "plan":
        docs, load, required = plan_docs(), lambda d: load_plan_doc(d, tmp_path), PLAN_REQUIRED
        cases = [c for c in PLAN if c.spec[0] != "team"]
    else:
        docs, load, required = hetero_team_docs(), load_hetero_doc, HETERO_REQUIRED
        cases = [Case(c.family, c.id, c.field, c.kind, c.level, c.spec[1:]) for c in PLAN if c.spec[0] == "team"]
    assert len(cases) >= 20
    covered = _covered(cases) | {norm(p) for d in docs.values() for p, _ in leaves(d)}
    for variant, doc in docs.items():
        load(doc)  # every variant is a valid file
        allowed = probe_allowed(load, doc)
        for sec, keys in allowed.items():
            for k in keys:
                full = f"{sec}.{k}" if sec else k
                if sec == "params" or sec.startswith("params."):
                    continue  # node parameters: the node families
                assert full in covered, f"{family}: the loader accepts {full!r} but no case exercises it"
        for path, _v in leaves(doc):
            if norm(path) in required:
                continue
            load(without(doc, path))  # optional: its default is valid
    kinds = {c.kind for c in cases}
    assert {"missing", "type", "nan", "range"} <= kinds


def _default_subset(cases: list[Case]) -> list[Case]:
    """Without FULL: a parameter's wrong-type case only when it has no other (rclpy's type
    check is one code path, which the process cases exercise for every executable)."""
    if _suite.FULL:
        return cases
    others = {(c.spec[0], c.field) for c in cases if c.kind != "type"}
    return [c for c in cases if c.kind != "type" or (c.spec[0], c.field) not in others]


NODE_ALL = {fam: node_cases(fam) for fam in NODE_EXES}
NODE_MAIN = {fam: _default_subset(cases) for fam, cases in NODE_ALL.items()}


def test_node_cases_cover_every_parameter() -> None:
    for fam, exes in NODE_EXES.items():
        cases = NODE_MAIN[fam]
        for exe in exes:
            for p in node_params(exe):
                if exe == "ground_controller" and p.name == "team_config":
                    continue
                assert any(c.spec[0] == exe and c.field == p.name for c in cases), f"{exe}: {p.name} not covered"
    assert len(NODE_MAIN["sim_node"]) >= 25 and len(NODE_MAIN["teleop"]) >= 40
    assert len(NODE_MAIN["controllers"]) >= 40


@pytest.fixture(scope="module")
def main_outcomes(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Outcome]:
    cases = _selected(request, "test_node_parameter", [c for fam in NODE_MAIN.values() for c in fam])
    return run_main_cases(cases, tmp_path_factory.mktemp("main"))


@pytest.mark.timeout(1200)  # the first case's setup runs the whole main() sweep
@pytest.mark.parametrize("case", [c for fam in NODE_MAIN.values() for c in fam], ids=lambda c: f"{c.family}: {c.id}")
def test_node_parameter(case: Case, main_outcomes: dict[str, Outcome]) -> None:
    record(case, main_outcomes[case.id])


# --- real executables ---------------------------------------------------------------------
def _first(fam: str, exe: str, kind: str) -> Case:
    """The first ``kind`` case of ``exe`` (of a type case: a number parameter given "abc")."""
    return next(c for c in NODE_ALL[fam] if c.spec[0] == exe and c.kind == kind
                and (kind != "type" or _param(c)[1] == "abc"))


def process_cases(tmp: Path) -> list[Case]:
    """Default: per node executable one bad -p (a wrong type) and one bad --params-file, the
    team file through sim_node, one bad scenario through ct_demo and one bad plan through
    ct_plan. FULL: every node case too."""
    out: list[Case] = []
    fam_of = {"sim_node": "sim_node", "teleop_node": "teleop", **{e: "controllers" for e in CONTROLLER_EXES}}
    for exe, fam in fam_of.items():
        c = _first(fam, exe, "type") if exe != "uav_controller" else _first(fam, exe, "range")
        out.append(Case(fam, f"process: {c.id}", c.field, c.kind, "process", c.spec))
    for exe, argv, fld in (("controller_container", ["-p", "solver:=bogus"], "solver"),
                           ("plan_follower", ["-p", "rate_hz:=abc"], "rate_hz"),
                           ("joy_player", ["-p", "rate_hz:=abc"], "rate_hz")):
        fam = "controllers" if exe == "controller_container" else "teleop"
        out.append(Case(fam, f"process: {exe} -p {argv[-1]}", fld, "type", "process", (exe, argv)))
    pf = params_file_cases(tmp)
    # default: the wrong field in the real file of each family (the controllers share one file
    # and one declare path: two of them); FULL: every node, and a missing / non-YAML file
    cheap = ("sim_node ", "teleop_node ", "task_space_controller ", "uav_controller ")
    out += pf if _suite.FULL else [c for c in pf if "<" not in c.id and c.id.startswith(cheap)]
    # the team file through sim_node (and a controller): a wrong field in the file
    bad_team = tmp / "bad_team.yaml"
    bad_team.write_text(yaml.safe_dump(mutated(team_docs()["default_team"], ("payload", "mass"), -3.0)))
    out.append(Case("team", "process: sim_node -p team_config:=<payload.mass -3>", "payload.mass", "range",
                    "process", ("sim_node", ["-p", f"team_config:={bad_team}"])))
    if _suite.FULL:
        no_mass = tmp / "no_mass_team.yaml"
        no_mass.write_text(yaml.safe_dump(without(team_docs()["default_team"], ("uav", "mass"))))
        out.append(Case("team", "process: task_space_controller -p team_config:=<uav.mass missing>", "uav.mass",
                        "missing", "process", ("task_space_controller", ["-p", f"team_config:={no_mass}"])))
    # ct_demo <bad scenario.yaml>, ct_plan <bad plan.yaml>
    sc = tmp / "bad_scenario.yaml"
    sc.write_text(yaml.safe_dump(mutated(scenario_docs()["B_pilot"], ("mode",), "bogus")))
    out.append(Case("scenario", "process: ct_demo <mode bogus>", "mode", "choice", "process",
                    [str(BIN / "ct_demo"), str(sc), "--runs-dir", str(tmp / "runs")]))
    pl = tmp / "bad_plan.yaml"
    pl.write_text(yaml.safe_dump(mutated(plan_docs()["plan_case1"], ("T",), -0.05)))
    out.append(Case("plan", "process: ct_plan <T -0.05>", "T", "range", "process",
                    [str(BIN / "ct_plan"), str(pl), "--out", str(tmp / "plan_out"), "--no-figures"]))
    if _suite.FULL:
        for fam in NODE_MAIN.values():
            out += [Case(c.family, f"process: {c.id}", c.field, c.kind, "process", c.spec) for c in fam]
        for name, cases in (("scenario", SCENARIO), ("plan", PLAN)):
            for c in cases:
                if c.spec[0] == "team" or c.kind not in ("type", "missing"):
                    continue
                variant, path, bad = c.spec
                f = tmp / f"{name}_{len(out)}.yaml"
                docs = scenario_docs() if name == "scenario" else plan_docs()
                f.write_text(yaml.safe_dump(mutated(docs[variant], path, bad)))
                argv = ([str(BIN / "ct_demo"), str(f), "--runs-dir", str(tmp / f"runs_{len(out)}"), "--duration", "1",
                         "--no-figures"] if name == "scenario"
                        else [str(BIN / "ct_plan"), str(f), "--out", str(tmp / "plan_out"), "--no-figures"])
                out.append(Case(name, f"process: {c.id}", c.field, c.kind, "process", argv))
    # distinct ids
    seen: dict[str, int] = {}
    uniq = []
    for c in out:
        n = seen.get(c.id, 0)
        seen[c.id] = n + 1
        uniq.append(c if n == 0 else Case(c.family, f"{c.id} #{n}", c.field, c.kind, c.level, c.spec))
    return uniq


_PROC_TMP = Path(os.environ.get("TMPDIR", "/tmp")) / f"ct_bad_config_{os.getpid()}"
_PROC_TMP.mkdir(parents=True, exist_ok=True)
PROCESS = process_cases(_PROC_TMP)


def _selected(request: pytest.FixtureRequest, test: str, cases: list[Case]) -> list[Case]:
    """The cases of ``test`` this session runs (all, or what -k selected)."""
    ids = {it.callspec.params["case"].id for it in request.session.items
           if getattr(it, "originalname", "") == test and hasattr(it, "callspec")
           and getattr(it, "module", None) is request.module}
    return [c for c in cases if c.id in ids]


@pytest.fixture(scope="module")
def process_outcomes(request: pytest.FixtureRequest) -> dict[str, Outcome]:
    cases = _selected(request, "test_executable", PROCESS)
    t0 = time.monotonic()
    out = run_processes(cases)
    print(f"\n{len(cases)} executable starts in {time.monotonic() - t0:.1f} s")
    return out


@pytest.mark.timeout(3600)  # the first case's setup starts every executable (FULL: ~400)
@pytest.mark.parametrize("case", PROCESS, ids=lambda c: f"{c.family}: {c.id}")
def test_executable(case: Case, process_outcomes: dict[str, Outcome]) -> None:
    record(case, process_outcomes[case.id])


def test_process_cases_cover_every_executable() -> None:
    exes = {c.spec[0] if c.spec[0] in MAINS else Path(c.spec[0]).name for c in PROCESS}
    assert set(MAINS) | {"ct_demo", "ct_plan"} <= exes
    assert {c.family for c in PROCESS} == set(ROWS)


if __name__ == "__main__" and len(sys.argv) == 4 and sys.argv[1] == "--sweep-main":
    _jobs = json.loads(Path(sys.argv[2]).read_text())
    Path(sys.argv[3]).write_text(json.dumps(sweep_main([(e, a) for e, a in _jobs])))
