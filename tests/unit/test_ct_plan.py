"""ct_plan end to end on a small grid: the summary, the .plan.json fields, the figures, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cable_transport_tools.plan import main


def test_ct_plan_writes_json_and_figures(tmp_path, capsys):
    assert main(["case2", "--grid", "77", "11", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "J* =" in out and "phi at 0 s:" in out and "13 s:" in out and "vertical load" in out
    doc = json.loads((tmp_path / "case2.plan.json").read_text())
    for key in ("phi0", "J", "grid", "plan_time_s", "t", "phi", "phidot", "tensions"):
        assert key in doc
    assert doc["grid"] == [77, 11] and len(doc["t"]) == 261 and np.array(doc["tensions"]).shape == (261, 3)
    assert doc["phi0"] == pytest.approx(doc["phi"][0]) and np.isfinite(doc["J"])
    for fig in ("phi", "tensions", "split", "costmap"):
        assert (tmp_path / f"case2_{fig}.png").stat().st_size > 10_000


def test_ct_plan_bad_input_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("team: hetero_sec4.yaml\nweights: [1, 2]\n")
    assert main([str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "weights" in err[0]
    assert main([str(tmp_path / "missing.yaml")]) == 2
    assert "file not found" in capsys.readouterr().err
