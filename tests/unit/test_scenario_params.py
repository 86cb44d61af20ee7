"""Issue 14: a scenario's node params and plan entry are checked when it is loaded, as the
nodes and ct_plan would (cable_transport_tools.scenario, node_params), and ct_demo passes a
node only parameters it declares."""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml

from cable_transport.errors import ConfigError
from cable_transport_tools.node_params import executable_params
from cable_transport_tools.scenario import HeteroFiles, list_scenarios, load_scenario, node_commands

BASE = {"name": "t", "duration_s": 5.0, "control_rate_hz": 100}
PLAN = {"name": "t", "duration_s": 5.0, "control_rate_hz": 100, "num_uavs": 3,
        "team_config": "hetero_sec4_sim.yaml", "plan": {"problem": "case1", "grid": [153, 21]}}


def _load(tmp_path: Path, doc: dict):
    f = tmp_path / "sc.yaml"
    f.write_text(yaml.safe_dump(doc))
    return load_scenario(str(f))


@pytest.mark.parametrize("params, field, says", [
    ({"teleop_node": {"rate_hz": 50}}, "teleop_node.rate_hz", "decimal point"),  # rclpy: INTEGER != DOUBLE
    ({"teleop_node": {"rat_hz": 50.0}}, "teleop_node.rat_hz", "did you mean 'rate_hz'"),
    ({"joy_player": {"rate_hz": "abc"}}, "joy_player.rate_hz", "a double"),
    ({"joy_player": {"on_end": "never"}}, "joy_player.on_end", "one of"),
    ({"sim_node": {"seed": 2.0}}, "sim_node.seed", "an integer"),
    ({"sim_node": {"noise.position": math.nan}}, "sim_node.noise.position", "finite"),
    ({"sim_node": {"noise.position": 20.0}}, "sim_node.noise.position", "outside"),
    ({"sim_node": {"wind": [0.0, 0.0]}}, "sim_node.wind", "3 values"),
    ({"sim_node": {"wind": [0.0, 0.0, 500.0]}}, "sim_node.wind", "outside"),
    ({"sim_node": {"wind": [0, 0, 1]}}, "sim_node.wind", "array of doubles"),
    ({"tension_distributor": {"solver": "bogus"}}, "tension_distributor.solver", "one of"),
    ({"tension_distributor": {"solver": 5}}, "tension_distributor.solver", "a string"),
    ({"uav_controller": {"k1": [1.0, 2.0]}}, "uav_controller.k1", "3 values"),
    ({"uav_controller": {"uav_id": 3}}, "uav_controller.uav_id", "each uav_controller"),
    ({"controller_container": {"solvr": "fast"}}, "controller_container.solvr", "did you mean 'solver'"),
    ({"teleop_keyboard": {"level": 2.0}}, "teleop_keyboard.level", "outside"),
])
def test_node_params_are_checked_at_load(tmp_path: Path, params: dict, field: str, says: str) -> None:
    with pytest.raises(ConfigError) as e:
        _load(tmp_path, {**BASE, "params": params})
    assert e.value.field == f"scenario.params.{field}" and says in e.value.message, str(e.value)


def test_good_node_params_load(tmp_path: Path) -> None:
    sc = _load(tmp_path, {**BASE, "params": {"sim_node": {"wind": [1.0, 0.0, 0.0], "startup_subscribers": ["/a"]},
                                             "uav_controller": {"vehicle_mode": "torque"},
                                             "joy_player": {"on_end": "zero"}, "teleop_node": {"joy.v_scale": [0.1] * 6}}})
    assert sc.params["uav_controller"] == {"vehicle_mode": "torque"}


