# Training configuration for the walk policy (see train_trot.yaml for the keys).
#
# Recipe 2 (issue 8): the corrected joint model with the full setup, from scratch; the
# first recipe's final reward settings from iteration 0 (velocity alpha 4, entropy
# 0.001, swing and stance alpha 2 with the sharper swing kernel 1/25^2 for the
# four-beat contact sequence), energy alpha 1.0 and beta 0.5 as for the trot (steepest
# slope at CoT 1.0). Velocity beta 12 (first recipe 8): that walk "tracked" 0.1-0.3 m/s
# commands by marching in place at 0.02-0.15 m/s within the paper's 0.3 m/s threshold;
# at beta 8 a 0.15 m/s shortfall cost 16 % of the velocity kernel, at 12 it costs 24 %,
# more than a stride's energy term can give back at these speeds.
#
# Recipe 3 (issue 8, this file): recipe 2 plus, from iteration 0, jointvel (eq. 17) alpha 0.5
# and beta 1/288 (steepest at 12 rad/s; the trot's alpha 1.0 with the walk's beta 1/98 held
# the 0.8 Hz walk under 0.28 m/s: runs/ablation/walk_jointvel) and the bfloat16 encoder, which
# the run switched off at iteration 599 when it moved to a CPU without native bfloat16 (the
# stage below replays that). 2,000 iterations: CoT_avg 1.18 / 1.44 at 0.8 / 1.6 Hz (recipe 2:
# 1.28 / 1.57), ranges 0.0-0.6 / 0.0-0.9 m/s (0.0-0.5 / 0.0-0.8), RMSE at 0.375 m/s 0.138 /
# 0.080 (0.110 / 0.086); the 0.8 Hz walk falls short of commands above 0.3 m/s (75 % at 0.5).
#
# The committed walk (since 2026-12-22): recipe 3 to iteration 2,000, then, from the stage at
# 2,000, eq. 10's error on the stride-filtered velocity (env.reward.velocity_filter_periods 1.0:
# a low-pass over one gait period, whose state the critic sees, training.critic_layout) at
# velocity beta 40, to 3,495 (stopped there; run as runs/ablation/walk_vfilter_critic). Why:
# recipe 3's 0.8 Hz walk reached 66-76 % of 0.1-0.6 m/s, marching in place under a kernel that
# scores the speed at every step; this one reaches 94-110 % of 0.2-0.5 m/s (item 4), at CoT_avg
# 1.14 / 1.45 against 1.05 / 1.35, and overshoots at 1.6 Hz (1.09-1.44x of 0.2-0.6 m/s).
gait: walk
seed: 1
iterations: 3495
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 2.0, stance: 2.0, jointvel: 0.5}
    beta: {velocity: 12.0, energy: 0.5, swing: 0.0016, jointvel: 0.0034722}
model:
  encoder_bf16: true
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages:
  - {from: 599, set: {model.encoder_bf16: false}}
  - {from: 2000, set: {env.reward.velocity_filter_periods: 1.0, env.reward.beta.velocity: 40}}
