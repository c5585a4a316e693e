"""Checkpoints and policies written before the package layout changed still load."""

import pytest
from conftest import REPO

from multigait_control.core.policy_file import load_policy, trained_joint_dynamics
from multigait_control.training import export

OLD_RUN = REPO / "runs" / "recipe1_damped" / "trot"


@pytest.mark.skipif(not (OLD_RUN / "latest.pt").exists(), reason="no archived checkpoint in this checkout")
def test_archived_checkpoint_resumes_into_the_current_code_and_exports(tmp_path):
    out = tmp_path / "trot.pt"
    assert export.main(["trot", "--run-dir", str(OLD_RUN), "--out", str(out)]) == 0
    p = load_policy(out, gait="trot")
    assert p.metadata["training"]["iterations"] == 3000
    # its record names the damped model recipe 1 trained on, and the export carries it
    jd = trained_joint_dynamics(p.metadata)
    assert (jd.damping, jd.frictionloss, jd.armature) == (1.0, 0.2, 0.01)
