# Ablation (issue 8, item 4), 2026-12-21: recipe 3's walk without its knees (as
# results/ablation/walk_knee_free: body contact ends the episode, free PD targets, float32
# encoder) with eq. 10's error on the stride-filtered velocity (one gait period) from iteration 0,
# and the critic seeing the filter's state (env.REWARD_STATE_LAYOUT, automatic with the filter).
# The committed walk fine-tuned with the filter at beta 40 reached its 0.8 Hz commands only once
# its critic saw that state (runs/ablation/walk_vfilter_critic against runs/ablation/walk_vfilter).
# Velocity beta 25 (x* 0.14 m/s): from scratch at 40 the kernel paid next to nothing for the
# 0.3 m/s misses of a young policy (runs/ablation/walk_knee_free_vfilter, 24 % of 0.3 m/s at
# 1,125 iterations); offline, the filtered error at 25 also pays most for reaching the command.
gait: walk
seed: 1
iterations: 2000
env:
  num_envs: 256
  nthread: 2
  vx_range: [0.0, 0.6]
  yaw_range: [-0.4, 0.4]
  freq_range: [0.8, 1.6]
  terminate_on_body_contact: true
  pd: {target_margin: 2.5}
  reward:
    alpha: {velocity: 4.0, energy: 1.0, swing: 2.0, stance: 2.0, jointvel: 0.5}
    beta: {velocity: 25.0, energy: 0.5, swing: 0.0016, jointvel: 0.0034722}
    velocity_filter_periods: 1.0
model:
  encoder_bf16: false
ppo:
  entropy_coef: 0.001
runner:
  update_threads: 2
stages: []
