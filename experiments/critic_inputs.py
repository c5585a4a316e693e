"""Does the critic see what the reward depends on? How much of the velocity term's return its inputs explain.

Steps a run's checkpoint in its training environment with sampled actions (as PPO collects) and
records, per control step, the critic's inputs and the velocity error twice: as the run's reward
scores it (low-passed when ``env.reward.velocity_filter_periods`` > 0) and instantaneous (eq. 10
as printed). For each error it forms the return of the velocity kernel over ``--horizon`` steps,
discounted by the run's gamma, and fits it with an MLP from the critic's inputs without and with
the velocity filter's state (critic_layout.REWARD_STATE_LAYOUT), trained on three quarters of the
environments and scored (R^2) on the rest.

    python -m experiments.critic_inputs walk --set env.reward.velocity_filter_periods=1.0 \\
        --set env.reward.beta.velocity=40 --steps 700 --horizon 150

If the filter's state adds to the fit of the filtered return but not of the instantaneous one,
the filtered reward depends on history that a critic without that state cannot value.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from experiments import training_power
from multigait_control.core.observation import PROPRIO_DIM
from multigait_control.training import rewards as R
from multigait_control.training.critic_layout import CRITIC_SHARED_DIM, PRIVILEGED_DIM, REWARD_STATE_DIM
from multigait_control.training.run_env import load_run

REWARD_STATE_START = PROPRIO_DIM + CRITIC_SHARED_DIM + PRIVILEGED_DIM


def horizon_returns(r: np.ndarray, done: np.ndarray, time_out: np.ndarray, gamma: float,
                    horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """(G, valid), each (T, N): G[t] = sum_{k < horizon} gamma^k r[t + k] up to and including the
    step whose ``done`` ends the episode (a fall: nothing after it counts); ``valid`` where the
    window fits in the record and no time-out cuts it before its last step (a time-out's return
    would go on past the record). ``r``, ``done`` (falls and time-outs), ``time_out``: (T, N)."""
    T, N = r.shape
    done, time_out = np.asarray(done, bool), np.asarray(time_out, bool)
    G = np.zeros((T, N))
    valid = np.zeros((T, N), bool)
    for t in range(T - horizon + 1):
        alive = np.ones(N, bool)
        ok = np.ones(N, bool)
        for k in range(horizon):
            G[t] += alive * gamma**k * r[t + k]
            if k < horizon - 1:
                ok &= ~(alive & time_out[t + k])
            alive &= ~done[t + k]
        valid[t] = ok
    return G, valid


def fit_r2(X: np.ndarray, G: np.ndarray, valid: np.ndarray, seed: int = 0, iterations: int = 3000,
           hidden: int = 256) -> dict:
    """An MLP (2 x ``hidden``, ELU; the critic's first layer is 256 wide) fitted to G from X on
    the valid samples of the first three quarters of the environments; R^2 and residual RMS on
    the valid samples of the last quarter. X: (T, N, F), G and valid: (T, N)."""
    N = G.shape[1]
    train, test = valid.copy(), valid.copy()
    train[:, 3 * N // 4:] = False
    test[:, : 3 * N // 4] = False
    if not train.any() or not test.any():
        raise ValueError("no valid sample to fit or to score: record more steps than the horizon")
    x_tr, y_tr, x_te, y_te = X[train], G[train], X[test], G[test]
    mu, sd = x_tr.mean(0), x_tr.std(0) + 1e-6
    y_mu, y_sd = y_tr.mean(), y_tr.std() + 1e-9
    scale = lambda x: torch.as_tensor((x - mu) / sd, dtype=torch.float32)  # noqa: E731
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(X.shape[-1], hidden), torch.nn.ELU(), torch.nn.Linear(hidden, hidden),
                              torch.nn.ELU(), torch.nn.Linear(hidden, 1))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    xt, yt = scale(x_tr), torch.as_tensor((y_tr - y_mu) / y_sd, dtype=torch.float32)
    for _ in range(iterations):
        idx = torch.randint(0, len(xt), (min(4096, len(xt)),), generator=gen)
        loss = torch.mean(torch.square(net(xt[idx]).squeeze(-1) - yt[idx]))
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        pred = net(scale(x_te)).squeeze(-1).numpy() * y_sd + y_mu
    mse = float(np.mean(np.square(pred - y_te)))
    return {"r2": 1.0 - mse / float(np.var(y_te)), "residual_rms": mse**0.5, "return_std": float(np.std(y_te)),
            "n_train": int(train.sum()), "n_test": int(test.sum())}


def record(runner, steps: int) -> dict[str, np.ndarray]:
    """(T, N, ...) arrays over ``steps`` sampled-action steps: the critic's inputs without the
    reward's state ("critic"), the velocity filter's state before each step ("filter"), the
    scored and the instantaneous velocity error after it, and the done and time-out flags."""
    env, alg = runner.env, runner.alg
    filtered = env.cfg.reward.velocity_filter_periods > 0
    scored = env._rewards
    rec: dict[str, list[np.ndarray]] = {k: [] for k in ("critic", "filter", "error", "error_instant", "done",
                                                         "time_out")}

    def rewards(m: dict):  # the instantaneous error, read before the filter replaces the velocity
        rec["error_instant"].append(R.velocity_error(env.command, m["lin_vel_b"], m["qvel"][:, 5],
                                                     env.cfg.reward.yaw_weight))
        return scored(m)

    env._rewards = rewards
    try:
        obs = env.get_observations()
        with torch.inference_mode():
            for _ in range(steps):
                critic = obs["critic"].numpy()
                if filtered:  # the reward's state comes after the privileged segments (training.critic_layout)
                    critic = np.delete(critic, np.s_[REWARD_STATE_START:REWARD_STATE_START + REWARD_STATE_DIM], axis=1)
                rec["critic"].append(critic.copy())
                rec["filter"].append(env.vel_filtered.copy())
                obs, _, dones, extras = env.step(alg.act(obs))
                rec["error"].append(extras["eval"]["errors"]["velocity"].copy())
                rec["done"].append(dones.numpy().copy())
                rec["time_out"].append(extras["time_outs"].numpy().copy())
    finally:
        env._rewards = scored
    return {k: np.stack(v) for k, v in rec.items()}


def main(argv: list[str] | None = None) -> int:
    ap = training_power.build_parser(__doc__)
    ap.set_defaults(steps=700, warmup=0)
    ap.add_argument("--horizon", type=int, default=150, help="steps of each return (150: 3 s)")
    ap.add_argument("--instant-beta", type=float, default=None,
                    help="velocity beta of the instantaneous kernel (default: the run's own, before --set)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="change the run's config, e.g. the velocity filter and beta to score under")
    a, run_dir = training_power.parse_run_args(argv, ap=ap)
    if a.horizon < 1 or a.horizon >= a.steps:
        ap.error(f"--horizon must be within [1, --steps), got {a.horizon}")
    with load_run(a.gait, run_dir, a.set) as (runner, rec_json):
        cfg = runner.env.cfg.reward
        gamma = runner.alg.gamma
        # the run's own beta as recorded, before --set changes it; the default's if it set none
        recorded = rec_json["config"].get("env", {}).get("reward", {}).get("beta", {}).get("velocity")
        instant_beta = a.instant_beta or recorded or cfg.beta["velocity"]
        data = record(runner, a.steps)
    report = {"gait": a.gait, "run_dir": str(run_dir), "iteration": rec_json["iterations"], "set": a.set,
              "steps": a.steps, "horizon": a.horizon, "gamma": gamma,
              "velocity_filter_periods": cfg.velocity_filter_periods, "fits": {}}
    targets = {"instantaneous": np.exp(-instant_beta * np.square(data["error_instant"]))}
    if cfg.velocity_filter_periods > 0:
        targets["scored (filtered)"] = np.exp(-cfg.beta["velocity"] * np.square(data["error"]))
    for name, r in targets.items():
        G, valid = horizon_returns(r, data["done"], data["time_out"], gamma, a.horizon)
        for feats, X in (("critic", data["critic"]),
                         ("critic + filter state", np.concatenate([data["critic"], data["filter"]], -1))):
            fit = report["fits"][f"{name} / {feats}"] = fit_r2(X, G, valid)
            print(f"{name:18s} from {feats:22s}: R^2 {fit['r2']:.3f}, residual {fit['residual_rms']:.2f} "
                  f"of return std {fit['return_std']:.2f} ({fit['n_test']} test samples)")
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
