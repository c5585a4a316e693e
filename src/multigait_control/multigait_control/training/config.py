"""Training configuration: the YAML recipe with its stages and ``--set`` overrides, PPO and
network defaults in one place, the env config built from it, and the algorithm.

Stages: the YAML's ``stages`` list changes settings from a given iteration on, e.g.
``- {from: 850, set: {ppo.entropy_coef: 0.001}}``, so that one command replays the whole
recipe a committed policy was trained with.
"""

from __future__ import annotations

import dataclasses
import subprocess
import warnings
from pathlib import Path

import yaml

from multigait_control.core.paths import REPO, config_dir

PPO_DEFAULTS = {
    "class_name": "multigait_control.training.model:EstimatorPPO",
    "num_learning_epochs": 3,
    "num_mini_batches": 4,
    "clip_param": 0.2,
    "gamma": 0.995,
    "lam": 0.95,
    "value_loss_coef": 1.0,
    "entropy_coef": 0.005,
    "learning_rate": 1e-3,
    "max_grad_norm": 1.0,
    "schedule": "adaptive",
    "desired_kl": 0.01,
    "estimator_lr": 1e-3,
    "estimator_epochs": 1,
}
#: Optional PPO keys, absent from the defaults so that records from before them read unchanged:
#: ``symmetry``: "none" (default), "augment" (every mini-batch also carries its left-right
#: mirror, training.symmetry) or "mirror_loss" (the policy is penalised for disagreeing with
#: its own mirror image, weight ``mirror_loss_coef``, default 1.0).
SYMMETRY_MODES = ("none", "augment", "mirror_loss")
#: Network options beyond Table 1's sizes (which ``build`` fixes).
MODEL_DEFAULTS = {"encoder_bf16": False}
RUNNER_DEFAULTS = {"num_steps_per_env": 24, "save_interval": 25, "collect_threads": 1, "update_threads": 1}


def git_commit(repo: Path = REPO) -> str:
    """HEAD of ``repo``, with ``+dirty`` when tracked files under ``src/`` (code and configs)
    differ from it, so a record says when its run did not start from committed code;
    ``unknown`` outside a git checkout."""
    try:
        sha = subprocess.check_output(["git", "-C", str(repo), "rev-parse", "HEAD"], text=True,
                                      stderr=subprocess.DEVNULL).strip()
        changed = subprocess.run(["git", "-C", str(repo), "diff", "--quiet", "HEAD", "--", "src"],
                                 stderr=subprocess.DEVNULL).returncode != 0
    except Exception:  # noqa: BLE001
        return "unknown"
    return sha + "+dirty" if changed else sha


def _set(cfg: dict, key: str, value) -> None:
    node = cfg
    parts = key.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    node[parts[-1]] = value


def parse_value(text: str):
    """A ``--set`` value as YAML would read it, except that ``1e-4`` is a float: YAML 1.1
    reads a float without a dot as a string, and a string learning rate fails deep in torch."""
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def load_config(gait: str, config_path: str | None, overrides: list[str], iteration: int = 0) -> dict:
    """The config in force at ``iteration``: YAML, then its stages with ``from`` <= iteration,
    then the ``--set`` overrides. The stages themselves are returned under ``stages``."""
    path = Path(config_path) if config_path else config_dir() / f"train_{gait}.yaml"
    with open(path) as f:
        cfg = yaml.safe_load(f) or {}
    stages = cfg.pop("stages", None) or []
    for st in stages:
        if not isinstance(st, dict) or set(st) != {"from", "set"} or not isinstance(st["set"], dict):
            raise ValueError(f"{path}: each stage must be {{from: <iteration>, set: {{key: value}}}}, got {st!r}")
    cfg.setdefault("gait", gait)
    cfg.setdefault("env", {})
    cfg["ppo"] = {**PPO_DEFAULTS, **cfg.get("ppo", {})}
    cfg["runner"] = {**RUNNER_DEFAULTS, **cfg.get("runner", {})}
    cfg["model"] = {**MODEL_DEFAULTS, **cfg.get("model", {})}
    for st in sorted(stages, key=lambda st: st["from"]):
        if st["from"] <= iteration:
            for key, value in st["set"].items():
                _set(cfg, key, value)
    apply_overrides(cfg, overrides)
    cfg["stages"] = stages
    return cfg


def apply_overrides(cfg: dict, overrides: list[str]) -> None:
    """Set each ``KEY=VALUE`` of ``overrides`` (dotted keys, as ``--set`` takes them) in ``cfg``."""
    for ov in overrides:
        key, _, value = ov.partition("=")
        _set(cfg, key, parse_value(value))


