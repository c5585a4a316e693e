"""The multigait columns of evaluation.paper: the FSM and the selector drive MultiGaitEnv."""

import numpy as np
import pytest

from multigait_control.core.paths import REPO
from multigait_control.core.selector_observation import SelectorObsConfig
from multigait_control.evaluation import columns as CL
from multigait_control.evaluation.controllers import RunSpec, policy_seeds
from multigait_msgs_py.codec import GaitCommand
from multigait_msgs_py.gait_table import GAIT_NAMES

needs_policies = pytest.mark.skipif(not (REPO / "policies" / "trot.pt").exists(), reason="needs the committed policies")


@needs_policies
def test_the_fsm_column_runs_table_5_per_robot():
    col = CL.fsm_column(REPO / "policies")
    assert col.available and "safety" in col.tasks
    r = col.build(RunSpec(np.array([0.2, 0.6, 1.5, 2.5]), seed=0, duration=1.0, nthread=1))
    ev = r.step(np.array([0.2, 0.6, 1.5, 2.5]))
    assert [GAIT_NAMES[g] for g in ev["gait"]] == ["walk", "trot", "gallop", "gallop"]
    assert r.labels == ["walk 0.8 Hz", "trot 1.2 Hz", "gallop 2.4 Hz", "gallop 3.2 Hz"]
    for _ in range(9):  # the FSM decides at 5 Hz, as the selector node ticks: not yet
        ev = r.step(np.array([2.5, 0.2, 0.2, 0.6]))
    assert [GAIT_NAMES[g] for g in ev["gait"]] == ["walk", "trot", "gallop", "gallop"]
    ev = r.step(np.array([2.5, 0.2, 0.2, 0.6]))  # tick 11; no speed window yet: Table 5 at once
    assert [GAIT_NAMES[g] for g in ev["gait"]] == ["gallop", "walk", "walk", "trot"]
    assert ev["power_abs"].shape == (4,) and np.all(ev["power_abs"] >= ev["power_net"])


class FakeSelector:
    """Records what it is asked; always answers the gallop at 2.0 Hz."""

    metadata = {"period_s": 0.2}

    def __init__(self):
        self.seen = []

    def select(self, obs, decisions=None):
        self.seen.append(np.asarray(obs).shape)
        assert decisions is not None  # each robot's decision filter is passed
        return GaitCommand.for_gait("gallop", 2.0)


@needs_policies
def test_the_selector_decides_at_5_hz_on_its_observation():
    from multigait_control.training.multigait_env import GaitPolicyBank

    sel = FakeSelector()
    r = CL.SelectorRollout(sel, GaitPolicyBank.from_dir(REPO / "policies"),
                           RunSpec(np.array([0.2, 1.0]), seed=0, duration=1.0, nthread=1))
    for _ in range(11):
        ev = r.step(np.array([0.2, 1.0]))
    assert len(sel.seen) == 2 * 2  # ticks 1 and 11, two robots each
    assert set(sel.seen) == {(SelectorObsConfig().obs_dim,)}
    assert [GAIT_NAMES[g] for g in ev["gait"]] == ["gallop", "gallop"] and r.labels == ["gallop 2.0 Hz"] * 2


def test_missing_controllers_are_reported_not_invented(tmp_path):
    assert not CL.selector_column(tmp_path).available and "selector.pt" in CL.selector_column(tmp_path).reason
    assert not CL.fsm_column(tmp_path).available
    for name in ("trot.pt", "trot_seed2.pt", "trot_seed10.pt", "trot_seedx.pt", "trot_old.pt"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in policy_seeds(tmp_path, "trot")] == ["trot.pt", "trot_seed2.pt", "trot_seed10.pt"]
    assert CL.table7_ours([CL.selector_column(tmp_path)]) == "fsm"


@needs_policies
def test_a_selector_of_other_gait_policies_is_not_a_column(tmp_path):
    import shutil

    import torch

    from multigait_control.training.selector_model import make_actor
    from multigait_control.training.selector_runner import export_selector

    for g in GAIT_NAMES:
        shutil.copy(REPO / "policies" / f"{g}.pt", tmp_path / f"{g}.pt")
    cfg = SelectorObsConfig()
    export_selector(make_actor(cfg.obs_dim), cfg, {g: "0" * 64 for g in GAIT_NAMES}, {"iterations": 0},
                    tmp_path / "selector.pt")
    col = CL.selector_column(tmp_path)
    assert not col.available and "walk.pt" in col.reason and "other gait policies" in col.reason
    assert torch.jit.load(str(tmp_path / "selector.pt")) is not None  # the file itself is fine


@needs_policies
def test_every_selector_seed_is_a_column_over_the_installed_gait_policies(tmp_path):
    import hashlib
    import shutil

    from multigait_control.training.selector_model import make_actor
    from multigait_control.training.selector_runner import export_selector

    for g in GAIT_NAMES:
        shutil.copy(REPO / "policies" / f"{g}.pt", tmp_path / f"{g}.pt")
    hashes = {g: hashlib.sha256((tmp_path / f"{g}.pt").read_bytes()).hexdigest() for g in GAIT_NAMES}
    cfg = SelectorObsConfig()
    export_selector(make_actor(cfg.obs_dim), cfg, hashes, {"iterations": 0}, tmp_path / "selector.pt")
    (one,) = CL.selector_columns(tmp_path)
    assert one.available and one.seed_label == "selector.pt"
    export_selector(make_actor(cfg.obs_dim), cfg, {g: "0" * 64 for g in GAIT_NAMES}, {"iterations": 0},
                    tmp_path / "selector_seed2.pt")
    first, second = CL.selector_columns(tmp_path)
    assert first.available and first.seed_label == "seed1:selector.pt"
    assert first.meta["decision_filter"] == CL.DEFAULT_DECISION_FILTER.label
    assert not second.available and "selector_seed2.pt" in second.reason  # trained over other gait policies
