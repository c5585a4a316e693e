"""The training loop as a class (after rsl_rl's OnPolicyRunner): build, load, learn, save, export.

``PPOTrainer`` owns one environment and one PPO algorithm under one config (a stage of the
recipe); ``TrainLog`` owns the outputs a run leaves behind: ``curve.csv`` (one row per
iteration, columns kept across resumes), TensorBoard scalars and the progress bar.
Checkpoints (``latest.pt``) carry the algorithm state, the iteration and the curricula;
``record.json`` carries the config and its history, commits, seed, steps and wall time.
"""

from __future__ import annotations

import csv
import json
import os
import time
from pathlib import Path

import numpy as np
import torch

from multigait_control.training.config import build, git_commit, make_env_config, recipe_of
from multigait_control.training.critic_layout import REWARD_STATE_DIM
from multigait_control.training.model import widen_actor_inputs, widen_critic_inputs


def rollout(env, alg, obs, num_steps: int, threads: int, on_step=None):
    """``num_steps`` env steps of the acting policy into ``alg``'s storage, then the returns,
    with ``threads`` torch threads; ``on_step(reward, dones, extras)`` sees each step (tensors
    (N,), (N,) and the env's extras). Returns the last observation. The one rollout loop of
    training and of the training benchmark."""
    torch.set_num_threads(threads)
    with torch.inference_mode():
        for _ in range(num_steps):
            actions = alg.act(obs)
            obs, rew, dones, extras = env.step(actions)
            alg.process_env_step(obs, rew, dones, extras)
            if on_step is not None:
                on_step(rew, dones, extras)
        alg.compute_returns(obs)
    return obs


class TrainLog:
    """curve.csv, TensorBoard and the progress bar of one training session."""

    def __init__(self, run_dir: Path, gait: str, start_it: int, total_it: int):
        from torch.utils.tensorboard import SummaryWriter
        from tqdm import tqdm

        self.writer = SummaryWriter(str(run_dir / "tb"))
        self.curve_path = run_dir / "curve.csv"
        self.new_curve = not self.curve_path.exists() or self.curve_path.stat().st_size == 0
        self.curve = open(self.curve_path, "a", newline="")
        self.curve_writer = None
        self.bar = tqdm(range(start_it, total_it), initial=start_it, total=total_it, desc=f"train {gait}")
        self.shown = {"mean_reward": 0.0, "mean_episode_length": 0.0, "metrics_vel_error": 0.0,
                      "curriculum_level": 0.0}

    def write(self, row: dict) -> None:
        it = row["iteration"]
        for k, v in row.items():
            if k != "iteration":
                self.writer.add_scalar(k, v, it)
        if self.curve_writer is None:
            from multigait_control.training.rewards import TERMS

            fixed = [f"reward_{k}" for k in TERMS] + ["episode_fall_rate", "curriculum_level", "curriculum_vx_max"]
            names = list(row.keys()) + [k for k in fixed if k not in row]
            if not self.new_curve:
                # Appending: keep the file's own column order (a resumed run's first row may
                # carry its keys in another order); a column the header lacks (logged by newer
                # code) is added at the end, the earlier rows left empty there.
                with open(self.curve_path, newline="") as f:
                    rows = list(csv.reader(f))
                header = rows[0] if rows else names
                added = [k for k in names if k not in header]
                names = header + added
                if added:
                    self.curve.close()
                    with open(self.curve_path, "w", newline="") as f:
                        csv.writer(f).writerows([names] + [r + [""] * len(added) for r in rows[1:]])
                    self.curve = open(self.curve_path, "a", newline="")
            self.curve_writer = csv.DictWriter(self.curve, fieldnames=names, extrasaction="ignore", restval="")
            if self.new_curve:
                self.curve_writer.writeheader()
        self.curve_writer.writerow(row)
        # why: episode statistics are absent from an iteration in which no episode ended; show the last ones
        self.shown.update({k: row[k] for k in self.shown if k in row})
        s = self.shown
        self.bar.set_postfix(rew=f"{s['mean_reward']:.1f}", len=f"{s['mean_episode_length']:.0f}",
                             verr=f"{s['metrics_vel_error']:.2f}", lvl=f"{s['curriculum_level']:.1f}")

    def flush(self) -> None:
        self.curve.flush()

    def close(self) -> None:
        self.writer.close()
        self.curve.close()
        self.bar.close()


