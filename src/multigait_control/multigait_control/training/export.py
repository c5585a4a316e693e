"""Export a trained gait policy to TorchScript with its metadata inside the file.

``python -m multigait_control.training.export trot`` exports runs/trot/latest.pt to
policies/trot.pt and writes policies/trot_record.json (the training record), the learning
curve beside it; ``export eg`` does the same for runs/eg (the EG baseline, train_eg.yaml).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from multigait_control.core.policy_file import FORMAT, PolicyConfig
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAITS


def policy_metadata(env_cfg, record: dict) -> dict:
    """Everything a runner needs to check and run the policy, and where it came from."""
    gait = GAITS[env_cfg.gait]
    pc = PolicyConfig(control_dt=env_cfg.control_dt, obs=env_cfg.obs, pd=env_cfg.pd)
    meta = {"format": FORMAT, "gait": env_cfg.gait}
    if not env_cfg.obs.phase_input:
        # the EG baseline: no gait command; env_cfg.gait only picked its terrain column and the
        # critic's phase clock (config/train_eg.yaml)
        meta.update(gait="eg", emergent_gait=True)
    meta.update(pc.expected_metadata())
    meta.update({
        "obs_dim": env_cfg.obs.obs_dim,
        "action_dim": robot.NUM_JOINTS,
        "pd": {"kp": env_cfg.pd.kp, "kd": env_cfg.pd.kd, "target_margin": env_cfg.pd.target_margin},
        "physics_dt": env_cfg.physics_dt,
        # The passive joint dynamics it was trained on (multigait_sim.dynamics); policies
        # exported before this field trained on damping 1.0, friction loss 0.2, armature 0.01.
        "joint_dynamics": env_cfg.joint.to_metadata(),
        "joint_damping_range": list(env_cfg.joint_damping_range) if env_cfg.joint_damping_range else None,
        "gait_params": {
            "phase_offset": list(gait.phase_offset), "duty_cycle": gait.duty,
            "nominal_frequency": gait.frequency, "trained_frequency_range": list(env_cfg.freq_range),
            "trained_vx_range": list(env_cfg.vx_range),
        },
        "training": {
            "commits": record.get("commits", []), "seed": record.get("seed"),
            "iterations": record.get("iterations"), "steps": record.get("steps"),
            "wall_time_s": record.get("wall_time_s"), "final_metrics": record.get("final_metrics"),
            "config": record.get("config"),
            "env_config": json.loads(json.dumps(dataclasses.asdict(env_cfg), default=list)),
        },
    })
    return meta


def export_policy(alg, env_cfg, record: dict, out: Path) -> Path:
    module = torch.jit.script(alg.get_policy().as_jit().to("cpu").eval())
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = policy_metadata(env_cfg, record)
    torch.jit.save(module, str(out), _extra_files={"metadata.json": json.dumps(meta, indent=1)})
    # named after the file (policies/trot.pt: trot_record.json), so eg.pt cannot overwrite trot's
    (out.parent / f"{out.stem}_record.json").write_text(json.dumps(record, indent=1))
    return out


def plot_curve(curve_csv: Path, out_png: Path, gait: str) -> None:
    """Learning curves of a run: reward, episode length, speed error, CoT, action std."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(curve_csv) as f:
        rows = list(csv.DictReader(f))
    keys = [("mean_reward", "mean episode reward"), ("mean_episode_length", "episode length (steps)"),
            ("metrics_vel_error", "velocity error (m/s)"), ("metrics_cot", "CoT (with exploration noise)"),
            ("action_std", "action std"), ("curriculum_level", "terrain level")]
    steps = [float(r["steps"]) / 1e6 for r in rows]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6))
    for ax, (k, title) in zip(axes.ravel(), keys, strict=True):
        pts = [(x, float(r[k])) for x, r in zip(steps, rows, strict=True) if r.get(k) not in (None, "")]
        if pts:
            ax.plot(*zip(*pts, strict=True), lw=0.8)
        ax.set_title(f"{gait}: {title}")
        ax.set_xlabel("env steps (M)")
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from multigait_control.core.paths import REPO
    from multigait_control.training.config import build, make_env_config
    from multigait_control.training.env import GaitEnv

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("gait", choices=[*sorted(GAITS), "eg"], help="the run's name: a gait, or eg (the EG baseline)")
    ap.add_argument("--run-dir")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    run_dir = Path(args.run_dir or REPO / "runs" / args.gait)
    record = json.loads((run_dir / "record.json").read_text())
    cfg = record["config"]
    env_cfg = make_env_config(cfg)
    env = GaitEnv(dataclasses.replace(env_cfg, num_envs=4, num_models=1, nthread=0))
    alg = build(cfg, env)
    alg.load(torch.load(run_dir / "latest.pt", weights_only=False), None, strict=True)
    out = export_policy(alg, env_cfg, record, Path(args.out) if args.out else REPO / "policies" / f"{args.gait}.pt")
    curve = run_dir / "curve.csv"
    if curve.exists():
        import shutil

        shutil.copy(curve, out.parent / f"{out.stem}_curve.csv")  # beside its file, as the record
        plot_curve(curve, out.parent / f"{out.stem}_curve.png", args.gait)
    print(f"exported {out} (iteration {record['iterations']}, {record['steps']} steps)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
