"""The single-gait policy of section 3.1 (Table 1 sizes) on rsl_rl's MLPModel, and its PPO.

Actor ("policy" + "history" observation groups, in that order):
    encoder mu (history 750 -> 512 -> 128 -> [z_mean (16), z_logvar (16), v_hat (3)])  eq. 2
    decoder eta ([z (16), v_hat (3)] -> 128 -> 64 -> s_t (30))                         eq. 3
    backbone rho ([z_mean, v_hat, policy obs (53)] -> 256 -> 128 -> 12 actions)        eq. 4
The encoder is trained by the PPO gradient through the backbone and by the estimator
loss (velocity MSE + reconstruction MSE + beta KL), which ``EstimatorPPO`` runs as its
own pass over the rollout after ``super().update()``. The history holds s_{t-1..t-h}
and the decoder reconstructs s_t, i.e. eq. 3's "next state" relative to the history.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from tensordict import TensorDict

from multigait_control.training.symmetry import MirrorSymmetry

LATENT_DIM = 16
VEL_DIM = 3
PROPRIO_DIM = 30


def native_bf16() -> bool:
    """True when this CPU multiplies bfloat16 in hardware (AMX-BF16 or AVX512-BF16).

    Without it autocast emulates bfloat16, and ``model.encoder_bf16`` slows training down
    instead: on an AVX2-only AMD EPYC the walk ran 825 env steps/s with it against 4,432
    without (``training.train_benchmark --gait walk --iterations 3``; docs/experiments).
    """
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        flags = ""
    if flags:
        return bool(re.search(r"\b(amx_bf16|avx512_bf16)\b", flags))
    return "AMX" in torch.backends.cpu.get_cpu_capability()


class EstimatorActor(MLPModel):
    """MLPModel whose latent is [z, v_hat, policy obs], z and v_hat from the history encoder."""

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims=(256, 128),
        encoder_dims=(512, 128),
        decoder_dims=(128, 64),
        activation: str = "elu",
        obs_normalization: bool = True,
        distribution_cfg: dict | None = None,
        encoder_bf16: bool = False,
    ) -> None:
        groups = obs_groups[obs_set]
        if groups[-1] != "history":
            raise ValueError(f"EstimatorActor needs 'history' as its last observation group, got {groups}")
        self.history_dim = obs["history"].shape[-1]
        self.policy_dim = sum(obs[g].shape[-1] for g in groups[:-1])
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        self.encoder = MLP(self.history_dim, 2 * LATENT_DIM + VEL_DIM, list(encoder_dims), activation)
        self.decoder = MLP(LATENT_DIM + VEL_DIM, PROPRIO_DIM, list(decoder_dims), activation)
        self.encoder_bf16 = encoder_bf16

    def _get_latent_dim(self) -> int:
        return LATENT_DIM + VEL_DIM + self.policy_dim

    def encode(self, normalized: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, obs_dim) normalised obs -> z_mean (B, 16), z_logvar (B, 16), v_hat (B, 3), float32.

        With ``encoder_bf16`` the encoder's matrix products run in bfloat16 (weights and
        gradients stay float32): the 750 -> 512 layer is two thirds of the network's
        arithmetic, and with AMX a PPO mini-batch step ran 1.5x faster here (docs/experiments). Its
        outputs are cast back to float32, so the backbone, the critic and the PPO losses are
        computed as before; the exported policy runs the encoder in float32.
        """
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.encoder_bf16):
            out = self.encoder(normalized[:, self.policy_dim :])
        out = out.float()
        return out[:, :LATENT_DIM], out[:, LATENT_DIM : 2 * LATENT_DIM], out[:, 2 * LATENT_DIM :]

    def get_latent(self, obs, masks=None, hidden_state=None) -> torch.Tensor:
        x = super().get_latent(obs, masks, hidden_state)
        z, _, v_hat = self.encode(x)
        return torch.cat([z, v_hat, x[:, : self.policy_dim]], dim=-1)

    def estimator_loss(self, obs: TensorDict, kl_weight: float = 1e-3) -> dict[str, torch.Tensor]:
        """Velocity, reconstruction and KL losses on a batch; targets in obs['estimator_target']."""
        x = super().get_latent(obs)
        z_mean, z_logvar, v_hat = self.encode(x)
        z_logvar = z_logvar.clamp(-8.0, 4.0)
        z = z_mean + torch.randn_like(z_mean) * torch.exp(0.5 * z_logvar)
        recon = self.decoder(torch.cat([z, v_hat], dim=-1))
        target = obs["estimator_target"]
        vel = (v_hat - target[:, :VEL_DIM]).pow(2).mean()
        rec = (recon - target[:, VEL_DIM:]).pow(2).mean()
        kl = -0.5 * torch.mean(torch.sum(1 + z_logvar - z_mean.pow(2) - z_logvar.exp(), dim=-1))
        return {"velocity": vel, "reconstruction": rec, "kl": kl, "total": vel + rec + kl_weight * kl}

    def as_jit(self) -> nn.Module:
        return _JitEstimatorActor(self)


