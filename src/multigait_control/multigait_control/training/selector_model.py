"""The gait selector's network (Table 1: 256-256-64) and its mixed action distribution, on rsl_rl.

rsl-rl-lib 5.5.1 takes any ``rsl_rl.modules.distribution.Distribution`` subclass by class name
in the actor's ``distribution_cfg``, and its PPO only calls the distribution's interface
(sample, log_prob, entropy, params, kl_divergence), so the library's MLPModel and PPO train
the selector unchanged; only the distribution is ours: ``GaitChoiceDistribution``.

The MLP outputs 6 numbers: gait logits (3) and, per gait, the mean of its normalised
frequency u (3). An action is (gait index as a float, u): the gait is drawn from the
categorical, then u from N(mean[gait], std[gait]); its log-probability is the sum of the two.
The KL between two such distributions is exact: KL(cat) + sum_g p_old(g) KL(N_old,g || N_new,g).
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.modules.distribution import Distribution
from torch.distributions import Categorical, Normal

from multigait_control.core.selector_observation import FREQUENCY_RANGES
from multigait_msgs_py.gait_table import GAIT_NAMES

NUM_GAITS = len(GAIT_NAMES)


class GaitChoiceDistribution(Distribution):
    """Categorical gait x Gaussian per-gait normalised frequency (module docstring).

    Args:
        output_dim: the action's size, 2 ([gait index, u]).
        init_std: initial std of u (a state-independent parameter per gait).
    """

    def __init__(self, output_dim: int, init_std: float = 0.5, std_range: tuple[float, float] = (0.02, 2.0)):
        super().__init__(output_dim)
        if output_dim != 2:
            raise ValueError(f"GaitChoiceDistribution makes 2-number actions [gait, u], not {output_dim}")
        self.std_param = nn.Parameter(init_std * torch.ones(NUM_GAITS))
        self.std_range = tuple(std_range)
        self._logits = self._mean = self._std = None
        Normal.set_default_validate_args(False)
        Categorical.set_default_validate_args(False)

    def update(self, mlp_output: torch.Tensor) -> None:
        self._logits = mlp_output[..., :NUM_GAITS]
        self._mean = mlp_output[..., NUM_GAITS:]
        self._std = self.std_param.clamp(*self.std_range).expand_as(self._mean)

    def sample(self) -> torch.Tensor:
        g = Categorical(logits=self._logits).sample()
        m = self._mean.gather(-1, g[..., None])
        s = self._std.gather(-1, g[..., None])
        return torch.cat([g[..., None].to(m.dtype), torch.normal(m, s)], dim=-1)

    def deterministic_output(self, mlp_output: torch.Tensor) -> torch.Tensor:
        return mlp_output

    def as_deterministic_output_module(self) -> nn.Module:
        return nn.Identity()

    @property
    def input_dim(self) -> int:
        return 2 * NUM_GAITS

    @property
    def mean(self) -> torch.Tensor:
        return self._mean

    @property
    def std(self) -> torch.Tensor:
        return self._std

    @property
    def entropy(self) -> torch.Tensor:
        p = torch.softmax(self._logits, dim=-1)
        return Categorical(logits=self._logits).entropy() + (p * Normal(self._mean, self._std).entropy()).sum(-1)

    @property
    def params(self) -> tuple[torch.Tensor, ...]:
        return (self._logits, self._mean, self._std)

    def log_prob(self, outputs: torch.Tensor) -> torch.Tensor:
        g = outputs[..., 0].round().long().clamp(0, NUM_GAITS - 1)
        m = self._mean.gather(-1, g[..., None])[..., 0]
        s = self._std.gather(-1, g[..., None])[..., 0]
        return Categorical(logits=self._logits).log_prob(g) + Normal(m, s).log_prob(outputs[..., 1])

    def kl_divergence(self, old_params, new_params) -> torch.Tensor:
        (lo, mo, so), (ln, mn, sn) = old_params, new_params
        po = torch.softmax(lo, dim=-1)
        kl_cat = (po * (torch.log_softmax(lo, -1) - torch.log_softmax(ln, -1))).sum(-1)
        kl_n = torch.distributions.kl_divergence(Normal(mo, so), Normal(mn, sn))
        return kl_cat + (po * kl_n).sum(-1)


class SelectorModule(nn.Module):
    """The exported selector: observation (N, D) -> [gait logits (3), frequency per gait (3, Hz)],
    the frequency the mean u clipped to [-1, 1] and mapped to the gait's FREQUENCY_RANGES."""

    def __init__(self, actor) -> None:
        super().__init__()
        jit = actor.as_jit()  # rsl_rl's copy of the normaliser and the MLP
        self.obs_normalizer = jit.obs_normalizer
        self.mlp = jit.mlp
        self.num_gaits = NUM_GAITS
        self.register_buffer("f_lo", torch.tensor([FREQUENCY_RANGES[g][0] for g in GAIT_NAMES]))
        self.register_buffer("f_hi", torch.tensor([FREQUENCY_RANGES[g][1] for g in GAIT_NAMES]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.mlp(self.obs_normalizer(x))
        u = out[:, self.num_gaits:].clamp(-1.0, 1.0)
        return torch.cat([out[:, :self.num_gaits], self.f_lo + (u + 1.0) * 0.5 * (self.f_hi - self.f_lo)], dim=1)


def train_config(cfg: dict, num_steps_per_env: int) -> dict:
    """rsl_rl's construct_algorithm config: the library's PPO and MLPModel, our distribution."""
    from multigait_control.training.config import algorithm_config

    ppo = {k: v for k, v in cfg["ppo"].items() if not k.startswith("estimator_")}
    ppo["class_name"] = "rsl_rl.algorithms:PPO"
    hidden = list(cfg.get("model", {}).get("hidden_dims", [256, 256, 64]))
    return {
        "algorithm": algorithm_config(ppo),
        "actor": {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": hidden, "activation": "elu",
                  "obs_normalization": True,
                  "distribution_cfg": {"class_name": "multigait_control.training.selector_model:GaitChoiceDistribution",
                                       "init_std": cfg.get("init_std", 0.5)}},
        "critic": {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": hidden, "activation": "elu",
                   "obs_normalization": True},
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "num_steps_per_env": num_steps_per_env,
        "multi_gpu": None,
    }


def build_selector(cfg: dict, env):
    from rsl_rl.algorithms import PPO

    return PPO.construct_algorithm(env.get_observations(), env, train_config(cfg, cfg["runner"]["num_steps_per_env"]),
                                   "cpu")


def make_actor(obs_dim: int, hidden_dims=(256, 256, 64), init_std: float = 0.5):
    """The selector's actor alone (rsl_rl MLPModel with GaitChoiceDistribution), untrained, as
    train_config builds it: for tests and tools that need a selector module without an env."""
    from rsl_rl.models import MLPModel
    from tensordict import TensorDict

    obs = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    dist = {"class_name": "multigait_control.training.selector_model:GaitChoiceDistribution", "init_std": init_std}
    return MLPModel(obs, {"actor": ["policy"]}, "actor", 2, list(hidden_dims), "elu", True, dist)
