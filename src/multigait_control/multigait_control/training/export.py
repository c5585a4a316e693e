"""Export a trained gait policy to TorchScript with its metadata inside the file.

``python -m multigait_control.training.export trot`` exports runs/trot/latest.pt to
policies/trot.pt and writes policies/trot_record.json (the training record).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import torch

from multigait_control.policy_core import FORMAT, PolicyConfig
from multigait_msgs_py import robot
from multigait_msgs_py.gait_table import GAITS


def policy_metadata(env_cfg, record: dict) -> dict:
    """Everything a runner needs to check and run the policy, and where it came from."""
    gait = GAITS[env_cfg.gait]
    pc = PolicyConfig(control_dt=env_cfg.control_dt, obs=env_cfg.obs, pd=env_cfg.pd)
    meta = {"format": FORMAT, "gait": env_cfg.gait}
    meta.update(pc.expected_metadata())
    meta.update({
        "obs_dim": env_cfg.obs.obs_dim,
        "action_dim": robot.NUM_JOINTS,
        "pd": {"kp": env_cfg.pd.kp, "kd": env_cfg.pd.kd},
        "physics_dt": env_cfg.physics_dt,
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
    (out.parent / f"{env_cfg.gait}_record.json").write_text(json.dumps(record, indent=1))
    return out


def main(argv: list[str] | None = None) -> int:
    from multigait_control.training.env import GaitEnv
    from multigait_control.training.train import REPO, build, make_env_config

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("gait", choices=sorted(GAITS))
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
    print(f"exported {out} (iteration {record['iterations']}, {record['steps']} steps)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
