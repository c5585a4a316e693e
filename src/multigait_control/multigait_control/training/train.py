"""Train one gait policy with PPO: ``python -m multigait_control.training.train trot``.

Resumes from ``<run_dir>/latest.pt`` when it exists (so an interrupted run continues
with the same command), writes TensorBoard logs, a CSV learning curve and a
checkpoint every ``save_interval`` iterations, and exports the TorchScript policy
with its metadata at the end (``--export``).

Overrides: ``--set env.num_envs=128 --set ppo.learning_rate=3e-4``.

Stages: the YAML's ``stages`` list changes settings from a given iteration on, e.g.
``- {from: 850, set: {ppo.entropy_coef: 0.001}}``, so that one command replays the whole
recipe a committed policy was trained with. At a stage boundary the run checkpoints and
continues in the same process under the new config (exactly what a resume would do);
``--set`` overrides win over every stage.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import torch

from multigait_control.core.paths import REPO
from multigait_control.training.config import build, git_commit, load_config, make_env_config, next_stage, recipe_of


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=["walk", "trot", "gallop"])
    ap.add_argument("--config", help="YAML config (default: config/train_<gait>.yaml)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config entry")
    ap.add_argument("--run-dir", help="checkpoint/log folder (default: runs/<gait>)")
    ap.add_argument("--iterations", type=int, help="train until this many iterations in total")
    ap.add_argument("--max-minutes", type=float, default=None, help="stop (and checkpoint) after this wall time")
    ap.add_argument("--export", action="store_true", help="export policies/<gait>.pt at the end")
    ap.add_argument("--torch-threads", type=int, default=None,
                    help="torch threads in every phase (default: runner.collect_threads while collecting, "
                         "runner.update_threads in the PPO update)")
    args = ap.parse_args(argv)

    run_dir = Path(args.run_dir or REPO / "runs" / args.gait)
    run_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    while True:
        done = json.loads((run_dir / "record.json").read_text())["iterations"] if (run_dir / "latest.pt").exists() \
            else 0
        cfg = load_config(args.gait, args.config, args.set, iteration=done)
        if args.iterations:
            cfg["iterations"] = args.iterations
        minutes_left = None if args.max_minutes is None else args.max_minutes - (time.time() - t_start) / 60.0
        if minutes_left is not None and minutes_left <= 0:
            print(f"stopping after {args.max_minutes} min at iteration {done}")
            return 0
        outcome = train_session(args, cfg, run_dir, minutes_left)
        if outcome != "stage":
            return 0


def train_session(args, cfg: dict, run_dir: Path, max_minutes: float | None) -> str:
    """Train from the latest checkpoint under ``cfg`` until the iteration budget, the next
    stage boundary, ``max_minutes`` or a signal; returns "done", "stage" or "stopped"."""
    stages = cfg.pop("stages")
    torch.manual_seed(cfg.get("seed", 1))

    from torch.utils.tensorboard import SummaryWriter
    from tqdm import tqdm

    from multigait_control.training.env import GaitEnv

    env_cfg = make_env_config(cfg)
    env = GaitEnv(env_cfg)
    alg = build(cfg, env)

    record_path = run_dir / "record.json"
    record = {"gait": args.gait, "config": cfg, "seed": cfg.get("seed", 1), "iterations": 0, "steps": 0,
              "wall_time_s": 0.0, "commits": []}
    latest = run_dir / "latest.pt"
    if latest.exists():
        state = torch.load(latest, weights_only=False)
        alg.load(state, None, strict=True)
        record = json.loads(record_path.read_text()) if record_path.exists() else record
        print(f"resumed from {latest} at iteration {record['iterations']}")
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
    if recipe_of(history[-1]["config"]) != recipe_of(cfg):
        history.append({"iteration": record["iterations"], "config": cfg})
        print(f"config changed at iteration {record['iterations']}; recorded in {record_path}")
    record["config"] = cfg
    record["stages"] = stages

    writer = SummaryWriter(str(run_dir / "tb"))
    curve_path = run_dir / "curve.csv"
    new_curve = not curve_path.exists() or curve_path.stat().st_size == 0
    curve = open(curve_path, "a", newline="")
    curve_writer = None

    n_steps = cfg["runner"]["num_steps_per_env"]
    start_it = record["iterations"]
    total_it = cfg["iterations"]
    stage_at = next_stage(stages, start_it)
    end_it = min(total_it, stage_at) if stage_at is not None else total_it
    t_session = time.time()
    obs = env.get_observations()
    alg.train_mode()
    ep_reward = torch.zeros(env.num_envs)
    ep_len = torch.zeros(env.num_envs)
    done_rewards: list[float] = []
    done_lens: list[float] = []
    bar = tqdm(range(start_it, end_it), initial=start_it, total=total_it, desc=f"train {args.gait}")
    shown = {"mean_reward": 0.0, "mean_episode_length": 0.0, "metrics_vel_error": 0.0, "curriculum_level": 0.0}
    outcome = "stage" if end_it < total_it else "done"

    def save():
        d = alg.save()
        d["iter"] = record["iterations"]
        d["curriculum"] = env.curriculum_state()
        torch.save(d, run_dir / "latest.tmp")
        os.replace(run_dir / "latest.tmp", latest)
        record_path.write_text(json.dumps(record, indent=1))
        curve.flush()

    stop_requested = []

    def request_stop(signum, frame):
        stop_requested.append(signum)

    # SIGINT/SIGTERM end the run after the current iteration, with a checkpoint, so that a
    # session that ends (or a Ctrl-C) loses nothing and the same command resumes.
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)

    # Physics and the update never run at once: torch takes one thread beside MuJoCo's
    # rollout threads while collecting and both cores in the update (measured, README).
    collect_threads = args.torch_threads or cfg["runner"]["collect_threads"]
    update_threads = args.torch_threads or cfg["runner"]["update_threads"]
    for it in bar:
        t0 = time.time()
        logs: dict[str, list[float]] = {}
        torch.set_num_threads(collect_threads)
        with torch.inference_mode():
            for _ in range(n_steps):
                actions = alg.act(obs)
                obs, rew, dones, extras = env.step(actions)
                alg.process_env_step(obs, rew, dones, extras)
                ep_reward += rew
                ep_len += 1
                d = dones.bool()
                if d.any():
                    done_rewards.extend(ep_reward[d].tolist())
                    done_lens.extend(ep_len[d].tolist())
                    ep_reward[d] = 0
                    ep_len[d] = 0
                for k, v in extras["log"].items():
                    logs.setdefault(k, []).append(float(v))
            t_collect = time.time() - t0
            alg.compute_returns(obs)
        torch.set_num_threads(update_threads)
        losses = alg.update()
        t_learn = time.time() - t0 - t_collect
        record["iterations"] = it + 1
        record["steps"] += n_steps * env.num_envs
        record["wall_time_s"] += time.time() - t0
        row = {"iteration": it + 1, "steps": record["steps"], "wall_time_s": round(record["wall_time_s"], 1),
               "mean_reward": sum(done_rewards[-200:]) / max(len(done_rewards[-200:]), 1),
               "mean_episode_length": sum(done_lens[-200:]) / max(len(done_lens[-200:]), 1),
               "collect_s": round(t_collect, 3), "learn_s": round(t_learn, 3),
               "action_std": float(alg.get_policy().output_std.detach().mean()),
               "learning_rate": float(alg.learning_rate)}
        row.update({k.strip("/").replace("/", "_"): sum(v) / len(v) for k, v in sorted(logs.items())})
        row.update({f"loss_{k}": v for k, v in losses.items()})
        for k, v in row.items():
            if k != "iteration":
                writer.add_scalar(k, v, it + 1)
        if curve_writer is None:
            from multigait_control.training.rewards import TERMS

            fixed = [f"reward_{k}" for k in TERMS] + ["episode_fall_rate", "curriculum_level", "curriculum_vx_max"]
            names = list(row.keys()) + [k for k in fixed if k not in row]
            if not new_curve:
                # Appending: keep the file's own column order (a resumed run's first row may
                # carry its keys in another order, or ones the header does not have).
                with open(curve_path, newline="") as f:
                    names = next(csv.reader(f), names)
            curve_writer = csv.DictWriter(curve, fieldnames=names, extrasaction="ignore", restval="")
            if new_curve:
                curve_writer.writeheader()
        curve_writer.writerow(row)
        # why: episode statistics are absent from an iteration in which no episode ended; show the last ones
        shown.update({k: row[k] for k in ("mean_reward", "mean_episode_length", "metrics_vel_error",
                                          "curriculum_level") if k in row})
        bar.set_postfix(rew=f"{shown['mean_reward']:.1f}", len=f"{shown['mean_episode_length']:.0f}",
                        verr=f"{shown['metrics_vel_error']:.2f}", lvl=f"{shown['curriculum_level']:.1f}")
        record["final_metrics"] = row
        if (it + 1) % cfg["runner"]["save_interval"] == 0:
            save()
        if max_minutes is not None and time.time() - t_session > 60 * max_minutes:
            print(f"stopping after {args.max_minutes} min at iteration {it + 1}")
            outcome = "stopped"
            break
        if stop_requested:
            print(f"signal {stop_requested[0]}: checkpoint at iteration {it + 1} and stop")
            outcome = "stopped"
            break
    save()
    writer.close()
    curve.close()
    bar.close()
    if outcome == "stage":
        print(f"stage boundary at iteration {end_it}: continuing under the next stage's config")
        return outcome
    if args.export:
        from multigait_control.training.export import export_policy

        out = export_policy(alg, env_cfg, record, REPO / "policies" / f"{args.gait}.pt")
        print(f"exported {out}")
    return outcome


if __name__ == "__main__":
    raise SystemExit(main())
