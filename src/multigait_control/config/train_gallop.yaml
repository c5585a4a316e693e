# Training configuration for the gallop policy: the committed gallop's whole recipe, replayed
# from scratch by `python -m multigait_control.training.train gallop` (keys: see train_trot.yaml).
#
# Why these settings (measurements: docs/experiments/):
# - swing and stance alpha 1.0: 0.5 left the 2.0 Hz gallop without its contact sequence (error
#   0.31-0.49); 1.5 gave it a range but cost the 3.2 Hz tracking.
# - velocity beta 3: 2 left the RMSE at 1.5 m/s at 0.11 (target 0.08); 5 cost range and CoT.
# - jointvel alpha 1.0, beta 1/800: steepest at 20 rad/s, the gallop's joint speed in training
#   (why the term: train_trot.yaml).
# - command curriculum from 0.6 m/s, error threshold 0.5 m/s: at 0.35 the range had not risen past
#   1.3 m/s in 1,100 iterations (the episode speed error on the curriculum terrain sat at
#   0.34-0.42). command_curriculum_episodes 0 keeps the rule the committed run trained under.
# - bfloat16 encoder to 2,000, then float32: the run's own history, kept so that this file replays
#   it.
# - the stage at 2,000, half the episodes' frequencies at 2.0 Hz (env.freq_low_share 0.5): with a
#   uniform draw the 2.0 Hz range came and went between checkpoints; training at 2.0 Hz alone gave
#   it but lost the 3.2 Hz range.
# - 2,600 iterations: the 2,900 checkpoint tracks better but fell in 3 of 788 slewed FSM command
#   steps, 2,600 in none.
gait: gallop
seed: 1
iterations: 2600
env:
  curriculum_slope_scale: 0.5   # the slope tiles these policies trained on (half of Table 3)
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
