# Training configuration for the gallop policy (see train_trot.yaml for the keys).
#
# Recipe 2 (issue 8): the corrected joint model with the full setup, from scratch.
# From iteration 0: velocity alpha 4, energy alpha 1.0 and beta 0.5 (as the trot),
# entropy 0.001, and swing and stance alpha 1.0 (the first recipe's 0.5 left the 2.0 Hz
# gallop without its contact sequence, error 0.31-0.49; 1.5 from iteration 2493 gave it
# a 0.9-1.7 m/s range but cost 3.2 Hz tracking, so the middle). Velocity beta 3: the
# first recipe's 2 left RMSE 0.11 at 1.5 m/s (target 0.08), and beta 5 from 3100 on the
# damped model cost 3.2 Hz range and CoT. The command curriculum starts at 0.6-1.2 m/s.
#
# Recipe 3 (issue 8, this file): recipe 2 plus, from iteration 0, jointvel alpha 1.0 and beta
# 1/800 (steepest at 20 rad/s, the ||q_dot|| the recipe-2 gallop ran at in training; see
# train_trot.yaml for why), the bfloat16 encoder, and recipe 2's command-curriculum
# threshold of 0.5 m/s (its stage from iteration 1103) from the start. 2,000 iterations:
# 3.2 Hz range 0.9-2.7 m/s (recipe 2: 1.2-2.5), CoT_avg 1.28 (1.47), RMSE at 1.5 m/s 0.230
# (0.283); 2.0 Hz still without a feasible range. It ran under the first recipes' command-
# curriculum rule (command_curriculum_episodes 0, set below so that this file replays it): the
# range rose from 1.3 m/s only after the run's resume at iteration 1,103 (README).
#
# Committed (2026-12-21): that run to 2,000, then 600 iterations with the float32 encoder and
# half of the episodes' frequencies at 2.0 Hz, the rest uniform over 2.0-3.2 (env.freq_low_share
# 0.5; the stage below). It gives the 2.0 Hz gallop a range that holds between checkpoints
# (1.3-1.8 m/s at 2,300, 1.5-2.0 at 2,600, 1.6-2.2 at 2,900; the uniform draw alone: 1.4-1.8 at
# 2,300, none at 2,600) and at 2,600 3.2 Hz 0.5-2.4, CoT_avg 0.89 / 1.24, RMSE at 1.5 m/s 0.126, no
# fall in 788 slewed FSM command steps (results/ablation/gallop_low50/). 2,900 tracks better (3.2 Hz
# 0.8-2.8, RMSE 0.099) but fell in 3 of those 788 steps, so the recipe stops at 2,600.
#
# Tried after it, not committed (runs/ablation/gallop_r4, results/ablation/gallop_r4_*): a float32
# encoder and estimator lr 1e-4, 2,000 iterations under the old rule (the range stayed at 1.3 m/s:
# falls from 2.3 m/s commands), then 1,300 more pooling 256 episodes per curriculum decision (range
# to 2.8 m/s): 3.2 Hz range 0.8-1.8 m/s, RMSE at 1.5 m/s 0.137, CoT_avg 1.21; no 2.0 Hz range.
gait: gallop
seed: 1
iterations: 2600
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.6, 3.0]
  yaw_range: [-0.4, 0.4]
  zero_command_prob: 0.0
  freq_range: [2.0, 3.2]
  command_curriculum: true
  command_curriculum_start: 0.6
  command_curriculum_error: 0.5
  command_curriculum_episodes: 0
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 1.0, stance: 1.0, jointvel: 1.0}
    beta: {velocity: 3.0, energy: 0.5, jointvel: 0.00125}
model:
  encoder_bf16: true
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages:
  - {from: 2000, set: {model.encoder_bf16: false, env.freq_low_share: 0.5}}
# command_curriculum_error 0.5 was recipe 2's stage from iteration 1103: the command curriculum
# had not risen past 1.3 m/s in 1,100 iterations with 0.35 (the gallop's episode speed error on
# the curriculum terrain sat at 0.34-0.42), so it trained on 0.6-1.3 m/s commands only, against
# a 0.9-2.5 m/s target.
