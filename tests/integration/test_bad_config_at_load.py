"""Issue 14, bad configuration refused before anything runs: ct_demo with a bad scenario says
the one-line error and starts no process (no run directory, no log); each node executable
refuses a misspelled parameter (rclpy would ignore it) with one line naming it and the
declared name it is close to, exit 2, and still accepts a /** params file shared with other
nodes."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.integration

from helpers import ros_env  # noqa: E402

BIN = Path(sys.prefix) / "bin"
CFG = Path(__file__).resolve().parents[2] / "ros_ws" / "config"


@pytest.mark.parametrize("change, field", [
    ({"params": {"teleop_node": {"rat_hz": 50.0}}}, "scenario.params.teleop_node.rat_hz"),
    ({"params": {"sim_node": {"seed": "abc"}}}, "scenario.params.sim_node.seed"),
])
def test_ct_demo_bad_scenario_is_one_line_before_any_process(tmp_path: Path, change: dict, field: str) -> None:
    doc = {**yaml.safe_load((CFG / "scenarios" / "B_pilot.yaml").read_text()), **change}
    sc = tmp_path / "bad.yaml"
    sc.write_text(yaml.safe_dump(doc))
    runs = tmp_path / "runs"
    p = subprocess.run([str(BIN / "ct_demo"), str(sc), "--runs-dir", str(runs), "--duration", "1"],
                       env=ros_env(), capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert p.stderr.strip().splitlines() == [p.stderr.strip()] and field in p.stderr, p.stderr
    assert p.stderr.startswith("ct_demo: configuration error: "), p.stderr
    assert p.stdout == "" and not runs.exists(), (p.stdout, list(runs.rglob("*")) if runs.exists() else [])


def test_ct_demo_bad_plan_entry_is_one_line_before_planning(tmp_path: Path) -> None:
    doc = yaml.safe_load((CFG / "scenarios" / "hetero_case1.yaml").read_text())
    doc["plan"]["grid"] = [609, 80]
    sc = tmp_path / "bad.yaml"
    sc.write_text(yaml.safe_dump(doc))
    p = subprocess.run([str(BIN / "ct_demo"), str(sc), "--runs-dir", str(tmp_path / "runs")],
                       env=ros_env(), capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "scenario.plan.grid" in p.stderr and "odd" in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("exe, args, typo, meant", [
    ("sim_node", ["-p", "duraton_s:=1.0"], "duraton_s", "duration_s"),
    ("teleop_node", ["--params-file", str(CFG / "teleop.yaml"), "-p", "watchdog_timout_s:=0.5"],
     "watchdog_timout_s", "watchdog_timeout_s"),
    ("uav_controller", ["--params-file", str(CFG / "controllers.yaml"), "-p", "uv_id:=1"], "uv_id", "uav_id"),
    ("controller_container", ["-p", "solvr:=fast"], "solvr", "solver"),
    ("joy_player", ["-p", f"script:={CFG / 'pilot_session.yaml'}", "-p", "rte_hz:=20.0"], "rte_hz", "rate_hz"),
])
def test_node_refuses_a_misspelled_parameter(exe: str, args: list[str], typo: str, meant: str) -> None:
    p = subprocess.run([str(BIN / exe), "--ros-args", *args], env=ros_env(), capture_output=True, text=True,
                       timeout=120)
    out = p.stdout + p.stderr
    assert p.returncode == 2 and "Traceback" not in out, out
    lines = [ln for ln in out.splitlines() if "configuration error" in ln]
    assert len(lines) == 1 and f"{typo}: not a parameter of" in lines[0] and f"did you mean '{meant}'" in lines[0], out


def test_a_typo_in_the_own_section_of_a_params_file_is_refused(tmp_path: Path) -> None:
    doc = yaml.safe_load((CFG / "sim.yaml").read_text())
    doc["sim_node"]["ros__parameters"]["lockstep_timout_s"] = 0.5
    f = tmp_path / "sim.yaml"
    f.write_text(yaml.safe_dump(doc))
    p = subprocess.run([str(BIN / "sim_node"), "--ros-args", "--params-file", str(f)], env=ros_env(),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "lockstep_timout_s" in p.stderr and f"{f} [/sim_node]" in p.stderr, p.stderr


def test_a_controller_with_a_bad_value_exits_2_not_restarted_by_ct_demo() -> None:
    """run_node: a bad parameter value is a configuration error (exit 2: ct_demo's supervisor
    does not restart it), as in sim_node and teleop_node; it was exit 1 (restarted 3 times)."""
    p = subprocess.run([str(BIN / "task_space_controller"), "--ros-args", "-p", "K1:=[1.0,1.0]"], env=ros_env(),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "K1" in p.stderr and "configuration error" in p.stderr, (p.stdout, p.stderr)