@pytest.mark.parametrize("plan, field", [
    ("case1", "scenario.plan"),
    ({"problem": "case1", "gird": [153, 21]}, "scenario.plan.gird"),
    ({"grid": [153, 21]}, "scenario.plan.problem"),
    ({"problem": "no_such_case"}, "scenario.plan.problem"),
    ({"problem": 5}, "scenario.plan.problem"),
    ({"problem": "case1", "grid": [153]}, "scenario.plan.grid"),
    ({"problem": "case1", "grid": [153, 20]}, "scenario.plan.grid"),  # n_phidot even
    ({"problem": "case1", "grid": ["a", 21]}, "scenario.plan.grid"),
    ({"problem": "case1", "phiddot_max": -1.0}, "scenario.plan.phiddot_max"),
    ({"problem": "case1", "phiddot_max": math.nan}, "scenario.plan.phiddot_max"),
    ({"problem": "case1", "phiddot_max": "abc"}, "scenario.plan.phiddot_max"),
    ({"problem": "case1", "grid": [153, 3], "phiddot_max": 0.01}, "scenario.plan.phiddot_max"),  # below the grid step
])
def test_plan_entries_are_checked_at_load(tmp_path: Path, plan, field: str) -> None:
    with pytest.raises(ConfigError) as e:
        _load(tmp_path, {**PLAN, "plan": plan})
    assert e.value.field == field, str(e.value)


def test_a_problem_file_error_is_named_under_plan_problem(tmp_path: Path) -> None:
    bad = tmp_path / "prob.yaml"
    bad.write_text(yaml.safe_dump({"team": "no_such_team.yaml"}))
    with pytest.raises(ConfigError) as e:
        _load(tmp_path, {**PLAN, "plan": {"problem": str(bad)}})
    assert e.value.field == "scenario.plan.problem" and str(bad) in e.value.message


def test_plan_problem_is_what_ct_demo_plans(tmp_path: Path) -> None:
    """The grid and phiddot_max of the entry replace the problem's; null drops the bound."""
    from cable_transport_tools.scenario import plan_problem

    prob = plan_problem({"problem": "case1", "grid": [153, 41], "phiddot_max": 4.0})
    assert (prob.n_phi, prob.n_phidot, prob.phiddot_max) == (153, 41, 4.0)
    assert plan_problem({"problem": "case1", "phiddot_max": None}).phiddot_max is None
    assert _load(tmp_path, {**PLAN, "plan": {"problem": "case1", "phiddot_max": None}}).plan["phiddot_max"] is None


def _declared_p(argv: list[str]) -> list[str]:
    return [a.partition(":=")[0] for a, prev in zip(argv[1:], argv) if prev == "-p"]


@pytest.mark.parametrize("name", list_scenarios())
@pytest.mark.parametrize("mode, composed", [("lockstep", False), ("realtime", False), ("lockstep", True)])
def test_ct_demo_gives_each_node_only_parameters_it_declares(name: str, mode: str, composed: bool) -> None:
    sc = load_scenario(name)
    if sc.plan is not None and composed:
        return  # planned scenarios run every node as its own process
    hetero = HeteroFiles(Path("/x.plan.json"), Path("/team.yaml"), (0.9, 0.1), 2) if sc.plan is not None else None
    for proc, argv in node_commands(sc, composed=composed, mode=mode, hetero=hetero):
        exe = re.sub(r"_\d+$", "", proc)
        names = _declared_p(argv)
        assert names, proc
        assert set(names) <= set(executable_params(exe)), (proc, set(names) - set(executable_params(exe)))


def test_ground_controller_gets_no_control_rate_the_controllers_do() -> None:
    sc = load_scenario("hetero_case1")
    cmds = dict(node_commands(sc, hetero=HeteroFiles(Path("/p.json"), Path("/t.yaml"), (0.9, 0.1), 2)))
    assert not any(a.startswith("control_rate_hz:=") for a in cmds["ground_controller_0"])
    assert "control_rate_hz:=100.0" in cmds["task_space_controller"]
    assert "team_config:=/t.yaml" in cmds["ground_controller_0"]
    assert not any(a.startswith("team_config:=") for a in cmds["plan_follower"])