class _JitEstimatorActor(nn.Module):
    """TorchScript form: flat observation (B, obs_dim) in OBS_LAYOUT order -> actions (B, 12)."""

    def __init__(self, model: EstimatorActor) -> None:
        super().__init__()
        self.policy_dim = model.policy_dim
        self.latent_dim = LATENT_DIM
        self.obs_normalizer = copy.deepcopy(model.obs_normalizer)
        self.encoder = copy.deepcopy(model.encoder)
        self.mlp = copy.deepcopy(model.mlp)
        self.deterministic_output = model.distribution.as_deterministic_output_module()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.obs_normalizer(x)
        out = self.encoder(x[:, self.policy_dim :])
        z = out[:, : self.latent_dim]
        v_hat = out[:, 2 * self.latent_dim :]
        return self.deterministic_output(self.mlp(torch.cat([z, v_hat, x[:, : self.policy_dim]], dim=-1)))

    @torch.jit.export
    def estimate_velocity(self, x: torch.Tensor) -> torch.Tensor:
        """v_hat (B, 3) in m/s, body frame."""
        x = self.obs_normalizer(x)
        return self.encoder(x[:, self.policy_dim :])[:, 2 * self.latent_dim :]

    @torch.jit.export
    def reset(self) -> None:
        pass


def widen_critic_inputs(state: dict, n_inputs: int, mean=(), var=()) -> int:
    """Pad a checkpoint's critic (``state`` as EstimatorPPO.save writes it, changed in place)
    to ``n_inputs`` observation inputs, the new ones appended last; returns how many were added.

    The new inputs get zero weights, zero Adam moments and normaliser statistics ``mean`` and
    ``var`` (one per new input; by default mean 0 and variance 1), so the widened critic
    computes what the saved one did until training moves them: a policy trained without the
    optional critic segments (training.critic_layout) can be fine-tuned with them.
    """
    n_old = state["critic_state_dict"]["mlp.0.weight"].shape[1]
    if n_inputs < n_old:
        raise ValueError(f"the checkpoint's critic has {n_old} inputs, more than the {n_inputs} asked for")
    return _widen_first_layer(state, "critic_state_dict", n_inputs - n_old, n_old, n_old, mean, var)


def widen_actor_inputs(state: dict, policy_dim: int, obs_dim: int, mean=(), var=()) -> int:
    """Pad a checkpoint's actor (changed in place) to a policy group of ``policy_dim`` inputs and
    an observation of ``obs_dim`` (policy group then history), the new inputs appended to the
    policy group (core.observation: the gait frequency after the last action); returns how many.

    As ``widen_critic_inputs``: zero weights (the policy group is the last part of the MLP's
    input, after z and v_hat), zero Adam moments, normaliser statistics ``mean`` / ``var``, so
    the widened actor acts exactly as the saved one until training moves them.
    """
    n_old = state["actor_state_dict"]["obs_normalizer._mean"].shape[1]
    extra = obs_dim - n_old
    if extra < 0:
        raise ValueError(f"the checkpoint's actor has {n_old} inputs, more than the {obs_dim} asked for")
    cols = state["actor_state_dict"]["mlp.0.weight"].shape[1]
    return _widen_first_layer(state, "actor_state_dict", extra, policy_dim - extra, cols, mean, var)


def _widen_first_layer(state: dict, key: str, extra: int, norm_at: int, col_at: int, mean, var) -> int:
    """Insert ``extra`` inputs at ``norm_at`` of the normaliser and ``col_at`` of mlp.0's columns."""
    if extra == 0:
        return 0
    sd = state[key]
    w = sd["mlp.0.weight"]
    stats = {"_mean": list(mean) or [0.0] * extra, "_var": list(var) or [1.0] * extra}
    stats["_std"] = [v**0.5 for v in stats["_var"]]
    if any(len(v) != extra for v in stats.values()):
        raise ValueError(f"give one mean and one variance per new input ({extra})")
    sd["mlp.0.weight"] = torch.cat([w[:, :col_at], w.new_zeros(w.shape[0], extra), w[:, col_at:]], dim=1)
    for name, fill in stats.items():
        k = f"obs_normalizer.{name}"
        if k in sd:
            t = sd[k]
            sd[k] = torch.cat([t[:, :norm_at], t.new_tensor([fill]), t[:, norm_at:]], dim=1)
    moments = [p for p in state.get("optimizer_state_dict", {}).get("state", {}).values()
               if p.get("exp_avg") is not None and p["exp_avg"].shape == w.shape]
    if len(moments) != 1:
        raise ValueError(f"expected one optimiser entry shaped like the {key}'s first layer {tuple(w.shape)}, "
                         f"found {len(moments)}")
    for k in ("exp_avg", "exp_avg_sq"):
        m = moments[0][k]
        moments[0][k] = torch.cat([m[:, :col_at], m.new_zeros(m.shape[0], extra), m[:, col_at:]], dim=1)
    return extra


