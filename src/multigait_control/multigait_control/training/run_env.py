"""A training run's checkpoint back in its training environment, for reports over a run.

``load_run`` rebuilds the run's environment and trainer at the checkpoint's iteration;
``stepped`` steps it with the loaded policy.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import tempfile
from pathlib import Path

import torch


@contextlib.contextmanager
def load_run(gait: str, run_dir: Path, overrides: list[str] = ()):
    """Yield (PPOTrainer, record) with a run's checkpoint loaded into its training environment at
    the checkpoint's iteration (curriculum levels and stages as trained), one thread; the run
    directory is only read: the runner works in a temporary copy. ``overrides``: ``KEY=VALUE``
    settings (as ``train --set`` takes them) that replace the run's, e.g. flat ground."""
    from multigait_control.training.config import apply_overrides, load_config
    from multigait_control.training.runner import PPOTrainer

    if not (run_dir / "latest.pt").exists():
        raise SystemExit(f"no checkpoint {run_dir / 'latest.pt'}")
    record = json.loads((run_dir / "record.json").read_text())
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        for f in ("latest.pt", "record.json"):
            shutil.copy(run_dir / f, Path(tmp) / f)
        cfg = load_config(gait, None, [], iteration=record["iterations"])
        cfg.update({k: v for k, v in record["config"].items() if k != "stages"})
        cfg["stages"] = []
        cfg["env"] = {**cfg["env"], "nthread": 1}
        apply_overrides(cfg, overrides)
        runner = PPOTrainer(cfg, Path(tmp), gait, 1, 1)
        runner.load()
        yield runner, record


def stepped(runner, steps: int, warmup: int, stochastic: bool):
    """Step the run's environment ``steps`` times with its policy (sampled actions when
    ``stochastic``, else deterministic) and yield (env, extras["eval"]) after each step past
    ``warmup``."""
    env, alg = runner.env, runner.alg
    policy = alg.get_policy()
    obs = env.get_observations()
    with torch.inference_mode():
        for t in range(steps):
            obs, _, _, extras = env.step(alg.act(obs) if stochastic else policy(obs))
            if t >= warmup:
                yield env, extras["eval"]
