"""Feasibility maps of section 4.3.1 (Figs. 6 to 8) for one exported gait policy.

For each of the gait's two Table 6 frequencies, every forward command of the sweep runs
as one environment of the batched training environment (flat ground, no randomisation,
no projectiles, exact observations as the ROS stack's simulator gives them, or with the
training's observation noise under ``--obs-noise``) for ``duration`` s, with Gaussian noise of
``command_noise`` m/s added to the command at every control step (the policy sees the
noisy command; errors are measured against the noiseless one). A fall counts as a
failure and the robot restarts in place with the same command. The flat ground is
sized so that no run can reach its edge (``flat_ground_size``): on a fixed 60 m square
every run faster than about 0.8 m/s walked off the height field once in 40 s and that
counted as a fall.

Per command: failure rate (falls per second of the trial: the paper's "failures in a
time period divided by the length of the episode"), tracking RMSE of the body-frame
forward speed after the first second, mean contact-state error (|contact - expected
stance| averaged over feet and steps), CoT, and the share of steps with a thigh, a calf or
the trunk on the ground. The feasible range is the longest run of consecutive commands meeting
all three thresholds (failure 0.05, tracking 0.3 m/s, contact 0.3); the summary also gives
it with our speed criterion (SPEED_RATIO), with our body-contact one (BODY_CONTACT_MAX), and
with both.

    python -m multigait_control.evaluation.feasibility trot [--policy policies/trot.pt]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from multigait_control.core import metrics
from multigait_control.core.observation import COMMAND_SLICE, ObservationConfig
from multigait_control.core.paths import REPO
from multigait_control.core.policy_file import load_policy, trained_joint_dynamics, trained_target_margin
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py.gait_table import GAITS
from multigait_sim.dynamics import JointDynamics
from multigait_sim.pd import PDConfig, substeps

THRESHOLDS = {"failure_rate": 0.05, "tracking_rmse": 0.3, "contact_error": 0.3}
#: The fourth criterion (ours, not the paper's): at commands of at least MIN_COMMAND m/s the
#: mean forward speed is at least SPEED_RATIO of the command, so that a policy cannot
#: "track" a small command by marching in place within the 0.3 m/s RMSE threshold.
SPEED_RATIO = 0.8
MIN_COMMAND = 0.1
#: The fifth criterion (ours): a thigh, a calf or the trunk on the ground (robot.FALL_GEOMS and
#: robot.CALF_TOUCH_SENSORS: a knee carrying the robot or a leg swept flat, which would wear a
#: real A1's knees and which the CoT does not charge) in at most this share of the control steps.
BODY_CONTACT_MAX = 0.01
SWEEPS = {"walk": (0.0, 1.0), "trot": (0.0, 2.5), "gallop": (0.0, 3.0)}
#: Section 4.2.1: RMSE(dv_L), RMSE(dv_M), RMSE(dv_H) are taken at these commands (m/s).
TABLE6_SPEEDS = (0.375, 0.9, 1.5)


def flat_ground_size(commands: np.ndarray, duration: float, margin: float = 5.0) -> float:
    """Edge (m) of a flat ground square that a robot spawned near its centre cannot leave
    in ``duration`` s at the fastest of ``commands`` (m/s) in any heading, with ``margin``
    m to spare (the spawn heading is random, and the command noise adds speed)."""
    return 2.0 * (float(np.max(np.abs(commands))) * 1.2 * duration + margin)


def evaluate_commands(module, gait: str, frequency: float, commands: np.ndarray, duration: float = 40.0,
                      command_noise: float = 0.1, seed: int = 0, nthread: int = 2,
                      physics_dt: float = EnvConfig.physics_dt, settle: float = 1.0,
                      joint: JointDynamics = JointDynamics(), obs_noise: bool = False,
                      target_margin: float = 0.0, frequency_input: bool = False) -> dict:
    """Run each command as one environment; returns per-command metric arrays.

    ``joint``: the passive joint dynamics of the model (give the policy's trained ones,
    core.policy_file.trained_joint_dynamics). ``obs_noise``: False (default), exact readings, as
    the simulator's sensors give the ROS stack and as section 4.2 describes its trials (only the
    command is noisy); True: the observations carry the training noise
    (core.observation.ObservationConfig). ``target_margin``: how far (rad) beyond the joint
    range the PD targets may lie (give the policy's, core.policy_file.trained_target_margin).
    ``frequency_input``: the policy's observation carries the gait frequency
    (core.policy_file.trained_frequency_input).

    Errors, contacts and CoT are taken after the first ``settle`` seconds.
    """
    if duration <= settle:
        raise ValueError(f"duration ({duration} s) must exceed the settling time ({settle} s)")
    n = len(commands)
    cfg = EnvConfig(gait=gait, num_envs=n, num_models=1, nthread=nthread, randomize=False, curriculum=False,
                    projectile_rate=0.0, episode_length_s=duration + 1.0, zero_command_prob=0.0, seed=seed,
                    body_contact_calves=True,
                    physics_dt=physics_dt, init_noise=0.0, joint=joint, pd=PDConfig(target_margin=target_margin),
                    obs=replace(ObservationConfig() if obs_noise else ObservationConfig().noiseless(),
                                frequency_input=frequency_input),
                    flat_size=max(60.0, flat_ground_size(commands, duration + 1.0)))
    env = GaitEnv(cfg)
    env.fixed_command = np.stack([commands, np.zeros(n), np.zeros(n)], axis=1)
    env.fixed_frequency = np.full(n, frequency)
    env.reset_idx(np.arange(n), first=True)
    obs = env.get_observations()
    rng = np.random.default_rng(seed + 1)
    steps = int(round(duration / cfg.control_dt))
    skip = int(round(settle / cfg.control_dt))
    falls = np.zeros(n)
    sq_err = np.zeros(n)
    count = np.zeros(n)
    contact_err = np.zeros((n, 4))  # per leg (FR, FL, RR, RL)
    # Control steps (20 ms) with a thigh or the trunk on the ground at any physics step in them:
    # higher than evaluation.power's share of 1 ms samples, since one touch marks the whole step.
    body_contact = np.zeros(n)
    power = {k: np.zeros(n) for k in ("abs", "positive", "negative", "damping", "friction", "pd_damping",
                                      "net_abs", "leg_net")}
    speed = np.zeros(n)
    taken = []  # per step, the (n, 12) actions, for the jitter share
    base = env.fixed_command.copy()
    for k in range(steps):
        noisy = base.copy()
        noisy[:, 0] += rng.normal(0.0, command_noise, n)
        env.command[:] = noisy
        # The observation of this step was built with the previous command: rebuild its
        # command segment so the policy sees this step's noisy one.
        x = torch.cat([obs["policy"], obs["history"]], dim=1)
        x[:, COMMAND_SLICE] = torch.as_tensor(noisy * [cfg.obs.lin_vel_scale, cfg.obs.lin_vel_scale,
                                               cfg.obs.yaw_rate_scale], dtype=torch.float32)
        with torch.inference_mode():
            actions = module(x)
        obs, _, _, extras = env.step(actions)
        ev = extras["eval"]
        falls += ev["fell"]
        if k >= skip:
            ok = ~ev["fell"]
            sq_err += ok * (ev["lin_vel_b"][:, 0] - base[:, 0]) ** 2
            count += ok
            contact_err += ok[:, None] * np.abs(ev["contact"].astype(float) - (1.0 - ev["swing"]))
            body_contact += ok * ev["body_contact"]
            for key in power:
                power[key] += ok * ev["power_terms"][key]
            speed += ok * ev["lin_vel_b"][:, 0]
            taken.append(ev["action"])
    count = np.maximum(count, 1)
    mean_speed = speed / count
    mgv = ev["mass"] * metrics.GRAVITY * np.maximum(np.abs(mean_speed), metrics.COT_SPEED_FLOOR)
    taken = np.asarray(taken)  # (steps, n, 12)
    return {
        "command": commands.tolist(),
        "physics_substeps": env.nsub,  # per policy step: the PD runs this many times per control_dt
        "failure_rate": (falls / duration).tolist(),
        "tracking_rmse": np.sqrt(sq_err / count).tolist(),
        "contact_error": (contact_err.mean(axis=1) / count).tolist(),
        # the same per leg: which leg is off its schedule (core.gait_fidelity splits it further)
        "contact_error_per_leg": np.round(contact_err / count[:, None], 4).tolist(),
        # share of the measured control steps with a thigh, a calf or the trunk on the ground
        "body_contact_share": (body_contact / count).tolist(),
        "cot": (power["abs"] / count / mgv).tolist(),
        # eq. 24 as printed, |q_dot^T tau| / (m g v): for comparison with the paper only.
        "cot_net": (power["net_abs"] / count / mgv).tolist(),
        "mean_speed": mean_speed.tolist(),
        "speed_ratio": (mean_speed / np.maximum(commands, 1e-9)).tolist(),
        # metrics.power_breakdown's terms per command, from the batched run (W, shares, CoT).
        "power": [{**{f"{k}_w": round(float(v[i] / count[i]), 3) for k, v in power.items()},
                   **metrics.power_shares({k: v[i] for k, v in power.items()}),
                   "cot_positive": round(float(power["positive"][i] / count[i] / mgv[i]), 4),
                   "jitter": round(metrics.action_jitter(taken[:, i], cfg.control_dt), 4)}
                  for i in range(n)],
    }


def range_mean(result: dict, key: str, rng: tuple[float, float] | None) -> float | None:
    """Mean of ``result[key]`` over the commands inside ``rng`` (low, high m/s); None without a range."""
    if rng is None:
        return None
    return float(np.mean([x for x, v in zip(result[key], result["command"], strict=True) if rng[0] <= v <= rng[1]]))


def feasible_range(result: dict, thresholds: dict = THRESHOLDS, speed_ratio: float | None = None,
                   body_contact: float | None = None) -> tuple[float, float] | None:
    """Longest run of consecutive commands meeting every threshold, as (low, high) m/s; with
    ``speed_ratio``, commands of at least MIN_COMMAND must also reach that share of the command;
    with ``body_contact``, a thigh, a calf or the trunk may be on the ground in at most that share
    of the steps (results without ``body_contact_share``, from before it was measured, fail it)."""
    ok = np.ones(len(result["command"]), bool)
    for key, limit in thresholds.items():
        ok &= np.asarray(result[key]) < limit
    if body_contact is not None:
        ok &= np.asarray(result.get("body_contact_share", [np.inf] * len(ok))) <= body_contact
    if speed_ratio is not None:
        c = np.asarray(result["command"])
        ok &= (c < MIN_COMMAND) | (np.asarray(result["mean_speed"]) >= speed_ratio * c)
    best, start = None, None
    for i, good in enumerate(list(ok) + [False]):
        if good and start is None:
            start = i
        elif not good and start is not None:
            if best is None or i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    if best is None:
        return None
    c = result["command"]
    return float(c[best[0]]), float(c[best[1] - 1])


def plot(results: dict, gait: str, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for freq, r in results.items():
        for a, key in zip(ax, ("failure_rate", "tracking_rmse", "contact_error"), strict=True):
            a.plot(r["command"], r[key], marker=".", label=f"{freq} Hz")
    for a, key, title in zip(ax, THRESHOLDS, ("failure rate (1/s)", "tracking RMSE (m/s)", "contact-state error"),
                             strict=True):
        a.axhline(THRESHOLDS[key], color="k", ls="--", lw=0.8)
        a.set_title(f"{gait}: {title}")
        a.set_xlabel("forward command (m/s)")
        a.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gait", choices=sorted(GAITS))
    ap.add_argument("--policy", default="")
    ap.add_argument("--step", type=float, default=0.05, help="command spacing (m/s); the paper uses 0.02")
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--out", default=str(REPO / "results"))
    ap.add_argument("--nthread", type=int, default=2)
    ap.add_argument("--command-noise", type=float, default=0.1,
                    help="Gaussian noise (m/s) on the forward command at every step, as section 4.2.2; 0: none")
    ap.add_argument("--physics-dt", type=float, default=EnvConfig.physics_dt,
                    help=f"physics and PD step (s): {EnvConfig.physics_dt} as in training, 0.001 for the "
                         "paper's 1 kHz PD; must divide the policy period")
    ap.add_argument("--obs-noise", action=argparse.BooleanOptionalAction, default=False,
                    help="give the policy its observations with the training noise (default: exact readings, "
                         "as the ROS stack's simulator gives them and as section 4.2 describes its trials)")
    a = ap.parse_args(argv)
    try:  # GaitEnv would refuse it too; say so before the policy loads
        substeps(a.physics_dt, EnvConfig.control_dt)
    except ValueError as exc:
        ap.error(str(exc))
    policy = load_policy(a.policy or REPO / "policies" / f"{a.gait}.pt", gait=a.gait)
    lo, hi = SWEEPS[a.gait]
    # Section 4.2.1's three RMSE commands are always in the sweep.
    commands = np.unique(np.round(np.concatenate([np.arange(lo, hi + 1e-9, a.step), TABLE6_SPEEDS]), 4))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    results, summary = {}, {}
    t0 = time.time()
    joint = trained_joint_dynamics(policy.metadata)
    for freq in GAITS[a.gait].eval_frequencies:
        r = evaluate_commands(policy.module, a.gait, freq, commands, a.duration, nthread=a.nthread, joint=joint,
                              physics_dt=a.physics_dt, obs_noise=a.obs_noise, command_noise=a.command_noise,
                              target_margin=trained_target_margin(policy.metadata),
                              frequency_input=policy.frequency_input)
        results[str(freq)] = r
        rng = feasible_range(r)
        at = {f"rmse_at_{v}": r["tracking_rmse"][r["command"].index(v)] for v in TABLE6_SPEEDS}
        cot_at = {f"cot_at_{v}": r["cot"][r["command"].index(v)] for v in TABLE6_SPEEDS}
        summary[str(freq)] = {"feasible_range": rng,
                              "feasible_range_speed_ratio": feasible_range(r, speed_ratio=SPEED_RATIO),
                              "feasible_range_body_contact": feasible_range(r, body_contact=BODY_CONTACT_MAX),
                              "feasible_range_all": feasible_range(r, speed_ratio=SPEED_RATIO,
                                                                   body_contact=BODY_CONTACT_MAX),
                              **at, **cot_at, "cot_avg": range_mean(r, "cot", rng),
                              "cot_net_avg": range_mean(r, "cot_net", rng)}
        print(f"{a.gait} {freq} Hz: feasible {rng} (with the speed criterion "
              f"{summary[str(freq)]['feasible_range_speed_ratio']}, with the body-contact one "
              f"{summary[str(freq)]['feasible_range_body_contact']}, with both "
              f"{summary[str(freq)]['feasible_range_all']}), CoT_avg {summary[str(freq)]['cot_avg']} "
              f"(eq. 24 as printed: {summary[str(freq)]['cot_net_avg']}), "
              + ", ".join(f"RMSE@{v} {at[f'rmse_at_{v}']:.3f}" for v in TABLE6_SPEEDS))
    record = {"gait": a.gait, "policy": str(policy.path), "thresholds": THRESHOLDS,
              "speed_criterion": {"ratio": SPEED_RATIO, "min_command": MIN_COMMAND},
              "body_contact_criterion": BODY_CONTACT_MAX,
              "joint_dynamics": joint.to_metadata(), "physics_dt": a.physics_dt, "obs_noise": a.obs_noise,
              "target_margin": trained_target_margin(policy.metadata),
              "duration_s": a.duration, "command_noise": a.command_noise,
              "summary": summary, "results": results, "wall_time_s": round(time.time() - t0, 1),
              "training": {k: policy.metadata.get("training", {}).get(k) for k in ("steps", "iterations", "commits")}}
    (out / f"feasibility_{a.gait}.json").write_text(json.dumps(record, indent=1))
    plot(results, a.gait, out / f"feasibility_{a.gait}.png")
    print(f"wrote {out / f'feasibility_{a.gait}.json'} and .png in {record['wall_time_s']} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