class PPOTrainer:
    """PPO on one GaitEnv under one config; ``learn`` runs iterations, ``save``/``load`` the checkpoint."""

    def __init__(self, cfg: dict, run_dir: Path, gait: str, collect_threads: int, update_threads: int):
        from multigait_control.training.env import GaitEnv

        self.stages = cfg.pop("stages")
        torch.manual_seed(cfg.get("seed", 1))
        self.cfg, self.run_dir, self.gait = cfg, run_dir, gait
        self.collect_threads, self.update_threads = collect_threads, update_threads
        self.env_cfg = make_env_config(cfg)
        self.env = GaitEnv(self.env_cfg)
        self.alg = build(cfg, self.env)
        self.latest = run_dir / "latest.pt"
        self.record_path = run_dir / "record.json"
        self.record = {"gait": gait, "config": cfg, "seed": cfg.get("seed", 1), "iterations": 0, "steps": 0,
                       "wall_time_s": 0.0, "commits": []}

    # ------------------------------------------------------------ checkpoints
    def _widen(self, state: dict) -> dict[str, int]:
        """Widen a checkpoint trained without this config's optional inputs (the reward's state,
        the gait frequency), in place; returns how many inputs the actor and the critic gained.
        The frequency's normaliser starts at the mean and variance of a uniform draw over
        ``freq_range``; the reward's state at mean 0, variance 1 (it is a velocity)."""
        cfg = self.env.cfg
        lo, hi = cfg.freq_range
        freq_stats = ((lo + hi) / 2, max((hi - lo) ** 2 / 12, 1e-4))
        extras = [(0.0, 1.0)] * (REWARD_STATE_DIM if cfg.reward.velocity_filter_periods > 0 else 0)
        extras += [freq_stats] if cfg.obs.frequency_input else []
        actor, critic = self.alg.actor.state_dict(), self.alg.critic.state_dict()
        n_actor = actor["obs_normalizer._mean"].shape[1] - state["actor_state_dict"]["obs_normalizer._mean"].shape[1]
        n_critic = critic["mlp.0.weight"].shape[1] - state["critic_state_dict"]["mlp.0.weight"].shape[1]
        if n_critic > len(extras) or n_actor > (1 if cfg.obs.frequency_input else 0):
            raise ValueError(f"the checkpoint {self.latest} has {n_actor} actor / {n_critic} critic inputs fewer "
                             "than this config's, more than its optional inputs account for")
        tail = extras[len(extras) - n_critic:] if n_critic > 0 else []
        return {"actor": widen_actor_inputs(state, cfg.obs.policy_dim, cfg.obs.obs_dim, *zip(*[freq_stats] * n_actor)),
                "critic": widen_critic_inputs(state, critic["mlp.0.weight"].shape[1], *zip(*tail))}

    def load(self) -> None:
        """Resume from latest.pt (algorithm, record, curricula) if there is one, and note the
        commit and any config change in the record."""
        env, record = self.env, self.record
        if self.latest.exists():
            state = torch.load(self.latest, weights_only=False)
            added = self._widen(state)
            self.alg.load(state, None, strict=True)
            if self.record_path.exists():
                record = self.record = json.loads(self.record_path.read_text())
            for part, n in added.items():
                if n:
                    print(f"{part} widened by {n} inputs (training.critic_layout, core.observation)")
                    record.setdefault(f"{part}_widened", []).append({"iteration": record["iterations"], "inputs": n})
            print(f"resumed from {self.latest} at iteration {record['iterations']}")
            if "curriculum" in state:
                try:
                    env.load_curriculum_state(state["curriculum"])
                    env.reset_idx(np.arange(env.num_envs), first=True)
                except ValueError as exc:
                    print(f"curriculum restarts from level 0: {exc}")
        commit = git_commit()
        if commit not in record["commits"]:
            record["commits"].append(commit)
        # A resumed run may continue under a changed config (a reward weight, say): keep every
        # config with the iteration it took effect, so the record says how the policy was made.
        history = record.setdefault("config_history", [{"iteration": 0, "config": record["config"]}])
        if recipe_of(history[-1]["config"]) != recipe_of(self.cfg):
            history.append({"iteration": record["iterations"], "config": self.cfg})
            print(f"config changed at iteration {record['iterations']}; recorded in {self.record_path}")
        record["config"] = self.cfg
        record["stages"] = self.stages

    def save(self, log: TrainLog | None = None) -> None:
        d = self.alg.save()
        d["iter"] = self.record["iterations"]
        d["curriculum"] = self.env.curriculum_state()
        tmp = self.run_dir / "latest.tmp"
        torch.save(d, tmp)
        os.replace(tmp, self.latest)
        self.record_path.write_text(json.dumps(self.record, indent=1))
        if log is not None:
            log.flush()

    def export(self, out: Path) -> Path:
        from multigait_control.training.export import export_policy

        return export_policy(self.alg, self.env_cfg, self.record, out)

    # ------------------------------------------------------------------ loop
    def collect(self, obs, stats: dict) -> tuple[object, dict[str, list[float]]]:
        """One rollout of num_steps_per_env steps into the algorithm's storage; returns the
        last observation and the env's per-step logs."""
        logs: dict[str, list[float]] = {}

        def on_step(rew, dones, extras):
            stats["ep_reward"] += rew
            stats["ep_len"] += 1
            d = dones.bool()
            if d.any():
                stats["done_rewards"].extend(stats["ep_reward"][d].tolist())
                stats["done_lens"].extend(stats["ep_len"][d].tolist())
                stats["ep_reward"][d] = 0
                stats["ep_len"][d] = 0
            for k, v in extras["log"].items():
                logs.setdefault(k, []).append(float(v))

        obs = rollout(self.env, self.alg, obs, self.cfg["runner"]["num_steps_per_env"], self.collect_threads, on_step)
        return obs, logs

    def learn(self, end_it: int, max_minutes: float | None, stop_requested: list) -> str:
        """Iterations up to ``end_it`` (or ``max_minutes``, or a signal in ``stop_requested``),
        checkpointing every save_interval; returns "done", "stopped" (time or signal)."""
        record, alg, env, n = self.record, self.alg, self.env, self.env.num_envs
        n_steps = self.cfg["runner"]["num_steps_per_env"]
        log = TrainLog(self.run_dir, self.gait, record["iterations"], self.cfg["iterations"])
        t_session = time.time()
        obs = env.get_observations()
        alg.train_mode()
        stats = {"ep_reward": torch.zeros(n), "ep_len": torch.zeros(n), "done_rewards": [], "done_lens": []}
        outcome = "done"
        try:
            for it in range(record["iterations"], end_it):
                t0 = time.time()
                obs, logs = self.collect(obs, stats)
                t_collect = time.time() - t0
                torch.set_num_threads(self.update_threads)
                losses = alg.update()
                t_learn = time.time() - t0 - t_collect
                record["iterations"] = it + 1
                record["steps"] += n_steps * n
                record["wall_time_s"] += time.time() - t0
                last_r, last_l = stats["done_rewards"][-200:], stats["done_lens"][-200:]
                row = {"iteration": it + 1, "steps": record["steps"], "wall_time_s": round(record["wall_time_s"], 1),
                       "mean_reward": sum(last_r) / max(len(last_r), 1),
                       "mean_episode_length": sum(last_l) / max(len(last_l), 1),
                       "collect_s": round(t_collect, 3), "learn_s": round(t_learn, 3),
                       "action_std": float(alg.get_policy().output_std.detach().mean()),
                       "learning_rate": float(alg.learning_rate)}
                row.update({k.strip("/").replace("/", "_"): sum(v) / len(v) for k, v in sorted(logs.items())})
                row.update({f"loss_{k}": v for k, v in losses.items()})
                log.write(row)
                log.bar.update(1)
                record["final_metrics"] = row
                if (it + 1) % self.cfg["runner"]["save_interval"] == 0:
                    self.save(log)
                if max_minutes is not None and time.time() - t_session > 60 * max_minutes:
                    print(f"stopping after {max_minutes:.1f} min at iteration {it + 1}")
                    outcome = "stopped"
                    break
                if stop_requested:
                    print(f"signal {stop_requested[0]}: checkpoint at iteration {it + 1} and stop")
                    outcome = "stopped"
                    break
        except BaseException:
            log.close()
            raise  # the last checkpoint stays the last good one
        self.save(log)
        log.close()
        return outcome


#: The trainer's former name: runs started before the rename resume through train.py either way.
Runner = PPOTrainer
