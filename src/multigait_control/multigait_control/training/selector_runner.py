"""Training and export of the learned gait selector: ``train selector`` (training.train) runs this;
``python -m multigait_control.training.selector_runner --run-dir R --out X.pt`` exports a run's
checkpoint (one stopped by --max-minutes, which ``--export`` does not export).

``SelectorRunner`` is training.runner.PPOTrainer (the same loop, checkpoints, resume, curve.csv,
TensorBoard, record.json) over a SelectorEnv and rsl_rl's PPO with the selector's network
(training.selector_model). ``export_selector`` writes the TorchScript selector with its
metadata inside (format multigait-selector/1, read by core.selection.LearnedSelector): the
observation layout, the gait order, the frequency ranges, the sha256 of each gait policy
file it was trained over, and the training record.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import torch

from multigait_control.core.policy_file import PolicyConfig
from multigait_control.core.selection import SELECTOR_FORMAT
from multigait_control.core.selector_observation import FREQUENCY_RANGES, SelectorObsConfig
from multigait_control.training.runner import PPOTrainer
from multigait_control.training.selector_env import SelectorEnv, config_from_dict
from multigait_control.training.selector_model import SelectorModule, build_selector
from multigait_control.training.selector_warmstart import WarmStartConfig, warm_start
from multigait_msgs_py.gait_table import GAIT_NAMES


class SelectorRunner(PPOTrainer):
    """Runner over a SelectorEnv (gait policies frozen)."""

    def __init__(self, cfg: dict, run_dir: Path, gait: str, collect_threads: int, update_threads: int):
        self.stages = cfg.pop("stages")
        torch.manual_seed(cfg.get("seed", 1))
        self.cfg, self.run_dir, self.gait = cfg, run_dir, gait
        self.collect_threads, self.update_threads = collect_threads, update_threads
        self.env_cfg = config_from_dict(cfg.get("env", {}), seed=cfg.get("seed", 1))
        self.env = SelectorEnv(self.env_cfg)
        self.alg = build_selector(cfg, self.env)
        self.latest = run_dir / "latest.pt"
        self.record_path = run_dir / "record.json"
        self.record = {"gait": gait, "config": cfg, "seed": cfg.get("seed", 1), "iterations": 0, "steps": 0,
                       "wall_time_s": 0.0, "commits": [], "gait_policies": self.env.bank.hashes}

    def _widen(self, state: dict) -> dict[str, int]:
        return {}

    def load(self) -> None:
        """Resume as the gait runs do; a fresh run with ``warm_start`` in its config first fits
        the network to the FSM (training.selector_warmstart) and records what that measured."""
        super().load()
        if self.record["iterations"] == 0 and self.cfg.get("warm_start") and "warm_start" not in self.record:
            ws = WarmStartConfig.from_dict(self.cfg["warm_start"])
            print(f"warm start from the FSM: {ws.steps} selector steps x {self.env.num_envs} envs")
            self.record["warm_start"] = warm_start(self.alg, self.env, ws, self.cfg["ppo"]["gamma"],
                                                   self.cfg.get("seed", 1))
            print(f"warm start: {self.record['warm_start']}")
        trained = self.record.get("gait_policies")
        if trained and trained != self.env.bank.hashes:
            print(f"warning: resuming over other gait policies than this run began with: {trained} -> "
                  f"{self.env.bank.hashes}")
        self.record["gait_policies"] = self.env.bank.hashes

    def export(self, out: Path) -> Path:
        env = self.env
        return export_selector(self.alg.get_policy(), env.cfg.obs, env.bank.hashes, self.record, out,
                               env_config=env.cfg, switch_blend_s=env.bank.config.switch_blend_s)


def selector_metadata(obs_cfg: SelectorObsConfig, gait_policies: dict[str, str], record: dict,
                      env_config=None, switch_blend_s: float = PolicyConfig().switch_blend_s) -> dict:
    """What LearnedSelector checks and where the selector came from. ``gait_policies``: per gait
    the sha256 of the policy file it was trained over; ``env_config`` a SelectorEnvConfig."""
    return {
        "format": SELECTOR_FORMAT,
        "obs_dim": obs_cfg.obs_dim,
        "observation": obs_cfg.to_metadata(),
        "output": [["logits", len(GAIT_NAMES)], ["frequency_hz", len(GAIT_NAMES)]],
        "gait_order": list(GAIT_NAMES),
        "frequency_ranges": {g: list(r) for g, r in FREQUENCY_RANGES.items()},
        "learned": "gait (one-hot w) and its frequency; phase offsets and duty cycles at Table 4's values",
        "gait_policies": dict(gait_policies),
        "policy_switch_blend_s": switch_blend_s,
        "training": {
            "commits": record.get("commits", []), "seed": record.get("seed"),
            "iterations": record.get("iterations"), "steps": record.get("steps"),
            "wall_time_s": record.get("wall_time_s"), "final_metrics": record.get("final_metrics"),
            "config": record.get("config"),
            "env_config": json.loads(json.dumps(dataclasses.asdict(env_config), default=list)) if env_config else None,
        },
    }


def export_selector(actor, obs_cfg: SelectorObsConfig, gait_policies: dict[str, str], record: dict, out: Path,
                    **meta) -> Path:
    """TorchScript of the deterministic selector (SelectorModule over rsl_rl's ``actor``) with
    metadata.json inside (selector_metadata; ``meta``: its keyword arguments)."""
    module = torch.jit.script(SelectorModule(actor).to("cpu").eval())
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = selector_metadata(obs_cfg, gait_policies, record, **meta)
    meta["stickiness"] = module.stickiness  # inside the module's logits: the previous gait's bias
    torch.jit.save(module, str(out), _extra_files={"metadata.json": json.dumps(meta, indent=1)})
    return out


def export_run(run_dir: Path, out: Path) -> Path:
    """Export a selector run's latest checkpoint over the gait policies installed now (their
    hashes go into the file; a run begun over others warns), keeping the run's own record."""
    from multigait_control.training.config import apply_overrides

    record = json.loads((run_dir / "record.json").read_text())
    cfg = dict(record["config"], stages=record.get("stages", []))
    apply_overrides(cfg, ["env.num_envs=4", "env.nthread=1"])
    runner = SelectorRunner(cfg, run_dir, "selector", 1, 1)
    runner.load()
    runner.record = record  # load notes the export's small env as a config change
    return runner.export(out)


def main(argv: list[str] | None = None) -> int:
    import argparse

    from multigait_control.core.paths import REPO

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--run-dir", default=str(REPO / "runs" / "selector"))
    ap.add_argument("--out", default=str(REPO / "policies" / "selector.pt"))
    args = ap.parse_args(argv)
    out = export_run(Path(args.run_dir), Path(args.out))
    print(f"exported {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
