"""Warm start of the learned selector from Table 5's FSM before PPO (``warm_start:`` in a selector YAML).

Why it was tried: trained from a random network, the adopted selector draws the walk with
p = 0.001-0.003 at every command, though a walk held at 0.1-0.4 m/s earns 0.05-0.14 more per
step than any other decision (docs/experiments/2026-12-22-selector-reward-by-gait.md): walks
drawn at high commands fall early in training, and a walk drawn for one step among trots pays
two switches for 0.2 s of it, so once rare it is not learnt again. This starts the selector
where Table 5 is: its actor fitted to the FSM's decisions (behaviour cloning, labels smoothed so
that the other gaits are still drawn) and its critic to the returns the FSM earns, on the
selector's own environment and reward; PPO then moves from there. Measured 2026-12-23 and not
in the recipe: PPO kept the walk at 0.1-0.3 m/s for about 100 iterations and then gave it up
for the trot again (docs/experiments/2026-12-23-selector-warm-start.md).

Everything here runs on the runner's SelectorEnv and rsl_rl PPO (``alg.actor``/``alg.critic``,
selector_model.SelectorModel: ``raw_output``); the teacher sees the noiseless command.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from multigait_control.core.selection import fsm_select
from multigait_control.core.selector_observation import normalised_frequency
from multigait_msgs_py.gait_table import GAIT_NAMES


@dataclass(frozen=True)
class WarmStartConfig:
    """The FSM warm start.

    Attributes:
        steps: selector steps (0.2 s each) rolled out under the FSM, per env.
        epochs: passes of the actor's and the critic's fit over the rollout.
        batch_size: samples per gradient step.
        learning_rate: Adam's, for both fits.
        label_smoothing: share of the gait label spread over the three gaits (0.1: a confident
            FSM decision is drawn with p = 0.93, each other gait with 0.03).
        critic: also fit the critic to the FSM's discounted returns.
    """

    steps: int = 200
    epochs: int = 30
    batch_size: int = 512
    learning_rate: float = 1.0e-3
    label_smoothing: float = 0.1
    critic: bool = True

    @classmethod
    def from_dict(cls, d: dict) -> WarmStartConfig:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown warm_start settings {sorted(unknown)}")
        return cls(**d)


def fsm_actions(command_vx: np.ndarray) -> np.ndarray:
    """Table 5's decision per env as a selector action (N, 2): [gait index, u in [-1, 1]]."""
    decisions = [fsm_select(abs(v)) for v in np.asarray(command_vx, float)]
    gait = np.array([GAIT_NAMES.index(c.active_gait) for c in decisions], int)
    return np.c_[gait, normalised_frequency(gait, np.array([c.frequency for c in decisions]))]


def discounted_returns(rewards: np.ndarray, terminal: np.ndarray, bootstrap: np.ndarray, gamma: float) -> np.ndarray:
    """Returns (T, N) of rewards (T, N): 0 after a terminal step (a fall), ``bootstrap`` (N,)
    (the critic's value of the state after the last step) after the last one."""
    out = np.zeros_like(rewards, dtype=float)
    g = np.asarray(bootstrap, float)
    for t in range(len(rewards) - 1, -1, -1):
        g = rewards[t] + gamma * np.where(terminal[t], 0.0, g)
        out[t] = g
    return out


def collect(env, steps: int) -> dict[str, torch.Tensor]:
    """Roll ``env`` (SelectorEnv) for ``steps`` selector steps under the FSM; (T, N, ...) tensors."""
    obs = env.get_observations()
    rec: dict[str, list] = {k: [] for k in ("policy", "critic", "action", "reward", "fell", "time_out")}
    for _ in range(steps):
        action = fsm_actions(env.base_command[:, 0])
        rec["policy"].append(obs["policy"])
        rec["critic"].append(obs["critic"])
        rec["action"].append(torch.as_tensor(action, dtype=torch.float32))
        obs, reward, done, extras = env.step(torch.as_tensor(action, dtype=torch.float32))
        rec["reward"].append(reward)
        rec["time_out"].append(extras["time_outs"])
        rec["fell"].append(done & ~extras["time_outs"])
    out = {k: torch.stack(v) for k, v in rec.items()}
    out["last_critic"] = obs["critic"]
    return out


