"""The committed checkpoints, which later runs resume from, load into the current code and export."""

import json

import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.training import export

RUN = REPO / "runs" / "trot"


@pytest.mark.skipif(not (RUN / "latest.pt").exists(), reason="no committed checkpoint in this checkout")
def test_committed_checkpoint_loads_into_the_current_code_and_exports(tmp_path):
    out = tmp_path / "trot.pt"
    assert export.main(["trot", "--run-dir", str(RUN), "--out", str(out)]) == 0
    p = load_policy(out, gait="trot")
    assert p.metadata["training"]["iterations"] == json.loads((RUN / "record.json").read_text())["iterations"]
    # its record names the joint model it trained on (multigait_sim.dynamics), and the export carries it
    jd = trained_joint_dynamics(p.metadata)
    assert (jd.damping, jd.frictionloss, jd.armature) == (0.0, 0.0, 0.01)
