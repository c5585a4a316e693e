"""The gait selector's network (Table 1: 256-256-64) and its mixed action distribution, on rsl_rl.

rsl-rl-lib 5.5.1 takes any ``rsl_rl.modules.distribution.Distribution`` subclass by class name
in the actor's ``distribution_cfg``, and its PPO only calls the distribution's interface
(sample, log_prob, entropy, params, kl_divergence), so the library's MLPModel and PPO train
the selector unchanged; only the distribution is ours: ``GaitChoiceDistribution``.

The MLP outputs 6 numbers: gait logits (3) and, per gait, the mean of its normalised
frequency u (3). An action is (gait index as a float, u): the gait is drawn from the
categorical, then u from N(mean[gait], std[gait]); its log-probability is the sum of the two.
The KL between two such distributions is exact: KL(cat) + sum_g p_old(g) KL(N_old,g || N_new,g).

Stickiness (``model.stickiness`` in the YAML, kappa): the actor is ``SelectorModel``, rsl_rl's
MLPModel with kappa times the previous decision's one-hot gait (from the observation's
previous_action segment, not normalised) added to the gait logits. At kappa = 0 it is the
MLPModel. Why: a gait switch costs a decision penalty and a 0.3 s cross-fade, longer than one
0.2 s step, so under per-step independent exploration a single walking step amid trotting
ones earns less than a trotting one, although the walk held earns more at low speed
(docs/experiments/2026-12-24-selector-sticky-gaits.md): with kappa the untrained selector
explores a gait for several steps at a time, and the trained one keeps a gait until its logits
favour another by more than kappa (hysteresis). The exported module adds the same bias.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from rsl_rl.modules.distribution import Distribution
from rsl_rl.utils import unpad_trajectories
from tensordict import TensorDict
from torch.distributions import Categorical, Normal

from multigait_control.core.selector_observation import FREQUENCY_RANGES, SelectorObsConfig
from multigait_msgs_py.gait_table import GAIT_NAMES

NUM_GAITS = len(GAIT_NAMES)


def previous_gait_offset(obs_cfg: SelectorObsConfig = SelectorObsConfig()) -> int:
    """Index of the previous decision's one-hot gait (NUM_GAITS entries) in the observation."""
    offset = 0
    for name, n in obs_cfg.layout():
        if name == "previous_action":
            return offset
        offset += n
    raise ValueError("the selector observation has no previous_action segment")


class SelectorModel(MLPModel):
    """rsl_rl's MLPModel with the stickiness bias on the gait logits (module docstring).

    Args:
        stickiness: kappa, added to the logit of the previous decision's gait (0: MLPModel).
        previous_gait_offset: where the previous one-hot gait starts in the raw observation.
        Others: MLPModel's.
    """

    def __init__(self, obs, obs_groups, obs_set, output_dim, hidden_dims=(256, 256, 64), activation="elu",
                 obs_normalization=False, distribution_cfg=None, stickiness: float = 0.0,
                 previous_gait_offset: int = -1) -> None:
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        if stickiness and previous_gait_offset < 0:
            raise ValueError("a sticky selector needs the previous gait's offset in its observation")
        self.stickiness = float(stickiness)
        self.previous_gait_offset = int(previous_gait_offset)

    def raw_output(self, x: torch.Tensor) -> torch.Tensor:
        """The MLP's output (N, 6) for raw concatenated observations ``x`` (N, D), biased."""
        out = self.mlp(self.obs_normalizer(x))
        return sticky(out, x, self.stickiness, self.previous_gait_offset, NUM_GAITS)

    def forward(self, obs: TensorDict, masks=None, hidden_state=None, stochastic_output: bool = False):
        obs = unpad_trajectories(obs, masks) if masks is not None else obs  # as MLPModel.forward
        x = torch.cat([obs[g] for g in self.obs_groups], dim=-1)
        out = self.raw_output(x)
        if stochastic_output:
            self.distribution.update(out)
            return self.distribution.sample()
        return self.distribution.deterministic_output(out)


def sticky(out: torch.Tensor, x: torch.Tensor, stickiness: float, offset: int, num_gaits: int = 3) -> torch.Tensor:
    """``out`` (N, 2 num_gaits) with ``stickiness`` times the one-hot previous gait of ``x``
    (at ``offset``) added to its logits."""
    if stickiness == 0.0:
        return out
    bias = stickiness * x[:, offset:offset + num_gaits]
    return torch.cat([out[:, :num_gaits] + bias, out[:, num_gaits:]], dim=1)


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
        self.stickiness = float(getattr(actor, "stickiness", 0.0))
        self.previous_gait_offset = int(getattr(actor, "previous_gait_offset", -1))
        self.register_buffer("f_lo", torch.tensor([FREQUENCY_RANGES[g][0] for g in GAIT_NAMES]))
        self.register_buffer("f_hi", torch.tensor([FREQUENCY_RANGES[g][1] for g in GAIT_NAMES]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = sticky(self.mlp(self.obs_normalizer(x)), x, self.stickiness, self.previous_gait_offset,
                     self.num_gaits)
        u = out[:, self.num_gaits:].clamp(-1.0, 1.0)
        return torch.cat([out[:, :self.num_gaits], self.f_lo + (u + 1.0) * 0.5 * (self.f_hi - self.f_lo)], dim=1)


def train_config(cfg: dict, num_steps_per_env: int) -> dict:
    """rsl_rl's construct_algorithm config: the library's PPO and MLPModel, our distribution."""
    from multigait_control.training.config import algorithm_config

    ppo = {k: v for k, v in cfg["ppo"].items() if not k.startswith("estimator_")}
    ppo["class_name"] = "rsl_rl.algorithms:PPO"
    model = cfg.get("model", {})
    hidden = list(model.get("hidden_dims", [256, 256, 64]))
    return {
        "algorithm": algorithm_config(ppo),
        "actor": {"class_name": "multigait_control.training.selector_model:SelectorModel", "hidden_dims": hidden,
                  "activation": "elu", "obs_normalization": True,
                  "stickiness": float(model.get("stickiness", 0.0)), "previous_gait_offset": previous_gait_offset(),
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


def make_actor(obs_dim: int, hidden_dims=(256, 256, 64), init_std: float = 0.5, stickiness: float = 0.0,
               offset: int | None = None):
    """The selector's actor alone (SelectorModel with GaitChoiceDistribution), untrained, as
    train_config builds it: for tests and tools that need a selector module without an env.
    ``offset``: the previous gait's index in the observation (default: SelectorObsConfig's)."""
    obs = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    dist = {"class_name": "multigait_control.training.selector_model:GaitChoiceDistribution", "init_std": init_std}
    offset = previous_gait_offset() if offset is None else offset
    return SelectorModel(obs, {"actor": ["policy"]}, "actor", 2, list(hidden_dims), "elu", True, dist,
                         stickiness=stickiness, previous_gait_offset=offset)