def _batches(n: int, batch_size: int, gen: torch.Generator):
    perm = torch.randperm(n, generator=gen)
    for i in range(0, n, batch_size):
        yield perm[i:i + batch_size]


def fit_actor(actor, obs: torch.Tensor, action: torch.Tensor, cfg: WarmStartConfig, gen: torch.Generator) -> dict:
    """Fit the actor's logits (cross-entropy) and its chosen gait's u mean (squared error) to
    the teacher's actions (M, 2) from observations (M, D); returns the final loss and accuracy."""
    actor.update_normalization(TensorDict({"policy": obs}, batch_size=[len(obs)]))
    gait, u = action[:, 0].long(), action[:, 1]
    opt = torch.optim.Adam(actor.mlp.parameters(), lr=cfg.learning_rate)
    k = len(GAIT_NAMES)
    for _ in range(cfg.epochs):
        for b in _batches(len(obs), cfg.batch_size, gen):
            out = actor.raw_output(obs[b])
            mean = out[:, k:].gather(1, gait[b, None])[:, 0]
            loss = F.cross_entropy(out[:, :k], gait[b], label_smoothing=cfg.label_smoothing) \
                + F.mse_loss(mean, u[b])
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        out = actor.raw_output(obs)
        acc = float((out[:, :k].argmax(1) == gait).float().mean())
        ce = float(F.cross_entropy(out[:, :k], gait))
        p = torch.softmax(out[:, :k], 1).gather(1, gait[:, None]).mean()
    return {"actor_accuracy": acc, "actor_cross_entropy": ce, "actor_teacher_prob": float(p)}


def fit_critic(critic, obs: torch.Tensor, data: dict, gamma: float, cfg: WarmStartConfig,
               gen: torch.Generator, rounds: int = 3) -> dict:
    """Fit the critic to the FSM's returns, re-bootstrapping the rollout's end (and its
    time-outs, as rsl_rl's PPO does) with the critic of the previous round."""
    T, N = data["reward"].shape
    critic.update_normalization(TensorDict({"critic": obs}, batch_size=[len(obs)]))
    opt = torch.optim.Adam(critic.mlp.parameters(), lr=cfg.learning_rate)
    value = lambda x: critic.mlp(critic.obs_normalizer(x))[:, 0]  # noqa: E731
    for _ in range(rounds):
        with torch.no_grad():
            v = value(obs).reshape(T, N).numpy()
            v_last = value(data["last_critic"]).numpy()
        r = data["reward"].numpy() + gamma * v * data["time_out"].numpy()
        target = torch.as_tensor(discounted_returns(r, data["fell"].numpy() | data["time_out"].numpy(), v_last, gamma),
                                 dtype=torch.float32).reshape(-1)
        for _ in range(max(cfg.epochs // rounds, 1)):
            for b in _batches(len(obs), cfg.batch_size, gen):
                loss = F.mse_loss(value(obs[b]), target[b])
                opt.zero_grad()
                loss.backward()
                opt.step()
    with torch.no_grad():
        err = value(obs) - target
    return {"critic_rmse": float(err.pow(2).mean().sqrt()), "return_mean": float(target.mean()),
            "return_std": float(target.std())}


def warm_start(alg, env, cfg: WarmStartConfig, gamma: float, seed: int = 1) -> dict:
    """Fit ``alg``'s actor (and critic) to the FSM on ``env``; returns what it measured."""
    gen = torch.Generator().manual_seed(seed)
    data = collect(env, cfg.steps)
    T, N = data["reward"].shape
    summary = {"steps": T * N, "fsm_reward_per_step": float(data["reward"].mean()),
               "fsm_fall_rate": float(data["fell"].float().mean())}
    summary.update(fit_actor(alg.actor, data["policy"].reshape(T * N, -1), data["action"].reshape(T * N, 2), cfg, gen))
    if cfg.critic:
        summary.update(fit_critic(alg.critic, data["critic"].reshape(T * N, -1), data, gamma, cfg, gen))
    return summary
