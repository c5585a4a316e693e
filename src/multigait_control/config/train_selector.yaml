# Training configuration for the learned gait selector (issue 26): PPO over the frozen
# walk, trot and gallop policies (policies/*.pt, their sha256 recorded in the run and the
# exported file). Keys under env: map to training.selector_env.SelectorEnvConfig (reward:
# to training.selector_rewards.SelectorRewardConfig, weights under the term names of eqs.
# 20-24); ppo: to rsl_rl's PPO; runner: as for the gait policies.
#
# Reward weights, per selector step (0.2 s): tracking 1.0 at beta 5 (a 0.2 m/s RMS error
# keeps 0.82, 0.4 m/s 0.45); survival 10 per fall (an episode's tracking is worth up to 100);
# decision 0.05 per unit of ||theta - theta_prev|| (a gait switch 0.07, a 1 Hz change 0.05);
# safety 0.005 per rad/s of the step's largest joint speed (the gaits run 10-30 rad/s:
# 0.05-0.15); cot 0.3 per unit CoT (the gaits' CoT differ by 0.2-1.0 at one speed: 0.06-0.3).
#
# Size: one iteration is num_envs x num_steps_per_env selector steps, each 10 control steps
# (128 x 24 x 10 = 30,720 env steps). Measured on this 2-core machine beside two nice-5 gait
# trainings and other work (load average 8-12), two short runs of this recipe at 64 envs
# (12.5 and 12 min, the second at entropy 0.03): 99.7 and 124.8 selector steps/s (997 and
# 1,248 env steps/s), PPO update included (update_threads 1). At 100 selector steps/s the
# 300 iterations below (921,600 selector steps, 9.2 M env steps) take 2.6 h: within 3 h.
# What those runs learned in 49 / 59 iterations: tracking term 0.41 -> 0.62, falls 3.3 % ->
# 1.5 % of steps, speed error 0.73 -> 0.47 m/s, CoT 2.03 -> 1.52, gait switches 65 % -> 13 %
# of steps, but by settling on the trot (90 % of steps; the terrain curriculum makes the
# gallop fall at speed); entropy 0.03 did not change that, so it stays 0.01. On flat ground
# (env.curriculum=false, 104 iterations in 12 min: 220 selector steps/s) the trot still took
# 98 %. That was not the reward's optimum: held fixed in this environment (experiments.
# selector_reward_by_gait, docs/experiments/2026-12-22-selector-reward-by-gait.md), the walk earns
# the most per step below 0.4 m/s (by 0.05-0.14), the trot 2.4 Hz from 0.5 m/s and the gallop
# 2.0 Hz from 2.0 m/s on the training terrain: the short runs were undertrained, and the weights stay.
#
# This recipe (adopted 2026-12-24, policies/selector.pt; runs/selector, 49 min for 300
# iterations beside a gait training on the other core, 313 selector steps/s, 3,130 env steps/s)
# adds three things to the first one (300 iterations from random, raw command steps), each
# measured first (docs/experiments/2026-12-24-selector-sticky-gaits.md):
# - env.command_accel 1.0: the forward command slewed at the stack's 1 m/s^2 (core.commands.
#   CommandLimits), as the nodes pass it on; the raw steps made the walk's switches to and from
#   the gallop fall 21-23 % of the time within 2 s on the training terrain.
# - model.stickiness 2.0: the previous gait's logit +2, so that exploration holds a gait for
#   about 5 steps instead of drawing one afresh every 0.2 s (a walk step amid trots earned less
#   than a trot step, although the walk held earns more below 0.4 m/s); a hysteresis once trained.
# - warm_start: the network fitted to Table 5's FSM before PPO (training.selector_warmstart), so
#   that the walk is drawn at low commands only from the start.
# On flat ground (evaluation.paper) it spends 0.923 x the FSM's CoT over the union of the single
# gaits' ranges (0.721 / 0.328 against 0.782 / 0.367); the first recipe's selector 1.044 x.
# Tried and stopped, each alone: the warm start (2026-12-23, the walk lost after iteration 100),
# sticky gaits (23 iterations), both without the slew (99 iterations): the walk's share fell to
# 1-2 % in each (curves in runs/selector_ws, runs/selector_sticky, runs/selector_ws_sticky).
gait: selector
seed: 1
iterations: 300
init_std: 0.5
env:
  num_envs: 128
  nthread: 2
  decimation: 10
  episode_length_s: 20.0
  vx_range: [0.0, 3.0]
  yaw_range: [-0.3, 0.3]
  command_noise: 0.1
  command_accel: 1.0  # m/s^2, the stack's slew (core.commands.CommandLimits().accel)
  segment_s: [2.0, 6.0]
  curriculum: true
  randomize: true
  reward:
    weights: {tracking: 1.0, survival: 10.0, decision: 0.05, safety: 0.005, cot: 0.3}
    tracking_beta: 5.0
model:
  hidden_dims: [256, 256, 64]
  stickiness: 2.0
warm_start: {steps: 200, epochs: 30, label_smoothing: 0.1, critic: true}
ppo:
  gamma: 0.99
  lam: 0.95
  learning_rate: 3.0e-4
  entropy_coef: 0.01
  num_learning_epochs: 5
  num_mini_batches: 4
runner:
  num_steps_per_env: 24
  save_interval: 10
  collect_threads: 1
  update_threads: 1  # 2 threads made the update 10x slower on this shared 2-core machine
stages: []