def recipe_of(cfg: dict) -> dict:
    """What makes the policy: the config without the iteration budget and the thread count."""
    out = {k: v for k, v in cfg.items() if k != "iterations"}
    out["model"] = {**MODEL_DEFAULTS, **cfg.get("model", {})}  # records from before the key existed
    out["env"] = {k: v for k, v in cfg.get("env", {}).items() if k != "nthread"}
    out["runner"] = {k: v for k, v in cfg.get("runner", {}).items() if k not in ("collect_threads", "update_threads")}
    return out


def next_stage(stages: list[dict], iteration: int) -> int | None:
    """The first stage boundary after ``iteration`` (None: no more stages)."""
    later = [st["from"] for st in stages if st["from"] > iteration]
    return min(later) if later else None


def make_env_config(cfg: dict):
    from multigait_control.training.env import EnvConfig
    from multigait_control.training.rewards import TERMS, RewardConfig

    fields = {f.name for f in dataclasses.fields(EnvConfig)}
    env = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg["env"].items()}
    if "reward" in env:
        # Partial overrides: env.reward.alpha.velocity=4.0 keeps every other weight.
        base = RewardConfig()
        r = dict(env["reward"])
        for key in ("alpha", "beta"):
            unknown = set(r.get(key, {})) - set(TERMS)
            if unknown:
                raise ValueError(f"unknown reward terms {sorted(unknown)} in env.reward.{key}")
            r[key] = {**getattr(base, key), **r.get(key, {})}
        env["reward"] = RewardConfig(**r)
    if "joint" in env:
        from multigait_sim.dynamics import JointDynamics

        env["joint"] = JointDynamics(**env["joint"])
    if "obs" in env:
        from multigait_control.core.observation import ObservationConfig

        env["obs"] = ObservationConfig(**env["obs"])
    if "pd" in env:
        from multigait_sim.pd import PDConfig

        env["pd"] = PDConfig(**env["pd"])
    unknown = set(env) - fields
    if unknown:
        raise ValueError(f"unknown env settings {sorted(unknown)}")
    return EnvConfig(gait=cfg["gait"], seed=cfg.get("seed", 1), **env)


def algorithm_config(ppo: dict) -> dict:
    """rsl_rl's algorithm config from ours: the ``symmetry`` keys become its ``symmetry_cfg``."""
    alg = dict(ppo)
    mode = alg.pop("symmetry", "none")
    coef = float(alg.pop("mirror_loss_coef", 1.0))
    if mode not in SYMMETRY_MODES:
        raise ValueError(f"ppo.symmetry must be one of {SYMMETRY_MODES}, got {mode!r}")
    if mode != "none":
        alg["symmetry_cfg"] = {"data_augmentation_func": "multigait_control.training.symmetry:data_augmentation",
                               "use_data_augmentation": mode == "augment", "use_mirror_loss": mode == "mirror_loss",
                               "mirror_loss_coeff": coef}
    return alg


def build(cfg: dict, env):
    from rsl_rl.algorithms import PPO

    from multigait_control.training.model import native_bf16

    bf16 = bool(cfg.get("model", MODEL_DEFAULTS)["encoder_bf16"])
    if bf16 and not native_bf16():
        # Kept as asked (the recipe's numerics), but said loudly: emulated bfloat16 made the
        # walk 5.4x slower on an AVX2-only CPU.
        warnings.warn("model.encoder_bf16 is on but this CPU has no AMX-BF16 or AVX512-BF16: bfloat16 is "
                      "emulated and training runs several times slower (825 against 4,432 env steps/s "
                      "measured on an AVX2 CPU); pass --set model.encoder_bf16=false", stacklevel=2)

    train_cfg = {
        "algorithm": algorithm_config(cfg["ppo"]),
        "actor": {
            "class_name": "multigait_control.training.model:EstimatorActor",
            "hidden_dims": [256, 128],
            "encoder_dims": [512, 128],
            "decoder_dims": [128, 64],
            "activation": "elu",
            "obs_normalization": True,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": cfg.get("init_std", 1.0),
                                 "std_type": "scalar"},
            "encoder_bf16": bf16,
        },
        "critic": {"class_name": "MLPModel", "hidden_dims": [256, 128], "activation": "elu",
                   "obs_normalization": True},
        "obs_groups": {"actor": ["policy", "history"], "critic": ["critic"]},
        "num_steps_per_env": cfg["runner"]["num_steps_per_env"],
        "multi_gpu": None,
    }
    return PPO.construct_algorithm(env.get_observations(), env, train_cfg, "cpu")
