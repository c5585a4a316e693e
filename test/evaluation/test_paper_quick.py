"""evaluation.paper end to end in its quick mode: every test, the tables and the figures."""

import json
import time

import pytest

from multigait_control.core.paths import REPO
from multigait_control.evaluation import paper

pytestmark = pytest.mark.skipif(not (REPO / "policies" / "trot.pt").exists(), reason="needs the committed policies")


def test_quick_mode_writes_every_table_and_figure(tmp_path, capsys):
    import shutil

    pol = tmp_path / "pol"  # the gait policies without selector.pt: the column is reported, not invented
    pol.mkdir()
    for g in ("walk", "trot", "gallop"):
        shutil.copy(REPO / "policies" / f"{g}.pt", pol / f"{g}.pt")
    t0 = time.time()
    assert paper.main(["--quick", "--columns", "trot_2.4", "fsm", "selector", "--out", str(tmp_path),
                       "--policy-dir", str(pol)]) == 0
    wall = time.time() - t0
    out = capsys.readouterr().out
    assert "wrote" in out and "selector: not available" in out
    rec = json.loads((tmp_path / "paper.json").read_text())
    assert rec["quick"] and rec["wall_time_s"] <= wall + 1
    trot, fsm = rec["columns"]["trot_2.4"], rec["columns"]["fsm"]
    assert not rec["columns"]["selector"]["available"] and rec["columns"]["selector"]["runs"] == []
    run = trot["runs"][0]
    assert run["seed"] != fsm["runs"][0]["seed"] and run["seed_label"].startswith("seed1:trot")
    assert set(run["flat"]["rmse"]) == {"0.375", "0.9", "1.5"}
    for cell in run["flat"]["rmse"].values():
        assert 0 <= cell["tracking_rmse"] < 3 and cell["cot"] > cell["cot_net"] > 0
    assert run["flat"]["sweep"]["command"] == [0.0, 1.0, 2.0]
    assert set(run["tsr"]) >= {"fractal", "slope", "discrete", "gaps", "projectile"}
    assert all(0.0 <= run["tsr"][k]["tsr"] <= 1.0 for k in ("fractal", "gaps", "projectile"))
    assert "safety" not in run  # a single gait never switches
    s = fsm["runs"][0]["safety"]
    assert s["switches"] == len(s["ratio"]) == len(s["ratio_hip"]) >= 1
    assert rec["table7_ours"] == "fsm"
    t6, t7 = (tmp_path / "table6.md").read_text(), (tmp_path / "table7.md").read_text()
    assert "QUICK MODE" in t6 and "(0.0860)" in t6 and "Ours (FSM)" in t7 and "(2.2390)" in t7
    for name in ("fig5_cot", "fig6_failure_rate", "fig7_tracking_rmse", "fig8_contact_error", "fig9_safety"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    # --merge runs one column again and keeps the others
    assert paper.main(["--quick", "--columns", "fsm", "--tasks", "flat", "--merge", "--out", str(tmp_path),
                       "--policy-dir", str(pol)]) == 0
    again = json.loads((tmp_path / "paper.json").read_text())
    assert again["columns"]["trot_2.4"] == trot and "safety" not in again["columns"]["fsm"]["runs"][0]
    assert again["merged"][0]["columns"] == ["selector", "trot_2.4"]
    assert again["wall_time_s"] >= rec["wall_time_s"]
    print(f"quick mode: {wall:.1f} s")