class EstimatorPPO(PPO):
    """PPO plus the estimator's supervised pass over the same rollout."""

    def __init__(self, *args, estimator_lr: float = 1e-3, estimator_epochs: int = 2,
                 estimator_kl_weight: float = 1e-3, **kwargs) -> None:
        # Built here, not by rsl_rl (which would build its own Symmetry first): the actor is
        # feed-forward, so rsl_rl's recurrent-policy check has nothing to refuse.
        symmetry_cfg = kwargs.pop("symmetry_cfg", None)
        super().__init__(*args, **kwargs)
        self.symmetry = MirrorSymmetry(**symmetry_cfg) if symmetry_cfg else None
        actor = self._raw_actor
        self.estimator_lr = estimator_lr
        self.estimator_epochs = estimator_epochs
        self.estimator_kl_weight = estimator_kl_weight
        self.estimator_optimizer = torch.optim.Adam(
            list(actor.encoder.parameters()) + list(actor.decoder.parameters()), lr=estimator_lr
        )

    def _policy_params(self, obs: TensorDict) -> tuple[torch.Tensor, ...]:
        with torch.no_grad():
            self.actor(obs, stochastic_output=True)
            return tuple(p.clone() for p in self.actor.output_distribution_params)

    def _kl(self, old: tuple[torch.Tensor, ...], new: tuple[torch.Tensor, ...]) -> float:
        return float(self.actor.get_kl_divergence(old, new).mean())

    def update(self) -> dict[str, float]:
        """PPO's update, then the estimator pass; the losses also say how far each moved the
        policy: ``policy_kl_ppo`` (rollout policy to after PPO and the normaliser update) and
        ``policy_kl_estimator`` (after PPO to after the estimator pass), KL summed over the
        action dims and averaged over every 6th sample of the rollout.

        The estimator shares the encoder with the policy, so its optimiser moves the policy
        outside PPO's trust region: at estimator lr 1e-3 that pass moved the trained trot by KL
        0.034-0.072 per iteration, 2-4x PPO's own step (desired_kl 0.01); at 1e-4, 0.002-0.004.
        """
        probe = self.storage.observations.flatten(0, 1)[::6]
        rollout = tuple(p.flatten(0, 1)[::6].clone() for p in self.storage.distribution_params)
        losses = super().update()
        after_ppo = self._policy_params(probe)
        obs = self.storage.observations.flatten(0, 1)
        actor: EstimatorActor = self._raw_actor
        total = {"velocity": 0.0, "reconstruction": 0.0, "kl": 0.0}
        count = 0
        batch = obs.batch_size[0] // self.num_mini_batches
        for _ in range(self.estimator_epochs):
            perm = torch.randperm(obs.batch_size[0])
            for i in range(self.num_mini_batches):
                idx = perm[i * batch : (i + 1) * batch]
                loss = actor.estimator_loss(obs[idx], self.estimator_kl_weight)
                self.estimator_optimizer.zero_grad()
                loss["total"].backward()
                nn.utils.clip_grad_norm_(actor.encoder.parameters(), self.max_grad_norm)
                self.estimator_optimizer.step()
                for k in total:
                    total[k] += float(loss[k].detach())
                count += 1
        losses.update({f"estimator_{k}": v / max(count, 1) for k, v in total.items()})
        losses["policy_kl_ppo"] = self._kl(rollout, after_ppo)
        losses["policy_kl_estimator"] = self._kl(after_ppo, self._policy_params(probe))
        return losses

    def save(self) -> dict:
        d = super().save()
        d["estimator_optimizer_state_dict"] = self.estimator_optimizer.state_dict()
        return d

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        it = super().load(loaded_dict, load_cfg, strict)
        if "estimator_optimizer_state_dict" in loaded_dict and (load_cfg is None or load_cfg.get("optimizer")):
            self.estimator_optimizer.load_state_dict(loaded_dict["estimator_optimizer_state_dict"])
            # load_state_dict restores the saved lr; the config's is the one a resumed recipe asks for
            for group in self.estimator_optimizer.param_groups:
                group["lr"] = self.estimator_lr
        return it
