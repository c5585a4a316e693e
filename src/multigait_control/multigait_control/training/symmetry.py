"""Left-right mirror of the training observations and actions, for rsl_rl's Symmetry extension.

Mittal et al., "Symmetry Considerations for Learning Task Symmetric Robot Policies" (ICRA
2024): PPO sees every transition twice, as recorded and mirrored through the trunk's sagittal
plane (y -> -y), so the policy learns one gait for both sides. Why here: the recipe-3 trot
does 1.7-1.9x the work with its front-left leg as with its front-right one at 0.9 and 1.5 m/s
(docs/experiments, "Where the power goes within a stride").

The mirror of the A1 (x forward, y left, z up; legs FR, FL, RR, RL, joints hip, thigh, calf):
- legs swap FR <-> FL and RR <-> RL; a hip (abduction, rotation about x) changes sign, a thigh
  or calf (rotation about y) keeps it; the nominal pose is left-right symmetric, so joint
  offsets from it mirror as joints do;
- vectors (gravity in the body frame, linear velocity, the command's v_y) flip y; axial
  vectors (angular velocity, the command's yaw rate) keep y and flip x and z;
- the phase signal and the per-leg contacts swap with their legs. A mirrored trot
  is a trot half a period on; a mirrored walk or gallop has the opposite footfall order, a
  gait the single-gait policy is never commanded, so the option is meant for the trot.

Every segment of every observation group is a signed permutation, so the mirror is one
index array and one sign array per group, and applying it twice gives the input back.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch
from rsl_rl.extensions import Symmetry
from tensordict import TensorDict

from multigait_control.core.observation import COMMAND_DIM, PHASE_DIM, PROPRIO_DIM, ObservationConfig
from multigait_msgs_py.robot import JOINTS_PER_LEG, LEGS, NUM_JOINTS

#: Leg index of each leg's mirror image (FR <-> FL, RR <-> RL).
MIRROR_LEG = {"FR": "FL", "FL": "FR", "RR": "RL", "RL": "RR"}
LEG_MIRROR = tuple(LEGS.index(MIRROR_LEG[leg]) for leg in LEGS)
#: Sign of each joint of a leg under the mirror: the hip turns about x, thigh and calf about y.
JOINT_SIGN = {"hip": -1.0, "thigh": 1.0, "calf": 1.0}


class SignedPermutation:
    """y = x[..., index] * sign over the last axis; ``then`` concatenates segments."""

    def __init__(self, index, sign) -> None:
        self.index = np.asarray(index, dtype=np.int64)
        self.sign = np.asarray(sign, dtype=np.float32)
        if self.index.shape != self.sign.shape or sorted(self.index.tolist()) != list(range(len(self.index))):
            raise ValueError("a signed permutation needs one sign per index and every index once")

    def __len__(self) -> int:
        return len(self.index)

    def then(self, *others: SignedPermutation) -> SignedPermutation:
        index, sign, offset = [self.index], [self.sign], len(self)
        for o in others:
            index.append(o.index + offset)
            sign.append(o.sign)
            offset += len(o)
        return SignedPermutation(np.concatenate(index), np.concatenate(sign))

    def repeat(self, times: int) -> SignedPermutation:
        return self.then(*([self] * (times - 1)))

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        index = torch.as_tensor(self.index, device=x.device)
        return x[..., index] * torch.as_tensor(self.sign, dtype=x.dtype, device=x.device)


def _vector(signs) -> SignedPermutation:
    return SignedPermutation(np.arange(len(signs)), signs)


def per_leg(width: int, signs=None) -> SignedPermutation:
    """Per-leg blocks of ``width`` numbers in LEGS order, swapped with their mirror legs."""
    signs = np.ones(width) if signs is None else np.asarray(signs, float)
    index = np.concatenate([np.arange(width) + width * LEG_MIRROR[i] for i in range(len(LEGS))])
    return SignedPermutation(index, np.tile(signs, len(LEGS)))


POLAR = _vector([1.0, -1.0, 1.0])  # gravity direction, linear velocity
AXIAL = _vector([-1.0, 1.0, -1.0])  # angular velocity
JOINTS = per_leg(len(JOINTS_PER_LEG), [JOINT_SIGN[j] for j in JOINTS_PER_LEG])
COMMAND = _vector([1.0, -1.0, -1.0])  # v_x, v_y, yaw rate
PHASE = per_leg(PHASE_DIM // len(LEGS))  # [sin, cos] per leg
CONTACTS = per_leg(1)
SCALAR = _vector([1.0])
#: The proprioceptive state s (core.observation): gravity, angular velocity, q - q0, q_dot.
PROPRIO = POLAR.then(AXIAL, JOINTS, JOINTS)
ACTIONS = JOINTS
assert len(PROPRIO) == PROPRIO_DIM and len(COMMAND) == COMMAND_DIM and len(ACTIONS) == NUM_JOINTS


@lru_cache(maxsize=8)
def group_mirrors(history_length: int = ObservationConfig().history_length,
                  reward_state: bool = False, frequency: bool = False) -> dict[str, SignedPermutation]:
    """The mirror of each observation group of training.env.GaitEnv, keyed by group name, for
    a history of ``history_length`` states; ``reward_state``: the critic carries
    critic_layout.REWARD_STATE_LAYOUT (the velocity filter's (v_x, v_y, yaw rate), mirrored as a
    command); ``frequency``: the policy group and the critic end with the gait frequency (kept)."""
    shared = PROPRIO.then(COMMAND, PHASE, ACTIONS)
    extra = [SCALAR] if frequency else []
    # critic_layout.PRIVILEGED_LAYOUT: linear velocity, contacts, height error, payload, friction,
    # motor strength, PD factor (the last five are per robot, not per side).
    privileged = POLAR.then(CONTACTS, *([SCALAR] * 5), *([COMMAND] if reward_state else []), *extra)
    return {
        "policy": shared.then(*extra),
        "history": PROPRIO.repeat(history_length),
        "critic": shared.then(privileged),
        "estimator_target": POLAR.then(PROPRIO),
    }


def mirror_observations(obs: TensorDict, history_length: int = ObservationConfig().history_length,
                        reward_state: bool = False, frequency: bool = False) -> TensorDict:
    """Every group of ``obs`` (B, ...) mirrored; a group without a mirror is an error."""
    mirrors = group_mirrors(history_length, reward_state, frequency)
    missing = set(obs.keys()) - set(mirrors)
    if missing:
        raise KeyError(f"no mirror for observation groups {sorted(missing)}")
    return TensorDict({k: mirrors[k](v) for k, v in obs.items()}, batch_size=obs.batch_size)


def _layout(env) -> tuple[int, bool, bool]:
    """(history length, whether the critic carries the reward's state, whether the observations
    carry the gait frequency) of a GaitEnv, or the defaults."""
    if env is None:
        return ObservationConfig().history_length, False, False
    return env.cfg.obs.history_length, env.cfg.reward.velocity_filter_periods > 0, env.cfg.obs.frequency_input


def data_augmentation(env=None, obs: TensorDict | None = None, actions: torch.Tensor | None = None):
    """rsl_rl's ``data_augmentation_func``: (obs, actions) -> ([obs; mirror(obs)], [a; mirror(a)]),
    each doubled along the batch axis; None stays None. ``env`` (a GaitEnv) gives the layout (_layout)."""
    obs_aug = None if obs is None else torch.cat([obs, mirror_observations(obs, *_layout(env))], dim=0)
    act_aug = None if actions is None else torch.cat([actions, ACTIONS(actions)], dim=0)
    return obs_aug, act_aug


class MirrorSymmetry(Symmetry):
    """rsl_rl's Symmetry extension without its extra actor pass over the doubled batch.

    rsl_rl computes the mirror loss by running the actor again on [obs; mirror(obs)], even
    under data augmentation, where PPO's own forward pass has just produced those action
    means (that pass made an augmented iteration 1.8x as long as a plain one here, two runs
    sharing two cores). This one reads them from the actor's distribution instead, and without
    augmentation runs the actor on the mirrored half only. The loss is the same: the MSE
    between the means on mirrored observations and the mirrored means on the originals, the
    latter held fixed; it is detached unless ``use_mirror_loss``.
    """

    def compute_loss(self, actor, batch, original_batch_size: int) -> torch.Tensor:
        b = original_batch_size
        mean = actor.output_mean  # PPO's forward on this mini-batch, augmented or not
        if self.use_data_augmentation:
            on_mirrored = mean[b:]
        else:
            on_mirrored = actor(mirror_observations(batch.observations[:b], *_layout(self.env)))
        loss = torch.nn.functional.mse_loss(on_mirrored, ACTIONS(mean[:b]).detach())
        return loss if self.use_mirror_loss else loss.detach()
